//! The machine a robot's process runs on: its hostname, the robot id the hostname gives
//! (`epuckNN`), and the wall clock in Unix milliseconds, by which a swarm agrees on a start time.

use std::time::{SystemTime, UNIX_EPOCH};

/// The robot id in a hostname of the form `epuckNN` (AutoMoDe takes the characters after the
/// fifth): `epuck07` → 7. `None` for other hostnames or numbers above 255.
pub fn id_from_hostname(hostname: &str) -> Option<u8> {
    let digits = hostname.trim().strip_prefix("epuck")?;
    if digits.is_empty() || !digits.chars().all(|c| c.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok()
}

/// This machine's hostname.
pub fn hostname() -> Option<String> {
    ["/proc/sys/kernel/hostname", "/etc/hostname"]
        .iter()
        .find_map(|p| std::fs::read_to_string(p).ok())
        .map(|h| h.trim().to_string())
        .filter(|h| !h.is_empty())
}

/// Milliseconds since the Unix epoch, now.
pub fn unix_ms() -> u64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_millis() as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_come_from_epuck_hostnames() {
        assert_eq!(id_from_hostname("epuck07"), Some(7));
        assert_eq!(id_from_hostname("epuck20\n"), Some(20));
        assert_eq!(id_from_hostname("epuck"), None);
        assert_eq!(id_from_hostname("epuck7b"), None);
        assert_eq!(id_from_hostname("epuck300"), None);
        assert_eq!(id_from_hostname("laptop"), None);
    }
}

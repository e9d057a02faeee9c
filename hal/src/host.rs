//! The machine a robot's process runs on: its hostname, the robot id the hostname gives
//! (`epuckNN`), the wall clock in Unix milliseconds, by which a swarm agrees on a start time, and
//! bounded reads of the files users hand us.

use std::io::Read;
use std::path::Path;
use std::time::{SystemTime, UNIX_EPOCH};

/// Reads at most `limit` bytes of `path`; a longer file (or `/dev/zero`) is an `InvalidData`
/// error saying so, not an allocation without bound.
pub fn read_bounded(path: &Path, limit: u64) -> std::io::Result<Vec<u8>> {
    read_bounded_from(std::fs::File::open(path)?, limit)
}

/// [`read_bounded`] from any reader (standard input, a pipe).
pub fn read_bounded_from(reader: impl Read, limit: u64) -> std::io::Result<Vec<u8>> {
    let mut bytes = Vec::new();
    reader.take(limit.saturating_add(1)).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("longer than {limit} bytes, more than such a file can be"),
        ));
    }
    Ok(bytes)
}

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
    fn reads_are_bounded() {
        let dir = std::env::temp_dir().join(format!("hal-host-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("f");
        std::fs::write(&path, b"12345").unwrap();
        assert_eq!(read_bounded(&path, 5).unwrap(), b"12345");
        let e = read_bounded(&path, 4).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidData);
        assert!(e.to_string().contains("longer than 4 bytes"), "{e}");
        if Path::new("/dev/zero").exists() {
            assert!(read_bounded(Path::new("/dev/zero"), 1 << 16).is_err());
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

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

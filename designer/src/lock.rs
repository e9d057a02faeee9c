//! Locks on designs: one process runs a design at a time (see [`DesignLock`]).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

/// The claim of a process on a design it runs: a lock file (`lock` in an experiment's design
/// directory; `OUTPUT.checkpoint.lock` beside a single design's checkpoint) holding the process
/// id and the host's name, removed when the design ends (or fails, or is interrupted). Two
/// processes on one experiment directory (two terminals, two machines on a shared disk) so share
/// its designs instead of both running each one, and two designs of one output cannot run at
/// once.
#[derive(Debug)]
pub struct DesignLock {
    path: PathBuf,
}

impl DesignLock {
    /// Takes the lock file `path`, or says who holds it. A lock whose process is gone (one of
    /// this host, no longer running: a process killed with SIGKILL) or an empty one is taken
    /// over; a file there that is not a lock is an error.
    pub fn take(path: &Path) -> Result<Result<DesignLock, String>> {
        use std::io::Write as _;
        let path = path.to_path_buf();
        let host = hal::host::hostname().unwrap_or_default().trim().to_string();
        // The start time tells this process from a later one given the same number.
        let started = match process_state("self") {
            Process::Started(ticks) => format!(" {ticks}"),
            _ => String::new(),
        };
        let me = format!("{} {host}{started}\n", std::process::id());
        for _ in 0..3 {
            match std::fs::OpenOptions::new().write(true).create_new(true).open(&path) {
                Ok(mut file) => {
                    file.write_all(me.as_bytes()).with_context(|| format!("cannot write {}", path.display()))?;
                    return Ok(Ok(DesignLock { path }));
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let holder = std::fs::read_to_string(&path).unwrap_or_default();
                    let mut words = holder.split_whitespace();
                    let (pid, their_host) = (words.next().and_then(|w| w.parse::<u32>().ok()), words.next());
                    let started = words.next().and_then(|w| w.parse::<u64>().ok());
                    let gone = match (pid, their_host) {
                        (Some(pid), Some(h)) if h == host => !process_alive(pid, started),
                        (Some(_), Some(_)) => false,
                        // A claim cut short while it was written.
                        _ if holder.trim().is_empty() => true,
                        // Some other file under the lock's name (a controller `-o X.lock`).
                        _ => bail!("{} is there and is not a design's lock: rename or remove it", path.display()),
                    };
                    if !gone {
                        let (pid, h) = (pid.unwrap_or(0), their_host.unwrap_or(""));
                        return Ok(Err(format!("process {pid} on {h} (if it is gone, remove {})", path.display())));
                    }
                    tracing::warn!("taking over {}: its process ({}) is gone", path.display(), holder.trim());
                    let _ = std::fs::remove_file(&path);
                }
                Err(e) => return Err(e).with_context(|| format!("cannot create {}", path.display())),
            }
        }
        bail!("cannot take {}: other processes keep taking it", path.display())
    }
}

impl Drop for DesignLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// What /proc says of a process of this host.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Process {
    /// Nothing to ask, or not allowed to (no /proc, or one that hides others' processes).
    Unknown,
    /// No such process, or one killed and not yet reaped (a zombie).
    Gone,
    /// It runs, started at this many clock ticks after boot: two processes given the same
    /// number one after the other differ in it.
    Started(u64),
}

/// What /proc says of process `pid` (a number, or `self`).
fn process_state(pid: &str) -> Process {
    let proc = Path::new("/proc");
    if !proc.join("self").exists() {
        return Process::Unknown;
    }
    let stat = match std::fs::read_to_string(proc.join(pid).join("stat")) {
        Ok(stat) => stat,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Process::Gone,
        Err(_) => return Process::Unknown,
    };
    // The fields after the command's name, `(...)`: the state first, the start time 20th.
    let fields: Vec<&str> = stat.rsplit_once(')').map_or(vec![], |(_, rest)| rest.split_whitespace().collect());
    if matches!(fields.first(), Some(&"Z" | &"X")) {
        return Process::Gone;
    }
    fields.get(19).and_then(|t| t.parse().ok()).map_or(Process::Unknown, Process::Started)
}

/// Whether the process that wrote a lock of this host, `pid` started at `started` (when the
/// lock says), still runs: always true where /proc cannot tell.
fn process_alive(pid: u32, started: Option<u64>) -> bool {
    match process_state(&pid.to_string()) {
        Process::Unknown => true,
        Process::Gone => false,
        Process::Started(now) => started.is_none_or(|s| s == now),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_design_is_run_by_one_process_at_a_time_and_a_dead_ones_claim_is_taken_over() {
        let dir = std::env::temp_dir().join(format!("gianduja-lock-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let first = DesignLock::take(&dir.join("lock")).unwrap().expect("free");
        let held = DesignLock::take(&dir.join("lock")).unwrap().expect_err("held by this (living) process");
        assert!(held.starts_with(&format!("process {} on ", std::process::id())), "{held}");
        drop(first);
        assert!(!dir.join("lock").exists(), "released when dropped");
        // A claim of a process of this host that is gone, or an empty one, is taken over.
        let host = hal::host::hostname().unwrap_or_default().trim().to_string();
        for stale in [format!("4000000000 {host}\n"), String::new()] {
            std::fs::write(dir.join("lock"), stale).unwrap();
            let lock = DesignLock::take(&dir.join("lock")).unwrap().expect("taken over");
            drop(lock);
        }
        // A file of another kind under the lock's name is neither taken over nor removed.
        std::fs::write(dir.join("lock"), "GFSM\u{1}binary controller").unwrap();
        let e = DesignLock::take(&dir.join("lock")).unwrap_err().to_string();
        assert!(e.contains("is not a design's lock"), "{e}");
        assert_eq!(std::fs::read(dir.join("lock")).unwrap(), b"GFSM\x01binary controller");
        std::fs::remove_file(dir.join("lock")).unwrap();
        // A claim with this process's number but another start time is of a process gone since
        // (its number given again to this one); with its own, it holds.
        let Process::Started(started) = process_state("self") else { panic!("no start time of this process") };
        let me = std::process::id();
        std::fs::write(dir.join("lock"), format!("{me} {host} {}\n", started + 1)).unwrap();
        drop(DesignLock::take(&dir.join("lock")).unwrap().expect("taken over from a process of the same number"));
        std::fs::write(dir.join("lock"), format!("{me} {host} {started}\n")).unwrap();
        assert!(DesignLock::take(&dir.join("lock")).unwrap().is_err(), "this process's own claim");
        std::fs::remove_file(dir.join("lock")).unwrap();
        // Another host's claim is left alone: nothing here can tell whether it still runs.
        std::fs::write(dir.join("lock"), "12 some-other-host\n").unwrap();
        let held = DesignLock::take(&dir.join("lock")).unwrap().expect_err("held elsewhere");
        assert!(held.contains("process 12 on some-other-host") && held.contains("remove"), "{held}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

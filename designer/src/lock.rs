//! Locks on the files a command writes: one process at a time runs a design of one output, one
//! checkpoint or one log, converts onto one controller, or runs one design of an experiment
//! (see [`FileLock`]).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use crate::process::{Process, process_alive, process_state, this_host};

/// The claim of a process on a file it writes: a lock file (`lock` in an experiment's design
/// directory; `OUTPUT.lock`, `CHECKPOINT.lock` and `LOG.lock` beside a design's controller,
/// checkpoint and log, in an experiment's directory too; `OUTPUT.lock` beside the output of
/// `controller convert` and `import`) holding the process id, the host's name and the process's
/// start time, removed when the design ends (or fails, or is interrupted). Two processes on one
/// experiment directory (two terminals, two machines on a shared disk) so share its designs
/// instead of both running each one, and two designs of one output or one checkpoint cannot run
/// at once.
#[derive(Debug)]
pub struct FileLock {
    path: PathBuf,
}

/// What a lock file that is there says.
enum Holder {
    /// It was removed between the two looks.
    Vanished,
    /// Empty and older than [`CLAIM_WRITE_TIME`]: a claim cut short (by an older build, which
    /// wrote claims in place, or where the file system has no hard links).
    Empty,
    /// Empty, and made within [`CLAIM_WRITE_TIME`]: a claim being written, where the file system
    /// has no hard links (see [`claim`]).
    Writing,
    /// Not a lock at all (a controller written under the lock's name).
    Other,
    /// Process `pid` on `host`, started at `started` clock ticks when it says.
    Claim { pid: u32, host: String, started: Option<u64> },
}

/// The lock of the file `path` (a controller, a checkpoint): `PATH.lock`, beside the file a write
/// of `path` replaces (through its links, so that two links to one file share one lock; a loop
/// of links, which no write gets through, keeps the name given).
pub fn lock_of(path: &Path) -> PathBuf {
    let file = hal::host::through_links(path).unwrap_or_else(|_| path.to_path_buf());
    crate::files::appended(&file, ".lock")
}

/// The locks of a design's controller `output` and of its `checkpoint` (besides an
/// experiment's `lock`), or who holds one: two designs of one output, or of one checkpoint,
/// would write over each other. They are given back (dropped, element by element) in the
/// reverse of the order they were taken, so that a process that gets the first finds the second
/// free.
pub fn take_design(output: &Path, checkpoint: &Path) -> Result<Result<[FileLock; 2], String>> {
    let output = match FileLock::take(&lock_of(output))? {
        Ok(lock) => lock,
        Err(holder) => return Ok(Err(holder)),
    };
    Ok(FileLock::take(&lock_of(checkpoint))?.map(|checkpoint| [checkpoint, output]))
}

/// Whether a lock can sit beside `path`: a regular file, or none yet. A device, a FIFO or a
/// standard stream (`/dev/null`, `/dev/stdout`) has none (its lock would be made in `/dev`).
pub fn lockable(path: &Path) -> bool {
    std::fs::metadata(path).map_or(true, |m| m.is_file())
}

/// The lock of the controller file `path`, for a command other than a design that writes it
/// (`controller import`, `convert`), or why it cannot be had: a design running onto `path`
/// would replace at its end what the command wrote (found by the fourteenth probe). A path that
/// is not a regular file (a device, `/dev/stdout`) has no lock beside it.
pub fn hold_controller(path: &Path) -> Result<Option<FileLock>> {
    if !lockable(path) {
        return Ok(None);
    }
    match FileLock::take(&lock_of(path))? {
        Ok(lock) => Ok(Some(lock)),
        Err(holder) => bail!(
            "{} is locked by {holder} (a design writing its controller there, or another command writing it): \
             write elsewhere, or wait",
            path.display()
        ),
    }
}

impl FileLock {
    /// Takes the lock file `path`, or says who holds it. A lock whose process is gone (one of
    /// this host, no longer running: a process killed with SIGKILL; not of a host without a
    /// name, `?`, whose processes cannot be told from another's) or an empty one older than
    /// 10 s is taken over;
    /// a file there that is not a lock is an error, and stays. Of processes that find the
    /// same dead process's lock at once, one takes it over (see `remove_if_unchanged`).
    pub fn take(path: &Path) -> Result<Result<FileLock, String>> {
        crate::files::remove_stale_beside(path);
        let path = path.to_path_buf();
        let host = this_host();
        // The start time tells this process from a later one given the same number.
        let started = match process_state("self") {
            Process::Started(ticks) => format!(" {ticks}"),
            _ => String::new(),
        };
        let me = format!("{} {host}{started}\n", std::process::id());
        // Enough tries for a crowd of takers of one dead claim, each waiting its turn a moment.
        for _ in 0..200 {
            match claim(&path, &me) {
                Ok(()) => return Ok(Ok(FileLock { path })),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
                Err(e) => return Err(e).with_context(|| format!("cannot create {}", path.display())),
            }
            let (holder, seen) = holder(&path)?;
            match holder {
                Holder::Vanished => continue,
                Holder::Writing => return Ok(Err(format!("a process writing its claim {} just now", path.display()))),
                Holder::Empty => {}
                Holder::Other => bail!("{} is there and is not a design's lock: rename or remove it", path.display()),
                Holder::Claim { pid, host: theirs, started } => {
                    if theirs != host || theirs == "?" || process_alive(pid, started) {
                        return Ok(Err(format!(
                            "process {pid} on {theirs} (if it is gone, remove {})",
                            path.display()
                        )));
                    }
                }
            }
            match remove_if_unchanged(&path, &seen)? {
                TakeOver::Removed => {
                    tracing::warn!("taking over {}: the process that wrote it is gone", path.display())
                }
                TakeOver::Gone => {}
                TakeOver::Busy => std::thread::sleep(std::time::Duration::from_millis(5)),
            }
        }
        bail!("cannot take {}: other processes keep taking it", path.display())
    }
}

/// Creates `path` holding `text`, whole or not at all: written beside it, then linked into place
/// (a link fails where `path` exists), so that no other process reads a claim cut short. Where
/// the file system has no hard links, the file is created, then written.
fn claim(path: &Path, text: &str) -> std::io::Result<()> {
    use std::io::Write as _;
    let tmp = fresh_beside(path)?;
    let written = std::fs::write(&tmp, text);
    let linked = written.and_then(|()| std::fs::hard_link(&tmp, path));
    let _ = std::fs::remove_file(&tmp);
    match linked {
        Err(e) if crate::files::lacks_hard_links(&e) => {
            let mut file = std::fs::OpenOptions::new().write(true).create_new(true).open(path)?;
            file.write_all(text.as_bytes())
        }
        linked => linked,
    }
}

/// What [`remove_if_unchanged`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum TakeOver {
    /// This process removed the dead claim.
    Removed,
    /// Another process removed it first (and may have claimed the lock since).
    Gone,
    /// Another process holds the take-over: try again in a moment.
    Busy,
}

/// The guard of the take-over of the lock file `path`: `.NAME.takeover` beside it (its name's
/// start only, within the file system's 255 bytes).
fn guard_of(path: &Path) -> PathBuf {
    hal::host::directory_of(path).join(format!(".{}.takeover", crate::files::name_start(path)))
}

/// Removes the lock file `path` if it still reads `seen` (a dead process's claim, or empty).
/// Its takers may be many at once (processes started together on a directory after a crash):
/// each first locks the guard file ([`guard_of`]; `flock`, which the system gives back when its
/// process dies), and only with it looks again and removes. Without the guard, one taker could
/// remove the claim another had just made after its own removal, and both would run the design.
/// A file system that cannot lock files (an NFS mount without its lock service) takes over
/// unguarded.
fn remove_if_unchanged(path: &Path, seen: &Seen) -> Result<TakeOver> {
    use nix::errno::Errno;
    use nix::fcntl::{Flock, FlockArg};
    let guard_path = guard_of(path);
    let file = std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(false)
        .open(&guard_path)
        .with_context(|| format!("cannot take over {}: cannot open {}", path.display(), guard_path.display()))?;
    let guard = match Flock::lock(file, FlockArg::LockExclusiveNonblock) {
        Ok(guard) => Some(guard),
        Err((_, Errno::EWOULDBLOCK)) => return Ok(TakeOver::Busy),
        Err((_, Errno::ENOLCK | Errno::EOPNOTSUPP | Errno::ENOSYS)) => None,
        Err((_, e)) => bail!("cannot take over {}: cannot lock {}: {e}", path.display(), guard_path.display()),
    };
    if let Some(guard) = &guard {
        // The taker before this one removes the guard file once done: a lock on the file it
        // removed guards nothing (a later taker made a new one), so look again.
        if !same_file(guard, &guard_path) {
            return Ok(TakeOver::Busy);
        }
    }
    // The same bytes in the same file: an empty claim made since (where there are no hard
    // links) is empty too, but another file.
    let unchanged = first_bytes(path).is_ok_and(|now| now == seen.bytes) && hal::host::file_id(path) == seen.file;
    let removed = if unchanged { std::fs::remove_file(path).map(|()| TakeOver::Removed) } else { Ok(TakeOver::Gone) };
    // Removed while still locked, so that no taker locks it after this one and still finds it.
    let _ = std::fs::remove_file(&guard_path);
    drop(guard);
    removed.with_context(|| format!("cannot take over {}", path.display()))
}

/// Whether the open file `file` is the one `path` names now.
fn same_file(file: &std::fs::File, path: &Path) -> bool {
    hal::host::open_file_id(file).is_some_and(|id| hal::host::file_id(path) == Some(id))
}

/// A new empty file beside `path` for its claim, named for this host, process and moment (two
/// hosts on a shared disk may run processes of one number).
fn fresh_beside(path: &Path) -> std::io::Result<PathBuf> {
    static TAKEN: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let mut last = None;
    for _ in 0..100 {
        let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.subsec_nanos());
        let n = TAKEN.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let tmp = crate::files::hidden_beside(path, crate::files::CLAIM, &format!("{n}-{nanos}"));
        match std::fs::OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(_) => return Ok(tmp),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => last = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last.unwrap_or_else(|| std::io::Error::other("no free name for a claim")))
}

/// The first bytes of the file `path`: all of a lock, which is one short line.
fn first_bytes(path: &Path) -> std::io::Result<Vec<u8>> {
    hal::host::head(path, 256)
}

/// What a look at a lock file found: its bytes, and which file held them (device and inode).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
struct Seen {
    bytes: Vec<u8>,
    file: Option<(u64, u64)>,
}

/// Reads the lock file `path`: who holds it, and what says so.
fn holder(path: &Path) -> Result<(Holder, Seen)> {
    // Not a regular file (a FIFO would block the read): not a lock.
    match std::fs::symlink_metadata(path) {
        Ok(meta) if !meta.is_file() => return Ok((Holder::Other, Seen::default())),
        Ok(_) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok((Holder::Vanished, Seen::default())),
        Err(e) => return Err(e).with_context(|| format!("cannot read {}", path.display())),
    }
    let file = hal::host::file_id(path);
    let bytes = match first_bytes(path) {
        Ok(bytes) => bytes,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok((Holder::Vanished, Seen::default())),
        Err(e) => return Err(e).with_context(|| format!("cannot read {}", path.display())),
    };
    let holder = match parse_claim(&bytes) {
        Holder::Empty if modified_within(path, CLAIM_WRITE_TIME) => Holder::Writing,
        holder => holder,
    };
    Ok((holder, Seen { bytes, file }))
}

/// How long an empty lock file is taken for a claim being written, not one cut short.
const CLAIM_WRITE_TIME: std::time::Duration = std::time::Duration::from_secs(10);

/// Whether the file `path` was modified less than `time` ago (or its time cannot be read).
fn modified_within(path: &Path, time: std::time::Duration) -> bool {
    let modified = std::fs::metadata(path).and_then(|m| m.modified());
    // A time ahead of this clock (another host's, on a shared disk) is just now.
    modified.map_or(true, |t| t.elapsed().map_or(true, |age| age < time))
}

/// What the bytes of a lock file say.
fn parse_claim(bytes: &[u8]) -> Holder {
    if bytes.is_empty() {
        return Holder::Empty;
    }
    let Ok(text) = std::str::from_utf8(bytes) else { return Holder::Other };
    let words: Vec<&str> = text.split_whitespace().collect();
    let pid = words.first().and_then(|w| w.parse::<u32>().ok());
    let started = words.get(2).map(|w| w.parse::<u64>().ok());
    match (pid, words.get(1), started, words.len()) {
        (Some(pid), Some(host), None, 2) => Holder::Claim { pid, host: host.to_string(), started: None },
        (Some(pid), Some(host), Some(Some(ticks)), 3) => {
            Holder::Claim { pid, host: host.to_string(), started: Some(ticks) }
        }
        _ => Holder::Other,
    }
}

impl Drop for FileLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_design_is_run_by_one_process_at_a_time_and_a_dead_ones_claim_is_taken_over() {
        let dir = std::env::temp_dir().join(format!("gianduja-lock-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let first = FileLock::take(&dir.join("lock")).unwrap().expect("free");
        let held = FileLock::take(&dir.join("lock")).unwrap().expect_err("held by this (living) process");
        assert!(held.starts_with(&format!("process {} on ", std::process::id())), "{held}");
        drop(first);
        assert!(!dir.join("lock").exists(), "released when dropped");
        // A claim of a process of this host that is gone, or an empty one, is taken over.
        let host = this_host();
        let long_ago = std::time::SystemTime::now() - 2 * CLAIM_WRITE_TIME;
        for stale in [format!("4000000000 {host}\n"), String::new()] {
            std::fs::write(dir.join("lock"), stale).unwrap();
            std::fs::File::options().write(true).open(dir.join("lock")).unwrap().set_modified(long_ago).unwrap();
            let lock = FileLock::take(&dir.join("lock")).unwrap().expect("taken over");
            drop(lock);
        }
        // An empty one made just now is a claim being written (where there are no hard links).
        std::fs::write(dir.join("lock"), "").unwrap();
        let held = FileLock::take(&dir.join("lock")).unwrap().expect_err("being written");
        assert!(held.contains("a process writing its claim"), "{held}");
        std::fs::remove_file(dir.join("lock")).unwrap();
        // A file of another kind under the lock's name (binary, or text that is no claim) is
        // neither taken over nor removed.
        for other in [&b"GFSM\x01\x00\xae\xff"[..], b"--nstates 1 --s0 1\n", b"12 host 34 extra\n"] {
            std::fs::write(dir.join("lock"), other).unwrap();
            let e = FileLock::take(&dir.join("lock")).unwrap_err().to_string();
            assert!(e.contains("is not a design's lock"), "{e}");
            assert_eq!(std::fs::read(dir.join("lock")).unwrap(), other);
        }
        std::fs::remove_file(dir.join("lock")).unwrap();
        // The claim goes in whole: no temporary file is left beside it.
        let lock = FileLock::take(&dir.join("lock")).unwrap().unwrap();
        let names: Vec<String> =
            std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        assert_eq!(names, ["lock"]);
        drop(lock);
        // A claim of a host without a name is held, even with a number no process has here; a
        // FIFO under the lock's name is not read (it would block).
        std::fs::write(dir.join("lock"), "4000000000 ?\n").unwrap();
        assert!(FileLock::take(&dir.join("lock")).unwrap().is_err(), "a nameless host's claim is held");
        std::fs::remove_file(dir.join("lock")).unwrap();
        assert!(std::process::Command::new("mkfifo").arg(dir.join("lock")).status().unwrap().success());
        let e = FileLock::take(&dir.join("lock")).unwrap_err().to_string();
        assert!(e.contains("is not a design's lock"), "{e}");
        std::fs::remove_file(dir.join("lock")).unwrap();
        // A design's two locks: where the checkpoint's is held, the output's is given back.
        let (output, checkpoint) = (dir.join("c.gfsm"), dir.join("c.gfsm.checkpoint"));
        let held = FileLock::take(&lock_of(&checkpoint)).unwrap().unwrap();
        let holder = take_design(&output, &checkpoint).unwrap().expect_err("the checkpoint's lock is held");
        assert!(holder.contains("c.gfsm.checkpoint.lock"), "{holder}");
        assert!(!lock_of(&output).exists(), "the output's lock was released");
        drop(held);
        let both = take_design(&output, &checkpoint).unwrap().unwrap();
        assert!(lock_of(&output).exists() && lock_of(&checkpoint).exists());
        drop(both);
        assert!(!lock_of(&output).exists() && !lock_of(&checkpoint).exists());
        // A claim with this process's number but another start time is of a process gone since
        // (its number given again to this one); with its own, it holds.
        let Process::Started(started) = process_state("self") else { panic!("no start time of this process") };
        let me = std::process::id();
        std::fs::write(dir.join("lock"), format!("{me} {host} {}\n", started + 1)).unwrap();
        drop(FileLock::take(&dir.join("lock")).unwrap().expect("taken over from a process of the same number"));
        std::fs::write(dir.join("lock"), format!("{me} {host} {started}\n")).unwrap();
        assert!(FileLock::take(&dir.join("lock")).unwrap().is_err(), "this process's own claim");
        std::fs::remove_file(dir.join("lock")).unwrap();
        // Another host's claim is left alone: nothing here can tell whether it still runs.
        std::fs::write(dir.join("lock"), "12 some-other-host\n").unwrap();
        let held = FileLock::take(&dir.join("lock")).unwrap().expect_err("held elsewhere");
        assert!(held.contains("process 12 on some-other-host") && held.contains("remove"), "{held}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn of_the_takers_of_a_dead_claim_at_once_one_takes_it() {
        let dir = std::env::temp_dir().join(format!("gianduja-lock-race-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let lock = dir.join("lock");
        let dead = format!("4000000000 {}\n", this_host());
        // What a look found: `text`, in the file there now if it holds it.
        let seen = |lock: &Path, text: &str| Seen {
            bytes: text.as_bytes().to_vec(),
            file: hal::host::file_id(lock).filter(|_| std::fs::read(lock).is_ok_and(|b| b == text.as_bytes())),
        };
        // Another taker got there first: removed it, and claimed the lock or not.
        std::fs::write(&lock, "1 living-claim 2\n").unwrap();
        assert_eq!(remove_if_unchanged(&lock, &seen(&lock, &dead)).unwrap(), TakeOver::Gone);
        assert_eq!(std::fs::read_to_string(&lock).unwrap(), "1 living-claim 2\n");
        std::fs::remove_file(&lock).unwrap();
        assert_eq!(remove_if_unchanged(&lock, &seen(&lock, &dead)).unwrap(), TakeOver::Gone);
        // An empty claim seen, another made since in its place (no hard links): not removed.
        std::fs::write(&lock, "").unwrap();
        let before = seen(&lock, "");
        std::fs::write(dir.join("other"), "").unwrap();
        std::fs::rename(dir.join("other"), &lock).unwrap();
        assert_eq!(remove_if_unchanged(&lock, &before).unwrap(), TakeOver::Gone);
        assert!(lock.exists());
        std::fs::remove_file(&lock).unwrap();
        // Still the dead claim: removed.
        std::fs::write(&lock, &dead).unwrap();
        assert_eq!(remove_if_unchanged(&lock, &seen(&lock, &dead)).unwrap(), TakeOver::Removed);
        assert!(!lock.exists());
        // Another taker holding the guard: wait. A guard file left by a taker killed inside (its
        // lock given back by the system) guards nothing.
        let guard = guard_of(&lock);
        assert_eq!(guard, dir.join(".lock.takeover"));
        std::fs::write(&lock, &dead).unwrap();
        let file = std::fs::File::create(&guard).unwrap();
        let held = nix::fcntl::Flock::lock(file, nix::fcntl::FlockArg::LockExclusive).unwrap();
        assert_eq!(remove_if_unchanged(&lock, &seen(&lock, &dead)).unwrap(), TakeOver::Busy);
        assert!(lock.exists() && guard.exists());
        drop(held);
        assert_eq!(remove_if_unchanged(&lock, &seen(&lock, &dead)).unwrap(), TakeOver::Removed);
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0, "the guard removed too");
        // Eight threads at a dead process's claim together, many times over: one holds it each
        // time (the others see this living process's claim).
        for _ in 0..40 {
            std::fs::write(&lock, &dead).unwrap();
            let start = std::sync::Barrier::new(8);
            let taken: Vec<Option<FileLock>> = std::thread::scope(|scope| {
                let takers: Vec<_> = (0..8)
                    .map(|_| {
                        scope.spawn(|| {
                            start.wait();
                            FileLock::take(&lock).unwrap().ok()
                        })
                    })
                    .collect();
                takers.into_iter().map(|t| t.join().unwrap()).collect()
            });
            assert_eq!(taken.iter().flatten().count(), 1, "one taker holds the lock");
            drop(taken);
            assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0, "the lock given back, nothing left beside");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

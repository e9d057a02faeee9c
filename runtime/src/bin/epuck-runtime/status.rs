//! The status file of a run, which remote tools (`gianduja swarm status`, `swarm stop`) read,
//! and the wait for a swarm-wide start time.
//!
//! The contract: the file is rewritten atomically at every change of state and about once a
//! second; if it cannot be written, the run does not start, or stops at once with its wheels
//! stopped, and the process ends as a failure (a robot nobody can see must not move).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use hal::host::unix_ms;
use hal::{Command, Robot};

/// The furthest in the future a start time may be: a larger value is probably in seconds or
/// microseconds rather than milliseconds.
pub(crate) const MAX_START_DELAY: Duration = Duration::from_secs(24 * 3600);

/// Keeps the robot still, its link alive, until `start_unix_ms` or until `stop` is raised:
/// sense, then stop, every `period`. Returns whether the start time came (`false`: stopped).
pub(crate) fn idle_until<R: Robot + ?Sized>(
    robot: &mut R,
    start_unix_ms: u64,
    period: Duration,
    stop: &AtomicBool,
) -> Result<bool, R::Error> {
    while unix_ms() < start_unix_ms {
        if stop.load(Ordering::SeqCst) {
            return Ok(false);
        }
        robot.sense()?;
        robot.act(&Command::STOP)?;
        let left = Duration::from_millis(start_unix_ms.saturating_sub(unix_ms()));
        std::thread::sleep(left.min(period));
    }
    Ok(true)
}

/// A run's hold on one of its files (`--status`, `--steps`), for as long as it runs: two runs
/// writing one status file would take turns in it, so that `swarm stop` signalled one and left
/// the other going (found by the fourteenth probe). The hold is an exclusive `flock` on a
/// hidden `.NAME.lock` beside the file (the status file itself is replaced at every update, so
/// it cannot hold a lock); the kernel gives it back when the process ends, however it ends, so
/// the lock file left behind claims nothing.
pub(crate) struct Claim {
    _lock: nix::fcntl::Flock<std::fs::File>,
}

impl Claim {
    /// Claims the file `path`, given as `what`, or says that another run holds it. A path that
    /// is there and is not a regular file (`/dev/null`, a device) is no one's: nothing is
    /// claimed, and no lock is made beside it. Where no lock can be made or taken (a directory
    /// the robot may not write in, a file system without `flock`), the run goes on unclaimed,
    /// with a warning: the file itself decides whether it can be written.
    pub(crate) fn take(what: &str, path: &Path) -> Result<Option<Claim>, String> {
        if std::fs::metadata(path).is_ok_and(|m| !m.is_file()) {
            return Ok(None);
        }
        let shown = hal::host::shown(path);
        let lock = hidden_beside(path, "lock").map_err(|e| format!("{what} {shown}: {e}"))?;
        let unclaimed = |why: String| {
            tracing::warn!("{what} {shown}: {why}; another run could write it at the same time");
            Ok(None)
        };
        let file = match std::fs::OpenOptions::new().create(true).truncate(false).write(true).open(&lock) {
            Ok(file) => file,
            Err(e) => return unclaimed(format!("cannot make its lock {}: {e}", hal::host::shown(&lock))),
        };
        match nix::fcntl::Flock::lock(file, nix::fcntl::FlockArg::LockExclusiveNonblock) {
            Ok(lock) => Ok(Some(Claim { _lock: lock })),
            Err((_, nix::errno::Errno::EWOULDBLOCK)) => Err(format!(
                "{what} {shown} is written by another epuck-runtime that is still running: stop that one \
                 first, or give another file"
            )),
            Err((_, e)) => unclaimed(format!("cannot lock {}: {e}", hal::host::shown(&lock))),
        }
    }
}

/// Where a run is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum State {
    /// Opening the robot's links (waking the base up).
    Starting,
    /// Waiting for the start time, the robot ready.
    Waiting,
    /// Running the controller.
    Running,
    /// Ran its duration.
    Finished,
    /// Stopped by a signal.
    Stopped,
    /// Failed; `message` says why.
    Failed,
}

impl State {
    /// The word in the status file.
    pub(crate) fn name(self) -> &'static str {
        match self {
            State::Starting => "starting",
            State::Waiting => "waiting",
            State::Running => "running",
            State::Finished => "finished",
            State::Stopped => "stopped",
            State::Failed => "failed",
        }
    }
}

/// The status file of a run: TOML, rewritten atomically about once a second and at every change
/// of state, so that `kill -TERM $(pid)` and remote status queries can rely on it.
///
/// ```toml
/// pid = 1234
/// robot = 7
/// controller = "/home/root/gianduja/controller.gfsm"
/// method = "gianduja"
/// checksum = "5d41402a"
/// state = "running"      # starting | waiting | running | finished | stopped | failed
/// step = 532
/// pfsm_state = 1
/// battery_low = true     # only once the base has reported a low battery
/// started_unix_ms = 1765600000000
/// updated_unix_ms = 1765600053200
/// message = ""
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Status {
    /// The process id.
    pub(crate) pid: u32,
    /// The robot id.
    pub(crate) robot: u8,
    /// The controller file.
    pub(crate) controller: String,
    /// The controller's method.
    pub(crate) method: String,
    /// The controller's checksum (as `epuck-runtime verify` prints it).
    pub(crate) checksum: u32,
    /// Where the run is.
    pub(crate) state: State,
    /// Control steps done.
    pub(crate) step: u64,
    /// The PFSM's current state (none for networks).
    pub(crate) pfsm_state: Option<usize>,
    /// When the controller started (or will start), ms since the epoch.
    pub(crate) started_unix_ms: u64,
    /// Why it failed, or how it ended.
    pub(crate) message: String,
    /// Whether the base has reported a low battery during the run (written only once it has).
    pub(crate) battery_low: bool,
}

fn quoted(s: &str) -> String {
    let mut out = String::from('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c if c.is_control() => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

impl Status {
    /// Whether `head`, the first bytes of a file, are a status file's (its text begins with the
    /// process id, as [`render`](Self::render) writes it).
    pub(crate) fn is_one(head: &[u8]) -> bool {
        head.starts_with(b"pid = ")
    }

    /// The file's text.
    pub(crate) fn render(&self) -> String {
        let mut s = format!(
            "pid = {}\nrobot = {}\ncontroller = {}\nmethod = {}\nchecksum = \"{:08x}\"\nstate = \"{}\"\nstep = {}\n",
            self.pid,
            self.robot,
            quoted(&self.controller),
            quoted(&self.method),
            self.checksum,
            self.state.name(),
            self.step
        );
        if let Some(p) = self.pfsm_state {
            s.push_str(&format!("pfsm_state = {p}\n"));
        }
        if self.battery_low {
            s.push_str("battery_low = true\n");
        }
        s.push_str(&format!(
            "started_unix_ms = {}\nupdated_unix_ms = {}\nmessage = {}\n",
            self.started_unix_ms,
            unix_ms(),
            quoted(&self.message)
        ));
        s
    }

    /// Writes the file atomically (a temporary file next to it, then a rename; a symbolic link's
    /// target is replaced, the link kept). A path that is there but is not a regular file (a
    /// directory, a device) is refused, not replaced.
    pub(crate) fn write(&self, path: &Path) -> std::io::Result<()> {
        if let Ok(meta) = std::fs::metadata(path)
            && !meta.is_file()
        {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "it is not a regular file (a status file is replaced at every update)",
            ));
        }
        // A symbolic link stays one: the file it leads to is replaced.
        let target = hal::host::through_links(path)?;
        // Hidden and this process's: never the file itself, nor a neighbour of the user's.
        let tmp = hidden_beside(&target, &format!("tmp-{}", std::process::id()))?;
        let written = std::fs::write(&tmp, self.render()).and_then(|()| std::fs::rename(&tmp, &target));
        if written.is_err() {
            // A full disk, or a name no file can have (`st/`): nothing of this write stays.
            let _ = std::fs::remove_file(&tmp);
        }
        written
    }
}

/// The hidden file `.NAME.SUFFIX` beside the file `path` leads to (through its symbolic links):
/// a status file's lock, or its temporary.
fn hidden_beside(path: &Path, suffix: &str) -> std::io::Result<PathBuf> {
    let target = hal::host::through_links(path)?;
    let name = target.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    Ok(hal::host::directory_of(&target).join(format!(".{name}.{suffix}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_files_are_toml_with_quoted_strings() {
        let s = Status {
            pid: 42,
            robot: 7,
            controller: "/home/root/a \"b\".gfsm".into(),
            method: "gianduja".into(),
            checksum: 0xdead_beef,
            state: State::Failed,
            step: 12,
            pfsm_state: Some(2),
            started_unix_ms: 1000,
            message: "the dsPIC base stalled\nsecond line".into(),
            battery_low: false,
        };
        let text = s.render();
        assert!(!text.contains("battery_low"), "written only once the battery is low: {text}");
        assert!(Status { battery_low: true, ..s.clone() }.render().contains("pfsm_state = 2\nbattery_low = true\n"));
        assert!(text.contains("controller = \"/home/root/a \\\"b\\\".gfsm\"\n"), "{text}");
        assert!(text.contains("checksum = \"deadbeef\"\nstate = \"failed\"\nstep = 12\npfsm_state = 2\n"), "{text}");
        assert!(text.contains("message = \"the dsPIC base stalled\\nsecond line\"\n"), "{text}");
        let dir = std::env::temp_dir().join(format!("runtime-status-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("status.toml");
        s.write(&path).unwrap();
        assert!(std::fs::read_to_string(&path).unwrap().starts_with("pid = 42\n"));
        assert!(!path.with_extension("tmp").exists());
        // A status named *.tmp is still replaced whole; a link stays a link (found by probes).
        let tmp_named = dir.join("run.tmp");
        s.write(&tmp_named).unwrap();
        assert!(std::fs::read_to_string(&tmp_named).unwrap().starts_with("pid = 42\n"));
        std::os::unix::fs::symlink("status.toml", dir.join("link.toml")).unwrap();
        s.write(&dir.join("link.toml")).unwrap();
        assert!(std::fs::symlink_metadata(dir.join("link.toml")).unwrap().file_type().is_symlink());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 3, "no temporary file left");
        // Found by the twelfth probe: a status that cannot be renamed into place (a name with a
        // trailing slash) left its temporary behind, one more at each try.
        let e = s.write(&dir.join("gone/")).unwrap_err();
        assert_eq!(e.raw_os_error(), Some(20), "ENOTDIR: {e}");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 3, "no temporary file left: {e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

//! `run --steps FILE`: every step's readings and command as a line of JSON, written as the run
//! goes (flushed each second), so that on the bench a dead sensor can be told from a wrong
//! controller: `{"step":12,"state":1,"proximity":[...],"light":[...],"ground":[...],
//! "packets":[[sender,byte,range_cm,bearing_rad],...],"left_m_s":0.12,"right_m_s":0.08,"broadcast":85}`.

use std::fmt::Write as _;
use std::io::Write;
use std::path::Path;

use hal::{Command, Readings};

/// How every line of a step log begins.
const LINE_START: &str = "{\"step\":";

/// An open step log.
pub(crate) struct StepLog {
    out: std::io::BufWriter<std::fs::File>,
    /// A `flock` on the log itself, held for the run (see [`create`](Self::create)).
    _held: Option<nix::fcntl::Flock<std::fs::File>>,
    line: String,
    /// Where it is, for messages.
    pub(crate) path: std::path::PathBuf,
}

impl StepLog {
    /// Whether `head`, the first bytes of a file, are a step log's (every line of one begins
    /// as [`write`](Self::write) begins it).
    pub(crate) fn is_one(head: &[u8]) -> bool {
        head.starts_with(LINE_START.as_bytes())
    }

    /// Creates (or empties) the log at `path`. A regular file is locked (`flock`) before it is
    /// emptied, and stays locked for the run: the `.NAME.lock` beside a name cannot see the same
    /// file under another name (a hard link), nor survive its own removal, and such a second run
    /// emptied a running one's log (found by the twenty-fifth probe). That run is now refused
    /// with an error of kind [`std::io::ErrorKind::WouldBlock`]. A file system without `flock`
    /// leaves the log unlocked, as the name's claim says.
    pub(crate) fn create(path: &Path) -> std::io::Result<StepLog> {
        let file = std::fs::OpenOptions::new().write(true).create(true).truncate(false).open(path)?;
        let out = file.try_clone()?;
        let mut held = None;
        if file.metadata()?.is_file() {
            held = match nix::fcntl::Flock::lock(file, nix::fcntl::FlockArg::LockExclusiveNonblock) {
                Ok(lock) => Some(lock),
                Err((_, nix::errno::Errno::EWOULDBLOCK)) => {
                    return Err(std::io::Error::new(
                        std::io::ErrorKind::WouldBlock,
                        "another process holds it (an epuck-runtime that is still running)",
                    ));
                }
                Err(_) => None,
            };
            out.set_len(0)?;
        }
        Ok(StepLog { out: std::io::BufWriter::new(out), _held: held, line: String::new(), path: path.to_path_buf() })
    }

    /// Appends step `step`.
    pub(crate) fn write(&mut self, step: u64, state: Option<usize>, r: &Readings, c: &Command) -> std::io::Result<()> {
        let list = |v: &[f32]| v.iter().map(|x| format!("{x:.4}")).collect::<Vec<_>>().join(",");
        self.line.clear();
        let _ = write!(self.line, "{LINE_START}{step},\"state\":");
        let _ = match state {
            Some(s) => write!(self.line, "{s}"),
            None => write!(self.line, "null"),
        };
        let _ = write!(
            self.line,
            ",\"proximity\":[{}],\"light\":[{}],\"ground\":[{}],\"packets\":[",
            list(&r.proximity),
            list(&r.light),
            list(&r.ground)
        );
        for (k, p) in r.packets.iter().enumerate() {
            let sep = if k == 0 { "" } else { "," };
            let _ =
                write!(self.line, "{sep}[{},{},{:.2},{:.4}]", p.sender_id(), p.message(), p.range_cm, p.bearing_rad);
        }
        let _ = writeln!(
            self.line,
            "],\"left_m_s\":{},\"right_m_s\":{},\"broadcast\":{}}}",
            c.left_m_s, c.right_m_s, c.broadcast
        );
        self.out.write_all(self.line.as_bytes())?;
        if step.is_multiple_of(10) {
            self.out.flush()?;
        }
        Ok(())
    }

    /// Writes out what is buffered.
    pub(crate) fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }
}

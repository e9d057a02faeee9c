//! Processes: programs this one runs (Graphviz, an older gianduja for a benchmark), given a
//! time limit, so that one that hangs is stopped instead of holding the command for ever; and
//! what this host says of its own processes (`/proc`: alive, gone, when started), by which a
//! lock or a temporary left by a killed process is known.

use std::io::{Read, Write};
use std::path::Path;
use std::process::{Command, ExitStatus, Stdio};
use std::sync::mpsc::Receiver;
use std::time::{Duration, Instant};

/// What a program run to its end printed, and how it ended.
#[derive(Debug)]
pub struct Finished {
    /// How it ended.
    pub status: ExitStatus,
    /// Its standard output.
    pub stdout: Vec<u8>,
    /// Its standard error.
    pub stderr: Vec<u8>,
}

/// Why a program gave no [`Finished`]. The causes are in the messages, not sources, so that an
/// error chain (`{:#}`) says each once.
#[derive(Debug, thiserror::Error)]
pub enum Unfinished {
    /// It could not be started (`NotFound`: no such program).
    #[error("cannot run it: {0}")]
    Spawn(std::io::Error),
    /// It ran past the limit, or a program it started held its output open past it: stopped.
    #[error("it had not finished in {} s: stopped", .0.as_secs_f64())]
    TimedOut(Duration),
    /// Waiting for it failed.
    #[error("waiting for it failed: {0}")]
    Wait(std::io::Error),
    /// It printed more on its standard output than its caller allowed (attached, bytes), more
    /// than it has to say: the rest was not read, and its pipe closed.
    #[error("it printed more than {} MiB: not read", .0 >> 20)]
    TooLong(u64),
}

/// The most of a program's standard output that [`run_within`] reads (a Graphviz diagram, an
/// ARGoS3 run's lines); [`run_within_capped`] takes another. Its standard error is kept to this
/// size too, and the rest read and dropped.
pub const MAX_OUTPUT: u64 = 64 << 20;

/// Runs `command` with `input` on its standard input, within `limit`. Both output pipes are
/// drained beside the wait (neither side can fill one and stall), and a pipe that a child of the
/// program keeps open after it ends is given up at the limit too.
pub fn run_within(command: &mut Command, input: &[u8], limit: Duration) -> Result<Finished, Unfinished> {
    run_within_capped(command, input, limit, MAX_OUTPUT)
}

/// [`run_within`], reading at most `cap` bytes of the program's standard output (a longer one
/// is [`Unfinished::TooLong`]).
pub fn run_within_capped(
    command: &mut Command,
    input: &[u8],
    limit: Duration,
    cap: u64,
) -> Result<Finished, Unfinished> {
    let start = Instant::now();
    let mut child = command
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(Unfinished::Spawn)?;
    let mut stdin = child.stdin.take().expect("piped");
    let input = input.to_vec();
    // A program that does not read its input ends the write with a broken pipe: nothing to do.
    std::thread::spawn(move || stdin.write_all(&input));
    let stdout = drain(Box::new(child.stdout.take().expect("piped")), cap, false);
    let stderr = drain(Box::new(child.stderr.take().expect("piped")), MAX_OUTPUT, true);
    let status = loop {
        match child.try_wait() {
            Ok(Some(status)) => break status,
            Ok(None) if start.elapsed() <= limit => std::thread::sleep(Duration::from_millis(5)),
            waited => {
                // What a wrapper script started goes too: stopped first, it forks no more while
                // its children are looked for.
                let pid = nix::unistd::Pid::from_raw(child.id() as i32);
                let _ = nix::sys::signal::kill(pid, nix::sys::signal::Signal::SIGSTOP);
                kill_descendants(child.id());
                let _ = child.kill();
                let _ = child.wait();
                return Err(waited.map_or_else(Unfinished::Wait, |_| Unfinished::TimedOut(limit)));
            }
        }
    };
    // What is left of the limit, and at least a second for the pipes of a program that just ended.
    let left = || limit.saturating_sub(start.elapsed()).max(Duration::from_secs(1));
    let stdout = stdout.recv_timeout(left()).map_err(|_| Unfinished::TimedOut(limit))?;
    let stderr = stderr.recv_timeout(left()).unwrap_or_default();
    if stdout.len() as u64 > cap {
        return Err(Unfinished::TooLong(cap));
    }
    Ok(Finished { status, stdout, stderr })
}

/// The fields of a `/proc/PID/stat` text after the command's name, which may hold spaces and
/// parentheses and so ends at the last `)`: the state first, the parent second, the start time
/// (in clock ticks after boot) 20th.
pub fn stat_fields(stat: &str) -> Vec<&str> {
    stat.rsplit_once(')').map_or(vec![], |(_, rest)| rest.split_whitespace().collect())
}

/// Kills every process descended from process `pid` (not `pid` itself), as /proc lists them.
pub fn kill_descendants(pid: u32) {
    let Ok(entries) = std::fs::read_dir("/proc") else { return };
    // (parent, child) of every process.
    let links: Vec<(u32, u32)> = entries
        .filter_map(|e| {
            let child: u32 = e.ok()?.file_name().to_str()?.parse().ok()?;
            let stat = std::fs::read_to_string(format!("/proc/{child}/stat")).ok()?;
            let parent = stat_fields(&stat).get(1)?.parse().ok()?;
            Some((parent, child))
        })
        .collect();
    let mut todo = vec![pid];
    while let Some(parent) = todo.pop() {
        for &(_, child) in links.iter().filter(|(p, _)| *p == parent) {
            let _ = nix::sys::signal::kill(nix::unistd::Pid::from_raw(child as i32), nix::sys::signal::Signal::SIGKILL);
            todo.push(child);
        }
    }
}

/// Reads `pipe` on a thread of its own, up to `cap` bytes (and one more, which tells a longer
/// output); the bytes arrive on the receiver. Then the rest is read and dropped (`keep_reading`:
/// a program merely talkative on its standard error must not fail), or the pipe is closed, so
/// that a program with more to say ends on a broken pipe instead of waiting for ever.
fn drain(mut pipe: Box<dyn Read + Send>, cap: u64, keep_reading: bool) -> Receiver<Vec<u8>> {
    let (sender, receiver) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut bytes = Vec::new();
        let _ = (&mut pipe).take(cap.saturating_add(1)).read_to_end(&mut bytes);
        if keep_reading {
            bytes.truncate(cap as usize);
            let _ = std::io::copy(&mut pipe, &mut std::io::sink());
        }
        let _ = sender.send(bytes);
    });
    receiver
}

/// The name a claim gives its host: the host's name, or `?` where it has none (such a claim is
/// never taken over: its process cannot be looked for).
pub fn this_host() -> String {
    let host = hal::host::hostname().map(|h| h.trim().to_string()).unwrap_or_default();
    if host.is_empty() || host.contains(char::is_whitespace) { "?".to_string() } else { host }
}

/// What /proc says of a process of this host.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Process {
    /// Nothing to ask, or not allowed to (no /proc, or one that hides others' processes).
    Unknown,
    /// No such process, or one killed and not yet reaped (a zombie).
    Gone,
    /// It runs, started at this many clock ticks after boot: two processes given the same
    /// number one after the other differ in it.
    Started(u64),
}

/// What /proc says of process `pid` (a number, or `self`).
pub(crate) fn process_state(pid: &str) -> Process {
    let proc = Path::new("/proc");
    if !proc.join("self").exists() {
        return Process::Unknown;
    }
    let stat = match std::fs::read_to_string(proc.join(pid).join("stat")) {
        Ok(stat) => stat,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Process::Gone,
        Err(_) => return Process::Unknown,
    };
    let fields = stat_fields(&stat);
    if matches!(fields.first(), Some(&"Z" | &"X")) {
        return Process::Gone;
    }
    fields.get(19).and_then(|t| t.parse().ok()).map_or(Process::Unknown, Process::Started)
}

/// Whether the process that wrote a lock of this host, `pid` started at `started` (when the
/// lock says), still runs: always true where /proc cannot tell.
pub(crate) fn process_alive(pid: u32, started: Option<u64>) -> bool {
    match process_state(&pid.to_string()) {
        Process::Unknown => true,
        Process::Gone => false,
        Process::Started(now) => started.is_none_or(|s| s == now),
    }
}

/// CPU time (user + system) used so far by `who` (this process, or its waited-for children);
/// zero where the system does not say.
pub(crate) fn cpu_time(who: nix::sys::resource::UsageWho) -> std::time::Duration {
    match nix::sys::resource::getrusage(who) {
        Ok(u) => {
            let t = |tv: nix::sys::time::TimeVal| {
                std::time::Duration::new(tv.tv_sec().max(0) as u64, (tv.tv_usec().clamp(0, 999_999) as u32) * 1000)
            };
            t(u.user_time()) + t(u.system_time())
        }
        Err(_) => std::time::Duration::ZERO,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_program_is_heard_out_or_stopped_at_the_limit() {
        let done =
            run_within(Command::new("sh").args(["-c", "cat; echo err >&2; exit 3"]), b"in", Duration::from_secs(20))
                .unwrap();
        assert_eq!((done.status.code(), &done.stdout[..], &done.stderr[..]), (Some(3), &b"in"[..], &b"err\n"[..]));
        let start = Instant::now();
        let hung = run_within(Command::new("sleep").arg("30"), b"", Duration::from_millis(300));
        assert!(matches!(hung, Err(Unfinished::TimedOut(_))), "{hung:?}");
        // A wrapper script's own child is stopped with it (it held the output open before).
        let wrapped = run_within(Command::new("sh").args(["-c", "sleep 31.25; true"]), b"", Duration::from_millis(300));
        assert!(matches!(wrapped, Err(Unfinished::TimedOut(_))), "{wrapped:?}");
        // Killed, it leaves /proc once the kernel has ended it: give it a few seconds.
        let running = || {
            let mut commands =
                std::fs::read_dir("/proc").unwrap().filter_map(|e| std::fs::read(e.ok()?.path().join("cmdline")).ok());
            commands.any(|c| c == b"sleep\x0031.25\x00")
        };
        let killed = Instant::now();
        while running() && killed.elapsed() < Duration::from_secs(5) {
            std::thread::sleep(Duration::from_millis(20));
        }
        assert!(!running(), "the wrapper's child outlived it");
        // A child of the program holding its output open is given up too.
        let held = run_within(Command::new("sh").args(["-c", "(sleep 5 &); echo hi"]), b"", Duration::from_millis(300));
        assert!(matches!(held, Err(Unfinished::TimedOut(_))), "{held:?}");
        assert!(start.elapsed() < Duration::from_secs(15));
        // Found by the thirteenth probe: a `dot` that printed gigabytes was read whole.
        let flood = run_within(Command::new("sh").args(["-c", "yes 0123456789abcdef"]), b"", Duration::from_secs(60));
        assert!(matches!(flood, Err(Unfinished::TooLong(MAX_OUTPUT))), "{flood:?}");
        // A program merely talkative on its standard error is heard out.
        let talkative = "head -c 70000000 /dev/zero >&2; echo done";
        let done = run_within(Command::new("sh").args(["-c", talkative]), b"", Duration::from_secs(60)).unwrap();
        assert_eq!(
            (done.status.code(), &done.stdout[..], done.stderr.len() as u64),
            (Some(0), &b"done\n"[..], MAX_OUTPUT)
        );
        let missing = run_within(&mut Command::new("/no/such/program"), b"", Duration::from_secs(1));
        assert!(matches!(missing, Err(Unfinished::Spawn(ref e)) if e.kind() == std::io::ErrorKind::NotFound));
    }
}

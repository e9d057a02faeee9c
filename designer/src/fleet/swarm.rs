//! Putting controllers on a swarm and running them: every robot at once over the system's
//! OpenSSH client, each robot's failure its own.
//!
//! On every robot, `install_dir` holds `epuck-runtime`, `controller.gfsm` (the active
//! controller), `controller.previous.gfsm` (the one before, for rollback), `status.toml` (the
//! running runtime's status file) and `run.log`. Uploads go to hidden temporary names, are
//! checked on the robot (the runtime runs there and prints its version; the controller passes
//! `epuck-runtime verify` with the expected checksum) and only then renamed into place, so an
//! interrupted or corrupted transfer leaves the robot as it was.
//!
//! ssh runs with `BatchMode=yes` (never a password prompt) and the user's own keys and
//! `known_hosts`: host keys are always checked.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use tokio::io::AsyncWriteExt;
use tokio::process::Command;

use crate::fleet::robots::{Backend, RobotSpec};
use crate::text::{printable, printable_line, quote};

/// How long one remote step may take before it is abandoned.
const STEP_TIMEOUT: Duration = Duration::from_secs(300);

/// POSIX `cksum` of `data`: the CRC the robot's coreutils or busybox print, as
/// `"CRC LENGTH"`.
fn cksum(data: &[u8]) -> String {
    fn feed(crc: u32, byte: u8) -> u32 {
        let mut c = crc ^ (u32::from(byte) << 24);
        for _ in 0..8 {
            c = if c & 0x8000_0000 != 0 { (c << 1) ^ 0x04c1_1db7 } else { c << 1 };
        }
        c
    }
    let mut crc = data.iter().fold(0u32, |c, &b| feed(c, b));
    let mut n = data.len();
    while n > 0 {
        crc = feed(crc, (n & 0xff) as u8);
        n >>= 8;
    }
    format!("{} {}", !crc, data.len())
}

/// What each robot is doing, for a progress display.
#[derive(Debug, Default)]
pub struct RobotProgress {
    /// Per robot, in the order given: its current step, and `Some(ok)` once finished.
    robots: Mutex<Vec<(String, Option<bool>)>>,
}

/// The phase of a robot not yet worked on.
const WAITING: &str = "waiting";

impl RobotProgress {
    /// A board for `n` robots, all waiting.
    pub fn new(n: usize) -> Arc<RobotProgress> {
        Arc::new(RobotProgress { robots: Mutex::new(vec![(WAITING.into(), None); n]) })
    }

    fn robots(&self) -> std::sync::MutexGuard<'_, Vec<(String, Option<bool>)>> {
        self.robots.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    fn set(&self, i: usize, phase: impl Into<String>) {
        self.robots()[i].0 = phase.into();
    }

    /// Robot `i` is done, well or not.
    fn finish(&self, i: usize, ok: bool) {
        self.robots()[i] = ((if ok { "done" } else { "failed" }).into(), Some(ok));
    }

    /// "NAME: PHASE" of the first `max` robots being worked on, `names` in the board's order.
    pub fn busy(&self, names: &[String], max: usize) -> Vec<String> {
        self.robots()
            .iter()
            .zip(names)
            .filter(|((phase, finished), _)| finished.is_none() && phase.as_str() != WAITING)
            .map(|((phase, _), name)| format!("{name}: {phase}"))
            .take(max)
            .collect()
    }

    /// How many robots have succeeded, failed, and are not finished yet (working or waiting).
    pub fn counts(&self) -> (usize, usize, usize) {
        let robots = self.robots();
        let done = robots.iter().filter(|(_, f)| *f == Some(true)).count();
        let failed = robots.iter().filter(|(_, f)| *f == Some(false)).count();
        (done, failed, robots.len() - done - failed)
    }
}

/// One robot's line in the final table.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Row {
    /// The robot's name.
    pub robot: String,
    /// Whether its operation succeeded.
    pub ok: bool,
    /// What happened.
    pub text: String,
}

/// The rows as an aligned table, to print.
pub fn table(rows: &[Row]) -> String {
    let width = rows.iter().map(|r| r.robot.chars().count()).max().unwrap_or(5).max(5);
    let mut out = format!("{:width$}  result\n", "robot");
    for r in rows {
        let text = crate::text::shortened(&r.text, crate::text::LINE_CHARS);
        out.push_str(&format!("{:width$}  {}{text}\n", r.robot, if r.ok { "" } else { "FAILED: " }));
    }
    out
}

/// Why a robot's operation failed, as its row says it: the last meaningful line of its
/// remote step's error output, or what went wrong on this side (no answer, no ssh, an
/// answer that could not be read).
#[derive(Debug, Clone, PartialEq, Eq)]
struct Failed(String);

/// Runs `script` on `robot` through ssh, feeding it `input` (reporting upload progress as
/// `label NN%`), and returns its standard output.
async fn remote(
    robot: &RobotSpec,
    script: &str,
    input: Option<(&[u8], &str)>,
    board: &RobotProgress,
    index: usize,
) -> Result<String, Failed> {
    // The step runs in a subshell (its `exit`s end only it; `set -e` holds in it, which it would
    // not as the left side of `&&`), and the marker line follows only if it ended well: a robot
    // whose ssh runs nothing (a forced command, a restricted shell) and exits 0 is not taken to
    // have done it. A line marks where the step's own output begins, after whatever a login
    // script printed (a `.bashrc` that greets: found by the thirteenth session's review, every
    // answer read by its lines was then read wrongly).
    let (begin, done) = (print_marker(STEP_BEGIN), print_marker(STEP_DONE));
    let script = format!("{begin}; ( {script} ); c=$?; if [ $c -eq 0 ]; then {done}; fi; exit $c");
    let mut ssh = Command::new("ssh");
    // ssh keeps the first value given for an option: BatchMode (no step may wait for a
    // password), the robots file's port and user, then its `ssh_options`, so that they override
    // the timeouts after them (found by the thirteenth session's review: `-o
    // ConnectTimeout=30` was ignored).
    ssh.args(["-o", "BatchMode=yes", "-p", &robot.port.to_string(), "-l", &robot.user])
        .args(&robot.ssh_options)
        .args(["-o", "ConnectTimeout=10", "-o", "ServerAliveInterval=5", "-o", "ServerAliveCountMax=3"])
        .arg(&robot.host)
        .arg("--")
        .arg(&script)
        .stdin(if input.is_some() { std::process::Stdio::piped() } else { std::process::Stdio::null() })
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .kill_on_drop(true);
    let mut child = ssh.spawn().map_err(|e| Failed(format!("cannot run ssh: {e}")))?;
    let stdin = child.stdin.take();
    let feeding = async {
        if let (Some((data, label)), Some(mut stdin)) = (input, stdin) {
            for (k, chunk) in data.chunks(64 * 1024).enumerate() {
                if stdin.write_all(chunk).await.is_err() {
                    // The connection went: ssh's exit status and message say why.
                    return;
                }
                let sent = ((k + 1) * 64 * 1024).min(data.len());
                board.set(index, format!("{label} {}%", 100 * sent / data.len().max(1)));
            }
            let _ = stdin.shutdown().await;
        }
    };
    // Read the output while feeding the input, so that neither side can fill a pipe and wait;
    // keep only so much of it (a robot printing without end must not fill this machine's memory).
    let (stdout, stderr) = (child.stdout.take().expect("piped"), child.stderr.take().expect("piped"));
    let run = async {
        let (_, stdout, stderr, status) =
            tokio::join!(feeding, kept(stdout, Keep::First), kept(stderr, Keep::Last), child.wait());
        status.map(|status| std::process::Output { status, stdout, stderr })
    };
    let output = match tokio::time::timeout(STEP_TIMEOUT, run).await {
        Ok(Ok(o)) => o,
        Ok(Err(e)) => return Err(Failed(format!("ssh failed: {e}"))),
        Err(_) => return Err(Failed(format!("no answer within {} s", STEP_TIMEOUT.as_secs()))),
    };
    // What a robot prints reaches the user's terminal: no escape sequences from it.
    if output.status.success() {
        return step_output(&output.stdout).map(|said| printable(&said));
    }
    let message = last_complaint(&output.stderr);
    Err(Failed(match output.status.code() {
        Some(255) if message.is_empty() => "ssh could not connect".into(),
        Some(255) => format!("ssh: {}{}", message.trim_start_matches("ssh: "), ssh_hint(&message)),
        Some(code) if message.is_empty() => format!("the robot's shell failed (exit {code})"),
        None if message.is_empty() => {
            use std::os::unix::process::ExitStatusExt as _;
            format!("ssh was killed by signal {}", output.status.signal().unwrap_or(0))
        }
        _ => message,
    }))
}

/// The last line of a failed step's `stderr` that says something (not ssh's banner of a changed
/// or added host key), printable. Lines are cut and trimmed before they are escaped: ssh ends its
/// own with CR LF, and an escaped CR is no longer white space.
fn last_complaint(stderr: &[u8]) -> String {
    String::from_utf8_lossy(stderr)
        .lines()
        .map(str::trim)
        .rev()
        .find(|l| !l.is_empty() && !l.starts_with("@@@") && !l.starts_with("Warning: Permanently added"))
        .map(printable)
        .unwrap_or_default()
}

/// The shell command that prints `marker` on a line of its own, in two halves, so that a shell
/// echoing the command back does not print it.
fn print_marker(marker: &str) -> String {
    let (first, second) = marker.split_once('-').expect("a marker in two halves");
    format!("printf '\\n%s-%s\\n' {first} {second}")
}

/// The line a remote step prints last, once it has run to its end.
const STEP_DONE: &str = "gianduja-step-done";

/// The line a remote step prints first, before its own output.
const STEP_BEGIN: &str = "gianduja-step-begin";

/// What a step that exited 0 printed between its marker lines, or why it did not run.
fn step_output(stdout: &[u8]) -> Result<String, Failed> {
    if stdout.len() >= KEPT_BYTES {
        return Err(Failed(format!(
            "the robot printed more than {KEPT_BYTES} bytes for one step: not a step's answer"
        )));
    }
    // Lossy: a login script printing Latin-1 must not fail every step.
    let stdout = String::from_utf8_lossy(stdout);
    // On a line of its own, whatever a login script printed before it (a greeting without a
    // line break too).
    let own = stdout.split_once(&format!("\n{STEP_BEGIN}\n")).map_or("", |(_, own)| own);
    match own.strip_suffix(&format!("\n{STEP_DONE}\n")) {
        Some(said) => Ok(said.to_string()),
        None => Err(Failed(
            "the robot's ssh answered without running the step (exit 0, no end marker): a forced command or a \
             restricted shell for this user?"
                .into(),
        )),
    }
}

/// The most of a remote step's output kept: far more than any step prints.
const KEPT_BYTES: usize = 64 * 1024;

/// Which end of a long output [`kept`] keeps: the start of what a step prints, the end of its
/// errors (where the message is).
#[derive(Debug, Clone, Copy)]
enum Keep {
    First,
    Last,
}

/// Reads `pipe` to its end, keeping [`KEPT_BYTES`] of it at the end `keep` says.
async fn kept(mut pipe: impl tokio::io::AsyncRead + Unpin, keep: Keep) -> Vec<u8> {
    use tokio::io::AsyncReadExt;
    let mut out = Vec::new();
    let mut buffer = vec![0u8; 16 * 1024];
    while let Ok(n @ 1..) = pipe.read(&mut buffer).await {
        out.extend_from_slice(&buffer[..n]);
        if out.len() > KEPT_BYTES {
            match keep {
                Keep::First => out.truncate(KEPT_BYTES),
                Keep::Last => {
                    out.drain(..out.len() - KEPT_BYTES);
                }
            }
        }
    }
    out
}

/// What to do about the usual ssh failures.
fn ssh_hint(message: &str) -> &'static str {
    if message.contains("Host key verification failed") {
        " (its host key is not the one in known_hosts: a reinstalled robot, or another machine at \
         that address; check, then update known_hosts with ssh-keygen -R)"
    } else if message.contains("Connection refused") {
        " (is the robot on, and its ssh server running?)"
    } else if message.contains("timed out") || message.contains("No route to host") {
        " (is the robot on this network?)"
    } else if message.contains("Permission denied") {
        " (install your key on it: ssh-copy-id)"
    } else {
        ""
    }
}

/// The status file's states of a run that is not over: [`ACTIVE`]'s `case` lists the same.
const LIVE_STATES: [&str; 3] = ["starting", "waiting", "running"];

/// The shell functions that read the robot's status.toml: `status_state` and `status_pid`
/// print its state and its process id (nothing where there is no such file), and `active` is
/// true when it names a live epuck-runtime process in one of the [`LIVE_STATES`] (its pid in
/// `$p`).
const ACTIVE: &str = r#"status_state() { sed -n 's/^state = "\(.*\)"/\1/p' status.toml 2>/dev/null; }; status_pid() { sed -n 's/^pid = //p' status.toml 2>/dev/null; }; active() { [ -e status.toml ] || return 1; p=$(status_pid); s=$(status_state); case "$s" in starting|waiting|running) ;; *) return 1;; esac; [ -n "$p" ] && kill -0 "$p" 2>/dev/null && grep -q epuck-runtime "/proc/$p/cmdline" 2>/dev/null; }"#;

/// What to install.
#[derive(Debug, Clone)]
pub struct Payload {
    /// The controller, binary form.
    pub controller: Vec<u8>,
    /// Its checksum, as `epuck-runtime verify` prints it.
    pub checksum: u32,
    /// The robot binary, when given.
    pub runtime: Option<RobotBinary>,
}

/// The robot binary to install, with its `cksum` (compared with each robot's).
#[derive(Debug, Clone)]
pub struct RobotBinary {
    /// The file's bytes.
    pub bytes: Vec<u8>,
    /// `cksum` of them.
    pub cksum: String,
}

impl RobotBinary {
    /// The binary `bytes`.
    pub fn new(bytes: Vec<u8>) -> RobotBinary {
        let cksum = cksum(&bytes);
        RobotBinary { bytes, cksum }
    }
}

/// The controller checksum in the output of `epuck-runtime verify` ("... checksum 1a2b3c4d ..."):
/// 8 hexadecimal digits, or `None` when the robot printed anything else there.
fn verified_checksum(out: &str) -> Option<&str> {
    let digits = out.split("checksum ").nth(1)?.get(..8)?;
    digits.bytes().all(|b| b.is_ascii_hexdigit()).then_some(digits)
}

/// The hidden files a flash or a rollback writes on the robot before moving them into place
/// (nothing named so is the robot's own): the new runtime and controller, the previous
/// controller on its way, and a rollback's two copies. A flash first removes any that a cut
/// connection left.
const NEW_RUNTIME: &str = ".epuck-runtime.new";
const NEW_CONTROLLER: &str = ".controller.new.gfsm";
const PREVIOUS_ON_ITS_WAY: &str = ".controller.previous.tmp";
const ROLLBACK_PREVIOUS: &str = ".p.tmp.gfsm";
const ROLLBACK_CURRENT: &str = ".c.tmp.gfsm";

async fn flash_one(robot: &RobotSpec, payload: &Payload, board: &RobotProgress, i: usize) -> Result<String, Failed> {
    let dir = quote(&robot.install_dir);
    board.set(i, "connecting");
    let leftovers = [NEW_RUNTIME, NEW_CONTROLLER, PREVIOUS_ON_ITS_WAY, ROLLBACK_PREVIOUS, ROLLBACK_CURRENT].join(" ");
    let prepare = format!(
        "set -e; mkdir -p {dir}; cd {dir}; {ACTIVE}; rm -f {leftovers}; \
         if [ -e epuck-runtime ]; then cksum < epuck-runtime; else echo none; fi; \
         if active; then echo active; else echo idle; fi"
    );
    let state = remote(robot, &prepare, None, board, i).await?;
    let mut lines = state.lines();
    let installed = lines.next().unwrap_or("none").trim().to_string();
    let running = lines.next().is_some_and(|l| l.trim() == "active");
    let mut notes = Vec::new();
    match &payload.runtime {
        Some(runtime) if runtime.cksum != installed => {
            let version = upload_runtime(robot, &dir, runtime, board, i).await?;
            notes.push(format!("runtime updated ({version})"));
        }
        Some(_) => notes.push("runtime unchanged".into()),
        None if installed == "none" => {
            return Err(Failed(format!(
                "no epuck-runtime in {} on the robot: give --runtime target/robot/epuck-runtime",
                robot.install_dir
            )));
        }
        None => {}
    }
    if let Err(Failed(why)) = upload_controller(robot, &dir, payload, board, i).await {
        // The runtime may have been replaced already: say so, the robot is not as it was.
        return Err(Failed(if notes.is_empty() { why } else { format!("{why} (but {})", notes.join("; ")) }));
    }
    notes.insert(0, format!("installed controller {:08x}", payload.checksum));
    if running {
        notes.push("a run is active: the new controller applies from the next start".into());
    }
    Ok(notes.join("; "))
}

/// Uploads `runtime` into the robot's directory `dir` (quoted) and moves it into place once it
/// has arrived whole and runs there as an epuck-runtime; returns the version it prints.
async fn upload_runtime(
    robot: &RobotSpec,
    dir: &str,
    runtime: &RobotBinary,
    board: &RobotProgress,
    i: usize,
) -> Result<String, Failed> {
    let script = format!(
        "set -e; cd {dir}; cat > {NEW_RUNTIME}; \
         if [ \"$(cksum < {NEW_RUNTIME})\" != {} ]; then rm -f {NEW_RUNTIME}; \
         echo 'the runtime arrived corrupted (cksum differs); nothing changed' >&2; exit 3; fi; \
         chmod 755 {NEW_RUNTIME}; \
         if ! v=$(./{NEW_RUNTIME} --version 2>&1); then rm -f {NEW_RUNTIME}; \
         echo \"the new runtime does not run on this robot: $v\" >&2; exit 3; fi; \
         v=$(printf '%s\\n' \"$v\" | head -n 1); \
         case \"$v\" in 'epuck-runtime '*) ;; *) rm -f {NEW_RUNTIME}; \
         echo \"not an epuck-runtime (its --version says: $v); nothing changed\" >&2; exit 3;; esac; \
         sync 2>/dev/null || true; mv -f {NEW_RUNTIME} epuck-runtime; echo \"$v\"",
        quote(&runtime.cksum)
    );
    let version = remote(robot, &script, Some((&runtime.bytes, "uploading the runtime")), board, i).await?;
    Ok(version.lines().next().unwrap_or("").trim().to_string())
}

/// Uploads the controller of `payload` into the robot's directory `dir` (quoted) and moves it
/// into place once `epuck-runtime verify` finds it whole and of its checksum, keeping the one it
/// replaces as `controller.previous.gfsm`.
async fn upload_controller(
    robot: &RobotSpec,
    dir: &str,
    payload: &Payload,
    board: &RobotProgress,
    i: usize,
) -> Result<String, Failed> {
    let want = format!("checksum {:08x}", payload.checksum);
    // Whole (its cksum), then read by the robot's runtime: one of an earlier build refuses a
    // newer format, which is not a corruption (found by the fifteenth session's review).
    let script = format!(
        "set -e; cd {dir}; cat > {NEW_CONTROLLER}; \
         if [ \"$(cksum < {NEW_CONTROLLER})\" != {} ]; then rm -f {NEW_CONTROLLER}; \
         echo 'the controller arrived corrupted, nothing changed (cksum differs)' >&2; exit 3; fi; \
         if ! out=$(./epuck-runtime verify {NEW_CONTROLLER} 2>&1); then rm -f {NEW_CONTROLLER}; \
         case \"$out\" in *'newer than this build reads'*) \
         echo \"the robot's epuck-runtime is older than the controller's format, nothing changed ($out): flash with \
         --runtime to install this build's\" >&2; exit 3;; esac; \
         echo \"the robot's epuck-runtime refuses the controller, nothing changed: $out\" >&2; exit 3; fi; \
         case \"$out\" in *{}*) ;; *) rm -f {NEW_CONTROLLER}; \
         echo \"the controller arrived altered ($out), nothing changed\" >&2; exit 3;; esac; \
         if [ -e controller.gfsm ] && ! cmp -s controller.gfsm {NEW_CONTROLLER}; then \
         cp -p controller.gfsm {PREVIOUS_ON_ITS_WAY}; \
         mv -f {PREVIOUS_ON_ITS_WAY} controller.previous.gfsm; fi; \
         mv -f {NEW_CONTROLLER} controller.gfsm; sync 2>/dev/null || true; echo \"$out\"",
        quote(&cksum(&payload.controller)),
        quote(&want)
    );
    remote(robot, &script, Some((&payload.controller, "uploading the controller")), board, i).await
}

async fn rollback_one(robot: &RobotSpec, board: &RobotProgress, i: usize) -> Result<String, Failed> {
    let dir = quote(&robot.install_dir);
    board.set(i, "rolling back");
    let script = format!(
        "set -e; cd {dir}; \
         if [ ! -e controller.previous.gfsm ]; then echo 'no previous controller to roll back to' >&2; exit 3; fi; \
         if [ ! -e controller.gfsm ]; then echo 'no current controller (a broken install?): flash one' >&2; exit 3; fi; \
         if [ ! -x epuck-runtime ]; then echo 'no epuck-runtime installed to check the previous controller: flash with --runtime' >&2; exit 3; fi; \
         cp -p controller.previous.gfsm {ROLLBACK_PREVIOUS}; cp -p controller.gfsm {ROLLBACK_CURRENT}; \
         if ! out=$(./epuck-runtime verify {ROLLBACK_PREVIOUS} 2>&1); then rm -f {ROLLBACK_PREVIOUS} {ROLLBACK_CURRENT}; \
         echo \"the previous controller is damaged: $out\" >&2; exit 3; fi; \
         mv -f {ROLLBACK_PREVIOUS} controller.gfsm; mv -f {ROLLBACK_CURRENT} controller.previous.gfsm; \
         sync 2>/dev/null || true; echo \"$out\""
    );
    let out = remote(robot, &script, None, board, i).await?;
    Ok(match verified_checksum(&out) {
        Some(checksum) => format!("restored controller {checksum} (the replaced one is now the previous)"),
        None => "restored the previous controller, which the robot printed no checksum for (the replaced one is now \
                 the previous)"
            .into(),
    })
}

/// How to start a run.
#[derive(Debug, Clone)]
pub struct Start {
    /// When, ms since the Unix epoch.
    pub at_unix_ms: u64,
    /// `--duration`, seconds.
    pub duration_s: Option<f64>,
    /// `--seed`.
    pub seed: Option<u64>,
}

/// The shell script that runs `./epuck-runtime "$@"` on a robot and, on a robot with wheels
/// (`backend`), if the runtime dies by a signal it cannot catch (SIGKILL, the OOM killer), ends
/// with status 3 (its own stop could not be sent) or panics (status 101: its stop was tried, but
/// nothing says whether it was sent), stops the wheels the dsPIC would otherwise keep turning
/// (docs/robot.md), through the robot's own serial options (`stop_options`, shell quoted). It
/// exits with the runtime's status.
fn supervisor(backend: Backend, stop_options: &str) -> String {
    if !backend.has_hardware() {
        return "./epuck-runtime \"$@\"".to_string();
    }
    format!(
        "./epuck-runtime \"$@\"; c=$?; if [ $c -gt 128 ] || [ $c -eq 3 ] || [ $c -eq 101 ]; then \
         echo \"epuck-runtime ended with status $c, its wheels perhaps turning: stopping them\" >&2; \
         ./epuck-runtime stop-wheels{stop_options}; fi; exit $c"
    )
}

/// How long, in seconds from its start by the robot's clock, `swarm start` lets a runtime that
/// has written its status say it is starting (waking the base, which takes up to 2 s of waiting
/// for a quiet port and 12 tries of `--serial-wait`: 3.2 s by default, 122 s at its largest
/// wait); within [`STEP_TIMEOUT`].
/// Found by the twenty-first probe: a robot still waking its base was stopped after 3 s as one
/// that "wrote no status".
const STARTING_S: u32 = 130;
const _: () = assert!((STARTING_S as u64) < STEP_TIMEOUT.as_secs(), "the wait must end before ssh's");

/// How `swarm start`'s step begins its complaint of a runtime that failed or stopped before it
/// ran, followed by its status file's `message` as the file quotes it.
const ENDED_AT_ONCE: &str = "the runtime ended at once: ";

/// The shell command that prints that complaint from `status.toml`: `printf`, as `dash`'s
/// `echo` would turn the quoted message's `\n` into line breaks, of which only the last would
/// be told (found reviewing the change that reads the message back).
fn ended_line() -> String {
    format!("printf '%s%s\\n' '{ENDED_AT_ONCE}' \"$(sed -n 's/^message = //p' status.toml)\"")
}

/// [`ENDED_AT_ONCE`]'s message in words: the status file's quoted string (`\n` for a line break)
/// read back, its lines on one line, without the lines of carets and bars that point into a
/// quoted file.
fn status_message_in_words(Failed(text): Failed) -> Failed {
    let Some(quoted) = text.strip_prefix(ENDED_AT_ONCE) else { return Failed(text) };
    let Some(message) = toml_string(quoted) else { return Failed(text) };
    let lines: Vec<String> = message
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.chars().all(|c| matches!(c, '|' | '^' | ' ')))
        .map(crate::text::printable_line)
        .collect();
    if lines.is_empty() {
        return Failed(format!("{ENDED_AT_ONCE}(its status file gives no reason)"));
    }
    Failed(format!("{ENDED_AT_ONCE}{}", lines.join(" / ")))
}

async fn start_one(robot: &RobotSpec, start: &Start, board: &RobotProgress, i: usize) -> Result<String, Failed> {
    board.set(i, "starting");
    let out = remote(robot, &start_script(robot, start), None, board, i).await.map_err(status_message_in_words)?;
    started_row(&out, start, hal::host::unix_ms())
}

/// The script that starts `robot`'s runtime as `start` says, waits until it runs (or waits for
/// its start time), and prints the robot's clock (Unix seconds) and the runtime's pid (or
/// `finished`, for a run that ended before it was looked at).
fn start_script(robot: &RobotSpec, start: &Start) -> String {
    let dir = quote(&robot.install_dir);
    let mut args = format!(
        "run controller.gfsm --backend {} --id {} --start-at {} --status {}",
        robot.backend.name(),
        robot.id,
        start.at_unix_ms,
        quote("status.toml")
    );
    // Only the real robot has boards to calibrate (the runtime refuses the option otherwise).
    if robot.backend.has_hardware() {
        args.push_str(&format!(" --calibration {}", quote(&robot.calibration_dir)));
        args.push_str(&robot.board.run_options());
    }
    if let Some(d) = start.duration_s {
        args.push_str(&format!(" --duration {d}"));
    }
    if let Some(s) = start.seed {
        args.push_str(&format!(" --seed {s}"));
    }
    let supervisor = quote(&supervisor(robot.backend, &robot.board.serial_options()));
    let ended = ended_line();
    format!(
        "cd {dir} || exit 3; {ACTIVE}; \
         [ -e controller.gfsm ] || {{ echo 'no controller installed: run gianduja flash first' >&2; exit 3; }}; \
         [ -x epuck-runtime ] || {{ echo 'no epuck-runtime installed: flash with --runtime' >&2; exit 3; }}; \
         if active; then echo \"already running (pid $p): stop it first\" >&2; exit 4; fi; \
         rm -f status.toml; \
         if command -v setsid >/dev/null 2>&1; then d=setsid; else d=; fi; \
         $d nohup sh -c {supervisor} supervise {args} > run.log 2>&1 < /dev/null & \
         sup=$!; t0=$(date +%s); seen=; \
         while :; do \
           s=$(status_state); pid=$(status_pid); \
           case \"$s\" in \
             waiting|running) [ -n \"$pid\" ] && kill -0 \"$pid\" 2>/dev/null && break;; \
             starting) ;; \
             finished) pid=finished; break;; \
             failed|stopped) {ended} >&2; exit 5;; \
           esac; \
           if ! kill -0 $sup 2>/dev/null; then \
             if grep -q '^state = \"finished\"' status.toml 2>/dev/null; then pid=finished; break; fi; \
             printf '%s\\n' \"the runtime exited at once: $(tail -n 1 run.log)\" >&2; exit 5; \
           fi; \
           if [ -n \"$s\" ]; then seen=1; fi; \
           if [ -n \"$seen\" ]; then limit={STARTING_S}; else limit=3; fi; \
           if [ $(( $(date +%s) - t0 )) -gt $limit ]; then \
             kill -- -$sup 2>/dev/null || {{ for c in $(cat /proc/$sup/task/*/children); do kill $c; done; \
               kill $sup; [ -n \"$pid\" ] && kill \"$pid\"; }} 2>/dev/null; \
             if [ $limit = 3 ]; then echo 'the runtime wrote no status in 3 s: stopped it' >&2; \
             else echo 'the runtime was still starting (waking the base) after {STARTING_S} s: stopped it' >&2; fi; \
             exit 5; \
           fi; \
           sleep 0.1 2>/dev/null || sleep 1; \
         done; \
         date +%s; echo $pid"
    )
}

/// The row of a started robot from what [`start_script`] printed (`out`), `now_ms` this
/// machine's clock.
fn started_row(out: &str, start: &Start, now_ms: u64) -> Result<String, Failed> {
    let mut lines = out.lines();
    let clock: Option<i64> = lines.next().and_then(|l| l.trim().parse().ok());
    let pid = lines.next().unwrap_or("").trim().to_string();
    if pid == "finished" {
        return Ok("ran its whole duration already (it started on arrival; status: finished)".into());
    }
    if pid.is_empty() || !pid.bytes().all(|b| b.is_ascii_digit()) {
        return Err(Failed(format!("the robot started the runtime but named no process id ({pid:?})")));
    }
    let mut text = if now_ms > start.at_unix_ms {
        format!(
            "pid {pid}, reached {} ms after the start time: it started on arrival (give more time with --in)",
            now_ms - start.at_unix_ms
        )
    } else {
        format!("pid {pid}, starts at {}", start.at_unix_ms)
    };
    if let Some(remote_s) = clock {
        let local_s = (now_ms / 1000) as i64;
        // Any number the robot printed (a robot without a clock battery boots in 1970: a
        // difference of decades is said as any other).
        match remote_s.checked_sub(local_s) {
            Some(offset) if offset.unsigned_abs() > 2 => text.push_str(&format!(
                "; WARNING: its clock is {offset:+} s off this machine's: it will start that much off (sync it with NTP)"
            )),
            Some(_) => {}
            None => text.push_str(&format!("; WARNING: its clock reads {remote_s}, no time (sync it with NTP)")),
        }
    }
    Ok(text)
}

async fn stop_one(robot: &RobotSpec, board: &RobotProgress, i: usize) -> Result<String, Failed> {
    let dir = quote(&robot.install_dir);
    board.set(i, "stopping");
    let script = format!(
        "cd {dir} || exit 3; {ACTIVE}; \
         if ! active; then echo 'not running'; exit 0; fi; \
         kill -TERM \"$p\"; i=0; \
         while kill -0 \"$p\" 2>/dev/null; do i=$((i+1)); \
         if [ $i -gt 50 ]; then echo \"pid $p did not stop after SIGTERM (50 checks); it may still be driving\" >&2; exit 6; fi; \
         sleep 0.1 2>/dev/null || sleep 1; done; \
         sed -n 's/^message = //p' status.toml"
    );
    let out = remote(robot, &script, None, board, i).await?;
    Ok(if out.trim() == "not running" { "was not running".into() } else { stopped(&out) })
}

/// The row of a stopped robot, from the `message` values of its status file (`sed`'s output):
/// the first only, decoded as the TOML string it is, on one line (one robot, one row).
fn stopped(messages: &str) -> String {
    let line = messages.trim().lines().next().unwrap_or_default();
    let message = toml_string(line).unwrap_or_else(|| line.to_string());
    format!("stopped: {}", printable_line(&message))
}

/// The string a status file's `message = "..."` line quotes (`quoted`, what follows `= `),
/// decoded as TOML decodes it; `None` if it is not one TOML string.
fn toml_string(quoted: &str) -> Option<String> {
    let mut table = toml::from_str::<toml::Table>(&format!("message = {quoted}")).ok()?;
    match table.remove("message") {
        Some(toml::Value::String(message)) => Some(message),
        _ => None,
    }
}

async fn status_one(robot: &RobotSpec, board: &RobotProgress, i: usize) -> Result<String, Failed> {
    let dir = quote(&robot.install_dir);
    board.set(i, "asking");
    let script = format!(
        "cd {dir} 2>/dev/null || {{ echo 'nothing installed'; exit 0; }}; {ACTIVE}; \
         if [ -e controller.gfsm ] && [ -x epuck-runtime ]; then \
         ./epuck-runtime verify controller.gfsm 2>/dev/null | grep '^ok:' || echo 'a damaged controller'; \
         else echo 'no controller installed'; fi; \
         if active; then echo alive; else echo dead; fi; \
         cat status.toml 2>/dev/null || true"
    );
    let out = remote(robot, &script, None, board, i).await?;
    let mut lines = out.lines();
    let installed = lines.next().unwrap_or("").trim().to_string();
    if installed == "nothing installed" {
        return Ok(installed);
    }
    let installed = verified_checksum(&installed).map_or(installed.clone(), |c| format!("installed {c}"));
    let alive = lines.next().is_some_and(|l| l.trim() == "alive");
    let status: String = lines.collect::<Vec<_>>().join("\n");
    if status.trim().is_empty() {
        return Ok(format!("{installed}; never run"));
    }
    status_line(&installed, alive, &status)
}

/// The row of a robot that has a status file (its text `status`), the controller `installed`,
/// its process `alive` or not.
fn status_line(installed: &str, alive: bool, status: &str) -> Result<String, Failed> {
    let table: toml::Table = toml::from_str(status)
        .map_err(|e| Failed(printable_line(&format!("unreadable status file: {}", e.message()))))?;
    // TOML escapes (`\u001b`) decode to control characters: make the values printable too.
    let get = |k: &str| {
        printable_line(&table.get(k).map(|v| v.as_str().map_or(v.to_string(), str::to_string)).unwrap_or_default())
    };
    let state = get("state");
    // The states `ACTIVE` counts as a live run (a runtime killed while waking the base is one).
    let shown = if !alive && LIVE_STATES.contains(&state.as_str()) {
        format!("{state} in the status file but its process is gone (killed?)")
    } else {
        state
    };
    let mut text = format!("{installed}; {shown}: {} {} at step {}", get("method"), get("checksum"), get("step"));
    // A number, written by the runtime; anything else is shown as text, never as markup.
    match table.get("pfsm_state") {
        Some(toml::Value::Integer(p)) => text.push_str(&format!(", state S{p}")),
        Some(_) => text.push_str(&format!(", state `{}`", get("pfsm_state"))),
        None => {}
    }
    if table.get("battery_low") == Some(&toml::Value::Boolean(true)) {
        text.push_str(", battery LOW");
    }
    let message = get("message");
    if !message.is_empty() {
        text.push_str(&format!(" ({message})"));
    }
    Ok(text)
}

/// An operation on every robot.
#[derive(Debug, Clone)]
pub enum Operation {
    /// Install a controller (and the runtime).
    Flash(Arc<Payload>),
    /// Restore the previous controller.
    Rollback,
    /// Start the runtime.
    Start(Start),
    /// Stop it.
    Stop,
    /// Report what runs.
    Status,
}

/// Runs `operation` on every robot, at most `jobs` at once, and returns one row per robot in
/// their order. A robot's failure never touches the others.
pub async fn run_all(robots: &[RobotSpec], operation: Operation, jobs: usize, board: Arc<RobotProgress>) -> Vec<Row> {
    let permits = Arc::new(tokio::sync::Semaphore::new(jobs.max(1)));
    let mut tasks = tokio::task::JoinSet::new();
    // Which robot each task works on, for a task that panics (its row says so).
    let mut robot_of = std::collections::HashMap::new();
    for (i, robot) in robots.iter().cloned().enumerate() {
        let (permits, board, operation) = (permits.clone(), board.clone(), operation.clone());
        let task = tasks.spawn(async move {
            let _permit = permits.acquire_owned().await.expect("semaphore open");
            let result = match &operation {
                Operation::Flash(p) => flash_one(&robot, p, &board, i).await,
                Operation::Rollback => rollback_one(&robot, &board, i).await,
                Operation::Start(s) => start_one(&robot, s, &board, i).await,
                Operation::Stop => stop_one(&robot, &board, i).await,
                Operation::Status => status_one(&robot, &board, i).await,
            };
            board.finish(i, result.is_ok());
            let (ok, text) = match result {
                Ok(t) => (true, t),
                Err(Failed(t)) => (false, t),
            };
            (i, Row { robot: robot.name.clone(), ok, text })
        });
        robot_of.insert(task.id(), i);
    }
    let mut rows: Vec<Option<Row>> = vec![None; robots.len()];
    while let Some(done) = tasks.join_next().await {
        match done {
            Ok((i, row)) => rows[i] = Some(row),
            Err(e) => {
                let text = format!("internal error, the robot's state unknown: {e}");
                match robot_of.get(&e.id()) {
                    Some(&i) => rows[i] = Some(Row { robot: robots[i].name.clone(), ok: false, text }),
                    None => tracing::error!("{text}"),
                }
            }
        }
    }
    rows.into_iter()
        .zip(robots)
        .map(|(r, robot)| r.unwrap_or_else(|| Row { robot: robot.name.clone(), ok: false, text: "task lost".into() }))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shell_passes_a_runtime_s_message_on_as_its_status_file_quotes_it() {
        // Through the robots' `sh` (dash on Debian, whose `echo` expands `\n`), then read back.
        let dir = std::env::temp_dir().join(format!("gianduja-ended-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let quoted = r#""calibration file /c/light.toml: line 1\n  |\n1 | base = [0, 0\ninvalid \\ array""#;
        std::fs::write(dir.join("status.toml"), format!("state = \"failed\"\nmessage = {quoted}\n")).unwrap();
        let out = std::process::Command::new("sh")
            .arg("-c")
            .arg(format!("cd '{}' && {} >&2", dir.display(), ended_line()))
            .output()
            .unwrap();
        let Failed(told) = status_message_in_words(Failed(last_complaint(&out.stderr)));
        assert_eq!(
            told,
            r#"the runtime ended at once: calibration file /c/light.toml: line 1 / 1 | base = [0, 0 / invalid \ array"#
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_runtime_s_message_of_several_lines_is_told_on_one_line_in_words() {
        // As the status file quotes a calibration file's parse error, and the shell passes it on.
        let quoted = r#""calibration file /c/light.toml: TOML parse error at line 1, column 13\n  |\n1 | base = [0, 0\n  |             ^\ninvalid array\nexpected `]`\n""#;
        let Failed(told) = status_message_in_words(Failed(format!("{ENDED_AT_ONCE}{quoted}")));
        assert_eq!(
            told,
            "the runtime ended at once: calibration file /c/light.toml: TOML parse error at line 1, column 13 \
             / 1 | base = [0, 0 / invalid array / expected `]`"
        );
        // Quotes and escapes in the message read back; what acts on a terminal stays escaped.
        let Failed(told) = status_message_in_words(Failed(format!(r#"{ENDED_AT_ONCE}"a \"b\" c:\\d \u001b[2J""#)));
        assert_eq!(told, r#"the runtime ended at once: a "b" c:\d \u{1b}[2J"#);
        // Anything else, or a message that is not a quoted string, as it came.
        assert_eq!(
            status_message_in_words(Failed(format!("{ENDED_AT_ONCE}\"\""))).0,
            "the runtime ended at once: (its status file gives no reason)"
        );
        for other in ["ssh: connection refused", "the runtime ended at once: \"cut", "the runtime ended at once: 3"] {
            assert_eq!(status_message_in_words(Failed(other.into())).0, other);
        }
    }

    #[test]
    fn the_supervisor_stops_the_wheels_when_the_runtime_is_killed() {
        use std::os::unix::fs::PermissionsExt;
        let dir = std::env::temp_dir().join(format!("gianduja-supervisor-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // A stand-in runtime: `stop-wheels` leaves a mark; `run` dies by SIGKILL, `lost` fails
        // without its stop (status 3), `fail` fails with its wheels stopped, `ok` exits 0.
        let fake = dir.join("epuck-runtime");
        std::fs::write(
            &fake,
            "#!/bin/sh\ncase \"$1\" in stop-wheels) echo \"$@\" > wheels;; run) kill -9 $$;; lost) exit 3;; bug) exit 101;; fail) exit 1;; *) exit 0;; esac\n",
        )
        .unwrap();
        std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
        let supervise = |backend: Backend, command: &str| {
            let _ = std::fs::remove_file(dir.join("wheels"));
            let status = std::process::Command::new("sh")
                .current_dir(&dir)
                .args(["-c", &supervisor(backend, " --serial /dev/ttyUSB0"), "supervise", command])
                .stderr(std::process::Stdio::null())
                .status()
                .unwrap();
            (status.code(), dir.join("wheels").exists())
        };
        assert_eq!(supervise(Backend::Epuck, "run"), (Some(137), true), "killed on a real robot: wheels stopped");
        // Through the robot's own serial port (the robots file's `serial`).
        assert_eq!(std::fs::read_to_string(dir.join("wheels")).unwrap(), "stop-wheels --serial /dev/ttyUSB0\n");
        assert_eq!(supervise(Backend::Null, "run"), (Some(137), false), "no wheels to stop without a base");
        assert_eq!(supervise(Backend::Epuck, "ok"), (Some(0), false), "a clean exit stopped them itself");
        assert_eq!(supervise(Backend::Epuck, "lost"), (Some(3), true), "its own stop was not sent");
        assert_eq!(supervise(Backend::Epuck, "bug"), (Some(101), true), "a panic: its stop may not have been sent");
        assert_eq!(supervise(Backend::Epuck, "fail"), (Some(1), false), "a failure that stopped them");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_status_row_says_what_runs_and_a_low_battery() {
        let status = "pid = 12\nrobot = 7\nmethod = \"gianduja\"\nchecksum = \"1a2b3c4d\"\nstate = \"running\"\nstep = 40\npfsm_state = 1\nmessage = \"\"\n";
        let row = status_line("installed 1a2b3c4d", true, status).unwrap();
        assert_eq!(row, "installed 1a2b3c4d; running: gianduja 1a2b3c4d at step 40, state S1");
        let low = status.replace("step = 40\n", "step = 40\nbattery_low = true\n");
        assert!(status_line("installed 1a2b3c4d", true, &low).unwrap().ends_with("state S1, battery LOW"));
        let gone = status_line("installed 1a2b3c4d", false, status).unwrap();
        assert!(gone.contains("running in the status file but its process is gone"), "{gone}");
    }

    #[test]
    fn a_started_robot_s_row_says_its_pid_and_a_clock_off() {
        let start = Start { at_unix_ms: 1_000_000_000_000, duration_s: None, seed: None };
        let before = start.at_unix_ms - 5_000;
        assert_eq!(started_row("999999995\n42\n", &start, before).unwrap(), "pid 42, starts at 1000000000000");
        let late = started_row("1000000001\n42\n", &start, start.at_unix_ms + 1_500).unwrap();
        assert!(late.starts_with("pid 42, reached 1500 ms after the start time"), "{late}");
        let off = started_row("0\n42\n", &start, before).unwrap();
        assert!(
            off.ends_with(
                "its clock is -999999995 s off this machine's: it will start that much off (sync it with NTP)"
            ),
            "{off}"
        );
        let absurd = started_row(&format!("{}\n42\n", i64::MIN), &start, before).unwrap();
        assert!(absurd.contains(&format!("its clock reads {}, no time", i64::MIN)), "{absurd}");
        assert_eq!(started_row("1\nfinished\n", &start, before).unwrap().split(' ').next(), Some("ran"));
        assert!(started_row("1\n\n", &start, before).unwrap_err().0.contains("named no process id"));
    }

    #[test]
    fn the_shell_and_the_status_row_count_the_same_states_as_a_live_run() {
        assert!(ACTIVE.contains(&format!("case \"$s\" in {}) ;;", LIVE_STATES.join("|"))), "{ACTIVE}");
        let starting = "pid = 7\nstate = \"starting\"\nmethod = \"gianduja\"\nchecksum = \"1a2b3c4d\"\nstep = 0\n";
        let gone = status_line("installed 1a2b3c4d", false, starting).unwrap();
        assert!(gone.contains("starting in the status file but its process is gone"), "{gone}");
    }

    #[test]
    fn a_step_is_done_only_when_its_marker_is_its_last_line() {
        let begun = |said: &[u8]| [&b"\ngianduja-step-begin\n"[..], said].concat();
        assert_eq!(step_output(&begun(b"checksum 1a2b3c4d\n\ngianduja-step-done\n")), Ok("checksum 1a2b3c4d\n".into()));
        assert_eq!(step_output(&begun(b"no newline\ngianduja-step-done\n")), Ok("no newline".into()));
        assert_eq!(
            step_output(&begun(b"caf\xe9\ngianduja-step-done\n")),
            Ok("caf\u{fffd}".into()),
            "Latin-1 from a login script"
        );
        // What a login script prints before the step is not its answer.
        let greeted = [&b"Welcome to the e-puck\nalive\n"[..], &begun(b"alive\n\ngianduja-step-done\n")].concat();
        assert_eq!(step_output(&greeted), Ok("alive\n".into()));
        let unended = [&b"Welcome"[..], &begun(b"alive\n\ngianduja-step-done\n")].concat();
        assert_eq!(step_output(&unended), Ok("alive\n".into()), "a greeting without a line break");
        // Nothing ran, the marker echoed inside other text, or a step printing without end.
        let no_begin = b"alive\n\ngianduja-step-done\n".to_vec();
        for refused in [
            &b""[..],
            &begun(b"gianduja-step-done; ls\n"),
            &begun(b"\ngianduja-step-done\nmore\n"),
            &no_begin,
            b"\nx gianduja-step-begin\nalive\n\ngianduja-step-done\n",
        ] {
            assert!(step_output(refused).unwrap_err().0.contains("without running the step"), "{refused:?}");
        }
        let long = vec![b'x'; KEPT_BYTES];
        assert!(step_output(&long).unwrap_err().0.contains("more than 65536 bytes"));
    }

    #[test]
    fn a_failure_is_its_last_line_without_ssh_line_ends() {
        // Regression: the CR of ssh's CR LF was escaped before the line was trimmed, and the
        // tables showed "Connection refused\r".
        let said = b"ssh: connect to host 127.0.0.1 port 22: Connection refused\r\n";
        assert_eq!(last_complaint(said), "ssh: connect to host 127.0.0.1 port 22: Connection refused");
        let said = b"real trouble \x1b[31m\r\n@@@@ WARNING @@@@\r\nWarning: Permanently added 'x'\r\n\r\n";
        assert_eq!(last_complaint(said), "real trouble \\u{1b}[31m");
        assert_eq!(last_complaint(b""), "");
    }

    #[test]
    fn cksum_is_posix_cksum() {
        // Values from coreutils' `cksum`.
        assert_eq!(cksum(b""), "4294967295 0");
        assert_eq!(cksum(b"abc"), "1219131554 3");
        assert_eq!(cksum(b"123456789"), "930766865 9");
        assert_eq!(cksum(&[0u8; 1000]), "2610763910 1000");
    }

    #[test]
    fn a_checksum_is_read_only_where_the_robot_printed_eight_hex_digits() {
        assert_eq!(verified_checksum("ok: c.gfsm chocolate PFSM checksum 8e0cef65\n"), Some("8e0cef65"));
        // Anything else, a character cut at byte 8 among it, is no checksum (and no panic).
        for out in ["ok: checksum a\u{e9}\u{e9}\u{e9}\u{e9}", "ok: checksum 12", "ok: checksum 8e0cef6z", "ok: no sum"]
        {
            assert_eq!(verified_checksum(out), None, "{out}");
        }
    }

    #[test]
    fn a_stopped_robot_is_one_row_whatever_its_status_file_says() {
        assert_eq!(stopped("\"stopped after 1200 steps\"\n"), "stopped: stopped after 1200 steps");
        let forged = "\"ok\"\nepuck99  stopped: FORGED ROW\n";
        assert_eq!(stopped(forged), "stopped: ok");
        assert_eq!(stopped("\"a\\u001b[2Jb\"\n"), "stopped: a\\u{1b}[2Jb", "a TOML escape decoded, then shown");
        assert_eq!(stopped("not toml\tat all\n"), "stopped: not toml\\tat all");
    }

    #[test]
    fn tables_align_and_mark_failures() {
        let rows = [
            Row { robot: "epuck01".into(), ok: true, text: "installed".into() },
            Row { robot: "b".into(), ok: false, text: "ssh: Connection refused".into() },
        ];
        assert_eq!(table(&rows), "robot    result\nepuck01  installed\nb        FAILED: ssh: Connection refused\n");
        // Found by a hostile-input probe: a robot's megabytes of output made one row of them.
        let long = [Row { robot: "b".into(), ok: false, text: "é".repeat(5000) }];
        let row = table(&long).lines().nth(1).unwrap().to_string();
        assert!(row.ends_with(" … (cut)") && row.chars().count() < crate::text::LINE_CHARS + 30, "{row}");
    }

    #[test]
    fn a_remote_step_keeps_the_start_of_its_output_and_the_end_of_its_errors() {
        let output: Vec<u8> = (0..KEPT_BYTES * 3).map(|i| (i % 251) as u8).collect();
        let runtime = tokio::runtime::Builder::new_current_thread().build().unwrap();
        let first = runtime.block_on(kept(&output[..], Keep::First));
        let last = runtime.block_on(kept(&output[..], Keep::Last));
        assert_eq!(first, output[..KEPT_BYTES]);
        assert_eq!(last, output[output.len() - KEPT_BYTES..]);
        assert_eq!(runtime.block_on(kept(&b"short"[..], Keep::Last)), b"short");
    }
}

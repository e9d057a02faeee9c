//! `epuck-runtime` as a process on an emulated dsPIC base (a pseudo-terminal): a signal, a
//! stalled link, a garbled frame or a missing base end the process with the wheels stopped, the
//! base reset, a clear message and the right exit status; the start time and the status file.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use gianduja_tests::emulator::{Dspic, Link, garbage, pty};
use hal::Readings;
use hal::epuck::base::{ActuatorFrame, NORMAL, RESET, SensorFrame};
use hal::epuck::calibration::Calibration;
use serialport::TTYPort;

/// The `epuck-runtime` under test: this build's, or the one `EPUCK_RUNTIME_UNDER_TEST` names (to
/// check that these tests catch the defects of an older build).
fn bin() -> std::ffi::OsString {
    std::env::var_os("EPUCK_RUNTIME_UNDER_TEST").unwrap_or_else(|| env!("CARGO_BIN_EXE_epuck-runtime").into())
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("epuck-runtime-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Chocolate, one state: exploration. It reads only the proximity sensors and sends nothing,
/// so it runs on a bare e-puck (`--i2c none`).
fn explorer(dir: &Path) -> String {
    let path = dir.join("explore.automode");
    std::fs::write(&path, "# method: chocolate\n--nstates 1 --s0 0 --rwm0 5\n").unwrap();
    path.display().to_string()
}

/// `run CONTROLLER --backend epuck --serial SERIAL --i2c none --id ID --calibration DIR`: a bare
/// e-puck on an emulated base.
///
/// `--serial-wait 0.5`: while waking the base up, the robot sends a byte and waits this long for
/// an answer before it sends the next. A real dsPIC answers within milliseconds; the emulated base
/// is a thread that a loaded machine can hold back beyond the default 0.1 s, and one byte too
/// many leaves it a byte out of step (tests/tests/real_backend.rs had that flake).
fn bare_epuck<'a>(controller: &'a str, serial: &'a str, id: &'a str, calibration: &'a Path) -> Vec<&'a str> {
    let calibration = calibration.to_str().unwrap();
    vec![
        "run",
        controller,
        "--backend",
        "epuck",
        "--serial",
        serial,
        "--i2c",
        "none",
        "--id",
        id,
        "--calibration",
        calibration,
        "--serial-wait",
        "0.5",
    ]
}

fn spawn(args: &[&str]) -> Child {
    Command::new(bin()).args(args).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap()
}

fn finish(child: Child) -> (Output, Duration) {
    let started = Instant::now();
    let out = child.wait_with_output().unwrap();
    (out, started.elapsed())
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// A base that answers `frames` exchanges with a wall ahead, then does `then`, then answers on
/// if `serve_on`; returns the frames it received.
fn base(master: TTYPort, frames: usize, then: impl FnOnce(&mut Dspic<TTYPort>), serve_on: bool) -> Vec<ActuatorFrame> {
    base_with_battery(master, frames, then, serve_on, 1)
}

/// [`base`], its frames' battery flag `battery_ok` (0: low).
fn base_with_battery(
    master: TTYPort,
    frames: usize,
    then: impl FnOnce(&mut Dspic<TTYPort>),
    serve_on: bool,
    battery_ok: u16,
) -> Vec<ActuatorFrame> {
    let mut dspic = Dspic::new(master);
    dspic.handshake(Duration::from_secs(10)).expect("the wake-up");
    let readings = Readings { proximity: [0.4, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.4], ..Readings::default() };
    let frame = SensorFrame {
        proximity: Calibration::default().proximity_raw(&readings.proximity),
        battery_ok,
        ..SensorFrame::default()
    };
    let mut then = Some(then);
    for k in 0.. {
        if k == frames {
            (then.take().expect("once"))(&mut dspic);
            if !serve_on {
                break;
            }
        }
        dspic.send_frame(&frame);
        match dspic.receive(Duration::from_secs(5)) {
            Ok(f) if f.reset == RESET => return dspic.received,
            Ok(_) => {}
            Err(Link::Closed) => return dspic.received,
            Err(e) => panic!("the process went quiet: {e:?}"),
        }
    }
    dspic.drain(Duration::from_millis(800));
    dspic.received
}

fn assert_stopped_and_reset(frames: &[ActuatorFrame]) {
    let n = frames.len();
    assert!(n >= 2, "{frames:?}");
    assert_eq!((frames[n - 2].left_steps_s, frames[n - 2].right_steps_s, frames[n - 2].reset), (0, 0, NORMAL));
    assert_eq!(frames[n - 1], ActuatorFrame::RESET);
    assert!(frames[..n - 2].iter().all(|f| f.reset == NORMAL));
}

fn status(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap()
}

/// Runs the explorer as robot 4 on a bare e-puck with a status file, against a base whose
/// frames say `battery_ok`, and SIGTERMs it after 30 frames, as `kill` or a swarm tool would.
/// Returns its output, the frames the base received and the status file's text.
fn signalled_run(name: &str, battery_ok: u16) -> (Output, Vec<ActuatorFrame>, String, String) {
    let dir = temp_dir(name);
    let controller = explorer(&dir);
    let status_file = dir.join("status.toml");
    let (master, _keep, path) = pty();
    let child =
        spawn(&[bare_epuck(&controller, &path, "4", &dir), vec!["--status", status_file.to_str().unwrap()]].concat());
    let pid = child.id().to_string();
    let sigterm =
        |_: &mut Dspic<TTYPort>| assert!(Command::new("kill").args(["-TERM", &pid]).status().unwrap().success());
    let frames = base_with_battery(master, 30, sigterm, true, battery_ok);
    let (out, _) = finish(child);
    let verify = Command::new(bin()).args(["verify", &controller]).output().unwrap();
    let checksum = text(&verify.stdout).split("checksum ").nth(1).unwrap()[..8].to_string();
    let status = status(&status_file);
    std::fs::remove_dir_all(&dir).unwrap();
    (out, frames, status, checksum)
}

#[test]
fn a_signal_stops_the_wheels_resets_the_base_and_records_the_end() {
    let (out, frames, s, checksum) = signalled_run("signal", 1);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(text(&out.stdout).contains("robot 4: stopped by a signal"), "{}", text(&out.stdout));
    assert!(text(&out.stderr).contains("uncalibrated defaults"), "{}", text(&out.stderr));
    assert_stopped_and_reset(&frames);
    // The explorer drove before the signal.
    assert!(frames.iter().any(|f| f.left_steps_s != f.right_steps_s || f.left_steps_s > 0));
    assert!(
        s.contains("robot = 4\n") && s.contains("state = \"stopped\"") && s.contains("method = \"chocolate\""),
        "{s}"
    );
    assert!(s.contains(&format!("checksum = \"{checksum}\"")), "{s}");
    assert!(!s.contains("battery_low"), "{s}");
}

#[test]
fn a_low_battery_is_said_once_and_kept_in_the_status() {
    // Found by a review: the base's battery flag was read only by the self-test, so a flat
    // battery's stalls looked like faults of the boards.
    let (out, frames, s, _) = signalled_run("battery", 0);
    let e = text(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{e}");
    assert_eq!(e.matches("reports a low battery").count(), 1, "{e}");
    assert!(s.contains("battery_low = true"), "{s}");
    assert_stopped_and_reset(&frames);
}

#[test]
fn a_stalled_link_fails_the_process_with_the_wheels_stopped() {
    let dir = temp_dir("stall");
    let controller = explorer(&dir);
    let status_file = dir.join("status.toml");
    let (master, _keep, path) = pty();
    let child =
        spawn(&[bare_epuck(&controller, &path, "2", &dir), vec!["--status", status_file.to_str().unwrap()]].concat());
    let frames = base(master, 12, |_| {}, false);
    let (out, waited) = finish(child);
    let e = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{e}");
    assert!(e.contains("robot 2: step 13: the dsPIC base sent 0 of 72 bytes"), "{e}");
    assert!(e.contains("the serial link stalled; wheels stopped"), "{e}");
    assert!(waited < Duration::from_secs(5), "{waited:?}");
    assert_stopped_and_reset(&frames);
    assert!(status(&status_file).contains("state = \"failed\""));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_garbled_first_frame_fails_at_once_and_resets_the_base() {
    let dir = temp_dir("garbled");
    let controller = explorer(&dir);
    let (master, _keep, path) = pty();
    let child = spawn(&bare_epuck(&controller, &path, "1", &dir));
    let frames = base(master, 0, |dspic| dspic.send(&garbage(3)), false);
    let (out, _) = finish(child);
    let e = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{e}");
    assert!(e.contains("garbled sensor frame from the dsPIC base") && e.contains(&format!("(on {path})")), "{e}");
    assert_eq!(frames, [ActuatorFrame::RESET]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_signal_while_waking_a_silent_base_ends_the_wait() {
    let dir = temp_dir("wake-signal");
    let controller = explorer(&dir);
    // Found by a hostile-input probe: with a second per byte, a silent base held the process
    // 12 s after SIGTERM (`gianduja swarm stop` gives up after 5).
    let (_master, _keep, path) = pty();
    let status_file = dir.join("status.toml");
    let mut args = bare_epuck(&controller, &path, "1", &dir);
    *args.last_mut().unwrap() = "1";
    args.extend(["--status", status_file.to_str().unwrap()]);
    let child = spawn(&args);
    std::thread::sleep(Duration::from_millis(1500));
    let stopped_at = Instant::now();
    assert!(Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap().success());
    let out = child.wait_with_output().unwrap();
    let e = text(&out.stderr);
    assert!(stopped_at.elapsed() < Duration::from_secs(4), "{:?} after SIGTERM: {e}", stopped_at.elapsed());
    assert!(out.status.success(), "a stop, as one before the start time: {e}");
    assert!(text(&out.stdout).contains("robot 1: stopped by a signal while waking the base up"), "{out:?}");
    assert!(status(&status_file).contains("state = \"stopped\""), "stopped, not failed");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_missing_base_or_bus_is_reported_clearly() {
    let dir = temp_dir("missing");
    let controller = explorer(&dir);
    // Nobody on the serial port: 12 zero bytes, enough to wake any base, go unanswered.
    let (mut master, _keep, path) = pty();
    let (out, _) = finish(spawn(&bare_epuck(&controller, &path, "1", &dir)));
    let e = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{e}");
    assert!(e.contains("the dsPIC base does not answer") && e.contains("Is the robot switched on"), "{e}");
    let mut sent = Vec::new();
    let mut buf = [0u8; 64];
    while let Ok(n) = master.read(&mut buf) {
        if n == 0 {
            break;
        }
        sent.extend_from_slice(&buf[..n]);
    }
    assert_eq!(sent.len(), 12 + 12, "12 zero bytes one at a time, then the reset frame");
    assert_eq!(&sent[..12], &[0; 12]);
    assert_eq!(sent[sent.len() - 12..], ActuatorFrame::RESET.encode());
    // No such serial port, no such bus.
    let out = Command::new(bin())
        .args(["run", &controller, "--backend", "epuck", "--serial", "/dev/ttyNOPE", "--id", "1"])
        .output()
        .unwrap();
    let e = text(&out.stderr);
    assert!(out.status.code() == Some(1) && e.contains("cannot open the serial port /dev/ttyNOPE"), "{e}");
    let (_m, _keep, path) = pty();
    let out = Command::new(bin())
        .args(["run", &controller, "--backend", "epuck", "--serial", &path, "--i2c", "/dev/i2c-99", "--id", "1"])
        .output()
        .unwrap();
    let e = text(&out.stderr);
    assert!(out.status.code() == Some(1) && e.contains("cannot open the I2C bus /dev/i2c-99"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_simulator_address_that_cannot_be_is_bad_usage() {
    // Found by the sixteenth probe: such an address was tried, and failed with exit 1.
    let dir = temp_dir("sim-address");
    let controller = explorer(&dir);
    for (address, why) in [
        ("127.0.0.1:99999", "the port is not a number from 1 to 65535"),
        ("localhost:0", "the port is not a number from 1 to 65535"),
        ("", "no port"),
        (":8000", "no host"),
    ] {
        let out =
            Command::new(bin()).args(["run", &controller, "--backend", &format!("sim={address}")]).output().unwrap();
        let e = text(&out.stderr);
        assert!(out.status.code() == Some(2) && e.contains(why) && e.contains("expected HOST:PORT"), "{address}: {e}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_version_takes_nothing_else_and_option_values_are_not_empty() {
    // Found by the nineteenth probe: the version took a whole run after it and exited 0, and an
    // empty file name failed only when opened, with a blank name.
    let dir = temp_dir("robot-version");
    let controller = explorer(&dir);
    let run = |args: &[&str]| Command::new(bin()).args(args).output().unwrap();
    for (args, needle) in [
        (&["--version", "run", &controller, "--backend", "epuck"][..], "unexpected argument `run`: --version takes"),
        (&["--version", "--backend", "null"][..], "--backend does not apply to --version"),
        (&["run", &controller, "--backend", "null", "--status", ""][..], "--status is empty"),
        (&["run", &controller, "--backend", "null", "--steps", ""][..], "--steps is empty"),
        // Found by the twentieth probe: a bare `run` asked for --backend only.
        (&["run"][..], "run needs a controller FILE and --backend (epuck"),
        (&["run", &controller][..], "run needs --backend (epuck"),
        // Found by the twenty-first probe: the next option was taken for the step log's name.
        (
            &["run", &controller, "--backend", "null", "--steps", "--duration", "1"][..],
            "--steps needs a value, and `--duration` looks like an option",
        ),
        (&["stop-wheels", "--serial", "--serial-wait", "0.03"][..], "--serial needs a value, and `--serial-wait`"),
        (
            &["run", &controller, "--backend", "null", "--status", "-v"][..],
            "--status needs a value, and `-v` looks like an option",
        ),
    ] {
        let out = run(args);
        let e = text(&out.stderr);
        assert!(out.status.code() == Some(2) && e.contains(needle), "{args:?}: {e}");
    }
    assert!(run(&["--version"]).status.success());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_start_time_a_day_or_more_from_now_is_refused() {
    let dir = temp_dir("start-at");
    let controller = dir.join("c.automode");
    std::fs::write(&controller, "# method: chocolate\n--nstates 1 --s0 1\n").unwrap();
    let run = |at: &str| {
        Command::new(bin())
            .args(["run", controller.to_str().unwrap(), "--backend", "null", "--start-at", at])
            .output()
            .unwrap()
    };
    let out = run("1765600000000000");
    let e = text(&out.stderr);
    assert!(out.status.code() == Some(2) && e.contains("more than 24 hours away") && e.contains("milliseconds"), "{e}");
    // And as far the other way (the twenty-fifth probe: 25 years ago ran at once).
    let out = run("1000000000001");
    let e = text(&out.stderr);
    assert!(out.status.code() == Some(2) && e.contains("is more than 24 hours ago") && e.contains("NTP"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_runs_are_refused_before_touching_the_robot() {
    let dir = temp_dir("refused");
    let floor = dir.join("floor.automode");
    std::fs::write(
        &floor,
        "# method: chocolate\n--nstates 2 --s0 0 --rwm0 5 --n0 1 --n0x0 0 --c0x0 0 --p0x0 0.5 --s1 2\n",
    )
    .unwrap();
    let (_m, _keep, path) = pty();
    let run = |args: &[&str]| Command::new(bin()).args(args).output().unwrap();
    let out =
        run(&["run", floor.to_str().unwrap(), "--backend", "epuck", "--serial", &path, "--i2c", "none", "--id", "1"]);
    let e = text(&out.stderr);
    assert!(out.status.code() == Some(2) && e.contains("--i2c none: this controller reads the ground sensors"), "{e}");
    let controller = explorer(&dir);
    if hal::host::hostname().and_then(|h| hal::host::id_from_hostname(&h)).is_none() {
        let out = run(&["run", &controller, "--backend", "epuck", "--serial", &path]);
        let e = text(&out.stderr);
        assert!(out.status.code() == Some(2) && e.contains("cannot tell the robot id from the hostname"), "{e}");
    }
    // 0.15 s ran one step without a word (found by the ninth probe).
    for (duration, needle) in [("-1", "--duration"), ("0.15", "0.15, expected a whole number of control steps")] {
        let out = run(&["run", &controller, "--backend", "null", "--duration", duration]);
        assert!(out.status.code() == Some(2) && text(&out.stderr).contains(needle), "{}", text(&out.stderr));
    }
    // Found by a hostile-input probe: each of these ran, and lost a file or ignored a flag.
    let before = std::fs::read(&controller).unwrap();
    for flag in ["--status", "--steps"] {
        let out = run(&["run", &controller, "--backend", "null", "--duration", "0.2", flag, &controller]);
        let e = text(&out.stderr);
        assert!(
            out.status.code() == Some(2) && e.contains(&format!("the controller and {flag} are the same file")),
            "{e}"
        );
    }
    assert_eq!(std::fs::read(&controller).unwrap(), before, "the controller is intact");
    let out = run(&["run", &controller, "--backend", "null", "--start-at", "1797623896"]);
    let e = text(&out.stderr);
    assert!(out.status.code() == Some(2) && e.contains("is it in seconds?"), "{e}");
    let out = run(&["run", &controller, "--backend", "sim=127.0.0.1:9", "--status", "st.toml"]);
    let e = text(&out.stderr);
    assert!(out.status.code() == Some(2) && e.contains("--status does not apply to --backend sim"), "{e}");
    // Board options are for the real robot only.
    let out = run(&["run", &controller, "--backend", "null", "--calibration", "/no/such/dir"]);
    let e = text(&out.stderr);
    assert!(out.status.code() == Some(2) && e.contains("--calibration does not apply to --backend null"), "{e}");
    let out = run(&["run", &controller, "--backend", "sim=127.0.0.1:9", "--i2c", "none"]);
    let e = text(&out.stderr);
    assert!(out.status.code() == Some(2) && e.contains("--i2c does not apply to --backend sim"), "{e}");
    // The simulator's wait is for the sim backend only (found by a hostile-input probe).
    for backend in ["null", "epuck"] {
        let out = run(&["run", &controller, "--backend", backend, "--timeout", "5"]);
        let e = text(&out.stderr);
        assert!(
            out.status.code() == Some(2) && e.contains(&format!("--timeout does not apply to --backend {backend}")),
            "{e}"
        );
    }
    // Whatever a command does not take is refused, not ignored: `selftest --backend null` would
    // still open the real board, `stop-wheels extra` wrote to this machine's serial port.
    for (args, needle) in [
        (&["selftest", "--timeout", "5"][..], "--timeout does not apply to selftest"),
        (&["selftest", "--backend", "null", "--i2c", "none"][..], "--backend does not apply to selftest"),
        (&["selftest", "extra"][..], "unexpected argument `extra`: selftest takes no FILE"),
        (&["stop-wheels", "extra"][..], "unexpected argument `extra`: stop-wheels takes no FILE"),
        (&["stop-wheels", "--id", "3", "--serial", "/no/such/tty"][..], "--id does not apply to stop-wheels"),
        (&["verify", &controller, "--duration", "5"][..], "--duration does not apply to verify"),
    ] {
        let out = run(args);
        let e = text(&out.stderr);
        assert!(out.status.code() == Some(2) && e.contains(needle), "{args:?}: {e}");
    }
    // A calibration directory that is a file is a mistake; one that does not exist, a robot not
    // yet calibrated (`swarm start` names every robot's), which runs with a warning.
    let args = ["run", &controller, "--backend", "epuck", "--id", "1", "--serial", "/no/such/tty", "--calibration"];
    let out = run(&[&args[..], &[controller.as_str()]].concat());
    let e = text(&out.stderr);
    assert!(
        !out.status.success() && e.contains(&format!("calibration directory {controller}: not a directory")),
        "{e}"
    );
    assert!(!e.contains("/no/such/tty"), "the serial port was opened first: {e}");
    let out = run(&[&args[..], &["/no/such/dir"]].concat());
    let e = text(&out.stderr);
    assert!(e.contains("no calibration directory /no/such/dir: every sensor uses uncalibrated defaults"), "{e}");
    // A status path that is not a regular file is refused, not replaced (as root, a rename
    // would have put a status file where a device node was).
    let fifo = dir.join("fifo");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let out = run(&["run", &controller, "--backend", "null", "--duration", "0.2", "--status", fifo.to_str().unwrap()]);
    let e = text(&out.stderr);
    assert!(out.status.code() == Some(1) && e.contains("not a regular file"), "{e}");
    assert!(std::os::unix::fs::FileTypeExt::is_fifo(&std::fs::metadata(&fifo).unwrap().file_type()));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_dry_run_waits_for_its_start_time_and_keeps_its_status() {
    let dir = temp_dir("start");
    let controller = explorer(&dir);
    let status_file = dir.join("status.toml");
    let now = hal::host::unix_ms();
    let start = now + 600;
    let started = Instant::now();
    let out = Command::new(bin())
        .args(["run", &controller, "--backend", "null", "--duration", "0.3", "--id", "9"])
        .args(["--start-at", &start.to_string(), "--status", status_file.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out.stderr));
    // It did not start before the start time, then ran its 3 steps.
    assert!(started.elapsed() >= Duration::from_millis(600 + 300 - 50), "{:?}", started.elapsed());
    assert!(text(&out.stdout).contains("robot 9: ran its duration: 3 steps"), "{}", text(&out.stdout));
    let s = status(&status_file);
    assert!(s.contains("state = \"finished\"") && s.contains("step = 3\n") && s.contains("pfsm_state = 0"), "{s}");
    let started_ms: u64 = s.lines().find_map(|l| l.strip_prefix("started_unix_ms = ")).unwrap().parse().unwrap();
    assert!(started_ms >= start, "{started_ms} < {start}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_signal_while_waiting_for_the_start_time_stops_the_run_at_once() {
    let dir = temp_dir("wait-stop");
    let controller = explorer(&dir);
    let status_file = dir.join("status.toml");
    let start = hal::host::unix_ms() + 30_000;
    let child = spawn(&[
        "run",
        &controller,
        "--backend",
        "null",
        "--id",
        "5",
        "--start-at",
        &start.to_string(),
        "--status",
        status_file.to_str().unwrap(),
    ]);
    // Until it says it waits (a busy machine may take a while to start the process).
    let spawned = Instant::now();
    while !std::fs::read_to_string(&status_file).is_ok_and(|s| s.contains("state = \"waiting\"")) {
        assert!(
            spawned.elapsed() < Duration::from_secs(20),
            "no waiting status: {:?}",
            std::fs::read_to_string(&status_file)
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap().success());
    let (out, waited) = finish(child);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(waited < Duration::from_secs(10), "it waited {waited:?} for its start time (30 s)");
    assert!(text(&out.stdout).contains("robot 5: stopped by a signal before its start time"), "{}", text(&out.stdout));
    assert!(status(&status_file).contains("state = \"stopped\""));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_file_that_is_not_an_i2c_bus_is_refused_before_the_base_is_touched() {
    // /dev/null opens, but the kernel refuses it every I2C request. (A bus that fails in the
    // middle of a run is tested on the library, against an emulated bus: tests/tests/real_backend.rs.)
    let dir = temp_dir("not-i2c");
    let controller = explorer(&dir);
    let (mut master, _keep, path) = pty();
    let started = Instant::now();
    let out = Command::new(bin())
        .args(["run", &controller, "--backend", "epuck", "--serial", &path, "--i2c", "/dev/null", "--id", "3"])
        .args(["--calibration", dir.to_str().unwrap()])
        .output()
        .unwrap();
    let e = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{e}");
    assert!(e.contains("cannot open the I2C bus /dev/null") && e.contains("not an I2C adapter"), "{e}");
    assert!(started.elapsed() < Duration::from_secs(5));
    let mut buf = [0u8; 16];
    assert!(matches!(master.read(&mut buf), Err(_) | Ok(0)), "the base was written to");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Waits until the status file at `path` says `state`, at most 20 s (a busy machine is slow to
/// start processes).
fn wait_for_state(path: &Path, state: &str) {
    let started = Instant::now();
    while !std::fs::read_to_string(path).is_ok_and(|s| s.contains(&format!("state = \"{state}\""))) {
        assert!(started.elapsed() < Duration::from_secs(20), "no {state} status: {:?}", std::fs::read_to_string(path));
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn a_status_that_cannot_be_written_stops_the_robot() {
    // Issue 15, item 5: the runtime kept running, unseen by the swarm commands.
    let dir = temp_dir("status-unwritable");
    let controller = explorer(&dir);
    let taken = dir.join("status.toml");
    std::fs::create_dir(&taken).unwrap();
    let out = Command::new(bin())
        .args(["run", &controller, "--backend", "null", "--duration", "30", "--status", taken.to_str().unwrap()])
        .output()
        .unwrap();
    let e = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{e}");
    assert!(e.contains("status") && e.contains(taken.to_str().unwrap()), "{e}");
    // Writable at the start, gone in the middle: the run stops.
    let sub = dir.join("sub");
    std::fs::create_dir(&sub).unwrap();
    let status_file = sub.join("status.toml");
    let child = spawn(&[
        "run",
        &controller,
        "--backend",
        "null",
        "--duration",
        "60",
        "--status",
        status_file.to_str().unwrap(),
    ]);
    wait_for_state(&status_file, "running");
    std::fs::remove_dir_all(&sub).unwrap();
    let (out, waited) = finish(child);
    let e = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{e}");
    assert!(e.contains("cannot write the status file"), "{e}");
    assert!(waited < Duration::from_secs(30), "it ran on for {waited:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn every_terminating_signal_stops_the_wheels() {
    // Issue 15, item 14: SIGUSR1 (and the other signals whose default is to terminate) killed
    // the process with the wheels turning and the status left at "running". SIGTSTP (Ctrl-Z)
    // froze it with them turning (found by a review, seventh session).
    for signal in ["USR1", "QUIT", "ALRM", "TSTP"] {
        let dir = temp_dir(&format!("signal-{signal}"));
        let controller = explorer(&dir);
        let status_file = dir.join("status.toml");
        let (master, _keep, path) = pty();
        let child = spawn(
            &[bare_epuck(&controller, &path, "4", &dir), vec!["--status", status_file.to_str().unwrap()]].concat(),
        );
        let pid = child.id().to_string();
        let frames = base(
            master,
            20,
            |_| assert!(Command::new("kill").args([&format!("-{signal}"), &pid]).status().unwrap().success()),
            true,
        );
        let (out, _) = finish(child);
        assert_eq!(out.status.code(), Some(0), "SIG{signal}: {}", text(&out.stderr));
        assert_stopped_and_reset(&frames);
        assert!(status(&status_file).contains("state = \"stopped\""), "SIG{signal}: {}", status(&status_file));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

#[test]
fn a_bare_epuck_is_told_why_and_tested_as_bare() {
    // Issue 15, item 15: `--i2c none` refused a broadcasting controller without saying why, and
    // the self-test printed board lines as if a bus were there.
    let dir = temp_dir("bare");
    let talker = dir.join("talker.automode");
    std::fs::write(&talker, "# method: gianduja\n--nstates 1 --s0 1 --brd0 85\n").unwrap();
    let (_m, _keep, path) = pty();
    let out = Command::new(bin())
        .args(["run", talker.to_str().unwrap(), "--backend", "epuck", "--serial", &path, "--i2c", "none", "--id", "1"])
        .output()
        .unwrap();
    let e = text(&out.stderr);
    assert!(out.status.code() == Some(2) && e.contains("broadcasts messages on the range-and-bearing board"), "{e}");
    let (master, _keep, path) = pty();
    let child = spawn(&[
        "selftest",
        "--serial",
        &path,
        "--serial-wait",
        "0.5",
        "--i2c",
        "none",
        "--id",
        "2",
        "--calibration",
        dir.to_str().unwrap(),
    ]);
    let frames = base(master, usize::MAX, |_| {}, true);
    let (out, _) = finish(child);
    let shown = text(&out.stdout);
    assert!(out.status.success(), "{}{shown}", text(&out.stderr));
    assert!(shown.contains("not tested (no I2C bus"), "{shown}");
    let board_lines = ["ground raw", "ground (", "range-and-bearing:", "LEDs:"];
    assert!(!shown.lines().any(|l| board_lines.iter().any(|b| l.starts_with(b))), "{shown}");
    assert!(shown.contains("self-test done: wheels stopped"), "{shown}");
    assert_eq!(frames.last(), Some(&ActuatorFrame::RESET));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn stop_wheels_stops_a_base_left_turning() {
    // Issue 15, item 16: after SIGKILL the dsPIC keeps the last speeds; `stop-wheels` (which the
    // swarm supervisor runs when the runtime dies by a signal) wakes it, stops it and resets it.
    let (master, _keep, path) = pty();
    let child = spawn(&["stop-wheels", "--serial", &path, "--serial-wait", "0.5"]);
    let frames = base(master, usize::MAX, |_| {}, true);
    let (out, waited) = finish(child);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert_stopped_and_reset(&frames);
    assert!(waited < Duration::from_secs(10), "{waited:?}");
    // Nobody there: a clear failure, not a hang.
    let (_master, _keep, path) = pty();
    let out = Command::new(bin()).args(["stop-wheels", "--serial", &path, "--serial-wait", "0.03"]).output().unwrap();
    let e = text(&out.stderr);
    assert!(out.status.code() == Some(1) && e.contains("does not answer"), "{e}");
    // The wait is a floor: 12 bytes 0.03 s apart take at least 0.36 s, and at least 1.2 s at the
    // default 0.1 s, however loaded the machine.
    let waited: f64 = e.split("after 12 bytes in ").nth(1).and_then(|t| t.split(' ').next()).unwrap().parse().unwrap();
    assert!((0.1..1.2).contains(&waited), "the flag's wait was not used: {e}");
    let out = Command::new(bin()).args(["stop-wheels", "--serial", &path, "--serial-wait", "0"]).output().unwrap();
    let e = text(&out.stderr);
    assert!(out.status.code() == Some(2) && e.contains("--serial-wait is 0, expected a number of seconds"), "{e}");
    // Shorter than a frame on the line and an adapter's latency: an answer would come too late.
    let out = Command::new(bin()).args(["stop-wheels", "--serial", &path, "--serial-wait", "0.01"]).output().unwrap();
    let e = text(&out.stderr);
    assert!(out.status.code() == Some(2) && e.contains("--serial-wait"), "{e}");
}

#[test]
fn steps_are_logged_for_the_bench() {
    // Issue 15, item 17: each step's readings and command, to tell a dead sensor from a wrong
    // controller.
    let dir = temp_dir("steps");
    let controller = explorer(&dir);
    let log = dir.join("steps.jsonl");
    let (master, _keep, path) = pty();
    let child = spawn(&[bare_epuck(&controller, &path, "3", &dir), vec!["--steps", log.to_str().unwrap()]].concat());
    let pid = child.id().to_string();
    let frames =
        base(master, 25, |_| assert!(Command::new("kill").args(["-TERM", &pid]).status().unwrap().success()), true);
    let (out, _) = finish(child);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let lines: Vec<String> = std::fs::read_to_string(&log).unwrap().lines().map(str::to_string).collect();
    assert!(lines.len() >= 20, "{} lines", lines.len());
    for (k, line) in lines.iter().enumerate() {
        assert!(line.starts_with(&format!("{{\"step\":{}", k + 1)) && line.ends_with('}'), "{line}");
    }
    // The wall ahead the base reports is in the readings (front sensors 0 and 7, calibrated to
    // about 0.4), and the commands are the frames the base received.
    let first = &lines[0];
    assert!(first.contains("\"proximity\":[0.4"), "{first}");
    let sent = frames.iter().filter(|f| f.reset == NORMAL && (f.left_steps_s, f.right_steps_s) != (0, 0)).count();
    let moving = lines.iter().filter(|l| !l.contains("\"left_m_s\":0,\"right_m_s\":0,")).count();
    assert!(sent > 0 && moving > 0, "{sent} moving frames, {moving} moving steps");
    // A log that cannot be written fails the run (after it ends, wheels stopped).
    let status = dir.join("full.toml");
    let out = Command::new(bin())
        // Past a second: the log is flushed during the run too (a panic there was found by a review).
        .args(["run", &controller, "--backend", "null", "--duration", "1.5", "--steps", "/dev/full"])
        .args(["--status", status.to_str().unwrap()])
        .output()
        .unwrap();
    let e = text(&out.stderr);
    assert!(out.status.code() == Some(1) && e.contains("the step log (--steps) /dev/full could not be written"), "{e}");
    assert!(e.contains("the step log /dev/full stopped") && !e.contains("panicked"), "{e}");
    // The status file says so too (found by the twenty-fifth probe: "finished" beside the exit of 1).
    let said = std::fs::read_to_string(&status).unwrap();
    assert!(
        said.contains("state = \"failed\"") && said.contains("but its step log /dev/full could not be written"),
        "{said}"
    );
    // A device is no run's file: no lock is made beside it (found making this one).
    assert!(!Path::new("/dev/.full.lock").exists(), "a lock beside /dev/full");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_running_step_log_is_claimed_under_every_name() {
    // Found by the twenty-fifth probe: the claim was a lock beside the log's name, so a second
    // run given a hard link to a running run's log, or the same name once its `.NAME.lock` was
    // removed, emptied that log and wrote into it.
    let dir = temp_dir("steps-claimed");
    let controller = explorer(&dir);
    let (log, link) = (dir.join("steps.jsonl"), dir.join("link.jsonl"));
    let status = dir.join("status.toml");
    let first = spawn(&[
        "run",
        &controller,
        "--backend",
        "null",
        "--duration",
        "30",
        "--steps",
        log.to_str().unwrap(),
        "--status",
        status.to_str().unwrap(),
    ]);
    wait_for_state(&status, "running");
    let started = Instant::now();
    while std::fs::metadata(&log).map_or(0, |m| m.len()) == 0 {
        assert!(started.elapsed() < Duration::from_secs(20), "no step was logged");
        std::thread::sleep(Duration::from_millis(50));
    }
    std::fs::hard_link(&log, &link).unwrap();
    std::fs::remove_file(dir.join(".steps.jsonl.lock")).unwrap();
    for name in [&link, &log] {
        let (before, second) = (
            std::fs::metadata(&log).unwrap().len(),
            spawn(&["run", &controller, "--backend", "null", "--duration", "1", "--steps", name.to_str().unwrap()]),
        );
        let (out, _) = finish(second);
        let e = text(&out.stderr);
        assert!(out.status.code() == Some(2) && e.contains("is written by another epuck-runtime"), "{e}");
        assert!(std::fs::metadata(&log).unwrap().len() >= before, "{} emptied the running log", name.display());
    }
    assert!(Command::new("kill").args(["-TERM", &first.id().to_string()]).status().unwrap().success());
    let (out, _) = finish(first);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(text.starts_with("{\"step\":1,") && text.ends_with("}\n"), "one run's log, whole");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_step_log_on_standard_output_keeps_it_to_itself() {
    // Found by the twenty-second probe: the run's closing line ended the JSON Lines.
    let dir = temp_dir("robot-steps-stdout");
    let controller = explorer(&dir);
    let args = ["run", &controller, "--backend", "null", "--duration", "0.3", "--steps", "/dev/stdout"];
    let out = Command::new(bin()).args(args).output().unwrap();
    assert!(out.status.success(), "{}", text(&out.stderr));
    let lines: Vec<String> = text(&out.stdout).lines().map(String::from).collect();
    assert_eq!(lines.len(), 3, "{lines:?}");
    for line in &lines {
        assert!(line.starts_with("{\"") && line.ends_with('}'), "not a step's JSON object: {line}");
    }
    assert!(text(&out.stderr).contains("robot 0: ran its duration: 3 steps"), "{}", text(&out.stderr));
    // Elsewhere the line stays on standard output.
    let log = dir.join("steps.jsonl");
    let out = Command::new(bin()).args(&args[..6]).args(["--steps", log.to_str().unwrap()]).output().unwrap();
    assert!(text(&out.stdout).contains("robot 0: ran its duration: 3 steps"), "{}", text(&out.stdout));
    std::fs::remove_dir_all(&dir).unwrap();
}

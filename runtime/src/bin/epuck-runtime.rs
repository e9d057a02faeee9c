//! `epuck-runtime`: the robot's binary. Checks and shows controller files, and runs them on a
//! back end: the real e-puck, the simulator over the lockstep protocol, or no hardware at all.

use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use fsm_format::{Controller, Form, Method, automode, binary, describe};
use hal::Robot;
use hal::lockstep::{LinkError, LockstepRobot};
use hal::null::NullRobot;
use hal::rng::{derive_seed, generator};
use runtime::onboard::{self, State, Status};
use runtime::run::{Ended, RunOptions, StepDone, SystemClock};
use runtime::{Executor, tick};

const USAGE: &str = "\
usage: epuck-runtime <command> [options]

commands:
  verify FILE [--method M]     decode and validate a controller file; prints a one-line summary
  inspect FILE [--method M]    print the controller readably
  run FILE --backend BACKEND   run the controller
      --backend epuck          the real e-puck: dsPIC base on --serial, boards on --i2c
      --backend sim=HOST:PORT  drive one robot of a `gianduja sim-serve` world, in lockstep
      --backend null           no hardware: zero readings, commands dropped (dry run)
      --seed S                 swarm seed: robot i draws from derive_seed(S, i) (default 0;
                               the sim backend gets its seed from the simulator)
      --duration SECONDS       stop after this long (default: until SIGINT or SIGTERM)
      --id N                   robot id (default: NN of the hostname epuckNN; 0 for null)
      --start-at UNIX_TIME_MS  start the controller at this time, robot still until then
      --status FILE            keep a status file (pid, controller checksum, state, step)
      --calibration DIR        the robot's calibration files (default ~/gianduja/calibration)
      --serial PATH            the dsPIC base's serial port (default /dev/ttyS0)
      --i2c PATH|none          the extension boards' I2C bus (default /dev/i2c-3); `none` for a
                               bare e-puck, allowed for controllers that read no ground sensor
                               and no range-and-bearing
      --timeout SECONDS        longest wait for the simulator (sim backend; default 30)
  selftest                     read every sensor, show the LED colours, spin each wheel
      [--serial PATH] [--i2c PATH] [--calibration DIR] [--id N]
  --version                    print the runtime and controller format versions

FILE is .gfsm (binary), .toml (text) or .automode (AutoMoDe string; --method names its method
when the file has no `# method:` line). Exit status: 0 done or stopped by a signal, 1 failure,
2 bad usage.";

/// A failure with its exit code: 1 for a bad controller or a failed run, 2 for bad usage.
struct Failure {
    code: u8,
    message: String,
}

fn usage(message: impl Into<String>) -> Failure {
    Failure { code: 2, message: format!("{}\n\n{USAGE}", message.into()) }
}

fn failed(message: impl Into<String>) -> Failure {
    Failure { code: 1, message: message.into() }
}

#[derive(Default)]
struct Options {
    command: Option<String>,
    file: Option<String>,
    method: Option<Method>,
    backend: Option<String>,
    seed: u64,
    duration_s: Option<f64>,
    id: Option<u8>,
    timeout_s: f64,
    start_at_ms: Option<u64>,
    status: Option<PathBuf>,
    calibration: Option<PathBuf>,
    serial: Option<String>,
    i2c: Option<String>,
}

fn main() -> ExitCode {
    runtime::shell::quiet_on_closed_pipe();
    match parse().and_then(dispatch) {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("epuck-runtime: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}

fn parse() -> Result<Options, Failure> {
    use lexopt::prelude::*;
    let mut parser = lexopt::Parser::from_env();
    let mut o = Options { timeout_s: 30.0, ..Options::default() };
    let text = |v: std::ffi::OsString, what: &str| v.into_string().map_err(|_| usage(format!("{what} must be UTF-8")));
    fn value(parser: &mut lexopt::Parser, name: &str) -> Result<String, Failure> {
        let v = parser.value().map_err(|e| usage(e.to_string()))?;
        v.into_string().map_err(|_| usage(format!("{name} must be UTF-8")))
    }
    fn number<T: std::str::FromStr>(parser: &mut lexopt::Parser, name: &str, what: &str) -> Result<T, Failure> {
        value(parser, name)?.parse().map_err(|_| usage(format!("{name} needs {what}")))
    }
    while let Some(arg) = parser.next().map_err(|e| usage(e.to_string()))? {
        match arg {
            Long("version") | Short('V') => {
                o.command = Some("version".into());
                return Ok(o);
            }
            Long("help") | Short('h') => {
                o.command = Some("help".into());
                return Ok(o);
            }
            Long("method") => {
                o.method = Some(
                    value(&mut parser, "--method")?
                        .parse()
                        .map_err(|e: fsm_format::method::UnknownMethod| usage(e.to_string()))?,
                )
            }
            Long("backend") => o.backend = Some(value(&mut parser, "--backend")?),
            Long("seed") => o.seed = number(&mut parser, "--seed", "an integer")?,
            Long("duration") => o.duration_s = Some(number(&mut parser, "--duration", "seconds")?),
            Long("id") => o.id = Some(number(&mut parser, "--id", "an integer 0-255")?),
            Long("timeout") => o.timeout_s = number(&mut parser, "--timeout", "seconds")?,
            Long("start-at") => o.start_at_ms = Some(number(&mut parser, "--start-at", "a Unix time in milliseconds")?),
            Long("status") => o.status = Some(value(&mut parser, "--status")?.into()),
            Long("calibration") => o.calibration = Some(value(&mut parser, "--calibration")?.into()),
            Long("serial") => o.serial = Some(value(&mut parser, "--serial")?),
            Long("i2c") => o.i2c = Some(value(&mut parser, "--i2c")?),
            Value(v) if o.command.is_none() => o.command = Some(text(v, "the command")?),
            Value(v) if o.file.is_none() => o.file = Some(text(v, "file names")?),
            other => return Err(usage(other.unexpected().to_string())),
        }
    }
    Ok(o)
}

fn dispatch(o: Options) -> Result<(), Failure> {
    let command = o.command.clone().ok_or_else(|| usage("no command given"))?;
    match command.as_str() {
        "version" => {
            println!(
                "epuck-runtime {} (controller format {}, text form {}, lockstep protocol {})",
                env!("CARGO_PKG_VERSION"),
                binary::FORMAT_VERSION,
                fsm_format::text::TEXT_VERSION,
                hal::lockstep::PROTOCOL
            );
            Ok(())
        }
        "help" => {
            println!("{USAGE}");
            Ok(())
        }
        "verify" | "inspect" => {
            let path = o.file.as_deref().ok_or_else(|| usage(format!("{command} needs a controller FILE")))?;
            let controller = load(path, o.method)?;
            if command == "verify" {
                println!("ok: {path}: {}", summary(&controller));
            } else {
                println!("{path}: {}", summary(&controller));
                print!("{}", describe::describe(&controller));
            }
            Ok(())
        }
        "run" => run(&o),
        "selftest" => epuck::selftest(&o),
        other => Err(usage(format!("unknown command `{other}`"))),
    }
}

fn run(o: &Options) -> Result<(), Failure> {
    let path = o.file.as_deref().ok_or_else(|| usage("run needs a controller FILE"))?;
    let controller = load(path, o.method)?;
    let backend = o.backend.as_deref().ok_or_else(|| usage("run needs --backend (epuck, sim=HOST:PORT or null)"))?;
    if let Some(address) = backend.strip_prefix("sim=") {
        let timeout = Duration::from_secs_f64(o.timeout_s.max(0.1));
        let mut robot = LockstepRobot::connect(address, timeout)
            .map_err(|e| failed(format!("cannot join the simulator at {address}: {e}")))?;
        let mut executor = Executor::new(&controller, robot.id()).map_err(|e| failed(e.to_string()))?;
        let mut rng = generator(robot.controller_seed());
        // The simulator sets the pace: no sleeping between steps.
        loop {
            match tick(&mut robot, &mut executor, &mut rng) {
                Ok(_) => {}
                Err(LinkError::Finished(score)) => {
                    println!("robot {}: run over, mission score {score}", robot.id());
                    return Ok(());
                }
                Err(e) => return Err(failed(format!("robot {}: {e}", robot.id()))),
            }
        }
    }
    let run = Run::new(o, path, &controller)?;
    match backend {
        "null" => {
            let mut robot = NullRobot::new(run.id);
            run.go(&mut robot, &controller)
        }
        "epuck" => epuck::run(o, &run, &controller),
        other => Err(usage(format!("unknown backend `{other}` (expected epuck, sim=HOST:PORT or null)"))),
    }
}

/// A timed run on a robot of this process (null or real), with its status file.
struct Run {
    id: u8,
    seed: u64,
    max_steps: Option<u64>,
    start_at_ms: Option<u64>,
    status_path: Option<PathBuf>,
    status: RefCell<Status>,
}

impl Run {
    fn new(o: &Options, path: &str, controller: &Controller) -> Result<Run, Failure> {
        let id = match (o.id, o.backend.as_deref()) {
            (Some(id), _) => id,
            (None, Some("null")) => 0,
            (None, _) => {
                let name = onboard::hostname().unwrap_or_default();
                onboard::id_from_hostname(&name).ok_or_else(|| {
                    usage(format!("cannot tell the robot id from the hostname `{name}` (expected epuckNN): give --id"))
                })?
            }
        };
        let max_steps = match o.duration_s {
            Some(s) if !(s > 0.0) || !s.is_finite() => {
                return Err(usage("--duration needs a positive number of seconds"));
            }
            Some(s) => Some((s / hal::CONTROL_PERIOD.as_secs_f64()).round() as u64),
            None => None,
        };
        if let Some(at) = o.start_at_ms {
            let now = onboard::unix_ms();
            if at > now + onboard::MAX_START_DELAY.as_millis() as u64 {
                return Err(usage(format!(
                    "--start-at {at} is more than a day away (it is now {now}): is it in milliseconds?"
                )));
            }
        }
        let status = Status {
            pid: std::process::id(),
            robot: id,
            controller: std::fs::canonicalize(path).map_or(path.to_string(), |p| p.display().to_string()),
            method: controller.method.name().to_string(),
            checksum: binary::checksum(controller),
            state: State::Starting,
            step: 0,
            pfsm_state: None,
            started_unix_ms: o.start_at_ms.unwrap_or_else(onboard::unix_ms),
            message: String::new(),
        };
        let run = Run {
            id,
            seed: o.seed,
            max_steps,
            start_at_ms: o.start_at_ms,
            status_path: o.status.clone(),
            status: RefCell::new(status),
        };
        run.update(|_| {});
        Ok(run)
    }

    /// Changes the status and rewrites the file (a failure to write it is reported once, not fatal).
    fn update(&self, change: impl FnOnce(&mut Status)) {
        let mut status = self.status.borrow_mut();
        change(&mut status);
        if let Some(path) = &self.status_path
            && let Err(e) = status.write(path)
        {
            eprintln!("epuck-runtime: warning: cannot write the status file {}: {e}", path.display());
        }
    }

    /// Records that the run failed, and why.
    fn record_failure(&self, message: &str) {
        self.update(|s| {
            s.state = State::Failed;
            s.message = message.to_string();
        });
    }

    /// Waits for the start time, then runs `controller` on `robot` until the duration, a signal
    /// or an error; the wheels are stopped whatever happens.
    fn go<R: Robot>(&self, robot: &mut R, controller: &Controller) -> Result<(), Failure>
    where
        R::Error: std::fmt::Display,
    {
        let stop = &*STOP;
        let fail = |e: String| {
            self.record_failure(&e);
            failed(e)
        };
        let mut late_note = String::new();
        if let Some(at) = self.start_at_ms {
            self.update(|s| s.state = State::Waiting);
            let came = onboard::idle_until(robot, at, hal::CONTROL_PERIOD, stop)
                .map_err(|e| fail(format!("robot {} failed while waiting to start: {e}", self.id)))?;
            if !came {
                let message = format!("robot {}: stopped by a signal before its start time; wheels stopped", self.id);
                self.update(|s| {
                    s.state = State::Stopped;
                    s.message = message.clone();
                });
                println!("{message}");
                return Ok(());
            }
            let late = onboard::unix_ms().saturating_sub(at);
            if late > 1000 {
                late_note = format!("started {late} ms after the agreed start time; ");
                eprintln!("epuck-runtime: warning: the start time passed {late} ms ago; starting now");
            }
        }
        let mut executor = Executor::new(controller, self.id).map_err(|e| failed(e.to_string()))?;
        self.update(|s| {
            s.state = State::Running;
            s.started_unix_ms = onboard::unix_ms();
            s.message = late_note.clone();
        });
        let mut overruns = 0u64;
        let mut observe = |done: &StepDone<'_>| {
            if let Some(late) = done.late {
                overruns += 1;
                // The first ten, then one in a hundred: enough to see a pattern, not a flood.
                if overruns <= 10 || overruns.is_multiple_of(100) {
                    eprintln!(
                        "epuck-runtime: step {} overran its 100 ms period by {} ms ({overruns} overruns so far)",
                        done.steps,
                        late.as_millis()
                    );
                }
            }
            if done.steps.is_multiple_of(10) {
                self.update(|s| {
                    s.step = done.steps;
                    s.pfsm_state = done.executor.current_state();
                });
            }
        };
        let rng = &mut generator(derive_seed(self.seed, u64::from(self.id)));
        let options = RunOptions { period: hal::CONTROL_PERIOD, max_steps: self.max_steps };
        let report =
            runtime::run::run_observed(robot, &mut executor, rng, &SystemClock::new(), options, stop, &mut observe)
                .map_err(|e| fail(format!("robot {}: {e}; wheels stopped", self.id)))?;
        let (state, how) = match report.ended {
            Ended::Steps => (State::Finished, "ran its duration"),
            Ended::Stopped => (State::Stopped, "stopped by a signal"),
        };
        let message = format!(
            "robot {}: {late_note}{how}: {} steps, {} overruns (worst {} ms); wheels stopped",
            self.id,
            report.steps,
            report.overruns,
            report.worst_overrun.as_millis()
        );
        self.update(|s| {
            s.state = state;
            s.step = report.steps;
            s.pfsm_state = executor.current_state();
            s.message = message.clone();
        });
        println!("{message}");
        Ok(())
    }
}

/// Raised by SIGINT and SIGTERM.
static STOP: std::sync::LazyLock<AtomicBool> = std::sync::LazyLock::new(|| {
    let _ = ctrlc::set_handler(|| STOP.store(true, Ordering::SeqCst));
    AtomicBool::new(false)
});

/// The real back end, on Linux.
#[cfg(target_os = "linux")]
mod epuck {
    use super::*;
    use hal::epuck::calibration::Calibration;
    use hal::epuck::linux::{I2C_BUS, I2cdev, SERIAL_PORT, TTYPort, open_i2c, open_serial};
    use hal::epuck::{EpuckRobot, Settings};

    /// Opens the transports, reads the calibration and wakes the base up.
    fn start(o: &Options, id: u8, controller: Option<&Controller>) -> Result<EpuckRobot<TTYPort, I2cdev>, Failure> {
        let dir = o.calibration.clone().unwrap_or_else(|| {
            PathBuf::from(std::env::var_os("HOME").unwrap_or_else(|| "/home/root".into())).join("gianduja/calibration")
        });
        let calibration = if dir.is_dir() {
            let (calibration, missing) = Calibration::load(&dir).map_err(|e| failed(e.to_string()))?;
            if !missing.is_empty() {
                eprintln!(
                    "epuck-runtime: warning: {} has no {}: those sensors use uncalibrated defaults (docs/robot.md)",
                    dir.display(),
                    missing.join(", ")
                );
            }
            calibration
        } else {
            eprintln!(
                "epuck-runtime: warning: no calibration directory {}: every sensor uses uncalibrated defaults (docs/robot.md)",
                dir.display()
            );
            Calibration::default()
        };
        let serial_path = o.serial.as_deref().unwrap_or(SERIAL_PORT);
        let serial = open_serial(serial_path).map_err(|e| failed(e.to_string()))?;
        let bus = match o.i2c.as_deref().unwrap_or(I2C_BUS) {
            "none" => {
                if let Some(c) = controller {
                    let needs = runtime::sensing(c);
                    // (A network senses everything, so `needs` already refuses it.)
                    let broadcasts = c.pfsm().is_some_and(|p| p.states.iter().any(|s| s.behaviour.broadcast() > 0));
                    if needs.ground || needs.packets || broadcasts {
                        return Err(usage(
                            "--i2c none: this controller reads the ground sensors or uses the range-and-bearing \
                             board, which are on the I2C bus",
                        ));
                    }
                }
                None
            }
            path => Some(open_i2c(path).map_err(|e| failed(e.to_string()))?),
        };
        let settings = Settings { id, ..Settings::default() };
        EpuckRobot::start(serial, bus, calibration, settings)
            .map_err(|e| failed(format!("robot {id}: {e} (on {serial_path})")))
    }

    pub(super) fn run(o: &Options, run: &Run, controller: &Controller) -> Result<(), Failure> {
        // Install the signal handlers before touching the hardware.
        let _ = &*STOP;
        let mut robot = start(o, run.id, Some(controller)).inspect_err(|f| run.record_failure(&f.message))?;
        run.go(&mut robot, controller)
        // Dropping the robot sends the base its reset frame.
    }

    pub(super) fn selftest(o: &Options) -> Result<(), Failure> {
        let _ = &*STOP;
        let id = o.id.or_else(|| onboard::hostname().and_then(|h| onboard::id_from_hostname(&h))).unwrap_or(0);
        let mut robot = start(o, id, None)?;
        onboard::selftest(&mut robot, &mut std::io::stdout()).map_err(|e| failed(format!("self-test: {e}")))
    }
}

/// Without Linux there is no serial port or I2C bus to drive.
#[cfg(not(target_os = "linux"))]
mod epuck {
    use super::*;

    pub(super) fn run(_: &Options, _: &Run, _: &Controller) -> Result<(), Failure> {
        Err(failed("the epuck backend needs Linux (the Overo's serial port and I2C bus)"))
    }

    pub(super) fn selftest(_: &Options) -> Result<(), Failure> {
        Err(failed("selftest needs Linux (the Overo's serial port and I2C bus)"))
    }
}

fn load(path: &str, method: Option<Method>) -> Result<Controller, Failure> {
    let form = Form::from_path(path)
        .ok_or_else(|| failed(format!("{path}: unknown extension (expected .gfsm, .toml or .automode)")))?;
    let bytes = std::fs::read(Path::new(path)).map_err(|e| failed(format!("{path}: {e}")))?;
    let decoded = fsm_format::decode(form, &bytes, method, automode::Options::default())
        .map_err(|e| failed(format!("{path}: {e}")))?;
    for w in &decoded.warnings {
        eprintln!("epuck-runtime: warning: {path}: {w}");
    }
    Ok(decoded.controller)
}

fn summary(c: &Controller) -> String {
    let body = match (c.pfsm(), c.network()) {
        (Some(p), _) => format!("PFSM, {}", p.size_text()),
        (None, Some(_)) => {
            format!("network, {} inputs × {} outputs", c.method.network_inputs(), c.method.network_outputs())
        }
        (None, None) => unreachable!("a controller is a PFSM or a network"),
    };
    format!("{} {body}, checksum {:08x} (format v{})", c.method, binary::checksum(c), binary::FORMAT_VERSION)
}

//! The command line: one typed command, its own options only, every number checked as it is
//! read (`hal::limits`).

use std::path::PathBuf;
use std::time::Duration;

use fsm_format::Method;
use hal::{host, limits};

pub(crate) const USAGE: &str = "\
usage: epuck-runtime [-v|-q] [--log-format text|json] <command> [options]

commands:
  verify FILE [--method M]     decode and validate a controller file; prints a one-line summary
  inspect FILE [--method M]    print the controller readably
  run FILE --backend BACKEND   run the controller
      --backend epuck          the real e-puck: dsPIC base on --serial, boards on --i2c
      --backend sim=HOST:PORT  drive one robot of a `gianduja sim-serve` world, in lockstep;
                               the simulator gives the id, seed and duration and records
                               the run, so --id, --seed, --duration, --start-at, --status
                               and --steps are refused there
      --backend null           no hardware: zero readings, commands dropped (dry run)
      --seed S                 swarm seed: robot i draws from robot_seed(S, i) (default 0)
      --duration SECONDS       stop after this long, whole 0.1 s steps (default: until SIGINT
                               or SIGTERM)
      --id N                   robot id (default: NN of the hostname epuckNN; 0 for null)
      --start-at UNIX_TIME_MS  start the controller at this time, robot still until then
      --status FILE            keep a status file (pid, controller checksum, state, step); if it
                               cannot be written, the robot does not start, or stops
      --steps FILE             write every step's readings and command (JSON Lines), to tell a
                               dead sensor from a wrong controller on the bench
      --calibration DIR        the robot's calibration files (default ~/gianduja/calibration)
      --serial PATH            the dsPIC base's serial port (default /dev/ttyS0)
      --serial-wait SECONDS    how long to wait for the base's answer to each byte sent to
                               wake it up (default 0.1, at least 0.03; a dsPIC answers within
                               milliseconds)
      --i2c PATH|none          the extension boards' I2C bus (default /dev/i2c-3); `none` for a
                               bare e-puck, allowed for controllers that read no ground sensor,
                               hear nothing and send nothing
      --timeout SECONDS        longest wait for the simulator (sim backend; default 30)
  selftest                     read every sensor, show the LED colours, spin each wheel
      [--serial PATH] [--serial-wait SECONDS] [--i2c PATH|none] [--calibration DIR] [--id N]
  stop-wheels [--serial PATH] [--serial-wait SECONDS]
                               stop a base that a killed run left turning (wake-up, stop, reset)
  --version                    print the runtime and controller format versions

  -v, -vv                      more diagnostics on stderr (info, debug); -q: errors only.
                               RUST_LOG works too. --log-format json: one JSON object per line.

FILE is .gfsm (binary), .toml (text) or .automode (AutoMoDe string; --method names its method
when the file has no `# method:` line). Exit status: 0 done or stopped by a signal, 1 failure,
2 bad usage, 3 a failure whose stop could not be sent (the wheels may still be turning: run
stop-wheels), 141 a standard output whose pipe's reader has gone.";

/// A failure with its exit code: 1 for a bad controller or a failed run, 2 for bad usage, 3 for a
/// failed run whose wheels may still be turning ([`WHEELS_MAY_TURN`]), 141 for a closed stdout.
#[derive(Debug)]
pub(crate) struct Failure {
    pub(crate) code: u8,
    pub(crate) message: String,
}

/// The exit status of a run whose last stop could not be sent to the base (the link that
/// failed the run failed the stop too): its wheels may still be turning, and whoever started it
/// should try `epuck-runtime stop-wheels` (the supervisor of `gianduja swarm start` does).
pub(crate) const WHEELS_MAY_TURN: u8 = 3;

/// The shortest `--serial-wait`, seconds.
const MIN_SERIAL_WAIT_S: f64 = 0.03;

/// The simulator's address of `--backend sim=HOST:PORT`, checked for its form (a host, a port
/// from 1 to 65535) before anything tries to connect: a mistyped address is bad usage.
fn sim_address(address: &str) -> Result<String, Failure> {
    let bad = |why: &str| usage(format!("--backend sim={}: {why}, expected HOST:PORT", host::printable(address)));
    let Some((host, port)) = address.rsplit_once(':') else { return Err(bad("no port")) };
    if host.is_empty() {
        return Err(bad("no host"));
    }
    match port.parse::<u16>() {
        Ok(1..) => Ok(address.to_string()),
        _ => Err(bad("the port is not a number from 1 to 65535")),
    }
}

pub(crate) fn usage(message: impl Into<String>) -> Failure {
    Failure { code: 2, message: message.into() }
}

pub(crate) fn failed(message: impl Into<String>) -> Failure {
    Failure { code: 1, message: message.into() }
}

/// How diagnostics are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum LogFormat {
    Text,
    Json,
}

/// What the command line asks.
#[derive(Debug)]
pub(crate) struct Invocation {
    /// −1 quiet, 0 warnings, 1 info, 2 debug.
    pub(crate) verbosity: i8,
    pub(crate) log_format: LogFormat,
    pub(crate) command: Cmd,
}

/// The commands.
#[derive(Debug)]
pub(crate) enum Cmd {
    Verify { file: String, method: Option<Method> },
    Inspect { file: String, method: Option<Method> },
    Run(RunArgs),
    Selftest(BoardArgs),
    StopWheels { serial: Option<String>, serial_wait: Option<Duration> },
    Version,
    Help,
}

/// Where the real robot's boards are.
#[derive(Debug, Default)]
pub(crate) struct BoardArgs {
    pub(crate) id: Option<u8>,
    pub(crate) calibration: Option<PathBuf>,
    pub(crate) serial: Option<String>,
    /// How long to wait for each answer while waking the base up (`--serial-wait`).
    pub(crate) serial_wait: Option<Duration>,
    pub(crate) i2c: Option<String>,
}

/// The back end of a run.
#[derive(Debug)]
pub(crate) enum Backend {
    Epuck,
    Sim(String),
    Null,
}

/// `run`'s options.
#[derive(Debug)]
pub(crate) struct RunArgs {
    pub(crate) file: String,
    pub(crate) method: Option<Method>,
    pub(crate) backend: Backend,
    pub(crate) seed: u64,
    /// Steps to run (from `--duration`).
    pub(crate) max_steps: Option<u64>,
    pub(crate) start_at_ms: Option<u64>,
    pub(crate) status: Option<PathBuf>,
    pub(crate) steps_log: Option<PathBuf>,
    pub(crate) timeout: Duration,
    pub(crate) board: BoardArgs,
}

/// How long the sim backend waits for the simulator unless `--timeout` says otherwise.
const SIM_TIMEOUT: Duration = Duration::from_secs(30);

/// The command line's flags and words, read but not yet checked against the command.
struct Flags {
    verbosity: i8,
    log_format: LogFormat,
    words: Vec<String>,
    method: Option<Method>,
    backend: Option<String>,
    seed: Option<u64>,
    /// Seconds.
    duration: Option<f64>,
    start_at_ms: Option<u64>,
    timeout: Option<Duration>,
    status: Option<PathBuf>,
    steps_log: Option<PathBuf>,
    board: BoardArgs,
}

impl Flags {
    /// Which of the flags a command may not take were given.
    fn given(&self) -> [(&'static str, bool); 13] {
        // Every field named, so that a flag added later cannot be left out of the list.
        let Flags {
            verbosity: _,
            log_format: _,
            words: _,
            method,
            backend,
            seed,
            duration,
            start_at_ms,
            timeout,
            status,
            steps_log,
            board: BoardArgs { id, calibration, serial, serial_wait, i2c },
        } = self;
        [
            ("--method", method.is_some()),
            ("--backend", backend.is_some()),
            ("--seed", seed.is_some()),
            ("--duration", duration.is_some()),
            ("--start-at", start_at_ms.is_some()),
            ("--status", status.is_some()),
            ("--steps", steps_log.is_some()),
            ("--timeout", timeout.is_some()),
            ("--id", id.is_some()),
            ("--calibration", calibration.is_some()),
            ("--serial", serial.is_some()),
            ("--serial-wait", serial_wait.is_some()),
            ("--i2c", i2c.is_some()),
        ]
    }

    fn read(parser: &mut lexopt::Parser) -> Result<Flags, Failure> {
        use lexopt::prelude::*;
        let mut f = Flags {
            verbosity: 0,
            log_format: LogFormat::Text,
            words: Vec::new(),
            method: None,
            backend: None,
            seed: None,
            duration: None,
            start_at_ms: None,
            timeout: None,
            status: None,
            steps_log: None,
            board: BoardArgs::default(),
        };
        // An option given twice is refused, not settled by the last one: `--backend null
        // --backend epuck` must not quietly turn a dry run into a run of the real robot.
        let mut given: Vec<String> = Vec::new();
        while let Some(arg) = parser.next().map_err(|e| usage(e.to_string()))? {
            if let Long(name) = &arg {
                if given.iter().any(|g| g == name) {
                    return Err(usage(format!("--{name} is given more than once")));
                }
                given.push(name.to_string());
            }
            match arg {
                Long("version") | Short('V') => f.words.insert(0, "version".into()),
                Long("help") | Short('h') => f.words.insert(0, "help".into()),
                Short('v') if f.verbosity >= 0 => f.verbosity += 1,
                Short('q') if f.verbosity <= 0 => f.verbosity = -1,
                Short('v' | 'q') => return Err(usage("-v and -q cannot be used together")),
                Long("log-format") => {
                    f.log_format = match value(parser, "--log-format")?.as_str() {
                        "text" => LogFormat::Text,
                        "json" => LogFormat::Json,
                        other => return Err(usage(format!("--log-format is `{other}`, expected text or json"))),
                    }
                }
                Long("method") => {
                    f.method = Some(
                        value(parser, "--method")?
                            .parse()
                            .map_err(|e: fsm_format::method::UnknownMethod| usage(e.to_string()))?,
                    )
                }
                Long("backend") => f.backend = Some(value(parser, "--backend")?),
                Long("seed") => {
                    f.seed = Some(number(parser, "--seed", &format!("a whole number from 0 to {}", u64::MAX))?);
                }
                Long("duration") => {
                    let s: f64 = number(parser, "--duration", "a number of seconds")?;
                    let s =
                        limits::within("--duration", s, 0.1, limits::MAX_SECONDS).map_err(|e| usage(e.to_string()))?;
                    // As mission files: a run lasts whole control steps.
                    let s = limits::whole_steps("--duration", s).map_err(|e| usage(e.to_string()))?;
                    f.duration = Some(s);
                }
                Long("id") => f.board.id = Some(number(parser, "--id", "a robot id from 0 to 255")?),
                Long("timeout") => {
                    let s: f64 = number(parser, "--timeout", "a number of seconds")?;
                    f.timeout = Some(
                        limits::seconds("--timeout", s, 0.001, limits::MAX_SECONDS)
                            .map_err(|e| usage(e.to_string()))?,
                    );
                }
                Long("start-at") => f.start_at_ms = Some(number(parser, "--start-at", "a Unix time in milliseconds")?),
                Long("status") => f.status = Some(PathBuf::from(value(parser, "--status")?)),
                Long("steps") => f.steps_log = Some(PathBuf::from(value(parser, "--steps")?)),
                Long("calibration") => f.board.calibration = Some(value(parser, "--calibration")?.into()),
                Long("serial") => f.board.serial = Some(value(parser, "--serial")?),
                Long("serial-wait") => {
                    let s: f64 = number(parser, "--serial-wait", "a number of seconds")?;
                    // At least a sensor frame's time on the line (6.3 ms at 115200 baud) and a
                    // USB adapter's latency (16 ms): an answer later than the wait would be
                    // taken for silence, and one byte too many would put the link out of step.
                    f.board.serial_wait = Some(
                        limits::seconds("--serial-wait", s, MIN_SERIAL_WAIT_S, 10.0)
                            .map_err(|e| usage(e.to_string()))?,
                    );
                }
                Long("i2c") => f.board.i2c = Some(value(parser, "--i2c")?),
                Value(v) => f.words.push(v.into_string().map_err(|_| usage("arguments must be UTF-8"))?),
                other => return Err(usage(other.unexpected().to_string())),
            }
        }
        Ok(f)
    }
}

/// The value of option `name`, which must not be empty: an empty file name or bus failed only
/// when opened, as "cannot open ... : No such file" with a blank name (found by the nineteenth
/// probe).
///
/// A separate value that looks like an option is refused: `--steps --duration 10` wrote the step
/// log to a file named `--duration` and ran without a time limit (found by the twenty-first
/// probe). Such a value is still taken when attached (`--steps=--duration`) or as `./--duration`.
fn value(parser: &mut lexopt::Parser, name: &str) -> Result<String, Failure> {
    let (v, attached) = any_value(parser, name)?;
    let looks_like_an_option =
        v.strip_prefix('-').is_some_and(|r| r.starts_with('-') || r.starts_with(char::is_alphabetic));
    if !attached && looks_like_an_option {
        return Err(usage(format!(
            "{name} needs a value, and `{v}` looks like an option (for a value that begins with a dash, write \
             {name}={v})"
        )));
    }
    Ok(v)
}

/// The value of option `name`, not empty, and whether it was attached (`--name=VALUE`).
fn any_value(parser: &mut lexopt::Parser, name: &str) -> Result<(String, bool), Failure> {
    let (v, attached) = match parser.optional_value() {
        Some(v) => (v, true),
        None => (parser.value().map_err(|e| usage(e.to_string()))?, false),
    };
    let v = v.into_string().map_err(|_| usage(format!("{name} must be UTF-8")))?;
    if v.is_empty() {
        return Err(usage(format!("{name} is empty: give a value")));
    }
    Ok((v, attached))
}

/// The value of option `name` as a number, `what` saying which numbers it takes (an option in
/// its place, `-inf` or `--seed`, is refused as no such number).
fn number<T: std::str::FromStr>(parser: &mut lexopt::Parser, name: &str, what: &str) -> Result<T, Failure> {
    let (text, _) = any_value(parser, name)?;
    limits::parse(name, &text, what).map_err(|e| usage(e.to_string()))
}

/// Reads the command line.
pub(crate) fn parse() -> Result<Invocation, Failure> {
    let f = Flags::read(&mut lexopt::Parser::from_env())?;
    let (verbosity, log_format) = (f.verbosity, f.log_format);
    Ok(Invocation { verbosity, log_format, command: command(f)? })
}

/// Refuses a FILE or a flag (of the `given` ones) that the command `name` does not take: it
/// would be ignored without a word, and `selftest --backend null` would still open the real
/// board. `run` checks its flags against its back end itself; `help` and `version` take none
/// but are given whatever else the line holds.
fn refuse_what_does_not_apply(name: &str, file: Option<&str>, given: &[(&str, bool)]) -> Result<(), Failure> {
    let (takes_file, flags): (bool, &[&str]) = match name {
        "verify" | "inspect" => (true, &["--method"]),
        "selftest" => (false, &["--id", "--calibration", "--serial", "--serial-wait", "--i2c"]),
        "stop-wheels" => (false, &["--serial", "--serial-wait"]),
        // Help is given whatever else the line holds.
        _ => return Ok(()),
    };
    if let (false, Some(file)) = (takes_file, file) {
        return Err(usage(format!("unexpected argument `{file}`: {name} takes no FILE")));
    }
    match given.iter().find(|(flag, on)| *on && !flags.contains(flag)) {
        Some((flag, _)) => Err(usage(format!("{flag} does not apply to {name}"))),
        None => Ok(()),
    }
}

/// Refuses a flag of the `given` ones that `run` on `backend` would ignore without a word: the
/// simulator gives each robot its id, seed and duration and records the run; only the real
/// e-puck has boards to open; only the simulator is waited for.
fn refuse_for_backend(backend: &Backend, given: &[(&str, bool)]) -> Result<(), Failure> {
    let (sim, epuck) = (matches!(backend, Backend::Sim(_)), matches!(backend, Backend::Epuck));
    let name = if sim {
        "sim"
    } else if epuck {
        "epuck"
    } else {
        "null"
    };
    let rules: [(bool, &[&str], &str); 3] = [
        (
            sim,
            &["--id", "--seed", "--duration", "--start-at", "--status", "--steps"],
            "the simulator (gianduja sim-serve) gives each robot its id, seed and duration, and records the run",
        ),
        (
            !epuck,
            &["--calibration", "--serial", "--serial-wait", "--i2c"],
            "only the real e-puck (--backend epuck) has boards to open",
        ),
        (!sim, &["--timeout"], "it bounds the wait for the simulator (--backend sim=HOST:PORT)"),
    ];
    for (applies, flags, why) in rules {
        let given_here = flags.iter().find(|f| given.iter().any(|(g, on)| *on && g == *f));
        if let (true, Some(flag)) = (applies, given_here) {
            return Err(usage(format!("{flag} does not apply to --backend {name}: {why}")));
        }
    }
    Ok(())
}

/// The command the words name, with the flags it takes.
fn command(f: Flags) -> Result<Cmd, Failure> {
    let given = f.given();
    let Flags { mut words, method, backend, seed, duration, start_at_ms, timeout, status, steps_log, board, .. } = f;
    // The version takes nothing else (found by the nineteenth probe: `--version run FILE
    // --backend epuck` printed it and exited 0, the run silently not done); help is given
    // whatever else the line holds.
    if words.first().map(String::as_str) == Some("version") {
        if let Some(extra) = words.get(1) {
            return Err(usage(format!("unexpected argument `{extra}`: --version takes no command or FILE")));
        }
        if let Some((flag, _)) = given.iter().find(|(_, on)| *on) {
            return Err(usage(format!("{flag} does not apply to --version")));
        }
    }
    if words.first().map(String::as_str) == Some("help") {
        words.truncate(1);
    }
    let mut words = words.into_iter();
    let name = words.next().ok_or_else(|| usage("no command given"))?;
    let file = words.next();
    if let Some(extra) = words.next() {
        return Err(usage(format!("unexpected argument `{extra}`")));
    }
    let needs_file = |what: &str| file.clone().ok_or_else(|| usage(format!("{what} needs a controller FILE")));
    refuse_what_does_not_apply(&name, file.as_deref(), &given)?;
    let command = match name.as_str() {
        "version" => Cmd::Version,
        "help" => Cmd::Help,
        "verify" => Cmd::Verify { file: needs_file("verify")?, method },
        "inspect" => Cmd::Inspect { file: needs_file("inspect")?, method },
        "selftest" => Cmd::Selftest(board),
        "stop-wheels" => Cmd::StopWheels { serial: board.serial, serial_wait: board.serial_wait },
        "run" => {
            let backend = match backend.as_deref() {
                Some("epuck") => Backend::Epuck,
                Some("null") => Backend::Null,
                Some(b) if b.starts_with("sim=") => Backend::Sim(sim_address(&b["sim=".len()..])?),
                Some(other) => {
                    return Err(usage(format!("unknown backend `{other}` (expected epuck, sim=HOST:PORT or null)")));
                }
                None => {
                    let what = if file.is_none() { "a controller FILE and --backend" } else { "--backend" };
                    return Err(usage(format!("run needs {what} (epuck, sim=HOST:PORT or null)")));
                }
            };
            refuse_for_backend(&backend, &given)?;
            let max_steps = duration.map(|s| (s / hal::CONTROL_PERIOD.as_secs_f64()).round() as u64);
            Cmd::Run(RunArgs {
                file: needs_file("run")?,
                method,
                backend,
                seed: seed.unwrap_or(0),
                max_steps,
                start_at_ms,
                status,
                steps_log,
                timeout: timeout.unwrap_or(SIM_TIMEOUT),
                board,
            })
        }
        other => return Err(usage(format!("unknown command `{other}`"))),
    };
    Ok(command)
}

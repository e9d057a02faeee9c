//! `epuck-runtime`: the robot's binary. Checks and shows controller files, and runs them on a
//! back end: the simulator over the lockstep protocol, or no hardware at all.

use std::path::Path;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use fsm_format::{Controller, Form, Method, automode, binary, describe};
use hal::Robot;
use hal::lockstep::{LinkError, LockstepRobot};
use hal::null::NullRobot;
use hal::rng::generator;
use runtime::run::{RunOptions, SystemClock};
use runtime::{Executor, tick};

const USAGE: &str = "\
usage: epuck-runtime <command> [options]

commands:
  verify FILE [--method M]     decode and validate a controller file; prints a one-line summary
  inspect FILE [--method M]    print the controller readably
  run FILE --backend BACKEND   run the controller
      --backend sim=HOST:PORT  drive one robot of a `gianduja sim-serve` world, in lockstep
      --backend null           no hardware: zero readings, commands dropped (dry run)
      --seed S                 controller seed (null backend; the simulator assigns its own)
      --duration SECONDS       stop after this long (null backend; default: until Ctrl-C)
      --id N                   robot id (null backend; default 0)
      --timeout SECONDS        longest wait for the simulator (sim backend; default 30)
  --version                    print the runtime and controller format versions

FILE is .gfsm (binary), .toml (text) or .automode (AutoMoDe string; --method names its method
when the file has no `# method:` line).";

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
    id: u8,
    timeout_s: f64,
}

fn main() -> ExitCode {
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
            Long("seed") => {
                o.seed = value(&mut parser, "--seed")?.parse().map_err(|_| usage("--seed needs an integer"))?
            }
            Long("duration") => {
                o.duration_s =
                    Some(value(&mut parser, "--duration")?.parse().map_err(|_| usage("--duration needs seconds"))?)
            }
            Long("id") => {
                o.id = value(&mut parser, "--id")?.parse().map_err(|_| usage("--id needs an integer 0-255"))?
            }
            Long("timeout") => {
                o.timeout_s = value(&mut parser, "--timeout")?.parse().map_err(|_| usage("--timeout needs seconds"))?
            }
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
        other => Err(usage(format!("unknown command `{other}`"))),
    }
}

fn run(o: &Options) -> Result<(), Failure> {
    let path = o.file.as_deref().ok_or_else(|| usage("run needs a controller FILE"))?;
    let controller = load(path, o.method)?;
    let backend = o.backend.as_deref().ok_or_else(|| usage("run needs --backend (sim=HOST:PORT or null)"))?;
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
    } else if backend == "null" {
        let mut robot = NullRobot::new(o.id);
        let mut executor = Executor::new(&controller, o.id).map_err(|e| failed(e.to_string()))?;
        let period = hal::CONTROL_PERIOD;
        let max_steps = o.duration_s.map(|s| (s / period.as_secs_f64()).round() as u64);
        let stop = AtomicBool::new(false);
        let report = runtime::run(
            &mut robot,
            &mut executor,
            &mut generator(o.seed),
            &SystemClock::new(),
            RunOptions { period, max_steps },
            &stop,
        )
        .map_err(|e| failed(e.to_string()))?;
        println!(
            "dry run: {} steps, {} overruns (worst {:?}), last command {:?}",
            report.steps, report.overruns, report.worst_overrun, robot.last
        );
        Ok(())
    } else {
        Err(usage(format!("unknown backend `{backend}` (expected sim=HOST:PORT or null)")))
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
        (Some(p), _) => format!("PFSM, {} states, {} transitions", p.states.len(), p.transition_count()),
        (None, Some(_)) => {
            format!("network, {} inputs × {} outputs", c.method.network_inputs(), c.method.network_outputs())
        }
        (None, None) => unreachable!("a controller is a PFSM or a network"),
    };
    format!("{} {body}, checksum {:08x} (format v{})", c.method, binary::checksum(c), binary::FORMAT_VERSION)
}

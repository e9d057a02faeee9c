//! `epuck-runtime`: the robot's binary. Checks and shows controller files; runs them on a
//! robot back end (`run`, added with the back ends).

use std::path::Path;
use std::process::ExitCode;

use fsm_format::{Controller, Form, Method, automode, binary, describe};

const USAGE: &str = "\
usage: epuck-runtime <command> [options]

commands:
  verify FILE [--method M]   decode and validate a controller file; prints a one-line summary
  inspect FILE [--method M]  print the controller readably
  --version                  print the runtime and controller format versions

FILE is .gfsm (binary), .toml (text) or .automode (AutoMoDe string; --method names its method
when the file has no `# method:` line).";

/// A failure with its exit code: 1 for a bad controller, 2 for bad usage.
struct Failure {
    code: u8,
    message: String,
}

fn usage(message: impl Into<String>) -> Failure {
    Failure { code: 2, message: format!("{}\n\n{USAGE}", message.into()) }
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("epuck-runtime: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}

fn run() -> Result<(), Failure> {
    use lexopt::prelude::*;
    let mut parser = lexopt::Parser::from_env();
    let mut command: Option<String> = None;
    let mut file: Option<String> = None;
    let mut method: Option<Method> = None;
    while let Some(arg) = parser.next().map_err(|e| usage(e.to_string()))? {
        match arg {
            Long("version") | Short('V') => {
                println!(
                    "epuck-runtime {} (controller format {}, text form {})",
                    env!("CARGO_PKG_VERSION"),
                    binary::FORMAT_VERSION,
                    fsm_format::text::TEXT_VERSION
                );
                return Ok(());
            }
            Long("help") | Short('h') => {
                println!("{USAGE}");
                return Ok(());
            }
            Long("method") => {
                let value = parser.value().map_err(|e| usage(e.to_string()))?;
                let name = value.string().map_err(|_| usage("--method needs a UTF-8 name"))?;
                method = Some(name.parse().map_err(|e: fsm_format::method::UnknownMethod| usage(e.to_string()))?);
            }
            Value(v) if command.is_none() => command = Some(v.string().map_err(|_| usage("bad command"))?),
            Value(v) if file.is_none() => file = Some(v.string().map_err(|_| usage("file names must be UTF-8"))?),
            other => return Err(usage(other.unexpected().to_string())),
        }
    }
    let command = command.ok_or_else(|| usage("no command given"))?;
    match command.as_str() {
        "verify" => {
            let path = file.ok_or_else(|| usage("verify needs a controller FILE"))?;
            let controller = load(&path, method)?;
            println!("ok: {path}: {}", summary(&controller));
            Ok(())
        }
        "inspect" => {
            let path = file.ok_or_else(|| usage("inspect needs a controller FILE"))?;
            let controller = load(&path, method)?;
            println!("{path}: {}", summary(&controller));
            print!("{}", describe::describe(&controller));
            Ok(())
        }
        "help" => {
            println!("{USAGE}");
            Ok(())
        }
        other => Err(usage(format!("unknown command `{other}`"))),
    }
}

fn load(path: &str, method: Option<Method>) -> Result<Controller, Failure> {
    let bad = |message: String| Failure { code: 1, message };
    let form = Form::from_path(path)
        .ok_or_else(|| bad(format!("{path}: unknown extension (expected .gfsm, .toml or .automode)")))?;
    let bytes = std::fs::read(Path::new(path)).map_err(|e| bad(format!("{path}: {e}")))?;
    let decoded = fsm_format::decode(form, &bytes, method, automode::Options::default())
        .map_err(|e| bad(format!("{path}: {e}")))?;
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

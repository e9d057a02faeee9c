//! `epuck-runtime`: the robot's binary. Checks and shows controller files, and runs them on a
//! back end: the real e-puck, the simulator over the lockstep protocol, or no hardware at all.
//!
//! # Layout
//! - [`cli`]: the typed command line;
//! - [`mission`]: a run with its status file, on any back end (`run`);
//! - [`board`]: the real e-puck's transports and calibration (`--backend epuck`, `selftest`,
//!   `stop-wheels`);
//! - [`status`]: the status file and the wait for a start time;
//! - [`signals`]: every signal that must stop the wheels;
//! - [`steplog`]: `--steps`, each step's readings and command.

mod board;
mod cli;
mod mission;
mod signals;
mod status;
mod steplog;

use std::io::Write;
use std::path::Path;
use std::process::ExitCode;

use fsm_format::{Controller, Method, automode, binary, describe};

use crate::cli::{Cmd, Failure, LogFormat, USAGE, failed};

fn main() -> ExitCode {
    let invocation = match cli::parse() {
        Ok(i) => i,
        Err(f) if hal::host::asks_for_json_logs() => {
            logging(0, LogFormat::Json);
            tracing::error!("{}", hal::host::printable_lines(&hal::host::error_lines(&f.message)));
            return ExitCode::from(f.code);
        }
        Err(f) => {
            // Before the logger exists (its level is one of the flags being read).
            hal::host::say_on_stderr(format_args!(
                "epuck-runtime: {}\n(`epuck-runtime --help` lists the commands and options)\n",
                hal::host::printable_lines(&hal::host::error_lines(&f.message))
            ));
            return ExitCode::from(f.code);
        }
    };
    logging(invocation.verbosity, invocation.log_format);
    match dispatch(invocation.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            // Paths, arguments and peers' words are in it: shown, not sent to the terminal. A
            // closed stdout has nothing to say.
            if !f.message.is_empty() {
                let message = hal::host::printable_lines(&hal::host::error_lines(&f.message));
                match invocation.log_format {
                    LogFormat::Json => tracing::error!("{message}"),
                    // As a usage error begins, not tracing's "ERROR" (found by the twenty-second
                    // probe: two forms for errors of one exit status).
                    LogFormat::Text => hal::host::say_on_stderr(format_args!("epuck-runtime: {message}\n")),
                }
            }
            ExitCode::from(f.code)
        }
    }
}

/// Diagnostics on stderr through `tracing`: warnings by default, `-v` info, `-vv` debug, `-q`
/// errors only, or `RUST_LOG`; one line per event, or JSON objects with `--log-format json`
/// (a robot's journal, a cluster's collector).
fn logging(verbosity: i8, log_format: LogFormat) {
    use std::io::IsTerminal;
    use tracing_subscriber::filter::LevelFilter;
    let from_flags = match verbosity {
        ..0 => LevelFilter::ERROR,
        0 => LevelFilter::WARN,
        1 => LevelFilter::INFO,
        _ => LevelFilter::DEBUG,
    };
    // RUST_LOG as a plain level (error, warn, info, debug, trace) when no flag is given.
    let level = match std::env::var("RUST_LOG").ok().and_then(|v| v.trim().parse::<LevelFilter>().ok()) {
        Some(env) if verbosity == 0 => env,
        _ => from_flags,
    };
    let builder = tracing_subscriber::fmt()
        .with_max_level(level)
        .with_writer(hal::host::diagnostics)
        .with_ansi(std::io::stderr().is_terminal())
        .with_target(false);
    let _ = match log_format {
        LogFormat::Text => builder.without_time().try_init(),
        LogFormat::Json => builder.json().try_init(),
    };
}

fn dispatch(command: Cmd) -> Result<(), Failure> {
    match command {
        Cmd::Version => out(&format!(
            "epuck-runtime {} (controller format {}, text form {}, lockstep protocol {})\n",
            env!("CARGO_PKG_VERSION"),
            binary::FORMAT_VERSION,
            fsm_format::text::TEXT_VERSION,
            hal::lockstep::PROTOCOL
        )),
        Cmd::Help => out(&format!("{USAGE}\n")),
        Cmd::Verify { file, method } => {
            let controller = load(&file, method)?;
            out(&format!("ok: {}: {}\n", hal::host::printable(&file), summary(&controller)))
        }
        Cmd::Inspect { file, method } => {
            let controller = load(&file, method)?;
            out(&format!(
                "{}: {}\n{}",
                hal::host::printable(&file),
                summary(&controller),
                describe::describe(&controller)
            ))
        }
        Cmd::Run(args) => mission::run(&args),
        Cmd::Selftest(args) => board::selftest(&args),
        Cmd::StopWheels { serial, serial_wait } => board::stop_wheels(serial.as_deref(), serial_wait),
    }
}

/// Prints `text` on stdout; a closed pipe (`... | head`, a dropped ssh session) ends the command
/// quietly, with the status of a process killed by SIGPIPE, as command-line tools do. It ends
/// by returning, not by exiting here, so that a robot still open is dropped first (its base
/// reset, its LEDs off).
pub(crate) fn out(text: &str) -> Result<(), Failure> {
    let mut stdout = std::io::stdout().lock();
    match stdout.write_all(text.as_bytes()).and_then(|()| stdout.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(Failure { code: 141, message: String::new() }),
        Err(e) => Err(failed(format!("cannot write to stdout: {e}"))),
    }
}

/// Most bytes a controller file may have (the largest controllers are a few kilobytes).
const MAX_CONTROLLER_BYTES: u64 = 1 << 20;

/// Reads and decodes a controller file, printing its warnings.
pub(crate) fn load(path: &str, method: Option<Method>) -> Result<Controller, Failure> {
    // The name as it may be shown: a file name's line breaks or escapes are not sent on.
    let shown = hal::host::printable(path);
    if !Path::new(path).exists() {
        return Err(failed(format!("{shown}: no such file")));
    }
    if Path::new(path).is_dir() {
        return Err(failed(format!("{shown} is a directory, not a controller file (.gfsm, .toml or .automode)")));
    }
    let form = fsm_format::Form::from_path(path)
        .ok_or_else(|| failed(format!("{shown}: unknown extension (expected .gfsm, .toml or .automode)")))?;
    // Bounded: a path to /dev/zero or a huge file is refused, not read into memory.
    let bytes =
        hal::host::read_bounded(Path::new(path), MAX_CONTROLLER_BYTES).map_err(|e| failed(format!("{shown}: {e}")))?;
    let decoded = fsm_format::decode(form, &bytes, method, automode::Options::default())
        .map_err(|e| failed(format!("{shown}: {e}")))?;
    for w in &decoded.warnings {
        tracing::warn!("{shown}: {w}");
    }
    Ok(decoded.controller)
}

/// One line saying what a controller is.
fn summary(c: &Controller) -> String {
    let body = match (c.pfsm(), c.network()) {
        (Some(p), _) => format!("PFSM, {}", p.size_text()),
        (None, Some(n)) => {
            let earlier = match n.floor {
                fsm_format::FloorInputs::Filtered => "",
                fsm_format::FloorInputs::EachSensor => {
                    ", ground inputs each sensor's level (an earlier build's network)"
                }
            };
            format!("network, {} inputs × {} outputs{earlier}", c.method.network_inputs(), c.method.network_outputs())
        }
        (None, None) => unreachable!("a controller is a PFSM or a network"),
    };
    format!("{} {body}, checksum {:08x} (format v{})", c.method, binary::checksum(c), binary::version_of(c))
}

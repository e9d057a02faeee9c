//! The `gianduja` command line: argument parsing and dispatch.

mod bench;
mod controller;
mod design;
mod evaluate;
mod experiment;
mod irace;
mod logging;
mod mpi;
mod parity;
mod progress;
mod replay;
mod sim_serve;
mod swarm;
mod values;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Automatic design of robot-swarm control software with local communication.
#[derive(Debug, Parser)]
#[command(name = "gianduja", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// More diagnostics on stderr: -v debug, -vv trace (RUST_LOG works too).
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
    /// Only warnings and errors on stderr (progress lines stay).
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    quiet: bool,
    /// Diagnostics as lines of text, or one JSON object per line for a cluster's log collector.
    #[arg(long, value_enum, global = true, default_value_t = logging::LogFormat::Text)]
    log_format: logging::LogFormat,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Design a controller for a mission with a method (the main job).
    Design(design::Design),
    /// Import, export, convert and show controller files.
    #[command(subcommand)]
    Controller(controller::Command),
    /// Score a controller over simulated runs of a mission.
    Evaluate(evaluate::Evaluate),
    /// Run an experiment plan: many designs and their evaluations (resumable).
    Experiment(experiment::Experiment),
    /// Merge an experiment's results into tables, figures and a report.
    Report(experiment::Report),
    /// Animate a trace as a self-contained HTML page, or draw it as PNG frames.
    Replay(replay::Replay),
    /// Score a tracked run of real robots (CSV of poses) with the mission's objective.
    ScoreTracking(experiment::ScoreTracking),
    /// Time the simulator on the paper's missions (ms per run, robot-steps per second).
    Bench(bench::Bench),
    /// Score the same controllers in our simulator and in ARGoS3, side by side.
    Parity(parity::Parity),
    /// Host a simulated world for `epuck-runtime run --backend sim=HOST:PORT` processes.
    SimServe(sim_serve::SimServe),
    /// Install a controller (and the robot binary) on robots over ssh, or roll it back.
    Flash(swarm::Flash),
    /// Start, stop or query the runtime on every robot.
    #[command(subcommand)]
    Swarm(swarm::Swarm),
    /// Work with the real irace (R): export a scenario that tunes a method with our simulator.
    #[command(subcommand)]
    Irace(irace::Irace),
}

/// Runs the command line and returns the process exit code.
pub fn main() -> ExitCode {
    stdout_failures_end_plainly();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            if e.use_stderr() && hal::host::asks_for_json_logs() {
                logging::init(0, false, logging::LogFormat::Json);
                let said = e.render().to_string();
                let said = said.trim().strip_prefix("error: ").unwrap_or(said.trim());
                tracing::error!("{}", crate::text::printable(said));
                return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
            }
            // Help and the version go to stdout, and a failed write there is an error; a usage
            // error goes to stderr, where a failure could be told to no one.
            let printed = e.print().and_then(|()| std::io::Write::flush(&mut std::io::stdout()));
            return match printed {
                Err(why) if !e.use_stderr() => unwritable_stdout(&why),
                _ => ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2)),
            };
        }
    };
    logging::init(cli.verbose, cli.quiet, cli.log_format);
    let log_format = cli.log_format;
    // A design or an experiment stops at a signal with a checkpoint, and flash and swarm end
    // their ssh sessions: their own handlers (experiment's modes that keep no checkpoint install
    // this one themselves). Every other command ends as the signal would end it, its temporary
    // files removed first.
    if !matches!(cli.command, Command::Design(_) | Command::Experiment(_) | Command::Flash(_) | Command::Swarm(_)) {
        end_tidily_on_signals();
    }
    let result = match cli.command {
        Command::Design(d) => design::run(d),
        Command::Controller(c) => controller::run(c),
        Command::Evaluate(e) => evaluate::run(e),
        Command::Bench(b) => bench::run(b),
        Command::Parity(p) => parity::run(p),
        Command::Experiment(e) => experiment::run(e),
        Command::Report(r) => experiment::report(r),
        Command::ScoreTracking(s) => experiment::score_tracking(s),
        Command::Replay(r) => replay::run(r),
        Command::SimServe(s) => sim_serve::run(s),
        Command::Flash(f) => swarm::flash(f),
        Command::Swarm(s) => swarm::swarm(s),
        Command::Irace(i) => irace::run(i),
    };
    // What `print!` left in the buffer: its write error would otherwise be lost at exit.
    if result.is_ok()
        && let Err(why) = std::io::Write::flush(&mut std::io::stdout())
    {
        return unwritable_stdout(&why);
    }
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // An error may quote an input file (a TOML snippet, a CSV header): its control
            // characters are shown, not sent to the terminal.
            let message = crate::text::printable(&hal::host::error_lines(&format!("{e:#}")));
            // A collector reading JSON lines gets the error that ended the run as one (unless
            // RUST_LOG=off silences every diagnostic: the error is still said).
            if log_format == logging::LogFormat::Json && tracing::enabled!(tracing::Level::ERROR) {
                tracing::error!("{message}");
            } else {
                hal::host::say_on_stderr(format_args!("gianduja: error: {message}\n"));
            }
            ExitCode::FAILURE
        }
    }
}

/// Makes Ctrl-C (SIGINT), SIGTERM (Slurm's preemption, time limit and `scancel`) and SIGHUP (a
/// closed terminal) set `flag`, so that a long job saves its checkpoint and stops; `job` names it
/// in the warning if that fails. A SIGHUP that is ignored (`nohup gianduja ...`) stays ignored.
pub(super) fn interrupt_on_signals(flag: &'static std::sync::atomic::AtomicBool, job: &str) {
    use signal_hook::consts::{SIGHUP, SIGTERM};
    let set = || flag.store(true, std::sync::atomic::Ordering::SeqCst);
    let mut signals = vec![SIGTERM];
    if !ignored(SIGHUP) {
        signals.push(SIGHUP);
    }
    let installed = ctrlc::set_handler(set).map_err(|e| e.to_string()).and_then(|()| {
        let mut caught = signal_hook::iterator::Signals::new(&signals).map_err(|e| e.to_string())?;
        std::thread::spawn(move || caught.forever().for_each(|_| set()));
        Ok(())
    });
    if let Err(e) = installed {
        tracing::warn!(
            "Ctrl-C, SIGTERM or SIGHUP will end the {job} without a last checkpoint (the handler failed: {e})"
        );
    }
}

/// Makes SIGINT, SIGTERM and SIGHUP end this process as they would, after removing the
/// temporary files of its atomic writes ([`crate::files::end_by_signal`]). A signal this process
/// was started ignoring (SIGHUP under `nohup`, SIGINT for a job a script put in the background)
/// stays ignored.
pub(super) fn end_tidily_on_signals() {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let signals: Vec<i32> = [SIGINT, SIGTERM, SIGHUP].into_iter().filter(|&s| !ignored(s)).collect();
    match signal_hook::iterator::Signals::new(&signals) {
        Ok(mut caught) => {
            std::thread::spawn(move || {
                if let Some(signal) = caught.forever().next() {
                    crate::files::end_by_signal(signal);
                }
            });
        }
        Err(e) => tracing::debug!("a signal will leave the temporary files of unfinished writes: {e}"),
    }
}

/// Whether this process ignores `signal` (as `nohup` starts it for SIGHUP), from
/// /proc/self/status.
fn ignored(signal: i32) -> bool {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let ignored = status.lines().find_map(|l| l.strip_prefix("SigIgn:")).map(str::trim);
    // Signal n is bit n − 1.
    let bit = 1u64.checked_shl(signal as u32 - 1).unwrap_or(0);
    ignored.and_then(|mask| u64::from_str_radix(mask, 16).ok()).is_some_and(|mask| mask & bit != 0)
}

/// The end of a command whose standard output cannot be written: quietly with status 141 for a
/// reader gone (`| head`), as if killed by SIGPIPE; else (a full disk, `> /dev/full`) an error.
fn unwritable_stdout(why: &std::io::Error) -> ExitCode {
    if why.kind() == std::io::ErrorKind::BrokenPipe {
        return ExitCode::from(141);
    }
    hal::host::say_on_stderr(format_args!("gianduja: error: cannot write to standard output: {why}\n"));
    ExitCode::FAILURE
}

/// `gianduja ... | head` closes our stdout early, and `println!` then panics. End quietly
/// instead, as command-line tools do (status 141, as if killed by SIGPIPE). Any other failure
/// to write stdout (a full disk) ends the command where the panic would have, with a message
/// and status 1.
fn stdout_failures_end_plainly() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let message = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if let Some(why) = message.strip_prefix("failed printing to stdout") {
            if why.contains("Broken pipe") {
                std::process::exit(141);
            }
            hal::host::say_on_stderr(format_args!("gianduja: error: cannot write to standard output{why}\n"));
            std::process::exit(1);
        }
        default(info);
    }));
}

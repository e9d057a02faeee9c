//! `gianduja flash` and `gianduja swarm`: controllers onto robots, runs started and stopped
//! together, over ssh.

use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};

use crate::fleet::robots::{self, RobotSpec};
use crate::fleet::swarm::{self, Operation, Payload, RobotBinary, RobotProgress, Row, Start};

/// Which robots: named one by one, or by a robots file (either is said to be needed).
#[derive(Debug, Args)]
#[group(id = "which", required = true, multiple = false)]
pub(super) struct Which {
    /// A robot's host (repeatable); it gets the default settings (docs/robot.md).
    #[arg(long = "robot", value_name = "HOST")]
    hosts: Vec<String>,
    /// The robots file (TOML): names, hosts, ids, directories, ssh options.
    #[arg(long, value_name = "FILE")]
    robots: Option<PathBuf>,
}

/// How many robots are worked on at once (a start reaches them all at once).
#[derive(Debug, Args)]
pub(super) struct Jobs {
    /// At most this many robots at once.
    #[arg(long = "jobs", value_name = "N", default_value_t = 10, value_parser = super::values::count)]
    at_once: usize,
}

impl Which {
    fn resolve(&self) -> Result<Vec<RobotSpec>> {
        match &self.robots {
            Some(file) => robots::load(file),
            None => robots::from_hosts(&self.hosts),
        }
    }
}

#[derive(Debug, Args)]
pub(super) struct Flash {
    /// The controller (.gfsm, .toml or .automode); installed on the robots as controller.gfsm.
    #[arg(required_unless_present = "rollback")]
    controller: Option<PathBuf>,
    #[command(flatten)]
    which: Which,
    #[command(flatten)]
    jobs: Jobs,
    /// Also install this robot binary where a robot's differs (target/robot/epuck-runtime).
    #[arg(long, value_name = "PATH")]
    runtime: Option<PathBuf>,
    /// Restore each robot's previous controller instead.
    #[arg(long, conflicts_with_all = ["controller", "runtime"])]
    rollback: bool,
}

#[derive(Debug, Subcommand)]
pub(super) enum Swarm {
    /// Start the installed controller on every robot at one agreed time.
    Start {
        #[command(flatten)]
        which: Which,
        /// Seconds from now to the common start (time for every robot to be reached; at most a
        /// day).
        #[arg(long = "in", value_name = "SECONDS", default_value_t = 5.0, value_parser = super::values::start_delay)]
        delay_s: f64,
        /// Stop after this long, in whole 0.1 s steps (default: until `gianduja swarm stop`).
        #[arg(long, value_name = "SECONDS", value_parser = super::values::run_duration)]
        duration: Option<f64>,
        /// The swarm seed (robot i draws from robot_seed(S, i), as robot i of a simulated run).
        #[arg(long, value_parser = super::values::seed)]
        seed: Option<u64>,
    },
    /// Stop every robot (SIGTERM: the wheels stop, the base is reset).
    Stop {
        #[command(flatten)]
        which: Which,
        #[command(flatten)]
        jobs: Jobs,
    },
    /// Which robot has which controller installed, and what runs.
    Status {
        #[command(flatten)]
        which: Which,
        #[command(flatten)]
        jobs: Jobs,
    },
}

/// The first of SIGTERM, SIGINT and SIGHUP this process gets: its name and number. A SIGHUP
/// that is ignored (`nohup gianduja flash ...`) stays ignored.
async fn a_signal() -> (&'static str, i32) {
    use tokio::signal::unix::{SignalKind, signal};
    let (Ok(mut term), Ok(mut int)) = (signal(SignalKind::terminate()), signal(SignalKind::interrupt())) else {
        // Without handlers the signals end this process as before.
        return std::future::pending().await;
    };
    let mut hup = if super::ignored(signal_hook::consts::SIGHUP) { None } else { signal(SignalKind::hangup()).ok() };
    let hangup = async {
        match &mut hup {
            Some(hup) => hup.recv().await,
            None => std::future::pending().await,
        }
    };
    tokio::select! {
        _ = term.recv() => ("SIGTERM", 15),
        _ = int.recv() => ("SIGINT", 2),
        _ = hangup => ("SIGHUP", 1),
    }
}

/// Runs `operation` with a progress line, prints the table, fails if any robot failed.
fn execute(what: &str, robots: &[RobotSpec], operation: Operation, jobs: usize) -> Result<()> {
    let board = RobotProgress::new(robots.len());
    let names: Vec<String> = robots.iter().map(|r| r.name.clone()).collect();
    let runtime = tokio::runtime::Builder::new_current_thread().enable_all().build().context("starting tokio")?;
    let tty = std::io::stderr().is_terminal();
    let rows: Result<Vec<Row>, (&str, i32)> = runtime.block_on(async {
        // The progress line, on a terminal only.
        let ticker = tty.then(|| {
            let board = board.clone();
            let what = what.to_string();
            tokio::spawn(async move {
                loop {
                    tokio::time::sleep(Duration::from_millis(200)).await;
                    let (done, failed, to_go) = board.counts();
                    let busy = board.busy(&names, 3).join(", ");
                    hal::host::say_on_stderr(format_args!(
                        "\r{what}: {done} done, {failed} failed, {to_go} to go  {busy}\x1b[K"
                    ));
                    let _ = std::io::stderr().flush();
                }
            })
        });
        // A signal drops the steps under way, and with them their ssh processes (killed on
        // drop), which would otherwise go on driving the robots after this process.
        // Signal first: Ctrl-C at a terminal also ends the steps' ssh (one process group), and
        // the signal, not those ends, is what happened.
        let rows = tokio::select! {
            biased;
            signal = a_signal() => Err(signal),
            rows = swarm::run_all(robots, operation, jobs, board.clone()) => Ok(rows),
        };
        if let Some(t) = ticker {
            t.abort();
        }
        rows
    });
    if tty {
        hal::host::say_on_stderr(format_args!("\r\x1b[K\n"));
    }
    // The robots' steps are tasks of this runtime: shutting it down ends them and their ssh.
    drop(runtime);
    let rows = match rows {
        Ok(rows) => rows,
        Err((signal, number)) => {
            hal::host::say_on_stderr(format_args!(
                "gianduja: error: {what}: stopped by {signal}; the steps under way on the robots were cut off \
                 (their ssh ended): see `gianduja swarm status`\n"
            ));
            // As a process ended by the signal would (the steps' ssh processes are gone).
            std::process::exit(128 + number);
        }
    };
    print!("{}", swarm::table(&rows));
    let failed = rows.iter().filter(|r| !r.ok).count();
    if failed > 0 {
        if failed == rows.len() {
            bail!("{what}: every robot failed ({failed}, see above)");
        }
        let others = if rows.len() - failed == 1 { "the other is done" } else { "the others are done" };
        bail!("{what}: {failed} of {} failed (see above); {others}", crate::text::counted(rows.len(), "robot"));
    }
    Ok(())
}

pub(super) fn flash(a: Flash) -> Result<()> {
    let robots = a.which.resolve()?;
    if a.rollback {
        return execute("rollback", &robots, Operation::Rollback, a.jobs.at_once);
    }
    let path = a.controller.as_ref().expect("clap requires it without --rollback");
    let controller = crate::files::read_controller_of_its_method(path)?;
    let checksum = fsm_format::binary::checksum(&controller);
    // Real runs are imported as the runs of the design that made the controller: one changed
    // since would have its runs counted as that design's.
    if let Some(recorded) = crate::experiment::recorded_checksum(path).filter(|&r| r != checksum) {
        tracing::warn!(
            "{} is not the controller its design made (its result records checksum {recorded:08x}, the file's is \
             {checksum:08x}): runs of it imported into the experiment would count as that design's",
            path.display()
        );
    }
    let runtime = match &a.runtime {
        Some(p) => {
            let bytes = crate::files::read_bounded(p, crate::files::limit::BINARY, "the runtime")?;
            // A text file would run as a shell script on the robot.
            if !bytes.starts_with(b"\x7fELF") {
                bail!("--runtime {}: not a program (the robot's epuck-runtime is an ELF executable)", p.display());
            }
            Some(RobotBinary::new(bytes))
        }
        None => None,
    };
    let payload = Payload { controller: fsm_format::binary::encode(&controller), checksum, runtime };
    println!(
        "flashing {} ({} {}, checksum {:08x}) to {}",
        hal::host::shown(path),
        controller.method,
        if controller.pfsm().is_some() { "PFSM" } else { "network" },
        payload.checksum,
        crate::text::counted(robots.len(), "robot")
    );
    execute("flash", &robots, Operation::Flash(Arc::new(payload)), a.jobs.at_once)
}

pub(super) fn swarm(s: Swarm) -> Result<()> {
    match s {
        Swarm::Start { which, delay_s, duration, seed } => {
            let robots = which.resolve()?;
            if !(delay_s >= 0.0) || !delay_s.is_finite() {
                bail!("--in needs a number of seconds, not {delay_s}");
            }
            let at_unix_ms = hal::host::unix_ms() + (delay_s * 1000.0) as u64;
            println!("starting {} at {at_unix_ms} (in {delay_s} s)", crate::text::counted(robots.len(), "robot"));
            let start = Start { at_unix_ms, duration_s: duration, seed };
            // Every robot at once: a start must not wait for a batch ahead of it.
            execute("start", &robots, Operation::Start(start), robots.len())
        }
        Swarm::Stop { which, jobs } => {
            let robots = which.resolve()?;
            execute("stop", &robots, Operation::Stop, jobs.at_once)
        }
        Swarm::Status { which, jobs } => {
            let robots = which.resolve()?;
            execute("status", &robots, Operation::Status, jobs.at_once)
        }
    }
}

//! `gianduja sim-serve`: host a simulated world for robot processes.

use std::net::TcpListener;
use std::time::Duration;

use anyhow::{Context, Result, bail};
use clap::Args;

use crate::evaluate::scenario::Scenario;
use crate::evaluate::serve::{Timeouts, serve};

#[derive(Debug, Args)]
pub(super) struct SimServe {
    /// The mission (built-in name or file).
    #[arg(long)]
    mission: String,
    /// The simulation model: design, pseudo-reality, or a model file.
    #[arg(long, default_value = "design")]
    model: String,
    /// Evaluation seed; the run is run `--run` of it, as in `gianduja evaluate`.
    #[arg(long, default_value_t = 1, value_parser = super::values::seed)]
    seed: u64,
    /// Which run of the seed.
    #[arg(long, default_value_t = 0, value_parser = super::values::seed)]
    run: u64,
    /// TCP port (0 = any free one; the chosen port is printed).
    #[arg(long, value_parser = super::values::port)]
    port: u16,
    /// Address to listen on.
    #[arg(long, default_value = "127.0.0.1")]
    host: String,
    /// Seconds to wait for all robots to join (each robot's Hello must come whole by then).
    #[arg(long, default_value = "60", value_parser = super::values::timeout)]
    join_timeout: Duration,
    /// Seconds to wait for one robot's whole command in a step.
    #[arg(long, default_value = "5", value_parser = super::values::timeout)]
    step_timeout: Duration,
}

pub(super) fn run(a: SimServe) -> Result<()> {
    let scenario = Scenario::load(&a.mission, &a.model)?;
    // `[::1]` as the robots' `sim=[::1]:PORT` writes it (found by the twenty-third probe).
    let host = a.host.strip_prefix('[').and_then(|h| h.strip_suffix(']')).unwrap_or(&a.host);
    let listener =
        TcpListener::bind((host, a.port)).with_context(|| format!("cannot listen on {}:{}", a.host, a.port))?;
    let address = listener.local_addr()?;
    println!("listening on {address}");
    let timeouts = Timeouts { join: a.join_timeout, step: a.step_timeout };
    let served = serve(&listener, &scenario, a.seed, a.run, timeouts, &mut hal::host::diagnostics())?;
    // A run whose robots failed has no score to give: stdout, which scripts read, says nothing.
    if !served.failures.is_empty() {
        bail!(
            "{} failed during the run; the run's score ({}) does not reflect the controller",
            crate::text::counted(served.failures.len(), "robot"),
            served.score
        );
    }
    println!("score {}", served.score);
    Ok(())
}

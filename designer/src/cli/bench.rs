//! `gianduja bench`: simulator speed on the paper's missions.

use anyhow::Result;
use clap::Args;

use crate::bench::{bench, rss_mib};

/// Median CPU time of ARGoS3 3.0.0-beta48 + argos3-epuck for one 120 s run of 20 e-pucks on
/// these machines (200 runs of published controllers), seconds.
const ARGOS_SECONDS_PER_RUN: f64 = 0.58;

#[derive(Debug, Args)]
pub(super) struct Bench {
    /// Runs per mission.
    #[arg(long, default_value_t = 200)]
    runs: u64,
    /// Missions to time (default: the six of the paper).
    #[arg(long)]
    mission: Vec<String>,
}

pub(super) fn run(a: Bench) -> Result<()> {
    let missions = if a.mission.is_empty() {
        ["aggregation", "stop", "decision", "beacon-aggregation", "beacon-stop", "beacon-decision"]
            .map(String::from)
            .to_vec()
    } else {
        a.mission
    };
    let before = rss_mib();
    let rows = bench(&missions, a.runs)?;
    println!("{} runs per line, one core, design model, 20 robots, 120 s", a.runs);
    println!(
        "{:<22} {:<12} {:>10} {:>16} {:>12} {:>10}",
        "mission", "method", "ms/run", "robot-steps/s", "vs ARGoS3", "median"
    );
    for r in &rows {
        println!(
            "{:<22} {:<12} {:>10.2} {:>16.0} {:>11.0}x {:>10}",
            r.mission,
            r.method.name(),
            r.ms_per_run,
            r.robot_steps_per_s,
            ARGOS_SECONDS_PER_RUN * 1000.0 / r.ms_per_run,
            r.median_score
        );
    }
    if let (Some(before), Some(after)) = (before, rss_mib()) {
        println!("resident memory: {before:.1} MiB before, {after:.1} MiB after {} runs", a.runs * rows.len() as u64);
    }
    Ok(())
}

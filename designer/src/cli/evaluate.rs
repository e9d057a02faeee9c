//! `gianduja evaluate`: score a controller over runs of a mission.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use serde_json::json;

use crate::engine::{Engine, Local, Task};
use crate::evaluate::{run_observed, run_seed};
use crate::files::{read_controller, write_atomic};
use crate::scenario::{Scenario, cannot_hear};
use crate::stats::Summary;
use crate::trace::Recorder;

#[derive(Debug, Args)]
pub(super) struct Evaluate {
    /// The controller file (.gfsm, .toml or .automode).
    controller: PathBuf,
    /// A built-in mission (aggregation, stop, decision, beacon-aggregation, beacon-stop,
    /// beacon-decision, each also with @reference) or a mission file.
    #[arg(long)]
    mission: String,
    /// The simulation model: design, pseudo-reality, or a model file.
    #[arg(long, default_value = "design")]
    model: String,
    /// Number of runs.
    #[arg(long, default_value_t = 10)]
    runs: u64,
    /// Evaluation seed: run i uses run seed derive_seed(seed, i).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Worker threads (0 = one per core). The scores do not depend on it.
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    format: Format,
    /// Write a trace of one run to this file (JSON Lines, see docs/formats.md).
    #[arg(long)]
    trace: Option<PathBuf>,
    /// The run to trace (or to replay).
    #[arg(long, default_value_t = 0)]
    trace_run: u64,
    /// Write an animated replay of that run (a self-contained HTML page).
    #[arg(long, value_name = "PAGE")]
    replay: Option<PathBuf>,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum Format {
    /// A table and a summary.
    Text,
    /// One JSON object.
    Json,
    /// run,seed,score lines.
    Csv,
}

pub(super) fn run(a: Evaluate) -> Result<()> {
    if a.runs == 0 {
        bail!("--runs must be at least 1");
    }
    let controller = read_controller(&a.controller, None, false)?;
    let scenario = Scenario::load(&a.mission, &a.model)?;
    if let Some(why) = cannot_hear(controller.method, &scenario.mission) {
        eprintln!("warning: {why}");
    }
    let seeds: Vec<u64> = (0..a.runs).map(|i| run_seed(a.seed, i)).collect();
    let tasks: Vec<Task<'_>> = seeds.iter().map(|&s| Task { controller: &controller, run_seed: s }).collect();
    let engine = Local::new(scenario, a.threads);
    let scores = engine.scores(&tasks)?;
    let scenario = engine.scenario();

    if a.trace.is_some() || a.replay.is_some() {
        if a.trace_run >= a.runs {
            bail!("--trace-run {} is not one of the {} runs", a.trace_run, a.runs);
        }
        let traced_seed = run_seed(a.seed, a.trace_run);
        let world = sim_hal::World::new(&scenario.mission, &scenario.model, traced_seed)?;
        let header =
            Recorder::header(scenario, &controller, &a.controller.display().to_string(), a.seed, a.trace_run, &world);
        let mut recorder = Recorder::new(header);
        let score =
            run_observed(&controller, &scenario.mission, &scenario.model, traced_seed, |w, e| recorder.record(w, e))?;
        debug_assert_eq!(score, scores[a.trace_run as usize]);
        let text = recorder.into_text();
        if let Some(path) = &a.trace {
            write_atomic(path, text.as_bytes()).with_context(|| format!("cannot write trace {}", path.display()))?;
            eprintln!("wrote trace of run {} to {}", a.trace_run, path.display());
        }
        if let Some(page) = &a.replay {
            let trace = crate::replay::read(&text, "the traced run")?;
            super::replay::write_page(&trace, page)?;
        }
    }

    let summary = Summary::of(&scores).expect("at least one run");
    match a.format {
        Format::Json => {
            let runs: Vec<_> =
                (0..a.runs as usize).map(|i| json!({"run": i, "seed": seeds[i], "score": scores[i]})).collect();
            let out = json!({
                "controller": a.controller.display().to_string(),
                "method": controller.method.name(),
                "mission": scenario.mission.name,
                "model": scenario.model.name,
                "seed": a.seed,
                "runs": runs,
                "scores": scores,
                "summary": summary,
            });
            println!("{}", serde_json::to_string_pretty(&out)?);
        }
        Format::Csv => {
            println!("run,seed,score");
            for (i, (s, score)) in seeds.iter().zip(&scores).enumerate() {
                println!("{i},{s},{score}");
            }
        }
        Format::Text => {
            println!(
                "{} ({}) on {} under the {} model, {} runs, seed {}",
                a.controller.display(),
                controller.method,
                scenario.mission.name,
                scenario.model.name,
                a.runs,
                a.seed
            );
            for (i, score) in scores.iter().enumerate() {
                println!("  run {i:>4}  score {score}");
            }
            println!(
                "median {}  q1 {}  q3 {}  min {}  max {}  mean {:.2}",
                summary.median, summary.q1, summary.q3, summary.min, summary.max, summary.mean
            );
        }
    }
    Ok(())
}

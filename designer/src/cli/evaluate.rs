//! `gianduja evaluate`: score a controller over runs of a mission.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use serde_json::json;

use crate::evaluate::engine::{Engine, Task, Threads};
use crate::evaluate::scenario::{Scenario, cannot_hear, given_mission_file, given_model_file};
use crate::evaluate::{run_observed, run_seed};
use crate::experiment::stats::Summary;
use crate::files::write_atomic;
use crate::view::trace::Recorder;

/// `evaluate --format json`: written as it is serialised, run by run, so that 10⁷ runs take
/// their scores' memory, not a document's (found by the fifteenth probe: 12.9 GB).
#[derive(serde::Serialize)]
struct Evaluated<'a> {
    controller: String,
    method: &'a str,
    mission: &'a str,
    /// The mission file given, where one was: its `name` may be a built-in's.
    #[serde(skip_serializing_if = "Option::is_none")]
    mission_file: Option<&'a str>,
    model: &'a str,
    #[serde(skip_serializing_if = "Option::is_none")]
    model_file: Option<&'a str>,
    seed: u64,
    runs: Runs<'a>,
    scores: &'a [f64],
    summary: Summary,
}

/// Each run's number, seed and score, as a JSON array of objects.
struct Runs<'a> {
    seeds: &'a [u64],
    scores: &'a [f64],
}

impl serde::Serialize for Runs<'_> {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        #[derive(serde::Serialize)]
        struct Run {
            run: usize,
            seed: u64,
            score: f64,
        }
        let runs = self.seeds.iter().zip(self.scores).enumerate();
        serializer.collect_seq(runs.map(|(run, (&seed, &score))| Run { run, seed, score }))
    }
}

/// Writes `value` as pretty JSON and a newline to stdout, as it is serialised. A closed stdout
/// (`| head`) ends the command quietly, as `println!` does here (status 141).
fn print_json(value: &impl serde::Serialize) -> Result<()> {
    use std::io::Write as _;
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    let written = serde_json::to_writer_pretty(&mut out, value)
        .map_err(std::io::Error::from)
        .and_then(|()| writeln!(out))
        .and_then(|()| out.flush());
    match written {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => std::process::exit(141),
        Err(e) => Err(e).context("cannot write to standard output"),
    }
}

#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("traced").args(["trace", "replay"]).multiple(true)))]
pub(super) struct Evaluate {
    /// The controller file (.gfsm, .toml or .automode).
    controller: PathBuf,
    /// The mission: aggregation, stop, decision, beacon-aggregation, beacon-stop, beacon-decision;
    /// NAME@reference for the published scores' objective (stop and the beacon missions);
    /// NAME@argos for the objective of the ARGoS3 stack; or a mission file.
    #[arg(long)]
    mission: String,
    /// The simulation model: design, pseudo-reality, or a model file.
    #[arg(long, default_value = "design")]
    model: String,
    /// Number of runs.
    #[arg(long, default_value_t = 10, value_parser = super::values::runs)]
    runs: u64,
    /// Evaluation seed: run i uses run seed derive_seed(seed, i).
    #[arg(long, default_value_t = 1, value_parser = super::values::seed)]
    seed: u64,
    /// Worker threads (0 = one per core). The scores do not depend on it.
    #[arg(long, default_value_t = 0, value_parser = super::values::threads)]
    threads: usize,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    format: Format,
    /// Write a trace of one run to this file (JSON Lines, see docs/formats.md).
    #[arg(long)]
    trace: Option<PathBuf>,
    /// The run to trace (or to replay).
    #[arg(long, default_value_t = 0, requires = "traced", value_parser = super::values::seed)]
    trace_run: u64,
    /// Write an animated replay of that run (a self-contained HTML page).
    #[arg(long, value_name = "PAGE")]
    replay: Option<PathBuf>,
    /// Where the runs happen: our simulator, or the user's ARGoS3 + AutoMoDe-Gianduja (the
    /// controller exported as its AutoMoDe string; scored by the reference loop functions).
    #[arg(long, value_enum, default_value_t = EngineKind::Gianduja)]
    engine: EngineKind,
    /// The ARGoS3 installation's configuration (default: $GIANDUJA_ARGOS, then
    /// ~/.config/gianduja/argos.toml; see docs/fidelity.md).
    #[arg(long, value_name = "FILE")]
    argos_config: Option<PathBuf>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum EngineKind {
    /// Our simulator.
    Gianduja,
    /// ARGoS3 with AutoMoDe-Gianduja's `automode_main`.
    Argos,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Format {
    /// A table and a summary.
    Text,
    /// One JSON object.
    Json,
    /// run,seed,score lines.
    Csv,
}

/// Refuses a trace or replay page that would be written over the controller, the mission, the
/// model or each other, or cannot be written, before any run.
fn check_files(a: &Evaluate) -> Result<()> {
    let inputs = [
        ("the controller", a.controller.as_path()),
        ("the mission", std::path::Path::new(&a.mission)),
        ("the model", std::path::Path::new(&a.model)),
    ];
    let outputs: Vec<(&str, &std::path::Path)> = [("--trace", &a.trace), ("--replay", &a.replay)]
        .into_iter()
        .filter_map(|(w, p)| Some((w, p.as_deref()?)))
        .collect();
    crate::files::check_outputs(&inputs, &outputs)?;
    // A JSON or CSV report is for a program to read, and must be all of the standard output:
    // the trace or page before it there would leave it unreadable (found by the twenty-first
    // probe). A table for people may follow a trace.
    if a.format != Format::Text
        && let Some((what, _)) = outputs.iter().find(|(_, p)| crate::files::is_standard_output(p))
    {
        let report = if a.format == Format::Json { "JSON" } else { "CSV" };
        bail!("{what} is the standard output, which the {report} report must have to itself: give it a file");
    }
    if let Some(trace) = &a.trace {
        crate::view::trace::refuse_anothers("--trace", trace)?;
    }
    if let Some(page) = &a.replay {
        crate::view::replay::refuse_anothers("--replay", page)?;
    }
    Ok(())
}

/// Refuses options that cannot go together, before the runs: a mistake costs nothing and leaves
/// no trace file behind.
fn check_options(a: &Evaluate) -> Result<()> {
    if a.runs == 0 {
        bail!("--runs must be at least 1");
    }
    // Not ignored without a word (found by the twenty-second probe).
    if a.argos_config.is_some() && a.engine != EngineKind::Argos {
        bail!("--argos-config applies only with --engine argos: our simulator needs no ARGoS3");
    }
    if a.trace.is_some() || a.replay.is_some() {
        if a.trace_run >= a.runs {
            bail!("--trace-run {} is not one of the {} runs", a.trace_run, a.runs);
        }
        if let Some(page) = &a.replay {
            super::replay::check_page_name(page)?;
        }
    }
    check_files(a)
}

pub(super) fn run(a: Evaluate) -> Result<()> {
    check_options(&a)?;
    let controller = crate::files::read_controller_of_its_method(&a.controller)?;
    let scenario = Scenario::load(&a.mission, &a.model)?;
    if a.trace.is_some() || a.replay.is_some() {
        crate::view::trace::check_length(&scenario.mission)?;
    }
    if let Some(why) = cannot_hear(controller.method, &scenario.mission) {
        tracing::warn!("{why}");
    }
    let seeds: Vec<u64> = (0..a.runs).map(|i| run_seed(a.seed, i)).collect();
    if a.engine == EngineKind::Argos {
        return run_argos(&a, &controller, &scenario, &seeds);
    }
    let tasks: Vec<Task<'_>> = seeds.iter().map(|&s| Task { controller: &controller, run_seed: s }).collect();
    let engine = Threads::new(scenario, a.threads);
    let scores = engine.scores(&tasks)?;
    let scenario = engine.scenario();

    if a.trace.is_some() || a.replay.is_some() {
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
            // write_atomic's error names the file and the cause: said once, as the trace's.
            write_atomic(path, text.as_bytes()).context("--trace")?;
            tracing::info!("wrote trace of run {} to {}", a.trace_run, hal::host::shown(path));
        }
        if let Some(page) = &a.replay {
            let trace = crate::view::replay::read(&text, "the traced run")?;
            super::replay::write_page(&trace, page)?;
        }
    }

    let summary = Summary::of(&scores).expect("at least one run");
    match a.format {
        Format::Json => {
            let out = Evaluated {
                controller: a.controller.display().to_string(),
                method: controller.method.name(),
                mission: &scenario.mission.name,
                mission_file: given_mission_file(&a.mission),
                model: &scenario.model.name,
                model_file: given_model_file(&a.model),
                seed: a.seed,
                runs: Runs { seeds: &seeds, scores: &scores },
                scores: &scores,
                summary,
            };
            print_json(&out)?;
        }
        Format::Csv => {
            println!("run,seed,score");
            for (i, (s, score)) in seeds.iter().zip(&scores).enumerate() {
                println!("{i},{s},{score}");
            }
        }
        Format::Text => {
            println!(
                "{} ({}) on {}{} under the {} model{}, {}, seed {}",
                crate::text::printable_line(&a.controller.display().to_string()),
                controller.method,
                scenario.mission.name,
                from_file(given_mission_file(&a.mission)),
                scenario.model.name,
                from_file(given_model_file(&a.model)),
                crate::text::counted(a.runs as usize, "run"),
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

/// `evaluate --engine argos`: the runs in ARGoS3, printed as our own are (marked `engine:
/// argos3`), with each run's case where the loop functions print it.
fn run_argos(a: &Evaluate, controller: &fsm_format::Controller, scenario: &Scenario, seeds: &[u64]) -> Result<()> {
    if a.trace.is_some() || a.replay.is_some() {
        bail!("--trace and --replay need our simulator (--engine gianduja)");
    }
    // By what the model simulates, not its name: a renamed pseudo-reality is not the design model.
    let design = scenario.mission.effective_model(&sim_hal::SimulationModel::design())?;
    if !scenario.model.simulates_as(&design) {
        bail!("the ARGoS3 engine runs the mission files' own model (the design model), not `{}`", a.model);
    }
    let config = crate::evaluate::argos::ArgosConfig::load(a.argos_config.as_deref())?;
    let threads = if a.threads == 0 { std::thread::available_parallelism().map_or(1, |n| n.get()) } else { a.threads };
    let (runs, cpu) =
        crate::evaluate::argos::evaluate(&config, controller, &scenario.mission, seeds, threads, &mut |w| {
            tracing::warn!("{w}")
        })?;
    let scores: Vec<f64> = runs.iter().map(|r| r.printed.score).collect();
    let summary = Summary::of(&scores).expect("at least one run");
    let cpu_per_run = cpu.as_secs_f64() / runs.len() as f64;
    let mission = &scenario.mission.name;
    let compare_with = format!("{}{}", sim_hal::mission::Variant::of(mission).0, sim_hal::mission::ARGOS_SUFFIX);
    match a.format {
        Format::Json => {
            let list: Vec<_> = runs
                .iter()
                .enumerate()
                .map(|(i, r)| {
                    json!({"run": i, "seed": r.run_seed, "argos_seed": r.seed, "score": r.printed.score, "case": r.printed.case})
                })
                .collect();
            let out = json!({
                "engine": "argos3",
                "controller": a.controller.display().to_string(),
                "method": controller.method.name(),
                "mission": mission,
                "compare_with": compare_with,
                "model": "design",
                "seed": a.seed,
                "runs": list,
                "scores": scores,
                "summary": summary,
                "cpu_s_per_run": cpu_per_run,
                "argos_config": config.origin,
            });
            println!("{}", serde_json::to_string_pretty(&out)?);
        }
        Format::Csv => {
            println!("run,seed,argos_seed,score,case");
            for (i, r) in runs.iter().enumerate() {
                println!(
                    "{i},{},{},{},{}",
                    r.run_seed,
                    r.seed,
                    r.printed.score,
                    r.printed.case.as_deref().unwrap_or("")
                );
            }
        }
        Format::Text => {
            println!(
                "{} ({}) on {mission} in ARGoS3 (engine: argos3; scored by ARGoS's loop functions: compare with {compare_with}), {}, seed {}",
                crate::text::printable_line(&a.controller.display().to_string()),
                controller.method,
                crate::text::counted(a.runs as usize, "run"),
                a.seed
            );
            for (i, r) in runs.iter().enumerate() {
                let case = r.printed.case.as_deref().map_or(String::new(), |c| format!("  case {c}"));
                println!("  run {i:>4}  argos seed {:>10}  score {}{case}", r.seed, r.printed.score);
            }
            println!(
                "median {}  q1 {}  q3 {}  min {}  max {}  mean {:.2}",
                summary.median, summary.q1, summary.q3, summary.min, summary.max, summary.mean
            );
            println!("CPU {cpu_per_run:.3} s per run ({} processes at a time)", threads.min(runs.len()));
        }
    }
    Ok(())
}

/// ` (file PATH)` for a file given, or nothing.
fn from_file(file: Option<&str>) -> String {
    file.map_or(String::new(), |f| format!(" (file {})", crate::text::printable_line(f)))
}

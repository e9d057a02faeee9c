//! `gianduja experiment`, `gianduja report` and `gianduja score-tracking`.

use std::io::IsTerminal;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;

use super::design::INTERRUPT;
use super::progress::{Line, clock};
use crate::design::Progress;
use crate::experiment::{self, DesignResult, Layout, Plan, Planned, Status};
use crate::files::write_atomic;
use crate::scenario::load_mission;

#[derive(Debug, Args)]
pub(super) struct Experiment {
    /// The plan file (see plans/study-a.toml).
    plan: PathBuf,
    /// The experiment directory (default: experiments/<plan name>).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Run only this design (for one cluster job per design).
    #[arg(long)]
    only: Option<usize>,
    /// Worker threads per design (0 = one per core).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Write the randomized list of real-robot runs (robot-schedule.csv) and stop.
    #[arg(long)]
    robot_schedule: bool,
    /// Add the real-robot scores of the tracked runs listed in DIR/runs.csv
    /// (`design,file,case,beacon_start_step`) as the model "real", and stop.
    #[arg(long, value_name = "DIR")]
    import_real: Option<PathBuf>,
}

struct Display {
    line: Line,
}

impl Status for Display {
    fn starting(&mut self, p: &Planned, done: usize, total: usize, eta: Option<f64>) {
        self.line.restart();
        eprintln!(
            "\ndesign {} ({} on {}, #{}): {done} done, 1 running, {} left{}",
            p.id,
            p.method,
            p.mission,
            p.index,
            total - done - 1,
            eta.map_or(String::new(), |s| format!(", experiment ETA {}", clock(s)))
        );
    }

    fn design(&mut self) -> &mut dyn Progress {
        &mut self.line
    }
}

pub(super) fn run(a: Experiment) -> Result<()> {
    let plan = Plan::load(&a.plan)?;
    let root = a.output.clone().unwrap_or_else(|| {
        PathBuf::from("experiments")
            .join(a.plan.file_stem().map_or("experiment".into(), |s| s.to_string_lossy().into_owned()))
    });
    let layout = Layout { root: root.clone() };
    if a.robot_schedule {
        layout.adopt(&plan)?;
        let path = root.join("robot-schedule.csv");
        write_atomic(&path, experiment::robot_schedule(&plan, &layout)?.as_bytes())?;
        println!("wrote {} ({} runs in random order)", path.display(), plan.designs().len());
        return Ok(());
    }
    if let Some(dir) = &a.import_real {
        return import_real(&plan, &layout, dir);
    }
    let _ = ctrlc::set_handler(|| INTERRUPT.store(true, std::sync::atomic::Ordering::SeqCst));
    let total = plan.designs().len();
    eprintln!("experiment {} in {}: {total} designs of {} simulations", a.plan.display(), root.display(), plan.budget);
    let mut display = Display { line: Line::new(std::io::stderr().is_terminal()) };
    match experiment::run(&plan, &layout, a.only, a.threads, &INTERRUPT, &mut display) {
        Ok(()) => {}
        Err(e) if e.downcast_ref::<crate::design::Interrupted>().is_some() => {
            eprintln!("\n{e}\nrun the same command again to continue");
            std::process::exit(130);
        }
        Err(e) => return Err(e),
    }
    let done = layout.results()?.len();
    eprintln!();
    println!(
        "{done} of {total} designs finished in {}; `gianduja report {}` merges them",
        root.display(),
        root.display()
    );
    Ok(())
}

fn import_real(plan: &Plan, layout: &Layout, dir: &std::path::Path) -> Result<()> {
    let manifest = dir.join("runs.csv");
    let text = std::fs::read_to_string(&manifest).with_context(|| format!("cannot read {}", manifest.display()))?;
    let designs = plan.designs();
    let mut scores: std::collections::BTreeMap<usize, Vec<f64>> = std::collections::BTreeMap::new();
    for (n, line) in text.lines().enumerate().skip(1).filter(|(_, l)| !l.trim().is_empty()) {
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        if f.len() != 4 {
            bail!("{}, line {}: expected design,file,case,beacon_start_step", manifest.display(), n + 1);
        }
        let id: usize = f[0].parse().with_context(|| format!("{}, line {}: design id", manifest.display(), n + 1))?;
        let p = designs
            .get(id)
            .with_context(|| format!("{}, line {}: no design {id} in the plan", manifest.display(), n + 1))?;
        let mission = load_mission(&p.mission)?;
        let file = dir.join(f[1]);
        let steps = crate::tracking::read(
            &std::fs::read_to_string(&file).with_context(|| format!("cannot read {}", file.display()))?,
            &file.display().to_string(),
        )?;
        let start = if f[3].is_empty() { None } else { Some(f[3].parse().context("beacon_start_step")?) };
        let case = if f[2].is_empty() { None } else { Some(f[2]) };
        scores.entry(id).or_default().push(crate::tracking::score(&mission, &steps, case, start)?);
    }
    for (id, real) in scores {
        let path = layout.result(&designs[id]);
        let mut result: DesignResult = serde_json::from_str(
            &std::fs::read_to_string(&path)
                .with_context(|| format!("design {id} has no result yet ({})", path.display()))?,
        )?;
        println!("design {id}: real scores {real:?}");
        result.scores.insert("real".into(), real);
        write_atomic(&path, serde_json::to_string_pretty(&result)?.as_bytes())?;
    }
    Ok(())
}

#[derive(Debug, Args)]
pub(super) struct Report {
    /// The experiment directory.
    dir: PathBuf,
}

pub(super) fn report(a: Report) -> Result<()> {
    let w = crate::report::report(&a.dir)?;
    println!(
        "{} designs merged: {}, {}, {}, {} figures",
        w.designs,
        w.markdown.display(),
        w.html.display(),
        w.csv.display(),
        w.figures.len()
    );
    Ok(())
}

#[derive(Debug, Args)]
pub(super) struct ScoreTracking {
    /// The tracking file: CSV `step,robot,x_m,y_m[,heading_rad]`.
    track: PathBuf,
    /// The mission the run was of.
    #[arg(long)]
    mission: String,
    /// Which case of the mission the run was (e.g. the spot colour of decision).
    #[arg(long)]
    case: Option<String>,
    /// The step after which the beacon started broadcasting (beacon-stop).
    #[arg(long)]
    beacon_start: Option<u32>,
}

pub(super) fn score_tracking(a: ScoreTracking) -> Result<()> {
    let mission = load_mission(&a.mission)?;
    let origin = a.track.display().to_string();
    let steps = crate::tracking::read(
        &std::fs::read_to_string(&a.track).with_context(|| format!("cannot read {origin}"))?,
        &origin,
    )?;
    let score = crate::tracking::score(&mission, &steps, a.case.as_deref(), a.beacon_start)?;
    println!("score {score}");
    Ok(())
}

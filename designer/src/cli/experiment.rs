//! `gianduja experiment`, `gianduja report` and `gianduja score-tracking`.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;

use super::design::INTERRUPT;
use super::progress::{Line, clock};
use crate::evaluate::scenario::load_mission;
use crate::experiment::{self, Layout, Plan, Planned, Status};
use crate::files::write_atomic;
use crate::optimise::design::Progress;

#[derive(Debug, Args)]
pub(super) struct Experiment {
    /// The plan file (see plans/study-a.toml).
    plan: PathBuf,
    /// The experiment directory (default: experiments/ and the plan file's name without its
    /// extension: experiments/study-a for plans/study-a.toml).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Run only this design (for one cluster job per design).
    #[arg(long, value_parser = super::values::index)]
    only: Option<usize>,
    /// Worker threads per design (0 = one per core).
    #[arg(long, default_value_t = 0, value_parser = super::values::threads)]
    threads: usize,
    /// Write the randomized list of real-robot runs (robot-schedule.csv) and stop.
    #[arg(long, conflicts_with_all = ["only", "import_real", "slurm", "mpi"])]
    robot_schedule: bool,
    /// Add the real-robot scores of the tracked runs listed in DIR/runs.csv
    /// (`design,file,case,beacon_start_step`) as the model "real", and stop.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["only", "slurm", "mpi"])]
    import_real: Option<PathBuf>,
    /// Score the paper's own designs (designer/data/paper-designs.txt) for the plan's methods and
    /// missions on the runs that score the plan's designs, as a reference group for `report`,
    /// and stop. Groups scored before are kept.
    #[arg(long, conflicts_with_all = ["only", "robot_schedule", "import_real", "slurm", "mpi"])]
    paper: bool,
    /// Run under `mpirun -n K`: rank r runs the designs whose id is r modulo K.
    #[arg(long, conflicts_with = "only")]
    mpi: bool,
    /// Write a Slurm job array (one design per task) and its merge step to DIR/slurm/, and stop.
    #[arg(long, conflicts_with_all = ["only", "mpi"])]
    slurm: bool,
    /// With --slurm: cores per task.
    #[arg(long, default_value_t = 16, requires = "slurm", value_parser = super::values::cores)]
    cpus_per_task: usize,
    /// With --slurm: replace scripts that differ from the ones this would write (edited for a
    /// site, or written with other settings).
    #[arg(long, requires = "slurm")]
    force: bool,
    /// Record the plan's mission and model files as they are now as this experiment's inputs
    /// (DIR/inputs.toml), instead of refusing files that differ from the record or a record
    /// that is missing: only once you know they are the files its designs were made with.
    #[arg(long)]
    record_inputs: bool,
}

struct ExperimentProgress {
    line: Line,
}

impl Status for ExperimentProgress {
    fn starting(&mut self, p: &Planned, done: usize, total: usize, eta: Option<f64>) {
        // The design before ends on its last state.
        self.line.finish();
        self.line.restart();
        super::progress::say(&format!(
            "\ndesign {} ({} on {}, #{}): {done} done, 1 running, {} left{}",
            p.id,
            p.method,
            p.mission,
            p.index,
            total - done - 1,
            eta.map_or(String::new(), |s| format!(", experiment ETA {}", clock(s)))
        ));
    }

    fn design_progress(&mut self) -> &mut dyn Progress {
        &mut self.line
    }
}

/// `experiment --robot-schedule`: the real runs of the plan's controllers, in random order.
fn robot_schedule(plan: &Plan, layout: &Layout) -> Result<()> {
    layout.adopt(plan)?;
    let path = layout.root.join("robot-schedule.csv");
    let schedule = experiment::robot_schedule(plan, layout);
    // Only an earlier schedule is replaced (found by the twentieth probe: notes kept there were).
    let header = schedule.csv.lines().next().unwrap_or_default().as_bytes();
    hal::host::refuse_anothers("--robot-schedule", &path, "a robot schedule", |head| head.starts_with(header))
        .map_err(anyhow::Error::msg)?;
    write_atomic(&path, schedule.csv.as_bytes())?;
    println!("wrote {} ({} in random order)", hal::host::shown(&path), crate::text::counted(schedule.runs, "run"));
    // The robots would run a controller swapped in by hand, and its runs be credited to the design.
    let designs = plan.planned();
    for r in layout.results()? {
        if let Some(e) = designs.get(r.id).and_then(|p| layout.design_controller(p, &r).err()) {
            tracing::warn!("{e:#}: do not run it on the robots as design {}", r.id);
        }
    }
    if schedule.undesigned > 0 {
        tracing::warn!(
            "{} of the {} it lists {} not designed yet (no result.json): run the experiment before the robots",
            schedule.undesigned,
            crate::text::counted(schedule.runs, "controller"),
            if schedule.undesigned == 1 { "is" } else { "are" }
        );
    }
    Ok(())
}

/// `experiment --paper`: the paper's own designs, scored on the plan's evaluation runs.
fn score_the_papers(plan: &Plan, layout: &Layout, threads: usize) -> Result<()> {
    crate::files::say_if_interrupted(format!(
        "interrupted: the groups of the paper's designs scored before this one are kept in {}; the same command scores the rest",
        hal::host::shown(&layout.root.join("paper"))
    ));
    let scored =
        experiment::paper::score(plan, layout, threads, |what| super::progress::say(&format!("scoring {what}")))?;
    let runs: usize =
        scored.iter().map(|s| s.designs.len()).sum::<usize>() * plan.models.len() * plan.evaluations as usize;
    let (root, paper) = (&layout.root, layout.root.join("paper"));
    if scored.is_empty() {
        println!("the paper's designs were scored before, in {}; nothing to do", hal::host::shown(&paper));
    } else {
        println!(
            "scored {} of the paper's designs ({}) in {}; `gianduja report {}` shows them",
            crate::text::counted(scored.len(), "group"),
            crate::text::counted(runs, "run"),
            hal::host::shown(&paper),
            // A word to paste (found by the twenty-seventh probe: `q$(id)` ran `id`).
            crate::text::printable_line(&crate::text::path_word(root))
        );
    }
    Ok(())
}

/// `experiments/STEM` for a plan file `STEM.toml`; refused where the stem would name another
/// directory than one of its own (found by the twenty-first probe: a plan `...toml` put its
/// experiment in `experiments/..`, the current directory).
fn default_root(plan: &Path) -> Result<PathBuf> {
    let stem = plan.file_stem().map_or("experiment".into(), |s| s.to_string_lossy().into_owned());
    if stem == "." || stem == ".." {
        bail!(
            "the plan's file name {} gives its experiment no directory of its own (experiments/{stem}): \
             name one with -o DIR",
            plan.display()
        );
    }
    Ok(PathBuf::from("experiments").join(stem))
}

pub(super) fn run(a: Experiment) -> Result<()> {
    let plan = Plan::load(&a.plan)?;
    let root = match &a.output {
        Some(root) => root.clone(),
        None => default_root(&a.plan)?,
    };
    let layout = Layout { record_inputs: a.record_inputs, ..Layout::at(root.clone()) };
    if a.robot_schedule || a.import_real.is_some() || a.paper || a.slurm {
        // These keep no checkpoint: a signal ends them, their temporary files removed.
        super::end_tidily_on_signals();
    }
    if a.robot_schedule {
        return robot_schedule(&plan, &layout);
    }
    if let Some(dir) = &a.import_real {
        for said in experiment::real::import(&plan, &layout, dir)? {
            println!("{said}");
        }
        return Ok(());
    }
    if a.paper {
        return score_the_papers(&plan, &layout, a.threads);
    }
    if a.slurm {
        let root = slurm_root(&root)?;
        layout.adopt(&plan)?;
        return write_slurm(&a, &plan, &root);
    }
    super::interrupt_on_signals(&INTERRUPT, "experiment");
    let mpi = super::mpi::start(a.mpi)?;
    let share = match (&mpi, a.only) {
        (Some(m), _) => experiment::Share::Rank { rank: m.rank(), ranks: m.ranks() },
        (None, Some(id)) => experiment::Share::Only(id),
        (None, None) => experiment::Share::All,
    };
    let total = plan.planned().len();
    let lead = mpi.as_ref().is_none_or(|m| m.rank() == 0);
    if lead {
        super::progress::say(&format!(
            "experiment {} in {}: {} of {} simulations{}",
            a.plan.display(),
            root.display(),
            crate::text::counted(total, "design"),
            plan.budget,
            mpi.as_ref().map_or(String::new(), |m| format!(", spread over {} MPI ranks", m.ranks()))
        ));
    }
    let mut display = ExperimentProgress { line: Line::new(std::io::stderr().is_terminal()) };
    let outcome = experiment::run(&plan, &layout, share, a.threads, &INTERRUPT, &mut display);
    display.line.finish();
    if let Some(m) = &mpi {
        if let Err(e) = &outcome {
            // A failed rank must not leave the others waiting at the barrier.
            tracing::error!("rank {}: {e:#}", m.rank());
            std::process::exit(1);
        }
        m.barrier();
        if !lead {
            return Ok(());
        }
    }
    match outcome {
        Ok(()) => {}
        Err(e)
            if e.downcast_ref::<crate::optimise::design::Interrupted>().is_some()
                || e.downcast_ref::<crate::experiment::EvaluationInterrupted>().is_some() =>
        {
            super::progress::say(&format!("\n{e}\nrun the same command again to continue"));
            std::process::exit(130);
        }
        Err(e) => return Err(e),
    }
    let done = layout.results()?.len();
    if !super::logging::json() {
        hal::host::say_on_stderr(format_args!("\n"));
    }
    println!(
        "{done} of {} finished in {}; `gianduja report {}` merges them",
        crate::text::counted(total, "design"),
        hal::host::shown(&root),
        crate::text::printable_line(&crate::text::path_word(&root))
    );
    Ok(())
}

/// The experiment directory as the Slurm scripts name it: absolute, so that they run from
/// anywhere, and without the characters an `#SBATCH` line cannot hold (it is not shell, so a
/// path there cannot be quoted, and `%` starts one of Slurm's patterns).
fn slurm_root(root: &std::path::Path) -> Result<std::path::PathBuf> {
    let absolute = std::path::absolute(root).with_context(|| format!("cannot resolve {}", root.display()))?;
    let Some(text) = absolute.to_str() else {
        bail!("{}: Slurm's #SBATCH lines need a path in UTF-8", absolute.display());
    };
    if let Some(c) = text.chars().find(|&c| c.is_whitespace() || c.is_control() || "\"'\\%".contains(c)) {
        // Said as the user typed it (found by the twentieth probe: `x5\'q` for x5'q).
        let which = match c {
            ' ' => "a space".to_string(),
            c if c.is_whitespace() || c.is_control() => format!("the character {}", c.escape_default()),
            c => format!("`{c}`"),
        };
        bail!(
            "{}: Slurm's #SBATCH lines cannot name a directory with {which} in its path; move the experiment to a \
             plain path",
            hal::host::printable(text)
        );
    }
    Ok(absolute)
}

/// The Slurm job array of a plan (in `root`, absolute): one design per task, then the merge.
fn write_slurm(a: &Experiment, plan: &Plan, root: &std::path::Path) -> Result<()> {
    let dir = root.join("slurm");
    let exe = std::env::current_exe().context("locating the gianduja binary")?;
    let plan_file = Layout::at(root).plan_file();
    let start = std::env::current_dir().context("finding the current directory")?;
    // Every path the shell reads is quoted.
    let sh = |p: &std::path::Path| crate::text::quote(&p.to_string_lossy());
    let n = plan.planned().len();
    // A generous bound: 15 ms per simulation on one core, plus the evaluations, doubled.
    let seconds = (plan.budget as f64 * 0.015 * 2.0 / a.cpus_per_task as f64).max(600.0) as u64 + 600;
    let time = format!("{:02}:{:02}:00", seconds / 3600, (seconds % 3600) / 60);
    let name: String = plan.name.chars().filter(|c| c.is_ascii_alphanumeric()).take(16).collect();
    let name = if name.is_empty() { "gianduja".to_string() } else { name };
    let designs = format!(
        "#!/bin/bash
# One design of the plan per task: {designs} of {budget} simulations. Written by
# `gianduja experiment --slurm`; submit with {submit}.
#SBATCH --job-name={name}
#SBATCH --array=0-{last}
#SBATCH --cpus-per-task={cpus}
#SBATCH --time={time}
#SBATCH --requeue
#SBATCH --output={out}/slurm/design-%a.log
# A requeued or resubmitted task resumes its design from its checkpoint. The plan's mission and
# model files are read from the directory the experiment was started in, wherever this runs.
cd {start} || exit 1
exec {exe} experiment {plan} -o {out_sh} --only \"$SLURM_ARRAY_TASK_ID\" --threads \"$SLURM_CPUS_PER_TASK\"
",
        designs = crate::text::counted(n, "design"),
        budget = plan.budget,
        submit = dir.join("submit.sh").display(),
        last = n - 1,
        cpus = a.cpus_per_task,
        out = root.display(),
        out_sh = sh(root),
        exe = sh(&exe),
        plan = sh(&plan_file),
        start = sh(&start),
    );
    let report = format!(
        "#!/bin/bash
# Merges whatever designs finished (run after the array: submit.sh makes it wait for it).
#SBATCH --job-name={name}-report
#SBATCH --cpus-per-task=1
#SBATCH --time=00:30:00
#SBATCH --output={out}/slurm/report.log
cd {start} || exit 1
exec {exe} report {out_sh}
",
        out = root.display(),
        start = sh(&start),
        out_sh = sh(root),
        exe = sh(&exe),
    );
    let submit = format!(
        "#!/bin/bash
# Submits the design array, then the report once every task has ended (however it ended).
set -euo pipefail
array=$(sbatch --parsable {designs})
sbatch --dependency=afterany:\"${{array%%;*}}\" {report}
echo \"submitted designs (job $array) and the report after them\"
",
        designs = sh(&dir.join("designs.sh")),
        report = sh(&dir.join("report.sh")),
    );
    // All three or none (a full disk), and no empty directory left.
    let scripts =
        [("designs.sh", designs), ("report.sh", report), ("submit.sh", submit)].map(|(f, t)| (dir.join(f), t));
    if !a.force {
        for (path, text) in &scripts {
            refuse_edited_script(path, text)?;
        }
    }
    let writes: Vec<_> =
        scripts.iter().map(|(p, t)| (p.as_path(), t.as_bytes(), crate::files::Mode::Executable)).collect();
    crate::files::write_all_atomic_making(&dir, &writes)?;
    println!(
        "wrote {}/{{designs,report,submit}}.sh: {} of {}, at most {time} each; run {}",
        hal::host::shown(&dir),
        crate::text::counted(n, "task"),
        crate::text::counted(a.cpus_per_task, "core"),
        crate::text::printable_line(&crate::text::shell_word(&dir.join("submit.sh").to_string_lossy()))
    );
    Ok(())
}

/// Refuses to replace the Slurm script at `path` unless it holds `text` already: the scripts are
/// meant to be edited for a site (partition, account, modules), and a second `--slurm` lost the
/// edits without a word (found by the eighteenth probe).
fn refuse_edited_script(path: &std::path::Path, text: &str) -> Result<()> {
    if std::fs::symlink_metadata(path).is_err() {
        return Ok(());
    }
    // A script that cannot be read (a directory, no permission, a broken link) is said as such.
    let old = crate::files::read_checked(path, 1 << 20, "Slurm script", |_| Ok(()))?;
    if old != text.as_bytes() {
        bail!(
            "{} differs from the script this would write (edited by hand, or written with other settings): \
             give --force to replace it, or remove it first",
            path.display()
        );
    }
    Ok(())
}

#[derive(Debug, Args)]
pub(super) struct Report {
    /// The experiment directory.
    dir: PathBuf,
}

pub(super) fn report(a: Report) -> Result<()> {
    let w = crate::experiment::report::write_report(&a.dir)?;
    println!(
        "{} merged: {}, {}, {}, {} figures",
        crate::text::counted(w.designs, "design"),
        hal::host::shown(&w.markdown),
        hal::host::shown(&w.html),
        hal::host::shown(&w.csv),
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
    #[arg(long, value_parser = super::values::step)]
    beacon_start: Option<u32>,
}

pub(super) fn score_tracking(a: ScoreTracking) -> Result<()> {
    let mission = load_mission(&a.mission)?;
    let origin = a.track.display().to_string();
    let steps = crate::experiment::tracking::read(
        &crate::files::read_text(&a.track, crate::files::limit::DATA, "tracking file")?,
        &origin,
    )?;
    let score = crate::experiment::tracking::score(
        &mission,
        &steps,
        a.case.as_deref(),
        a.beacon_start,
        crate::experiment::tracking::Given::OPTIONS,
    )
    .with_context(|| origin.clone())?;
    println!("score {score}");
    Ok(())
}

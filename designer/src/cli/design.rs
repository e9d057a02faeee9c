//! `gianduja design`: the main job.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use fsm_format::{Method, automode, describe};

use super::mpi;
use super::progress::Line;
use crate::files::appended;
use crate::lock::{FileLock, lock_of};
use crate::optimise::design::{self, Interrupted, Optimizer, Request, RunOptions, minimum_budgets_text};

/// Set by Ctrl-C; the design saves its checkpoint and stops at the next batch.
pub(super) static INTERRUPT: AtomicBool = AtomicBool::new(false);

#[derive(Debug, Args)]
#[command(after_help = minimum_budgets_text())]
pub(super) struct Design {
    /// The mission: aggregation, stop, decision, beacon-aggregation, beacon-stop, beacon-decision;
    /// NAME@reference for the published scores' objective (stop and the beacon missions);
    /// NAME@argos for the objective of the ARGoS3 stack; or a mission file.
    #[arg(long, required_unless_present = "resume")]
    mission: Option<String>,
    /// The design method: chocolate, gianduja, gianduja-e, gianduja2, gianduja2-e, gianduja3,
    /// gianduja3-e, evocom, evocom2, evocom3 (the paper's spellings work too).
    #[arg(long, required_unless_present = "resume")]
    method: Option<Method>,
    /// Simulations to spend (the paper: 200000).
    #[arg(long, default_value_t = 200_000, value_parser = super::values::budget)]
    budget: u64,
    /// Seed of every random choice of the design.
    #[arg(long, default_value_t = 1, value_parser = super::values::seed)]
    seed: u64,
    /// Worker threads (0 = one per core); the result does not depend on it.
    #[arg(long, default_value_t = 0, value_parser = super::values::threads)]
    threads: usize,
    /// The design model: design (default), pseudo-reality, or a model file.
    #[arg(long, default_value = "design")]
    model: String,
    /// The search: the method's own (iterated F-race or evolution) or uniform random search.
    #[arg(long, value_enum, default_value_t = OptimizerArg::Method)]
    optimizer: OptimizerArg,
    /// Where to write the controller (.gfsm, .toml or .automode). A file that is already there
    /// (an earlier design's controller) is refused unless --force is given.
    #[arg(short, long, required_unless_present = "resume")]
    output: Option<PathBuf>,
    /// Replace the controller at -o, and its log, with this design's: the log as the design
    /// starts (it is written as the design goes), the controller once it ends. An interrupted
    /// design leaves the earlier controller beside its own log and checkpoint until resumed,
    /// with --force again. A file put at -o while the design runs is never replaced.
    #[arg(long)]
    force: bool,
    /// The log: one JSON line per iteration or generation (elites and scores), as irace keeps
    /// one (default: the output file with `.log` appended).
    #[arg(long)]
    log: Option<PathBuf>,
    /// Checkpoint file (default: the output file with `.checkpoint` appended).
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// Continue the design saved in this checkpoint (its settings are used: a setting given
    /// with it is refused, not ignored; only --threads may change, and -o and --log, for a
    /// checkpoint moved or copied from where its design began).
    #[arg(long, conflicts_with_all = ["mission", "method", "budget", "seed", "model", "optimizer", "checkpoint"])]
    resume: Option<PathBuf>,
    /// Stop as on Ctrl-C after this many simulations (for testing resumption).
    #[arg(long, hide = true)]
    stop_after: Option<u64>,
    /// Run under `mpirun -n K`: the optimizer on rank 0, simulations on every rank (same
    /// controller as one process). Needs a build with `--features mpi`.
    #[arg(long)]
    mpi: bool,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum OptimizerArg {
    /// Iterated F-race (PFSM methods) or evolution (EvoCom).
    Method,
    /// Uniform random search: budget/10 candidates on the same 10 seeds.
    Random,
}

/// `p` made absolute, so that `design --resume` from another directory writes where the design
/// began (the checkpoint keeps these paths).
fn absolute(p: &Path) -> Result<PathBuf> {
    std::path::absolute(p).with_context(|| format!("locating {}", p.display()))
}

/// The request, its checkpoint's path, and whether it resumes one.
fn request(a: &Design) -> Result<(Request, PathBuf, bool)> {
    if let Some(path) = &a.resume {
        return Ok((resumed(a, path)?, path.clone(), true));
    }
    let given = a.output.as_deref().expect("required without --resume");
    // `-` is refused as itself: made absolute, it would be a file named `-`.
    if given.as_os_str() == "-" {
        crate::files::output_form(given)?;
    }
    let output = absolute(given)?;
    let request = Request {
        mission: crate::files::absolute_if_file(a.mission.as_deref().expect("required without --resume"))?,
        method: a.method.expect("required without --resume"),
        budget: a.budget,
        seed: a.seed,
        model: crate::files::absolute_if_file(&a.model)?,
        optimizer: match a.optimizer {
            OptimizerArg::Method => Optimizer::Method,
            OptimizerArg::Random => Optimizer::Random,
        },
        output: output.clone(),
        log: Some(match &a.log {
            Some(log) => absolute(log)?,
            None => appended(&output, ".log"),
        }),
    };
    let checkpoint = match &a.checkpoint {
        Some(c) => absolute(c)?,
        None => appended(&output, ".checkpoint"),
    };
    Ok((request, checkpoint, false))
}

/// The request of the checkpoint `path` (`--resume`), written where `-o` and `--log` say if given.
fn resumed(a: &Design, path: &Path) -> Result<Request> {
    // A design removes its checkpoint once its controller is written (by default beside it).
    let controller = path.to_str().and_then(|p| p.strip_suffix(".checkpoint")).map(Path::new);
    if !path.exists()
        && let Some(controller) = controller.filter(|c| c.is_file())
    {
        bail!(
            "there is no checkpoint {}, and {} is there: a design removes its checkpoint once it has written its \
             controller, so this one has probably finished",
            path.display(),
            controller.display()
        );
    }
    let saved = design::read_checkpoint(path)?;
    let outdated = crate::optimise::journal::outdated(path, saved.version, &saved.request);
    let mut request = saved.request;
    if let Some(output) = &a.output {
        request.output = absolute(output)?;
        request.log = Some(match &a.log {
            Some(log) => absolute(log)?,
            None => appended(&request.output, ".log"),
        });
    } else if let Some(log) = &a.log {
        request.log = Some(absolute(log)?);
    }
    // Said before the design's banner: it cannot begin. The command writes where this resume
    // would have; an experiment's design is designed afresh by the experiment.
    if let Some(outdated) = outdated {
        bail!(
            "{outdated}. Finish the design with the build that wrote it, or remove the checkpoint and start the \
             design again: {} (a design of an experiment: remove its design.checkpoint and run the experiment \
             again)",
            command_of(&request)
        );
    }
    if a.output.is_some() {
        return Ok(request);
    }
    // A copy or a move of the checkpoint would write where the design began: over the
    // controller that design wrote, or beside its own checkpoint, which would then resume to
    // replace it (found by the eighth and the twenty-sixth probes). The same file under another
    // name (`..`, a symbolic link) is not a move.
    let moved = saved.written_at.as_ref().filter(|at| hal::host::distinct_files(&[("", at), ("", path)]).is_ok());
    if let Some(at) = moved {
        bail!(
            "{} is the copy or the move of a checkpoint written as {}, of the design that writes {}: give -o to \
             say where this one writes its controller",
            path.display(),
            at.display(),
            request.output.display()
        );
    }
    Ok(request)
}

/// The command that begins `request`'s design afresh.
fn command_of(request: &Request) -> String {
    use crate::text::{path_word, shell_word};
    let mut words = vec![
        format!("gianduja design --mission {}", shell_word(&request.mission)),
        format!("--method {} --budget {} --seed {}", request.method.name(), request.budget, request.seed),
    ];
    if request.model != "design" {
        words.push(format!("--model {}", shell_word(&request.model)));
    }
    if request.optimizer == Optimizer::Random {
        words.push("--optimizer random".into());
    }
    words.push(format!("-o {}", path_word(&request.output)));
    if let Some(log) = request.log.as_deref().filter(|&l| l != appended(&request.output, ".log")) {
        words.push(format!("--log {}", path_word(log)));
    }
    words.join(" ")
}

/// The locks of the design that writes `output` with the checkpoint `checkpoint` and the log
/// `log`, or why they cannot be had: two designs of one output, one checkpoint or one log would
/// write over each other. They are given back in the reverse of the order they were taken (the
/// log's first). A log that is no regular file (`/dev/null`, a pipe) is not locked, nor one
/// whose lock cannot be made (a directory this user may not write in: the log itself decides).
fn lock_design(output: &Path, checkpoint: &Path, log: Option<&Path>) -> Result<(Option<FileLock>, [FileLock; 2])> {
    let files = match crate::lock::take_design(output, checkpoint)? {
        Ok(locks) => locks,
        Err(holder) => bail!("a design of {} is being run by {holder}: one at a time", output.display()),
    };
    let Some(log) = log.filter(|l| crate::lock::lockable(l)) else {
        return Ok((None, files));
    };
    match FileLock::take(&lock_of(log)) {
        Ok(Ok(lock)) => Ok((Some(lock), files)),
        Ok(Err(holder)) => {
            bail!("the log {} is being written by {holder}: give this design another --log", log.display())
        }
        Err(e) => {
            tracing::warn!("the log {} is not locked ({e:#}); another design could write it too", log.display());
            Ok((None, files))
        }
    }
}

/// Refuses a log that holds something other than a design's log: a design empties its log
/// when it starts (found by the fourteenth probe: `--log` onto a controller or onto another
/// design's checkpoint replaced it, without a word). A design's log is JSON lines whose every
/// record counts the simulations `used`; an empty file is no one's, and a file that is only the
/// beginning of a design's first record is that design's, cut by a full disk or a crash. Neither
/// `--force` nor a resume writes over another file (a controller, a checkpoint, a trace).
fn refuse_foreign_log(log: &Path) -> Result<()> {
    use std::io::BufRead as _;
    let Ok(meta) = std::fs::metadata(log) else { return Ok(()) };
    if !meta.is_file() {
        return Ok(());
    }
    // The first line, at most 1 MiB of it: a record lists a few elites. Read even where the
    // size is 0: a kernel's file (`/proc/version`, `/proc/sys/...`) says 0 and holds text (found
    // by the twenty-second probe, which had a design's records sent into one).
    // Without waiting: such a file may have nothing to say yet (`/proc/kmsg`).
    let mut first = Vec::new();
    let cannot = || format!("cannot read the log {} to check that it is a design's", hal::host::shown(log));
    let file = {
        use std::os::unix::fs::OpenOptionsExt as _;
        std::fs::OpenOptions::new().read(true).custom_flags(nix::libc::O_NONBLOCK).open(log).with_context(cannot)?
    };
    std::io::Read::take(std::io::BufReader::new(file), 1 << 20).read_until(b'\n', &mut first).with_context(cannot)?;
    if first.is_empty() || is_design_record(&first, first.len() as u64 == meta.len()) {
        return Ok(());
    }
    let start: String = String::from_utf8_lossy(&first[..first.len().min(16)]).into_owned();
    bail!(
        "the log {} holds something that is not a design's log (it begins with {:?}): a design would write over it; \
         give another --log",
        hal::host::shown(log),
        start
    )
}

/// Whether `line`, the first line of a log, is a design's record: a JSON object counting the
/// simulations `used`, or, where it is the whole file (`whole`) and has no end of line, the
/// beginning of one, as a design writes it (its first field names the iteration, the generation
/// or the candidates).
fn is_design_record(line: &[u8], whole: bool) -> bool {
    let record: Option<serde_json::Value> = serde_json::from_slice(line).ok();
    if record.is_some_and(|r| r.get("used").is_some_and(serde_json::Value::is_u64)) {
        return true;
    }
    let cut = whole && !line.ends_with(b"\n");
    cut && ["{\"iteration\":", "{\"generation\":", "{\"candidates\":"].iter().any(|key| {
        let n = line.len().min(key.len());
        line[..n] == key.as_bytes()[..n]
    })
}

/// Refuses a design whose controller, log or checkpoint could not be written at its end, or
/// would be written over the mission, the model or each other (found by a hostile-input probe:
/// `--checkpoint` equal to `-o` deleted the finished controller, `-o` a directory failed only
/// after the whole budget).
fn check_files(request: &Request, checkpoint: &Path) -> Result<()> {
    let inputs = [("the mission", Path::new(&request.mission)), ("the model", Path::new(&request.model))];
    let locks = [lock_of(&request.output), lock_of(checkpoint)];
    let log_lock = request.log.as_deref().map(lock_of);
    let mut outputs = vec![
        ("the controller (-o)", request.output.as_path()),
        ("the checkpoint", checkpoint),
        ("the controller's lock", &locks[0]),
        ("the checkpoint's lock", &locks[1]),
    ];
    outputs.extend(request.log.as_deref().map(|l| ("the log", l)));
    outputs.extend(log_lock.as_deref().map(|l| ("the log's lock", l)));
    for &(what, path) in &outputs {
        // The checkpoint records where the design writes, in UTF-8.
        if path.to_str().is_none() {
            bail!("{what} {}: a design's file names must be UTF-8 (the checkpoint records them)", path.display());
        }
        // A controller or a checkpoint on a device or a FIFO could not be replaced, nor have
        // its checkpoint and locks beside it. The log may go to a device (/dev/null), a pipe or
        // a FIFO that has a reader (`Log::open` refuses one without, rather than wait).
        let Ok(meta) = std::fs::metadata(path) else { continue };
        if what != "the log" && !meta.is_file() && !meta.is_dir() {
            bail!("{what} {} is not a regular file (a FIFO or a device): a design writes files", path.display());
        }
    }
    crate::files::check_outputs(&inputs, &outputs)
}

/// Whether `path` is a regular file that is not empty: an earlier design's controller or log.
fn holds_something(path: &Path) -> bool {
    crate::files::held(path).is_some()
}

/// Refuses a new design onto the controller of an earlier one (a file at -o that is not empty):
/// the design would empty that one's log at its start and replace the controller at its end
/// (found by the twelfth probe: a second design, interrupted, left the first's controller beside
/// its own log).
fn refuse_finished(request: &Request) -> Result<()> {
    if !holds_something(&request.output) {
        return Ok(());
    }
    let log = request.log.as_deref().filter(|l| holds_something(l));
    let with_log = log.map_or_else(String::new, |l| format!(" (and {} the log of its design)", hal::host::shown(l)));
    bail!(
        "{} is already there{with_log}: give another -o, or --force to replace it with this design",
        hal::host::shown(&request.output)
    )
}

/// Refuses to resume a design where its controller is to be written when a file is there now,
/// unless --force says to replace it. A design writes its controller only as it ends, so the file
/// was put there since the design began, or was there when it began over it with --force (found
/// by the twentieth probe: a mission copied there was replaced without a word when the resumed
/// design ended; by the twenty-seventh: a controller imported there, too).
fn refuse_foreign_output(request: &Request) -> Result<()> {
    let output = &request.output;
    if !holds_something(output) {
        return Ok(());
    }
    bail!(
        "{} is there, and the resumed design would replace it when it ends. A design writes its controller only \
         as it ends: if the design began over that file with --force (or ended before it could remove its \
         checkpoint), resume with --force; otherwise move it away, or give -o",
        hal::host::shown(output)
    )
}

/// What is about to happen, and what a good score is on this mission.
fn announce(request: &Request, checkpoint: &Path, ranks: Option<&mpi::Mpi>) {
    if let Some(m) = ranks {
        tracing::info!(
            "MPI: {} ranks (rank 0 runs the optimizer); if a rank dies, mpirun stops the job: \
             resume with gianduja design --resume {}",
            m.ranks(),
            crate::text::path_word(checkpoint)
        );
    }
    // Found by the twenty-third probe: EvoCom said "1500 simulations" and ran 1200.
    let used = crate::optimise::design::simulations_planned(request)
        .map_or(String::new(), |(used, how)| format!(" ({used} of them used: {how})"));
    tracing::info!(
        "designing {} for {} under the {} model: {} simulations{used}, seed {} (checkpoint {})",
        request.method,
        // Escaped as every other message escapes (tracing's own escape would say `\x1b`).
        hal::host::printable(&request.mission),
        hal::host::printable(&request.model),
        request.budget,
        request.seed,
        hal::host::shown(checkpoint)
    );
    if let Ok(mission) = crate::evaluate::scenario::load_mission(&request.mission) {
        tracing::info!(
            "{}: {}; a run scores at most {} (higher is better; the progress line's best is the mean \
             of the best candidate's runs so far, and moves as it gets more)",
            mission.name,
            mission.description,
            mission.objective.ceiling()
        );
    }
}

/// The design's files, locked and checked before it starts: two designs of one output would
/// write over each other's checkpoint and log; a checkpoint or a log that is something else is
/// not written over; a new design onto a finished one needs --force.
fn take_the_files(
    a: &Design,
    request: &Request,
    checkpoint: &Path,
    resume: bool,
) -> Result<(Option<FileLock>, [FileLock; 2])> {
    let lock = lock_design(&request.output, checkpoint, request.log.as_deref())?;
    if let Some(log) = &request.log {
        refuse_foreign_log(log)?;
    }
    if !resume && checkpoint.exists() && !crate::optimise::journal::is_checkpoint(checkpoint) {
        bail!(
            "the checkpoint {} is there and is not a design's checkpoint: give another --checkpoint",
            checkpoint.display()
        );
    }
    if !resume && checkpoint.exists() {
        // One an earlier build's optimiser wrote cannot be continued (found by the twenty-sixth
        // probe: this said to resume what the resume refuses).
        let saved = crate::optimise::journal::read_checkpoint(checkpoint).ok();
        if let Some(outdated) =
            saved.and_then(|s| crate::optimise::journal::outdated(checkpoint, s.version, &s.request))
        {
            bail!("{outdated}: remove it to start this design afresh, or finish it with the build that wrote it");
        }
        bail!(
            "{} already exists: continue it with `gianduja design --resume {}`, or remove it to start over",
            checkpoint.display(),
            crate::text::path_word(checkpoint)
        );
    }
    // A resumed design writes where it began unless -o says otherwise. A new place must hold
    // nothing; the old one may hold the controller the design began over with --force, and
    // nothing else.
    let new_place = !resume || a.output.is_some();
    if !a.force {
        if new_place { refuse_finished(request)? } else { refuse_foreign_output(request)? }
    }
    // A new design's log given by name that holds an earlier design's log (the default one is
    // the controller's, which refuse_finished looks at).
    if !resume
        && !a.force
        && let Some(log) = a.log.as_deref().filter(|l| holds_something(l))
    {
        bail!(
            "the log {} holds an earlier design's log: give another --log, or --force to replace it",
            hal::host::shown(log)
        );
    }
    Ok(lock)
}

pub(super) fn run(a: Design) -> Result<()> {
    let (request, checkpoint, resume) = request(&a)?;
    let checked = check_files(&request, &checkpoint);
    if resume && a.output.is_none() {
        checked.context("the design cannot go on where it began: give -o (and --log) to write it elsewhere")?;
    } else {
        checked?;
    }
    // Refuse bad requests before anything starts. A resumed one's mission and model are named
    // by its checkpoint (found by the eighteenth probe: a mission file moved since was "unknown",
    // with no word of where the name came from).
    let workers = match design::check(&request) {
        Err(e) if resume => Err(e.context(format!(
            "the design of checkpoint {} (mission {}, model {}) cannot go on",
            checkpoint.display(),
            hal::host::printable(&request.mission),
            hal::host::printable(&request.model)
        ))),
        checked => checked,
    }?;
    let local = crate::evaluate::engine::Threads::new(workers, a.threads);
    super::interrupt_on_signals(&INTERRUPT, "design");
    let ranks = mpi::start(a.mpi)?;
    if let Some(worker) = ranks.as_ref().and_then(|m| m.worker()) {
        // Not rank 0: simulate what rank 0 asks, until it is done.
        return worker.serve(local);
    }
    let ready = take_the_files(&a, &request, &checkpoint, resume);
    let lock = match ready {
        Ok(lock) => lock,
        Err(e) => {
            // The other ranks wait for work: they are told there is none.
            if let Some(m) = &ranks {
                m.stop_workers();
            }
            return Err(e);
        }
    };
    // A progress line redrawn in place, ended by a line break (not with JSON diagnostics).
    let tty = std::io::stderr().is_terminal() && !super::logging::json();
    announce(&request, &checkpoint, ranks.as_ref());
    let mut progress = Line::new(tty);
    // What --force says to replace; without it the checks above found nothing there, and a file
    // put there since is not replaced.
    let replaces = if a.force { crate::files::held(&request.output) } else { None };
    let options = RunOptions {
        threads: a.threads,
        checkpoint: checkpoint.clone(),
        resume,
        interrupt: &INTERRUPT,
        stop_after: a.stop_after,
        replaces,
    };
    let result = match &ranks {
        Some(m) => m.design(&request, options, &mut progress, local.clone()),
        None => design::design_on(&request, options, &mut progress, &local),
    };
    progress.finish();
    let outcome = match result {
        Ok(o) => o,
        Err(e) => {
            if tty {
                hal::host::say_on_stderr(format_args!("\n"));
            }
            if let Some(i) = e.downcast_ref::<Interrupted>() {
                // A design begun over a file with --force resumes with it (not over one put
                // there since, which the resume refuses, saying why).
                let same = replaces.is_some() && crate::files::held(&request.output) == replaces;
                let force = if same { " --force" } else { "" };
                super::progress::say(&format!(
                    "{i}\ncontinue with: gianduja design --resume {}{force}",
                    crate::text::path_word(&i.checkpoint)
                ));
                drop(lock);
                std::process::exit(130);
            }
            return Err(e).context("design failed");
        }
    };
    if tty {
        hal::host::say_on_stderr(format_args!("\n"));
    }
    // The controller is written: the checkpoint has served (a design of this output again
    // is refused for the controller, not for a stale checkpoint).
    if let Err(e) = std::fs::remove_file(&checkpoint)
        && e.kind() != std::io::ErrorKind::NotFound
    {
        tracing::warn!("could not remove the finished design's checkpoint {}: {e}", checkpoint.display());
    }
    // Released before printing: a standard output that cannot be written ends the process.
    drop(lock);
    print_outcome(&request, &outcome);
    report_time(&outcome, &local, ranks.is_some());
    Ok(())
}

/// What was written, and the controller: its description and AutoMoDe string.
fn print_outcome(request: &Request, outcome: &design::Outcome) {
    let c = &outcome.controller;
    println!(
        "wrote {} ({}{}; mean score {:.1} over its design runs)",
        hal::host::shown(&request.output),
        used_text(request, outcome),
        spared_text(outcome),
        outcome.mean_score
    );
    crate::files::warn_unreachable(c, &request.output.display().to_string());
    if let Some(log) = &outcome.log_cut {
        tracing::warn!(
            "the design log {} stops where it could not be written (see the warning above): the controller is whole, \
             its log is not",
            log.display()
        );
    }
    print!("{}", describe::describe(c));
    if let Ok(s) = automode::write(c) {
        println!("AutoMoDe string: {s}");
    }
}

/// "19950 of the 20000 simulations: ...": the simulations used, and why an iterated F-race
/// left some of its budget (evolution and random search say what they will use as they start).
fn used_text(request: &Request, outcome: &design::Outcome) -> String {
    let races = request.optimizer == design::Optimizer::Method
        && request.method.architecture() == fsm_format::Architecture::Pfsm;
    if races && outcome.used < request.budget {
        format!(
            "{} of the {} simulations (the {} left were too few for another race, where irace stops)",
            outcome.used,
            request.budget,
            request.budget - outcome.used
        )
    } else {
        format!("{} simulations", outcome.used)
    }
}

/// ", 1200 read from the checkpoint, 3000 not run: ...": the simulations not run.
fn spared_text(outcome: &design::Outcome) -> String {
    let mut text = String::new();
    if outcome.replayed > 0 {
        text += &format!(", {} read from the checkpoint", outcome.replayed);
    }
    if outcome.reused > 0 {
        text += &format!(", {} not run: an earlier candidate with the same PFSM had run on the seed", outcome.reused);
    }
    text
}

/// Where the design's wall time went: the simulations themselves (the threads' time over the threads),
/// the optimiser and bookkeeping, and threads waiting for each other at the end of a batch.
fn report_time(outcome: &design::Outcome, local: &crate::evaluate::engine::Threads, mpi: bool) {
    let (inside, total) = (outcome.simulating.as_secs_f64(), outcome.total.as_secs_f64());
    if mpi {
        tracing::info!(
            "time: {total:.1} s in all, {inside:.1} s in batches of simulations; optimiser and bookkeeping {:.1} s ({:.1} %)",
            total - inside,
            100.0 * (total - inside) / total.max(1e-9)
        );
        return;
    }
    if !outcome.earlier.is_zero() {
        tracing::info!(
            "the design's earlier runs, before this resume, took {:.1} s of wall time; the figures below are this run's",
            outcome.earlier.as_secs_f64()
        );
    }
    let threads = local.threads() as f64;
    let ideal = local.busy().as_secs_f64() / threads;
    let overhead = (total - ideal).max(0.0);
    // The threads' time in simulations is wall time: on a machine shared with other work it is
    // more than the CPU the process was given, which is said beside it (found by the
    // twenty-sixth probe: it was called core-seconds).
    let cpu = crate::process::cpu_time(nix::sys::resource::UsageWho::RUSAGE_SELF).as_secs_f64();
    tracing::info!(
        "time: {total:.1} s wall on {}; the simulations took {:.1} s of the threads' time, {ideal:.1} s per \
         thread (the process had {cpu:.1} s of CPU); overhead {overhead:.1} s ({:.1} % of the wall time): \
         optimiser and bookkeeping {:.1} s, threads waiting at the ends of batches {:.1} s",
        crate::text::counted(local.threads(), "thread"),
        local.busy().as_secs_f64(),
        100.0 * overhead / total.max(1e-9),
        (total - inside).max(0.0),
        (inside - ideal).max(0.0)
    );
}

#[cfg(test)]
mod tests {
    use super::is_design_record;

    #[test]
    fn a_design_s_first_record_cut_short_is_still_its_log() {
        let record = br#"{"iteration":1,"configurations":1024,"used":5392,"elites":[]}"#;
        assert!(is_design_record(&[record.as_slice(), b"\n"].concat(), false));
        assert!(is_design_record(record, true));
        // Cut by a full disk: the beginning of a record, with no end of line, and nothing after.
        assert!(is_design_record(&record[..30], true));
        assert!(is_design_record(br#"{"generation":3,"of""#, true));
        assert!(is_design_record(br#"{"candid"#, true));
        // The same bytes followed by more lines are no record; neither is a controller or a trace.
        assert!(!is_design_record(&record[..30], false));
        assert!(!is_design_record(b"format = \"gianduja-pfsm\"\n", false));
        assert!(!is_design_record(b"{\"robot\":3,\"step\":", true));
        assert!(!is_design_record(b"--nstates 2 --s0 0", true));
    }
}

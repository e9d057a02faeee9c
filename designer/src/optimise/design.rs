//! `gianduja design`: from a mission and a method to a controller file.
//!
//! PFSM methods are designed by iterated F-race ([`crate::optimise::irace`]) over the method's space
//! ([`crate::optimise::space`]); EvoCom methods by evolution ([`crate::optimise::evolution`]); both can be replaced
//! by uniform random search, the baseline. Every run goes through the evaluation engine.
//!
//! Checkpoints: every evaluation is journaled. The optimisers are deterministic functions of
//! the seed and the scores, so resuming replays the design from the start, taking the scores of
//! the journal instead of simulating them, and continues where it stopped: the final
//! controller is the one an uninterrupted run gives. The journal is written atomically every
//! few seconds, on Ctrl-C and at the end.

use std::collections::HashMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow, bail};
use fsm_format::{Architecture, Body, Controller, Method, Network, automode};
use hal::rng::{Draw, derive_seed, generator};
use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::evaluate::engine::{Engine, Task, Threads};
use crate::evaluate::scenario::{Scenario, cannot_hear};
use crate::optimise::Phase;
use crate::optimise::evolution::{self, Individual, Run, Scorer};
use crate::optimise::irace::{self, Configuration, Evaluator, Irace, Job, Settings};
use crate::optimise::journal::Journal;
pub use crate::optimise::journal::{Saved, read_checkpoint};
use crate::optimise::repeats::Repeats;
use crate::optimise::space::Space;

/// How a design searches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Optimizer {
    /// The method's own: iterated F-race for PFSMs, evolution for networks.
    Method,
    /// Uniform random search: budget/10 candidates, each on the same 10 seeds; best mean wins.
    Random,
}

/// Everything that determines a design's result (threads do not).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Request {
    /// Mission name or file.
    pub mission: String,
    /// Method name.
    pub method: Method,
    /// Simulations allowed.
    pub budget: u64,
    /// Seed of every random choice.
    pub seed: u64,
    /// Design model name or file.
    pub model: String,
    /// Search.
    pub optimizer: Optimizer,
    /// Controller file to write.
    pub output: PathBuf,
    /// Optional JSON Lines log of iterations.
    pub log: Option<PathBuf>,
}

impl Request {
    /// "gianduja on stop under design, 1350 simulations, seed 3": what is designed.
    pub fn summary(&self) -> String {
        let search = match self.optimizer {
            Optimizer::Method => "",
            Optimizer::Random => ", random search",
        };
        format!(
            "{} on {} under {}, {} simulations, seed {}{search}",
            self.method, self.mission, self.model, self.budget, self.seed
        )
    }

    /// Whether `other` asks for the same design: everything but where the results go, so that
    /// an experiment directory moved to another place or machine resumes from its checkpoints.
    pub(crate) fn same_design(&self, other: &Request) -> bool {
        let Request { mission, method, budget, seed, model, optimizer, output: _, log: _ } = self;
        (mission, method, budget, seed, model, optimizer)
            == (&other.mission, &other.method, &other.budget, &other.seed, &other.model, &other.optimizer)
    }
}

/// The result of a design.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// The designed controller.
    pub controller: Controller,
    /// Its mean score over the runs the optimiser gave it.
    pub mean_score: f64,
    /// Simulations used.
    pub used: u64,
    /// Simulations read back from the checkpoint instead of run.
    pub replayed: u64,
    /// Simulations not run because the same PFSM, an earlier candidate, had run on the seed
    /// (module `optimise::repeats`).
    pub reused: u64,
    /// Wall time spent simulating, by this process.
    pub simulating: Duration,
    /// Wall time of the whole design, by this process.
    pub total: Duration,
    /// Wall time of the earlier processes that the checkpoint resumed from (zero without a
    /// resume, and for checkpoints of version 1, which did not record it).
    pub earlier: Duration,
    /// The log, if it could not be written to the end (a full disk): it stops where it failed.
    pub log_cut: Option<PathBuf>,
}

/// The design stopped on Ctrl-C; the checkpoint holds everything done.
#[derive(Debug, Clone, thiserror::Error)]
#[error("design interrupted after {used} of {budget} simulations; checkpoint saved to {}", checkpoint.display())]
pub struct Interrupted {
    /// Simulations done.
    pub used: u64,
    /// Budget.
    pub budget: u64,
    /// Where the state is.
    pub checkpoint: PathBuf,
}

/// A file was put where the design writes its controller while it ran: it is not replaced, and
/// the design is whole in its checkpoint (found by the twenty-seventh probe: a controller
/// imported there after an interruption was replaced by the resumed design without a word).
#[derive(Debug, Clone, thiserror::Error)]
#[error(
    "{} was put there while the design ran, and is not replaced: the design is whole in its checkpoint; \
     move that file away (or give -o), then `gianduja design --resume {}` writes the design at once",
    hal::host::shown(output),
    crate::text::path_word(checkpoint)
)]
pub struct Appeared {
    /// Where the controller was to be written.
    pub output: PathBuf,
    /// The design's checkpoint.
    pub checkpoint: PathBuf,
}

/// Where a design reports progress.
pub trait Progress {
    /// `used` of `budget` simulations done, `simulated` of them by this process (not replayed
    /// from a checkpoint, nor a repeat's score taken); `phase` says which iteration or
    /// generation; `best` is the best mean score so far, with the number of runs it is the mean
    /// of.
    fn update(&mut self, used: u64, budget: u64, simulated: u64, phase: &str, best: Option<Best>);
}

/// The best candidate's mean score, and over how many runs: an elite's mean over more
/// instances can fall, which the progress line should not leave unexplained.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Best {
    /// Mean score.
    pub score: f64,
    /// Runs it is the mean of.
    pub runs: usize,
}

/// Progress that goes nowhere.
#[derive(Debug)]
pub struct Silent;

impl Progress for Silent {
    fn update(&mut self, _: u64, _: u64, _: u64, _: &str, _: Option<Best>) {}
}

/// The smallest budget `optimizer` accepts for `method`.
pub fn minimum_budget(method: Method, optimizer: Optimizer) -> u64 {
    match (optimizer, method.architecture()) {
        (Optimizer::Random, _) => RANDOM_RUNS,
        (Optimizer::Method, Architecture::Network) => evolution::minimum_budget(),
        (Optimizer::Method, Architecture::Pfsm) => {
            let d = Space::of(method).expect("PFSM methods have spaces").dimension();
            irace::minimum_budget(d, &Settings::new(0))
        }
    }
}

/// What a design of `request` will run where its optimiser spends its budget in whole steps:
/// the simulations, and how they fall ("2 generations of 1000 runs and the final
/// re-evaluation's 200"). `None` where it is given the whole budget (the race spends what it
/// can of it, as irace does).
pub fn simulations_planned(request: &Request) -> Option<(u64, String)> {
    let budget = request.budget;
    let (used, how) = match (request.optimizer, request.method.architecture()) {
        (Optimizer::Random, _) => {
            let candidates = budget / RANDOM_RUNS;
            (
                candidates * RANDOM_RUNS,
                format!("{} of {RANDOM_RUNS} runs", hal::host::counted(candidates as usize, "candidate")),
            )
        }
        (Optimizer::Method, Architecture::Network) => {
            let generations = evolution::generations(budget);
            let runs = (evolution::POPULATION * evolution::RUNS) as u64;
            let how = format!(
                "{} of {runs} runs and the final re-evaluation's {}",
                hal::host::counted(generations as usize, "generation"),
                evolution::POST_EVALUATION
            );
            (generations * runs + evolution::POST_EVALUATION, how)
        }
        (Optimizer::Method, Architecture::Pfsm) => return None,
    };
    (used < budget).then_some((used, how))
}

/// One line per method: its minimum budget, for `--help` and errors.
pub fn minimum_budgets_text() -> String {
    let lines: Vec<String> = Method::ALL
        .iter()
        .map(|&m| {
            let how = search_name(m, Optimizer::Method);
            format!("  {:<12} {:>6} simulations ({how})", m.name(), minimum_budget(m, Optimizer::Method))
        })
        .collect();
    format!("Smallest budgets:\n{}", lines.join("\n"))
}

/// Checks a request before any work: mission, model, method against the mission's messages,
/// budget against the optimiser's minimum, output file form.
pub fn check(request: &Request) -> Result<Scenario> {
    let scenario = Scenario::load(&request.mission, &request.model)?;
    check_with(request, &scenario)?;
    Ok(scenario)
}

/// How `optimizer` searches for `method`: "iterated F-race", "evolution" or "random search".
fn search_name(method: Method, optimizer: Optimizer) -> &'static str {
    match (optimizer, method.architecture()) {
        (Optimizer::Method, Architecture::Pfsm) => "iterated F-race",
        (Optimizer::Method, Architecture::Network) => "evolution",
        (Optimizer::Random, _) => "random search",
    }
}

/// Whether `method` can be designed for `mission` by `optimizer` on `budget` simulations: its
/// robots must hear the mission's messages, and the budget reach the optimiser's minimum (for
/// evolution: one generation and the final re-evaluation). A design and an experiment's plan
/// check the same.
pub fn check_method(method: Method, optimizer: Optimizer, budget: u64, mission: &sim_hal::Mission) -> Result<()> {
    if let Some(why) = cannot_hear(method, mission) {
        bail!("cannot design {method} controllers for {}: {why}", mission.name);
    }
    let minimum = minimum_budget(method, optimizer);
    if budget < minimum {
        // The table is of the methods' own searches; random search's minimum is said alone
        // (found by the twenty-seventh probe: its error listed the others').
        let table = match optimizer {
            Optimizer::Method => format!("\n{}", minimum_budgets_text()),
            Optimizer::Random => String::new(),
        };
        bail!(
            "budget {budget} is too small: {} needs at least {minimum} simulations for {method}{table}",
            search_name(method, optimizer)
        );
    }
    Ok(())
}

/// [`check`] against a scenario already loaded.
fn check_with(request: &Request, scenario: &Scenario) -> Result<()> {
    check_method(request.method, request.optimizer, request.budget, &scenario.mission)?;
    let form = crate::files::output_form(&request.output)?;
    if form == fsm_format::Form::AutoMoDe && request.method.architecture() == Architecture::Network {
        bail!("{}: networks have no AutoMoDe form; write .gfsm or .toml", request.output.display());
    }
    Ok(())
}

/// Simulations per worker in one part of a batch: enough that the workers' waiting at the end
/// of a part stays below a percent of it, few enough that a part lasts seconds.
pub(crate) const PART_PER_WORKER: usize = 128;

/// Simulations in one part of a batch on `engine`: [`PART_PER_WORKER`] for each of its workers.
pub(crate) fn part_size(engine: &dyn Engine) -> usize {
    PART_PER_WORKER * engine.workers().max(1)
}

/// Runs the simulations of a design through the engine and the journal.
struct Runner<'a> {
    engine: &'a dyn Engine,
    journal: Journal,
    interrupt: &'a AtomicBool,
    progress: &'a mut dyn Progress,
    space: Option<Space>,
    method: Method,
    budget: u64,
    used: u64,
    controllers: HashMap<usize, Controller>,
    stop_after: Option<u64>,
    simulating: Duration,
    /// Simulations this process ran (not replayed from the journal, nor repeats).
    simulated: u64,
    repeats: Repeats,
    reused: u64,
}

impl<'a> Runner<'a> {
    /// A runner of `request`'s simulations on `engine`, journaled in `journal`, searching `space`
    /// (a PFSM method's; none for networks).
    fn new(
        engine: &'a dyn Engine,
        journal: Journal,
        interrupt: &'a AtomicBool,
        progress: &'a mut dyn Progress,
        request: &Request,
        space: Option<Space>,
    ) -> Runner<'a> {
        Runner {
            engine,
            journal,
            interrupt,
            progress,
            space,
            method: request.method,
            // The progress is told against what will run.
            budget: simulations_planned(request).map_or(request.budget, |(used, _)| used),
            used: 0,
            controllers: HashMap::new(),
            stop_after: None,
            simulating: Duration::ZERO,
            simulated: 0,
            repeats: Repeats::default(),
            reused: 0,
        }
    }

    /// Saves the journal and gives the error that ends the design where it stands, `in_batch`
    /// simulations into a batch (the parts of a generation already journaled).
    fn interrupted(&mut self, in_batch: u64) -> Result<anyhow::Error> {
        self.journal.save()?;
        let used = self.used + in_batch;
        Ok(Interrupted { used, budget: self.budget, checkpoint: self.journal.path.clone() }.into())
    }

    /// Scores of `(key, controller, run seed)` items: from the journal when known, from an
    /// earlier candidate's run when the controller repeats it, and otherwise simulated (once
    /// for repeats within the batch).
    fn scores(
        &mut self,
        items: Vec<((u32, u32), Controller, u64)>,
        phase: &str,
        best: Option<Best>,
    ) -> Result<Vec<f64>> {
        let interrupted = self.interrupt.load(Ordering::SeqCst) || self.stop_after.is_some_and(|n| self.used >= n);
        let mut out = vec![f64::NAN; items.len()];
        let machines: Vec<_> = items.iter().map(|(_, c, _)| self.repeats.machine(c)).collect();
        // Items to simulate, and repeats that take the score of an earlier item of this batch.
        let mut todo = Vec::new();
        let mut copies = Vec::new();
        let mut first_of = HashMap::new();
        // What the checkpoint holds of this batch: its replayed scores, then each part simulated.
        let mut done = 0;
        for (i, ((key, _, seed), machine)) in items.iter().zip(&machines).enumerate() {
            if let Some(&s) = self.journal.known.get(key) {
                out[i] = s;
                done += 1;
                self.journal.replayed += 1;
                if let Some(m) = *machine {
                    self.repeats.record(m, *seed, s);
                }
            } else if let Some(s) = machine.and_then(|m| self.repeats.score(m, *seed)) {
                out[i] = s;
                self.reused += 1;
            } else if let Some(&first) = machine.and_then(|m| first_of.get(&(m, *seed))) {
                copies.push((i, first));
            } else {
                if let Some(m) = *machine {
                    first_of.insert((m, *seed), i);
                }
                todo.push(i);
            }
        }
        if !todo.is_empty() && interrupted {
            return Err(self.interrupted(done)?);
        }
        // A large batch (an EvoCom generation) is simulated in parts, each journaled as it
        // ends: Ctrl-C waits for one part, not for the generation, and a crash loses at most
        // the runs since the last save (every SAVE_EVERY), not a whole generation.
        for (n, part) in todo.chunks(part_size(self.engine)).enumerate() {
            // Counted as the checkpoint holds them (found by the eighteenth probe: an EvoCom
            // generation stopped after 768 runs said "after 0 simulations").
            if n > 0 && self.interrupt.load(Ordering::SeqCst) {
                return Err(self.interrupted(done)?);
            }
            done += part.len() as u64;
            let tasks: Vec<Task<'_>> =
                part.iter().map(|&i| Task { controller: &items[i].1, run_seed: items[i].2 }).collect();
            let start = Instant::now();
            let scores = self.engine.scores(&tasks)?;
            self.simulating += start.elapsed();
            self.simulated += part.len() as u64;
            for (&i, s) in part.iter().zip(scores) {
                out[i] = s;
                if let Some(m) = machines[i] {
                    self.repeats.record(m, items[i].2, s);
                }
                self.journal.record(items[i].0, s);
            }
            self.journal.save_if_due()?;
        }
        for &(i, first) in &copies {
            out[i] = out[first];
            self.reused += 1;
        }
        // Every score is journaled, spared or not: a resumed design replays them all.
        for (i, (key, _, _)) in items.iter().enumerate() {
            if !self.journal.known.contains_key(key) {
                self.journal.record(*key, out[i]);
            }
        }
        self.used += items.len() as u64;
        self.journal.save_if_due()?;
        self.progress.update(self.used, self.budget, self.simulated, phase, best);
        Ok(out)
    }

    fn controller_of(&mut self, id: usize, values: &[Option<f64>]) -> Result<Controller> {
        if let Some(c) = self.controllers.get(&id) {
            return Ok(c.clone());
        }
        let c = self.space.as_ref().expect("PFSM design").controller(values)?;
        self.controllers.insert(id, c.clone());
        Ok(c)
    }
}

/// "iteration 3/9", or "iteration 11 (past the 9 planned)" when budget was left over.
fn phase_text(p: &Phase) -> String {
    if p.index > p.of {
        format!("{} {} (past the {} planned)", p.name, p.index, p.of)
    } else {
        format!("{} {}/{}", p.name, p.index, p.of)
    }
}

fn best_of(p: &Phase) -> Option<Best> {
    p.best_cost.map(|c| Best { score: -c, runs: p.best_runs })
}

impl Evaluator for Runner<'_> {
    fn costs(&mut self, jobs: &[Job], configs: &[Configuration], phase: Phase) -> Result<Vec<f64>> {
        let mut items = Vec::with_capacity(jobs.len());
        for j in jobs {
            let c = self.controller_of(j.config, &configs[j.config].values)?;
            items.push(((j.config as u32, j.row as u32), c, j.run_seed));
        }
        let scores = self.scores(items, &phase_text(&phase), best_of(&phase))?;
        Ok(scores.into_iter().map(|s| -s).collect())
    }
}

impl Scorer for Runner<'_> {
    fn scores(&mut self, runs: &[Run], population: &[Individual], phase: Phase) -> Result<Vec<f64>> {
        let method = self.method;
        let items = runs
            .iter()
            .map(|r| {
                let ind = population.iter().find(|i| i.id == r.individual).expect("run of a member");
                let c = Controller { method, body: Body::Network(Network::new(ind.weights.clone())) };
                ((r.individual as u32, r.seed_index as u32), c, r.run_seed)
            })
            .collect();
        Runner::scores(self, items, &phase_text(&phase), best_of(&phase))
    }
}

/// The design's log (`--log`), if any: one JSON object per line, truncated at the start of a
/// (re)run. A log that cannot be written (a full disk) is given up with a warning naming it; the
/// design goes on, and the path of such a log is kept (the second field) for the design's end.
struct Log(Option<(std::fs::File, PathBuf)>, Option<PathBuf>);

impl Log {
    fn open(path: Option<&Path>) -> Result<Log> {
        let open = |p: &Path| {
            // A FIFO is written to if some process reads it, refused at once if none does.
            if hal::host::named_fifo(p) {
                crate::files::open_special(p)
            } else {
                std::fs::File::create(p).with_context(|| format!("cannot write log {}", p.display()))
            }
        };
        Ok(Log(
            match path {
                Some(p) => Some((open(p)?, p.to_path_buf())),
                None => None,
            },
            None,
        ))
    }

    /// Flushes the log to disk: it is the design's record once its checkpoint is gone.
    fn sync(&mut self) {
        if let Some((f, path)) = &self.0
            && let Err(e) = f.sync_all()
            && f.metadata().is_ok_and(|m| m.is_file())
        {
            tracing::warn!("the design log {} could not be flushed to disk ({e})", path.display());
        }
    }

    fn line(&mut self, value: serde_json::Value) {
        if let Some((f, path)) = &mut self.0
            && let Err(e) = writeln!(f, "{value}").and_then(|()| f.flush())
        {
            tracing::warn!(
                "the design log {} could not be written ({e}); the design goes on without it",
                path.display()
            );
            self.1 = Some(path.clone());
            self.0 = None;
        }
    }
}

/// Options that do not change the result.
#[derive(Debug)]
pub struct RunOptions<'a> {
    /// Worker threads (0 = one per core).
    pub threads: usize,
    /// The checkpoint file.
    pub checkpoint: PathBuf,
    /// Continue from the checkpoint.
    pub resume: bool,
    /// Raised by Ctrl-C.
    pub interrupt: &'a AtomicBool,
    /// Stop (as on Ctrl-C) once this many simulations are done: for testing resumption.
    pub stop_after: Option<u64>,
    /// What the controller's file held as the design began (`--force` told it to replace that):
    /// anything else there when it ends is not replaced ([`Appeared`]).
    pub replaces: Option<crate::files::Held>,
}

/// Designs a controller as `request` says and writes it to `request.output`, simulating on
/// this machine's threads.
pub fn design(request: &Request, options: RunOptions<'_>, progress: &mut dyn Progress) -> Result<Outcome> {
    let scenario = check(request)?;
    let engine = Threads::new(scenario, options.threads);
    design_on(request, options, progress, &engine)
}

/// [`design`], simulating through `engine` (which must hold the request's scenario): the
/// result is the same whatever the engine.
pub fn design_on(
    request: &Request,
    options: RunOptions<'_>,
    progress: &mut dyn Progress,
    engine: &dyn Engine,
) -> Result<Outcome> {
    check_with(request, engine.scenario())?;
    let journal = Journal::open(options.checkpoint, request, options.resume)?;
    let space = (request.method.architecture() == Architecture::Pfsm).then(|| Space::of(request.method)).transpose()?;
    let mut runner = Runner::new(engine, journal, options.interrupt, progress, request, space);
    runner.stop_after = options.stop_after;
    let start = Instant::now();
    let mut log = Log::open(request.log.as_deref())?;
    let (controller, mean_score) = match (request.optimizer, request.method.architecture()) {
        (Optimizer::Method, Architecture::Pfsm) => race(request, &mut runner, &mut log)?,
        (Optimizer::Method, Architecture::Network) => evolve(request, &mut runner, &mut log)?,
        (Optimizer::Random, _) => random_search(request, &mut runner, &mut log)?,
    };
    runner.journal.save()?;
    log.sync();
    let appeared = || Appeared { output: request.output.clone(), checkpoint: runner.journal.path.clone() };
    if crate::files::held(&request.output).is_some_and(|now| Some(now) != options.replaces) {
        return Err(appeared().into());
    }
    // Where nothing is there, made only if nothing is there yet: a file put there after the look
    // is not replaced either.
    let nothing_there = options.replaces.is_none() && std::fs::symlink_metadata(&request.output).is_err();
    if nothing_there {
        if !crate::files::create_controller(&request.output, &controller)? {
            return Err(appeared().into());
        }
    } else {
        crate::files::write_controller(&request.output, &controller)?;
    }
    Ok(Outcome {
        controller,
        mean_score,
        used: runner.used,
        replayed: runner.journal.replayed,
        reused: runner.reused,
        simulating: runner.simulating,
        total: start.elapsed(),
        earlier: runner.journal.earlier,
        log_cut: log.1,
    })
}

fn race(request: &Request, runner: &mut Runner<'_>, log: &mut Log) -> Result<(Controller, f64)> {
    let space = runner.space.clone().expect("PFSM");
    let mut irace = Irace::new(&space, Settings::new(request.budget), request.seed);
    let elites = irace.run(runner, |r| {
        let elites: Vec<serde_json::Value> = r
            .elites
            .iter()
            .map(|e| json!({"id": e.id, "mean_score": -e.mean_cost, "runs": e.runs, "automode": e.command_line}))
            .collect();
        log.line(
            json!({"iteration": r.iteration, "configurations": r.configurations, "used": r.used, "elites": elites}),
        );
    })?;
    let best = elites.first().ok_or_else(|| anyhow!("the race ended without survivors"))?;
    Ok((space.controller(&irace.configs[best.id].values)?, -best.mean_cost))
}

fn evolve(request: &Request, runner: &mut Runner<'_>, log: &mut Log) -> Result<(Controller, f64)> {
    let method = request.method;
    let (outputs, genes) = (method.network_outputs(), method.network_inputs() * method.network_outputs());
    let (best, score) = evolution::evolve(genes, outputs, request.budget, request.seed, runner, |g| {
        let elites: Vec<serde_json::Value> =
            g.elites.iter().map(|&(id, s)| json!({"id": id, "mean_score": s})).collect();
        log.line(json!({"generation": g.generation, "of": g.of, "used": g.used, "elites": elites}));
    })?;
    Ok((Controller { method, body: Body::Network(Network::new(best.weights)) }, score))
}

/// Runs per candidate of random search (its minimum budget: one candidate).
const RANDOM_RUNS: u64 = 10;

fn random_search(request: &Request, runner: &mut Runner<'_>, log: &mut Log) -> Result<(Controller, f64)> {
    let method = request.method;
    let mut rng = generator(derive_seed(request.seed, 1));
    let seeds: Vec<u64> = (0..RANDOM_RUNS).map(|r| derive_seed(derive_seed(request.seed, 2), r)).collect();
    let mut best: Option<(Controller, f64)> = None;
    let candidates = request.budget / RANDOM_RUNS;
    for k in 0..candidates {
        let controller = match &runner.space {
            Some(space) => space.controller(&space.sample_uniform(&mut rng))?,
            None => {
                let n = method.network_inputs() * method.network_outputs();
                Controller {
                    method,
                    body: Body::Network(Network::new((0..n).map(|_| rng.uniform_in(-5.0, 5.0)).collect())),
                }
            }
        };
        let items = seeds.iter().enumerate().map(|(r, &s)| ((k as u32, r as u32), controller.clone(), s)).collect();
        let phase = format!("candidate {}/{candidates}", k + 1);
        let mean = runner
            .scores(items, &phase, best.as_ref().map(|&(_, score)| Best { score, runs: RANDOM_RUNS as usize }))?
            .iter()
            .sum::<f64>()
            / RANDOM_RUNS as f64;
        if best.as_ref().is_none_or(|(_, b)| evolution::rank_key(mean) > evolution::rank_key(*b)) {
            best = Some((controller, mean));
        }
    }
    let (controller, score) = best.expect("the minimum budget, RANDOM_RUNS, gives a candidate");
    log.line(json!({"candidates": candidates, "used": runner.used, "best_mean_score": score, "automode": automode::write(&controller).ok()}));
    Ok((controller, score))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An engine that counts the simulations it runs.
    struct Counting {
        threads: Threads,
        runs: std::cell::Cell<usize>,
    }

    impl Engine for Counting {
        fn scenario(&self) -> &Scenario {
            self.threads.scenario()
        }

        fn scores(&self, tasks: &[Task<'_>]) -> Result<Vec<f64>> {
            self.runs.set(self.runs.get() + tasks.len());
            self.threads.scores(tasks)
        }

        fn workers(&self) -> usize {
            self.threads.workers()
        }
    }

    /// A fresh directory for a test, and a STOP design of `method` that writes into it.
    fn design_in(name: &str, method: Method) -> (PathBuf, Request) {
        let dir = std::env::temp_dir().join(format!("gianduja-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let request = Request {
            mission: "stop".into(),
            method,
            budget: 20_000,
            seed: 1,
            model: "design".into(),
            optimizer: Optimizer::Method,
            output: dir.join("c.gfsm"),
            log: None,
        };
        (dir, request)
    }

    /// A runner of `request`'s simulations on `engine`, its journal at `checkpoint` (resumed
    /// from it where `resume`).
    fn runner_of<'a>(
        engine: &'a dyn Engine,
        request: &Request,
        checkpoint: PathBuf,
        resume: bool,
        interrupt: &'a AtomicBool,
        progress: &'a mut Silent,
    ) -> Runner<'a> {
        Runner::new(engine, Journal::open(checkpoint, request, resume).unwrap(), interrupt, progress, request, None)
    }

    #[test]
    fn a_repeated_candidate_takes_the_scores_of_its_earlier_runs() {
        let (dir, request) = design_in("repeats", Method::Gianduja);
        let engine = Counting { threads: Threads::new(check(&request).unwrap(), 2), runs: 0.into() };
        let interrupt = AtomicBool::new(false);
        let mut progress = Silent;
        let mut runner = runner_of(&engine, &request, dir.join("design.checkpoint"), false, &interrupt, &mut progress);
        let space = Space::of(Method::Gianduja).unwrap();
        let mut rng = generator(5);
        let (a, b) = (
            space.controller(&space.sample_uniform(&mut rng)).unwrap(),
            space.controller(&space.sample_uniform(&mut rng)).unwrap(),
        );
        // Candidate 2 repeats candidate 0 within the batch; seeds 10 and 11.
        let first =
            vec![((0, 0), a.clone(), 10), ((1, 0), b.clone(), 10), ((2, 0), a.clone(), 10), ((0, 1), a.clone(), 11)];
        let scores = runner.scores(first, "test", None).unwrap();
        assert_eq!(engine.runs.get(), 3);
        assert_eq!(scores[2], scores[0]);
        assert_ne!(scores[0], scores[1], "two different candidates");
        // Candidate 3 repeats candidate 1, on a seed 1 has run on and on a new one.
        let second = vec![((3, 0), b.clone(), 10), ((3, 1), b.clone(), 12)];
        let again = runner.scores(second, "test", None).unwrap();
        assert_eq!(engine.runs.get(), 4);
        assert_eq!(again[0], scores[1]);
        // Every run counts in the budget and is journaled, spared or not; and the spared scores
        // are what simulating gives.
        assert_eq!((runner.used, runner.reused, runner.simulated), (6, 2, 4));
        assert_eq!(runner.journal.known.len(), 6);
        let simulated = engine
            .threads
            .scores(&[Task { controller: &a, run_seed: 10 }, Task { controller: &b, run_seed: 10 }])
            .unwrap();
        assert_eq!([scores[2], again[0]], [simulated[0], simulated[1]]);
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// The last (used, budget) a design told its progress.
    struct LastProgress(Option<(u64, u64)>);

    impl Progress for LastProgress {
        fn update(&mut self, used: u64, budget: u64, _: u64, _: &str, _: Option<Best>) {
            self.0 = Some((used, budget));
        }
    }

    #[test]
    fn a_design_in_whole_steps_tells_what_it_will_run_and_runs_it() {
        // EvoCom's budget goes in generations of 1000 runs after the re-evaluation's 200.
        let (dir, mut request) = design_in("planned", Method::EvoCom);
        for (budget, planned) in [(1500, Some(1200)), (2200, None), (3199, Some(2200))] {
            request.budget = budget;
            assert_eq!(simulations_planned(&request).map(|(used, _)| used), planned, "budget {budget}");
        }
        request.budget = 1500;
        let how = simulations_planned(&request).unwrap().1;
        assert_eq!(how, "1 generation of 1000 runs and the final re-evaluation's 200");
        // Random search's in candidates of 10 runs: a budget of 25 runs 20, and its progress
        // reaches what it runs.
        request.method = Method::Gianduja;
        request.optimizer = Optimizer::Random;
        request.budget = 25;
        assert_eq!(simulations_planned(&request), Some((20, "2 candidates of 10 runs".to_string())));
        let interrupt = AtomicBool::new(false);
        let options = RunOptions {
            threads: 1,
            checkpoint: dir.join("c.checkpoint"),
            resume: false,
            interrupt: &interrupt,
            stop_after: None,
            replaces: None,
        };
        let mut progress = LastProgress(None);
        let outcome = design(&request, options, &mut progress).unwrap();
        assert_eq!(outcome.used, 20);
        assert_eq!(progress.0, Some((20, 20)));
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// An engine that raises an interrupt once it has run its first batch.
    struct InterruptedAfterOne<'a> {
        counting: Counting,
        interrupt: &'a AtomicBool,
    }

    impl Engine for InterruptedAfterOne<'_> {
        fn scenario(&self) -> &Scenario {
            self.counting.scenario()
        }

        fn scores(&self, tasks: &[Task<'_>]) -> Result<Vec<f64>> {
            let scores = self.counting.scores(tasks);
            self.interrupt.store(true, Ordering::SeqCst);
            scores
        }

        fn workers(&self) -> usize {
            self.counting.workers()
        }
    }

    #[test]
    fn an_interrupt_ends_a_large_batch_after_a_part_and_keeps_that_part() {
        let (dir, request) = design_in("parts", Method::EvoCom2);
        let checkpoint = dir.join("design.checkpoint");
        let counting = || Counting { threads: Threads::new(check(&request).unwrap(), 1), runs: 0.into() };
        let interrupt = AtomicBool::new(false);
        let engine = InterruptedAfterOne { counting: counting(), interrupt: &interrupt };
        // A generation's worth of different runs: one part is 128 of them on one worker.
        let golden = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/fixtures/golden/evocom2-v1.gfsm");
        let network = crate::files::read_controller(Path::new(golden), None, false).unwrap();
        let items: Vec<_> = (0..300).map(|i| ((i, 0), network.clone(), u64::from(i) + 1)).collect();
        let mut progress = Silent;
        let mut runner = runner_of(&engine, &request, checkpoint.clone(), false, &interrupt, &mut progress);
        let e = runner.scores(items.clone(), "test", None).unwrap_err();
        assert!(e.downcast_ref::<Interrupted>().is_some(), "{e:#}");
        assert_eq!(engine.counting.runs.get(), PART_PER_WORKER, "one part, then the interrupt");
        // Resumed, the part is taken from the checkpoint and the rest simulated: the scores are
        // those of one uninterrupted batch.
        let calm = AtomicBool::new(false);
        let again = counting();
        let mut progress = Silent;
        let mut resumed = runner_of(&again, &request, checkpoint, true, &calm, &mut progress);
        assert_eq!(resumed.journal.known.len(), PART_PER_WORKER);
        let scores = resumed.scores(items.clone(), "test", None).unwrap();
        assert_eq!(again.runs.get(), 300 - PART_PER_WORKER);
        // The progress line's rate counts only these: the replayed part took no time.
        assert_eq!((resumed.used, resumed.simulated), (300, (300 - PART_PER_WORKER) as u64));
        let tasks: Vec<Task<'_>> = items.iter().map(|(_, c, s)| Task { controller: c, run_seed: *s }).collect();
        assert_eq!(scores, counting().scores(&tasks).unwrap());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_file_put_at_the_output_while_the_design_runs_is_not_replaced() {
        // The design began with nothing there (`replaces: None`); a file there as it ends was put
        // there since: kept, with the design whole in its checkpoint, which resumes to write it.
        let (dir, mut request) = design_in("appeared", Method::Gianduja);
        request.optimizer = Optimizer::Random;
        request.budget = 20;
        std::fs::write(&request.output, "mine\n").unwrap();
        let interrupt = AtomicBool::new(false);
        let checkpoint = dir.join("c.checkpoint");
        let options = |resume, replaces| RunOptions {
            threads: 1,
            checkpoint: checkpoint.clone(),
            resume,
            interrupt: &interrupt,
            stop_after: None,
            replaces,
        };
        let e = design(&request, options(false, None), &mut Silent).unwrap_err();
        let appeared = e.downcast_ref::<Appeared>().unwrap_or_else(|| panic!("{e:#}"));
        assert_eq!(appeared.output, request.output);
        assert_eq!(std::fs::read_to_string(&request.output).unwrap(), "mine\n");
        assert!(e.to_string().contains("was put there while the design ran, and is not replaced"), "{e}");
        // Told to replace what is there, the resume replays the journal and writes the design.
        let outcome = design(&request, options(true, crate::files::held(&request.output)), &mut Silent).unwrap();
        assert_eq!(outcome.replayed, 20);
        assert_eq!(crate::files::read_controller(&request.output, None, false).unwrap(), outcome.controller);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn iterations_past_the_plan_say_so() {
        let phase = |index, of| Phase { name: "iteration", index, of, best_cost: Some(-3.0), best_runs: 5 };
        assert_eq!(phase_text(&phase(3, 9)), "iteration 3/9");
        assert_eq!(phase_text(&phase(11, 9)), "iteration 11 (past the 9 planned)");
        assert_eq!(best_of(&phase(1, 9)), Some(Best { score: 3.0, runs: 5 }));
    }
}

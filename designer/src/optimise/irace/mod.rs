//! Iterated F-race, as irace 3.5 does it with its default settings (the version nearest the
//! paper): uniform initial sampling, elitist racing, no post-selection
//! (`optimizers-and-statistics.md` §A).
//!
//! Costs are minimised (the designer passes −score). An instance is a (mission, seed) pair; with
//! one mission, the rows of the race are seeds.

pub mod elimination;
pub mod tnorm;

use std::collections::{HashMap, HashSet};

use anyhow::Result;
use hal::rng::{Draw, Generator, derive_seed, generator};

use crate::optimise::Phase;
use crate::optimise::space::{Kind, Space, Values};

/// irace's settings (defaults of irace 3.5; `digits` comes from the space).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Total number of runs (maxExperiments).
    pub budget: u64,
    /// mu.
    pub mu: u64,
    /// Rows before the first elimination test.
    pub first_test: usize,
    /// Rows between tests.
    pub each_test: usize,
    /// Confidence of the tests.
    pub confidence: f64,
    /// New rows at the front of each elitist race.
    pub elitist_new_instances: usize,
    /// Consecutive tests without elimination that end a race (0 = no limit).
    pub elitist_limit: usize,
    /// Soft restart of the sampling model.
    pub soft_restart: bool,
    /// Largest number of configurations per race.
    pub max_configurations: u64,
}

impl Settings {
    /// irace's `max(mu, firstTest)`: the runs its budget formulas give a new configuration
    /// (the same, 5, with the defaults).
    fn mu_or_first_test(&self) -> u64 {
        self.mu.max(self.first_test as u64)
    }

    /// The defaults, for `budget` runs.
    pub fn new(budget: u64) -> Settings {
        Settings {
            budget,
            mu: 5,
            first_test: 5,
            each_test: 1,
            confidence: 0.95,
            elitist_new_instances: 1,
            elitist_limit: 2,
            soft_restart: true,
            max_configurations: 1024,
        }
    }
}

/// floor(2 + log2 d): irace's number of iterations, and its number of survivors.
pub fn iterations(d: usize) -> usize {
    (2.0 + (d.max(1) as f64).log2()).floor() as usize
}

/// The smallest budget irace accepts for a space of dimension `d`.
pub fn minimum_budget(d: usize, s: &Settings) -> u64 {
    let i = iterations(d) as u64;
    let survival = iterations(d) as u64;
    let (te, tn) = (s.each_test as u64, s.elitist_new_instances as u64);
    let mu = s.mu_or_first_test();
    if i > 5 {
        (survival + 1) * i * (mu + te + (i - 5) * tn + 5 * te.max(tn))
    } else {
        (survival + 1) * i * (mu + te + (i - 1) * te.max(tn))
    }
}

/// A candidate configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Configuration {
    /// Its id (0, 1, ... in creation order).
    pub id: usize,
    /// Its parameter values.
    pub values: Values,
    /// The elite it was sampled around (none for the first iteration's uniform ones).
    pub parent: Option<usize>,
}

/// One batch of runs to evaluate: (configuration, row, run seed).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Job {
    /// Configuration id.
    pub config: usize,
    /// Row of the race (instance index).
    pub row: usize,
    /// Seed of the simulation run for that row.
    pub run_seed: u64,
}

/// Evaluates batches of jobs: the cost (−score) of each, in order.
pub trait Evaluator {
    /// Costs of `jobs`; `configs` holds every configuration by id.
    fn costs(&mut self, jobs: &[Job], configs: &[Configuration], phase: Phase) -> Result<Vec<f64>>;
}

/// An elite at the end of an iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct Elite {
    /// Configuration id.
    pub id: usize,
    /// Its parameters as irace prints them (the AutoMoDe string).
    pub command_line: String,
    /// Mean cost over its runs.
    pub mean_cost: f64,
    /// Its number of runs.
    pub runs: usize,
}

/// What an iteration did, for logs and progress.
#[derive(Debug, Clone, PartialEq)]
pub struct IterationReport {
    /// Iteration (1-based).
    pub iteration: usize,
    /// Configurations raced.
    pub configurations: usize,
    /// Runs used so far.
    pub used: u64,
    /// Elites, best first.
    pub elites: Vec<Elite>,
}

#[derive(Debug, Clone, PartialEq)]
enum Entry {
    Categorical(Vec<f64>),
    Numeric { sd: f64, mean: Option<f64> },
}

/// The state of a run of iterated racing.
#[derive(Debug)]
pub struct Irace<'s> {
    space: &'s Space,
    settings: Settings,
    rng: Generator,
    rows_seed: u64,
    d: usize,
    min_survival: usize,
    nb_iterations: usize,
    /// Every configuration ever created, by id.
    pub configs: Vec<Configuration>,
    results: HashMap<(usize, usize), f64>,
    /// Per configuration id, its (row, cost) results in the order they came: what the rankings
    /// and the elites' means read, without walking every result.
    results_of: Vec<Vec<(usize, f64)>>,
    rows_total: usize,
    rows_seen: usize,
    models: HashMap<usize, Vec<Entry>>,
    initial_sd: Vec<f64>,
    elites: Vec<usize>,
    used: u64,
}

impl<'s> Irace<'s> {
    /// A run over `space` with `settings`, every random choice from `seed`.
    pub fn new(space: &'s Space, settings: Settings, seed: u64) -> Irace<'s> {
        let d = space.dimension();
        let initial_sd = space
            .params
            .iter()
            .map(|p| match p.kind {
                _ if p.dependent => 0.5,
                Kind::Integer { lo, hi } => (hi - lo) as f64 / 2.0,
                Kind::Real { lo, hi } => (hi - lo) / 2.0,
                Kind::Categorical(_) => 0.0,
            })
            .collect();
        Irace {
            space,
            settings,
            rng: generator(derive_seed(seed, 1)),
            rows_seed: derive_seed(seed, 2),
            d,
            min_survival: iterations(d),
            nb_iterations: iterations(d),
            configs: Vec::new(),
            results: HashMap::new(),
            results_of: Vec::new(),
            rows_total: 0,
            rows_seen: 0,
            models: HashMap::new(),
            initial_sd,
            elites: Vec::new(),
            used: 0,
        }
    }

    /// The run seed of row `row`.
    pub fn row_seed(&self, row: usize) -> u64 {
        derive_seed(self.rows_seed, row as u64)
    }

    /// Runs used so far.
    pub fn used(&self) -> u64 {
        self.used
    }

    /// The number of iterations planned (it grows if budget is left).
    pub fn planned_iterations(&self) -> usize {
        self.nb_iterations
    }

    /// irace's `computeNbConfigurations` for iteration `j` and its budget `b_j`: with elites,
    /// their old rows count as budget saved.
    fn n_configurations(&self, b_j: u64, j: usize) -> u64 {
        let (mu, new) = (self.settings.mu_or_first_test(), self.settings.elitist_new_instances);
        let te = self.settings.each_test as u64;
        let per_config = mu + te * j.min(5) as u64;
        let n = if j == 1 || self.elites.is_empty() {
            b_j / per_config
        } else {
            let n_old = self.rows_seen as u64;
            let n_elite = self.elites.len() as u64;
            let denominator = per_config.max(round_up(n_old + new as u64, te));
            (b_j + n_elite * n_old) / denominator
        };
        n.min(self.settings.max_configurations)
    }

    /// Runs iterated racing to the end of the budget; `report` is called after every
    /// iteration. Returns the final elites, best first.
    pub fn run(
        &mut self,
        evaluator: &mut impl Evaluator,
        mut report: impl FnMut(&IterationReport),
    ) -> Result<Vec<Elite>> {
        let mut remaining = self.settings.budget;
        let mut j = 1;
        loop {
            if remaining == 0 {
                break;
            }
            if j > self.nb_iterations {
                self.nb_iterations = j;
            }
            let b_j = remaining / (self.nb_iterations - j + 1) as u64;
            let mu = self.settings.mu_or_first_test();
            let new_instances = self.settings.elitist_new_instances;
            let n_j = self.n_configurations(b_j, j);
            // irace 3.5's three reasons to stop before the budget is spent (docs/semantics.md,
            // D12): no more configurations than survive a race, none new beside the elites (after
            // the first race, irace's `firstRace`), or not enough budget to run them all up to the
            // first test.
            let n_elite = self.elites.len() as u64;
            if n_j <= self.min_survival as u64 || (j > 1 && n_j <= n_elite) {
                break;
            }
            let needed = (n_j - n_elite) * mu + n_elite * (new_instances as u64).min(mu);
            if needed > b_j {
                break;
            }
            let race_set = self.sample(j, (n_j - n_elite) as usize);
            let order = self.race_order(j, remaining);
            let before = self.used;
            let best = self.elite_report().first().map(|e| (e.mean_cost, e.runs));
            // `of` is the plan made at the start; iterations past it use budget left over.
            let phase = Phase {
                name: "iteration",
                index: j,
                of: iterations(self.d),
                best_cost: best.map(|b| b.0),
                best_runs: best.map_or(0, |b| b.1),
            };
            let survivors = self.race(&race_set, &order, b_j, evaluator, phase)?;
            remaining = remaining.saturating_sub(self.used - before);
            self.select_elites(&survivors);
            let elites = self.elite_report();
            report(&IterationReport { iteration: j, configurations: race_set.len(), used: self.used, elites });
            j += 1;
        }
        Ok(self.elite_report())
    }

    fn elite_report(&self) -> Vec<Elite> {
        self.elites
            .iter()
            .map(|&id| {
                let mut costs = self.results_of(id).to_vec();
                // Summed in the order of the instances, as irace's means are (not in the order
                // the results came, which depends on the races).
                costs.sort_unstable_by_key(|&(row, _)| row);
                Elite {
                    id,
                    command_line: self.space.command_line(&self.configs[id].values),
                    mean_cost: costs.iter().map(|&(_, v)| v).sum::<f64>() / costs.len().max(1) as f64,
                    runs: costs.len(),
                }
            })
            .collect()
    }

    /// The configurations of iteration `j`'s race: elites first, then `new` new ones.
    fn sample(&mut self, j: usize, new: usize) -> Vec<usize> {
        if j == 1 {
            let mut set = Vec::with_capacity(new);
            for _ in 0..new {
                let values = self.space.sample_uniform(&mut self.rng);
                set.push(self.push_config(values, None));
            }
            return set;
        }
        self.update_models(j, new);
        let parents = self.draw_parents(new);
        let mut fresh: Vec<usize> = parents.iter().map(|&p| self.sample_from(p)).collect();
        if self.settings.soft_restart && self.soft_restart(&fresh, new) {
            // Every new configuration is drawn again once from the restarted models, its
            // parent too (docs/semantics.md, D16), under the same id.
            let parents = self.draw_parents(new);
            for (&slot, &parent) in fresh.iter().zip(&parents) {
                let values = self.sample_values(parent);
                self.configs[slot] = Configuration { id: slot, values, parent: Some(parent) };
            }
        }
        let mut set = self.elites.clone();
        set.append(&mut fresh);
        set
    }

    fn push_config(&mut self, values: Values, parent: Option<usize>) -> usize {
        let id = self.configs.len();
        self.configs.push(Configuration { id, values, parent });
        id
    }

    /// Parents by rank weight: the elite at position r of N_e has weight (N_e − r + 1) /
    /// (N_e(N_e + 1)/2).
    fn draw_parents(&mut self, count: usize) -> Vec<usize> {
        let ne = self.elites.len();
        let total = (ne * (ne + 1) / 2) as f64;
        (0..count)
            .map(|_| {
                let mut u = self.rng.uniform() * total;
                for (r, &id) in self.elites.iter().enumerate() {
                    let w = (ne - r) as f64;
                    if u < w {
                        return id;
                    }
                    u -= w;
                }
                *self.elites.last().expect("elites exist after the first race")
            })
            .collect()
    }

    fn sample_from(&mut self, parent: usize) -> usize {
        let values = self.sample_values(parent);
        self.push_config(values, Some(parent))
    }

    fn sample_values(&mut self, parent: usize) -> Values {
        let space = self.space;
        let model = self.models[&parent].clone();
        let mut values: Values = vec![None; space.params.len()];
        for k in 0..space.params.len() {
            if !space.active(k, &values) {
                continue;
            }
            let p = &space.params[k];
            values[k] = Some(match (&p.kind, &model[k]) {
                (Kind::Categorical(levels), _) if levels.len() == 1 => levels[0],
                (Kind::Categorical(levels), Entry::Categorical(probs)) => {
                    let mut u = self.rng.uniform();
                    let mut pick = levels.len() - 1;
                    for (i, &q) in probs.iter().enumerate() {
                        if u < q {
                            pick = i;
                            break;
                        }
                        u -= q;
                    }
                    levels[pick]
                }
                (Kind::Real { lo, hi }, Entry::Numeric { sd, mean: Some(m) }) if (*lo..=*hi).contains(m) => {
                    space.round(tnorm::sample(&mut self.rng, *m, *sd, *lo, *hi)).clamp(*lo, *hi)
                }
                (Kind::Integer { .. }, Entry::Numeric { sd, mean: Some(m) })
                    if space.bounds(k, &values).is_some_and(|(lo, hi)| (lo..=hi).contains(m)) =>
                {
                    let (lo, hi) = space.bounds(k, &values).expect("numeric");
                    let sd = if p.dependent { sd * (hi - lo) } else { *sd };
                    (tnorm::sample(&mut self.rng, m + 0.5, sd, lo, hi + 1.0).floor()).clamp(lo, hi)
                }
                // The lineage never had this parameter active, or its value lies outside this
                // configuration's domain (a transition to a state it lacks: docs/semantics.md,
                // D14): uniform, as irace's `sampleModel` does.
                _ => {
                    self.uniform_one(k, &mut values);
                    values[k].expect("drawn")
                }
            });
        }
        values
    }

    /// Draws parameter `k` uniformly into `values`.
    fn uniform_one(&mut self, k: usize, values: &mut Values) {
        let space = self.space;
        values[k] = Some(match &space.params[k].kind {
            Kind::Categorical(levels) => levels[self.rng.below(levels.len() as u32) as usize],
            Kind::Integer { .. } => {
                let (lo, hi) = space.bounds(k, values).expect("numeric");
                (lo + (self.rng.uniform() * (hi - lo + 1.0)).floor()).min(hi)
            }
            Kind::Real { lo, hi } => space.round(self.rng.uniform_in(*lo, *hi)).clamp(*lo, *hi),
        });
    }

    fn initial_entry(&self, id: usize) -> Vec<Entry> {
        self.space
            .params
            .iter()
            .enumerate()
            .map(|(k, p)| match &p.kind {
                Kind::Categorical(levels) => Entry::Categorical(vec![1.0 / levels.len() as f64; levels.len()]),
                _ => Entry::Numeric { sd: self.initial_sd[k], mean: self.configs[id].values[k] },
            })
            .collect()
    }

    /// Start of iteration j ≥ 2: models of new elites from their parents (or fresh after the
    /// first race), then every elite's model moves toward it.
    fn update_models(&mut self, j: usize, new: usize) {
        for &id in &self.elites.clone() {
            if !self.models.contains_key(&id) {
                // First-race elites get fresh models; later ones their parent's. Either way the
                // update below follows at once, as in irace.
                let entry = match self.configs[id].parent.and_then(|p| self.models.get(&p)) {
                    Some(parent) => parent.clone(),
                    None => self.initial_entry(id),
                };
                self.models.insert(id, entry);
            }
        }
        let d = self.d as f64;
        let shrink = (1.0 / new.max(1) as f64).powf(1.0 / d);
        let weight = (j - 1) as f64 / self.nb_iterations as f64;
        let cap = 0.2f64.powf(1.0 / d);
        for &id in &self.elites.clone() {
            let values = self.configs[id].values.clone();
            let model = self.models.get_mut(&id).expect("just inserted");
            for (k, entry) in model.iter_mut().enumerate() {
                match (entry, values[k]) {
                    // An inactive categorical keeps its probabilities.
                    (Entry::Categorical(_), None) => {}
                    (Entry::Categorical(probs), Some(v)) => {
                        let Kind::Categorical(levels) = &self.space.params[k].kind else { continue };
                        let chosen = levels.iter().position(|&l| l == v).expect("a level");
                        for q in probs.iter_mut() {
                            *q *= 1.0 - weight;
                        }
                        probs[chosen] += weight;
                        normalise(probs);
                        for q in probs.iter_mut() {
                            *q = q.min(cap);
                        }
                        normalise(probs);
                    }
                    // Every numeric sd shrinks, active or not (docs/semantics.md, D13); an
                    // inactive one keeps the mean it had.
                    (Entry::Numeric { sd, mean }, v) => {
                        *sd *= shrink;
                        *mean = v.or(*mean);
                    }
                }
            }
        }
    }

    /// irace's soft restart: if two configurations of the race set are nearly identical, widen
    /// the models involved. Returns whether it happened.
    fn soft_restart(&mut self, fresh: &[usize], new: usize) -> bool {
        let set: Vec<usize> = self.elites.iter().chain(fresh).copied().collect();
        let threshold = 10f64.powi(-self.space.digits);
        let mut involved: HashSet<usize> = HashSet::new();
        for a in 0..set.len() {
            for b in (a + 1)..set.len() {
                if self.similar(set[a], set[b], threshold) {
                    involved.insert(set[a]);
                    involved.insert(set[b]);
                }
            }
        }
        if involved.is_empty() {
            return false;
        }
        let d = self.d as f64;
        let n = new.max(1) as f64;
        let owners: HashSet<usize> = involved
            .iter()
            .map(|&c| if self.elites.contains(&c) { c } else { self.configs[c].parent.expect("sampled") })
            .collect();
        for owner in owners {
            let Some(model) = self.models.get_mut(&owner) else { continue };
            for (k, entry) in model.iter_mut().enumerate() {
                match entry {
                    Entry::Categorical(probs) => {
                        let max = probs.iter().copied().fold(0.0, f64::max);
                        for q in probs.iter_mut() {
                            *q = 0.9 * *q + 0.1 * max;
                        }
                        normalise(probs);
                    }
                    Entry::Numeric { sd, .. } => {
                        *sd = (*sd * n.powf(2.0 / d)).min(self.initial_sd[k] * (1.0 / n).powf(1.0 / d));
                    }
                }
            }
        }
        true
    }

    fn similar(&self, a: usize, b: usize, threshold: f64) -> bool {
        let (va, vb) = (&self.configs[a].values, &self.configs[b].values);
        self.space.params.iter().enumerate().all(|(k, p)| match (&p.kind, va[k], vb[k]) {
            (Kind::Categorical(l), _, _) if l.len() == 1 => true,
            (Kind::Categorical(_), x, y) => x == y,
            (_, None, None) => true,
            (Kind::Integer { lo, hi }, Some(x), Some(y)) => (x - y).abs() / (*hi - *lo).max(1) as f64 <= threshold,
            (Kind::Real { lo, hi }, Some(x), Some(y)) => (x - y).abs() / (hi - lo) <= threshold,
            _ => false,
        })
    }

    /// Records configuration `config`'s cost on row `row`.
    fn record(&mut self, config: usize, row: usize, cost: f64) {
        let before = self.results.insert((config, row), cost);
        debug_assert!(before.is_none(), "configuration {config} run twice on row {row}");
        if self.results_of.len() <= config {
            self.results_of.resize_with(config + 1, Vec::new);
        }
        self.results_of[config].push((row, cost));
    }

    /// Configuration `config`'s (row, cost) results.
    fn results_of(&self, config: usize) -> &[(usize, f64)] {
        self.results_of.get(config).map_or(&[], Vec::as_slice)
    }

    /// The rows of iteration j's race: new rows, then the rows seen before (shuffled), then the
    /// rest; more rows are generated when the unseen ones run short.
    fn race_order(&mut self, j: usize, remaining: u64) -> RaceOrder {
        let wanted = remaining.div_ceil(self.min_survival as u64) as usize;
        if self.rows_total == 0 {
            self.rows_total = (self.settings.budget.div_ceil(self.min_survival as u64) as usize).max(wanted);
        }
        if self.rows_total - self.rows_seen < wanted {
            self.rows_total = self.rows_seen + wanted;
        }
        if j == 1 {
            return RaceOrder { listed: Vec::new(), rest: 0..self.rows_total };
        }
        let new_end = (self.rows_seen + self.settings.elitist_new_instances).min(self.rows_total);
        let mut listed: Vec<usize> = (self.rows_seen..new_end).collect();
        let mut old: Vec<usize> = (0..self.rows_seen).collect();
        self.rng.shuffle(&mut old);
        listed.extend(old);
        RaceOrder { listed, rest: new_end..self.rows_total }
    }

    /// One elitist race; returns the survivors ranked best first.
    fn race(
        &mut self,
        set: &[usize],
        order: &RaceOrder,
        budget: u64,
        evaluator: &mut impl Evaluator,
        phase: Phase,
    ) -> Result<Vec<usize>> {
        let s = self.settings;
        let alpha = 1.0 - s.confidence;
        let mut alive = vec![true; set.len()];
        let mut protected: Vec<usize> = set
            .iter()
            .map(|&c| {
                // Every row with a result is in the order: it is all the rows planned.
                if self.elites.contains(&c) { self.results_of(c).len() } else { 0 }
            })
            .collect();
        let mut no_elimination = 0;
        let mut used = 0u64;
        let mut ran = vec![false; set.len()];
        for (t0, row) in order.rows().enumerate() {
            let t = t0 + 1;
            let to_run: Vec<usize> =
                (0..set.len()).filter(|&i| alive[i] && !self.results.contains_key(&(set[i], row))).collect();
            if to_run.is_empty() {
                for (i, p) in protected.iter_mut().enumerate() {
                    if alive[i] && *p > 0 {
                        *p -= 1;
                    }
                }
                continue;
            }
            let nb_alive = alive.iter().filter(|&&a| a).count();
            if nb_alive <= self.min_survival {
                break;
            }
            if t > s.first_test && (t - 1) % s.each_test == 0 && used + (to_run.len() * s.each_test) as u64 > budget {
                break;
            }
            if s.elitist_limit != 0 && no_elimination >= s.elitist_limit {
                break;
            }
            // The total budget is a hard limit (irace may overshoot it in its last race).
            if self.used + to_run.len() as u64 > s.budget {
                break;
            }
            let jobs: Vec<Job> =
                to_run.iter().map(|&i| Job { config: set[i], row, run_seed: self.row_seed(row) }).collect();
            let costs = evaluator.costs(&jobs, &self.configs, phase)?;
            for (job, cost) in jobs.iter().zip(costs) {
                self.record(job.config, row, cost);
            }
            used += jobs.len() as u64;
            self.used += jobs.len() as u64;
            self.rows_seen = self.rows_seen.max(row + 1);
            ran.iter_mut().for_each(|r| *r = false);
            to_run.iter().for_each(|&i| ran[i] = true);
            for (i, p) in protected.iter_mut().enumerate() {
                if alive[i] && !ran[i] && *p > 0 {
                    *p -= 1;
                }
            }
            if t >= s.first_test && t % s.each_test == 0 && nb_alive > 1 {
                let columns: Vec<usize> = (0..set.len()).filter(|&i| alive[i]).collect();
                let matrix: Vec<Vec<f64>> = order
                    .rows()
                    .take(t)
                    .map(|r| columns.iter().map(|&i| self.results[&(set[i], r)]).collect())
                    .collect();
                let keep: Vec<bool> = if columns.len() == 2 {
                    let a: Vec<f64> = matrix.iter().map(|row| row[0]).collect();
                    let b: Vec<f64> = matrix.iter().map(|row| row[1]).collect();
                    elimination::two_survivors(&a, &b, alpha).to_vec()
                } else {
                    elimination::friedman(&matrix).survivors(alpha)
                };
                for (c, &i) in columns.iter().enumerate() {
                    alive[i] = keep[c] || protected[i] > 0;
                }
                let after = alive.iter().filter(|&&a| a).count();
                if protected.iter().all(|&p| p == 0) && t > s.first_test {
                    no_elimination = if after == nb_alive { no_elimination + 1 } else { 0 };
                }
            }
        }
        Ok(self.rank(set, &alive, order))
    }

    /// irace's final ranking: more rows evaluated first; within equal counts, by rank sum over
    /// the rows all of them have; ties by id, as irace's `extractElites` orders them
    /// (docs/semantics.md, D15).
    fn rank(&self, set: &[usize], alive: &[bool], order: &RaceOrder) -> Vec<usize> {
        let survivors: Vec<usize> = set.iter().zip(alive).filter(|(_, a)| **a).map(|(&c, _)| c).collect();
        let count = |c: usize| self.results_of(c).len();
        let mut groups: Vec<(usize, Vec<usize>)> = Vec::new();
        for &c in &survivors {
            let n = count(c);
            match groups.iter_mut().find(|(m, _)| *m == n) {
                Some((_, g)) => g.push(c),
                None => groups.push((n, vec![c])),
            }
        }
        groups.sort_by_key(|g| std::cmp::Reverse(g.0));
        let mut ranked = Vec::new();
        for (_, group) in groups {
            let rows: Vec<usize> = order
                .rows_before(self.rows_seen)
                .filter(|&r| group.iter().all(|&c| self.results.contains_key(&(c, r))))
                .collect();
            if group.len() == 1 || rows.is_empty() {
                // No row they all have: every rank sum is 0, a tie.
                let mut group = group;
                group.sort_unstable();
                ranked.extend(group);
                continue;
            }
            let matrix: Vec<Vec<f64>> =
                rows.iter().map(|&r| group.iter().map(|&c| self.results[&(c, r)]).collect()).collect();
            let sums = elimination::friedman(&matrix).rank_sums;
            let mut order: Vec<usize> = (0..group.len()).collect();
            order.sort_by(|&a, &b| sums[a].total_cmp(&sums[b]).then(group[a].cmp(&group[b])));
            ranked.extend(order.into_iter().map(|i| group[i]));
        }
        ranked
    }

    /// The best `min_survival` of the `ranked` survivors, one of each set of equal
    /// configurations: the lowest id, wherever it ranks, as irace's `extractElites` keeps.
    fn select_elites(&mut self, ranked: &[usize]) {
        let values = |c: usize| &self.configs[c].values;
        let elites: Vec<usize> = ranked
            .iter()
            .copied()
            .filter(|&c| !ranked.iter().any(|&d| d < c && values(d) == values(c)))
            .take(self.min_survival)
            .collect();
        self.elites = elites;
    }
}

/// A race's rows in the order it takes them: some listed (the new rows, then the rows seen
/// before, shuffled), then the rest in increasing order, kept as a range. A race plans a row for
/// every `min_survival` runs of the budget (10⁸ rows for a Gianduja budget of 10⁹, which a list
/// would hold in 0.8 GB and every ranking would walk; found by the twenty-first probe: budgets of
/// 10⁸ and more sat for minutes in their bookkeeping, deaf to Ctrl-C).
#[derive(Debug, Clone)]
struct RaceOrder {
    listed: Vec<usize>,
    rest: std::ops::Range<usize>,
}

impl RaceOrder {
    /// Every row, in the race's order.
    fn rows(&self) -> impl Iterator<Item = usize> + '_ {
        self.listed.iter().copied().chain(self.rest.clone())
    }

    /// The rows in the race's order, leaving out those of the rest from `seen` on (rows that no
    /// configuration has run yet).
    fn rows_before(&self, seen: usize) -> impl Iterator<Item = usize> + '_ {
        let rest = self.rest.start..self.rest.end.min(seen.max(self.rest.start));
        self.listed.iter().copied().chain(rest)
    }
}

fn round_up(x: u64, m: u64) -> u64 {
    if x == 0 { 0 } else { x + m - 1 - ((x - 1) % m) }
}

fn normalise(p: &mut [f64]) {
    let total: f64 = p.iter().sum();
    if total > 0.0 {
        for q in p.iter_mut() {
            *q /= total;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_elite_s_mean_is_summed_in_the_order_of_its_instances() {
        // Found by a review: the costs were summed in a hash map's order, which differs from
        // one map to the next, so the last bits of a design's mean score could too.
        let space = Space::of(fsm_format::Method::Chocolate).unwrap();
        let costs: Vec<f64> = (0..64).map(|k| f64::from(k) * 0.1 + 1.0 / 3.0 - 1e-7 * f64::from(k * k)).collect();
        let in_order = costs.iter().sum::<f64>() / costs.len() as f64;
        for reversed in [false, true] {
            let mut irace = Irace::new(&space, Settings::new(10_000), 1);
            let values = space.sample_uniform(&mut generator(3));
            let id = irace.push_config(values, None);
            irace.elites = vec![id];
            let mut rows: Vec<usize> = (0..costs.len()).collect();
            if reversed {
                rows.reverse();
            }
            for row in rows {
                irace.record(id, row, costs[row]);
            }
            let elite = &irace.elite_report()[0];
            assert_eq!(elite.mean_cost.to_bits(), in_order.to_bits(), "reversed: {reversed}");
            assert_eq!(elite.runs, costs.len());
        }
    }

    /// A uniform point of Gianduja's space whose values at the named parameters are `wanted`
    /// (`None`: inactive), found by drawing.
    fn point_where(space: &Space, wanted: &[(&str, Option<f64>)]) -> Values {
        let k = |n: &str| space.params.iter().position(|p| p.name == n).unwrap();
        let mut rng = generator(5);
        loop {
            let v = space.sample_uniform(&mut rng);
            if wanted.iter().all(|&(name, value)| v[k(name)] == value) {
                return v;
            }
        }
    }

    #[test]
    fn an_inactive_numeric_parameter_s_sd_shrinks_as_irace_3_5_s_does() {
        // docs/semantics.md, D13: irace's `updateModel` shrinks every numeric sd of an elite's
        // model, whether the elite has the parameter active or not.
        let space = Space::of(fsm_format::Method::Gianduja).unwrap();
        let rwm1 = space.params.iter().position(|p| p.name == "RWM1").unwrap();
        let mut irace = Irace::new(&space, Settings::new(10_000), 1);
        let id = irace.push_config(point_where(&space, &[("NumStates", Some(1.0))]), None);
        irace.elites = vec![id];
        irace.update_models(2, 10);
        let shrink = (1.0f64 / 10.0).powf(1.0 / space.dimension() as f64);
        let Entry::Numeric { sd, mean } = irace.models[&id][rwm1] else { panic!("numeric") };
        assert_eq!((sd, mean), (irace.initial_sd[rwm1] * shrink, None));
    }

    #[test]
    fn a_transition_target_outside_the_child_s_states_is_drawn_uniformly() {
        // docs/semantics.md, D14: a parent of 4 states whose transition goes to its last other
        // state (target 2), a child of 3 states (targets 0 and 1): irace's `sampleModel` draws
        // the child's target uniformly. A normal at 2.5 cut to [0, 2) gives 0 about once in two
        // hundred.
        let space = Space::of(fsm_format::Method::Gianduja).unwrap();
        let k = |n: &str| space.params.iter().position(|p| p.name == n).unwrap();
        let mut irace = Irace::new(&space, Settings::new(10_000), 1);
        let parent = point_where(&space, &[("NumStates", Some(4.0)), ("N0x0", Some(2.0))]);
        let id = irace.push_config(parent, None);
        let mut model = irace.initial_entry(id);
        model[k("NumStates")] = Entry::Numeric { sd: 1e-6, mean: Some(3.0) };
        irace.models.insert(id, model);
        let targets: Vec<f64> = (0..400).filter_map(|_| irace.sample_values(id)[k("N0x0")]).collect();
        assert!(targets.len() > 300, "the first transition is drawn in most children");
        let zeros = targets.iter().filter(|&&t| t == 0.0).count() as f64 / targets.len() as f64;
        assert!((0.4..0.6).contains(&zeros), "target 0 in {zeros} of the children");
    }

    #[test]
    fn ties_rank_by_id_and_equal_elites_keep_the_lowest_id() {
        // docs/semantics.md, D15: irace's `extractElites` orders by id before it orders by rank,
        // and keeps the first of equal configurations.
        let space = Space::of(fsm_format::Method::Chocolate).unwrap();
        let mut irace = Irace::new(&space, Settings::new(10_000), 1);
        let values = space.sample_uniform(&mut generator(3));
        let other = space.sample_uniform(&mut generator(4));
        let ids: Vec<usize> =
            [&values, &other, &values].into_iter().map(|v| irace.push_config(v.clone(), None)).collect();
        for row in 0..5 {
            for &id in &ids {
                irace.record(id, row, row as f64);
            }
        }
        irace.rows_seen = 5;
        let order = RaceOrder { listed: Vec::new(), rest: 0..5 };
        let raced = [ids[2], ids[1], ids[0]];
        let ranked = irace.rank(&raced, &[true; 3], &order);
        assert_eq!(ranked, ids, "tied on every row: by id, not in the race's order");
        irace.select_elites(&[ids[2], ids[1], ids[0]]);
        assert_eq!(irace.elites, [ids[1], ids[0]], "of two equal configurations the lower id stays");
    }

    #[test]
    fn a_race_order_holds_every_planned_row_once_and_leaves_out_the_rows_not_run() {
        let space = Space::of(fsm_format::Method::Chocolate).unwrap();
        let mut irace = Irace::new(&space, Settings::new(10_000), 1);
        let first = irace.race_order(1, 10_000);
        assert!(first.listed.is_empty(), "the first race's rows are a range, not a list");
        assert!(first.rows().eq(0..irace.rows_total));
        irace.rows_seen = 7;
        let later = irace.race_order(2, 5_000);
        let mut rows: Vec<usize> = later.rows().collect();
        rows.sort_unstable();
        assert!(rows.into_iter().eq(0..irace.rows_total), "a permutation of every planned row");
        // The new rows first, then the rows seen (shuffled); the rest only up to what was run.
        let new = irace.settings.elitist_new_instances.min(irace.rows_total - 7);
        assert!(later.rows().take(new).eq(7..7 + new));
        assert_eq!(later.rows_before(7).count(), 7 + new);
        assert_eq!(later.rows_before(7 + new + 3).count(), 7 + new + 3);
    }
}

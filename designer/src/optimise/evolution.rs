//! EvoCom's evolutionary algorithm: EvoStick (NEAT with every structural operator off) on the
//! weights of a fixed network (`optimizers-and-statistics.md` §B).
//!
//! Population 100, weights initialised uniformly in [−1, 1]; each generation every individual
//! runs on the same 10 fresh seeds and scores their mean; the best 20 pass unchanged, the other
//! 80 are mutants of parents drawn uniformly among those 20. After the last generation the best
//! 20 are re-evaluated on 10 fresh seeds each, and the best mean is the answer.

use anyhow::Result;
use hal::rng::{Draw, Generator, derive_seed, generator};

use crate::optimise::Phase;

/// Individuals per generation.
pub const POPULATION: usize = 100;
/// Runs per individual per generation.
pub const RUNS: usize = 10;
/// Individuals kept unchanged, and parents of the rest.
pub const ELITES: usize = 20;
/// Runs per elite in the final re-evaluation.
pub const POST_RUNS: usize = 10;

/// Runs spent on the final re-evaluation.
pub const POST_EVALUATION: u64 = (ELITES * POST_RUNS) as u64;

/// Generations a budget allows (after the final re-evaluation).
pub fn generations(budget: u64) -> u64 {
    budget.saturating_sub(POST_EVALUATION) / (POPULATION * RUNS) as u64
}

/// The smallest budget: one generation and the re-evaluation.
pub fn minimum_budget() -> u64 {
    (POPULATION * RUNS) as u64 + POST_EVALUATION
}

/// An individual: its id and weights.
#[derive(Debug, Clone, PartialEq)]
pub struct Individual {
    /// Id, unique over the run (clones keep their parent's).
    pub id: usize,
    /// Network weights in [−5, 5].
    pub weights: Vec<f64>,
}

/// One run to score: an individual on a seed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Run {
    /// Individual id.
    pub individual: usize,
    /// Index of the seed (unique over the whole evolution).
    pub seed_index: usize,
    /// The run seed.
    pub run_seed: u64,
}

/// Scores batches of runs (higher is better).
pub trait Scorer {
    /// The score of each run; `population` holds the individuals by position. `phase` gives
    /// the generation and the best mean score so far, negated (as a cost).
    fn scores(&mut self, runs: &[Run], population: &[Individual], phase: Phase) -> Result<Vec<f64>>;
}

/// A generation's summary.
#[derive(Debug, Clone, PartialEq)]
pub struct Generation {
    /// 1-based.
    pub generation: u64,
    /// Of how many.
    pub of: u64,
    /// Runs used so far.
    pub used: u64,
    /// The 20 best: (id, mean score).
    pub elites: Vec<(usize, f64)>,
}

/// EvoStick's weight mutation: per genome, "severe" with probability ½; per gene
/// δ = ±U(0, 1): severe genes get w += δ (70 %), w = δ (20 %) or nothing; mild genes in the
/// last fifth the same with 50 % / 20 %; other mild genes w += δ; then clip to [−5, 5].
///
/// `weights` is a network's, one row of inputs per output (`outputs` rows). The genes are
/// taken in the genome's order, input by input (each input's weight to every output, as
/// NEAT numbers them), so that the last fifth is the last inputs' weights to every output (the
/// message inputs and the bias), not the last output's row (docs/semantics.md, D8).
pub fn mutate<R: Draw + ?Sized>(weights: &mut [f64], outputs: usize, rng: &mut R) {
    let outputs = outputs.max(1);
    debug_assert_eq!(weights.len() % outputs, 0, "whole rows");
    let severe = rng.bernoulli(0.5);
    let endpart = 0.8 * weights.len() as f64;
    let inputs = weights.len() / outputs;
    for num in 0..weights.len() {
        let w = &mut weights[(num % outputs) * inputs + num / outputs];
        let sign = if rng.bernoulli(0.5) { 1.0 } else { -1.0 };
        let delta = sign * rng.uniform();
        if severe {
            let r = rng.uniform();
            if r > 0.3 {
                *w += delta;
            } else if r > 0.1 {
                *w = delta;
            }
        } else if num as f64 > endpart {
            let r = rng.uniform();
            if r > 0.5 {
                *w += delta;
            } else if r > 0.3 {
                *w = delta;
            }
        } else {
            *w += delta;
        }
        *w = w.clamp(-5.0, 5.0);
    }
}

/// A mean score as a ranking takes it: NaN below every number (`total_cmp` would put it above
/// +∞, making it the best; `>` would keep a NaN first candidate for ever). No simulation gives
/// NaN, and a checkpoint holding one is refused: this keeps a scorer's mistake from winning.
pub(crate) fn rank_key(score: f64) -> f64 {
    if score.is_nan() { f64::NEG_INFINITY } else { score }
}

/// Evolves networks of `genes` weights in `outputs` rows for `budget` runs; `report` after
/// each generation. Returns the answer and its re-evaluated mean score.
pub fn evolve(
    genes: usize,
    outputs: usize,
    budget: u64,
    seed: u64,
    scorer: &mut impl Scorer,
    mut report: impl FnMut(&Generation),
) -> Result<(Individual, f64)> {
    let mut rng: Generator = generator(derive_seed(seed, 1));
    let seeds = derive_seed(seed, 2);
    let g_max = generations(budget);
    let mut next_id = 0;
    let mut population: Vec<Individual> = (0..POPULATION)
        .map(|_| {
            next_id += 1;
            Individual { id: next_id - 1, weights: (0..genes).map(|_| rng.uniform_in(-1.0, 1.0)).collect() }
        })
        .collect();
    let mut used = 0;
    let mut seed_index = 0;
    let mut ranked: Vec<(usize, f64)> = Vec::new();
    for g in 0..g_max {
        let runs: Vec<Run> = population
            .iter()
            .flat_map(|ind| (0..RUNS).map(move |r| (ind.id, r)))
            .map(|(id, r)| Run {
                individual: id,
                seed_index: seed_index + r,
                run_seed: derive_seed(seeds, (seed_index + r) as u64),
            })
            .collect();
        seed_index += RUNS;
        let best_cost = ranked.first().map(|&(_, s)| -s);
        let phase = Phase { name: "generation", index: g as usize + 1, of: g_max as usize, best_cost, best_runs: RUNS };
        let scores = scorer.scores(&runs, &population, phase)?;
        used += runs.len() as u64;
        ranked = population
            .iter()
            .enumerate()
            .map(|(p, _)| (p, scores[p * RUNS..(p + 1) * RUNS].iter().sum::<f64>() / RUNS as f64))
            .collect();
        // Best first; ties keep population order; a score that is no number, last.
        ranked.sort_by(|a, b| rank_key(b.1).total_cmp(&rank_key(a.1)));
        report(&Generation {
            generation: g + 1,
            of: g_max,
            used,
            elites: ranked.iter().take(ELITES).map(|&(p, s)| (population[p].id, s)).collect(),
        });
        if g + 1 == g_max {
            break;
        }
        let elites: Vec<Individual> = ranked.iter().take(ELITES).map(|&(p, _)| population[p].clone()).collect();
        let mut next = elites.clone();
        while next.len() < POPULATION {
            let parent = &elites[rng.below(ELITES as u32) as usize];
            let mut weights = parent.weights.clone();
            mutate(&mut weights, outputs, &mut rng);
            next.push(Individual { id: next_id, weights });
            next_id += 1;
        }
        population = next;
    }
    // Re-evaluate the last generation's best on fresh seeds.
    let finalists: Vec<Individual> = ranked.iter().take(ELITES).map(|&(p, _)| population[p].clone()).collect();
    let runs: Vec<Run> = finalists
        .iter()
        .flat_map(|ind| (0..POST_RUNS).map(move |r| (ind.id, r)))
        .map(|(id, r)| Run {
            individual: id,
            seed_index: seed_index + r,
            run_seed: derive_seed(seeds, (seed_index + r) as u64),
        })
        .collect();
    let phase = Phase {
        name: "final re-evaluation",
        index: g_max as usize,
        of: g_max as usize,
        best_cost: ranked.first().map(|&(_, s)| -s),
        best_runs: RUNS,
    };
    let scores = scorer.scores(&runs, &finalists, phase)?;
    let means: Vec<f64> = (0..finalists.len())
        .map(|f| scores[f * POST_RUNS..(f + 1) * POST_RUNS].iter().sum::<f64>() / POST_RUNS as f64)
        .collect();
    let best = (0..finalists.len())
        .max_by(|&a, &b| rank_key(means[a]).total_cmp(&rank_key(means[b])).then(b.cmp(&a)))
        .expect("20 finalists");
    Ok((finalists[best].clone(), means[best]))
}

#[cfg(test)]
mod unit {
    use super::*;

    #[test]
    fn budgets_and_generations() {
        assert_eq!(minimum_budget(), 1200);
        assert_eq!(generations(200_000), 199);
        assert_eq!(generations(1200), 1);
        assert_eq!(generations(1199), 0);
    }

    #[test]
    fn mutation_stays_in_bounds_and_changes_most_genes() {
        let mut g = generator(1);
        let mut w = vec![4.9; 100];
        let mut changed = 0;
        for _ in 0..50 {
            let before = w.clone();
            mutate(&mut w, 4, &mut g);
            assert!(w.iter().all(|x| (-5.0..=5.0).contains(x)));
            changed += w.iter().zip(&before).filter(|(a, b)| a != b).count();
        }
        assert!(changed > 50 * 70, "{changed}");
    }

    #[test]
    fn the_mild_last_fifth_is_the_last_inputs_weights_to_every_output() {
        // EvoCom: 3 outputs of 30 inputs. The last fifth of the genes in NEAT's order (input by
        // input) are those of inputs 24 (its last two) to 29, to every output. A gene there is
        // left as it is in 10 % of severe and 30 % of mild mutations, 20 % in all; any other
        // in 5 % (severe only).
        let (outputs, inputs) = (3, 30);
        let mut g = generator(2);
        let mut unchanged = vec![0u32; outputs * inputs];
        let trials = 4000;
        for _ in 0..trials {
            let mut w = vec![0.0; outputs * inputs];
            mutate(&mut w, outputs, &mut g);
            w.iter().zip(&mut unchanged).filter(|(v, _)| **v == 0.0).for_each(|(_, n)| *n += 1);
        }
        let rate = |o: usize, k: usize| f64::from(unchanged[o * inputs + k]) / f64::from(trials);
        for (o, k, expected) in [(0, 29, 0.2), (2, 29, 0.2), (1, 24, 0.2), (0, 24, 0.05), (2, 20, 0.05), (2, 0, 0.05)] {
            assert!((rate(o, k) - expected).abs() < 0.025, "output {o}, input {k}: {} unchanged", rate(o, k));
        }
    }

    #[test]
    fn a_score_that_is_no_number_ranks_last() {
        let mut scores = [3.0, f64::NAN, 5.0];
        scores.sort_by(|a, b| rank_key(*b).total_cmp(&rank_key(*a)));
        assert_eq!(scores[..2], [5.0, 3.0]);
        assert!(scores[2].is_nan());
    }

    /// A synthetic scorer: −distance to a target weight vector, plus seed noise.
    struct Target(Vec<f64>);

    impl Scorer for Target {
        fn scores(&mut self, runs: &[Run], population: &[Individual], _: Phase) -> Result<Vec<f64>> {
            Ok(runs
                .iter()
                .map(|r| {
                    let ind = population.iter().find(|i| i.id == r.individual).unwrap();
                    let d: f64 = ind.weights.iter().zip(&self.0).map(|(a, b)| (a - b).powi(2)).sum();
                    -d.sqrt() + 0.1 * generator(r.run_seed).standard_normal()
                })
                .collect())
        }
    }

    #[test]
    fn evolution_approaches_a_target_and_is_deterministic() {
        let target: Vec<f64> = (0..20).map(|k| (k as f64 / 4.0) - 2.5).collect();
        let start: f64 = target.iter().map(|t| t * t).sum::<f64>().sqrt();
        let (best, score) = evolve(20, 2, 30_200, 7, &mut Target(target.clone()), |_| {}).unwrap();
        let d: f64 = best.weights.iter().zip(&target).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt();
        // EvoStick's mutation perturbs nearly every gene by up to ±1: progress is steady but coarse.
        assert!(d < start / 2.0, "distance {d} from {start}");
        assert!(score > -start / 2.0);
        let (again, _) = evolve(20, 2, 30_200, 7, &mut Target(target), |_| {}).unwrap();
        assert_eq!(again, best);
    }
}

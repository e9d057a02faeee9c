//! Iterated racing on a synthetic target with a known optimum (no simulation): it finds the
//! optimum within a small budget and beats uniform random search at equal budget.

use designer::optimise::Phase;
use designer::optimise::irace::{Configuration, Evaluator, Irace, Job, Settings, minimum_budget};
use designer::optimise::space::{Space, Values};
use fsm_format::{Behaviour, Condition, Controller, Method};
use hal::rng::{Draw, derive_seed, generator};

/// Distance of a controller from the target: two states, exploration (rwm 50) that goes to a
/// stop state on white floor with p = 0.9. 0 at the optimum.
fn distance(c: &Controller) -> f64 {
    let states = &c.pfsm().unwrap().states;
    let mut d = 5.0 * (states.len() as f64 - 2.0).abs();
    d += match states[0].behaviour {
        Behaviour::Exploration { rwm, .. } => (f64::from(rwm) - 50.0).abs() / 10.0,
        _ => 10.0,
    };
    d += match states.get(1).map(|s| &s.behaviour) {
        Some(Behaviour::Stop { .. }) => 0.0,
        _ => 10.0,
    };
    let white = states[0].transitions.iter().find_map(|t| match t.condition {
        Condition::WhiteFloor { p } if t.target == 1 => Some(p),
        _ => None,
    });
    d += white.map_or(10.0, |p| 10.0 * (p - 0.9).abs());
    d += 2.0 * (states[0].transitions.len() as f64 - 1.0).abs();
    d
}

/// The synthetic objective: distance plus noise that depends on the run seed (as a simulation's
/// score would).
struct Synthetic<'a> {
    space: &'a Space,
    runs: u64,
}

impl Synthetic<'_> {
    fn cost(&self, values: &Values, run_seed: u64) -> f64 {
        let mut g = generator(run_seed);
        distance(&self.space.controller(values).unwrap()) + g.standard_normal()
    }
}

impl Evaluator for Synthetic<'_> {
    fn costs(&mut self, jobs: &[Job], configs: &[Configuration], _: Phase) -> anyhow::Result<Vec<f64>> {
        self.runs += jobs.len() as u64;
        Ok(jobs
            .iter()
            .map(|j| self.cost(&configs[j.config].values, derive_seed(j.run_seed, j.config as u64)))
            .collect())
    }
}

#[test]
fn racing_finds_the_optimum_and_beats_random_search() {
    let space = Space::of(Method::Gianduja).unwrap();
    let budget = 6000;
    assert!(budget >= minimum_budget(space.dimension(), &Settings::new(budget)));
    let mut wins = 0;
    for seed in 0..3 {
        let mut objective = Synthetic { space: &space, runs: 0 };
        let mut irace = Irace::new(&space, Settings::new(budget), seed);
        let elites = irace.run(&mut objective, |_| {}).unwrap();
        assert!(objective.runs <= budget, "used {} of {budget}", objective.runs);
        let best = &irace.configs[elites[0].id].values;
        let raced = distance(&space.controller(best).unwrap());
        // Random search with the same budget: budget/10 uniform points, 10 runs each.
        let mut rng = generator(100 + seed);
        let mut best_random = (f64::INFINITY, f64::INFINITY);
        for k in 0..budget / 10 {
            let v = space.sample_uniform(&mut rng);
            let mean = (0..10).map(|r| objective.cost(&v, derive_seed(r, k))).sum::<f64>() / 10.0;
            if mean < best_random.0 {
                best_random = (mean, distance(&space.controller(&v).unwrap()));
            }
        }
        eprintln!("seed {seed}: raced distance {raced:.2}, random search {:.2}", best_random.1);
        assert!(raced < 3.0, "racing should get near the optimum, got {raced}");
        if raced < best_random.1 {
            wins += 1;
        }
    }
    assert_eq!(wins, 3);
}

#[test]
fn minimum_budgets_follow_irace() {
    // d = 137 for Gianduja: I = floor(2 + log2 137) = 9 iterations and survivors;
    // (9 + 1)·9·(5 + 1 + (9 − 5)·1 + 5·1) = 1350.
    let space = Space::of(Method::Gianduja).unwrap();
    assert_eq!(designer::optimise::irace::iterations(space.dimension()), 9);
    assert_eq!(minimum_budget(space.dimension(), &Settings::new(0)), 1350);
    // d = 3: I = floor(2 + 1.58) = 3 ≤ 5: (3 + 1)·3·(5 + 1 + 2·1) = 96.
    assert_eq!(minimum_budget(3, &Settings::new(0)), 96);
}

#[test]
fn same_seed_same_race_and_the_budget_is_respected() {
    let space = Space::of(Method::Chocolate).unwrap();
    let run = |seed| {
        let mut objective = Synthetic { space: &space, runs: 0 };
        let mut irace = Irace::new(&space, Settings::new(2000), seed);
        let elites = irace.run(&mut objective, |_| {}).unwrap();
        assert!(objective.runs <= 2000);
        (irace.configs[elites[0].id].values.clone(), objective.runs)
    };
    assert_eq!(run(4), run(4));
    assert_ne!(run(4).0, run(5).0);
}

/// What a seeded race on the synthetic target gives: per iteration (its number, configurations
/// raced, runs used so far), then the final elites (id, runs, mean cost's bits).
type RaceTrace = (Vec<(usize, usize, u64)>, Vec<(usize, usize, u64)>);

fn seeded_race(method: Method, budget: u64, seed: u64) -> RaceTrace {
    let space = Space::of(method).unwrap();
    let mut objective = Synthetic { space: &space, runs: 0 };
    let mut irace = Irace::new(&space, Settings::new(budget), seed);
    let mut iterations = Vec::new();
    let elites = irace.run(&mut objective, |r| iterations.push((r.iteration, r.configurations, r.used))).unwrap();
    (iterations, elites.iter().map(|e| (e.id, e.runs, e.mean_cost.to_bits())).collect())
}

#[test]
fn a_seeded_race_gives_the_same_elites_as_before_its_bookkeeping_changed() {
    // Since the twenty-first probe the race keeps its results per configuration and the rows no
    // race has reached as a range; the iterations and elites (their mean costs to the bit) are
    // those the build before (9e36e90) gave, as every later change must keep them.
    let mut differ = Vec::new();
    for (method, budget, seed, expected) in golden_races() {
        let got = seeded_race(method, budget, seed);
        if got != expected {
            differ.push(format!("{method}, budget {budget}, seed {seed}: {got:?}"));
        }
    }
    assert!(differ.is_empty(), "races that differ:\n{}", differ.join("\n"));
}

fn golden_races() -> Vec<(Method, u64, u64, RaceTrace)> {
    vec![
        (
            Method::Gianduja,
            6000,
            11,
            (
                vec![
                    (1, 111, 565),
                    (2, 98, 1047),
                    (3, 95, 1501),
                    (4, 86, 1923),
                    (5, 86, 2331),
                    (6, 91, 2770),
                    (7, 96, 3228),
                    (8, 114, 3787),
                    (9, 166, 4594),
                    (10, 95, 5061),
                    (11, 62, 5359),
                    (12, 43, 5562),
                    (13, 30, 5690),
                    (14, 22, 5778),
                    (15, 16, 5838),
                    (16, 13, 5883),
                    (17, 11, 5914),
                    (18, 43, 5988),
                ],
                vec![
                    (741, 22, 4608767854547524568),
                    (693, 22, 4609740283702969632),
                    (920, 19, 4614978658976837544),
                    (977, 19, 4615271620424766796),
                    (991, 18, 4601814516791661250),
                    (1025, 18, 4601978690369091833),
                    (1157, 2, 4609532585470160258),
                    (1153, 2, 4616323587972920308),
                    (1155, 2, 4619010087385197312),
                ],
            ),
        ),
        (
            Method::Chocolate,
            3000,
            12,
            (
                vec![
                    (1, 55, 275),
                    (2, 52, 511),
                    (3, 51, 738),
                    (4, 43, 945),
                    (5, 44, 1153),
                    (6, 51, 1384),
                    (7, 54, 1630),
                    (8, 64, 1931),
                    (9, 90, 2354),
                    (10, 54, 2596),
                    (11, 35, 2753),
                    (12, 17, 2830),
                    (13, 12, 2882),
                    (14, 10, 2918),
                    (15, 41, 2995),
                ],
                vec![
                    (423, 18, 4617313540299599513),
                    (505, 18, 4618543957979127260),
                    (530, 13, 4616826723860484010),
                    (546, 9, 4616344194197912535),
                    (557, 2, 4613657549955248082),
                    (576, 2, 4615557411151935280),
                    (572, 2, 4618753384484860057),
                    (561, 2, 4619571013723500708),
                    (566, 2, 4619811014572899930),
                ],
            ),
        ),
    ]
}

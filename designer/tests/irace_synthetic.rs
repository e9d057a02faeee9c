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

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
    let seeds = 0..8;
    let mut raced_distances = Vec::new();
    for seed in seeds.clone() {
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
        assert!(raced < best_random.1, "seed {seed}: racing {raced} should beat random search {}", best_random.1);
        raced_distances.push(raced);
    }
    // A race of this budget ends near the optimum, but not always (on 120 seeds: median 1.4,
    // mean 1.9, worst 9): its median is the measure. Random search's best is 3.7 to 14.9 here.
    raced_distances.sort_by(f64::total_cmp);
    let median = raced_distances[raced_distances.len() / 2];
    assert!(median < 3.0, "racing should get near the optimum, got {raced_distances:?}");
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
fn a_seeded_race_gives_the_same_iterations_and_elites_as_before() {
    // The iterations and elites (their mean costs to the bit) of the race since it follows
    // irace 3.5's rules (docs/semantics.md, D12-D16; the fourteenth session): a change that
    // means to keep every design must keep them. The race now ends where irace 3.5 stops
    // (iteration 17 of the first, with 84 runs of its budget left; before, a last race of 43
    // configurations with mu = 1 spent 74 of them), and the first's elites have 9 to 22 runs.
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
                    (3, 94, 1504),
                    (4, 91, 1933),
                    (5, 82, 2339),
                    (6, 89, 2766),
                    (7, 98, 3249),
                    (8, 114, 3796),
                    (9, 165, 4598),
                    (10, 95, 5065),
                    (11, 61, 5361),
                    (12, 41, 5554),
                    (13, 28, 5684),
                    (14, 20, 5772),
                    (15, 15, 5832),
                    (16, 12, 5879),
                    (17, 11, 5916),
                ],
                vec![
                    (475, 22, 4606959320038850417),
                    (788, 22, 4608272234634628755),
                    (989, 22, 4609471875692172781),
                    (977, 22, 4612684359038196250),
                    (1120, 14, 4611520381634383515),
                    (1133, 9, 4612217213759753580),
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
                    (3, 51, 734),
                    (4, 48, 941),
                    (5, 41, 1142),
                    (6, 48, 1376),
                    (7, 51, 1621),
                    (8, 62, 1920),
                    (9, 88, 2338),
                    (10, 54, 2578),
                    (11, 35, 2731),
                    (12, 25, 2824),
                    (13, 18, 2900),
                    (14, 14, 2935),
                    (15, 11, 2954),
                    (16, 10, 2969),
                    (17, 10, 2984),
                ],
                vec![
                    (174, 21, 13814943521708306831),
                    (300, 21, 4591903442569797204),
                    (325, 21, 4602760531380981369),
                    (418, 21, 4607733248511303392),
                    (450, 21, 4609959520381500084),
                    (208, 21, 4609667416370481891),
                    (276, 21, 4611875885464987606),
                    (266, 21, 4611941047904684330),
                    (514, 20, 4590786188167381389),
                ],
            ),
        ),
    ]
}

//! Scoring controllers. This folder holds: [`scenario`] (missions and models by name or file),
//! [`engine`] (batches of runs over threads, behind [`engine::Engine`]), `mpi` (feature `mpi`:
//! over MPI ranks), [`argos`] (ARGoS3 + AutoMoDe-Gianduja as an optional engine), [`parity`]
//! (the same controllers in both engines, compared), [`mod@bench`] (the simulator's timing, also
//! against an older binary) and [`serve`] (the lockstep server for robot processes). This file:
//!
//!
//! Evaluating a controller: runs of a mission in the simulator, each robot driven by the
//! runtime's executor, the code the real robots run.
//!
//! Seeds: run i of an evaluation with seed S uses `derive_seed(S, i)` as its run seed; within a
//! run, robot j's controller draws from `hal::rng::robot_seed(run_seed, j)` (=
//! `derive_seed(run_seed, 1000 + j)`, as on the real robots), and the world uses
//! streams 1 to 3 of the run seed (placement, noise, perturbations). A run is therefore a pure
//! function of (controller, mission, model, S, i), whatever thread or process runs it.

pub mod argos;
pub mod bench;
pub mod engine;
#[cfg(feature = "mpi")]
pub mod mpi;
pub mod parity;
pub mod scenario;
pub mod serve;

use anyhow::{Context, Result};
use fsm_format::Controller;
use hal::Sensing;
use hal::rng::{Generator, derive_seed, generator, robot_seed};
use runtime::Executor;
use sim_hal::{Mission, SimulationModel, World};

/// The seed of run `run` of an evaluation with seed `seed`.
pub fn run_seed(seed: u64, run: u64) -> u64 {
    derive_seed(seed, run)
}

/// The robots' executors and generators for one run.
pub fn swarm(controller: &Controller, robots: usize, run_seed: u64) -> Result<(Vec<Executor>, Vec<Generator>)> {
    let executors = (0..robots)
        .map(|i| Executor::new(controller, i as u8))
        .collect::<Result<Vec<_>, _>>()
        .context("the controller is not valid for its method")?;
    let generators = (0..robots).map(|i| generator(robot_seed(run_seed, i as u64))).collect();
    Ok((executors, generators))
}

/// Runs `controller` once on `mission` under `model` (already carrying the mission's
/// overrides) with run seed `run_seed`, and returns the score.
pub fn run_once(controller: &Controller, mission: &Mission, model: &SimulationModel, run_seed: u64) -> Result<f64> {
    run_observed(controller, mission, model, run_seed, |_, _| {})
}

/// As [`run_once`], calling `observe(world, executors)` after every step (for traces).
pub fn run_observed(
    controller: &Controller,
    mission: &Mission,
    model: &SimulationModel,
    run_seed: u64,
    mut observe: impl FnMut(&World<'_>, &[Executor]),
) -> Result<f64> {
    // A start area that can hold the robots on most seeds only: say which run failed.
    let mut world = World::new(mission, model, run_seed).with_context(|| format!("run seed {run_seed}"))?;
    let (mut executors, mut generators) = swarm(controller, mission.robots, run_seed)?;
    // Each step simulates only the sensors each robot's current state reads, and only the
    // packets of the messages its controller reads (the swarm is homogeneous: the packets one
    // robot ignores, all ignore); the others would read the same (the simulator's noise is
    // counter-based).
    world.set_heard_bytes(executors.first().and_then(Executor::heard_bytes));
    // A robot whose controller is frozen (a Stop it cannot leave) keeps its command and is left
    // out; once every robot is frozen and nothing moves, the world coasts to the end (only the
    // objective runs). Both are exact: see `Executor::is_frozen` and `World::coast`.
    let mut needs = Vec::with_capacity(mission.robots);
    let mut frozen = vec![false; mission.robots];
    while !world.is_done() {
        if frozen.iter().all(|&f| f) && world.coast() {
            observe(&world, &executors);
            continue;
        }
        needs.clear();
        needs.extend(executors.iter().zip(&frozen).map(|(e, &f)| if f { Sensing::NONE } else { e.needs() }));
        world.step_with(
            |i| needs[i],
            |i, robot| {
                if !frozen[i] {
                    let Ok(_) = runtime::tick(robot, &mut executors[i], &mut generators[i]);
                    frozen[i] = executors[i].is_frozen();
                }
            },
        );
        observe(&world, &executors);
    }
    Ok(world.score())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluate::bench::{MISSIONS, check_controllers};
    use crate::evaluate::scenario::Scenario;

    /// Every sensor simulated and every controller run at every step, no coasting.
    fn run_plainly(controller: &Controller, mission: &Mission, model: &SimulationModel, run_seed: u64) -> f64 {
        let mut world = World::new(mission, model, run_seed).unwrap();
        let (mut executors, mut generators) = swarm(controller, mission.robots, run_seed).unwrap();
        while !world.is_done() {
            world.step(|i, robot| {
                let Ok(_) = runtime::tick(robot, &mut executors[i], &mut generators[i]);
            });
        }
        world.score()
    }

    #[test]
    fn leaving_out_unread_sensors_and_frozen_robots_changes_no_score() {
        let mut frozen_steps = 0;
        let mut filtered = 0;
        for mission in MISSIONS {
            let scenario = Scenario::load(mission, "design").unwrap();
            for (label, controller) in check_controllers(mission).unwrap() {
                filtered += usize::from(Executor::new(&controller, 0).unwrap().heard_bytes().is_some());
                for run in 0..2 {
                    let seed = run_seed(7, run);
                    let fast = run_observed(&controller, &scenario.mission, &scenario.model, seed, |_, e| {
                        frozen_steps += usize::from(e.iter().all(Executor::is_frozen));
                    })
                    .unwrap();
                    let plain = run_plainly(&controller, &scenario.mission, &scenario.model, seed);
                    assert_eq!(fast, plain, "{mission}, {label}, run {run}");
                }
            }
        }
        // Some runs did coast, and some controllers heard only some packets: the test covers both.
        assert!(frozen_steps > 100, "{frozen_steps}");
        assert!(filtered >= 7, "{filtered} controllers ignore some packets");
        // Among them AGGREGATION's benchmark PFSM, which steers by a message's vector.
        let attracted = crate::evaluate::bench::representative("aggregation");
        assert!(Executor::new(&attracted, 0).unwrap().heard_bytes().is_some());
    }
}

//! Evaluating a controller: runs of a mission in the simulator, each robot driven by the
//! runtime's executor, the code the real robots run.
//!
//! Seeds: run i of an evaluation with seed S uses `derive_seed(S, i)` as its run seed; within a
//! run, robot j's controller draws from `derive_seed(run_seed, 1000 + j)`, and the world uses
//! streams 1 to 3 of the run seed (placement, noise, perturbations). A run is therefore a pure
//! function of (controller, mission, model, S, i), whatever thread or process runs it.

use anyhow::{Context, Result};
use fsm_format::Controller;
use hal::rng::{Generator, derive_seed, generator};
use runtime::Executor;
use sim_hal::{Mission, Model, World};

/// The seed of run `run` of an evaluation with seed `seed`.
pub fn run_seed(seed: u64, run: u64) -> u64 {
    derive_seed(seed, run)
}

/// The seed of robot `robot`'s controller generator in the run with seed `run_seed`.
pub fn robot_seed(run_seed: u64, robot: usize) -> u64 {
    derive_seed(run_seed, 1000 + robot as u64)
}

/// The robots' executors and generators for one run.
pub fn swarm(controller: &Controller, robots: usize, run_seed: u64) -> Result<(Vec<Executor>, Vec<Generator>)> {
    let executors = (0..robots)
        .map(|i| Executor::new(controller, i as u8))
        .collect::<Result<Vec<_>, _>>()
        .context("the controller is not valid for its method")?;
    let generators = (0..robots).map(|i| generator(robot_seed(run_seed, i))).collect();
    Ok((executors, generators))
}

/// Runs `controller` once on `mission` under `model` (already carrying the mission's
/// overrides) with run seed `run_seed`, and returns the score.
pub fn run_once(controller: &Controller, mission: &Mission, model: &Model, run_seed: u64) -> Result<f64> {
    run_observed(controller, mission, model, run_seed, |_, _| {})
}

/// As [`run_once`], calling `observe(world, executors)` after every step (for traces).
pub fn run_observed(
    controller: &Controller,
    mission: &Mission,
    model: &Model,
    run_seed: u64,
    mut observe: impl FnMut(&World<'_>, &[Executor]),
) -> Result<f64> {
    let mut world = World::new(mission, model, run_seed)?;
    // Sensors the controller never reads are not simulated; the others read the same.
    world.set_sensing(runtime::sensing(controller));
    let (mut executors, mut generators) = swarm(controller, mission.robots, run_seed)?;
    while !world.is_done() {
        world.step(|i, robot| {
            let Ok(_) = runtime::tick(robot, &mut executors[i], &mut generators[i]);
        });
        observe(&world, &executors);
    }
    Ok(world.score())
}

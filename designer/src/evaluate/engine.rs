//! Evaluation engines: where the simulations of a design run.
//!
//! An [`Engine`] turns a batch of [`Task`]s (a controller and a run seed) into scores, in task
//! order. Every task is a pure function of its inputs, so any engine, on any number of threads
//! or machines, returns the same scores; [`Threads`] runs them on this machine's cores.

use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::Result;
use fsm_format::Controller;

use crate::evaluate::run_once;
use crate::evaluate::scenario::Scenario;

/// One simulation run to score.
#[derive(Debug, Clone, Copy)]
pub struct Task<'a> {
    /// The controller every robot runs.
    pub controller: &'a Controller,
    /// The run seed (see [`crate::evaluate::run_seed`]).
    pub run_seed: u64,
}

/// Scores batches of runs.
pub trait Engine {
    /// The scenario the runs are in.
    fn scenario(&self) -> &Scenario;
    /// The score of every task, in task order.
    fn scores(&self, tasks: &[Task<'_>]) -> Result<Vec<f64>>;
    /// How many simulations it runs at once (threads, over all ranks).
    fn workers(&self) -> usize;
}

/// Runs tasks on this machine's threads.
#[derive(Debug, Clone)]
pub struct Threads {
    scenario: Scenario,
    threads: usize,
    /// Nanoseconds the workers spent in simulations, summed over threads.
    busy_ns: Arc<AtomicU64>,
}

impl Threads {
    /// An engine for `scenario` on `threads` threads (0 = one per core).
    pub fn new(scenario: Scenario, threads: usize) -> Threads {
        let threads = if threads == 0 { std::thread::available_parallelism().map_or(1, |n| n.get()) } else { threads };
        Threads { scenario, threads, busy_ns: Arc::new(AtomicU64::new(0)) }
    }

    /// Time the workers have spent simulating so far, summed over threads (core time, less
    /// what threads spent waiting for work).
    pub fn busy(&self) -> Duration {
        Duration::from_nanos(self.busy_ns.load(Ordering::Relaxed))
    }

    /// The number of worker threads.
    pub fn threads(&self) -> usize {
        self.threads
    }
}

impl Engine for Threads {
    fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    fn workers(&self) -> usize {
        self.threads
    }

    fn scores(&self, tasks: &[Task<'_>]) -> Result<Vec<f64>> {
        let run = |t: &Task<'_>| {
            let start = Instant::now();
            let score = run_once(t.controller, &self.scenario.mission, &self.scenario.model, t.run_seed);
            self.busy_ns.fetch_add(start.elapsed().as_nanos() as u64, Ordering::Relaxed);
            score
        };
        if self.threads <= 1 || tasks.len() <= 1 {
            return tasks.iter().map(run).collect();
        }
        let next = AtomicUsize::new(0);
        let results: Mutex<Vec<Option<Result<f64>>>> = Mutex::new((0..tasks.len()).map(|_| None).collect());
        std::thread::scope(|scope| {
            for _ in 0..self.threads.min(tasks.len()) {
                scope.spawn(|| {
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some(task) = tasks.get(i) else { break };
                        let score = run(task);
                        results.lock().expect("no worker panics while holding the lock")[i] = Some(score);
                    }
                });
            }
        });
        results.into_inner().expect("workers finished").into_iter().map(|r| r.expect("every task ran")).collect()
    }
}

//! Simulations over MPI ranks (feature `mpi`): `mpirun -n K gianduja design ... --mpi`.
//!
//! Every rank runs the same command line and loads the same scenario. Rank 0 runs the optimizer
//! with an [`MpiEngine`]: each batch of runs is cut into K contiguous shares, one per rank (its
//! own included), and every other rank [`serve`]s its share on its own threads. A run's score
//! depends only on its controller and seed, so the design is the one a single process finds.
//!
//! If a rank dies, `mpirun` stops the whole job and says which rank; the design's checkpoint
//! holds every score received so far, and `gianduja design --resume` (with or without MPI)
//! finishes it to the same controller.

use anyhow::{Context, Result, bail};
use fsm_format::Controller;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use serde::{Deserialize, Serialize};

use crate::evaluate::engine::{Engine, Task, Threads};
use crate::evaluate::scenario::Scenario;

/// What rank 0 and the others say to each other.
#[derive(Debug, Serialize, Deserialize)]
enum Message {
    /// Score these runs: controllers in binary form, tasks as (controller index, run seed).
    Work { controllers: Vec<Vec<u8>>, tasks: Vec<(u32, u64)> },
    /// The scores of the last work, in task order.
    Scores(Vec<f64>),
    /// The last work failed.
    Failed(String),
    /// No more work: return.
    Stop,
}

fn send(world: &SimpleCommunicator, rank: i32, message: &Message) -> Result<()> {
    let bytes = postcard::to_allocvec(message).context("encoding an MPI message")?;
    world.process_at_rank(rank).send(&bytes[..]);
    Ok(())
}

fn receive(world: &SimpleCommunicator, rank: i32) -> Result<Message> {
    let (bytes, _) = world.process_at_rank(rank).receive_vec::<u8>();
    postcard::from_bytes(&bytes).map_err(|e| {
        anyhow::anyhow!("a garbled MPI message from rank {rank}: {}", fsm_format::binary::postcard_problem(&e))
    })
}

/// Rank 0's engine: shares every batch with the other ranks.
pub struct MpiEngine<'w> {
    local: Threads,
    world: &'w SimpleCommunicator,
}

impl std::fmt::Debug for MpiEngine<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MpiEngine").field("local", &self.local).field("ranks", &self.ranks()).finish()
    }
}

impl<'w> MpiEngine<'w> {
    /// The engine of rank 0 of `world`, simulating its own share with `local`.
    pub fn new(local: Threads, world: &'w SimpleCommunicator) -> MpiEngine<'w> {
        MpiEngine { local, world }
    }

    /// The number of ranks.
    pub fn ranks(&self) -> usize {
        self.world.size() as usize
    }
}

impl Engine for MpiEngine<'_> {
    fn scenario(&self) -> &Scenario {
        self.local.scenario()
    }

    fn workers(&self) -> usize {
        // As if every rank ran as many threads as rank 0 (the same command line; with
        // `--threads 0` each takes its own node's cores): only the parts' size depends on it.
        self.ranks() * self.local.threads()
    }

    fn scores(&self, tasks: &[Task<'_>]) -> Result<Vec<f64>> {
        let ranks = self.ranks();
        if ranks == 1 || tasks.len() < 2 {
            return self.local.scores(tasks);
        }
        // Contiguous shares, as even as possible; rank 0 takes the first.
        let share = |r: usize| (tasks.len() * r / ranks)..(tasks.len() * (r + 1) / ranks);
        for r in 1..ranks {
            let mut controllers: Vec<&Controller> = Vec::new();
            let mut work = Vec::new();
            for t in &tasks[share(r)] {
                let index = match controllers.iter().position(|c| std::ptr::eq(*c, t.controller)) {
                    Some(i) => i,
                    None => {
                        controllers.push(t.controller);
                        controllers.len() - 1
                    }
                };
                work.push((index as u32, t.run_seed));
            }
            let controllers = controllers.iter().map(|c| fsm_format::binary::encode(c)).collect();
            send(self.world, r as i32, &Message::Work { controllers, tasks: work })?;
        }
        let mut scores = self.local.scores(&tasks[share(0)])?;
        for r in 1..ranks {
            match receive(self.world, r as i32)? {
                Message::Scores(s) if s.len() == share(r).len() => scores.extend(s),
                Message::Scores(s) => bail!("rank {r} returned {} scores for {} runs", s.len(), share(r).len()),
                Message::Failed(why) => bail!("rank {r} could not simulate its runs: {why}"),
                other => bail!("rank {r} answered {other:?} to work"),
            }
        }
        Ok(scores)
    }
}

impl Drop for MpiEngine<'_> {
    fn drop(&mut self) {
        stop_workers(self.world);
    }
}

/// Tells every rank but 0 to stop serving (best effort: a dead rank cannot be told).
pub fn stop_workers(world: &SimpleCommunicator) {
    for r in 1..world.size() {
        let _ = send(world, r, &Message::Stop);
    }
}

/// A rank other than 0: simulates what rank 0 sends, on `local`'s threads, until told to stop.
pub fn serve(local: &Threads, world: &SimpleCommunicator) -> Result<()> {
    loop {
        match receive(world, 0)? {
            Message::Stop => return Ok(()),
            Message::Work { controllers, tasks } => {
                let answer = (|| -> Result<Vec<f64>> {
                    let controllers: Vec<Controller> = controllers
                        .iter()
                        .map(|b| fsm_format::binary::decode(b).map_err(|e| anyhow::anyhow!("{e}")))
                        .collect::<Result<_>>()?;
                    let tasks: Vec<Task<'_>> = tasks
                        .iter()
                        .map(|&(c, seed)| Task { controller: &controllers[c as usize], run_seed: seed })
                        .collect();
                    local.scores(&tasks)
                })();
                let reply = match answer {
                    Ok(s) => Message::Scores(s),
                    Err(e) => Message::Failed(format!("{e:#}")),
                };
                send(world, 0, &reply)?;
            }
            other => bail!("rank 0 sent {other:?}"),
        }
    }
}

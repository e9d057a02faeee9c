//! MPI ranks, for `gianduja design --mpi` and `gianduja experiment --mpi` under `mpirun`.

use anyhow::Result;

use crate::evaluate::engine::Threads;
use crate::optimise::design::{Outcome, Progress, Request, RunOptions};

#[cfg(feature = "mpi")]
pub(super) struct Mpi {
    // Dropping the universe finalises MPI: it lives as long as the command.
    _universe: mpi::environment::Universe,
    world: mpi::topology::SimpleCommunicator,
}

#[cfg(not(feature = "mpi"))]
pub(super) enum Mpi {}

/// A rank other than 0.
pub(super) struct Worker<'a>(&'a Mpi);

/// Initialises MPI if asked to.
pub(super) fn start(wanted: bool) -> Result<Option<Mpi>> {
    if !wanted {
        return Ok(None);
    }
    #[cfg(feature = "mpi")]
    {
        let universe = mpi::initialize().ok_or_else(|| anyhow::anyhow!("MPI is already initialised"))?;
        let world = universe.world();
        Ok(Some(Mpi { _universe: universe, world }))
    }
    #[cfg(not(feature = "mpi"))]
    anyhow::bail!(
        "--mpi: this gianduja was built without MPI; build it with \
         `cargo build --release -p designer --features mpi` (needs libopenmpi-dev and libclang)"
    )
}

#[cfg(feature = "mpi")]
impl Mpi {
    pub(super) fn ranks(&self) -> usize {
        use mpi::traits::Communicator;
        self.world.size() as usize
    }

    pub(super) fn rank(&self) -> usize {
        use mpi::traits::Communicator;
        self.world.rank() as usize
    }

    /// Waits until every rank gets here.
    pub(super) fn barrier(&self) {
        use mpi::traits::CommunicatorCollectives;
        self.world.barrier();
    }

    pub(super) fn worker(&self) -> Option<Worker<'_>> {
        use mpi::traits::Communicator;
        (self.world.rank() != 0).then_some(Worker(self))
    }

    /// Tells the other ranks, waiting for work, that there will be none (a design refused
    /// before it began).
    pub(super) fn stop_workers(&self) {
        crate::evaluate::mpi::stop_workers(&self.world);
    }

    pub(super) fn design(
        &self,
        request: &Request,
        options: RunOptions<'_>,
        progress: &mut dyn Progress,
        local: Threads,
    ) -> Result<Outcome> {
        let engine = crate::evaluate::mpi::MpiEngine::new(local, &self.world);
        crate::optimise::design::design_on(request, options, progress, &engine)
    }
}

#[cfg(feature = "mpi")]
impl Worker<'_> {
    pub(super) fn serve(self, local: Threads) -> Result<()> {
        crate::evaluate::mpi::serve(&local, &self.0.world)
    }
}

#[cfg(not(feature = "mpi"))]
impl Mpi {
    pub(super) fn ranks(&self) -> usize {
        match *self {}
    }

    pub(super) fn rank(&self) -> usize {
        match *self {}
    }

    pub(super) fn barrier(&self) {
        match *self {}
    }

    pub(super) fn worker(&self) -> Option<Worker<'_>> {
        match *self {}
    }

    pub(super) fn stop_workers(&self) {
        match *self {}
    }

    pub(super) fn design(&self, _: &Request, _: RunOptions<'_>, _: &mut dyn Progress, _: Threads) -> Result<Outcome> {
        match *self {}
    }
}

#[cfg(not(feature = "mpi"))]
impl Worker<'_> {
    pub(super) fn serve(self, _: Threads) -> Result<()> {
        match *self.0 {}
    }
}

//! Offline design of robot-swarm controllers, and the `gianduja` command line.
//!
//! The designer composes `sim-hal` (the simulated world) and `runtime` (the controller executor
//! that also runs on the robot) to evaluate candidates, searches the design spaces of the
//! methods, and runs experiments.
//!
//! # Layout: one folder per job
//! - [`optimise`]: designing a controller: the design spaces of the PFSM methods, iterated
//!   F-race, EvoCom's evolution, a design with checkpoints, scenarios for the real irace.
//! - [`evaluate`]: scoring controllers: runs in the simulator, missions and models by name,
//!   batches over threads and MPI ranks, ARGoS3 as an engine and the parity with it, the
//!   simulator's benchmarks, the lockstep server for robot processes.
//! - [`experiment`]: the paper's protocol: plans, their results and reports, the statistics,
//!   the plots, tracked real runs, the paper's own designs.
//! - [`view`]: looking at controllers and runs: diagrams, traces, replays.
//! - [`fleet`]: real robots: the robots file; flashing, starting and stopping a swarm over ssh.
//! - [`files`]: reading controller files of any form, bounded reads, atomic writes.
//! - [`lock`]: one process at a time on a design (of an experiment, or a single output).
//! - [`text`]: text for a terminal or a shell: made printable, quoted.
//! - [`process`]: programs this one runs (Graphviz, an older build), within a time limit.
//! - [`cli`]: the `gianduja` commands, one file per subcommand.

pub mod cli;
pub mod evaluate;
pub mod experiment;
pub mod files;
pub mod fleet;
pub mod lock;
pub mod optimise;
pub mod process;
pub mod text;
pub mod view;

//! Offline design of robot-swarm controllers, and the `gianduja` command line.
//!
//! The designer composes `sim-hal` (the simulated world) and `runtime` (the controller executor
//! that also runs on the robot) to evaluate candidates, searches the design spaces of the
//! methods, and runs experiments.
//!
//! # Layout
//! - [`scenario`]: missions and models by name or file.
//! - [`space`]: the design spaces of the PFSM methods (irace's grammars).
//! - [`irace`]: iterated F-race over a space; [`interop`]: scenarios for the real irace.
//! - [`evolution`]: EvoCom's evolutionary algorithm.
//! - [`evaluate`]: running a controller on a mission in the simulator; seeds.
//! - [`argos`]: ARGoS3 + AutoMoDe-Gianduja as an optional evaluation engine.
//! - [`engine`]: batches of runs over threads ([`engine::Local`]), behind [`engine::Engine`];
//!   `mpi` (feature `mpi`): over MPI ranks.
//! - [`stats`]: summaries of scores.
//! - [`design`]: a design from mission and method to controller, with checkpoints.
//! - [`experiment`]: plans of many designs and their evaluations (the paper's protocol).
//! - [`diagram`]: controllers as SVG diagrams and their messages in plain language.
//! - [`plots`]: boxplots and average-rank plots (SVG and PNG).
//! - [`report`]: an experiment's tables, figures and report.
//! - [`trace`]: JSON Lines traces of a run; [`replay`]: traces as an animated page or PNG frames.
//! - [`tracking`]: scoring tracked runs of real robots.
//! - [`mod@bench`]: simulator timing on the paper's missions, against an older binary too.
//! - [`parity`]: the same controllers in our simulator and in ARGoS3, compared.
//! - [`paper`]: the paper's own designs (a reference group, realistic benchmark controllers).
//! - [`serve`]: the lockstep server for robot processes (`sim-serve`).
//! - [`robots`], [`swarm`]: the robots file; flashing, starting, stopping a swarm over ssh.
//! - [`files`]: reading controller files of any form, writing files atomically.
//! - [`cli`]: the `gianduja` commands.

pub mod argos;
pub mod bench;
pub mod cli;
pub mod design;
pub mod diagram;
pub mod engine;
pub mod evaluate;
pub mod evolution;
pub mod experiment;
pub mod files;
pub mod interop;
pub mod irace;
#[cfg(feature = "mpi")]
pub mod mpi;
pub mod paper;
pub mod parity;
pub mod plots;
pub mod replay;
pub mod report;
pub mod robots;
pub mod scenario;
pub mod serve;
pub mod space;
pub mod stats;
pub mod swarm;
pub mod trace;
pub mod tracking;

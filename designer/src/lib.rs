//! Offline design of robot-swarm controllers, and the `gianduja` command line.
//!
//! The designer composes `sim-hal` (the simulated world) and `runtime` (the controller executor
//! that also runs on the robot) to evaluate candidates, searches the design spaces of the
//! methods, and runs experiments.
//!
//! # Layout
//! - [`evaluate`]: running a controller on a mission in the simulator.
//! - [`files`]: reading controller files of any form, writing files atomically.
//! - [`cli`]: the `gianduja` commands.

pub mod cli;
pub mod evaluate;
pub mod files;

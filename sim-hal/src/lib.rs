//! The simulated world: a fast 2-D model of e-puck swarms in the AutoMoDe arena, faithful to
//! ARGoS3 + argos3-epuck where the paper's controllers depend on it.
//!
//! A [`World`] is one run of a [`Mission`] under a simulation [`SimulationModel`]: the dodecagonal walled
//! arena, floor colours, lights, an optional beacon, and the robots. [`World::step`] advances one
//! control step (100 ms) in ARGoS's order (act → physics → range-and-bearing medium → sense +
//! control → objective) and hands each robot to the caller as a [`SimRobot`], a
//! [`hal::Robot`]: the caller runs the controller on it (the designer runs `runtime::tick`, the
//! code the robots run). This crate never executes a controller itself.
//!
//! # Layout
//! - [`model`]: simulation models (noise, range and loss, pseudo-reality perturbations).
//! - [`mission`]: missions and their objectives, from TOML; the six built-in ones.
//! - [`floor`]: the floor as a lookup table for the ground sensors.
//! - [`world`]: bodies, physics, sensors, the range-and-bearing medium, the step.
//! - [`objective`]: per-step accounting of the mission's score.
//! - `noise`: the counter-based noise every sensor and actuator draws from.
//! - `fastmath`: the short polynomials (atan2, sin and cos, ln) a step uses instead of libm.

mod fastmath;
pub mod floor;
pub mod mission;
pub mod model;
mod noise;
pub mod objective;
pub mod world;

pub use mission::Mission;
pub use model::SimulationModel;
pub use world::{BEACON_ID, SimRobot, World};

/// Why a mission, a model or a run could not be set up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A file that is not TOML or has unknown or missing fields.
    #[error("{origin}: {message}")]
    File {
        /// Which file.
        origin: String,
        /// The parser's message (with line and column).
        message: String,
    },
    /// A file whose values do not make sense.
    #[error("{origin}: {problem}")]
    Invalid {
        /// Which file.
        origin: String,
        /// What is wrong.
        problem: String,
    },
    /// Recorded positions that do not fit their mission ([`objective::score_positions`]).
    #[error("a tracked run of {mission}: {problem}")]
    Tracked {
        /// The mission.
        mission: String,
        /// What does not fit.
        problem: String,
    },
    /// No free start pose for a robot after many tries.
    #[error(
        "cannot place robot {robot} in the start area of mission {mission} after {tries} tries (is the start area too small for the robots, or mostly outside the arena?)"
    )]
    Placement {
        /// The mission.
        mission: String,
        /// The robot.
        robot: usize,
        /// Tries made.
        tries: u32,
    },
}

impl SimError {
    pub(crate) fn file(origin: &str, e: impl std::fmt::Display) -> SimError {
        SimError::File { origin: origin.to_string(), message: e.to_string().trim_end().to_string() }
    }
}

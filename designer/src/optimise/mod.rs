//! Designing a controller, from mission and method to a controller file: [`space`] (the design
//! spaces of the PFSM methods, irace's grammars), [`irace`] (iterated F-race over a space),
//! [`evolution`] (EvoCom's evolutionary algorithm), [`design`] (one design, its engine
//! and log; [`journal`], its checkpoint; `repeats`, the runs it need not simulate) and [`interop`] (scenarios
//! and configuration lines of the real irace).

pub mod design;
pub mod evolution;
pub mod interop;
pub mod irace;
pub mod journal;
pub(crate) mod repeats;
pub mod space;

/// Where an optimiser is, for progress displays.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Phase {
    /// "iteration" or "generation".
    pub name: &'static str,
    /// 1-based.
    pub index: usize,
    /// Planned (an iterated race may add iterations while budget is left).
    pub of: usize,
    /// Best mean cost known so far (lower is better).
    pub best_cost: Option<f64>,
    /// How many runs that mean is over (it moves as runs are added: an elite's mean over more
    /// instances can fall).
    pub best_runs: usize,
}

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

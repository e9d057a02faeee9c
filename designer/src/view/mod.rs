//! Looking at controllers and runs: [`diagram`] (PFSMs as SVG state diagrams, networks as heat
//! maps, what a controller's messages mean in plain language), [`trace`] (JSON Lines traces of
//! a run) and [`replay`] (a trace as an animated HTML page or PNG frames).

pub mod diagram;
pub mod replay;
pub mod trace;

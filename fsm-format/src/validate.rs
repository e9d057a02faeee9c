//! Checks a controller against its method: structure, allowed modules, parameter domains.

use std::fmt;

use crate::controller::{Body, Controller, Gate, MAX_WEIGHT, Network, ParamError, Pfsm, Transition, shown};
use crate::method::{Architecture, MAX_STATES, MAX_TRANSITIONS, Method};
use crate::modules::{Key, ParamSpec};

/// Where in a controller a problem is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Location {
    /// The controller as a whole.
    Controller,
    /// A state (its behaviour).
    State(usize),
    /// An outgoing transition of a state.
    Transition {
        /// The state it leaves.
        state: usize,
        /// Its index among that state's transitions.
        index: usize,
    },
    /// A network weight, by output row and input column.
    Weight {
        /// Output row.
        output: usize,
        /// Input column.
        input: usize,
    },
    /// The network as a whole.
    Network,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Location::Controller => f.write_str("controller"),
            Location::State(s) => write!(f, "state {s}"),
            Location::Transition { state, index } => write!(f, "state {state}, transition {index}"),
            Location::Weight { output, input } => write!(f, "network weight [output {output}, input {input}]"),
            Location::Network => f.write_str("network"),
        }
    }
}

/// A controller that its method does not allow, with where and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{at}: {problem}")]
pub struct Invalid {
    /// Where.
    pub at: Location,
    /// What is wrong and what is allowed.
    pub problem: String,
}

impl Invalid {
    pub(crate) fn new(at: Location, problem: impl Into<String>) -> Invalid {
        Invalid { at, problem: problem.into() }
    }

    pub(crate) fn param(at: Location, e: &ParamError) -> Invalid {
        Invalid::new(at, e.to_string())
    }
}

impl Controller {
    /// Checks the controller against its method. Every error names the state, transition or
    /// weight, and what is allowed there.
    pub fn validate(&self) -> Result<(), Invalid> {
        match (&self.body, self.method.architecture()) {
            (Body::Pfsm(p), Architecture::Pfsm) => validate_pfsm(self.method, p),
            (Body::Network(n), Architecture::Network) => validate_network(self.method, n),
            (Body::Pfsm(_), Architecture::Network) => Err(Invalid::new(
                Location::Controller,
                format!("{} designs neural networks, but this controller is a PFSM", self.method),
            )),
            (Body::Network(_), Architecture::Pfsm) => Err(Invalid::new(
                Location::Controller,
                format!("{} designs PFSMs, but this controller is a network", self.method),
            )),
        }
    }
}

fn codes<T: Copy>(items: &[T], code: impl Fn(T) -> u8) -> String {
    let codes: Vec<u8> = items.iter().map(|&i| code(i)).collect();
    match (codes.first(), codes.last()) {
        (Some(first), Some(last)) if usize::from(last - first) + 1 == codes.len() => format!("{first}-{last}"),
        _ => format!("{codes:?}"),
    }
}

/// Checks stored `values` against `specs`: a key with a spec must be in its domain, a key
/// without one must be 0 (the method does not use it).
fn check_values(method: Method, at: Location, specs: &[ParamSpec], values: &[(Key, f64)]) -> Result<(), Invalid> {
    for &(key, value) in values {
        match specs.iter().find(|s| s.key == key) {
            Some(spec) if !spec.domain.contains(value) => {
                return Err(Invalid::param(at, &ParamError::OutOfDomain { key, value, domain: spec.domain }));
            }
            Some(_) => {}
            None if value != 0.0 => {
                return Err(Invalid::new(
                    at,
                    format!(
                        "parameter `{}` is {}, but {method} does not use it here (must be 0)",
                        key.automode(),
                        shown(value)
                    ),
                ));
            }
            None => {}
        }
    }
    Ok(())
}

fn validate_pfsm(method: Method, pfsm: &Pfsm) -> Result<(), Invalid> {
    let n = pfsm.states.len();
    if !(1..=MAX_STATES).contains(&n) {
        return Err(Invalid::new(Location::Controller, format!("{n} states, expected 1 to {MAX_STATES}")));
    }
    for (i, state) in pfsm.states.iter().enumerate() {
        let at = Location::State(i);
        let kind = state.behaviour.kind();
        if !method.behaviours().contains(&kind) {
            return Err(Invalid::new(
                at,
                format!(
                    "behaviour {kind} is not available in {method} (allowed: {})",
                    codes(method.behaviours(), |b| b.code())
                ),
            ));
        }
        check_values(method, at, &method.behaviour_params(kind), &state.behaviour.values())?;
        if state.transitions.len() > MAX_TRANSITIONS {
            return Err(Invalid::new(
                at,
                format!("{} outgoing transitions, expected at most {MAX_TRANSITIONS}", state.transitions.len()),
            ));
        }
        for (j, t) in state.transitions.iter().enumerate() {
            validate_transition(method, n, Location::Transition { state: i, index: j }, i, t)?;
        }
    }
    Ok(())
}

fn validate_transition(
    method: Method,
    states: usize,
    at: Location,
    from: usize,
    t: &Transition,
) -> Result<(), Invalid> {
    let target = usize::from(t.target);
    if target == from || target >= states {
        return Err(Invalid::new(
            at,
            format!("goes to state {target}, expected another state of the {states} (0..{states}, not {from} itself)"),
        ));
    }
    let kind = t.condition.kind();
    if !method.conditions().contains(&kind) {
        return Err(Invalid::new(
            at,
            format!(
                "condition {kind} is not available in {method} (allowed: {})",
                codes(method.conditions(), |c| c.code())
            ),
        ));
    }
    let specs = method.condition_params(kind);
    if method.embedded_gate() {
        let (condition_specs, gate_specs): (Vec<ParamSpec>, Vec<ParamSpec>) =
            specs.into_iter().partition(|s| !matches!(s.key, Key::M | Key::T));
        check_values(method, at, &condition_specs, &t.condition.values())?;
        let gate = [(Key::M, f64::from(t.gate.message)), (Key::T, f64::from(t.gate.threshold))];
        check_values(method, at, &gate_specs, &gate)
    } else {
        check_values(method, at, &specs, &t.condition.values())?;
        if t.gate != Gate::NONE {
            return Err(Invalid::new(
                at,
                format!(
                    "has a message gate (ν = {}, τ = {}), but only the E methods have gates",
                    t.gate.message, t.gate.threshold
                ),
            ));
        }
        Ok(())
    }
}

fn validate_network(method: Method, network: &Network) -> Result<(), Invalid> {
    let (inputs, outputs) = (method.network_inputs(), method.network_outputs());
    if network.weights.len() != inputs * outputs {
        return Err(Invalid::new(
            Location::Network,
            format!(
                "{} weights, expected {outputs} outputs × {inputs} inputs = {} for {method}",
                network.weights.len(),
                inputs * outputs
            ),
        ));
    }
    for (k, &w) in network.weights.iter().enumerate() {
        if !(w.is_finite() && w.abs() <= MAX_WEIGHT) {
            return Err(Invalid::new(
                Location::Weight { output: k / inputs, input: k % inputs },
                format!("is {}, expected a number in [-{MAX_WEIGHT}, {MAX_WEIGHT}]", shown(w)),
            ));
        }
    }
    Ok(())
}

//! The controller types: a PFSM of modules or an EvoCom network, tagged with its method.
//!
//! Message ids in these types are the paper's h ∈ {1, .., 2^ℓ − 1}, 0 meaning no message;
//! payload bytes exist only on the air (see [`Method::message_byte`]).

use serde::{Deserialize, Serialize};

use crate::method::{Architecture, Method};
use crate::modules::{BehaviourKind, ConditionKind, Domain, Key, ParamSpec};

/// A controller: its method and its body.
#[derive(Debug, Clone, PartialEq)]
pub struct Controller {
    /// The method that defines how the body is interpreted.
    pub method: Method,
    /// The PFSM or the network.
    pub body: Body,
}

/// What a controller is made of.
///
/// Serialised with postcard in binary files: variants are append-only.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Body {
    /// A probabilistic finite-state machine.
    Pfsm(Pfsm),
    /// An EvoCom network.
    Network(Network),
}

/// A probabilistic finite-state machine. State 0 is the initial state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Pfsm {
    /// 1 to 4 states.
    pub states: Vec<State>,
}

/// A state: the behaviour it runs and its outgoing transitions, in evaluation-list order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct State {
    /// The behaviour module and its parameters.
    pub behaviour: Behaviour,
    /// 0 to 4 outgoing transitions (a state without any is absorbing).
    pub transitions: Vec<Transition>,
}

/// A behaviour module with its parameters. `broadcast` is the message id sent while the
/// behaviour runs (always 0 under Chocolate); `message` is the id behaviours 6/7 follow.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Behaviour {
    /// 0: random walk; after an obstacle in front, turn on the spot for max(k, 1) steps, k
    /// drawn uniformly from [0, `rwm`) (so at most max(`rwm` − 1, 1)).
    Exploration {
        /// The exclusive bound of the random number of turning steps, 1..=100.
        rwm: u8,
        /// Message broadcast.
        broadcast: u8,
    },
    /// 1: stand still.
    Stop {
        /// Message broadcast.
        broadcast: u8,
    },
    /// 2: go toward the light, avoiding obstacles.
    Phototaxis {
        /// Message broadcast.
        broadcast: u8,
    },
    /// 3: go away from the light, avoiding obstacles.
    AntiPhototaxis {
        /// Message broadcast.
        broadcast: u8,
    },
    /// 4: go toward neighbours, with strength `att` ∈ [1, 5] (used truncated to an integer).
    Attraction {
        /// Strength α.
        att: f64,
        /// Message broadcast.
        broadcast: u8,
    },
    /// 5: go away from neighbours, with strength `rep` ∈ [1, 5] (used truncated to an integer).
    Repulsion {
        /// Strength α.
        rep: f64,
        /// Message broadcast.
        broadcast: u8,
    },
    /// 6: go toward neighbours sending `message`; broadcasts nothing.
    AttractionToMessage {
        /// Strength α.
        att: f64,
        /// The message followed (always 1 for one-bit methods).
        message: u8,
    },
    /// 7: go away from neighbours sending `message`; broadcasts nothing.
    RepulsionFromMessage {
        /// Strength α.
        rep: f64,
        /// The message fled (always 1 for one-bit methods).
        message: u8,
    },
}

/// An outgoing transition: where it goes, when it fires, and (E methods) its message gate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Transition {
    /// Index of the destination state; never the state the transition leaves.
    pub target: u8,
    /// The condition module and its parameters.
    pub condition: Condition,
    /// The embedded message gate of the E methods; [`Gate::NONE`] elsewhere.
    pub gate: Gate,
}

/// A condition module with its parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Condition {
    /// 0: the floor is black; then fires with probability `p`.
    BlackFloor {
        /// Probability.
        p: f64,
    },
    /// 1: the floor is gray; then fires with probability `p`.
    GrayFloor {
        /// Probability.
        p: f64,
    },
    /// 2: the floor is white; then fires with probability `p`.
    WhiteFloor {
        /// Probability.
        p: f64,
    },
    /// 3: fires with probability 1 / (1 + e^(η(ξ − n))), n = neighbours heard this step.
    NeighborCount {
        /// ξ, 1..=10.
        xi: u8,
        /// η, [0, 20].
        eta: f64,
    },
    /// 4: fires with probability 1 − 1 / (1 + e^(η(ξ − n))).
    InvertedNeighborCount {
        /// ξ, 1..=10.
        xi: u8,
        /// η, [0, 20].
        eta: f64,
    },
    /// 5: fires with probability `p`.
    FixedProbability {
        /// Probability.
        p: f64,
    },
    /// 6: many neighbours send `message`. Gianduja: probability 1 / (1 + e^(η(ξ − b))).
    /// Gianduja2/3: fires iff b > η (`xi` unused, 0).
    MessageCount {
        /// ξ (Gianduja only, else 0).
        xi: u8,
        /// η.
        eta: f64,
        /// The message counted (always 1 for Gianduja).
        message: u8,
    },
    /// 7: few neighbours send `message`. Gianduja: 1 − 1 / (1 + e^(η(ξ − b))).
    /// Gianduja2/3: fires iff b < η.
    InvertedMessageCount {
        /// ξ (Gianduja only, else 0).
        xi: u8,
        /// η.
        eta: f64,
        /// The message counted.
        message: u8,
    },
}

/// The embedded message gate ν, τ of the E methods: with ν > 0 the condition may fire only
/// while more than τ buffered packets carry message ν.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Gate {
    /// ν, the message id (0 = ungated).
    pub message: u8,
    /// τ, 0..=20.
    pub threshold: u8,
}

impl Gate {
    /// No gate: the condition behaves as without E.
    pub const NONE: Gate = Gate { message: 0, threshold: 0 };
}

/// An EvoCom network: fully connected, no hidden layer, logistic outputs.
///
/// `weights` is row-major, one row per output (left wheel, right wheel, message bits 0..ℓ),
/// one column per input (see [`Method::network_inputs`]; the last input is the bias, 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Network {
    /// outputs × inputs weights in [−5, 5].
    pub weights: Vec<f64>,
    /// How its three ground inputs read the floor. Not in the binary body: the file's format
    /// version says it (see [`crate::binary`]).
    #[serde(skip)]
    pub floor: FloorInputs,
}

/// How a network's three ground inputs read the floor (docs/semantics.md, E2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FloorInputs {
    /// The reference model's filtered floor colour, 0, 0.5 or 1, in all three: what the code of
    /// the paper's results feeds, and what this build designs with.
    #[default]
    Filtered,
    /// Each sensor's own reading as 0 (≤ 0.1), 1 (≥ 0.95) or 0.5: what builds before a1e2b42
    /// fed, so that the networks they designed run as designed.
    EachSensor,
}

impl FloorInputs {
    /// Both ways.
    pub const ALL: [FloorInputs; 2] = [FloorInputs::Filtered, FloorInputs::EachSensor];

    /// Its name in the text form (`floor = "..."`).
    pub fn name(self) -> &'static str {
        match self {
            FloorInputs::Filtered => "filtered",
            FloorInputs::EachSensor => "each-sensor",
        }
    }

    /// The way named `name` ([`name`](Self::name)).
    pub fn from_name(name: &str) -> Option<FloorInputs> {
        FloorInputs::ALL.into_iter().find(|f| f.name() == name)
    }

    /// The other way.
    pub fn other(self) -> FloorInputs {
        match self {
            FloorInputs::Filtered => FloorInputs::EachSensor,
            FloorInputs::EachSensor => FloorInputs::Filtered,
        }
    }
}

/// A number as an error shows it: as written at everyday sizes, in scientific notation beyond
/// (a weight of `1e308` given by mistake does not print as three hundred digits). The same rule
/// as `hal::limits::Shown`, which the other crates use; this crate does not depend on hal.
pub(crate) fn shown(x: f64) -> String {
    if !x.is_finite() || x == 0.0 || (1e-4..1e9).contains(&x.abs()) { x.to_string() } else { format!("{x:e}") }
}

/// Bound of every network weight.
pub const MAX_WEIGHT: f64 = 5.0;

/// What is wrong with a module parameter, before the caller says where.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// A parameter the module needs is absent.
    #[error("missing parameter `{}`", .0.automode())]
    Missing(Key),
    /// A value outside its domain.
    #[error("parameter `{}` is {}, expected {domain}", key.automode(), shown(*value))]
    OutOfDomain {
        /// Which parameter.
        key: Key,
        /// Its value.
        value: f64,
        /// What it should be.
        domain: Domain,
    },
}

/// Reads the parameters of one module from a lookup, applying the method's specs: a key the
/// method does not use reads as 0, an implicit key as its only value, and every other value
/// must be present and within its domain.
struct ParamReader<F> {
    specs: Vec<ParamSpec>,
    lookup: F,
}

impl<F: FnMut(Key) -> Option<f64>> ParamReader<F> {
    fn get(&mut self, key: Key) -> Result<f64, ParamError> {
        let Some(spec) = self.specs.iter().find(|s| s.key == key) else { return Ok(0.0) };
        if spec.implicit {
            return Ok(match spec.domain {
                Domain::Message { max, .. } => f64::from(max),
                Domain::Integer { min, .. } => min as f64,
                Domain::Real { min, .. } => min,
            });
        }
        // −0 is taken as 0: the two are one parameter, and the text form, the AutoMoDe string and
        // the designer's values (all read through here) must encode it alike (found by the
        // twenty-first probe: a text file's `p = -0.0` gave another checksum than the AutoMoDe
        // string written from it, which reads `-0` back as 0). A binary file written with −0 by
        // an older build keeps it, and its checksum.
        let value = (self.lookup)(key).ok_or(ParamError::Missing(key))? + 0.0;
        if spec.domain.contains(value) {
            Ok(value)
        } else {
            Err(ParamError::OutOfDomain { key, value, domain: spec.domain })
        }
    }

    fn small(&mut self, key: Key) -> Result<u8, ParamError> {
        // Domains of integer keys all fit in a u8, and get() checked the domain.
        Ok(self.get(key)? as u8)
    }
}

impl Behaviour {
    /// Which module this is.
    pub fn kind(&self) -> BehaviourKind {
        match self {
            Behaviour::Exploration { .. } => BehaviourKind::Exploration,
            Behaviour::Stop { .. } => BehaviourKind::Stop,
            Behaviour::Phototaxis { .. } => BehaviourKind::Phototaxis,
            Behaviour::AntiPhototaxis { .. } => BehaviourKind::AntiPhototaxis,
            Behaviour::Attraction { .. } => BehaviourKind::Attraction,
            Behaviour::Repulsion { .. } => BehaviourKind::Repulsion,
            Behaviour::AttractionToMessage { .. } => BehaviourKind::AttractionToMessage,
            Behaviour::RepulsionFromMessage { .. } => BehaviourKind::RepulsionFromMessage,
        }
    }

    /// The message id broadcast while this behaviour runs (0 for behaviours 6 and 7).
    pub fn broadcast(&self) -> u8 {
        match *self {
            Behaviour::Exploration { broadcast, .. }
            | Behaviour::Stop { broadcast }
            | Behaviour::Phototaxis { broadcast }
            | Behaviour::AntiPhototaxis { broadcast }
            | Behaviour::Attraction { broadcast, .. }
            | Behaviour::Repulsion { broadcast, .. } => broadcast,
            Behaviour::AttractionToMessage { .. } | Behaviour::RepulsionFromMessage { .. } => 0,
        }
    }

    /// Every stored parameter, keyed as in the AutoMoDe string.
    pub fn values(&self) -> Vec<(Key, f64)> {
        let b = |broadcast: u8| (Key::Brd, f64::from(broadcast));
        match *self {
            Behaviour::Exploration { rwm, broadcast } => vec![(Key::Rwm, f64::from(rwm)), b(broadcast)],
            Behaviour::Stop { broadcast }
            | Behaviour::Phototaxis { broadcast }
            | Behaviour::AntiPhototaxis { broadcast } => vec![b(broadcast)],
            Behaviour::Attraction { att, broadcast } => vec![(Key::Att, att), b(broadcast)],
            Behaviour::Repulsion { rep, broadcast } => vec![(Key::Rep, rep), b(broadcast)],
            Behaviour::AttractionToMessage { att, message } => {
                vec![(Key::Att, att), (Key::Mes, f64::from(message))]
            }
            Behaviour::RepulsionFromMessage { rep, message } => {
                vec![(Key::Rep, rep), (Key::Mes, f64::from(message))]
            }
        }
    }

    /// Builds behaviour `kind` under `method` from parameter values (`lookup` gives the value
    /// of a key, or `None` if absent). Keys the method does not use are not looked up.
    pub fn from_params(
        method: Method,
        kind: BehaviourKind,
        lookup: impl FnMut(Key) -> Option<f64>,
    ) -> Result<Behaviour, ParamError> {
        let mut r = ParamReader { specs: method.behaviour_params(kind), lookup };
        Ok(match kind {
            BehaviourKind::Exploration => {
                Behaviour::Exploration { rwm: r.small(Key::Rwm)?, broadcast: r.small(Key::Brd)? }
            }
            BehaviourKind::Stop => Behaviour::Stop { broadcast: r.small(Key::Brd)? },
            BehaviourKind::Phototaxis => Behaviour::Phototaxis { broadcast: r.small(Key::Brd)? },
            BehaviourKind::AntiPhototaxis => Behaviour::AntiPhototaxis { broadcast: r.small(Key::Brd)? },
            BehaviourKind::Attraction => Behaviour::Attraction { att: r.get(Key::Att)?, broadcast: r.small(Key::Brd)? },
            BehaviourKind::Repulsion => Behaviour::Repulsion { rep: r.get(Key::Rep)?, broadcast: r.small(Key::Brd)? },
            BehaviourKind::AttractionToMessage => {
                Behaviour::AttractionToMessage { att: r.get(Key::Att)?, message: r.small(Key::Mes)? }
            }
            BehaviourKind::RepulsionFromMessage => {
                Behaviour::RepulsionFromMessage { rep: r.get(Key::Rep)?, message: r.small(Key::Mes)? }
            }
        })
    }
}

impl Condition {
    /// Which module this is.
    pub fn kind(&self) -> ConditionKind {
        match self {
            Condition::BlackFloor { .. } => ConditionKind::BlackFloor,
            Condition::GrayFloor { .. } => ConditionKind::GrayFloor,
            Condition::WhiteFloor { .. } => ConditionKind::WhiteFloor,
            Condition::NeighborCount { .. } => ConditionKind::NeighborCount,
            Condition::InvertedNeighborCount { .. } => ConditionKind::InvertedNeighborCount,
            Condition::FixedProbability { .. } => ConditionKind::FixedProbability,
            Condition::MessageCount { .. } => ConditionKind::MessageCount,
            Condition::InvertedMessageCount { .. } => ConditionKind::InvertedMessageCount,
        }
    }

    /// Every stored parameter, keyed as in the AutoMoDe string (ξ under `p`, as there).
    pub fn values(&self) -> Vec<(Key, f64)> {
        match *self {
            Condition::BlackFloor { p }
            | Condition::GrayFloor { p }
            | Condition::WhiteFloor { p }
            | Condition::FixedProbability { p } => vec![(Key::P, p)],
            Condition::NeighborCount { xi, eta } | Condition::InvertedNeighborCount { xi, eta } => {
                vec![(Key::P, f64::from(xi)), (Key::W, eta)]
            }
            Condition::MessageCount { xi, eta, message } | Condition::InvertedMessageCount { xi, eta, message } => {
                vec![(Key::P, f64::from(xi)), (Key::W, eta), (Key::M, f64::from(message))]
            }
        }
    }
}

impl Transition {
    /// Builds a transition to `target` with condition `kind` under `method` from parameter
    /// values, including the gate of the E methods (see [`Behaviour::from_params`]).
    pub fn from_params(
        method: Method,
        target: u8,
        kind: ConditionKind,
        lookup: impl FnMut(Key) -> Option<f64>,
    ) -> Result<Transition, ParamError> {
        let mut r = ParamReader { specs: method.condition_params(kind), lookup };
        let condition = match kind {
            ConditionKind::BlackFloor => Condition::BlackFloor { p: r.get(Key::P)? },
            ConditionKind::GrayFloor => Condition::GrayFloor { p: r.get(Key::P)? },
            ConditionKind::WhiteFloor => Condition::WhiteFloor { p: r.get(Key::P)? },
            ConditionKind::FixedProbability => Condition::FixedProbability { p: r.get(Key::P)? },
            ConditionKind::NeighborCount => Condition::NeighborCount { xi: r.small(Key::P)?, eta: r.get(Key::W)? },
            ConditionKind::InvertedNeighborCount => {
                Condition::InvertedNeighborCount { xi: r.small(Key::P)?, eta: r.get(Key::W)? }
            }
            ConditionKind::MessageCount => {
                Condition::MessageCount { xi: r.small(Key::P)?, eta: r.get(Key::W)?, message: r.small(Key::M)? }
            }
            ConditionKind::InvertedMessageCount => {
                Condition::InvertedMessageCount { xi: r.small(Key::P)?, eta: r.get(Key::W)?, message: r.small(Key::M)? }
            }
        };
        let gate = if method.embedded_gate() {
            Gate { message: r.small(Key::M)?, threshold: r.small(Key::T)? }
        } else {
            Gate::NONE
        };
        Ok(Transition { target, condition, gate })
    }

    /// The parameters the AutoMoDe string and the designer carry for this transition under
    /// `method`: every non-implicit spec of its condition with its value, in spec order.
    pub fn params(&self, method: Method) -> Vec<(ParamSpec, f64)> {
        let values = self.condition.values();
        let mut out = Vec::new();
        for spec in method.condition_params(self.condition.kind()) {
            if spec.implicit {
                continue;
            }
            let gate_key = method.embedded_gate() && matches!(spec.key, Key::M | Key::T);
            let value = match spec.key {
                Key::M if gate_key => f64::from(self.gate.message),
                Key::T => f64::from(self.gate.threshold),
                key => values.iter().find(|(k, _)| *k == key).map_or(0.0, |&(_, v)| v),
            };
            out.push((spec, value));
        }
        out
    }
}

impl Behaviour {
    /// The parameters the AutoMoDe string and the designer carry for this behaviour under
    /// `method`: every non-implicit spec with its value, in spec order.
    pub fn params(&self, method: Method) -> Vec<(ParamSpec, f64)> {
        let values = self.values();
        method
            .behaviour_params(self.kind())
            .into_iter()
            .filter(|spec| !spec.implicit)
            .map(|spec| {
                let value = values.iter().find(|(k, _)| *k == spec.key).map_or(0.0, |&(_, v)| v);
                (spec, value)
            })
            .collect()
    }
}

impl Pfsm {
    /// The states no chain of transitions leads to from the initial state: they never run.
    pub fn unreachable_states(&self) -> Vec<usize> {
        let mut reached = vec![false; self.states.len()];
        let mut todo = vec![0usize];
        while let Some(i) = todo.pop() {
            if i >= reached.len() || std::mem::replace(&mut reached[i], true) {
                continue;
            }
            todo.extend(self.states[i].transitions.iter().map(|t| usize::from(t.target)));
        }
        reached.iter().enumerate().filter(|&(_, &r)| !r).map(|(i, _)| i).collect()
    }

    /// Total number of transitions.
    pub fn transition_count(&self) -> usize {
        self.states.iter().map(|s| s.transitions.len()).sum()
    }

    /// Its size in words: "1 state, 2 transitions".
    pub fn size_text(&self) -> String {
        let plural = |n: usize, word: &str| format!("{n} {word}{}", if n == 1 { "" } else { "s" });
        format!("{}, {}", plural(self.states.len(), "state"), plural(self.transition_count(), "transition"))
    }
}

impl Network {
    /// A network of `method`'s shape with every weight 0.
    pub fn zeros(method: Method) -> Network {
        Network::new(vec![0.0; method.network_inputs() * method.network_outputs()])
    }

    /// A network of these weights that reads the floor as this build designs
    /// ([`FloorInputs::Filtered`]).
    pub fn new(weights: Vec<f64>) -> Network {
        Network { weights, floor: FloorInputs::Filtered }
    }
}

impl Controller {
    /// The PFSM, if this is one.
    pub fn pfsm(&self) -> Option<&Pfsm> {
        match &self.body {
            Body::Pfsm(p) => Some(p),
            Body::Network(_) => None,
        }
    }

    /// The network, if this is one.
    pub fn network(&self) -> Option<&Network> {
        match &self.body {
            Body::Network(n) => Some(n),
            Body::Pfsm(_) => None,
        }
    }

    /// The architecture of the body.
    pub fn architecture(&self) -> Architecture {
        match self.body {
            Body::Pfsm(_) => Architecture::Pfsm,
            Body::Network(_) => Architecture::Network,
        }
    }
}

//! The behaviour and condition modules and their parameters, per method.
//!
//! This table is the one source of truth for what a PFSM of a method may contain: validation
//! checks controllers against it, the AutoMoDe-string reader and writer take their keys from it,
//! and the designer derives its parameter spaces from it.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::method::{MessageCounting, Method};

/// A behaviour module, by its AutoMoDe code.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum BehaviourKind {
    /// 0: random walk with obstacle avoidance.
    Exploration,
    /// 1: stand still.
    Stop,
    /// 2: go toward the light.
    Phototaxis,
    /// 3: go away from the light.
    AntiPhototaxis,
    /// 4: go toward neighbours.
    Attraction,
    /// 5: go away from neighbours.
    Repulsion,
    /// 6: go toward neighbours sending a message.
    AttractionToMessage,
    /// 7: go away from neighbours sending a message.
    RepulsionFromMessage,
}

/// A condition module, by its AutoMoDe code.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ConditionKind {
    /// 0: the floor is black.
    BlackFloor,
    /// 1: the floor is gray.
    GrayFloor,
    /// 2: the floor is white.
    WhiteFloor,
    /// 3: many neighbours.
    NeighborCount,
    /// 4: few neighbours.
    InvertedNeighborCount,
    /// 5: always, with a fixed probability.
    FixedProbability,
    /// 6: many neighbours sending a message.
    MessageCount,
    /// 7: few neighbours sending a message.
    InvertedMessageCount,
}

impl BehaviourKind {
    /// All behaviours in code order.
    pub const ALL: [BehaviourKind; 8] = [
        BehaviourKind::Exploration,
        BehaviourKind::Stop,
        BehaviourKind::Phototaxis,
        BehaviourKind::AntiPhototaxis,
        BehaviourKind::Attraction,
        BehaviourKind::Repulsion,
        BehaviourKind::AttractionToMessage,
        BehaviourKind::RepulsionFromMessage,
    ];

    /// The AutoMoDe code (0-7).
    pub fn code(self) -> u8 {
        self as u8
    }

    /// The behaviour with AutoMoDe code `code`.
    pub fn from_code(code: u8) -> Option<BehaviourKind> {
        BehaviourKind::ALL.get(usize::from(code)).copied()
    }

    /// The name used in text files and listings (`anti-phototaxis`).
    pub fn name(self) -> &'static str {
        match self {
            BehaviourKind::Exploration => "exploration",
            BehaviourKind::Stop => "stop",
            BehaviourKind::Phototaxis => "phototaxis",
            BehaviourKind::AntiPhototaxis => "anti-phototaxis",
            BehaviourKind::Attraction => "attraction",
            BehaviourKind::Repulsion => "repulsion",
            BehaviourKind::AttractionToMessage => "attraction-to-message",
            BehaviourKind::RepulsionFromMessage => "repulsion-from-message",
        }
    }

    /// The behaviour named `name` (see [`name`](Self::name)).
    pub fn from_name(name: &str) -> Option<BehaviourKind> {
        BehaviourKind::ALL.into_iter().find(|b| b.name() == name)
    }

    /// Whether the behaviour reacts to one particular message (6 and 7).
    pub fn follows_message(self) -> bool {
        matches!(self, BehaviourKind::AttractionToMessage | BehaviourKind::RepulsionFromMessage)
    }
}

impl ConditionKind {
    /// All conditions in code order.
    pub const ALL: [ConditionKind; 8] = [
        ConditionKind::BlackFloor,
        ConditionKind::GrayFloor,
        ConditionKind::WhiteFloor,
        ConditionKind::NeighborCount,
        ConditionKind::InvertedNeighborCount,
        ConditionKind::FixedProbability,
        ConditionKind::MessageCount,
        ConditionKind::InvertedMessageCount,
    ];

    /// The AutoMoDe code (0-7).
    pub fn code(self) -> u8 {
        self as u8
    }

    /// The condition with AutoMoDe code `code`.
    pub fn from_code(code: u8) -> Option<ConditionKind> {
        ConditionKind::ALL.get(usize::from(code)).copied()
    }

    /// The name used in text files and listings (`inverted-neighbor-count`).
    pub fn name(self) -> &'static str {
        match self {
            ConditionKind::BlackFloor => "black-floor",
            ConditionKind::GrayFloor => "gray-floor",
            ConditionKind::WhiteFloor => "white-floor",
            ConditionKind::NeighborCount => "neighbor-count",
            ConditionKind::InvertedNeighborCount => "inverted-neighbor-count",
            ConditionKind::FixedProbability => "fixed-probability",
            ConditionKind::MessageCount => "message-count",
            ConditionKind::InvertedMessageCount => "inverted-message-count",
        }
    }

    /// The condition named `name` (see [`name`](Self::name)).
    pub fn from_name(name: &str) -> Option<ConditionKind> {
        ConditionKind::ALL.into_iter().find(|c| c.name() == name)
    }

    /// Whether the condition counts messages (6 and 7).
    pub fn counts_messages(self) -> bool {
        matches!(self, ConditionKind::MessageCount | ConditionKind::InvertedMessageCount)
    }
}

impl fmt::Display for BehaviourKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} ({})", self.code(), self.name())
    }
}

impl fmt::Display for ConditionKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} ({})", self.code(), self.name())
    }
}

/// A module parameter, named by its AutoMoDe key (the string writes `--<key><state>` for
/// behaviour parameters and `--<key><state>x<transition>` for condition parameters).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Key {
    /// Exploration's random-walk turn bound.
    Rwm,
    /// Attraction strength α.
    Att,
    /// Repulsion strength α.
    Rep,
    /// The message a behaviour broadcasts (0 = none).
    Brd,
    /// The message behaviours 6/7 follow.
    Mes,
    /// Probability p, or ξ for neighbour- and message-count conditions.
    P,
    /// Steepness η of the count conditions (threshold for Gianduja2/3 message counts).
    W,
    /// Message of conditions 6/7 (Gianduja2/3), or gate message ν (E methods).
    M,
    /// Gate threshold τ (E methods).
    T,
}

impl Key {
    /// The AutoMoDe key text.
    pub fn automode(self) -> &'static str {
        match self {
            Key::Rwm => "rwm",
            Key::Att => "att",
            Key::Rep => "rep",
            Key::Brd => "brd",
            Key::Mes => "mes",
            Key::P => "p",
            Key::W => "w",
            Key::M => "m",
            Key::T => "t",
        }
    }
}

/// The values a parameter may take. Bounds are inclusive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Domain {
    /// An integer in [min, max].
    Integer {
        /// Smallest value.
        min: i64,
        /// Largest value.
        max: i64,
    },
    /// A real in [min, max].
    Real {
        /// Smallest value.
        min: f64,
        /// Largest value.
        max: f64,
    },
    /// A message id: 1..=max, plus 0 (no message) when `with_none`.
    Message {
        /// Largest id.
        max: u8,
        /// Whether 0 is allowed.
        with_none: bool,
    },
}

impl Domain {
    /// Whether `value` belongs to the domain.
    pub fn contains(self, value: f64) -> bool {
        match self {
            Domain::Integer { min, max } => value.fract() == 0.0 && value >= min as f64 && value <= max as f64,
            Domain::Real { min, max } => value >= min && value <= max,
            Domain::Message { max, with_none } => {
                value.fract() == 0.0 && value >= if with_none { 0.0 } else { 1.0 } && value <= f64::from(max)
            }
        }
    }
}

impl fmt::Display for Domain {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Domain::Integer { min, max } => write!(f, "an integer in [{min}, {max}]"),
            Domain::Real { min, max } => write!(f, "a number in [{min}, {max}]"),
            Domain::Message { max, with_none } => {
                let lo = if with_none { 0 } else { 1 };
                if lo == max { write!(f, "message {max}") } else { write!(f, "a message id in {lo}..={max}") }
            }
        }
    }
}

/// One parameter of a module under a method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamSpec {
    /// Its AutoMoDe key.
    pub key: Key,
    /// Its allowed values.
    pub domain: Domain,
    /// True when the method fixes the value (Gianduja's behaviours 6/7 and conditions 6/7 always
    /// concern its single message): the AutoMoDe string does not carry it and a designer does
    /// not search it.
    pub implicit: bool,
}

impl ParamSpec {
    fn new(key: Key, domain: Domain) -> ParamSpec {
        ParamSpec { key, domain, implicit: false }
    }
}

const PROBABILITY: Domain = Domain::Real { min: 0.0, max: 1.0 };
const XI: Domain = Domain::Integer { min: 1, max: 10 };
const ETA: Domain = Domain::Real { min: 0.0, max: 20.0 };
const STRENGTH: Domain = Domain::Real { min: 1.0, max: 5.0 };
const RWM: Domain = Domain::Integer { min: 1, max: 100 };
const THRESHOLD: Domain = Domain::Integer { min: 0, max: 20 };

impl Method {
    /// The parameters of behaviour `kind` under this method, in grammar order (empty if the
    /// method does not offer the behaviour).
    pub fn behaviour_params(self, kind: BehaviourKind) -> Vec<ParamSpec> {
        if !self.behaviours().contains(&kind) {
            return Vec::new();
        }
        let mut specs = match kind {
            BehaviourKind::Exploration => vec![ParamSpec::new(Key::Rwm, RWM)],
            BehaviourKind::Attraction | BehaviourKind::AttractionToMessage => {
                vec![ParamSpec::new(Key::Att, STRENGTH)]
            }
            BehaviourKind::Repulsion | BehaviourKind::RepulsionFromMessage => {
                vec![ParamSpec::new(Key::Rep, STRENGTH)]
            }
            BehaviourKind::Stop | BehaviourKind::Phototaxis | BehaviourKind::AntiPhototaxis => Vec::new(),
        };
        let messages = Domain::Message { max: self.max_message(), with_none: false };
        if kind.follows_message() {
            specs.push(ParamSpec { key: Key::Mes, domain: messages, implicit: self.message_bits() == 1 });
        } else if self.broadcasts() {
            specs.push(ParamSpec::new(Key::Brd, Domain::Message { max: self.max_message(), with_none: true }));
        }
        specs
    }

    /// The parameters of condition `kind` under this method, in grammar order, including the
    /// embedded gate (ν as `m`, τ as `t`) of the E methods (empty if the method does not offer
    /// the condition).
    pub fn condition_params(self, kind: ConditionKind) -> Vec<ParamSpec> {
        if !self.conditions().contains(&kind) {
            return Vec::new();
        }
        let messages = Domain::Message { max: self.max_message(), with_none: false };
        let mut specs = match kind {
            ConditionKind::BlackFloor
            | ConditionKind::GrayFloor
            | ConditionKind::WhiteFloor
            | ConditionKind::FixedProbability => vec![ParamSpec::new(Key::P, PROBABILITY)],
            ConditionKind::NeighborCount | ConditionKind::InvertedNeighborCount => {
                vec![ParamSpec::new(Key::P, XI), ParamSpec::new(Key::W, ETA)]
            }
            ConditionKind::MessageCount | ConditionKind::InvertedMessageCount => match self.message_counting() {
                MessageCounting::Logistic => vec![
                    ParamSpec::new(Key::P, XI),
                    ParamSpec::new(Key::W, ETA),
                    ParamSpec { key: Key::M, domain: messages, implicit: true },
                ],
                MessageCounting::Threshold => {
                    vec![ParamSpec::new(Key::W, ETA), ParamSpec::new(Key::M, messages)]
                }
                MessageCounting::None => unreachable!("conditions() excludes 6/7 here"),
            },
        };
        if self.embedded_gate() {
            specs.push(ParamSpec::new(Key::M, Domain::Message { max: self.max_message(), with_none: true }));
            specs.push(ParamSpec::new(Key::T, THRESHOLD));
        }
        specs
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn keys(specs: &[ParamSpec]) -> Vec<&'static str> {
        specs.iter().filter(|s| !s.implicit).map(|s| s.key.automode()).collect()
    }

    #[test]
    fn codes_and_names_round_trip() {
        for b in BehaviourKind::ALL {
            assert_eq!(BehaviourKind::from_code(b.code()), Some(b));
            assert_eq!(BehaviourKind::from_name(b.name()), Some(b));
        }
        for c in ConditionKind::ALL {
            assert_eq!(ConditionKind::from_code(c.code()), Some(c));
            assert_eq!(ConditionKind::from_name(c.name()), Some(c));
        }
        assert_eq!(BehaviourKind::from_code(8), None);
    }

    #[test]
    fn string_keys_per_method_follow_the_reference_builders() {
        use BehaviourKind as B;
        use ConditionKind as C;
        assert_eq!(keys(&Method::Chocolate.behaviour_params(B::Exploration)), ["rwm"]);
        assert_eq!(keys(&Method::Gianduja.behaviour_params(B::Exploration)), ["rwm", "brd"]);
        assert_eq!(keys(&Method::Gianduja.behaviour_params(B::AttractionToMessage)), ["att"]);
        assert_eq!(keys(&Method::Gianduja2.behaviour_params(B::RepulsionFromMessage)), ["rep", "mes"]);
        assert_eq!(keys(&Method::Gianduja.condition_params(C::MessageCount)), ["p", "w"]);
        assert_eq!(keys(&Method::Gianduja3.condition_params(C::MessageCount)), ["w", "m"]);
        assert_eq!(keys(&Method::Gianduja2E.condition_params(C::NeighborCount)), ["p", "w", "m", "t"]);
        assert!(Method::GiandujaE.condition_params(C::MessageCount).is_empty());
        assert!(Method::Chocolate.behaviour_params(B::AttractionToMessage).is_empty());
    }

    #[test]
    fn domains_check_integrality_and_bounds() {
        assert!(RWM.contains(1.0) && RWM.contains(100.0));
        assert!(!RWM.contains(0.0) && !RWM.contains(7.5) && !RWM.contains(f64::NAN));
        assert!(PROBABILITY.contains(0.0) && PROBABILITY.contains(1.0) && !PROBABILITY.contains(1.01));
        let with_none = Domain::Message { max: 3, with_none: true };
        assert!(with_none.contains(0.0) && with_none.contains(3.0) && !with_none.contains(4.0));
        assert!(!Domain::Message { max: 3, with_none: false }.contains(0.0));
    }
}

//! Design methods: which architecture, reference model, modules and messages each one allows.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::modules::{BehaviourKind, ConditionKind};

/// A design method of the paper. It fixes the control architecture (PFSM or network), the
/// reference model, the module set, and the messages robots can exchange.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(into = "String", try_from = "String")]
pub enum Method {
    /// The baseline as the paper ran it: RM2.x, behaviours 0-5, conditions 0-5, never broadcasts.
    Chocolate,
    /// One message (byte 85), message-count conditions with a logistic probability.
    Gianduja,
    /// One message; every condition 0-5 carries the embedded message gate (ν, τ).
    GiandujaE,
    /// Three messages; message-count conditions are deterministic thresholds.
    Gianduja2,
    /// Three messages with the embedded gate.
    Gianduja2E,
    /// Seven messages; as Gianduja2.
    Gianduja3,
    /// Seven messages with the embedded gate.
    Gianduja3E,
    /// Neural network, one message bit.
    EvoCom,
    /// Neural network, two message bits.
    EvoCom2,
    /// Neural network, three message bits.
    EvoCom3,
}

/// The control architecture a method produces.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Architecture {
    /// Probabilistic finite-state machine of behaviour and condition modules.
    Pfsm,
    /// Fully connected network without hidden layer (EvoCom).
    Network,
}

/// How a method's message-count conditions (6 and 7) decide.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MessageCounting {
    /// Not available (Chocolate, the E methods, networks).
    None,
    /// Gianduja: fires with probability z(b) = 1 / (1 + e^(η(ξ − b))) (inverted: 1 − z(b)).
    Logistic,
    /// Gianduja2/3: fires iff b(m) > η (inverted: b(m) < η), no random draw.
    Threshold,
}

/// Payload bytes of the messages h = 1..7 of the multi-message methods (Gianduja2/3, EvoCom2/3),
/// as the reference grammars and the Study B loop functions use them.
pub const MULTI_MESSAGE_BYTES: [u8; 7] = [10, 160, 170, 20, 50, 100, 120];

/// Payload byte of the single message of Gianduja, GiandujaE and EvoCom.
pub const SINGLE_MESSAGE_BYTE: u8 = 85;

/// The byte the 2017 Gianduja broadcast; accepted on import as message 1 of one-bit methods.
pub const LEGACY_SINGLE_MESSAGE_BYTE: u8 = 1;

/// Largest number of states of a PFSM.
pub const MAX_STATES: usize = 4;

/// Largest number of outgoing transitions of a PFSM state.
pub const MAX_TRANSITIONS: usize = 4;

impl Method {
    /// Every method, in the order of their binary codes.
    pub const ALL: [Method; 10] = [
        Method::Chocolate,
        Method::Gianduja,
        Method::GiandujaE,
        Method::Gianduja2,
        Method::Gianduja2E,
        Method::Gianduja3,
        Method::Gianduja3E,
        Method::EvoCom,
        Method::EvoCom2,
        Method::EvoCom3,
    ];

    /// The canonical name, as the CLI prints it (`gianduja2-e`).
    pub fn name(self) -> &'static str {
        match self {
            Method::Chocolate => "chocolate",
            Method::Gianduja => "gianduja",
            Method::GiandujaE => "gianduja-e",
            Method::Gianduja2 => "gianduja2",
            Method::Gianduja2E => "gianduja2-e",
            Method::Gianduja3 => "gianduja3",
            Method::Gianduja3E => "gianduja3-e",
            Method::EvoCom => "evocom",
            Method::EvoCom2 => "evocom2",
            Method::EvoCom3 => "evocom3",
        }
    }

    /// The paper's spelling (`Gianduja2E`).
    pub fn paper_name(self) -> &'static str {
        match self {
            Method::Chocolate => "Chocolate",
            Method::Gianduja => "Gianduja",
            Method::GiandujaE => "GiandujaE",
            Method::Gianduja2 => "Gianduja2",
            Method::Gianduja2E => "Gianduja2E",
            Method::Gianduja3 => "Gianduja3",
            Method::Gianduja3E => "Gianduja3E",
            Method::EvoCom => "EvoCom",
            Method::EvoCom2 => "EvoCom2",
            Method::EvoCom3 => "EvoCom3",
        }
    }

    /// The method's code in binary controller files (never reused).
    pub fn code(self) -> u8 {
        Method::ALL.iter().position(|&m| m == self).expect("every method is in ALL") as u8
    }

    /// The method with binary code `code`.
    pub fn from_code(code: u8) -> Option<Method> {
        Method::ALL.get(usize::from(code)).copied()
    }

    /// PFSM or network.
    pub fn architecture(self) -> Architecture {
        match self {
            Method::EvoCom | Method::EvoCom2 | Method::EvoCom3 => Architecture::Network,
            _ => Architecture::Pfsm,
        }
    }

    /// ℓ, the number of message bits: robots can send 2^ℓ − 1 distinct messages.
    pub fn message_bits(self) -> u8 {
        match self {
            Method::Chocolate => 0,
            Method::Gianduja | Method::GiandujaE | Method::EvoCom => 1,
            Method::Gianduja2 | Method::Gianduja2E | Method::EvoCom2 => 2,
            Method::Gianduja3 | Method::Gianduja3E | Method::EvoCom3 => 3,
        }
    }

    /// The largest message id h (0 for Chocolate, which never broadcasts).
    pub fn max_message(self) -> u8 {
        (1u8 << self.message_bits()) - 1
    }

    /// The payload byte of message `h` (1 ≤ h ≤ [`max_message`](Self::max_message)); 0 for h = 0.
    /// Returns `None` for an id the method does not have.
    pub fn message_byte(self, h: u8) -> Option<u8> {
        match h {
            0 => Some(0),
            _ if h > self.max_message() => None,
            _ if self.message_bits() == 1 => Some(SINGLE_MESSAGE_BYTE),
            _ => Some(MULTI_MESSAGE_BYTES[usize::from(h) - 1]),
        }
    }

    /// The message id of payload byte `byte` (0 for byte 0), or `None` if the method has no
    /// message with that byte. This is the on-air mapping only: the 2017 byte 1 is not accepted
    /// here (see [`message_id_on_import`](Self::message_id_on_import)).
    pub fn message_id(self, byte: u8) -> Option<u8> {
        (0..=self.max_message()).find(|&h| self.message_byte(h) == Some(byte))
    }

    /// As [`message_id`](Self::message_id), and for one-bit methods also the 2017 byte 1 as h = 1.
    pub fn message_id_on_import(self, byte: u8) -> Option<u8> {
        match self.message_id(byte) {
            None if self.message_bits() == 1 && byte == LEGACY_SINGLE_MESSAGE_BYTE => Some(1),
            found => found,
        }
    }

    /// The payload bytes of this method's messages 1..=max, in id order.
    pub fn message_bytes(self) -> Vec<u8> {
        (1..=self.max_message()).filter_map(|h| self.message_byte(h)).collect()
    }

    /// Behaviour modules a PFSM of this method may use (empty for networks).
    pub fn behaviours(self) -> &'static [BehaviourKind] {
        match self.architecture() {
            Architecture::Network => &[],
            Architecture::Pfsm if self == Method::Chocolate => &BehaviourKind::ALL[..6],
            Architecture::Pfsm => &BehaviourKind::ALL,
        }
    }

    /// Condition modules a PFSM of this method may use (empty for networks).
    pub fn conditions(self) -> &'static [ConditionKind] {
        match self {
            Method::Gianduja | Method::Gianduja2 | Method::Gianduja3 => &ConditionKind::ALL,
            Method::Chocolate | Method::GiandujaE | Method::Gianduja2E | Method::Gianduja3E => &ConditionKind::ALL[..6],
            Method::EvoCom | Method::EvoCom2 | Method::EvoCom3 => &[],
        }
    }

    /// Whether behaviours 0-5 carry a broadcast parameter.
    pub fn broadcasts(self) -> bool {
        self.architecture() == Architecture::Pfsm && self.message_bits() > 0
    }

    /// Whether every condition carries the embedded message gate (ν, τ): the E methods.
    pub fn embedded_gate(self) -> bool {
        matches!(self, Method::GiandujaE | Method::Gianduja2E | Method::Gianduja3E)
    }

    /// How conditions 6 and 7 decide.
    pub fn message_counting(self) -> MessageCounting {
        match self {
            Method::Gianduja => MessageCounting::Logistic,
            Method::Gianduja2 | Method::Gianduja3 => MessageCounting::Threshold,
            _ => MessageCounting::None,
        }
    }

    /// The value of AutoMoDe-Gianduja's `-m/--method` switch that runs this method's strings, or
    /// `None` for Chocolate (run by the Chocolate build, no switch) and for networks.
    pub fn automode_switch(self) -> Option<&'static str> {
        match self {
            Method::Gianduja => Some("1"),
            Method::GiandujaE => Some("1E"),
            Method::Gianduja2 | Method::Gianduja3 => Some("2"),
            Method::Gianduja2E | Method::Gianduja3E => Some("2E"),
            _ => None,
        }
    }

    /// The reference model the method's controllers run on.
    pub fn reference_model(self) -> &'static str {
        match self.message_bits() {
            0 | 1 => "RM2",
            2 => "RM2.1-2",
            _ => "RM2.1-3",
        }
    }

    /// Number of inputs of an EvoCom network: 8 proximity, 8 light, 3 ground, 5 neighbour,
    /// 5ℓ message, 1 bias.
    pub fn network_inputs(self) -> usize {
        25 + 5 * usize::from(self.message_bits())
    }

    /// Number of outputs of an EvoCom network: 2 wheels and ℓ message bits.
    pub fn network_outputs(self) -> usize {
        2 + usize::from(self.message_bits())
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A method name that is not one of ours.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown method `{0}`; expected one of: {list}", list = Method::ALL.map(Method::name).join(", "))]
pub struct UnknownMethod(pub String);

impl FromStr for Method {
    type Err = UnknownMethod;

    /// Accepts the canonical names and the paper's spellings, case-insensitively, with or
    /// without `-`/`_` (`gianduja2-e`, `Gianduja2E`, `gianduja_2e`).
    fn from_str(s: &str) -> Result<Method, UnknownMethod> {
        let folded: String =
            s.chars().filter(|c| !matches!(c, '-' | '_' | ' ')).map(|c| c.to_ascii_lowercase()).collect();
        Method::ALL
            .into_iter()
            .find(|m| m.name().replace('-', "") == folded)
            .ok_or_else(|| UnknownMethod(s.to_string()))
    }
}

impl From<Method> for String {
    fn from(m: Method) -> String {
        m.name().to_string()
    }
}

impl TryFrom<String> for Method {
    type Error = UnknownMethod;

    fn try_from(s: String) -> Result<Method, UnknownMethod> {
        s.parse()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_spellings_parse_case_insensitively() {
        assert_eq!("GiandujaE".parse(), Ok(Method::GiandujaE));
        assert_eq!("gianduja2e".parse(), Ok(Method::Gianduja2E));
        assert_eq!("GIANDUJA3-E".parse(), Ok(Method::Gianduja3E));
        assert_eq!("EvoCom2".parse(), Ok(Method::EvoCom2));
        assert_eq!("chocolate".parse(), Ok(Method::Chocolate));
        assert!("vanilla".parse::<Method>().unwrap_err().to_string().contains("gianduja2-e"));
        for m in Method::ALL {
            assert_eq!(m.paper_name().parse(), Ok(m));
            assert_eq!(m.name().parse(), Ok(m));
            assert_eq!(Method::from_code(m.code()), Some(m));
        }
    }

    #[test]
    fn message_bytes_follow_the_reference_alphabets() {
        assert_eq!(Method::Gianduja.message_bytes(), [85]);
        assert_eq!(Method::EvoCom.message_bytes(), [85]);
        assert_eq!(Method::Gianduja2.message_bytes(), [10, 160, 170]);
        assert_eq!(Method::Gianduja3E.message_bytes(), [10, 160, 170, 20, 50, 100, 120]);
        assert!(Method::Chocolate.message_bytes().is_empty());
        assert_eq!(Method::Gianduja2.message_id(160), Some(2));
        assert_eq!(Method::Gianduja2.message_id(20), None);
        assert_eq!(Method::Gianduja.message_id(1), None);
        assert_eq!(Method::Gianduja.message_id_on_import(1), Some(1));
        assert_eq!(Method::Gianduja2.message_id_on_import(1), None);
        assert_eq!(Method::Gianduja3.message_byte(8), None);
    }

    #[test]
    fn network_shapes_match_the_paper() {
        let shapes: Vec<_> = [Method::EvoCom, Method::EvoCom2, Method::EvoCom3]
            .map(|m| (m.network_inputs(), m.network_outputs()))
            .into();
        assert_eq!(shapes, [(30, 3), (35, 4), (40, 5)]);
    }

    #[test]
    fn module_sets_follow_the_grammars() {
        assert_eq!(Method::Chocolate.behaviours().len(), 6);
        assert_eq!(Method::Chocolate.conditions().len(), 6);
        assert_eq!(Method::Gianduja.conditions().len(), 8);
        assert_eq!(Method::GiandujaE.conditions().len(), 6);
        assert_eq!(Method::GiandujaE.behaviours().len(), 8);
        assert!(!Method::Chocolate.broadcasts());
        assert!(Method::EvoCom.behaviours().is_empty());
    }
}

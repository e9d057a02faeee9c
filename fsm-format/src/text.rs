//! The readable text form (`.toml`), for hand editing.
//!
//! ```toml
//! method = "gianduja"
//!
//! [[state]]
//! behaviour = "exploration"
//! rwm = 7
//! broadcast = 1            # message id h (0 = none), not a payload byte
//!
//! [[state.transition]]
//! to = 1
//! condition = "neighbor-count"
//! xi = 4
//! eta = 9.67
//! # gate = { message = 1, threshold = 3 }   (E methods only)
//!
//! # or, for EvoCom (`version = 2` at the top: a network of the filtered floor, docs/formats.md):
//! # [network]
//! # weights = [[...], [...], [...]]         one row per output, one column per input
//! # floor = "filtered"                      or "each-sensor"; without it, a version-1 text's
//! #                                          network reads each sensor, a version-2 text's the
//! #                                          filtered floor
//! ```
//! Unknown fields are errors, as are fields the module does not take.

use serde::{Deserialize, Serialize};

use crate::controller::{
    Behaviour, Body, Controller, FloorInputs, Network, ParamError, Pfsm, State, Transition, shown,
};
use crate::method::{Architecture, Method};
use crate::modules::{BehaviourKind, ConditionKind, Key};
use crate::validate::Invalid;

/// The newest version of the text form this build reads and writes: 2 for a network of the
/// filtered floor (which earlier builds refuse rather than run it with other inputs), 1 for
/// everything else (as earlier builds wrote it, the version left out).
pub const TEXT_VERSION: u32 = 2;

/// Why a text is not a controller.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TextError {
    /// Not TOML, or not the expected fields (the message gives line and column).
    #[error("controller text: {0}")]
    Syntax(String),
    /// Structurally readable but wrong (the message names the state or transition).
    #[error("controller text, {0}")]
    Content(String),
    /// Readable but not valid for its method.
    #[error("controller text: {0}")]
    Invalid(Invalid),
}

// Not `#[from]`: that would make the message also the error's source, and chains printed with
// `{:#}` would say it twice.
impl From<Invalid> for TextError {
    fn from(e: Invalid) -> Self {
        TextError::Invalid(e)
    }
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TextController {
    #[serde(default = "default_version", skip_serializing_if = "is_default_version")]
    version: u32,
    method: Method,
    #[serde(default, rename = "state", skip_serializing_if = "Vec::is_empty")]
    states: Vec<TextState>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    network: Option<TextNetwork>,
}

fn default_version() -> u32 {
    1
}

/// An integer parameter as written: a whole number, or said short where it is not (found by the
/// twenty-fifth probe: `rwm = 1e308` was told as an integer of 309 digits, serde's own words).
/// Its range is the module's to check.
fn whole<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<i64>, D::Error> {
    struct Whole;
    impl serde::de::Visitor<'_> for Whole {
        type Value = i64;
        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("a whole number")
        }
        fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<i64, E> {
            Ok(v)
        }
        fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<i64, E> {
            i64::try_from(v).map_err(|_| E::custom(format!("{v} is beyond the numbers a parameter takes")))
        }
        fn visit_f64<E: serde::de::Error>(self, x: f64) -> Result<i64, E> {
            let shown = crate::controller::shown(x);
            if !x.is_finite() || x.fract() != 0.0 {
                Err(E::custom(format!("{shown} is not a whole number")))
            } else if x.abs() >= 1e15 {
                Err(E::custom(format!("{shown} is beyond the numbers a parameter takes")))
            } else {
                // A whole value written as a float (`rwm = 7.0`), as plans take them.
                Ok(x as i64)
            }
        }
    }
    d.deserialize_any(Whole).map(Some)
}

fn is_default_version(v: &u32) -> bool {
    *v == default_version()
}

#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TextState {
    behaviour: String,
    #[serde(default, deserialize_with = "whole", skip_serializing_if = "Option::is_none")]
    rwm: Option<i64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    att: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    rep: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    broadcast: Option<u8>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    message: Option<u8>,
    #[serde(default, rename = "transition", skip_serializing_if = "Vec::is_empty")]
    transitions: Vec<TextTransition>,
}

#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TextTransition {
    to: u8,
    condition: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    p: Option<f64>,
    #[serde(default, deserialize_with = "whole", skip_serializing_if = "Option::is_none")]
    xi: Option<i64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    eta: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    message: Option<u8>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    gate: Option<TextGate>,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TextGate {
    message: u8,
    threshold: u8,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TextNetwork {
    weights: Vec<Vec<f64>>,
    /// How the ground inputs read the floor ([`FloorInputs::name`]). Absent, version 1's networks
    /// read each sensor ([`FloorInputs::EachSensor`], as the texts of earlier builds), version
    /// 2's the filtered floor. This build writes it for the filtered floor only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    floor: Option<String>,
}

/// The text field that holds parameter `key` of a behaviour (`broadcast`, `message`, ...).
fn behaviour_field(key: Key) -> &'static str {
    match key {
        Key::Rwm => "rwm",
        Key::Att => "att",
        Key::Rep => "rep",
        Key::Brd => "broadcast",
        _ => "message",
    }
}

/// The text field that holds parameter `key` of a condition.
fn condition_field(kind: ConditionKind, key: Key) -> &'static str {
    match key {
        Key::P
            if matches!(kind, ConditionKind::NeighborCount | ConditionKind::InvertedNeighborCount)
                || kind.counts_messages() =>
        {
            "xi"
        }
        Key::P => "p",
        Key::W => "eta",
        Key::M => "message",
        _ => "gate",
    }
}

/// Writes `controller` in the text form.
pub fn write(controller: &Controller) -> String {
    let method = controller.method;
    let mut text = TextController { version: default_version(), method, states: Vec::new(), network: None };
    match &controller.body {
        Body::Pfsm(pfsm) => {
            for state in &pfsm.states {
                let kind = state.behaviour.kind();
                let mut s = TextState { behaviour: kind.name().to_string(), ..TextState::default() };
                for (spec, v) in state.behaviour.params(method) {
                    match spec.key {
                        Key::Rwm => s.rwm = Some(v as i64),
                        Key::Att => s.att = Some(v),
                        Key::Rep => s.rep = Some(v),
                        Key::Brd => s.broadcast = Some(v as u8),
                        _ => s.message = Some(v as u8),
                    }
                }
                for t in &state.transitions {
                    let kind = t.condition.kind();
                    let mut tt = TextTransition {
                        to: t.target,
                        condition: kind.name().to_string(),
                        ..TextTransition::default()
                    };
                    for (spec, v) in t.params(method) {
                        match (spec.key, condition_field(kind, spec.key)) {
                            (Key::M | Key::T, _) if method.embedded_gate() => {}
                            (_, "xi") => tt.xi = Some(v as i64),
                            (_, "p") => tt.p = Some(v),
                            (_, "eta") => tt.eta = Some(v),
                            _ => tt.message = Some(v as u8),
                        }
                    }
                    if method.embedded_gate() {
                        tt.gate = Some(TextGate { message: t.gate.message, threshold: t.gate.threshold });
                    }
                    s.transitions.push(tt);
                }
                text.states.push(s);
            }
        }
        Body::Network(network) => {
            let inputs = method.network_inputs();
            let filtered = network.floor == FloorInputs::Filtered;
            if filtered {
                text.version = TEXT_VERSION;
            }
            text.network = Some(TextNetwork {
                weights: network.weights.chunks(inputs).map(<[f64]>::to_vec).collect(),
                floor: filtered.then(|| network.floor.name().to_string()),
            });
        }
    }
    let header = format!(
        "# gianduja controller ({}). Message ids are the paper's h (0 = none); on the air they are bytes {:?}.\n",
        method.paper_name(),
        method.message_bytes()
    );
    header + &short_floats(&toml::to_string(&text).expect("controller text serialises"))
}

/// A number as long as this or longer is written in exponent form where that is shorter.
const LONG_NUMBER: usize = 24;

/// `toml`'s text with its long decimals in exponent form: the serializer writes every float in
/// full, so a weight or probability of 5e-324 would take 330 characters (the same value, read
/// back bit for bit). Only numbers outside quotes are touched (the text's strings are the
/// method's and the modules' names; the header comment leads the text, after this).
fn short_floats(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    // The next digit or quote, whichever comes first; a basic string is copied whole.
    while let Some(start) = rest.find(|c: char| c.is_ascii_digit() || c == '"') {
        let (before, from) = rest.split_at(start);
        out.push_str(before);
        if from.starts_with('"') {
            let end = string_end(from);
            out.push_str(&from[..end]);
            rest = &from[end..];
            continue;
        }
        let len = from
            .find(|c: char| !(c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '+' | '-')))
            .unwrap_or(from.len());
        let (number, after) = from.split_at(len);
        match number.parse::<f64>() {
            Ok(v) if number.len() >= LONG_NUMBER && number.contains('.') => {
                let exponent = format!("{v:e}");
                out.push_str(if exponent.len() < number.len() { &exponent } else { number });
            }
            _ => out.push_str(number),
        }
        rest = after;
    }
    out.push_str(rest);
    out
}

/// The length of the basic string `text` begins with, its quotes included (all of `text` if
/// it does not end).
fn string_end(text: &str) -> usize {
    let mut escaped = false;
    for (i, c) in text.char_indices().skip(1) {
        match c {
            _ if escaped => escaped = false,
            '\\' => escaped = true,
            '"' => return i + 1,
            _ => {}
        }
    }
    text.len()
}

/// Reads a controller from the text form and validates it.
pub fn parse(text: &str) -> Result<Controller, TextError> {
    let t: TextController =
        toml::from_str(text).map_err(|e| TextError::Syntax(e.to_string().trim_end().to_string()))?;
    if t.version == 0 {
        return Err(TextError::Content("version 0 is not a valid version (the first is 1)".into()));
    }
    if t.version > TEXT_VERSION {
        return Err(TextError::Content(format!(
            "version {} is newer than this build reads (version {TEXT_VERSION}); update gianduja",
            t.version
        )));
    }
    let method = t.method;
    let body = match method.architecture() {
        Architecture::Pfsm => {
            if t.network.is_some() {
                return Err(TextError::Content(format!("{method} designs PFSMs, but the text has a [network] table")));
            }
            let mut states = Vec::new();
            for (i, s) in t.states.iter().enumerate() {
                states.push(state(method, i, s)?);
            }
            Body::Pfsm(Pfsm { states })
        }
        Architecture::Network => {
            if !t.states.is_empty() {
                return Err(TextError::Content(format!(
                    "{method} designs networks, but the text has [[state]] tables"
                )));
            }
            let Some(net) = t.network else {
                return Err(TextError::Content(format!("{method} needs a [network] table with `weights`")));
            };
            let (inputs, outputs) = (method.network_inputs(), method.network_outputs());
            if net.weights.len() != outputs {
                return Err(TextError::Content(format!(
                    "network: {} rows of weights, expected {outputs} (left wheel, right wheel, then {} message bits)",
                    net.weights.len(),
                    method.message_bits()
                )));
            }
            if let Some((r, row)) = net.weights.iter().enumerate().find(|(_, row)| row.len() != inputs) {
                return Err(TextError::Content(format!(
                    "network: row {r} has {} weights, expected {inputs}",
                    row.len()
                )));
            }
            let floor = match net.floor.as_deref() {
                None if t.version == 1 => FloorInputs::EachSensor,
                None => FloorInputs::Filtered,
                Some(name) => FloorInputs::from_name(name).ok_or_else(|| {
                    TextError::Content(format!(
                        "network: floor is `{}`, expected `filtered` (the reference model's floor, as this \
                             build designs) or `each-sensor` (each sensor's level, as builds before a1e2b42 did)",
                        name.escape_debug()
                    ))
                })?,
            };
            Body::Network(Network { weights: net.weights.concat(), floor })
        }
    };
    let controller = Controller { method, body };
    controller.validate()?;
    Ok(controller)
}

fn state(method: Method, i: usize, s: &TextState) -> Result<State, TextError> {
    let Some(kind) = BehaviourKind::from_name(&s.behaviour) else {
        let names: Vec<&str> = method.behaviours().iter().map(|b| b.name()).collect();
        return Err(TextError::Content(format!(
            "state {i}: unknown behaviour `{}` (expected one of: {})",
            s.behaviour,
            names.join(", ")
        )));
    };
    let specs = method.behaviour_params(kind);
    let fields = [
        ("rwm", s.rwm.map(|v| v as f64)),
        ("att", s.att),
        ("rep", s.rep),
        ("broadcast", s.broadcast.map(f64::from)),
        ("message", s.message.map(f64::from)),
    ];
    for (name, value) in fields {
        let taken = specs.iter().any(|spec| !spec.implicit && behaviour_field(spec.key) == name);
        if value.is_some() && !taken {
            return Err(TextError::Content(format!(
                "state {i}: behaviour `{}` takes no `{name}` in {method}",
                kind.name()
            )));
        }
    }
    let lookup = |key: Key| fields.iter().find(|(name, _)| *name == behaviour_field(key)).and_then(|(_, v)| *v);
    let behaviour = Behaviour::from_params(method, kind, lookup).map_err(|e| {
        TextError::Content(format!("state {i}: behaviour `{}`: {}", kind.name(), field_names(&e, behaviour_field)))
    })?;
    let mut transitions = Vec::new();
    for (j, t) in s.transitions.iter().enumerate() {
        transitions.push(transition(method, i, j, t)?);
    }
    Ok(State { behaviour, transitions })
}

fn transition(method: Method, i: usize, j: usize, t: &TextTransition) -> Result<Transition, TextError> {
    let at = format!("state {i}, transition {j}");
    let Some(kind) = ConditionKind::from_name(&t.condition) else {
        let names: Vec<&str> = method.conditions().iter().map(|c| c.name()).collect();
        return Err(TextError::Content(format!(
            "{at}: unknown condition `{}` (expected one of: {})",
            t.condition,
            names.join(", ")
        )));
    };
    let specs = method.condition_params(kind);
    let fields = [
        ("p", t.p),
        ("xi", t.xi.map(|v| v as f64)),
        ("eta", t.eta),
        ("message", t.message.map(f64::from)),
        ("gate", t.gate.as_ref().map(|_| 0.0)),
    ];
    for (name, value) in fields {
        let taken = specs.iter().any(|spec| {
            !spec.implicit && condition_field(kind, spec.key) == name && !(method.embedded_gate() && spec.key == Key::M)
        }) || (name == "gate" && method.embedded_gate());
        if value.is_some() && !taken {
            return Err(TextError::Content(format!("{at}: condition `{}` takes no `{name}` in {method}", kind.name())));
        }
    }
    let lookup = |key: Key| match key {
        Key::M if method.embedded_gate() => t.gate.as_ref().map(|g| f64::from(g.message)),
        Key::T => t.gate.as_ref().map(|g| f64::from(g.threshold)),
        _ => fields.iter().find(|(name, _)| *name == condition_field(kind, key)).and_then(|(_, v)| *v),
    };
    Transition::from_params(method, t.to, kind, lookup).map_err(|e| {
        TextError::Content(format!(
            "{at}: condition `{}`: {}",
            kind.name(),
            field_names(&e, |k| condition_field(kind, k))
        ))
    })
}

/// A parameter error as the text form names its fields (the error itself names AutoMoDe keys).
fn field_names(e: &ParamError, field: impl Fn(Key) -> &'static str) -> String {
    match *e {
        ParamError::Missing(key) => format!("missing parameter `{}`", field(key)),
        ParamError::OutOfDomain { key, value, domain } => {
            format!("parameter `{}` is {}, expected {domain}", field(key), shown(value))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_decimals_are_written_in_exponent_form_and_read_back_exactly() {
        assert_eq!(
            short_floats("p = 0.5\nxi = 3\nw = [1.25, -0.000001]\n"),
            "p = 0.5\nxi = 3\nw = [1.25, -0.000001]\n"
        );
        let tiny = format!("p = {}\nw = [-{}, 2.5]\n", 5e-324f64, 1.5e-30f64);
        assert!(tiny.len() > 350, "{tiny}");
        assert_eq!(short_floats(&tiny), "p = 5e-324\nw = [-1.5e-30, 2.5]\n");
        // The exponent form is TOML, and the same number.
        let table: toml::Table = toml::from_str(&short_floats(&tiny)).unwrap();
        assert_eq!(table["p"].as_float().unwrap().to_bits(), 5e-324f64.to_bits());
        assert_eq!(table["w"][0].as_float().unwrap(), -1.5e-30);
        // Strings are left as they are, escaped quotes and all.
        let quoted = format!("name = \"a \\\" {}\"\np = {}\n", 1e-30f64, 1e-30f64);
        assert_eq!(short_floats(&quoted), format!("name = \"a \\\" {}\"\np = 1e-30\n", 1e-30f64));
    }

    #[test]
    fn a_controller_with_the_smallest_numbers_is_written_short_and_read_back_exactly() {
        let string =
            "--nstates 2 --s0 0 --rwm0 5 --brd0 0 --n0 1 --n0x0 0 --c0x0 0 --p0x0 5e-324 --s1 1 --brd1 0 --n1 0";
        let controller = crate::automode::parse(Method::Gianduja, string, Default::default()).unwrap().controller;
        let text = write(&controller);
        assert!(text.contains("p = 5e-324\n") && text.len() < 400, "{text}");
        assert_eq!(parse(&text).unwrap(), controller);
    }
}

//! Human-readable renderings: a plain-text account of a controller and a Graphviz DOT graph.

use std::fmt::Write as _;

use crate::controller::{Behaviour, Body, Condition, Controller, Gate, Transition, shown};
use crate::method::{MessageCounting, Method};

fn message(method: Method, h: u8) -> String {
    match method.message_byte(h) {
        Some(byte) if h > 0 => format!("message {h} (byte {byte})"),
        _ => format!("message {h}"),
    }
}

/// "α = 3", or "α = 3, from rep = 3.98 truncated" when the module truncates the designed value.
fn alpha(key: &str, value: f64) -> String {
    if value.fract() == 0.0 {
        format!("α = {value}")
    } else {
        format!("α = {}, from {key} = {value} truncated", value.trunc())
    }
}

/// One line saying what a behaviour does, with its parameters.
pub fn behaviour(method: Method, b: &Behaviour) -> String {
    let what = match *b {
        Behaviour::Exploration { rwm, .. } => {
            let turn = rwm.saturating_sub(1).max(1);
            format!(
                "exploration: drive straight; after an obstacle in front, turn on the spot for up to {turn} step{}",
                if turn == 1 { "" } else { "s" }
            )
        }
        Behaviour::Stop { .. } => "stop: stand still".to_string(),
        Behaviour::Phototaxis { .. } => "phototaxis: go toward the light, avoiding obstacles".to_string(),
        Behaviour::AntiPhototaxis { .. } => "anti-phototaxis: go away from the light, avoiding obstacles".to_string(),
        Behaviour::Attraction { att, .. } => format!("attraction ({}): go toward neighbours", alpha("att", att)),
        Behaviour::Repulsion { rep, .. } => format!("repulsion ({}): go away from neighbours", alpha("rep", rep)),
        Behaviour::AttractionToMessage { att, message: m } => {
            format!(
                "attraction-to-message ({}): go toward neighbours sending {}",
                alpha("att", att),
                message(method, m)
            )
        }
        Behaviour::RepulsionFromMessage { rep, message: m } => {
            format!(
                "repulsion-from-message ({}): go away from neighbours sending {}",
                alpha("rep", rep),
                message(method, m)
            )
        }
    };
    match b.broadcast() {
        0 => what,
        h => format!("{what}; broadcasts {}", message(method, h)),
    }
}

/// One line saying when a condition fires, with its parameters and gate.
pub fn condition(method: Method, t: &Transition) -> String {
    let when = match t.condition {
        Condition::BlackFloor { p } => format!("black-floor: on black floor, with probability {}", shown(p)),
        Condition::GrayFloor { p } => format!("gray-floor: on gray floor, with probability {}", shown(p)),
        Condition::WhiteFloor { p } => format!("white-floor: on white floor, with probability {}", shown(p)),
        Condition::FixedProbability { p } => format!("fixed-probability: with probability {}", shown(p)),
        Condition::NeighborCount { xi, eta } => {
            format!("neighbor-count: with probability 1/(1+e^({}·({xi}−n))), n = neighbours heard now", shown(eta))
        }
        Condition::InvertedNeighborCount { xi, eta } => {
            format!("inverted-neighbor-count: with probability 1 − 1/(1+e^({}·({xi}−n)))", shown(eta))
        }
        Condition::MessageCount { xi, eta, message: m } => match method.message_counting() {
            MessageCounting::Threshold => {
                format!("message-count: when more than {} recent packets carry {}", shown(eta), message(method, m))
            }
            _ => format!(
                "message-count: with probability 1/(1+e^({}·({xi}−b))), b = recent packets with {}",
                shown(eta),
                message(method, m)
            ),
        },
        Condition::InvertedMessageCount { xi, eta, message: m } => match method.message_counting() {
            MessageCounting::Threshold => {
                format!(
                    "inverted-message-count: when fewer than {} recent packets carry {}",
                    shown(eta),
                    message(method, m)
                )
            }
            _ => format!(
                "inverted-message-count: with probability 1 − 1/(1+e^({}·({xi}−b))), b = recent packets with {}",
                shown(eta),
                message(method, m)
            ),
        },
    };
    match t.gate {
        Gate { message: 0, .. } => when,
        Gate { message: m, threshold } => {
            format!("{when}, only while more than {threshold} recent packets carry {}", message(method, m))
        }
    }
}

/// A multi-line account of the controller: method, states, transitions, what each module does.
pub fn describe(controller: &Controller) -> String {
    let method = controller.method;
    let mut out = String::new();
    match &controller.body {
        Body::Pfsm(pfsm) => {
            let _ = writeln!(out, "{} PFSM ({}), {}", method.paper_name(), method.reference_model(), pfsm.size_text());
            let unreachable = pfsm.unreachable_states();
            for (i, s) in pfsm.states.iter().enumerate() {
                let note = if i == 0 {
                    " (initial)"
                } else if unreachable.contains(&i) {
                    " (unreachable: no transition leads here from state 0, so it never runs)"
                } else {
                    ""
                };
                let _ = writeln!(out, "state {i}{note}: {}", behaviour(method, &s.behaviour));
                if s.transitions.is_empty() {
                    let _ = writeln!(out, "  absorbing: no outgoing transition");
                }
                for t in &s.transitions {
                    let _ = writeln!(out, "  → state {}: {}", t.target, condition(method, t));
                }
            }
        }
        Body::Network(net) => {
            let (inputs, outputs) = (method.network_inputs(), method.network_outputs());
            let _ = writeln!(
                out,
                "{} network, {inputs} inputs → {outputs} outputs (left wheel, right wheel, {} message bits), no hidden layer",
                method.paper_name(),
                method.message_bits()
            );
            if net.floor == crate::FloorInputs::EachSensor {
                let _ = writeln!(
                    out,
                    "ground inputs: each sensor's level, as networks of builds before a1e2b42 were designed (format \
                     version 1; one designed by a build from a1e2b42 to 075f1e1 read the filtered floor: mark it with \
                     `gianduja controller convert --floor filtered`)"
                );
            }
            for (o, row) in net.weights.chunks(inputs).enumerate() {
                let weights: Vec<String> = row.iter().map(|w| format!("{w:+.2}")).collect();
                let _ = writeln!(out, "output {o}: {}", weights.join(" "));
            }
        }
    }
    out
}

fn escape(s: &str) -> String {
    // Labels carry `\n` line breaks on purpose; only quotes need escaping.
    s.replace('"', "\\\"")
}

/// A short label for a state box: `S1: stop` and its parameters on further lines.
pub fn behaviour_label(method: Method, index: usize, b: &Behaviour) -> String {
    let mut lines = vec![format!("S{index}: {}", b.kind().name())];
    for (spec, v) in b.params(method) {
        lines.push(match spec.key {
            crate::Key::Brd if v == 0.0 => continue,
            crate::Key::Brd => format!("sends {}", short_message(method, v as u8)),
            crate::Key::Mes => format!("follows {}", short_message(method, v as u8)),
            key => format!("{} = {}", key.automode(), shown(v)),
        });
    }
    lines.join("\\n")
}

/// A short label for a transition arrow: `white-floor p = 0.5` and its gate.
pub fn condition_label(method: Method, t: &Transition) -> String {
    let params: Vec<String> = t
        .params(method)
        .into_iter()
        .filter(|(spec, _)| !(method.embedded_gate() && matches!(spec.key, crate::Key::M | crate::Key::T)))
        .map(|(spec, v)| match (t.condition.kind().counts_messages(), spec.key) {
            (true, crate::Key::M) => short_message(method, v as u8),
            (_, crate::Key::P) if matches!(spec.domain, crate::Domain::Integer { .. }) => format!("ξ = {v}"),
            (_, crate::Key::W) => format!("η = {}", shown(v)),
            (_, key) => format!("{} = {}", key.automode(), shown(v)),
        })
        .collect();
    let mut label = format!("{} {}", t.condition.kind().name(), params.join(", "));
    if t.gate.message > 0 {
        label.push_str(&format!("\\nif {} > {}", short_message(method, t.gate.message), t.gate.threshold));
    }
    label
}

fn short_message(method: Method, h: u8) -> String {
    match method.message_byte(h) {
        Some(byte) if method.message_bits() > 1 => format!("m{h} ({byte})"),
        _ => format!("m{h}"),
    }
}

/// The PFSM as a Graphviz digraph (states as boxes labelled with their behaviour, arrows with
/// their conditions); `None` for networks.
pub fn dot(controller: &Controller) -> Option<String> {
    let method = controller.method;
    let pfsm = controller.pfsm()?;
    let mut out = String::from(
        "digraph pfsm {\n  rankdir=LR;\n  node [shape=box, style=rounded, fontname=\"Helvetica\"];\n  edge [fontname=\"Helvetica\", fontsize=10];\n",
    );
    for (i, s) in pfsm.states.iter().enumerate() {
        let label = behaviour_label(method, i, &s.behaviour);
        let extra = if i == 0 { ", penwidth=2" } else { "" };
        let _ = writeln!(out, "  s{i} [label=\"{}\"{extra}];", escape(&label));
    }
    for (i, s) in pfsm.states.iter().enumerate() {
        for t in &s.transitions {
            let _ = writeln!(out, "  s{i} -> s{} [label=\"{}\"];", t.target, escape(&condition_label(method, t)));
        }
    }
    out.push_str("}\n");
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameters_read_as_the_modules_use_them() {
        let m = Method::Gianduja;
        let one = behaviour(m, &Behaviour::Exploration { rwm: 2, broadcast: 0 });
        assert!(one.ends_with("for up to 1 step"), "{one}");
        let many = behaviour(m, &Behaviour::Exploration { rwm: 20, broadcast: 0 });
        assert!(many.ends_with("for up to 19 steps"), "{many}");
        // The designed value and the one the module uses, when they differ.
        let r = behaviour(m, &Behaviour::Repulsion { rep: 3.98, broadcast: 0 });
        assert!(r.starts_with("repulsion (α = 3, from rep = 3.98 truncated):"), "{r}");
        let r = behaviour(m, &Behaviour::Repulsion { rep: 3.0, broadcast: 0 });
        assert!(r.starts_with("repulsion (α = 3):"), "{r}");
    }

    #[test]
    fn the_graph_s_labels_show_tiny_numbers_short() {
        // Found by the twenty-third probe: 5e-324 as 330 characters, a drawing 2559 px wide.
        let string =
            "--nstates 2 --s0 0 --rwm0 5 --brd0 0 --n0 1 --n0x0 0 --c0x0 0 --p0x0 5e-324 --s1 1 --brd1 0 --n1 0";
        let c = crate::automode::parse(Method::Gianduja, string, Default::default()).unwrap().controller;
        let dot = dot(&c).unwrap();
        assert!(dot.contains("p = 5e-324") && dot.len() < 600, "{dot}");
    }
}

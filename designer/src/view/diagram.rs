//! Controllers as pictures and prose: a PFSM drawn as an SVG state diagram (our own layout, no
//! Graphviz needed), a network as a heat map of its weights, and a plain-language account of
//! what a PFSM's messages mean: who sends them and who reacts.

use std::fmt::Write as _;

use fsm_format::describe::{behaviour_label, condition_label};
use fsm_format::{Behaviour, Body, Condition, Controller, FloorInputs, Method, Network};

/// `s` as XML/HTML text or attribute value.
pub(crate) fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

const BOX_W: f64 = 210.0;
const LINE_H: f64 = 17.0;

/// The controller as a standalone SVG document.
pub fn svg(controller: &Controller) -> String {
    svg_with_ids(controller, "arrow")
}

/// [`svg`], its arrowhead marker named `marker_id`: SVGs inlined in one HTML page need ids of
/// their own.
pub fn svg_with_ids(controller: &Controller, marker_id: &str) -> String {
    match &controller.body {
        Body::Pfsm(_) => pfsm_svg(controller, marker_id),
        Body::Network(n) => network_svg(controller.method, n),
    }
}

/// Whether an SVG's first bytes are of a drawing of this module (its own layout, whose fonts
/// no other drawing names so): what `controller show --svg` and a report may replace.
pub fn is_own_drawing(head: &[u8]) -> bool {
    const OWN_LAYOUT: &[u8] = b"font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\"";
    head.starts_with(b"<svg xmlns=") && head.windows(OWN_LAYOUT.len()).any(|w| w == OWN_LAYOUT)
}

/// Wide enough for the footnote under a one-state machine.
const MIN_WIDTH: f64 = 700.0;
/// Width of a character of the 13 px font, an upper estimate, for sizing boxes around text.
const CHAR_W: f64 = 7.4;

/// An axis-aligned rectangle: left, top, width, height.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Rect {
    x: f64,
    y: f64,
    w: f64,
    h: f64,
}

impl Rect {
    fn centred(cx: f64, cy: f64, w: f64, h: f64) -> Rect {
        Rect { x: cx - w / 2.0, y: cy - h / 2.0, w, h }
    }

    fn centre(&self) -> (f64, f64) {
        (self.x + self.w / 2.0, self.y + self.h / 2.0)
    }

    /// How far the two overlap along x and along y (both positive when they overlap).
    fn overlap(&self, o: &Rect) -> (f64, f64) {
        ((self.x + self.w).min(o.x + o.w) - self.x.max(o.x), (self.y + self.h).min(o.y + o.h) - self.y.max(o.y))
    }

    #[cfg(test)]
    fn intersects(&self, o: &Rect) -> bool {
        let (ox, oy) = self.overlap(o);
        ox > 0.0 && oy > 0.0
    }
}

/// A state's box and its text lines (the first is the title).
#[derive(Debug, Clone)]
pub(crate) struct StateBox {
    rect: Rect,
    lines: Vec<String>,
    initial: bool,
    broadcasts: bool,
}

/// A transition: its curve (start, control point, end) and its label's box and lines.
#[derive(Debug, Clone)]
pub(crate) struct Edge {
    curve: [(f64, f64); 3],
    label: Rect,
    lines: Vec<String>,
}

/// Where everything of a PFSM diagram goes, computed apart from drawing it.
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    width: f64,
    height: f64,
    states: Vec<StateBox>,
    edges: Vec<Edge>,
    method: Method,
}

fn text_box(lines: &[String]) -> (f64, f64) {
    let w = lines.iter().map(|l| l.chars().count()).max().unwrap_or(0) as f64 * CHAR_W + 8.0;
    (w, LINE_H * lines.len() as f64 + 4.0)
}

/// Lays a PFSM out: one state in the middle, two in a row (S0 on the left), more on a circle
/// clockwise from the top; edges curved to the left of their direction, more for each parallel
/// one; then labels pushed apart until no label overlaps another label or a state box.
pub(crate) fn layout(c: &Controller) -> Layout {
    let method = c.method;
    let pfsm = c.pfsm().expect("a PFSM");
    let n = pfsm.states.len();
    let lines: Vec<Vec<String>> = pfsm
        .states
        .iter()
        .enumerate()
        .map(|(i, s)| behaviour_label(method, i, &s.behaviour).split("\\n").map(String::from).collect())
        .collect();
    // Every box as wide as its longest line needs (a title never runs past its box).
    let box_w = lines.iter().map(|l| text_box(l).0 + 16.0).fold(BOX_W, f64::max);
    let radius = match n {
        0 | 1 => 0.0,
        2 => 240.0,
        _ => 270.0,
    } * (box_w / BOX_W).max(1.0);
    let width = (2.0 * radius + box_w + 240.0).max(MIN_WIDTH);
    let height = if n == 2 { 2.0 * radius } else { 2.0 * radius + 200.0 };
    let (cx, cy) = (width / 2.0, height / 2.0);
    let centre = |i: usize| -> (f64, f64) {
        match n {
            0 | 1 => (cx, cy),
            2 => (if i == 0 { cx - radius } else { cx + radius }, cy),
            _ => {
                let a = -std::f64::consts::FRAC_PI_2 + std::f64::consts::TAU * i as f64 / n as f64;
                (cx + radius * a.cos(), cy + radius * a.sin())
            }
        }
    };
    let states: Vec<StateBox> = lines
        .into_iter()
        .enumerate()
        .map(|(i, lines)| {
            let (x, y) = centre(i);
            let h = 14.0 + LINE_H * lines.len() as f64;
            StateBox {
                rect: Rect::centred(x, y, box_w, h),
                lines,
                initial: i == 0,
                broadcasts: pfsm.states[i].behaviour.broadcast() > 0,
            }
        })
        .collect();
    let mut edges = Vec::new();
    let mut pairs: Vec<(usize, usize)> = Vec::new();
    for (i, s) in pfsm.states.iter().enumerate() {
        let mut seen: Vec<(u8, usize)> = Vec::new();
        for t in &s.transitions {
            let k = match seen.iter_mut().find(|(target, _)| *target == t.target) {
                Some(e) => {
                    e.1 += 1;
                    e.1 - 1
                }
                None => {
                    seen.push((t.target, 1));
                    0
                }
            };
            let j = usize::from(t.target);
            let ((x1, y1), (x2, y2)) = (centre(i), centre(j));
            let (dx, dy) = (x2 - x1, y2 - y1);
            let len = dx.hypot(dy).max(1.0);
            let (ux, uy) = (dx / len, dy / len);
            let bend = 40.0 + 45.0 * k as f64;
            let (mx, my) = ((x1 + x2) / 2.0 - uy * bend, (y1 + y2) / 2.0 + ux * bend);
            let clip = |x: f64, y: f64, towards: (f64, f64), r: &Rect| {
                // Leave the box around (x, y) in the direction of `towards`.
                let (vx, vy) = (towards.0 - x, towards.1 - y);
                let s = (r.w / 2.0 / vx.abs().max(1e-9)).min(r.h / 2.0 / vy.abs().max(1e-9)).min(1.0);
                (x + vx * s, y + vy * s)
            };
            let start = clip(x1, y1, (mx, my), &states[i].rect);
            let end = clip(x2, y2, (mx, my), &states[j].rect);
            let lines: Vec<String> = condition_label(method, t).split("\\n").map(String::from).collect();
            edges.push(Edge { curve: [start, (mx, my), end], label: Rect { x: 0.0, y: 0.0, w: 0.0, h: 0.0 }, lines });
            pairs.push((i.min(j), i.max(j)));
        }
    }
    // Labels of the edges between one pair of states (either way) start spread along their
    // curves, from the lower-numbered state.
    for e in 0..edges.len() {
        let siblings: Vec<usize> = (0..edges.len()).filter(|&m| pairs[m] == pairs[e]).collect();
        let rank = siblings.iter().position(|&m| m == e).unwrap_or(0) as f64;
        let spread = (rank - (siblings.len() as f64 - 1.0) / 2.0) * 0.16;
        let [(sx, sy), (mx, my), (ex, ey)] = edges[e].curve;
        let forward = sx <= ex || pairs[e].0 == pairs[e].1;
        let t = (0.5 + if forward { spread } else { -spread }).clamp(0.15, 0.85);
        let point = |a: f64, b: f64, c: f64| (1.0 - t) * (1.0 - t) * a + 2.0 * (1.0 - t) * t * b + t * t * c;
        let (w, h) = text_box(&edges[e].lines);
        edges[e].label = Rect::centred(point(sx, mx, ex), point(sy, my, ey), w, h);
    }
    let mut l = Layout { width, height, states, edges, method };
    separate_labels(&mut l);
    l
}

/// Pushes labels apart (and off state boxes) along the axis of least overlap, a few pixels at a
/// time, then grows the canvas to hold them all.
fn separate_labels(l: &mut Layout) {
    const GAP: f64 = 2.0;
    for _ in 0..500 {
        let mut moved = false;
        for a in 0..l.edges.len() {
            let mut push = (0.0, 0.0);
            let mut away = |from: &Rect, weight: f64| {
                let me = l.edges[a].label;
                let (ox, oy) = me.overlap(from);
                if ox > -GAP && oy > -GAP {
                    let ((ax, ay), (bx, by)) = (me.centre(), from.centre());
                    if ox + GAP < oy + GAP {
                        push.0 += weight * (ox + GAP) * if ax < bx { -1.0 } else { 1.0 };
                    } else {
                        push.1 += weight * (oy + GAP) * if ay < by || (ay == by && a % 2 == 0) { -1.0 } else { 1.0 };
                    }
                }
            };
            for b in 0..l.edges.len() {
                if b != a {
                    away(&l.edges[b].label, 0.5);
                }
            }
            for s in &l.states {
                away(&s.rect, 1.0);
            }
            if push != (0.0, 0.0) {
                l.edges[a].label.x += push.0;
                l.edges[a].label.y += push.1;
                moved = true;
            }
        }
        if !moved {
            break;
        }
    }
    // Everything inside the canvas, with a margin, and room for the footnote.
    let (min_x, min_y) = l
        .edges
        .iter()
        .map(|e| (e.label.x, e.label.y))
        .fold((0.0f64, 0.0f64), |(a, b), (x, y)| (a.min(x - 10.0), b.min(y - 10.0)));
    let (dx, dy) = (-min_x, -min_y);
    if dx > 0.0 || dy > 0.0 {
        for s in &mut l.states {
            s.rect.x += dx;
            s.rect.y += dy;
        }
        for e in &mut l.edges {
            e.label.x += dx;
            e.label.y += dy;
            for p in &mut e.curve {
                p.0 += dx;
                p.1 += dy;
            }
        }
    }
    let right = l.edges.iter().map(|e| e.label.x + e.label.w + 10.0).fold(l.width + dx, f64::max);
    let bottom = l.edges.iter().map(|e| e.label.y + e.label.h + 30.0).fold(l.height + dy, f64::max);
    l.width = right;
    l.height = bottom;
}

/// Draws a laid-out PFSM: edges first, then the boxes over them, then every label on top.
fn render(l: &Layout, marker_id: &str) -> String {
    let (width, height) = (l.width, l.height);
    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.0} {height:.0}" font-family="DejaVu Sans, Helvetica, Arial, sans-serif" font-size="13">"#
    );
    let _ = writeln!(
        out,
        r##"<defs><marker id="{marker_id}" viewBox="0 0 10 10" refX="10" refY="5" markerWidth="8" markerHeight="8" orient="auto-start-reverse"><path d="M 0 0 L 10 5 L 0 10 z" fill="#333"/></marker></defs>"##
    );
    let _ = writeln!(out, r#"<rect width="100%" height="100%" fill="white"/>"#);
    for e in &l.edges {
        let [(sx, sy), (mx, my), (ex, ey)] = e.curve;
        let _ = writeln!(
            out,
            r##"<path d="M {sx:.1} {sy:.1} Q {mx:.1} {my:.1} {ex:.1} {ey:.1}" fill="none" stroke="#333" stroke-width="1.6" marker-end="url(#{marker_id})"/>"##
        );
    }
    for s in &l.states {
        let r = s.rect;
        let stroke = if s.initial { 3.0 } else { 1.5 };
        let fill = if s.broadcasts { "#fff2cc" } else { "#eef3f8" };
        let _ = writeln!(
            out,
            r##"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" rx="12" fill="{fill}" stroke="#222" stroke-width="{stroke}"/>"##,
            r.x, r.y, r.w, r.h
        );
        let (x, _) = r.centre();
        for (line, text) in s.lines.iter().enumerate() {
            let weight = if line == 0 { "bold" } else { "normal" };
            let _ = writeln!(
                out,
                r#"<text x="{x:.1}" y="{:.1}" text-anchor="middle" font-weight="{weight}">{}</text>"#,
                r.y + 20.0 + LINE_H * line as f64,
                escape(text)
            );
        }
    }
    for e in &l.edges {
        let r = e.label;
        let _ = writeln!(
            out,
            r##"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" rx="3" fill="white" fill-opacity="0.9"/>"##,
            r.x, r.y, r.w, r.h
        );
        let (x, _) = r.centre();
        for (line, text) in e.lines.iter().enumerate() {
            let _ = writeln!(
                out,
                r##"<text x="{x:.1}" y="{:.1}" text-anchor="middle" fill="#104080">{}</text>"##,
                r.y + 13.0 + LINE_H * line as f64,
                escape(text)
            );
        }
    }
    let _ = writeln!(
        out,
        r##"<text x="10" y="{:.0}" fill="#555">{} PFSM; initial state S0 has the thick border; states that broadcast are yellow.</text>"##,
        height - 10.0,
        l.method.paper_name()
    );
    out.push_str("</svg>\n");
    out
}

fn pfsm_svg(c: &Controller, marker_id: &str) -> String {
    render(&layout(c), marker_id)
}

/// Input names of an EvoCom network that reads the floor as `floor`, in order (the runtime's,
/// which computes them).
pub fn network_inputs(method: Method, floor: FloorInputs) -> Vec<String> {
    runtime::network::input_names(method, floor)
}

fn network_svg(method: Method, network: &Network) -> String {
    let (weights, inputs) = (&network.weights, network_inputs(method, network.floor));
    let outputs: Vec<String> = ["left wheel".to_string(), "right wheel".to_string()]
        .into_iter()
        .chain((0..method.message_bits()).map(|p| format!("bit {p}")))
        .collect();
    let (cell, left, top) = (22.0, 110.0, 90.0);
    let width = left + cell * inputs.len() as f64 + 30.0;
    let height = top + cell * outputs.len() as f64 + 70.0;
    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.0} {height:.0}" font-family="DejaVu Sans, Helvetica, Arial, sans-serif" font-size="11"><rect width="100%" height="100%" fill="white"/>"#
    );
    for (j, name) in inputs.iter().enumerate() {
        let x = left + cell * (j as f64 + 0.5);
        let _ = writeln!(
            out,
            r#"<text transform="translate({x:.1},{:.1}) rotate(-60)">{}</text>"#,
            top - 6.0,
            escape(name)
        );
    }
    for (o, name) in outputs.iter().enumerate() {
        let y = top + cell * (o as f64 + 0.65);
        let _ = writeln!(out, r#"<text x="{:.1}" y="{y:.1}" text-anchor="end">{}</text>"#, left - 8.0, escape(name));
        for j in 0..inputs.len() {
            let w = weights[o * inputs.len() + j];
            // Blue for negative, red for positive, intensity |w| / 5.
            let a = (w.abs() / 5.0).min(1.0);
            let (r, g, b) = if w >= 0.0 {
                (255.0, 255.0 * (1.0 - a), 255.0 * (1.0 - a))
            } else {
                (255.0 * (1.0 - a), 255.0 * (1.0 - a), 255.0)
            };
            let _ = writeln!(
                out,
                r##"<rect x="{:.1}" y="{:.1}" width="{cell}" height="{cell}" fill="rgb({r:.0},{g:.0},{b:.0})" stroke="#ccc"><title>{} → {}: {w:.3}</title></rect>"##,
                left + cell * j as f64,
                top + cell * o as f64,
                escape(&inputs[j]),
                escape(name)
            );
        }
    }
    let _ = writeln!(
        out,
        r##"<text x="10" y="{:.0}" fill="#555">{} network weights: red positive, blue negative, full colour at ±5.</text>"##,
        height - 14.0,
        method.paper_name()
    );
    out.push_str("</svg>\n");
    out
}

fn message_name(method: Method, h: u8) -> String {
    match method.message_byte(h) {
        Some(b) if h > 0 => format!("message {h} (byte {b})"),
        _ => format!("message {h}"),
    }
}

/// A plain-language account of a controller's messages. For a PFSM: in which states each is
/// sent, which transitions react to it and which behaviours follow or flee its senders. For a
/// network: how much of its weight rests on what it hears, per output.
pub fn message_account(c: &Controller) -> Vec<String> {
    let method = c.method;
    if method.max_message() == 0 {
        return vec![format!("{} robots do not communicate.", method.paper_name())];
    }
    let pfsm = match &c.body {
        Body::Pfsm(p) => p,
        Body::Network(n) => return network_account(method, n),
    };
    let name = |i: usize| format!("S{i} ({})", pfsm.states[i].behaviour.kind().name());
    let mut lines = Vec::new();
    for h in 1..=method.max_message() {
        let senders: Vec<String> = pfsm
            .states
            .iter()
            .enumerate()
            .filter(|(_, s)| s.behaviour.broadcast() == h)
            .map(|(i, _)| name(i))
            .collect();
        let mut reactions = Vec::new();
        for (i, s) in pfsm.states.iter().enumerate() {
            match s.behaviour {
                Behaviour::AttractionToMessage { message, .. } if message == h => {
                    reactions.push(format!("robots in {} move toward its senders", name(i)))
                }
                Behaviour::RepulsionFromMessage { message, .. } if message == h => {
                    reactions.push(format!("robots in {} move away from its senders", name(i)))
                }
                _ => {}
            }
            for t in &s.transitions {
                let to = name(usize::from(t.target));
                match t.condition {
                    Condition::MessageCount { message, .. } if message == h => {
                        reactions.push(format!("robots in {} switch to {to} when many send it", name(i)))
                    }
                    Condition::InvertedMessageCount { message, .. } if message == h => {
                        reactions.push(format!("robots in {} switch to {to} when few send it", name(i)))
                    }
                    _ => {}
                }
                if t.gate.message == h {
                    reactions.push(format!(
                        "robots in {} may switch to {to} ({}) only while hearing it more than {} times",
                        name(i),
                        t.condition.kind().name(),
                        t.gate.threshold
                    ));
                }
            }
        }
        if senders.is_empty() && reactions.is_empty() {
            continue;
        }
        let sent = if senders.is_empty() {
            "is sent by no state (only a beacon could send it)".to_string()
        } else {
            format!("is sent in {}", senders.join(", "))
        };
        let heard = if reactions.is_empty() {
            "; no module reacts to it".to_string()
        } else {
            format!("; {}", reactions.join("; "))
        };
        let mut line = format!("{} {sent}{heard}.", capitalise(&message_name(method, h)));
        if !senders.is_empty() && !reactions.is_empty() {
            let _ = write!(
                line,
                " For a sender it means \"I am in {}\"; for a receiver, a cue to change what it does.",
                senders.join(" or ")
            );
        }
        lines.push(line);
    }
    if lines.is_empty() {
        lines.push("No state sends a message and no module listens for one: these robots do not communicate.".into());
    }
    lines
}

/// For each output of a network, the share of its weight magnitude (bias excluded) on the inputs
/// that come from messages (z(γ) and the Γ projections): 0 % means the output ignores messages.
fn network_account(method: Method, network: &Network) -> Vec<String> {
    let (weights, inputs) = (&network.weights, network_inputs(method, network.floor));
    let heard = |name: &str| name.starts_with("z(γ") || name.starts_with('Γ');
    let outputs: Vec<String> = ["the left wheel".to_string(), "the right wheel".to_string()]
        .into_iter()
        .chain((0..method.message_bits()).map(|p| format!("message bit {p}")))
        .collect();
    let shares: Vec<String> = outputs
        .iter()
        .enumerate()
        .map(|(o, name)| {
            let row = &weights[o * inputs.len()..(o + 1) * inputs.len()];
            let (mut from_messages, mut total) = (0.0, 0.0);
            for (w, input) in row.iter().zip(&inputs).filter(|(_, i)| i.as_str() != "bias") {
                total += w.abs();
                if heard(input) {
                    from_messages += w.abs();
                }
            }
            let share = if total > 0.0 { 100.0 * from_messages / total } else { 0.0 };
            format!("{name} {share:.0} %")
        })
        .collect();
    let bits = method.message_bits();
    vec![format!(
        "A network sends message h = Σ 2^p over the bits p whose output exceeds 0.5 ({bits} bit{}). \
         Share of each output's weight on what the robot hears (the {} message inputs of {}): {}.",
        if bits == 1 { "" } else { "s" },
        inputs.iter().filter(|i| heard(i)).count(),
        inputs.len() - 1,
        shares.join(", ")
    )]
}

fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    c.next().map(|f| f.to_uppercase().collect::<String>() + c.as_str()).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;
    use fsm_format::automode;

    fn parse(method: Method, s: &str) -> Controller {
        automode::parse(method, s, Default::default()).unwrap().controller
    }

    #[test]
    fn the_account_names_senders_and_reactions() {
        let c = parse(
            Method::Gianduja,
            "--nstates 3 --s0 0 --rwm0 7 --brd0 0 --n0 2 --n0x0 0 --c0x0 2 --p0x0 0.9 --n0x1 1 --c0x1 6 --p0x1 3 --w0x1 5 --s1 1 --brd1 85 --s2 6 --att2 3",
        );
        let lines = message_account(&c);
        assert_eq!(lines.len(), 1);
        assert!(lines[0].starts_with("Message 1 (byte 85) is sent in S1 (stop)"), "{}", lines[0]);
        assert!(lines[0].contains("robots in S0 (exploration) switch to S2 (attraction-to-message) when many send it"));
        assert!(lines[0].contains("robots in S2 (attraction-to-message) move toward its senders"));
        assert_eq!(
            message_account(&parse(Method::Chocolate, "--nstates 1 --s0 1")),
            ["Chocolate robots do not communicate."]
        );
        let silent = message_account(&parse(Method::Gianduja, "--nstates 1 --s0 1 --brd0 0"));
        assert!(silent[0].starts_with("No state sends a message"), "{silent:?}");
        // A network whose left wheel listens only to messages, the rest to nothing but light.
        let mut n = fsm_format::Network::zeros(Method::EvoCom);
        let inputs = network_inputs(Method::EvoCom, FloorInputs::Filtered);
        let at = |o: usize, name: &str| o * inputs.len() + inputs.iter().position(|i| i == name).unwrap();
        n.weights[at(0, "z(γ0)")] = 2.0;
        n.weights[at(1, "light3")] = 1.0;
        n.weights[at(2, "Γ0·45°")] = 1.0;
        n.weights[at(2, "prox0")] = -3.0;
        let net = message_account(&Controller { method: Method::EvoCom, body: Body::Network(n) });
        assert!(net[0].contains("the left wheel 100 %, the right wheel 0 %, message bit 0 25 %"), "{net:?}");
    }

    #[test]
    fn labels_overlap_neither_each_other_nor_the_states_and_titles_fit() {
        // Four states, every pair joined both ways, long labels: the crowded case.
        let s = "--nstates 4 --s0 0 --rwm0 64 --brd0 0 --n0 4 --n0x0 2 --c0x0 5 --p0x0 0.73 --n0x1 2 --c0x1 4 --p0x1 6 --w0x1 17.76 \
                 --n0x2 1 --c0x2 6 --p0x2 3 --w0x2 15.01 --n0x3 0 --c0x3 4 --p0x3 4 --w0x3 12.15 --s1 7 --rep1 3.98 --mes1 85 --n1 3 \
                 --n1x0 1 --c1x0 3 --p1x0 7 --w1x0 7.36 --n1x1 2 --c1x1 3 --p1x1 6 --w1x1 18.96 --n1x2 0 --c1x2 5 --p1x2 0.62 \
                 --s2 1 --brd2 85 --n2 2 --n2x0 1 --c2x0 0 --p2x0 0.66 --n2x1 0 --c2x1 1 --p2x1 0.5 --s3 0 --rwm3 8 --brd3 0 \
                 --n3 3 --n3x0 1 --c3x0 2 --p3x0 0.93 --n3x1 0 --c3x1 7 --p3x1 5 --w3x1 18.03 --n3x2 2 --c3x2 5 --p3x2 0.43";
        for controller in [
            parse(Method::Gianduja, s),
            parse(
                Method::Gianduja,
                "--nstates 2 --s0 0 --rwm0 5 --brd0 0 --n0 4 --n0x0 0 --c0x0 5 --p0x0 0.1 --n0x1 0 --c0x1 5 --p0x1 0.2 --n0x2 0 --c0x2 2 --p0x2 0.3 --n0x3 0 --c0x3 0 --p0x3 0.4 --s1 1 --brd1 85 --n1 2 --n1x0 0 --c1x0 5 --p1x0 0.5 --n1x1 0 --c1x1 6 --p1x1 2 --w1x1 3",
            ),
        ] {
            let l = layout(&controller);
            for (a, ea) in l.edges.iter().enumerate() {
                for eb in &l.edges[a + 1..] {
                    assert!(!ea.label.intersects(&eb.label), "{:?} and {:?} overlap", ea.lines, eb.lines);
                }
                for s in &l.states {
                    assert!(!ea.label.intersects(&s.rect), "{:?} is on {:?}", ea.lines, s.lines[0]);
                }
                let r = ea.label;
                assert!(
                    r.x >= 0.0 && r.y >= 0.0 && r.x + r.w <= l.width && r.y + r.h <= l.height,
                    "{:?} off the canvas",
                    ea.lines
                );
            }
            for s in &l.states {
                for line in &s.lines {
                    assert!(line.chars().count() as f64 * CHAR_W <= s.rect.w, "{line} runs past its box");
                }
            }
        }
    }

    #[test]
    fn diagrams_are_svg_with_every_state_and_edge() {
        let c = parse(
            Method::Gianduja2E,
            "--nstates 2 --s0 2 --brd0 0 --n0 2 --n0x0 0 --c0x0 1 --p0x0 0.21 --m0x0 10 --t0x0 0 --n0x1 0 --c0x1 5 --p0x1 0.5 --m0x1 0 --t0x1 0 --s1 1 --brd1 160 --n1 1 --n1x0 0 --c1x0 5 --p1x0 0.55 --m1x0 170 --t1x0 7",
        );
        let s = svg(&c);
        assert!(s.starts_with("<svg") && s.trim_end().ends_with("</svg>"));
        assert_eq!(s.matches("marker-end").count(), 3);
        assert!(s.contains("S0: phototaxis") && s.contains("S1: stop") && s.contains("sends m2 (160)"));
        let net =
            Controller { method: Method::EvoCom2, body: Body::Network(fsm_format::Network::zeros(Method::EvoCom2)) };
        let s = svg(&net);
        assert_eq!(s.matches("<rect x=").count(), 35 * 4);
        assert_eq!(network_inputs(Method::EvoCom3, FloorInputs::Filtered).len(), 40);
    }
}

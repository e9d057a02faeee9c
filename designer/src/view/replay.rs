//! Replays of traces: a self-contained HTML page that animates a run, and PNG frames of the same
//! drawing.
//!
//! Both draw from one [`View`] (world metres to pixels) and one palette, and both paint the floor
//! with the simulator's own [`sim_hal::Mission::floor_level`] (the trace carries its mission
//! file), so what the page shows is where the simulator put things. The page embeds the floor
//! as a PNG and the poses as integers (millimetres, milliradians); it needs no network and opens
//! a 20-robot, 1200-tick trace in well under a second.
//!
//! Robots are discs coloured by their current behaviour (networks: one colour), with a heading
//! tick; a coloured ring marks a robot while it broadcasts, one colour per message. The page
//! honours `#tick=N`: it opens paused at tick N (1 = the first step).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use fsm_format::{BehaviourKind, Method};
use nalgebra::Vector2;
use plotters::prelude::*;
use serde::Serialize;
use serde_json::Value;
use sim_hal::Mission;
use sim_hal::mission::Variant;

use crate::experiment::plots::{png_bytes, register_font};
use crate::view::trace::TRACE_VERSION;

/// One robot in one step.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotAt {
    /// Position, m.
    pub x: f64,
    /// Position, m.
    pub y: f64,
    /// Heading, rad.
    pub heading: f64,
    /// The behaviour it runs (None for networks).
    pub behaviour: Option<BehaviourKind>,
    /// The byte it broadcasts (0: none).
    pub byte: u8,
}

/// One step of a trace.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// The tick (from 1).
    pub tick: u32,
    /// The objective so far.
    pub score: f64,
    /// Every robot, in id order.
    pub robots: Vec<RobotAt>,
    /// The beacon: position and byte on air.
    pub beacon: Option<(f64, f64, u8)>,
}

/// A trace, read.
#[derive(Debug, Clone)]
pub struct Trace {
    /// The mission, from the trace's own copy of its file.
    pub mission: Mission,
    /// Which case of it the run was.
    pub case: usize,
    /// The controller's method.
    pub method: Option<Method>,
    /// The header, as written.
    pub header: Value,
    /// The steps.
    pub steps: Vec<Step>,
}

/// The largest position (m) or heading (rad) a trace may hold: larger ones are not a run.
const MAX_COORDINATE_M: f64 = 10_000.0;

/// The tick of a trace's step `v`.
fn tick_of(v: &Value) -> Result<u32> {
    match &v["tick"] {
        Value::Null => bail!("no tick"),
        t => t
            .as_u64()
            .and_then(|t| u32::try_from(t).ok())
            .with_context(|| format!("tick {t} is not a step number (a whole number below 2³²)")),
    }
}

/// Reads a trace written by `gianduja evaluate --trace` (`origin` names it in errors). Every
/// step must follow the one before (tick + 1) with the same robots and the same beacon presence,
/// so that a step's index and its tick agree in the page and in the frames; the steps have as
/// many robots as the header's `robots` says, when it says, and the swarm size, the length and
/// the beacon of the trace's own mission.
pub fn read(text: &str, origin: &str) -> Result<Trace> {
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    let Some((h, first)) = lines.next() else { bail!("{origin}: empty trace") };
    let header_at = format!("{origin}, line {}", h + 1);
    let (header, mission, case, method) = read_header(first, origin, h + 1)?;
    // Held in memory and drawn whole: no longer than a trace may be written (found by the
    // fifteenth probe: a hand-lengthened trace of 14 million poses took 3.3 GB).
    crate::view::trace::check_length(&mission).with_context(|| format!("{origin}: its mission"))?;
    let mut steps: Vec<Step> = Vec::new();
    let mut line_of = Vec::new();
    // A step's line holds its robots' poses (and the beacon's): one far longer is no step of this
    // mission, and is refused before it is parsed whole.
    let longest = (mission.robots + 2) * MAX_POSE_CHARS;
    for (n, line) in lines {
        if steps.len() > mission.steps as usize {
            bail!("{origin}, line {}: more steps than its mission's {} (and the starting poses)", n + 1, mission.steps);
        }
        if line.len() > longest {
            bail!(
                "{origin}, line {}: {} bytes, more than a step of {} robots takes ({longest} at most)",
                n + 1,
                line.len(),
                mission.robots
            );
        }
        steps.push(read_step(line, &format!("{origin}, line {}", n + 1))?);
        line_of.push(n + 1);
    }
    if steps.is_empty() {
        bail!("{origin}: the trace has a header but no steps");
    }
    match &header["robots"] {
        Value::Null => {}
        declared => {
            let Some(declared) = declared.as_u64() else {
                bail!("{header_at}: the header's robots is {declared}, not a count");
            };
            if steps[0].robots.len() as u64 != declared {
                bail!("{origin}, line {}: {} robots, the header says {declared}", line_of[0], steps[0].robots.len());
            }
        }
    }
    match &header["steps"] {
        Value::Null => {}
        declared => {
            // The starting poses, where a trace gives them (tick 0), are no step of the run
            // (found by the thirteenth session's review: such a trace was refused whole).
            let run_steps = steps.len() as u64 - u64::from(steps[0].tick == 0);
            match declared.as_u64().filter(|&n| n <= u64::from(sim_hal::mission::MAX_STEPS)) {
                None => bail!("{header_at}: the header's steps is {declared}, not a mission's length"),
                Some(n) if run_steps > n => {
                    bail!("{origin}: {run_steps} steps, more than the {n} the header says")
                }
                // A run stopped early (or a file cut short) can still be watched, but not unawares.
                Some(n) if run_steps < n => tracing::warn!(
                    "{origin} holds {run_steps} of the {n} steps its header says: the run was stopped early, or the \
                     file cut short"
                ),
                Some(_) => {}
            }
        }
    }
    agrees_with_mission(&header, &steps, &mission).map_err(|e| anyhow::anyhow!("{origin}: {e}"))?;
    let trace = Trace { mission, case, method, header, steps };
    trace.check().map_err(|(k, e)| anyhow::anyhow!("{origin}, line {}: {e}", line_of[k]))?;
    within_mission(&trace.steps, &trace.mission).map_err(|e| anyhow::anyhow!("{origin}: {e}"))?;
    Ok(trace)
}

/// Whether the steps, one after the other, run from the first (tick 1, or 0 for the start) to
/// at most the mission's last (found by the seventeenth probe: ticks of 4·10⁹ were drawn).
fn within_mission(steps: &[Step], mission: &Mission) -> Result<(), String> {
    let (Some(first), Some(last)) = (steps.first(), steps.last()) else { return Ok(()) };
    if first.tick > 1 {
        return Err(format!("the first step is tick {}: a trace begins at its run's first step", first.tick));
    }
    if last.tick > mission.steps {
        return Err(format!(
            "the last step is tick {}, its mission `{}` lasts {}",
            last.tick, mission.name, mission.steps
        ));
    }
    Ok(())
}

/// The most bytes one robot's pose may take in a trace's step line, with room to spare (a pose
/// is written in about 60).
const MAX_POSE_CHARS: usize = 512;

/// A trace's header, line `number` of `origin`: the header itself, the trace's own copy of its
/// mission, the index of its case, and the controller's method where it names one.
fn read_header(line: &str, origin: &str, number: usize) -> Result<(Value, Mission, usize, Option<Method>)> {
    let header: Value = serde_json::from_str(line).with_context(|| format!("{origin}, line {number}: not JSON"))?;
    if header["format"] != "gianduja-trace" {
        bail!("{origin}: not a gianduja trace (line {number} has no \"format\": \"gianduja-trace\")");
    }
    if header["version"].as_u64() != Some(u64::from(TRACE_VERSION)) {
        bail!("{origin}: trace version {} is not one this gianduja reads ({TRACE_VERSION})", header["version"]);
    }
    let name = header["mission"]["name"].as_str().unwrap_or("");
    let source = header["mission"]["toml"].as_str().with_context(|| format!("{origin}: the header has no mission"))?;
    let mission = Mission::parse(source, &format!("{origin} (its mission)"), Variant::of(name).1)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let case_name = header["case"].as_str().unwrap_or("");
    let Some(case) = mission.case_index(case_name) else {
        bail!("{origin}: the header's case {} is not one of the mission's", header["case"]);
    };
    let method = match header["controller"]["method"].as_str() {
        Some(m) => Some(m.parse::<Method>().map_err(|e| anyhow::anyhow!("{origin}: the header's method: {e}"))?),
        None => None,
    };
    Ok((header, mission, case, method))
}

/// One step's line of a trace (`at` names it in errors): its tick, score, robots and beacon.
fn read_step(line: &str, at: &str) -> Result<Step> {
    let v: Value = serde_json::from_str(line).with_context(|| at.to_string())?;
    let num = |v: &Value| v.as_f64().with_context(|| format!("{at}: {v} is not a number"));
    // Positions and headings go into the page as millimetres and milliradians in 32 bits.
    let coordinate = |v: &Value| {
        let x = num(v)?;
        if !x.is_finite() || x.abs() > MAX_COORDINATE_M {
            bail!("{at}: {v} is not a position or heading (at most {MAX_COORDINATE_M} in size)");
        }
        Ok(x)
    };
    // A network's robots have none; a PFSM's one of the behaviour modules.
    let behaviour = |v: &Value| match v {
        Value::Null => Ok(None),
        Value::String(name) if let Some(kind) = BehaviourKind::from_name(name) => Ok(Some(kind)),
        v => bail!("{at}: {v} is not a behaviour (one of the modules' names, or null for a network)"),
    };
    let byte = |v: &Value| match v {
        Value::Null => Ok(0),
        v => v.as_u64().and_then(|b| u8::try_from(b).ok()).with_context(|| format!("{at}: {v} is not a byte")),
    };
    let robots = v["robots"]
        .as_array()
        .with_context(|| format!("{at}: no \"robots\" array"))?
        .iter()
        .map(|r| {
            if r.as_array().is_none_or(|r| r.len() != 6) {
                bail!("{at}: a robot is {r}, not [x, y, heading, state, behaviour, byte]");
            }
            Ok(RobotAt {
                x: coordinate(&r[0])?,
                y: coordinate(&r[1])?,
                heading: coordinate(&r[2])?,
                behaviour: behaviour(&r[4])?,
                byte: byte(&r[5])?,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let beacon = match &v["beacon"] {
        Value::Array(b) if b.len() == 3 => Some((coordinate(&b[0])?, coordinate(&b[1])?, byte(&b[2])?)),
        Value::Array(_) => bail!("{at}: the beacon is {}, not [x, y, byte]", v["beacon"]),
        _ => None,
    };
    let tick = tick_of(&v).with_context(|| at.to_string())?;
    let score = match &v["score"] {
        Value::Null => f64::NAN,
        s => s.as_f64().with_context(|| format!("{at}: the score {s} is not a number"))?,
    };
    Ok(Step { tick, score, robots, beacon })
}

/// Whether a trace's header and first step agree with the trace's own copy of its mission: its
/// swarm size, its length, its beacon (a header or steps edited by hand, or a mission copy pasted
/// from another trace, would draw one mission's arena under another's run).
fn agrees_with_mission(header: &Value, steps: &[Step], mission: &Mission) -> Result<(), String> {
    let robots = steps.first().map_or(0, |s| s.robots.len());
    if robots != mission.robots {
        return Err(format!("the steps have {robots} robots, its mission `{}` has {}", mission.name, mission.robots));
    }
    if let Some(n) = header["steps"].as_u64()
        && n != u64::from(mission.steps)
    {
        return Err(format!("the header says {n} steps, its mission `{}` lasts {}", mission.name, mission.steps));
    }
    let beacon_steps = steps.first().is_some_and(|s| s.beacon.is_some());
    if beacon_steps != mission.beacon.is_some() {
        let has = if mission.beacon.is_some() { "has a" } else { "has no" };
        let steps_have = if beacon_steps { "have a" } else { "have no" };
        return Err(format!("the steps {steps_have} beacon, its mission `{}` {has} beacon", mission.name));
    }
    if !header["beacon_start_step"].is_null() && mission.beacon.is_none() {
        return Err(format!("the header has a beacon start, its mission `{}` has no beacon", mission.name));
    }
    Ok(())
}

impl Trace {
    /// Whether every step follows the one before (tick + 1) with as many robots and the same
    /// beacon presence: the page and the frames index steps by tick. Else the step and why.
    fn check(&self) -> Result<(), (usize, String)> {
        let Some(first) = self.steps.first() else { return Err((0, "the trace has no steps".into())) };
        for (k, pair) in self.steps.windows(2).enumerate() {
            let (before, step) = (&pair[0], &pair[1]);
            if before.tick.checked_add(1) != Some(step.tick) {
                return Err((
                    k + 1,
                    format!("tick {} follows tick {}; a trace has every step, in order", step.tick, before.tick),
                ));
            }
            if step.robots.len() != first.robots.len() {
                return Err((
                    k + 1,
                    format!("{} robots, the first step has {}", step.robots.len(), first.robots.len()),
                ));
            }
            if step.beacon.is_some() != first.beacon.is_some() {
                return Err((k + 1, "the beacon appears or vanishes".into()));
            }
        }
        Ok(())
    }

    /// [`Trace::check`] for traces built in code.
    fn checked(&self) -> Result<()> {
        self.check().map_err(|(k, e)| anyhow::anyhow!("step {k} of the trace: {e}"))
    }
}

/// The index in [`BODY_COLOURS`] of a robot running `behaviour` (its AutoMoDe code), or of a
/// network-controlled robot.
fn palette_index(behaviour: Option<BehaviourKind>) -> usize {
    behaviour.map_or(NETWORK_COLOUR, |b| usize::from(b.code()))
}

/// The index in [`BODY_COLOURS`] of a network-controlled robot's colour (after the behaviours').
pub const NETWORK_COLOUR: usize = BehaviourKind::ALL.len();

/// Body colour of each behaviour (by AutoMoDe code), then of a network-controlled robot.
pub const BODY_COLOURS: [[u8; 3]; NETWORK_COLOUR + 1] = [
    [67, 99, 216],  // exploration: blue
    [230, 25, 75],  // stop: red
    [255, 200, 25], // phototaxis: yellow
    [145, 30, 180], // anti-phototaxis: purple
    [60, 180, 75],  // attraction: green
    [245, 130, 49], // repulsion: orange
    [66, 212, 244], // attraction-to-message: cyan
    [240, 50, 230], // repulsion-from-message: magenta
    [154, 99, 36],  // a network: brown
];

/// The body colour of a robot running `behaviour`.
pub fn body_colour(behaviour: Option<BehaviourKind>) -> [u8; 3] {
    BODY_COLOURS[palette_index(behaviour)]
}

/// The ring colour of a broadcast byte in a replay: the hue the robot's LEDs show for it
/// (`hal::epuck::boards::message_colour`), darkened to stand out on the floor; black for 120
/// (white on the LEDs, which the floor would hide) and for any byte no method uses.
pub fn ring_colour(byte: u8) -> [u8; 3] {
    match byte {
        85 | 10 => [0, 160, 0],
        160 => [0, 60, 255],
        170 => [220, 0, 0],
        20 => [200, 160, 0],
        50 => [0, 150, 150],
        100 => [200, 0, 200],
        _ => [0, 0, 0],
    }
}

/// Where the world is drawn: a square of `size` pixels centred on the arena.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// Width and height, px.
    pub size: u32,
    /// Pixels per metre.
    pub scale: f64,
}

impl View {
    /// The view of `mission` in `size` pixels: the arena, its lights and its beacon, with a margin.
    pub fn of(mission: &Mission, size: u32) -> View {
        let circumradius = sim_hal::mission::corner_distance(mission.apothem_m);
        let mut extent = circumradius;
        for l in &mission.lights {
            extent = extent.max(l.position[0].hypot(l.position[1]));
        }
        if let Some(b) = &mission.beacon {
            extent = extent.max(b.position.norm());
        }
        View { size, scale: f64::from(size) / 2.0 / (extent + 0.08) }
    }

    /// The pixel of world point (x, y): x to the right, y up.
    pub fn pixel(&self, x: f64, y: f64) -> (f64, f64) {
        let half = f64::from(self.size) / 2.0;
        (half + x * self.scale, half - y * self.scale)
    }

    /// The world point at the centre of pixel (i, j).
    pub fn world(&self, i: u32, j: u32) -> Vector2<f64> {
        let half = f64::from(self.size) / 2.0;
        Vector2::new((f64::from(i) + 0.5 - half) / self.scale, (half - f64::from(j) - 0.5) / self.scale)
    }
}

/// The floor of case `case` of `mission` as RGB pixels: the simulator's floor levels inside the
/// arena, the wall, a pale outside.
pub fn floor(mission: &Mission, case: usize, view: View) -> Vec<u8> {
    let faces = sim_hal::mission::wall_normals();
    let mut rgb = Vec::with_capacity((view.size * view.size * 3) as usize);
    for j in 0..view.size {
        for i in 0..view.size {
            let p = view.world(i, j);
            let reach = faces.iter().map(|n| p.dot(n)).fold(f64::NEG_INFINITY, f64::max);
            let c = if reach <= mission.apothem_m {
                let level = mission.floor_level(case, p);
                let v = (40.0 + level * 215.0).round() as u8;
                [v, v, v]
            } else if reach <= mission.apothem_m + 0.012 {
                [60, 60, 72]
            } else {
                [226, 228, 236]
            };
            rgb.extend_from_slice(&c);
        }
    }
    rgb
}

fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [chunk[0], *chunk.get(1).unwrap_or(&0), *chunk.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                s.push(A[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

fn hex(c: [u8; 3]) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// The size of the drawing, in pixels.
pub const SIZE: u32 = 720;

/// A label for a message byte under `method` (`m1 (byte 85)`).
fn message_label(method: Option<Method>, byte: u8) -> String {
    match method.and_then(|m| m.message_id(byte)) {
        Some(h) if h > 0 => format!("m{h} (byte {byte})"),
        _ => format!("byte {byte}"),
    }
}

/// The page template; [`html`] puts the data in place of its `/*DATA*/` marker.
const PAGE: &str = include_str!("../../assets/replay.html");

/// What the replay page draws, as the page reads it (the JSON of its `data` element).
#[derive(Serialize)]
struct PageData {
    title: String,
    case: String,
    /// The canvas's side, in pixels.
    size: u32,
    /// Robots.
    n: usize,
    ticks: usize,
    /// The tick of the first step.
    first: u32,
    /// Pixels per metre, and where the arena's origin falls.
    scale: f64,
    cx: f64,
    cy: f64,
    radius: f64,
    /// Body colour per behaviour (index [`NETWORK_COLOUR`]: a network).
    colours: Vec<String>,
    /// Ring colour per payload byte.
    rings: Vec<String>,
    /// The lit lights, in pixels.
    lights: Vec<[f64; 2]>,
    legend: Vec<LegendEntry>,
    /// Per step, per robot: x, y (mm), heading (mrad), behaviour, byte.
    frames: Vec<i32>,
    /// Per step: the beacon's x, y (mm) and byte; empty without a beacon.
    beacon: Vec<i32>,
    /// Per step, to 0.1; null where not finite.
    scores: Vec<Option<f64>>,
    /// The floor, a base64 PNG.
    floor: String,
    /// Steps of a trail ([`TRAIL_STEPS`]), steps per second, and the rings' radii in body radii
    /// (a robot's, the beacon's): the page draws as [`frame`] does.
    trail: usize,
    hz: u32,
    rings_at: [f64; 2],
}

/// Steps a trail reaches back (15 s).
const TRAIL_STEPS: usize = 150;

/// The radius of a robot's ring (its message) and of the beacon's, in body radii.
const RINGS_AT: [f64; 2] = [1.45, 1.8];

#[derive(Serialize)]
struct LegendEntry {
    /// `dot` (a behaviour's colour) or `ring` (a broadcast's).
    kind: &'static str,
    colour: String,
    label: String,
}

/// `v` (m or rad) in thousandths: 32 bits hold them, since a trace's coordinates are at most
/// [`MAX_COORDINATE_M`] in size (checked as it is read).
fn millis(v: f64) -> i32 {
    (v * 1000.0).round() as i32
}

impl PageData {
    fn of(trace: &Trace) -> Result<PageData> {
        let view = View::of(&trace.mission, SIZE);
        let robots = trace.steps[0].robots.len();
        let mut frames = Vec::with_capacity(trace.steps.len() * robots * 5);
        let mut beacon = Vec::new();
        let mut bytes_seen: Vec<u8> = Vec::new();
        let mut behaviours_seen: Vec<usize> = Vec::new();
        for s in &trace.steps {
            for r in &s.robots {
                let b = palette_index(r.behaviour);
                if !behaviours_seen.contains(&b) {
                    behaviours_seen.push(b);
                }
                if r.byte != 0 && !bytes_seen.contains(&r.byte) {
                    bytes_seen.push(r.byte);
                }
                frames.extend([millis(r.x), millis(r.y), millis(r.heading), b as i32, i32::from(r.byte)]);
            }
            if let Some((x, y, byte)) = s.beacon {
                if byte != 0 && !bytes_seen.contains(&byte) {
                    bytes_seen.push(byte);
                }
                beacon.extend([millis(x), millis(y), i32::from(byte)]);
            }
        }
        bytes_seen.sort_unstable();
        behaviours_seen.sort_unstable();
        let behaviours = behaviours_seen.iter().map(|&b| LegendEntry {
            kind: "dot",
            colour: hex(BODY_COLOURS[b]),
            label: BehaviourKind::ALL.get(b).map_or("network", |k| k.name()).to_string(),
        });
        let broadcasts = bytes_seen.iter().map(|&b| LegendEntry {
            kind: "ring",
            colour: hex(ring_colour(b)),
            label: format!("broadcasting {}", message_label(trace.method, b)),
        });
        let h = &trace.header;
        let title = format!(
            "{} on {} ({}), run {} of seed {}",
            h["controller"]["file"].as_str().unwrap_or("controller"),
            trace.mission.name,
            h["model"]["name"].as_str().unwrap_or("model"),
            h["run"],
            h["seed"]
        );
        let (cx, cy) = view.pixel(0.0, 0.0);
        Ok(PageData {
            // File and model names may hold what acts on a terminal, or reorders text (a
            // right-to-left override): shown escaped, as on the terminal.
            title: hal::host::printable(&title),
            case: trace.mission.cases[trace.case].name.clone(),
            size: SIZE,
            n: robots,
            ticks: trace.steps.len(),
            first: trace.steps[0].tick,
            scale: view.scale,
            cx,
            cy,
            radius: sim_hal::world::BODY_RADIUS_M,
            colours: BODY_COLOURS.iter().map(|&c| hex(c)).collect(),
            rings: (0..=255u8).map(|b| hex(ring_colour(b))).collect(),
            lights: (trace.mission.lights.iter().filter(|l| l.intensity > 0.0))
                .map(|l| {
                    let (x, y) = view.pixel(l.position[0], l.position[1]);
                    [x, y]
                })
                .collect(),
            legend: behaviours.chain(broadcasts).collect(),
            frames,
            beacon,
            trail: TRAIL_STEPS,
            hz: hal::STEPS_PER_SECOND,
            rings_at: RINGS_AT,
            scores: trace
                .steps
                .iter()
                .map(|s| Some((s.score * 10.0).round() / 10.0).filter(|v| v.is_finite()))
                .collect(),
            floor: base64(&png_bytes(&floor(&trace.mission, trace.case, view), (SIZE, SIZE))?),
        })
    }
}

/// The self-contained HTML page that animates `trace`: the page asset with the trace's data as
/// JSON, where `<`, `>` and `&` are written as `\u` escapes so that no text of the trace can
/// end the script element.
pub fn html(trace: &Trace) -> Result<String> {
    trace.checked()?;
    let (before, after) = PAGE.split_once("/*DATA*/").context("the page template has no data marker")?;
    // Written straight into the page, escaped on the way: a long trace's JSON is hundreds of
    // megabytes, and one copy of it is enough.
    let mut page = ScriptText(before.as_bytes().to_vec());
    serde_json::to_writer(&mut page, &PageData::of(trace)?)?;
    let mut page = page.0;
    page.extend_from_slice(after.as_bytes());
    Ok(String::from_utf8(page)?)
}

/// Bytes of JSON put into a script element, with `<`, `>` and `&` written as `\u` escapes (all
/// three are ASCII, so no UTF-8 sequence is cut).
struct ScriptText(Vec<u8>);

impl std::io::Write for ScriptText {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        for &b in buf {
            match b {
                b'<' => self.0.extend_from_slice(b"\\u003c"),
                b'>' => self.0.extend_from_slice(b"\\u003e"),
                b'&' => self.0.extend_from_slice(b"\\u0026"),
                b => self.0.push(b),
            }
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// Refuses to write a page (given as `what`) over a file at `path` that is not a replay page
/// ([`hal::host::refuse_anothers`]).
pub fn refuse_anothers(what: &str, path: &Path) -> Result<()> {
    // The comment that opens the page's template.
    const MARK: &[u8] = b"The replay page of `gianduja replay`";
    hal::host::refuse_unmarked(what, path, "a replay page", MARK).map_err(anyhow::Error::msg)
}

/// Frame `index` of `trace` (its step `index`) as a PNG's bytes, drawn as the page draws it;
/// `path`, where it goes, names it in errors. [`frames`] writes them whole or not at all (a
/// full disk left a cut frame that a video's glob then took: found by the fourteenth probe).
fn frame(trace: &Trace, index: usize, floor_rgb: &[u8], path: &Path, trails: bool) -> Result<Vec<u8>> {
    let mut rgb = vec![0u8; (SIZE * SIZE * 3) as usize];
    draw_frame(trace, index, floor_rgb, &mut rgb, trails).with_context(|| format!("drawing {}", path.display()))?;
    png_bytes(&rgb, (SIZE, SIZE))
}

/// Draws frame `index` of `trace` into `buffer` (RGB, `SIZE` × `SIZE`).
fn draw_frame(trace: &Trace, index: usize, floor_rgb: &[u8], buffer: &mut [u8], trails: bool) -> Result<()> {
    if index >= trace.steps.len() {
        bail!("the trace has {} steps, not a step {index}", trace.steps.len());
    }
    register_font()?;
    let view = View::of(&trace.mission, SIZE);
    let e = |e: DrawingAreaErrorKind<_>| anyhow::anyhow!("{e}");
    let rgb = |c: [u8; 3]| RGBColor(c[0], c[1], c[2]);
    let mut backend = BitMapBackend::with_buffer(buffer, (SIZE, SIZE));
    backend.blit_bitmap((0, 0), (SIZE, SIZE), floor_rgb).map_err(|e| anyhow::anyhow!("{e:?}"))?;
    let area = backend.into_drawing_area();
    let r = sim_hal::world::BODY_RADIUS_M * view.scale;
    let at = |x: f64, y: f64| {
        let (i, j) = view.pixel(x, y);
        (i.round() as i32, j.round() as i32)
    };
    for l in trace.mission.lights.iter().filter(|l| l.intensity > 0.0) {
        let p = at(l.position[0], l.position[1]);
        area.draw(&Circle::new(p, 9, rgb([255, 212, 0]).filled())).map_err(e)?;
        area.draw(&Circle::new(p, 12, rgb([176, 138, 0]).stroke_width(3))).map_err(e)?;
    }
    let step = &trace.steps[index];
    if trails {
        for i in 0..step.robots.len() {
            let points: Vec<(i32, i32)> = trace.steps[index.saturating_sub(TRAIL_STEPS)..=index]
                .iter()
                .map(|s| at(s.robots[i].x, s.robots[i].y))
                .collect();
            area.draw(&PathElement::new(points, RGBColor(40, 40, 120).mix(0.45).stroke_width(2))).map_err(e)?;
        }
    }
    for robot in &step.robots {
        let p = at(robot.x, robot.y);
        if robot.byte != 0 {
            area.draw(&Circle::new(p, (r * RINGS_AT[0]).round() as i32, rgb(ring_colour(robot.byte)).stroke_width(3)))
                .map_err(e)?;
        }
        area.draw(&Circle::new(p, r.round() as i32, rgb(body_colour(robot.behaviour)).filled())).map_err(e)?;
        let (c, s) = (robot.heading.cos(), robot.heading.sin());
        let tip = |f: f64| {
            at(robot.x + f * sim_hal::world::BODY_RADIUS_M * c, robot.y + f * sim_hal::world::BODY_RADIUS_M * s)
        };
        area.draw(&PathElement::new(vec![tip(0.45), tip(1.0)], RGBColor(17, 17, 17).stroke_width(2))).map_err(e)?;
    }
    if let Some((x, y, byte)) = step.beacon {
        let (cx, cy) = at(x, y);
        if byte != 0 {
            area.draw(&Circle::new((cx, cy), (r * RINGS_AT[1]).round() as i32, rgb(ring_colour(byte)).stroke_width(3)))
                .map_err(e)?;
        }
        let ri = r.round() as i32;
        area.draw(&Polygon::new(vec![(cx, cy - ri), (cx + ri, cy), (cx, cy + ri), (cx - ri, cy)], BLACK.filled()))
            .map_err(e)?;
    }
    let score = if step.score.is_finite() { format!("{:.1}", step.score) } else { "–".into() };
    let text = format!(
        "tick {}   t = {:.1} s   score {score}",
        step.tick,
        f64::from(step.tick) / f64::from(hal::STEPS_PER_SECOND)
    );
    area.draw(&Text::new(text, (10, 8), ("sans-serif", 18).into_font().color(&BLACK))).map_err(e)?;
    area.present().map_err(e)?;
    Ok(())
}

/// Writes every `every`-th step of `trace` (from the first) as `DIR/frame-TTTT.png`, TTTT the
/// tick; returns the files.
pub fn frames(trace: &Trace, dir: &Path, every: usize, trails: bool) -> Result<Vec<PathBuf>> {
    if every == 0 {
        bail!("--every must be at least 1");
    }
    trace.checked()?;
    let shown = || hal::host::shown(dir);
    if dir.exists() && !dir.is_dir() {
        bail!("--frames {}: not a directory (PNG frames go into a directory, made if missing)", shown());
    }
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create the frames' directory {}", shown()))?;
    let view = View::of(&trace.mission, SIZE);
    let floor_rgb = floor(&trace.mission, trace.case, view);
    let last = trace.steps.len() - 1;
    // Zero-padded to the last tick's digits, so that names sort as ticks do.
    let digits = trace.steps[last].tick.to_string().len().max(4);
    let mut indices: Vec<usize> = (0..trace.steps.len()).step_by(every).collect();
    if indices.last() != Some(&last) {
        indices.push(last); // the final step, with the final score
    }
    let paths: Vec<_> =
        indices.iter().map(|&index| dir.join(format!("frame-{:0digits$}.png", trace.steps[index].tick))).collect();
    // Every name checked before any frame is drawn: a failed call writes nothing, and what is
    // there under a frame's name (a directory, a picture of another's) is not replaced. Nor is
    // it left beside the frames, where the video's glob would take it in (found by the
    // twenty-second probe).
    let entries = std::fs::read_dir(dir).with_context(|| format!("cannot read the frames' directory {}", shown()))?;
    for entry in entries.flatten() {
        let name = entry.file_name();
        let path = dir.join(&name);
        let name = name.to_string_lossy();
        // One test for what may stay and what is removed (found by the thirteenth session's
        // review: a frame's picture named `frame-0042-edited.png` passed this check and was
        // not removed either, for the glob to take).
        if name.starts_with("frame-") && name.ends_with(".png") && !frame_of_ours(dir, &name) {
            bail!(
                "--frames: {} is there and is not a frame of `replay` (a {SIZE}×{SIZE} PNG), and a video's glob \
                 of frame-*.png would take it in: give another directory, or move it first",
                hal::host::shown(&path)
            );
        }
    }
    // Written all or none, each drawn as it is staged: a write that failed midway (a full disk)
    // left the frames before it of this trace and those after of an earlier one, for a video of
    // two runs (found by the twenty-fourth probe).
    crate::files::write_all_atomic_made(&paths, |k| frame(trace, indices[k], &floor_rgb, &paths[k], trails))?;
    let written = paths;
    // Frames of an earlier call would mix with these in a glob (ffmpeg's, a slide deck's): they
    // are removed once these are all written, so that a failed call leaves the earlier ones.
    // Only frames: a file named like one that is not a frame's PNG is another's, and stays.
    let removed = crate::files::remove_stale(dir, |name| frame_of_ours(dir, name), &written);
    if !removed.is_empty() {
        tracing::warn!("removed {} frame-*.png of an earlier replay from {}", removed.len(), dir.display());
    }
    Ok(written)
}

/// Whether `path` is a regular file that begins as [`frame`] writes them: a PNG of
/// [`SIZE`] × [`SIZE`] pixels (its signature, then its header chunk).
fn holds_a_frame(path: &Path) -> bool {
    std::fs::symlink_metadata(path).is_ok_and(|m| m.is_file())
        && hal::host::head(path, 24).is_ok_and(|head| {
            head.len() == 24
                && head[..8] == *b"\x89PNG\r\n\x1a\n"
                && head[12..16] == *b"IHDR"
                && head[16..20] == SIZE.to_be_bytes()
                && head[20..24] == SIZE.to_be_bytes()
        })
}

/// Whether the file `name` in a frames' directory is one of [`frames`]' own: named as a frame
/// and holding one. Only these are replaced or removed.
fn frame_of_ours(dir: &Path, name: &str) -> bool {
    is_frame(name) && holds_a_frame(&dir.join(name))
}

/// Whether `name` is a frame's, as [`frames`] names them: `frame-TICK.png`, TICK in digits.
fn is_frame(name: &str) -> bool {
    name.strip_prefix("frame-")
        .and_then(|n| n.strip_suffix(".png"))
        .is_some_and(|tick| !tick.is_empty() && tick.bytes().all(|b| b.is_ascii_digit()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_frames_are_frames() {
        assert!(is_frame("frame-0042.png") && is_frame("frame-120000.png"));
        for other in ["frame-notes.png", "frame-.png", "frame-12.svg", "myframe-12.png", "frame-1 2.png"] {
            assert!(!is_frame(other), "{other}");
        }
    }

    #[test]
    fn base64_matches_the_rfc_vectors() {
        let cases =
            [("", ""), ("f", "Zg=="), ("fo", "Zm8="), ("foo", "Zm9v"), ("foob", "Zm9vYg=="), ("fooba", "Zm9vYmE=")];
        for (plain, encoded) in cases {
            assert_eq!(base64(plain.as_bytes()), encoded);
        }
    }

    #[test]
    fn starting_poses_may_lead_the_steps_a_header_counts() {
        let mission = Mission::builtin("stop").unwrap().unwrap();
        let short = mission.source.replace("robots = 20", "robots = 2").replace("duration_s = 120", "duration_s = 0.2");
        let case = mission.cases[0].name.as_str();
        let counted = serde_json::json!({"format": "gianduja-trace", "version": 1, "case": case, "steps": 2,
            "mission": {"name": "stop", "toml": short}});
        let step = |tick: u32| {
            let robot = serde_json::json!([0.1, 0.2, 0.0, 0, "stop", 0]);
            serde_json::json!({"tick": tick, "score": 0.0, "robots": vec![robot; 2], "beacon": null})
        };
        let lines = |ticks: &[u32]| ticks.iter().map(|&t| step(t).to_string()).collect::<Vec<_>>().join("\n");
        // The starting poses (tick 0) are no step of the run (found by the thirteenth session's
        // review: such a trace was refused when its header counts the run's steps).
        assert_eq!(read(&format!("{counted}\n{}\n", lines(&[0, 1, 2])), "t.jsonl").unwrap().steps.len(), 3);
        let e = read(&format!("{counted}\n{}\n", lines(&[1, 2, 3])), "t.jsonl").unwrap_err().to_string();
        assert!(e.contains("3 steps, more than the 2 the header says"), "{e}");
    }

    #[test]
    fn bad_traces_are_refused_naming_the_line() {
        assert!(read("", "t.jsonl").unwrap_err().to_string().contains("empty trace"));
        let e = read("{\"format\": \"other\"}\n", "t.jsonl").unwrap_err().to_string();
        assert!(e.contains("not a gianduja trace"), "{e}");
        let mission = Mission::builtin("stop").unwrap().unwrap();
        // A swarm of two, as the steps below have.
        let source = mission.source.replace("robots = 20", "robots = 2");
        let header = |version: u32, case: &str| {
            serde_json::json!({"format": "gianduja-trace", "version": version, "case": case,
                "mission": {"name": "stop", "toml": source}})
        };
        let case = mission.cases[0].name.as_str();
        let e = read(&format!("{}\n", header(1, case)), "t.jsonl").unwrap_err().to_string();
        assert!(e.contains("no steps"), "{e}");
        let e = read(&format!("{}\n", header(2, case)), "t.jsonl").unwrap_err().to_string();
        assert!(e.contains("trace version 2"), "{e}");
        let e = read(&format!("{}\n", header(1, "purple")), "t.jsonl").unwrap_err().to_string();
        assert!(e.contains("case \"purple\""), "{e}");
        let h = header(1, case);
        let e = read(&format!("{h}\n{{\"tick\": 1, \"robots\": [[0.1]]}}\n"), "t.jsonl").unwrap_err();
        assert!(format!("{e:#}").contains("t.jsonl, line 2: a robot is [0.1], not [x, y"), "{e:#}");
        let e = read(&format!("{h}\n{{\"tick\": 1, \"robots\": 3}}\n"), "t.jsonl").unwrap_err();
        assert!(format!("{e:#}").contains("line 2: no \"robots\" array"), "{e:#}");
        // Found by a hostile-input probe: a tick beyond any step was "no tick".
        let e = read(&format!("{h}\n{{\"tick\": 999999999999, \"robots\": []}}\n"), "t.jsonl").unwrap_err();
        assert!(format!("{e:#}").contains("line 2: tick 999999999999 is not a step number"), "{e:#}");
        let mut declared = header(1, case);
        declared["robots"] = serde_json::json!(20);
        let e =
            read(&format!("{declared}\n{{\"tick\": 1, \"robots\": [[0.1, 0.2, 0.0, 0, \"stop\", 0]]}}\n"), "t.jsonl");
        assert!(format!("{:#}", e.unwrap_err()).contains("line 2: 1 robots, the header says 20"));
        declared["robots"] = serde_json::json!("20");
        let e = read(&format!("{declared}\n{{\"tick\": 1, \"robots\": []}}\n"), "t.jsonl").unwrap_err();
        assert!(format!("{e:#}").contains("line 1: the header's robots is \"20\", not a count"), "{e:#}");
        // The header's steps: a count within a mission's length, not fewer than the trace holds.
        let one = "{\"tick\": 1, \"robots\": [[0.1, 0.2, 0.0, 0, \"stop\", 0], [0.3, 0.2, 0.0, 0, \"stop\", 0]]}";
        let mut counted = header(1, case);
        counted["steps"] = serde_json::json!(1e15);
        let e = read(&format!("{counted}\n{one}\n"), "t.jsonl").unwrap_err().to_string();
        assert!(e.contains("line 1: the header's steps is"), "{e}");
        // Found by the fifteenth probe: no longer than a trace may be written, and no more steps
        // than its mission's, read before the rest is held.
        let long = source.replace("robots = 2", "robots = 200").replace("duration_s = 120", "duration_s = 10000");
        let big = serde_json::json!({"format": "gianduja-trace", "version": 1, "case": case,
            "mission": {"name": "stop", "toml": long}});
        let e = read(&format!("{big}\n{one}\n"), "t.jsonl").unwrap_err();
        assert!(format!("{e:#}").contains("more than the 10000000 a trace may hold"), "{e:#}");
        let short = source.replace("duration_s = 120", "duration_s = 0.1");
        let tiny = serde_json::json!({"format": "gianduja-trace", "version": 1, "case": case,
            "mission": {"name": "stop", "toml": short}});
        let e = read(&format!("{tiny}\n{one}\n{one}\n{one}\n"), "t.jsonl").unwrap_err();
        assert!(format!("{e:#}").contains("line 4: more steps than its mission's 1"), "{e:#}");
        let padded = one.replace("\"stop\"", &format!("\"stop{}\"", " ".repeat(4000)));
        let e = read(&format!("{tiny}\n{padded}\n"), "t.jsonl").unwrap_err();
        assert!(
            format!("{e:#}").contains("line 2: ") && format!("{e:#}").contains("more than a step of 2 robots takes"),
            "{e:#}"
        );
        counted["steps"] = serde_json::json!(0);
        let e = read(&format!("{counted}\n{one}\n"), "t.jsonl").unwrap_err().to_string();
        assert!(e.contains("1 steps, more than the 0 the header says"), "{e}");
        counted["steps"] = serde_json::json!(1200);
        assert_eq!(read(&format!("{counted}\n{one}\n"), "t.jsonl").unwrap().steps.len(), 1, "short: a warning");
        // Found by a hostile-input probe: a short beacon panicked (index out of bounds).
        for beacon in ["[]", "[0.1]", "[0.1, 0.2, 0, 4]"] {
            let line = format!("{{\"tick\": 1, \"robots\": [], \"beacon\": {beacon}}}");
            let e = read(&format!("{h}\n{line}\n"), "t.jsonl").unwrap_err().to_string();
            assert!(e.contains("line 2: the beacon is") && e.contains("not [x, y, byte]"), "{e}");
        }
        let line = "{\"tick\": 1, \"robots\": [[\"a\", 0, 0, 0, \"stop\", 0]]}";
        let e = read(&format!("{h}\n{line}\n"), "t.jsonl").unwrap_err().to_string();
        assert!(e.contains("line 2: \"a\" is not a number"), "{e}");
        // A step must follow the one before, with the same robots; a byte is a byte.
        let step = |tick: u32, robots: usize, byte: u32| {
            let robot = serde_json::json!([0.1, 0.2, 0.0, 0, "stop", byte]);
            serde_json::json!({"tick": tick, "score": 0.0, "robots": vec![robot; robots], "beacon": null})
        };
        let trace = |steps: &[serde_json::Value]| {
            let body: Vec<String> = steps.iter().map(|s| s.to_string()).collect();
            read(&format!("{h}\n{}\n", body.join("\n")), "t.jsonl").map(|t| t.steps.len())
        };
        assert_eq!(trace(&[step(1, 2, 0), step(2, 2, 85)]).unwrap(), 2);
        // Found by designer/tests/readers.rs: the last tick a u32 holds has no next one.
        let e = trace(&[step(u32::MAX, 2, 0), step(0, 2, 0)]).unwrap_err().to_string();
        assert!(e.contains("tick 0 follows tick 4294967295"), "{e}");
        let e = trace(&[step(1, 2, 0), step(3, 2, 0)]).unwrap_err().to_string();
        assert!(e.contains("line 3: tick 3 follows tick 1"), "{e}");
        let e = trace(&[step(1, 2, 0), step(2, 3, 0)]).unwrap_err().to_string();
        assert!(e.contains("line 3: 3 robots, the first step has 2"), "{e}");
        let e = trace(&[step(1, 2, 300)]).unwrap_err().to_string();
        assert!(e.contains("line 2: 300 is not a byte"), "{e}");
        // Issue 15, item 13: 1e308 became `inf` in the page's script, and huge positions wrapped.
        let far = serde_json::json!({"tick": 1, "score": 0.0, "robots": [[1e308, 0.0, 0.0, 0, "stop", 0]]});
        let e = read(&format!("{h}\n{far}\n"), "t.jsonl").unwrap_err().to_string();
        assert!(e.contains("line 2: 1e+308 is not a position"), "{e}");
        let huge = serde_json::json!({"tick": 1, "score": 1e308, "robots": vec![[0.1, 0.2, 0.0]; 2]});
        let huge = huge.to_string().replace("0.0]", "0.0, 0, \"stop\", 0]");
        let page = html(&read(&format!("{h}\n{huge}\n"), "t.jsonl").unwrap()).unwrap();
        assert!(page.contains("\"scores\":[null]") && !page.contains("inf"), "the score is written as null");
    }

    #[test]
    fn a_trace_must_agree_with_its_own_mission() {
        let mission = Mission::builtin("stop").unwrap().unwrap();
        let pair = serde_json::json!([[0.1, 0.2, 0.0, 0, "stop", 0], [0.3, 0.2, 0.0, 0, "stop", 0]]);
        let read_with = |source: &str, extra: serde_json::Value, step: serde_json::Value| {
            let mut header = serde_json::json!({"format": "gianduja-trace", "version": 1,
                "case": mission.cases[0].name, "mission": {"name": "stop", "toml": source}});
            header.as_object_mut().unwrap().extend(extra.as_object().unwrap().clone());
            read(&format!("{header}\n{step}\n"), "t.jsonl").map(|t| t.steps.len()).map_err(|e| e.to_string())
        };
        let two = mission.source.replace("robots = 20", "robots = 2");
        let step = serde_json::json!({"tick": 1, "robots": pair});
        assert_eq!(read_with(&two, serde_json::json!({}), step.clone()), Ok(1));
        let e = read_with(&mission.source, serde_json::json!({}), step.clone()).unwrap_err();
        assert!(e.contains("the steps have 2 robots, its mission `stop` has 20"), "{e}");
        let e = read_with(&two, serde_json::json!({"steps": 600}), step.clone()).unwrap_err();
        assert!(e.contains("the header says 600 steps, its mission `stop` lasts 1200"), "{e}");
        let e = read_with(&two, serde_json::json!({"beacon_start_step": 40}), step.clone()).unwrap_err();
        assert!(e.contains("a beacon start, its mission `stop` has no beacon"), "{e}");
        let beacon = serde_json::json!({"tick": 1, "robots": pair, "beacon": [0.0, 0.0, 85]});
        let e = read_with(&two, serde_json::json!({}), beacon).unwrap_err();
        assert!(e.contains("the steps have a beacon, its mission `stop` has no beacon"), "{e}");
        let with_beacon = Mission::builtin("beacon-stop").unwrap().unwrap();
        let (source, case) = (with_beacon.source.replace("robots = 20", "robots = 2"), &with_beacon.cases[0].name);
        let header = serde_json::json!({"format": "gianduja-trace", "version": 1, "case": case,
            "mission": {"name": "beacon-stop", "toml": source}});
        let e = read(&format!("{header}\n{step}\n"), "t.jsonl").unwrap_err().to_string();
        assert!(e.contains("the steps have no beacon, its mission `beacon-stop` has a beacon"), "{e}");
    }

    #[test]
    fn the_trace_texts_reach_the_page_as_data_only() {
        let mission = Mission::builtin("stop").unwrap().unwrap();
        let evil = "</script><script>alert(1)</script> & <b>";
        let alone = mission.source.replace("robots = 20", "robots = 1");
        let header = serde_json::json!({"format": "gianduja-trace", "version": 1, "case": mission.cases[0].name,
            "mission": {"name": "stop", "toml": alone}, "controller": {"file": evil}});
        let step = serde_json::json!({"tick": 1, "score": 0.0, "robots": [[0.1, 0.2, 0.0, 0, "stop", 0]]});
        let page = html(&read(&format!("{header}\n{step}\n"), "t.jsonl").unwrap()).unwrap();
        assert!(!page.contains("alert(1)</script>") && !page.contains("<b>"), "markup from the trace reached the page");
        assert_eq!(page.matches("</script>").count(), 2, "only the page's own script elements end");
        // The data element holds JSON that reads back to the same title.
        let start = page.find("type=application/json>").unwrap() + "type=application/json>".len();
        let end = start + page[start..].find("</script>").unwrap();
        let data: Value = serde_json::from_str(&page[start..end]).unwrap();
        assert!(data["title"].as_str().unwrap().starts_with(evil), "{}", data["title"]);
        assert_eq!(data["frames"], serde_json::json!([100, 200, 0, 1, 0]), "x, y, heading, behaviour (stop), byte");
    }

    #[test]
    fn the_view_holds_the_arena_and_its_light() {
        let mission = Mission::builtin("stop").unwrap().unwrap();
        let view = View::of(&mission, 720);
        assert_eq!(view.pixel(0.0, 0.0), (360.0, 360.0));
        let (_, top) = view.pixel(0.0, mission.apothem_m);
        assert!(top > 0.0 && top < 40.0, "{top}");
        let p = view.world(360, 100);
        assert!((p.x - 0.5 / view.scale).abs() < 1e-12 && p.y > 0.9);
        assert_eq!(body_colour(Some(BehaviourKind::Stop)), [230, 25, 75]);
        assert_eq!(body_colour(Some(BehaviourKind::RepulsionFromMessage)), [240, 50, 230]);
        assert_eq!(body_colour(None), BODY_COLOURS[NETWORK_COLOUR]);
        // Every behaviour and a network, each its own colour.
        let mut colours: Vec<[u8; 3]> = BehaviourKind::ALL.iter().map(|&k| body_colour(Some(k))).collect();
        colours.push(body_colour(None));
        colours.sort_unstable();
        colours.dedup();
        assert_eq!(colours.len(), NETWORK_COLOUR + 1);
    }
}

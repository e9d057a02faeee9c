//! Traces of one run, for replays and analysis: JSON Lines.
//!
//! Line 1 is the header:
//! ```json
//! {"format": "gianduja-trace", "version": 1,
//!  "mission": {"name": "...", "toml": "<the mission file>"},
//!  "model": {"name": "...", "toml": "<the model, with the mission's overrides>"},
//!  "controller": {"method": "gianduja", "file": "..."},
//!  "seed": S, "run": i, "run_seed": s, "robots": 20, "case": "black", "steps": 1200,
//!  "beacon_start_step": TBar | null,
//!  "geometry": {"apothem_m": 1.231, "floor": [...], "lights": [...], "beacon": {...} | null}}
//! ```
//! `geometry.floor` lists the painted regions of this run in paint order (first match wins,
//! gray elsewhere): `{"color": "white", "disc": {"center_m": [x, y], "radius_m": r}}`, or
//! `"half_plane": {"point_m", "normal", "inclusive"}`, `"band": {"point_m", "normal",
//! "width_m"}`, `"outside": {...the region it complements...}`.
//!
//! Then one line per step:
//! ```json
//! {"tick": t, "score": s, "robots": [[x_m, y_m, heading_rad, state, "behaviour", byte], ...],
//!  "beacon": [x_m, y_m, byte] | null}
//! ```
//! `score` is the objective so far; `state` and `behaviour` are null for networks; `byte` is the
//! payload byte broadcast in that step (0 = none). Positions are exact (shortest decimal that
//! reads back to the same double), so a trace rescored as a tracked run gives the same score;
//! headings are rounded to 10⁻⁵ rad.

use serde_json::{Value, json};
use sim_hal::World;
use sim_hal::mission::{Color, Region};
use sim_hal::world::Pose;

use crate::evaluate::scenario::Scenario;

/// Trace format version.
pub const TRACE_VERSION: u32 = 1;

fn round(v: f64, digits: i32) -> f64 {
    let f = 10f64.powi(digits);
    (v * f).round() / f
}

fn region_json(regions: &[Region], region: &Region) -> Value {
    match *region {
        Region::Disc { center, radius } => json!({"disc": {"center_m": [center.x, center.y], "radius_m": radius}}),
        Region::HalfPlane { point, normal, inclusive } => {
            json!({"half_plane": {"point_m": [point.x, point.y], "normal": [normal.x, normal.y], "inclusive": inclusive}})
        }
        Region::Band { point, normal, width } => {
            json!({"band": {"point_m": [point.x, point.y], "normal": [normal.x, normal.y], "width_m": width}})
        }
        Region::Outside(other) => json!({"outside": region_json(regions, &regions[other])}),
    }
}

fn color_name(c: Color) -> &'static str {
    match c {
        Color::Black => "black",
        Color::Gray => "gray",
        Color::White => "white",
    }
}

/// Most bodies × steps a trace may hold: 400 times a paper mission's (20 robots, 1,200 steps),
/// about 700 MB of trace. A trace is built in memory, and a page of more could not be played.
pub const MAX_TRACE_BODY_STEPS: u64 = 10_000_000;

/// Refuses to write a trace (given as `what`) over a file at `path` that holds something else
/// ([`hal::host::refuse_anothers`]).
pub fn refuse_anothers(what: &str, path: &std::path::Path) -> anyhow::Result<()> {
    hal::host::refuse_unmarked(what, path, "a trace", MARK).map_err(anyhow::Error::msg)
}

/// What the first line of every trace holds (its header's first field).
const MARK: &[u8] = b"\"format\":\"gianduja-trace\"";

/// Refuses a trace of `mission` too long to hold and replay: before any run is traced, and
/// before a trace is read (a hand-made one, or a mission edited inside one).
pub fn check_length(mission: &sim_hal::Mission) -> anyhow::Result<()> {
    let bodies = mission.robots as u64 + u64::from(mission.beacon.is_some());
    let body_steps = bodies * u64::from(mission.steps);
    if body_steps > MAX_TRACE_BODY_STEPS {
        anyhow::bail!(
            "a trace of mission {} would hold {body_steps} poses ({bodies} bodies × {} steps), more than the {} \
             a trace may hold (about 700 MB): trace a shorter copy of the mission",
            mission.name.escape_debug(),
            mission.steps,
            MAX_TRACE_BODY_STEPS
        );
    }
    Ok(())
}

/// The geometry of run case `case` of the scenario's mission.
pub fn geometry(scenario: &Scenario, case: usize) -> Value {
    let m = &scenario.mission;
    let floor: Vec<Value> = m.cases[case]
        .floor
        .iter()
        .chain(&m.floor)
        .map(|&(r, c)| {
            let mut v = region_json(&m.regions, &m.regions[r]);
            v["color"] = json!(color_name(c));
            v["region"] = json!(m.region_names[r]);
            v
        })
        .collect();
    let lights: Vec<Value> =
        m.lights.iter().map(|l| json!({"position_m": l.position, "intensity": l.intensity})).collect();
    let beacon = m.beacon.as_ref().map(|b| json!({"position_m": [b.position.x, b.position.y], "range_m": b.range_m}));
    json!({"apothem_m": m.apothem_m, "floor": floor, "lights": lights, "beacon": beacon})
}

/// Collects a trace while a run goes.
#[derive(Debug)]
pub struct Recorder {
    lines: Vec<String>,
}

impl Recorder {
    /// Starts a trace with its header.
    pub fn new(header: Value) -> Recorder {
        Recorder { lines: vec![header.to_string()] }
    }

    /// The header for run `run` of evaluation seed `seed`; `world` is that run, set up.
    pub fn header(
        scenario: &Scenario,
        controller: &fsm_format::Controller,
        file: &str,
        seed: u64,
        run: u64,
        world: &World<'_>,
    ) -> Value {
        let case = world.case();
        let model_toml = toml::to_string(&scenario.model.table()).unwrap_or_default();
        json!({
            "format": "gianduja-trace",
            "version": TRACE_VERSION,
            "mission": {"name": scenario.mission.name, "toml": scenario.mission.source},
            "model": {"name": scenario.model.name, "toml": model_toml},
            "controller": {"method": controller.method.name(), "file": file},
            "seed": seed,
            "run": run,
            "run_seed": crate::evaluate::run_seed(seed, run),
            "robots": scenario.mission.robots,
            "case": scenario.mission.cases[case].name,
            "steps": scenario.mission.steps,
            "beacon_start_step": world.beacon().map(|b| b.schedule.start_step),
            "geometry": geometry(scenario, case),
        })
    }

    /// Records the step just done.
    pub fn record(&mut self, world: &World<'_>, executors: &[runtime::Executor]) {
        let pose = |p: &Pose| (p.position.x, p.position.y, round(p.heading, 5));
        let robots: Vec<Value> = executors
            .iter()
            .enumerate()
            .map(|(i, e)| {
                let (x, y, h) = pose(&world.poses()[i]);
                json!([x, y, h, e.current_state(), e.current_behaviour().map(|b| b.name()), world.payloads()[i]])
            })
            .collect();
        let beacon = world.beacon().map(|b| {
            let (x, y, _) = pose(&world.poses()[executors.len()]);
            json!([x, y, b.on_air.unwrap_or(0)])
        });
        self.lines.push(
            json!({"tick": world.steps_done(), "score": world.score(), "robots": robots, "beacon": beacon}).to_string(),
        );
    }

    /// The trace as JSON Lines text.
    pub fn into_text(self) -> String {
        let mut text = self.lines.join("\n");
        text.push('\n');
        text
    }
}

//! Missions: arena, floor, lights, start area, beacon, per-run cases and objective, read from
//! TOML. The six missions of the paper ship as such files (`sim-hal/missions/`), so users can
//! write new ones without code.

use std::collections::BTreeMap;

use hal::limits::Shown;
use nalgebra::Vector2;
use serde::Deserialize;

use crate::SimError;
use crate::floor::{FloorMap, Grid};
use crate::model::{MAX_RAB_RANGE_M, SimulationModel, merge};

/// The built-in missions, by name, with their TOML text.
pub const BUILTIN: [(&str, &str); 6] = [
    ("aggregation", include_str!("../missions/aggregation.toml")),
    ("stop", include_str!("../missions/stop.toml")),
    ("decision", include_str!("../missions/decision.toml")),
    ("beacon-aggregation", include_str!("../missions/beacon-aggregation.toml")),
    ("beacon-stop", include_str!("../missions/beacon-stop.toml")),
    ("beacon-decision", include_str!("../missions/beacon-decision.toml")),
];

/// Suffix that selects a mission's `[reference_objective]`: the objective as the reference loop
/// functions computed it while the paper's experiments ran (the published scores).
pub const REFERENCE_SUFFIX: &str = "@reference";

/// Suffix that selects a mission's `[argos_objective]`, else its `[reference_objective]`, else
/// its objective: the objective as the loop functions of the ARGoS3 reference stack compute it
/// today (experiments-loop-functions 02333bd; see docs/fidelity.md), for side-by-side runs.
pub const ARGOS_SUFFIX: &str = "@argos";

/// Which of a mission file's objectives a mission scores with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    /// `[objective]`: the paper's formula.
    Paper,
    /// `[reference_objective]` (`@reference`): the published scores.
    Reference,
    /// `[argos_objective]`, falling back to the reference then the paper's (`@argos`).
    Argos,
}

impl Variant {
    /// The variant a mission name's suffix selects, and the name without it.
    pub fn of(name: &str) -> (&str, Variant) {
        if let Some(base) = name.strip_suffix(REFERENCE_SUFFIX) {
            (base, Variant::Reference)
        } else if let Some(base) = name.strip_suffix(ARGOS_SUFFIX) {
            (base, Variant::Argos)
        } else {
            (name, Variant::Paper)
        }
    }

    /// The suffix of the variant's mission names.
    pub fn suffix(self) -> &'static str {
        match self {
            Variant::Paper => "",
            Variant::Reference => REFERENCE_SUFFIX,
            Variant::Argos => ARGOS_SUFFIX,
        }
    }
}

/// The distance from the centre to a corner of the dodecagonal arena of inner apothem
/// `apothem_m` (its circumradius).
pub fn corner_distance(apothem_m: f64) -> f64 {
    apothem_m / (std::f64::consts::PI / 12.0).cos()
}

/// Apothem of the reference arena's walls (their centres), metres.
pub const DODECAGON_APOTHEM_M: f64 = 1.231;
/// Thickness of the reference arena's walls, metres.
pub const WALL_THICKNESS_M: f64 = 0.01;
/// Height of the reference arena's walls, metres.
pub const WALL_HEIGHT_M: f64 = 0.08;
/// The outward unit normals of the dodecagon arena's 12 wall faces, at k·30°.
pub fn wall_normals() -> [Vector2<f64>; 12] {
    std::array::from_fn(|k| {
        let a = k as f64 * std::f64::consts::PI / 6.0;
        Vector2::new(a.cos(), a.sin())
    })
}

/// The largest arena apothem, and the largest size any region of the floor may have, metres:
/// a disc or band of this size already covers any arena.
pub const MAX_EXTENT_M: f64 = 100.0;

/// Smallest radius of a disc region, m.
pub const MIN_RADIUS_M: f64 = 0.001;

/// Largest intensity of a light (ARGoS units; the paper's missions use 3).
pub const MAX_LIGHT_INTENSITY: f64 = 1000.0;

/// The most robots a mission may have. Their ids, and the beacon's after them, must stay below
/// [`crate::world::BEACON_ID`]; the noise's counters hold body numbers below 256.
pub const MAX_ROBOTS: usize = 200;
const _: () = assert!(MAX_ROBOTS < crate::world::BEACON_ID as usize);

/// The most control steps a mission may last (100,000 s).
pub const MAX_STEPS: u32 = 1_000_000;

/// The most regions a mission may have, and the most entries each floor list (the mission's,
/// each case's) may have: the floor map tests each cell against each entry.
pub const MAX_REGIONS: usize = 256;

/// The longest chain of `outside` regions: every reading of the floor walks it.
pub const MAX_OUTSIDE_DEPTH: usize = 8;

/// The most per-run cases a mission may have (the paper's have two).
pub const MAX_CASES: usize = 64;

/// The largest objective constant a mission may give, in magnitude. With at most 200 robots and
/// 10⁶ steps every score then stays within ±2·10⁹, well inside what result files accept
/// (designer's `MAX_SCORE`, 10¹²); the paper's constants are below 10⁵.
pub const MAX_CONSTANT: f64 = 1e9;

// ---- file schema -------------------------------------------------------------------------

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MissionFile {
    name: String,
    #[serde(default)]
    description: String,
    robots: usize,
    duration_s: f64,
    #[serde(default)]
    messages: Vec<u8>,
    arena: ArenaFile,
    #[serde(default)]
    regions: Vec<RegionFile>,
    #[serde(default)]
    floor: Vec<FloorFile>,
    #[serde(default)]
    lights: Vec<LightFile>,
    start: StartFile,
    beacon: Option<BeaconFile>,
    #[serde(default)]
    cases: Vec<CaseFile>,
    #[serde(default)]
    model: toml::Table,
    objective: ObjectiveFile,
    reference_objective: Option<ObjectiveFile>,
    argos_objective: Option<ObjectiveFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ArenaFile {
    kind: String,
    #[serde(default)]
    apothem_m: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RegionFile {
    name: String,
    disc: Option<DiscFile>,
    half_plane: Option<HalfPlaneFile>,
    band: Option<BandFile>,
    outside: Option<String>,
}

/// A list of exactly `N` values, for the fixed-size fields (a coordinate pair, a light's three
/// coordinates): serde's arrays let a longer list through, dropping what follows.
fn exact<'de, D, T, const N: usize>(deserializer: D) -> Result<[T; N], D::Error>
where
    D: serde::Deserializer<'de>,
    T: Deserialize<'de>,
{
    let values = Vec::<T>::deserialize(deserializer)?;
    let found = values.len();
    values.try_into().map_err(|_| serde::de::Error::invalid_length(found, &format!("a list of {N} numbers").as_str()))
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DiscFile {
    #[serde(deserialize_with = "exact")]
    center_m: [f64; 2],
    radius_m: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct HalfPlaneFile {
    #[serde(deserialize_with = "exact")]
    point_m: [f64; 2],
    #[serde(deserialize_with = "exact")]
    normal: [f64; 2],
    #[serde(default)]
    inclusive: bool,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct BandFile {
    #[serde(deserialize_with = "exact")]
    point_m: [f64; 2],
    #[serde(deserialize_with = "exact")]
    normal: [f64; 2],
    width_m: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct FloorFile {
    region: String,
    color: Color,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LightFile {
    #[serde(deserialize_with = "exact")]
    position_m: [f64; 3],
    intensity: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StartFile {
    #[serde(deserialize_with = "exact")]
    x_m: [f64; 2],
    #[serde(deserialize_with = "exact")]
    y_m: [f64; 2],
}

/// A beacon's start step: one step, or `[from, to)` to draw it from.
#[derive(Debug)]
enum StepFile {
    Fixed(u32),
    Uniform([u32; 2]),
}

impl<'de> Deserialize<'de> for StepFile {
    // By hand rather than untagged, so that a mistake is told what is expected.
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<StepFile, D::Error> {
        struct Steps;
        impl<'de> serde::de::Visitor<'de> for Steps {
            type Value = StepFile;

            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a step (a whole number from 0) or a range [FROM, TO) of two steps, TO left out")
            }

            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<StepFile, E> {
                u32::try_from(v)
                    .map(StepFile::Fixed)
                    .map_err(|_| E::invalid_value(serde::de::Unexpected::Signed(v), &self))
            }

            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<StepFile, E> {
                u32::try_from(v)
                    .map(StepFile::Fixed)
                    .map_err(|_| E::invalid_value(serde::de::Unexpected::Unsigned(v), &self))
            }

            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<StepFile, A::Error> {
                let mut steps = Vec::new();
                while let Some(step) = seq.next_element::<u32>()? {
                    steps.push(step);
                }
                let found = steps.len();
                steps.try_into().map(StepFile::Uniform).map_err(|_| serde::de::Error::invalid_length(found, &self))
            }
        }
        deserializer.deserialize_any(Steps)
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct BeaconFile {
    #[serde(deserialize_with = "exact")]
    position_m: [f64; 2],
    range_m: f64,
    start_step: StepFile,
    #[serde(default)]
    switch_step: Option<u32>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CaseFile {
    name: String,
    #[serde(default)]
    floor: Vec<FloorFile>,
    #[serde(default)]
    beacon_message: Option<u8>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectiveFile {
    kind: String,
    constant: f64,
    #[serde(default)]
    target: Option<String>,
    #[serde(default)]
    target_by_case: Option<BTreeMap<String, String>>,
    #[serde(default)]
    target_by_message: Option<BTreeMap<String, String>>,
    #[serde(default)]
    count_beacon: bool,
    #[serde(default)]
    trigger: Option<String>,
    #[serde(default)]
    time_penalty: Option<bool>,
    #[serde(default)]
    motion: Option<Motion>,
    #[serde(default)]
    threshold_m: Option<f64>,
    #[serde(default)]
    accounting: Option<Accounting>,
}

// ---- compiled mission --------------------------------------------------------------------

/// A floor colour, as the reference loop functions paint it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Color {
    /// ARGoS BLACK: grey level 0.
    Black,
    /// ARGoS GRAY50: grey level 127/255.
    Gray,
    /// ARGoS WHITE: grey level 1.
    White,
}

impl Color {
    /// What a ground sensor reads on this colour before noise.
    pub fn level(self) -> f64 {
        match self {
            Color::Black => 0.0,
            Color::Gray => 127.0 / 255.0,
            Color::White => 1.0,
        }
    }
}

/// A region of the floor plane.
#[derive(Debug, Clone, PartialEq)]
pub enum Region {
    /// Points closer than `radius` to `center`.
    Disc {
        /// Centre, m.
        center: Vector2<f64>,
        /// Radius, m.
        radius: f64,
    },
    /// Points p with (p − point)·normal > 0 (≥ 0 when inclusive).
    HalfPlane {
        /// A point on the boundary, m.
        point: Vector2<f64>,
        /// Unit normal pointing into the region.
        normal: Vector2<f64>,
        /// Whether the boundary line belongs to the region.
        inclusive: bool,
    },
    /// Points p with 0 ≤ (p − point)·normal < width.
    Band {
        /// A point on the first edge, m.
        point: Vector2<f64>,
        /// Unit normal across the band.
        normal: Vector2<f64>,
        /// Width, m.
        width: f64,
    },
    /// The complement of another region (by index).
    Outside(usize),
}

/// A light source.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Light {
    /// Position (x, y, z), m.
    pub position: [f64; 3],
    /// ARGoS intensity (0 = off).
    pub intensity: f64,
}

/// When the beacon starts broadcasting: its control step s (from 0) must exceed this.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StartStep {
    /// Always this value.
    Fixed(u32),
    /// Uniform integer in [lo, hi), drawn per run.
    Uniform(u32, u32),
}

/// The beacon of the Study B missions: an e-puck that never moves and broadcasts on a schedule.
#[derive(Debug, Clone, PartialEq)]
pub struct Beacon {
    /// Where it stands, m.
    pub position: Vector2<f64>,
    /// Its emission range, m.
    pub range_m: f64,
    /// When it starts broadcasting (the paper's t̄): see [`StartStep`].
    pub start_step: StartStep,
    /// If set, the message flips to the other of the mission's two messages at the end of the
    /// first step whose t (from 0) exceeds this: steps from switch_step + 3 on (ticks from 1)
    /// are scored with it.
    pub switch_step: Option<u32>,
}

/// One equally likely variant of a run: floor colours painted first, the beacon's message.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// Its name.
    pub name: String,
    /// Floor regions painted over the mission's (first match wins).
    pub floor: Vec<(usize, Color)>,
    /// The beacon's first message byte.
    pub beacon_message: Option<u8>,
}

/// How "moving" is tested by the stop objectives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Motion {
    /// Travelled more than the threshold (Euclidean) in the last step (the paper).
    Euclidean,
    /// Moving iff |Δx| and |Δy| both exceed it, still iff both are below (the loop functions).
    PerAxis,
}

/// Details of the stop objectives' accounting.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Accounting {
    /// The paper's formula: phase 0 up to and including the trigger step, previous positions
    /// from the start poses.
    Paper,
    /// The reference loop functions: previous positions start at the origin; at the trigger step
    /// the triggering robots (STOP: those on the spot; BEACON STOP: all) are not charged.
    Reference,
}

/// What triggers the second phase of a stop objective.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Trigger {
    /// A robot inside this region.
    Region(usize),
    /// The beacon starting to broadcast.
    Beacon,
}

/// Which region robots should be in.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    /// Always this region.
    Fixed(usize),
    /// Per case (indexed like `Mission::cases`).
    ByCase(Vec<usize>),
    /// Per current beacon message byte.
    ByMessage(Vec<(u8, usize)>),
}

/// A mission's objective.
#[derive(Debug, Clone, PartialEq)]
pub enum Objective {
    /// Score = constant − Σ_t Σ_i [i not in the target region].
    InRegion {
        /// The constant.
        constant: f64,
        /// The target.
        target: Target,
        /// Whether the beacon is counted among the robots (the loop functions do).
        count_beacon: bool,
    },
    /// Score = constant − (time_penalty·t̄N + Σ_{t≤t̄} \[still\] + Σ_{t>t̄} \[moving\]).
    Stop {
        /// The constant.
        constant: f64,
        /// The trigger of phase 1.
        trigger: Trigger,
        /// Whether each robot-step of phase 0 costs 1 on top (STOP's t̄N).
        time_penalty: bool,
        /// The motion test.
        motion: Motion,
        /// Its threshold, m per step.
        threshold_m: f64,
        /// Accounting details.
        accounting: Accounting,
        /// Whether the beacon is counted among the robots.
        count_beacon: bool,
    },
}

impl Objective {
    /// The best score a run can get: the constant, from which every objective only subtracts.
    pub fn ceiling(&self) -> f64 {
        match *self {
            Objective::InRegion { constant, .. } | Objective::Stop { constant, .. } => constant,
        }
    }
}

/// A mission, ready to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct Mission {
    /// Its name, with the suffix of the variant selected (`@reference`, `@argos`).
    pub name: String,
    /// One line saying what the robots must do.
    pub description: String,
    /// Swarm size.
    pub robots: usize,
    /// Control steps per run (duration × 10).
    pub steps: u32,
    /// Payload bytes the mission's beacon broadcasts: controllers must be able to hear them.
    pub messages: Vec<u8>,
    /// Apothem of the dodecagonal arena's walls (centres), m.
    pub apothem_m: f64,
    /// Named regions.
    pub regions: Vec<Region>,
    /// Region names, indexed like `regions`.
    pub region_names: Vec<String>,
    /// Floor paint, first match wins; gray elsewhere.
    pub floor: Vec<(usize, Color)>,
    /// Light sources.
    pub lights: Vec<Light>,
    /// Start rectangle: x range and y range, m.
    pub start: ([f64; 2], [f64; 2]),
    /// The beacon, if any.
    pub beacon: Option<Beacon>,
    /// Per-run cases (one drawn uniformly); at least one.
    pub cases: Vec<Case>,
    /// Values the mission sets on any model (a TOML table shaped like a model file).
    pub model_overrides: toml::Table,
    /// The objective.
    pub objective: Objective,
    /// The TOML text it was read from.
    pub source: String,
    /// The floor maps of the cases, built on first use.
    floor_maps: FloorMaps,
}

/// A mission's floor maps, one per case: derived from the other fields, so they take no part
/// in comparisons.
#[derive(Debug, Clone, Default)]
struct FloorMaps(std::sync::OnceLock<Vec<Grid>>);

impl PartialEq for FloorMaps {
    fn eq(&self, _: &FloorMaps) -> bool {
        true
    }
}

impl Region {
    /// Whether point `p` is in the region (`regions` resolves `Outside`).
    pub fn contains(&self, regions: &[Region], p: Vector2<f64>) -> bool {
        match *self {
            Region::Disc { center, radius } => (p - center).norm_squared() < radius * radius,
            Region::HalfPlane { point, normal, inclusive } => {
                let s = (p - point).dot(&normal);
                if inclusive { s >= 0.0 } else { s > 0.0 }
            }
            Region::Band { point, normal, width } => {
                let s = (p - point).dot(&normal);
                (0.0..width).contains(&s)
            }
            Region::Outside(other) => !regions[other].contains(regions, p),
        }
    }
}

fn unit(v: [f64; 2], what: &str) -> Result<Vector2<f64>, String> {
    let v = Vector2::new(v[0], v[1]);
    let n = v.norm();
    if !(n.is_finite() && n > 0.0) {
        return Err(format!("{what}: the normal must be a non-zero vector"));
    }
    Ok(v / n)
}

impl Mission {
    /// Whether `self` and `other` simulate alike: the same in every field but the text they were
    /// read from (which may differ in comments, order or spelling of numbers).
    pub fn simulates_as(&self, other: &Mission) -> bool {
        *self == Mission { source: self.source.clone(), ..other.clone() }
    }

    /// The names of the built-in missions, without and with `@reference` (where they have a
    /// reference objective); every one also takes `@argos`.
    pub fn builtin_names() -> Vec<String> {
        let mut names: Vec<String> = BUILTIN.iter().map(|(n, _)| n.to_string()).collect();
        for (n, text) in BUILTIN {
            if text.contains("[reference_objective]") {
                names.push(format!("{n}{REFERENCE_SUFFIX}"));
            }
        }
        names
    }

    /// The built-in mission `name` (`stop`, `beacon-stop@reference`, `stop@argos`, ...).
    pub fn builtin(name: &str) -> Option<Result<Mission, SimError>> {
        let (base, variant) = Variant::of(name);
        let (_, text) = BUILTIN.iter().find(|(n, _)| *n == base)?;
        Some(Mission::parse(text, &format!("built-in mission {base}"), variant))
    }

    /// Reads a mission from TOML text (`origin` names the file in errors), scoring with the
    /// objective `variant` selects.
    pub fn parse(text: &str, origin: &str, variant: Variant) -> Result<Mission, SimError> {
        let file: MissionFile = toml::from_str(text).map_err(|e| SimError::file(origin, e))?;
        compile(file, text, variant).map_err(|problem| SimError::Invalid { origin: origin.to_string(), problem })
    }

    /// `model` with this mission's overrides applied (e.g. beacon stop's 0.6 m range).
    pub fn effective_model(&self, model: &SimulationModel) -> Result<SimulationModel, SimError> {
        self.effective_model_of(model, &format!("model {}", model.name))
    }

    /// [`effective_model`](Self::effective_model), its errors naming the model as `shown`
    /// (`model pseudo-reality (file my.toml)`: a model file's `name` may be a built-in's).
    pub fn effective_model_of(&self, model: &SimulationModel, shown: &str) -> Result<SimulationModel, SimError> {
        if self.model_overrides.is_empty() {
            return Ok(model.clone());
        }
        let mut table = model.table.clone();
        merge(&mut table, &self.model_overrides);
        SimulationModel::from_table(table, &format!("{shown} with the overrides of mission {}", self.name))
    }

    /// The region index named `name`.
    pub fn region(&self, name: &str) -> Option<usize> {
        self.region_names.iter().position(|n| n == name)
    }

    /// The index of the case named `name`.
    pub fn case_index(&self, name: &str) -> Option<usize> {
        self.cases.iter().position(|c| c.name == name)
    }

    /// The floor of case `case` as the ground sensors read it (a lookup table, built on first
    /// use and kept).
    pub fn floor_map(&self, case: usize) -> FloorMap<'_> {
        let grids = self.floor_maps.0.get_or_init(|| (0..self.cases.len()).map(|c| Grid::new(self, c)).collect());
        FloorMap::new(self, case, &grids[case])
    }

    /// The floor grey level at `p` in case `case`, before sensor noise.
    pub fn floor_level(&self, case: usize, p: Vector2<f64>) -> f64 {
        let painted = self.cases[case].floor.iter().chain(&self.floor);
        for &(region, color) in painted {
            if self.regions[region].contains(&self.regions, p) {
                return color.level();
            }
        }
        Color::Gray.level()
    }
}

/// Refuses a beacon that would never speak, or would switch before it speaks, within the
/// mission's `steps` (it speaks once the control step exceeds its start step).
fn check_beacon_steps(start: StartStep, switch: Option<u32>, steps: u32) -> Result<(), String> {
    let latest = match start {
        StartStep::Fixed(s) => s,
        StartStep::Uniform(_, hi) => hi - 1,
    };
    if latest.saturating_add(1) >= steps {
        return Err(format!(
            "beacon.start_step reaches step {latest}, but the mission lasts {steps} steps: the beacon would not speak"
        ));
    }
    // The message flips at the end of the step whose t = tick − 1 exceeds the switch step, so
    // step switch + 3 is the first to be scored with it: a switch from steps − 2 on is never seen
    // (found by the thirteenth session's review).
    if let Some(switch) = switch
        && !(latest < switch && switch.saturating_add(2) < steps)
    {
        return Err(format!(
            "beacon.switch_step = {switch}, expected after the latest start step ({latest}) and below {} (the \
             message flips after step switch_step + 2, and the mission lasts {steps} steps)",
            steps.saturating_sub(2)
        ));
    }
    Ok(())
}

/// Refuses control characters (and bidirectional overrides) in the names and text of a mission:
/// they reach terminals, logs and reports, where an escape sequence would act instead of being
/// read.
fn check_text(f: &MissionFile) -> Result<(), String> {
    let names = std::iter::once(("the mission's name", &f.name))
        .chain(f.regions.iter().map(|r| ("a region's name", &r.name)))
        .chain(f.cases.iter().map(|c| ("a case's name", &c.name)));
    for (what, name) in names {
        if let Some(c) = hal::host::unprintable(name, false) {
            return Err(format!("{what} {name:?} holds the control character {c:?}"));
        }
        // Shown in every result and report, as "on  under ..." (found by the nineteenth probe).
        if name.trim().is_empty() {
            return Err(format!("{what} is empty: give it a name"));
        }
    }
    if let Some(c) = hal::host::unprintable(&f.description, true) {
        return Err(format!("the description holds the control character {c:?}"));
    }
    Ok(())
}

fn compile(f: MissionFile, source: &str, variant: Variant) -> Result<Mission, String> {
    check_text(&f)?;
    let (apothem_m, steps) = arena_and_length(&f)?;
    // A region or a start area beyond the arena's corners can never hold a robot.
    let corner = corner_distance(apothem_m);
    let (names, regions) = compile_regions(&f.regions, corner)?;
    if f.cases.len() > MAX_CASES {
        return Err(format!("{} cases, at most {MAX_CASES} (the paper's missions have at most 2)", f.cases.len()));
    }
    // The overrides change the physics, not which model the runs are said to use (found by the
    // twentieth probe: `[model] name = "pseudo-reality"` relabelled the design model's runs).
    if let Some(key) = ["name", "description"].into_iter().find(|k| f.model.contains_key(*k)) {
        return Err(format!(
            "[model] sets `{key}`: a mission's [model] table overrides the model's physics only (its \
             sensors, wheels, range-and-bearing, perturbations); the model keeps its own {key}"
        ));
    }
    let floor = floor_of(&f.floor, &names, "a floor entry")?;
    let lights = f.lights.iter().map(compile_light).collect::<Result<Vec<_>, _>>()?;
    check_start(&f.start, corner)?;
    let beacon = f.beacon.as_ref().map(|b| compile_beacon(b, apothem_m, steps)).transpose()?;
    let cases = compile_cases(&f, &names, beacon.as_ref())?;
    let name = format!("{}{}", f.name, variant.suffix());
    // Every objective section is checked, not only the one `variant` selects: a mistake in
    // `[reference_objective]` is found when the file is read, not at the first `@reference` run.
    let check = |o: ObjectiveFile| objective(o, &names, &cases, &f.messages, beacon.is_some());
    let within = |section: &'static str| move |e: String| format!("[{section}]: {e}");
    let paper = check(f.objective)?;
    let reference = f.reference_objective.map(check).transpose().map_err(within("reference_objective"))?;
    let argos = f.argos_objective.map(check).transpose().map_err(within("argos_objective"))?;
    let objective = match variant {
        Variant::Paper => paper,
        Variant::Reference => reference.ok_or_else(|| {
            format!("no [reference_objective] section, which `{}{REFERENCE_SUFFIX}` needs to score its runs", f.name)
        })?,
        Variant::Argos => argos.or(reference).unwrap_or(paper),
    };
    Ok(Mission {
        name,
        description: f.description,
        robots: f.robots,
        steps,
        messages: f.messages,
        apothem_m,
        regions,
        region_names: names,
        floor,
        lights,
        start: (f.start.x_m, f.start.y_m),
        beacon,
        cases,
        model_overrides: f.model,
        objective,
        source: source.to_string(),
        floor_maps: FloorMaps::default(),
    })
}

/// The arena's apothem (m) and the mission's length in control steps, checked with its number
/// of robots.
fn arena_and_length(f: &MissionFile) -> Result<(f64, u32), String> {
    if f.arena.kind != "dodecagon" {
        return Err(format!("arena kind `{}` is not known (expected \"dodecagon\")", f.arena.kind));
    }
    let apothem_m = f.arena.apothem_m.unwrap_or(DODECAGON_APOTHEM_M);
    if !(apothem_m > 0.2 && apothem_m <= MAX_EXTENT_M) {
        return Err(format!(
            "arena.apothem_m is {}, expected more than 0.2 m and at most {MAX_EXTENT_M} m",
            Shown(apothem_m)
        ));
    }
    if f.robots == 0 || f.robots > MAX_ROBOTS {
        return Err(format!("robots = {}, expected 1 to {MAX_ROBOTS}", f.robots));
    }
    let exact_steps = f.duration_s * f64::from(hal::STEPS_PER_SECOND);
    let steps = exact_steps.round();
    if !(1.0..=f64::from(MAX_STEPS)).contains(&steps) {
        return Err(format!(
            "duration_s = {}, expected from 0.1 s (one control step) to {} s",
            Shown(f.duration_s),
            MAX_STEPS / hal::STEPS_PER_SECOND
        ));
    }
    hal::limits::whole_steps("duration_s", f.duration_s).map_err(|e| e.to_string())?;
    Ok((apothem_m, steps as u32))
}

/// A point of a mission file (`what` names it in errors).
fn point(v: [f64; 2], what: &str) -> Result<Vector2<f64>, String> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(Vector2::from(v))
    } else {
        Err(format!("{what} is [{}, {}], expected finite coordinates in metres", Shown(v[0]), Shown(v[1])))
    }
}

/// The index of region `name` among `names`, which `what` names.
fn region_index(names: &[String], name: &str, what: &str) -> Result<usize, String> {
    names
        .iter()
        .position(|n| n == name)
        .ok_or_else(|| format!("{what} names region `{name}`, which is not defined (regions: {})", names.join(", ")))
}

/// The regions' names and shapes, checked: each defined once and of one kind, within the
/// arena's `corner` distance, and `outside` chains that end, at most [`MAX_OUTSIDE_DEPTH`] long.
fn compile_regions(files: &[RegionFile], corner: f64) -> Result<(Vec<String>, Vec<Region>), String> {
    // The paper's missions have a few regions; thousands chained by `outside` would make
    // loading (the checks below compare every pair) and every floor reading slow, for nothing.
    if files.len() > MAX_REGIONS {
        return Err(format!("{} regions, at most {MAX_REGIONS} (the paper's missions have at most 5)", files.len()));
    }
    let names: Vec<String> = files.iter().map(|r| r.name.clone()).collect();
    if let Some((k, name)) = names.iter().enumerate().find(|(k, n)| names[..*k].contains(n)) {
        return Err(format!(
            "region `{name}` is defined twice (regions {} and {})",
            names[..k].iter().position(|n| n == name).unwrap_or(0) + 1,
            k + 1
        ));
    }
    let regions = files.iter().map(|r| compile_region(r, &names)).collect::<Result<Vec<_>, _>>()?;
    for (r, region) in files.iter().zip(&regions) {
        let beyond = match *region {
            Region::Disc { center, radius } => center.norm() - radius >= corner,
            Region::HalfPlane { point, normal, .. } => point.dot(&normal) >= corner,
            Region::Band { point, normal, width } => {
                let offset = point.dot(&normal);
                offset >= corner || offset + width <= -corner
            }
            Region::Outside(_) => false,
        };
        if beyond {
            return Err(format!(
                "region `{}` lies wholly outside the arena (whose corners are {corner:.3} m from the centre): no robot can ever be in it",
                r.name
            ));
        }
    }
    // `outside` chains must end in a region of their own: a cycle would never be decided.
    for k in 0..regions.len() {
        let mut path = vec![k];
        while let Region::Outside(next) = regions[path[path.len() - 1]] {
            if let Some(first) = path.iter().position(|&p| p == next) {
                // Each region of the cycle once, and the first again to close it.
                let cycle: Vec<&str> = path[first..].iter().chain([&next]).map(|&p| names[p].as_str()).collect();
                return Err(format!("regions `outside` each other in a cycle: {}", cycle.join(" → ")));
            }
            path.push(next);
        }
        if path.len() > MAX_OUTSIDE_DEPTH + 1 {
            return Err(format!(
                "region `{}` is outside a chain of {} regions, at most {MAX_OUTSIDE_DEPTH}",
                names[k],
                path.len() - 1
            ));
        }
    }
    Ok((names, regions))
}

/// One region's shape, of the regions named `names`.
fn compile_region(r: &RegionFile, names: &[String]) -> Result<Region, String> {
    let what = format!("region `{}`", r.name);
    let kinds = [r.disc.is_some(), r.half_plane.is_some(), r.band.is_some(), r.outside.is_some()];
    if kinds.iter().filter(|&&k| k).count() != 1 {
        return Err(format!("{what} must have exactly one of disc, half_plane, band, outside"));
    }
    Ok(if let Some(d) = &r.disc {
        // Below a millimetre, a disc is one no robot's ground sensor can see.
        if !(d.radius_m >= MIN_RADIUS_M && d.radius_m <= MAX_EXTENT_M) {
            return Err(format!(
                "{what}: radius_m must be at least {MIN_RADIUS_M} and at most {MAX_EXTENT_M}, found {}",
                Shown(d.radius_m)
            ));
        }
        Region::Disc { center: point(d.center_m, &format!("{what}: center_m"))?, radius: d.radius_m }
    } else if let Some(h) = &r.half_plane {
        Region::HalfPlane {
            point: point(h.point_m, &format!("{what}: point_m"))?,
            normal: unit(h.normal, &what)?,
            inclusive: h.inclusive,
        }
    } else if let Some(b) = &r.band {
        if !(b.width_m > 0.0 && b.width_m <= MAX_EXTENT_M) {
            return Err(format!("{what}: width_m must be > 0 and at most {MAX_EXTENT_M}, found {}", Shown(b.width_m)));
        }
        Region::Band {
            point: point(b.point_m, &format!("{what}: point_m"))?,
            normal: unit(b.normal, &what)?,
            width: b.width_m,
        }
    } else {
        let other = region_index(names, r.outside.as_deref().unwrap_or_default(), &what)?;
        if names[other] == r.name {
            return Err(format!("{what} cannot be outside itself"));
        }
        Region::Outside(other)
    })
}

/// The floor colours `list` gives (`what` names it), by region index.
fn floor_of(list: &[FloorFile], names: &[String], what: &str) -> Result<Vec<(usize, Color)>, String> {
    if list.len() > MAX_REGIONS {
        return Err(format!("{} floor entries ({what}), at most {MAX_REGIONS}", list.len()));
    }
    list.iter().map(|fl| Ok((region_index(names, &fl.region, what)?, fl.color))).collect()
}

fn compile_light(l: &LightFile) -> Result<Light, String> {
    if !(l.intensity >= 0.0 && l.intensity <= MAX_LIGHT_INTENSITY) {
        Err(format!(
            "a light's intensity is {}, expected a number from 0 to {MAX_LIGHT_INTENSITY} (the paper's \
             missions use 3)",
            Shown(l.intensity)
        ))
    } else if !l.position_m.iter().all(|x| x.abs() <= MAX_EXTENT_M) {
        Err(format!(
            "a light's position_m is [{}], expected each coordinate at most {MAX_EXTENT_M} m from 0",
            l.position_m.map(|x| Shown(x).to_string()).join(", ")
        ))
    } else {
        Ok(Light { position: l.position_m, intensity: l.intensity })
    }
}

/// Checks the start area: finite ranges, its point nearest the centre inside the arena's
/// `corner` distance at least.
fn check_start(start: &StartFile, corner: f64) -> Result<(), String> {
    for (axis, [lo, hi]) in [("x_m", start.x_m), ("y_m", start.y_m)] {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(format!("start.{axis} = [{}, {}], expected a finite range with lo < hi", Shown(lo), Shown(hi)));
        }
    }
    let nearest = |[lo, hi]: [f64; 2]| 0f64.clamp(lo, hi);
    let gap = nearest(start.x_m).hypot(nearest(start.y_m));
    if gap >= corner {
        return Err(format!(
            "start.x_m = [{}, {}] and start.y_m = [{}, {}] lie outside the arena: their nearest point is {} m from the centre, the arena's corners {corner:.3} m",
            Shown(start.x_m[0]),
            Shown(start.x_m[1]),
            Shown(start.y_m[0]),
            Shown(start.y_m[1]),
            Shown((gap * 1000.0).round() / 1000.0),
        ));
    }
    Ok(())
}

/// The beacon, checked against the arena (apothem `apothem_m`) and the mission's `steps`.
fn compile_beacon(b: &BeaconFile, apothem_m: f64, steps: u32) -> Result<Beacon, String> {
    let start_step = match b.start_step {
        StepFile::Fixed(s) => StartStep::Fixed(s),
        StepFile::Uniform([lo, hi]) if lo < hi => StartStep::Uniform(lo, hi),
        StepFile::Uniform([lo, hi]) => return Err(format!("beacon.start_step = [{lo}, {hi}] is empty")),
    };
    // A beacon of range 0 would never be heard: a beacon that never speaks.
    if !(b.range_m > 0.0 && b.range_m <= MAX_RAB_RANGE_M) {
        return Err(format!(
            "beacon.range_m is {}, expected a number above 0, at most {MAX_RAB_RANGE_M}",
            Shown(b.range_m)
        ));
    }
    check_beacon_steps(start_step, b.switch_step, steps)?;
    let position = point(b.position_m, "beacon.position_m")?;
    // Inside every wall face (each `apothem_m` from the centre).
    if !wall_normals().iter().all(|n| n.dot(&position) < apothem_m) {
        return Err(format!(
            "beacon.position_m = [{}, {}] is outside the arena's walls ({apothem_m} m from the centre)",
            Shown(position.x),
            Shown(position.y)
        ));
    }
    Ok(Beacon { position, range_m: b.range_m, start_step, switch_step: b.switch_step })
}

/// Refuses a mission's `messages` that its beacon cannot broadcast as listed: one named twice,
/// any without a beacon, other than two for a beacon that switches.
fn check_messages(f: &MissionFile, beacon: Option<&Beacon>) -> Result<(), String> {
    if let Some(m) = f.messages.iter().enumerate().find_map(|(k, m)| f.messages[..k].contains(m).then_some(m)) {
        return Err(format!("`messages` names {m} twice: each of the beacon's messages once"));
    }
    if beacon.is_none() && !f.messages.is_empty() {
        return Err(format!(
            "`messages` lists {}, but the mission has no [beacon] to broadcast them: give a [beacon], or \
             leave `messages` out",
            f.messages.iter().map(u8::to_string).collect::<Vec<_>>().join(", ")
        ));
    }
    if beacon.is_some_and(|b| b.switch_step.is_some()) && f.messages.len() != 2 {
        return Err("a beacon that switches needs exactly two `messages` to switch between".to_string());
    }
    Ok(())
}

/// The mission's cases (one default case where it lists none), checked against its messages
/// and its beacon.
fn compile_cases(f: &MissionFile, names: &[String], beacon: Option<&Beacon>) -> Result<Vec<Case>, String> {
    check_messages(f, beacon)?;
    let mut cases = Vec::new();
    for (k, c) in f.cases.iter().enumerate() {
        let what = format!("case `{}`", c.name);
        if f.cases[..k].iter().any(|o| o.name == c.name) {
            return Err(format!("{what} is defined twice"));
        }
        if let Some(m) = c.beacon_message {
            if beacon.is_none() {
                return Err(format!("{what} sets a beacon message, but the mission has no [beacon]"));
            }
            if !f.messages.contains(&m) {
                let list: Vec<String> = f.messages.iter().map(u8::to_string).collect();
                return Err(format!(
                    "{what}: beacon_message {m} is not among the mission's messages ({})",
                    list.join(", ")
                ));
            }
        } else if beacon.is_some() {
            return Err(format!("{what} must set beacon_message (the mission has a beacon)"));
        }
        cases.push(Case {
            name: c.name.clone(),
            floor: floor_of(&c.floor, names, &what)?,
            beacon_message: c.beacon_message,
        });
    }
    if cases.is_empty() {
        if beacon.is_some() {
            return Err("a mission with a beacon needs [[cases]] giving its message".to_string());
        }
        cases.push(Case { name: "default".to_string(), floor: Vec::new(), beacon_message: None });
    }
    Ok(cases)
}

fn objective(
    o: ObjectiveFile,
    names: &[String],
    cases: &[Case],
    messages: &[u8],
    has_beacon: bool,
) -> Result<Objective, String> {
    let find = |name: &str| region_index(names, name, "objective");
    if o.count_beacon && !has_beacon {
        return Err("objective.count_beacon is set, but the mission has no beacon".to_string());
    }
    let in_region_only = [
        ("target", o.target.is_some()),
        ("target_by_case", o.target_by_case.is_some()),
        ("target_by_message", o.target_by_message.is_some()),
    ];
    let stop_only = [
        ("trigger", o.trigger.is_some()),
        ("time_penalty", o.time_penalty.is_some()),
        ("motion", o.motion.is_some()),
        ("threshold_m", o.threshold_m.is_some()),
        ("accounting", o.accounting.is_some()),
    ];
    if !(o.constant.abs() <= MAX_CONSTANT) {
        return Err(format!(
            "objective constant is {:e}, expected a finite number of at most {MAX_CONSTANT:e} in magnitude",
            o.constant
        ));
    }
    match o.kind.as_str() {
        "in-region" => {
            if let Some((field, _)) = stop_only.iter().find(|(_, set)| *set) {
                return Err(format!("objective kind \"in-region\" takes no `{field}`"));
            }
            let target =
                in_region_target(o.target, o.target_by_case, o.target_by_message, names, cases, messages, has_beacon)?;
            Ok(Objective::InRegion { constant: o.constant, target, count_beacon: o.count_beacon })
        }
        "stop" => {
            if let Some((field, _)) = in_region_only.iter().find(|(_, set)| *set) {
                return Err(format!("objective kind \"stop\" takes no `{field}`"));
            }
            let trigger = match o.trigger.as_deref() {
                Some("beacon") if has_beacon => Trigger::Beacon,
                Some("beacon") => return Err("trigger = \"beacon\" needs a [beacon]".to_string()),
                Some(region) => Trigger::Region(find(region)?),
                None => return Err("objective kind \"stop\" needs a trigger (a region name or \"beacon\")".to_string()),
            };
            let threshold_m = o.threshold_m.ok_or("objective kind \"stop\" needs threshold_m")?;
            // Above the arena's largest size, every robot would always count as still.
            if !(threshold_m > 0.0 && threshold_m <= MAX_EXTENT_M) {
                return Err(format!(
                    "threshold_m = {}, expected a number > 0 and at most {MAX_EXTENT_M} (metres)",
                    Shown(threshold_m)
                ));
            }
            Ok(Objective::Stop {
                constant: o.constant,
                trigger,
                time_penalty: o.time_penalty.unwrap_or(false),
                motion: o.motion.ok_or("objective kind \"stop\" needs motion (\"euclidean\" or \"per-axis\")")?,
                threshold_m,
                accounting: o.accounting.unwrap_or(Accounting::Paper),
                count_beacon: o.count_beacon,
            })
        }
        other => Err(format!("objective kind `{other}` is not known (expected \"in-region\" or \"stop\")")),
    }
}

/// The region an in-region objective counts robots in: one region, one per case, or one per
/// beacon message (exactly one of `target`, `by_case`, `by_message`).
fn in_region_target(
    target: Option<String>,
    by_case: Option<BTreeMap<String, String>>,
    by_message: Option<BTreeMap<String, String>>,
    names: &[String],
    cases: &[Case],
    messages: &[u8],
    has_beacon: bool,
) -> Result<Target, String> {
    let find = |name: &str| region_index(names, name, "objective");
    match (target, by_case, by_message) {
        (Some(t), None, None) => Ok(Target::Fixed(find(&t)?)),
        (None, Some(by_case), None) => {
            let mut v = Vec::new();
            for c in cases {
                let region =
                    by_case.get(&c.name).ok_or_else(|| format!("target_by_case has no entry for case `{}`", c.name))?;
                v.push(find(region)?);
            }
            if let Some(extra) = by_case.keys().find(|k| !cases.iter().any(|c| &c.name == *k)) {
                return Err(format!("target_by_case names case `{extra}`, which is not defined"));
            }
            Ok(Target::ByCase(v))
        }
        (None, None, Some(by_message)) => {
            if !has_beacon {
                return Err("target_by_message needs a [beacon]".to_string());
            }
            let mut v = Vec::new();
            for (byte, region) in &by_message {
                let b: u8 = byte.parse().map_err(|_| format!("target_by_message key `{byte}` is not a byte"))?;
                if !messages.contains(&b) {
                    let list: Vec<String> = messages.iter().map(u8::to_string).collect();
                    return Err(format!(
                        "target_by_message key {b} is not among the mission's messages ({})",
                        list.join(", ")
                    ));
                }
                // `"01"` and `"1"` are one byte: the first in the file's order would win silently.
                if v.iter().any(|&(earlier, _)| earlier == b) {
                    return Err(format!(
                        "target_by_message names message {b} twice (as `{byte}` and another spelling)"
                    ));
                }
                v.push((b, find(region)?));
            }
            if let Some(m) = messages.iter().find(|m| !v.iter().any(|(b, _)| b == *m)) {
                return Err(format!("target_by_message has no entry for message {m}"));
            }
            Ok(Target::ByMessage(v))
        }
        _ => {
            Err("objective kind \"in-region\" needs exactly one of target, target_by_case, target_by_message"
                .to_string())
        }
    }
}

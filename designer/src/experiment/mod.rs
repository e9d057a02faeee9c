//! The paper's protocol. This folder holds: [`report`] (an experiment's tables, figures and
//! report), [`stats`] (Wilcoxon, Friedman, summaries), [`plots`] (boxplots and average-rank
//! plots), [`tracking`] (scoring tracked runs of real robots), [`real`] (importing those runs
//! into an experiment) and [`paper`] (the paper's own designs). This file: the plan, the
//! experiment directory's layout, and running its designs and evaluations.
//!
//! Experiments: the paper's protocol from one plan file.
//!
//! A plan names methods, missions, the number of independent designs per (method, mission),
//! the budget of each, a seed, the number of evaluation runs per designed controller and model,
//! and the models. Design i (ids in the order mission, method, design index) has seed
//! `derive_seed(S, i)`. Every finished design leaves its own directory with the controller, its
//! design log and a `result.json`; re-running the plan skips finished designs and resumes a
//! design from its checkpoint, so nothing is recomputed or lost after a crash.
//!
//! Evaluation runs use common seeds across methods: run e of design index k on mission m under
//! model j has seed `derive_seed(derive_seed(derive_seed(derive_seed(S, 2⁴⁰), m·10⁵ + k), j), e)`.

pub mod paper;
pub mod plots;
pub mod real;
pub mod report;
pub mod stats;
pub mod tracking;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use fsm_format::{Controller, Method};
use hal::rng::{Draw, derive_seed, generator};
use serde::{Deserialize, Serialize};

use crate::evaluate::engine::{Engine, Task, Threads};
use crate::evaluate::scenario::Scenario;
use crate::files::write_atomic;
use crate::lock::FileLock;
use crate::optimise::design::{self, Optimizer, Progress, Request, RunOptions};

/// A plan file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plan {
    /// Optional title.
    #[serde(default)]
    pub name: String,
    /// Design methods.
    pub methods: Vec<Method>,
    /// Missions (built-in names or files).
    pub missions: Vec<String>,
    /// Independent designs per (method, mission) (the paper: 14).
    #[serde(deserialize_with = "plan_count::<_, u32, MAX_DESIGNS>")]
    pub designs: u32,
    /// Simulations per design (the paper: 200000).
    #[serde(deserialize_with = "plan_count::<_, u64, MAX_BUDGET>")]
    pub budget: u64,
    /// Seed of the whole experiment.
    pub seed: u64,
    /// Evaluation runs per designed controller and model (the paper: 1).
    #[serde(default = "one", deserialize_with = "plan_count::<_, u32, MAX_EVALUATIONS>")]
    pub evaluations: u32,
    /// Models to evaluate in (the paper: design, pseudo-reality).
    #[serde(default = "default_models")]
    pub models: Vec<String>,
}

fn one() -> u32 {
    1
}

/// A count as a plan file gives it (`designs`, `evaluations`, `budget`): a whole number from 1
/// to `MAX`, said alike for 0, a negative number, a fraction and one too large (the type's own
/// range was said before: "from 0 to 4294967295" for one number, "from 0 to
/// 18446744073709551615" for a budget, "from 1 to 100000" for another).
fn plan_count<'de, D: serde::Deserializer<'de>, T: TryFrom<u64>, const MAX: u64>(d: D) -> Result<T, D::Error> {
    // As a float, so that `1e20` and `2.5` get the same words as `-1` (the counts' largest,
    // a billion, is exact in one).
    let n = f64::deserialize(d)?;
    let whole = (n.fract() == 0.0 && (1.0..=MAX as f64).contains(&n)).then_some(n as u64);
    whole.and_then(|n| T::try_from(n).ok()).ok_or_else(|| {
        // A whole number as written (`4294967297`); others short (`1e20`, `2.5`).
        let shown =
            if n.fract() == 0.0 && n.abs() < 1e16 { (n as i64).to_string() } else { hal::limits::Shown(n).to_string() };
        serde::de::Error::custom(format!("{shown}: expected a whole number from 1 to {MAX}"))
    })
}

fn default_models() -> Vec<String> {
    vec![DESIGN_MODEL.into(), PSEUDO_REALITY_MODEL.into()]
}

/// One design of a plan.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Planned {
    /// Its id.
    pub id: usize,
    /// Method.
    pub method: Method,
    /// Mission (as the plan names it).
    pub mission: String,
    /// Index of the mission in the plan.
    pub mission_index: usize,
    /// Design index within its (method, mission), from 0.
    pub index: u32,
}

/// Most designs a plan may hold, all pairs together (the paper's two studies: 420).
pub const MAX_DESIGNS: u64 = 100_000;
/// Most evaluation runs per design and model.
pub const MAX_EVALUATIONS: u64 = 100_000;
/// Most simulations of one design.
pub const MAX_BUDGET: u64 = 1_000_000_000;

impl Planned {
    /// The design's directory name: `0007-stop-gianduja-3`.
    pub fn directory(&self) -> String {
        design_directory(self.id, &self.mission, self.method, self.index)
    }
}

/// Whether `name` has the shape of a [`design_directory`]: `ID-MISSION-METHOD-INDEX`.
fn names_a_design(name: &str) -> bool {
    let Some((rest, index)) = name.rsplit_once('-') else { return false };
    !index.is_empty()
        && index.bytes().all(|b| b.is_ascii_digit())
        && Method::ALL.iter().any(|m| rest.ends_with(&format!("-{}", m.name())))
}

/// The directory name of design `id`, the `index`th of `method` on `mission`.
fn design_directory(id: usize, mission: &str, method: Method, index: u32) -> String {
    let stem = Path::new(mission).file_stem().map_or(mission.to_string(), |s| s.to_string_lossy().into_owned());
    format!("{id:04}-{}-{}-{index}", stem.replace('@', "-"), method.name())
}

/// A design's result file. A field it does not have is refused: only a hand edit or another
/// tool would write one, and the report would otherwise ignore it without a word.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignResult {
    /// Design id.
    pub id: usize,
    /// Method.
    pub method: Method,
    /// Mission.
    pub mission: String,
    /// Design index within (method, mission).
    pub index: u32,
    /// Design seed.
    pub seed: u64,
    /// Budget.
    pub budget: u64,
    /// Controller file: `controller.gfsm`, in the design's directory (every reader refuses
    /// another name).
    pub controller: String,
    /// The controller's checksum (`fsm_format::binary::checksum`), so that a controller file
    /// swapped in by hand is not taken for the design's. Absent from results of builds before
    /// it was recorded, whose controllers are then taken unchecked (as is one whose result was
    /// edited to leave it out: the check guards against mistakes, not against forgery).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller_checksum: Option<u32>,
    /// Mean score over its design runs.
    pub design_mean_score: f64,
    /// Evaluation scores per model (`design`, `pseudo-reality`, and `real` once imported).
    pub scores: BTreeMap<String, Vec<f64>>,
    /// Wall time of the design and its evaluations, seconds, summed over the processes that
    /// resumed it (checkpoints from before version 2 of the journal did not record theirs).
    pub seconds: f64,
    /// The revision of the optimisers that designed it: the design checkpoint's version since
    /// which they draw their candidates as this build does (5: irace 3.5's rules, EvoStick's
    /// gene order; docs/semantics.md, D8 and D12-D16). Absent from results of earlier builds,
    /// which the report tells apart (found by the twenty-sixth probe: an experiment finished by
    /// two builds mixed their designs without a word).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optimisers: Option<u32>,
}

impl Plan {
    /// Reads and checks a plan file.
    pub fn load(path: &Path) -> Result<Plan> {
        let text = crate::files::read_text(path, crate::files::limit::CONFIG, "plan")?;
        let origin = path.display().to_string();
        // A file the plan names is read from the directory the command runs in (as every later
        // run of the experiment reads it): say so where the plan's directory has it.
        if let Ok(plan) = toml::from_str::<Plan>(&text)
            && let Some(name) = plan.found_beside(path)
        {
            bail!(
                "plan {origin}: {name}: no such file in the directory you run in ({}), though the plan's directory \
                 has one: a plan's files are read from where the experiment runs; run there, or name it by its path \
                 from here",
                std::env::current_dir().map_or_else(|_| "?".into(), |d| d.display().to_string())
            );
        }
        Plan::parse(&text, &origin)
    }

    /// The mission and model files the plan names, as they are read. A mission file may carry
    /// a variant after its path (`m.toml@reference`); a built-in name is never read from a
    /// file, even where a file of that name lies about.
    fn input_files(&self) -> impl Iterator<Item = &str> {
        let missions = self
            .missions
            .iter()
            .filter(|m| sim_hal::Mission::builtin(m).is_none())
            .map(|m| sim_hal::mission::Variant::of(m).0);
        let models = self.models.iter().filter(|m| sim_hal::SimulationModel::builtin(m).is_none());
        missions.chain(models.map(String::as_str))
    }

    /// The first mission or model file the plan names that is missing from the current
    /// directory but lies beside the plan file `path`.
    fn found_beside(&self, path: &Path) -> Option<String> {
        let dir = hal::host::directory_of(path);
        self.input_files().find_map(|name| {
            let file = Path::new(name);
            let beside = file.is_relative() && !file.exists() && dir.join(file).is_file();
            beside.then(|| name.to_string())
        })
    }

    /// Reads and checks the text of a plan file (`origin` names it in errors).
    pub fn parse(text: &str, origin: &str) -> Result<Plan> {
        let plan: Plan =
            toml::from_str(text).map_err(|e| anyhow::anyhow!("plan {origin}: {}", e.to_string().trim_end()))?;
        plan.check().with_context(|| format!("plan {origin}"))?;
        Ok(plan)
    }

    /// Checks the plan's sizes and every (method, mission) pair and model before any work.
    pub fn check(&self) -> Result<()> {
        self.check_sizes()?;
        self.check_distinct()?;
        // A directory name is at most 255 bytes on the usual file systems.
        if let Some(p) = self.planned().into_iter().find(|p| p.directory().len() > 255) {
            bail!(
                "mission {} names design directories of {} bytes ({}), more than a file system allows (255): \
                 give its file a shorter name",
                crate::text::shortened(&p.mission.escape_debug().to_string(), 80),
                p.directory().len(),
                crate::text::shortened(&p.directory().escape_debug().to_string(), 40)
            );
        }
        for mission in &self.missions {
            for model in &self.models {
                Scenario::load(mission, model)?;
            }
            let mission = crate::evaluate::scenario::load_mission(mission)?;
            for &method in &self.methods {
                design::check_method(method, Optimizer::Method, self.budget, &mission)?;
            }
        }
        Ok(())
    }

    /// Checks that no two entries name the same mission or the same model under two names (a
    /// built-in and a copy of its file, two paths to one file): the report would count it twice.
    fn check_distinct(&self) -> Result<()> {
        named_once("missions", "mission", &self.missions, crate::evaluate::scenario::load_mission)?;
        named_once("models", "model", &self.models, crate::evaluate::scenario::load_model)
    }

    /// Checks what can be checked without loading missions and models: a printable name,
    /// nothing empty, every size within bounds.
    fn check_sizes(&self) -> Result<()> {
        // The name is the report's title and the progress lines' label.
        if let Some(c) = hal::host::unprintable(&self.name, false) {
            bail!("the plan's name {:?} holds the control character {c:?}", self.name);
        }
        // Missions and models name the designs' directories, the progress lines, the report's
        // tables and its figures' files and titles (an SVG cannot even hold most control
        // characters): found by the twenty-second probe, a mission file's ESC reached them all.
        for (field, names) in [("missions", &self.missions), ("models", &self.models)] {
            if let Some((name, c)) = names.iter().find_map(|n| hal::host::unprintable(n, false).map(|c| (n, c))) {
                bail!(
                    "`{field}` names {name:?}, which holds the control character {c:?}: rename the file, and its entry in the plan"
                );
            }
        }
        for (field, empty) in [
            ("methods", self.methods.is_empty()),
            ("missions", self.missions.is_empty()),
            ("models", self.models.is_empty()),
        ] {
            if empty {
                bail!("`{field}` is empty: a plan needs at least one");
            }
        }
        for (field, names) in [
            ("methods", self.methods.iter().map(|m| m.name().to_string()).collect()),
            ("missions", self.missions.clone()),
            ("models", self.models.clone()),
        ] {
            if let Some((_, second)) = first_repeat(&names) {
                bail!("`{field}` names {} twice", names[second]);
            }
        }
        // Each mission and model names the report's figures of it (`boxplot-STEM`,
        // `friedman-STEM`): two of one stem would draw into one file (found by the twenty-third
        // probe: `mini2.toml` and a file named `mini2-toml-e8dedf7a`, its stem).
        for (field, names) in [("missions", &self.missions), ("models", &self.models)] {
            let stems: Vec<String> = names.iter().map(|n| file_stem(n)).collect();
            if let Some((first, second)) = first_repeat(&stems) {
                bail!(
                    "`{field}` names {:?} and {:?}, whose figures would have one file name ({}): rename one",
                    names[first],
                    names[second],
                    stems[second]
                );
            }
        }
        // Results key real-robot runs by `real`: a model of that name would pass its simulated
        // runs off as the robots'.
        if self.models.iter().any(|m| m == REAL_MODEL) {
            bail!(
                "`models` names `{REAL_MODEL}`, which is reserved for the real robots' runs (--import-real); rename the file"
            );
        }
        // Sizes bounded before anything is allocated from them.
        let limits = [
            ("designs", u64::from(self.designs), MAX_DESIGNS),
            ("evaluations", u64::from(self.evaluations), MAX_EVALUATIONS),
            ("budget", self.budget, MAX_BUDGET),
        ];
        for (name, value, max) in limits {
            hal::limits::count(name, value, max)?;
        }
        let total = self.methods.len() as u64 * self.missions.len() as u64 * u64::from(self.designs);
        if total > MAX_DESIGNS {
            bail!("the plan has {total} designs in all, more than the {MAX_DESIGNS} a plan may hold");
        }
        Ok(())
    }

    /// Every design of the plan, in id order.
    pub fn planned(&self) -> Vec<Planned> {
        let mut out = Vec::new();
        for (mission_index, mission) in self.missions.iter().enumerate() {
            for &method in &self.methods {
                for index in 0..self.designs {
                    out.push(Planned { id: out.len(), method, mission: mission.clone(), mission_index, index });
                }
            }
        }
        out
    }

    /// The seed of evaluation run `run` of design index `index` on mission `mission_index`
    /// under model `model_index` (common to every method).
    pub fn evaluation_seed(&self, mission_index: usize, index: u32, model_index: usize, run: u32) -> u64 {
        // Distinct for every (mission, index) while a plan has at most 100,000 designs per pair.
        const _: () = assert!(MAX_DESIGNS <= 100_000);
        let base = derive_seed(derive_seed(self.seed, 1 << 40), mission_index as u64 * 100_000 + u64::from(index));
        derive_seed(derive_seed(base, model_index as u64), u64::from(run))
    }

    /// Refuses any of `results` that is not what the plan's design of its id would have written: another
    /// design, budget or seed, a model the plan does not evaluate in, or not the plan's number
    /// of evaluation runs per model (a hand-edited or misplaced file would otherwise move the
    /// statistics without a word). The `real` model, imported from tracked runs, may hold any
    /// number of runs but none.
    pub fn check_results(&self, results: &[DesignResult]) -> Result<()> {
        let planned = self.planned();
        results.iter().try_for_each(|r| self.check_result(&planned, r))
    }

    /// [`check_results`](Self::check_results) for one result, `planned` being this plan's designs.
    fn check_result(&self, planned: &[Planned], r: &DesignResult) -> Result<()> {
        let fits =
            planned.get(r.id).is_some_and(|p| p.method == r.method && p.mission == r.mission && p.index == r.index);
        if !fits {
            bail!(
                "a result for design {} ({} on {}, #{}), which is not that design of this plan",
                r.id,
                r.method,
                r.mission,
                r.index
            );
        }
        let what = format!("the result of design {}", r.id);
        if r.budget != self.budget {
            bail!("{what} was designed with {} simulations, the plan says {}", r.budget, self.budget);
        }
        if r.seed != derive_seed(self.seed, r.id as u64) {
            bail!("{what} was designed with seed {}, not the one the plan gives it", r.seed);
        }
        for model in &self.models {
            match r.scores.get(model).map(Vec::len) {
                Some(n) if n == self.evaluations as usize => {}
                Some(n) => bail!("{what} has {n} runs under `{model}`, the plan says {}", self.evaluations),
                None => bail!("{what} has no scores under `{model}`"),
            }
        }
        if let Some(model) = r.scores.keys().find(|m| !self.models.contains(m) && *m != REAL_MODEL) {
            bail!("{what} has scores under `{}`, a model the plan does not evaluate in", model.escape_debug());
        }
        if r.scores.get(REAL_MODEL).is_some_and(Vec::is_empty) {
            bail!("{what} has an empty list of real-robot runs");
        }
        if let Some(revision) = r.optimisers.filter(|&v| v < crate::optimise::journal::OPTIMISERS_REVISED) {
            bail!(
                "{what} records optimisers of revision {revision}, which no build writes (the revision is recorded \
                 since {}; a result without it was made before)",
                crate::optimise::journal::OPTIMISERS_REVISED
            );
        }
        let plausible = r.seconds.is_finite() && r.seconds >= 0.0 && r.design_mean_score.abs() <= MAX_SCORE;
        if !plausible {
            bail!(
                "{what} records {} s and a mean of {:e}: not a design's (expected finite seconds ≥ 0 and a mean of at \
                 most {MAX_SCORE:e} in magnitude)",
                hal::limits::Shown(r.seconds),
                r.design_mean_score
            );
        }
        Ok(())
    }
}

/// [`Layout::design_controller`]'s checks and reading of `c`, the controller read from `path`,
/// against its result `r`.
fn as_designed(path: &Path, mut c: Controller, r: &DesignResult) -> Result<Controller> {
    if c.method != r.method {
        bail!("{}: its method is {}, design {}'s is {}", path.display(), c.method, r.id, r.method);
    }
    let checksum = fsm_format::binary::checksum;
    let marked_otherwise = with_other_floor(&c).map(|other| checksum(&other));
    if r.controller_checksum.is_some_and(|recorded| recorded != checksum(&c) && Some(recorded) != marked_otherwise) {
        bail!("{}: it is not the controller design {} made (its checksum differs)", path.display(), r.id);
    }
    if let fsm_format::Body::Network(network) = &mut c.body
        && network.floor == fsm_format::FloorInputs::EachSensor
        && r.optimisers.is_some()
    {
        network.floor = fsm_format::FloorInputs::Filtered;
        tracing::warn!(
            "design {}'s network {} was designed with the filtered floor by a build (from a1e2b42 to 075f1e1) that \
             wrote it as a network of each sensor's level: read here as designed, but `evaluate`, `flash` and the \
             robots read the file; mark it with `gianduja controller convert {} NEW.gfsm --floor filtered`, then \
             move NEW.gfsm over it",
            r.id,
            hal::host::shown(path),
            crate::text::printable_line(&crate::text::path_word(path))
        );
    }
    Ok(c)
}

/// `controller` with a network's other floor inputs, if it is a network.
fn with_other_floor(controller: &Controller) -> Option<Controller> {
    let fsm_format::Body::Network(network) = &controller.body else { return None };
    let network = fsm_format::Network { floor: network.floor.other(), ..network.clone() };
    Some(Controller { body: fsm_format::Body::Network(network), ..controller.clone() })
}

/// Refuses two of `names` (the plan's `field`) that `load` to the same `what`.
pub(crate) fn named_once<T: PartialEq>(
    field: &str,
    what: &str,
    names: &[String],
    load: fn(&str) -> Result<T>,
) -> Result<()> {
    let loaded: Vec<T> = names.iter().map(|n| load(n)).collect::<Result<_>>()?;
    if let Some((first, second)) = first_repeat(&loaded) {
        bail!("`{field}` names one {what} twice: `{}` and `{}` are the same {what}", names[first], names[second]);
    }
    Ok(())
}

/// The first item equal to an earlier one: the index of that earlier one, then its own.
pub(crate) fn first_repeat<T: PartialEq>(items: &[T]) -> Option<(usize, usize)> {
    (0..items.len()).find_map(|i| items[..i].iter().position(|x| *x == items[i]).map(|first| (first, i)))
}

/// A design's score under `model`: the mean of its evaluation runs there, if it has any.
pub fn mean_score(scores: &BTreeMap<String, Vec<f64>>, model: &str) -> Option<f64> {
    let runs = scores.get(model).filter(|runs| !runs.is_empty())?;
    Some(runs.iter().sum::<f64>() / runs.len() as f64)
}

/// Where an experiment keeps its files.
#[derive(Debug, Clone)]
pub struct Layout {
    /// The experiment directory.
    pub root: PathBuf,
    /// Record the plan's mission and model files as they are now in `inputs.toml`, instead of
    /// checking them against it (`experiment --record-inputs`).
    pub record_inputs: bool,
}

impl Layout {
    /// The experiment directory `root`.
    pub fn at(root: impl Into<PathBuf>) -> Layout {
        Layout { root: root.into(), record_inputs: false }
    }

    /// The directory of every design's directory.
    pub fn designs_dir(&self) -> PathBuf {
        self.root.join("designs")
    }

    /// The plan the experiment runs, as it recorded it.
    pub fn plan_file(&self) -> PathBuf {
        self.root.join("plan.toml")
    }

    /// The directory of design `p`.
    pub fn design_dir(&self, p: &Planned) -> PathBuf {
        self.designs_dir().join(p.directory())
    }

    /// The result file of design `p`.
    pub fn result(&self, p: &Planned) -> PathBuf {
        self.design_dir(p).join(RESULT)
    }

    /// Every result present.
    pub fn results(&self) -> Result<Vec<DesignResult>> {
        let dir = self.designs_dir();
        let mut out = Vec::new();
        let entries = match std::fs::read_dir(&dir) {
            Ok(entries) => entries,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(out),
            Err(e) => bail!("{}: cannot list the designs: {e}", dir.display()),
        };
        // A link that leads nowhere is read, and said to be broken, not skipped (found by the
        // twenty-third probe: a design left out of the report without a word); so is a result
        // that cannot be looked at (a directory this user may not read).
        let mut paths: Vec<PathBuf> = Vec::new();
        for entry in entries {
            let entry = entry.with_context(|| format!("{}: cannot list the designs", dir.display()))?;
            let path = entry.path().join(RESULT);
            match path.symlink_metadata() {
                Ok(_) => paths.push(path),
                Err(e) if matches!(e.kind(), std::io::ErrorKind::NotFound | std::io::ErrorKind::NotADirectory) => {}
                Err(e) => bail!("cannot look at {}: {e}", path.display()),
            }
        }
        paths.sort();
        let mut seen: BTreeMap<usize, PathBuf> = BTreeMap::new();
        for p in paths {
            let result = read_result_file(&p)?;
            if let Some(first) = seen.insert(result.id, p.clone()) {
                bail!(
                    "{} and {} both hold the result of design {}; keep the one in the design's own directory",
                    first.display(),
                    p.display(),
                    result.id
                );
            }
            out.push(result);
        }
        // The report reads each controller from its design's own directory.
        for result in &out {
            let path = &seen[&result.id];
            let own = design_directory(result.id, &result.mission, result.method, result.index);
            let here = path.parent().and_then(Path::file_name).map(|n| n.to_string_lossy().into_owned());
            // In a directory named as the design's of its id, but for another mission, method or
            // index: the file was edited, not moved (found by the seventeenth probe).
            let edited = |h: &&str| *h != own && h.starts_with(&format!("{:04}-", result.id)) && names_a_design(h);
            if let Some(here) = here.as_deref().filter(edited) {
                bail!(
                    "{} says design {} is {} {} #{}, which its directory {here} is not: the file was edited; \
                     restore it, or remove the directory to design it again",
                    path.display(),
                    result.id,
                    result.mission,
                    result.method,
                    result.index
                );
            }
            if here.is_none_or(|name| name != own) {
                bail!(
                    "{} holds the result of design {}, whose directory is {}: move it back there",
                    path.display(),
                    result.id,
                    dir.join(&own).display()
                );
            }
        }
        Ok(out)
    }

    /// The result of design `p`.
    pub fn read_result(&self, p: &Planned) -> Result<DesignResult> {
        let path = self.result(p);
        if !path.exists() {
            bail!("design {} has no result yet ({})", p.id, path.display());
        }
        read_result_file(&path)
    }

    /// Writes the result of design `p`, atomically.
    pub fn write_result(&self, p: &Planned, result: &DesignResult) -> Result<()> {
        write_atomic(&self.result(p), serde_json::to_string_pretty(result)?.as_bytes())
    }

    /// The plan the directory holds.
    pub fn plan(&self) -> Result<Plan> {
        let path = self.plan_file();
        if !path.exists() {
            if self.root.is_file() {
                bail!("{} is a file, not an experiment directory (which holds plan.toml)", self.root.display());
            }
            if !self.root.is_dir() {
                bail!("{}: no such directory (an experiment directory holds plan.toml)", self.root.display());
            }
            bail!("{} has no plan.toml: not an experiment directory", self.root.display());
        }
        let text = crate::files::read_text(&path, crate::files::limit::CONFIG, "plan")?;
        let plan: Plan = toml::from_str(&text).with_context(|| format!("{} is not a plan", path.display()))?;
        plan.check_sizes().with_context(|| format!("{}", path.display()))?;
        Ok(plan)
    }

    /// Makes this directory `plan`'s experiment: records the plan where it holds none, refuses
    /// another plan, then checks (or first records) the plan's mission and model files.
    pub fn adopt(&self, plan: &Plan) -> Result<()> {
        std::fs::create_dir_all(self.designs_dir())
            .with_context(|| format!("cannot create {}", self.root.display()))?;
        // Made only if absent: of two processes of two plans starting on one new directory,
        // one records its plan and the other is refused by it.
        if !crate::files::create_atomic(&self.plan_file(), toml::to_string(plan)?.as_bytes())? {
            self.holds(plan)?;
        }
        self.check_inputs(plan)
    }

    /// The controller design `p` made, whose result is `r`. A controller of another method, or
    /// of another checksum than the result records, is not it (a file swapped in by hand); a
    /// network's file marked since for its other floor inputs (`controller convert --floor`)
    /// still is.
    ///
    /// A network of each sensor's level whose result records the optimisers' revision was
    /// designed with the filtered floor, by a build from a1e2b42 to 075f1e1 that wrote it as
    /// version 1 (docs/formats.md): it is returned as designed, and a warning says how to mark
    /// its file (found by the fifteenth session's review).
    pub fn design_controller(&self, p: &Planned, r: &DesignResult) -> Result<Controller> {
        let path = self.design_dir(p).join(&r.controller);
        let bytes = crate::files::read_bounded(&path, crate::files::limit::CONFIG, "controller")?;
        let c = fsm_format::binary::decode(&bytes).with_context(|| format!("{}", path.display()))?;
        as_designed(&path, c, r)
    }

    /// Refuses `plan` unless this directory holds it.
    fn holds(&self, plan: &Plan) -> Result<()> {
        let held = self.plan()?;
        if held != *plan {
            bail!(
                "{} already holds another plan (it differs in {}); use another directory",
                self.root.display(),
                differing_fields(&held, plan)?.join(", ")
            );
        }
        Ok(())
    }

    /// What [`Layout::adopt`] checks, for a command that adds to a finished experiment
    /// (`--import-real`), writing nothing: the directory holds `plan`, and the mission and model
    /// files are those it began with. Where it has no record of them (an experiment begun
    /// before the record existed) and the plan names files, it is refused, unless
    /// `--record-inputs` says to record them now.
    pub fn check(&self, plan: &Plan) -> Result<()> {
        self.holds(plan)?;
        let path = self.root.join(INPUTS);
        if !path.exists() && !self.record_inputs {
            if fingerprints(plan)?.is_empty() {
                return Ok(());
            }
            bail!(
                "{} is missing: the mission and model files this experiment was made with cannot be checked \
                 (if you know they are, say so with --record-inputs)",
                path.display()
            );
        }
        self.check_inputs(plan)
    }

    /// Refuses to go on when a mission or model file the plan names is not the file the
    /// experiment began with (edited since, or another file of that name seen from another
    /// directory): its designs would be scored on two missions and merged as one. The first
    /// call records each file's size and checksum in `inputs.toml`.
    pub fn check_inputs(&self, plan: &Plan) -> Result<()> {
        let path = self.root.join(INPUTS);
        let now = fingerprints(plan)?;
        let record = || write_atomic(&path, toml::to_string(&now)?.as_bytes());
        if self.record_inputs {
            if path.exists() {
                tracing::warn!("recording the plan's files anew in {}, as --record-inputs asks", path.display());
            }
            return record();
        }
        if path.exists() {
            return compare_inputs(&path, &now);
        }
        // Removed after designs began: the files they were made with are no longer known.
        // (Looked at again after the designs: another process starting beside this one may
        // have just written both.)
        if !now.is_empty() && self.has_begun()? && !path.exists() {
            bail!(
                "{} is missing, but designs have begun in {}: the mission and model files they were made \
                 with cannot be checked. Restore it, or run the plan in another directory (or, if you know \
                 the files are those the designs were made with, an experiment begun before this record \
                 existed, say so with --record-inputs)",
                path.display(),
                self.designs_dir().display()
            );
        }
        if path.exists() { compare_inputs(&path, &now) } else { record() }
    }

    /// Whether any design has begun here (its directory is there).
    fn has_begun(&self) -> Result<bool> {
        let dir = self.designs_dir();
        match std::fs::read_dir(&dir) {
            Ok(mut entries) => Ok(entries.next().is_some()),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(false),
            Err(e) => bail!("{}: cannot list the designs: {e}", dir.display()),
        }
    }
}

/// The file of an experiment directory that records its mission and model files.
const INPUTS: &str = "inputs.toml";

/// The model name under which results hold real-robot runs (imported from tracked runs).
pub const REAL_MODEL: &str = "real";
/// The built-in design model's name: the model designs are made in.
pub const DESIGN_MODEL: &str = "design";
/// The built-in pseudo-reality's name: the model the paper's transfer is measured in.
pub const PSEUDO_REALITY_MODEL: &str = "pseudo-reality";

/// "1234 bytes, crc32 0a1b2c3d" for each mission and model of `plan` that is a file.
fn fingerprints(plan: &Plan) -> Result<BTreeMap<String, String>> {
    let mut out = BTreeMap::new();
    for name in plan.input_files() {
        if Path::new(name).is_file() {
            let bytes = crate::files::read_bounded(Path::new(name), crate::files::limit::CONFIG, "mission or model")?;
            out.insert(name.to_string(), format!("{} bytes, crc32 {:08x}", bytes.len(), crc32fast::hash(&bytes)));
        }
    }
    Ok(out)
}

/// The top-level fields in which two plans differ.
fn differing_fields(a: &Plan, b: &Plan) -> Result<Vec<String>> {
    let (a, b) = (toml::Table::try_from(a)?, toml::Table::try_from(b)?);
    let keys: std::collections::BTreeSet<&String> = a.keys().chain(b.keys()).collect();
    Ok(keys.into_iter().filter(|k| a.get(*k) != b.get(*k)).map(|k| format!("`{k}`")).collect())
}

/// Refuses to go on unless `now`, the plan's input files as they are, is what the record at
/// `path` (`inputs.toml`) says the experiment began with.
fn compare_inputs(path: &Path, now: &BTreeMap<String, String>) -> Result<()> {
    let text = crate::files::read_text(path, crate::files::limit::CONFIG, "list of input files")?;
    let then: BTreeMap<String, String> =
        toml::from_str(&text).with_context(|| format!("{} is not a list of input files", path.display()))?;
    for (name, was) in &then {
        match now.get(name) {
            Some(is) if is == was => {}
            Some(is) => bail!(
                "{name} is not the file this experiment began with ({was}; now {is}): its designs would be \
                 scored on two different files. Restore it, or run the changed plan in another directory"
            ),
            // There, but not read by the plan: the record (or the plan) was edited.
            None if Path::new(name).exists() => bail!(
                "{} records {name}, a file the plan does not read: the record or the plan was edited, so this \
                 experiment's inputs cannot be checked. Restore it, or run the plan in another directory",
                path.display()
            ),
            None => bail!(
                "{name}, a file this experiment began with ({was}), is not there (from this directory); run from \
                 the directory the experiment was started in"
            ),
        }
    }
    // An entry missing (an emptied or edited record) would let that file change unseen.
    if let Some(name) = now.keys().find(|n| !then.contains_key(*n)) {
        bail!(
            "{} does not record {name}, a file the plan reads: the record was edited, so this experiment's \
             inputs cannot be checked. Restore it, or run the plan in another directory",
            path.display()
        );
    }
    Ok(())
}

fn read_result_file(path: &Path) -> Result<DesignResult> {
    let text = crate::files::read_text(path, crate::files::limit::LIST, "result file")?;
    let result: DesignResult =
        serde_json::from_str(&text).with_context(|| format!("{} is not a result file", path.display()))?;
    check_scores(&result.scores).with_context(|| format!("{}", path.display()))?;
    // Checked for every reader, not only the report's: a path would lead out of the design's
    // directory (`experiment --robot-schedule` read `../../x`; found by the thirteenth
    // session's review), and the robot schedule lists the file every design writes.
    if result.controller != CONTROLLER {
        bail!(
            "{}: names its controller {:?}: every design's is {CONTROLLER}, in the design's directory",
            path.display(),
            result.controller
        );
    }
    Ok(result)
}

/// Largest score magnitude a result may hold: far above any mission's (tens of thousands), far
/// below where sums and plot scales overflow.
pub const MAX_SCORE: f64 = 1e12;

/// Refuses scores that are not finite or beyond [`MAX_SCORE`] (a corrupt or hand-edited file).
pub fn check_scores(scores: &BTreeMap<String, Vec<f64>>) -> Result<()> {
    for (model, runs) in scores {
        if let Some((run, s)) = runs.iter().enumerate().find(|(_, s)| !(s.abs() <= MAX_SCORE)) {
            bail!("run {run} under {model} scores {s:e}, not a score (at most {MAX_SCORE:e} in magnitude)");
        }
    }
    Ok(())
}

/// Reports an experiment's progress.
pub trait Status {
    /// Design `p` starts; `done` designs are finished out of `total`.
    fn starting(&mut self, p: &Planned, done: usize, total: usize, eta_seconds: Option<f64>);
    /// Progress inside the current design.
    fn design_progress(&mut self) -> &mut dyn Progress;
}

/// Which designs of a plan a process runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Share {
    /// All of them.
    All,
    /// Only this one (a cluster job).
    Only(usize),
    /// Those whose id is `rank` modulo `ranks` (one MPI rank of several).
    Rank {
        /// This process's rank.
        rank: usize,
        /// How many ranks.
        ranks: usize,
    },
}

impl Share {
    fn includes(self, id: usize) -> bool {
        match self {
            Share::All => true,
            Share::Only(only) => id == only,
            Share::Rank { rank, ranks } => id % ranks.max(1) == rank,
        }
    }
}

/// Where `controller` is a design's controller in an experiment (beside the `result.json` that
/// names it), the checksum that result records for it; None elsewhere, or where the result
/// cannot be read or records none (results from before the checksum).
pub fn recorded_checksum(controller: &Path) -> Option<u32> {
    let result = read_result_file(&controller.parent()?.join(RESULT)).ok()?;
    (Path::new(&result.controller).file_name() == controller.file_name()).then_some(result.controller_checksum?)
}

/// An experiment stopped on Ctrl-C while it evaluated a designed controller: the design's
/// checkpoint is kept, and running the experiment again takes the design from it and evaluates
/// the controller anew.
#[derive(Debug, Clone, thiserror::Error)]
#[error(
    "design {design} interrupted while its controller was evaluated under the {model} model; its \
     checkpoint {} is kept, and the evaluation starts again from its first run",
    checkpoint.display()
)]
pub struct EvaluationInterrupted {
    /// The design's id.
    pub design: usize,
    /// The model being evaluated under.
    pub model: String,
    /// The design's checkpoint.
    pub checkpoint: std::path::PathBuf,
}

/// A design's controller, checkpoint and result, in its directory.
const CONTROLLER: &str = "controller.gfsm";
const CHECKPOINT: &str = "design.checkpoint";
const RESULT: &str = "result.json";

/// Runs `plan` in `layout` (the designs of `share`), skipping finished designs and resuming
/// interrupted ones.
pub fn run(
    plan: &Plan,
    layout: &Layout,
    share: Share,
    threads: usize,
    interrupt: &AtomicBool,
    status: &mut dyn Status,
) -> Result<()> {
    plan.check()?;
    let all = plan.planned();
    if let Share::Only(id) = share
        && id >= all.len()
    {
        bail!("design {id} does not exist: the plan has designs 0 to {}", all.len() - 1);
    }
    layout.adopt(plan)?;
    // Results held twice or out of place (a design's directory renamed by hand) are refused
    // before any design runs, not after one has run again beside them.
    plan.check_results(&layout.results()?).with_context(|| format!("experiment {}", layout.root.display()))?;
    let todo: Vec<&Planned> = all.iter().filter(|p| share.includes(p.id)).collect();
    let finished: Vec<bool> = todo.iter().map(|p| layout.result(p).exists()).collect();
    let mut done = finished.iter().filter(|&&f| f).count();
    let started = Instant::now();
    let mut ran = 0;
    let mut outdated = Vec::new();
    // Designs whose controller's place another file took while they ran.
    let mut kept = Vec::new();
    // Designs this process leaves (to another process, or to the build that began them): not
    // in its ETA.
    let mut left = 0;
    for (k, p) in todo.iter().copied().enumerate() {
        if layout.result(p).exists() {
            // Finished by another process since the start: done too.
            done += usize::from(!finished[k]);
            continue;
        }
        let dir = layout.design_dir(p);
        std::fs::create_dir_all(&dir)?;
        // The experiment's claim, then those `gianduja design --resume` of its checkpoint takes.
        let claims = match FileLock::take(&dir.join("lock"))? {
            Ok(lock) => {
                // (files, lock): dropped in that order, the reverse of the taking.
                crate::lock::take_design(&dir.join(CONTROLLER), &dir.join(CHECKPOINT))?.map(|files| (files, lock))
            }
            Err(holder) => Err(holder),
        };
        let _locks = match claims {
            Ok(locks) => locks,
            // The one design a cluster task was given is not done: its task must not succeed
            // (a requeued task whose node died would otherwise end as if it had run it).
            Err(holder) if matches!(share, Share::Only(_)) => {
                bail!("design {} is being run by {holder}, or was by a process that died there: not run", p.id)
            }
            Err(holder) => {
                tracing::warn!("design {} is being run by {holder}: left to it", p.id);
                left += 1;
                continue;
            }
        };
        // Another process may have finished it between the two looks.
        if layout.result(p).exists() {
            done += 1;
            continue;
        }
        let eta = (ran > 0).then(|| started.elapsed().as_secs_f64() / ran as f64 * (todo.len() - done - left) as f64);
        status.starting(p, done, todo.len(), eta);
        match run_design(plan, layout, p, threads, interrupt, status.design_progress()) {
            Ok(()) => {}
            // One an earlier build began cannot go on, but the others can (found by the
            // twenty-sixth probe: the first such design ended the whole experiment).
            Err(e) if e.is::<crate::optimise::journal::Outdated>() => {
                tracing::error!("design {}: {e}; left as it is, the others go on", p.id);
                outdated.push(p.id);
                left += 1;
                continue;
            }
            // A file put at its controller's place while it ran is not replaced; its checkpoint
            // is kept, and writes the design at once when the experiment runs again (found by
            // the fifteenth session's review: the design's own hint said `design --resume`,
            // which writes no result, so the experiment then designed it again).
            Err(e) => {
                let appeared = e.downcast::<design::Appeared>()?;
                tracing::error!(
                    "design {}: {} was put there while the design ran, and is not replaced; the others go on",
                    p.id,
                    hal::host::shown(&appeared.output)
                );
                kept.push(p.id);
                left += 1;
                continue;
            }
        }
        done += 1;
        ran += 1;
    }
    refuse_left(&kept, &outdated)
}

/// The end of an experiment that left designs: `kept`, whose controller's place a file took
/// while they ran, and `outdated`, begun by an earlier build.
fn refuse_left(kept: &[usize], outdated: &[usize]) -> Result<()> {
    let ids = |designs: &[usize]| designs.iter().map(usize::to_string).collect::<Vec<_>>().join(", ");
    if !kept.is_empty() {
        bail!(
            "not finished, a file is where its controller goes (see above): design {}. Move that file away and run \
             the experiment again: the design's checkpoint writes it at once",
            ids(kept)
        );
    }
    if !outdated.is_empty() {
        bail!(
            "not run, begun by an earlier build (see above): design {}. Remove the design.checkpoint in a design's \
             directory to design it afresh with this build, or finish the experiment with the build that began it",
            ids(outdated)
        );
    }
    Ok(())
}

fn run_design(
    plan: &Plan,
    layout: &Layout,
    p: &Planned,
    threads: usize,
    interrupt: &AtomicBool,
    progress: &mut dyn Progress,
) -> Result<()> {
    // The directory is made by `run`, which claims the design there first.
    // The controller's, the log's and the checkpoint's paths absolute, as `design` makes them:
    // the checkpoint keeps them, and `design --resume` of it from another directory wrote under
    // that one, where a likewise named path was (found by the twenty-sixth probe). The mission
    // stays as the plan names it (a moved experiment resumes with it).
    let relative = layout.design_dir(p);
    let dir = std::path::absolute(&relative).with_context(|| format!("locating {}", relative.display()))?;
    let (output, checkpoint) = (dir.join(CONTROLLER), dir.join(CHECKPOINT));
    let request = Request {
        mission: p.mission.clone(),
        method: p.method,
        budget: plan.budget,
        seed: derive_seed(plan.seed, p.id as u64),
        model: DESIGN_MODEL.into(),
        optimizer: Optimizer::Method,
        output,
        log: Some(dir.join("design.jsonl")),
    };
    let start = Instant::now();
    let resume = checkpoint.exists();
    // The design's directory is the experiment's: what its controller's file holds (a design that
    // ended before its result was written) is the design's to replace.
    let replaces = crate::files::held(&request.output);
    let outcome = design::design(
        &request,
        RunOptions { threads, checkpoint: checkpoint.clone(), resume, interrupt, stop_after: None, replaces },
        progress,
    )?;
    let mut scores = std::collections::BTreeMap::new();
    for (m, model) in plan.models.iter().enumerate() {
        let engine = Threads::new(Scenario::load(&p.mission, model)?, threads);
        let seeds: Vec<u64> =
            (0..plan.evaluations).map(|e| plan.evaluation_seed(p.mission_index, p.index, m, e)).collect();
        let tasks: Vec<Task<'_>> =
            seeds.iter().map(|&s| Task { controller: &outcome.controller, run_seed: s }).collect();
        // In parts, so that Ctrl-C (or a cluster's SIGTERM) stops the evaluation within one
        // (found by the twenty-first probe: it ran to its end, and the process exited 0).
        let mut model_scores = Vec::with_capacity(tasks.len());
        for part in tasks.chunks(crate::optimise::design::part_size(&engine)) {
            if interrupt.load(std::sync::atomic::Ordering::SeqCst) {
                return Err(EvaluationInterrupted {
                    design: p.id,
                    model: model.clone(),
                    checkpoint: checkpoint.clone(),
                }
                .into());
            }
            model_scores.extend(engine.scores(part)?);
        }
        scores.insert(model.clone(), model_scores);
    }
    let result = DesignResult {
        id: p.id,
        method: p.method,
        mission: p.mission.clone(),
        index: p.index,
        seed: request.seed,
        budget: plan.budget,
        controller: CONTROLLER.into(),
        controller_checksum: Some(fsm_format::binary::checksum(&outcome.controller)),
        design_mean_score: outcome.mean_score,
        scores,
        seconds: (outcome.earlier + start.elapsed()).as_secs_f64(),
        optimisers: Some(crate::optimise::journal::OPTIMISERS_REVISED),
    };
    layout.write_result(p, &result)?;
    let _ = std::fs::remove_file(&checkpoint);
    Ok(())
}

/// The randomized list of real-robot runs.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotSchedule {
    /// CSV: `order,design,method,mission,run,controller`.
    pub csv: String,
    /// Runs listed.
    pub runs: usize,
    /// Designs of the plan without a result yet: their controller is listed where it will be.
    pub undesigned: usize,
}

/// The randomized list of real-robot runs: one per design of the plan, in a random order fixed
/// by the plan's seed (so that it can be written before the designs end, and is the same after).
pub fn robot_schedule(plan: &Plan, layout: &Layout) -> RobotSchedule {
    let mut designs = plan.planned();
    let mut rng = generator(derive_seed(plan.seed, 1 << 41));
    rng.shuffle(&mut designs);
    let mut csv = String::from("order,design,method,mission,run,controller\n");
    for (order, p) in designs.iter().enumerate() {
        let controller = layout.design_dir(p).join(CONTROLLER).display().to_string();
        let (mission, controller) = (crate::text::csv_field(&p.mission), crate::text::csv_field(&controller));
        csv.push_str(&format!("{order},{},{},{mission},0,{controller}\n", p.id, p.method));
    }
    let undesigned = designs.iter().filter(|p| !layout.result(p).is_file()).count();
    RobotSchedule { csv, runs: designs.len(), undesigned }
}

/// A name made safe as a file name: anything but letters, digits, `-` and `_` becomes `-`
/// (mission and model names may be paths).
pub fn file_stem(name: &str) -> String {
    let stem: String = name.chars().map(|c| if plain_in_stem(c) { c } else { '-' }).collect();
    // A built-in name and its `@` variant stay as they read (`stop-reference`); a path gets a
    // checksum too, so that `a/b.toml`, `a-b.toml` and `a-b-toml` do not share a figure.
    let as_read = name.chars().all(|c| plain_in_stem(c) || c == '@');
    if as_read && stem.len() <= MAX_STEM {
        return stem;
    }
    let checksum = crc32fast::hash(name.as_bytes());
    // File names have a limit (255 bytes on most systems): a long name (a mission's deep path)
    // keeps its end, where the file's own name is.
    let keep = stem.len().min(MAX_STEM - 9);
    format!("{}-{checksum:08x}", &stem[stem.len() - keep..])
}

/// Whether `c` stays as it is in a [`file_stem`] (the others become `-`).
pub(crate) fn plain_in_stem(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '-' || c == '_'
}

/// The longest stem [`file_stem`] gives: room for a prefix such as `boxplot-` and an extension.
const MAX_STEM: usize = 120;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_robot_schedule_counts_what_is_not_designed_and_quotes_its_paths() {
        let text = "name = \"p\"\nmethods = [\"gianduja\"]\nmissions = [\"stop\"]\ndesigns = 3\nbudget = 1350\nseed = 3\nevaluations = 1\nmodels = [\"design\"]\n";
        let plan = Plan::parse(text, "test").unwrap();
        let root = std::env::temp_dir().join(format!("gianduja-schedule-{},\"x\"", std::process::id()));
        let layout = Layout::at(root.clone());
        let schedule = robot_schedule(&plan, &layout);
        assert_eq!((schedule.runs, schedule.undesigned), (3, 3));
        let rows: Vec<&str> = schedule.csv.lines().skip(1).collect();
        assert_eq!(rows.len(), 3);
        assert!(rows.iter().all(|r| r.ends_with("controller.gfsm\"") && r.contains(",\"\"x\"\"/designs/")), "{rows:?}");
        let done = &plan.planned()[1];
        std::fs::create_dir_all(layout.design_dir(done)).unwrap();
        std::fs::write(layout.result(done), "{}").unwrap();
        assert_eq!(robot_schedule(&plan, &layout).undesigned, 2, "a result file counts as designed");
        assert_eq!(robot_schedule(&plan, &layout).csv, schedule.csv, "the same order before and after");
        std::fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn a_design_s_controller_is_known_by_the_checksum_its_result_records() {
        let dir = std::env::temp_dir().join(format!("gianduja-recorded-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let result = DesignResult {
            id: 0,
            method: Method::Gianduja,
            mission: "stop".into(),
            index: 0,
            seed: 1,
            budget: 1350,
            controller: CONTROLLER.into(),
            controller_checksum: Some(0x1a2b_3c4d),
            design_mean_score: 0.0,
            scores: BTreeMap::new(),
            seconds: 1.0,
            optimisers: Some(5),
        };
        std::fs::write(dir.join(RESULT), serde_json::to_string(&result).unwrap()).unwrap();
        assert_eq!(recorded_checksum(&dir.join(CONTROLLER)), Some(0x1a2b_3c4d));
        assert_eq!(recorded_checksum(&dir.join("other.gfsm")), None, "the result names another file");
        let older = DesignResult { controller_checksum: None, ..result };
        std::fs::write(dir.join(RESULT), serde_json::to_string(&older).unwrap()).unwrap();
        assert_eq!(recorded_checksum(&dir.join(CONTROLLER)), None, "a result from before the checksum");
        std::fs::write(dir.join(RESULT), "not json").unwrap();
        assert_eq!(recorded_checksum(&dir.join(CONTROLLER)), None);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_import_checks_the_experiment_and_writes_nothing_else() {
        // Found by the thirteenth probe: `--import-real` scored real runs on a mission edited
        // since the experiment began; checking it first must not write a record either.
        let root = std::env::temp_dir().join(format!("gianduja-check-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(&root).unwrap();
        let mission = root.join("my-stop.toml");
        let stop = sim_hal::mission::BUILTIN[1].1;
        std::fs::write(&mission, stop).unwrap();
        let text = |mission: &str| {
            format!(
                "name = \"p\"\nmethods = [\"gianduja\"]\nmissions = [{mission:?}]\ndesigns = 1\nbudget = 1350\nseed = 3\nevaluations = 1\nmodels = [\"design\"]\n"
            )
        };
        let plan = Plan::parse(&text(mission.to_str().unwrap()), "test").unwrap();
        let layout = Layout::at(root.join("exp"));
        assert!(format!("{:#}", layout.check(&plan).unwrap_err()).contains("no such directory"));
        assert!(!layout.root.exists(), "nothing made");
        layout.adopt(&plan).unwrap();
        layout.check(&plan).unwrap();
        std::fs::write(&mission, stop.replace("constant = 48000", "constant = 99000")).unwrap();
        let e = format!("{:#}", layout.check(&plan).unwrap_err());
        assert!(e.contains("is not the file this experiment began with"), "{e}");
        std::fs::write(&mission, stop).unwrap();
        let other = Plan::parse(&text(mission.to_str().unwrap()).replace("seed = 3", "seed = 4"), "test").unwrap();
        assert!(format!("{:#}", layout.check(&other).unwrap_err()).contains("already holds another plan"));
        // No record of the files: refused, and none written.
        std::fs::remove_file(layout.root.join(INPUTS)).unwrap();
        assert!(format!("{:#}", layout.check(&plan).unwrap_err()).contains("is missing"));
        assert!(!layout.root.join(INPUTS).exists());
        std::fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn a_network_the_window_s_builds_designed_is_read_as_designed_and_may_be_marked() {
        // The builds from a1e2b42 to 075f1e1 designed networks with the filtered floor and wrote
        // them as version 1, the version of each sensor's level; their results record the
        // optimisers' revision, which the builds before did not.
        let path = Path::new("designs/0000-stop-evocom-1/controller.gfsm");
        let mut network = fsm_format::Network::zeros(Method::EvoCom);
        network.weights[3] = 1.5;
        let written = Controller {
            method: Method::EvoCom,
            body: fsm_format::Body::Network(fsm_format::Network {
                floor: fsm_format::FloorInputs::EachSensor,
                ..network.clone()
            }),
        };
        let result = DesignResult {
            id: 0,
            method: Method::EvoCom,
            mission: "stop".into(),
            index: 0,
            seed: 1,
            budget: 1200,
            controller: CONTROLLER.into(),
            controller_checksum: Some(fsm_format::binary::checksum(&written)),
            design_mean_score: 0.0,
            scores: BTreeMap::new(),
            seconds: 1.0,
            optimisers: Some(5),
        };
        let floor = |c: &Controller| c.network().map(|n| n.floor);
        let read = as_designed(path, written.clone(), &result).unwrap();
        assert_eq!(floor(&read), Some(fsm_format::FloorInputs::Filtered));
        // Marked since (`controller convert --floor filtered`): still the design's, as designed.
        let marked = with_other_floor(&written).unwrap();
        assert_eq!(floor(&as_designed(path, marked, &result).unwrap()), Some(fsm_format::FloorInputs::Filtered));
        // A result of a build before a1e2b42 (no revision): each sensor, as it was designed.
        let before = DesignResult { optimisers: None, ..result.clone() };
        assert_eq!(
            floor(&as_designed(path, written.clone(), &before).unwrap()),
            Some(fsm_format::FloorInputs::EachSensor)
        );
        // Another network is not the design's.
        network.weights[3] = 2.5;
        let other = Controller { method: Method::EvoCom, body: fsm_format::Body::Network(network) };
        let e = as_designed(path, other, &result).unwrap_err().to_string();
        assert!(e.contains("it is not the controller design 0 made"), "{e}");
    }

    #[test]
    fn file_stems_are_plain_and_short_enough_for_any_file_system() {
        assert_eq!(file_stem("stop"), "stop");
        assert_eq!(file_stem("stop@reference"), "stop-reference");
        let path = file_stem("../my missions/stop.toml");
        assert!(path.starts_with("---my-missions-stop-toml-") && path.len() == 24 + 9, "{path}");
        for n in 100..=130 {
            let stem = file_stem(&format!("{}.toml", "m".repeat(n)));
            assert!(stem.len() <= MAX_STEM && stem.contains("-toml-"), "{n}: {stem}");
        }
        let names = ["a/b.toml", "a-b.toml", "a-b-toml", "a.b.toml"];
        let stems: std::collections::BTreeSet<String> = names.iter().map(|n| file_stem(n)).collect();
        assert_eq!(stems.len(), names.len(), "names that differ only in punctuation keep apart: {stems:?}");
        let deep = format!("{}/stop.toml", "very-long-folder/".repeat(20));
        let stem = file_stem(&deep);
        assert!(stem.len() == MAX_STEM && stem[..MAX_STEM - 9].ends_with("-stop-toml"), "{stem}");
        assert_ne!(stem, file_stem(&deep.replacen("very", "vary", 1)), "the checksum tells long names apart");
    }
}

//! The paper's own designs: the PFSM controllers behind the results of Hasselmann & Birattari
//! (2020), as published in the public repository KenN7/robots-thesis (`data/paper-designs.txt`
//! says which files and why). They serve as a reference group in reports and as realistic
//! controllers for benchmarks and checks.

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use fsm_format::{Controller, Method, automode};
use serde::{Deserialize, Serialize};

use crate::evaluate::engine::{Engine, Task, Threads};
use crate::evaluate::scenario::Scenario;
use crate::experiment::{Layout, Plan};

/// The data file: `[mission method]` groups of AutoMoDe strings, `#` comments.
pub const TEXT: &str = include_str!("../../data/paper-designs.txt");

/// One design of the paper.
#[derive(Debug, Clone)]
pub struct PaperDesign {
    /// The mission it was designed for (a built-in mission name).
    pub mission: String,
    /// Its method.
    pub method: Method,
    /// Its place in its group, from 0.
    pub index: usize,
    /// The controller.
    pub controller: Controller,
}

/// Every design of the data file, in file order.
pub fn designs() -> Result<Vec<PaperDesign>> {
    read_groups(TEXT, "paper designs")
}

/// Reads `[MISSION METHOD]` groups of AutoMoDe strings (the format of the data file; `#` starts
/// a comment line), each design with its place in its group. `origin` names the text in errors.
pub fn read_groups(text: &str, origin: &str) -> Result<Vec<PaperDesign>> {
    let mut out = Vec::new();
    let mut group: Option<(String, Method, usize)> = None;
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        if let Some(header) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            let words: Vec<&str> = header.split_whitespace().collect();
            let [mission, method] = words[..] else {
                bail!("{origin}, line {}: expected `[MISSION METHOD]`, found `{line}`", n + 1);
            };
            if let Some((bare, _)) = mission.split_once('@') {
                // The group names what a controller was designed for; the variant is the
                // command's to choose (`parity` runs MISSION@argos).
                bail!("{origin}, line {}: `{mission}`: a group names a built-in mission alone (`{bare}`)", n + 1);
            }
            if sim_hal::Mission::builtin(mission).is_none() {
                bail!("{origin}, line {}: `{mission}` is not a built-in mission", n + 1);
            }
            let method: Method = method.parse().with_context(|| format!("{origin}, line {}", n + 1))?;
            group = Some((mission.to_string(), method, 0));
            continue;
        }
        let Some((mission, method, index)) = &mut group else {
            bail!("{origin}, line {}: a controller before any `[MISSION METHOD]` group", n + 1);
        };
        let controller = automode::parse(*method, line, automode::Options::default())
            .with_context(|| format!("{origin}, line {}", n + 1))?
            .controller;
        out.push(PaperDesign { mission: mission.clone(), method: *method, index: *index, controller });
        *index += 1;
    }
    Ok(out)
}

/// The designs of `method` for `mission`.
pub fn of(mission: &str, method: Method) -> Result<Vec<PaperDesign>> {
    Ok(designs()?.into_iter().filter(|d| d.mission == mission && d.method == method).collect())
}

/// The paper's designs of one (mission, method) of a plan, scored as the plan scores its own:
/// design k on the evaluation runs of the plan's design index k, so that both groups meet the
/// same initial conditions. A field this build does not know is an error, as in a result file:
/// a file edited by hand or written by another version is not read as something it is not.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperScores {
    /// The mission.
    pub mission: String,
    /// The method.
    pub method: Method,
    /// The plan's seed, from which the evaluation runs' seeds come.
    pub seed: u64,
    /// Per design, in the data file's order: the evaluation scores per model.
    pub designs: Vec<BTreeMap<String, Vec<f64>>>,
}

impl PaperScores {
    /// Each design's mean score under `model` (designs without runs there left out).
    pub fn means(&self, model: &str) -> Vec<f64> {
        self.designs.iter().filter_map(|d| crate::experiment::mean_score(d, model)).collect()
    }

    /// Whether these are the scores `plan` would give (mission, method), every design with
    /// each of the plan's models and evaluation runs; else what differs.
    fn mismatch(&self, plan: &Plan, mission: &str, method: Method, designs: usize) -> Option<String> {
        if self.mission != mission || self.method != method {
            return Some(format!("it holds {} on {}", self.method, self.mission));
        }
        if self.seed != plan.seed {
            return Some(format!("its runs come from seed {}, the plan's seed is {}", self.seed, plan.seed));
        }
        if self.designs.len() != designs {
            return Some(format!("it holds {} designs, the data file {designs}", self.designs.len()));
        }
        let runs = plan.evaluations as usize;
        for model in &plan.models {
            if self.designs.iter().any(|d| d.get(model).is_none_or(|r| r.len() != runs)) {
                return Some(format!("not every design has {runs} run(s) under {model}"));
            }
        }
        if let Some(model) = self.designs.iter().flat_map(|d| d.keys()).find(|m| !plan.models.contains(m)) {
            return Some(format!("it has runs under {model}, a model the plan does not evaluate in"));
        }
        self.designs.iter().find_map(|d| crate::experiment::check_scores(d).err().map(|e| e.to_string()))
    }
}

/// The paper's designs for a plan's mission: those of its base name (`stop@reference` is STOP).
fn of_mission(mission: &str, method: Method) -> Result<Vec<PaperDesign>> {
    of(sim_hal::mission::Variant::of(mission).0, method)
}

/// Reads the scores file of (mission, method), refusing one that does not match the plan.
fn read_scores_file(file: &std::path::Path, plan: &Plan, mission: &str, method: Method) -> Result<PaperScores> {
    let text = crate::files::read_text(file, crate::files::limit::LIST, "paper scores")?;
    let scores: PaperScores =
        serde_json::from_str(&text).with_context(|| format!("{} is not a paper scores file", file.display()))?;
    let designs = of_mission(mission, method)?.len();
    if let Some(why) = scores.mismatch(plan, mission, method, designs) {
        bail!(
            "{}: not the scores of the paper's {method} designs for {mission} under this plan ({why}); \
             remove it and score them again with `gianduja experiment` and `--paper`",
            file.display()
        );
    }
    Ok(scores)
}

/// Where an experiment keeps the scores of the paper's designs for (mission, method).
fn scores_file(layout: &Layout, mission: &str, method: Method) -> PathBuf {
    layout.root.join("paper").join(format!("{}-{}.json", crate::experiment::file_stem(mission), method.name()))
}

/// Scores the paper's designs for every (mission, method) of `plan` that the data file has,
/// under every model of the plan, and returns the groups scored now; groups scored before are
/// kept. `progress` hears of each group before it starts.
pub fn score(plan: &Plan, layout: &Layout, threads: usize, mut progress: impl FnMut(&str)) -> Result<Vec<PaperScores>> {
    plan.check()?;
    let mut groups = Vec::new();
    for (mission_index, mission) in plan.missions.iter().enumerate() {
        for &method in &plan.methods {
            let group = of_mission(mission, method)?;
            if group.is_empty() {
                tracing::warn!("the paper has no {} designs for {mission}", method.paper_name());
            } else {
                groups.push((mission_index, mission, method, group));
            }
        }
    }
    // Refused before the experiment's directory is made, so that a plan with nothing to score
    // leaves nothing behind.
    if groups.is_empty() {
        bail!(
            "the paper has no designs for any method and mission of this plan (it has Chocolate, \
             Gianduja and GiandujaE on aggregation, stop and decision; Gianduja2, 2E, 3 and 3E on the \
             three beacon missions)"
        );
    }
    layout.adopt(plan)?;
    let mut scored = Vec::new();
    for (mission_index, mission, method, group) in groups {
        let file = scores_file(layout, mission, method);
        if file.exists() {
            read_scores_file(&file, plan, mission, method)?;
            continue;
        }
        progress(&format!("the paper's {} {} designs for {mission}", group.len(), method.paper_name()));
        let mut designs = vec![BTreeMap::new(); group.len()];
        for (m, model) in plan.models.iter().enumerate() {
            let engine = Threads::new(Scenario::load(mission, model)?, threads);
            for (k, d) in group.iter().enumerate() {
                let tasks: Vec<Task<'_>> = (0..plan.evaluations)
                    .map(|e| Task {
                        controller: &d.controller,
                        run_seed: plan.evaluation_seed(mission_index, k as u32, m, e),
                    })
                    .collect();
                designs[k].insert(model.clone(), engine.scores(&tasks)?);
            }
        }
        let scores = PaperScores { mission: mission.clone(), method, seed: plan.seed, designs };
        let text = serde_json::to_string_pretty(&scores)?;
        let written = [(file.as_path(), text.as_bytes(), crate::files::Mode::Data)];
        crate::files::write_all_atomic_making(file.parent().expect("in paper/"), &written)?;
        scored.push(scores);
    }
    Ok(scored)
}

/// The scores of the paper's designs that the experiment in `layout` holds, for `plan`'s
/// missions and methods.
pub fn read_scores(layout: &Layout, plan: &Plan) -> Result<Vec<PaperScores>> {
    let mut out = Vec::new();
    for mission in &plan.missions {
        for &method in &plan.methods {
            let file = scores_file(layout, mission, method);
            if !file.exists() {
                continue;
            }
            out.push(read_scores_file(&file, plan, mission, method)?);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_group_has_the_papers_fourteen_designs() {
        let all = designs().unwrap();
        assert_eq!(all.len(), 21 * 14);
        for mission in ["aggregation", "stop", "decision"] {
            for method in [Method::Chocolate, Method::Gianduja, Method::GiandujaE] {
                assert_eq!(of(mission, method).unwrap().len(), 14, "{mission} {method:?}");
            }
        }
        for mission in ["beacon-aggregation", "beacon-stop", "beacon-decision"] {
            for method in [Method::Gianduja2, Method::Gianduja2E, Method::Gianduja3, Method::Gianduja3E] {
                assert_eq!(of(mission, method).unwrap().len(), 14, "{mission} {method:?}");
            }
        }
    }

    /// A plan of one method on one mission, seed 3, that scores each design once.
    fn one_run_plan(method: &str, mission: &str) -> Plan {
        let text = format!(
            "name = \"p\"\nmethods = [\"{method}\"]\nmissions = [\"{mission}\"]\ndesigns = 1\nbudget = 1350\nseed = 3\nevaluations = 1\nmodels = [\"design\"]\n"
        );
        Plan::parse(&text, "test").unwrap()
    }

    #[test]
    fn paper_scores_are_kept_and_checked_against_the_plan() {
        let dir = std::env::temp_dir().join(format!("gianduja-paper-scores-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let plan = one_run_plan("gianduja", "stop@reference");
        let layout = Layout::at(dir.clone());
        // `stop@reference` is STOP: the paper's 14 Gianduja designs, one run each.
        let scored = score(&plan, &layout, 1, |_| {}).unwrap();
        assert_eq!(scored.len(), 1);
        assert_eq!(scored[0].means("design").len(), 14);
        assert_eq!(read_scores(&layout, &plan).unwrap(), scored);
        // A report of the paper's designs alone, before any design of ours has finished.
        let report = crate::experiment::report::Report::build(&dir).unwrap();
        assert_eq!(report.missions[0].groups.len(), 2, "ours (none yet) and the paper's");
        assert_eq!(report.missions[0].groups[1].1[0].1.len(), 14);
        // Scored groups are kept, not scored again.
        assert!(score(&plan, &layout, 1, |_| {}).unwrap().is_empty());
        // A file that is not what the plan would write is refused, naming it and the way out.
        let file = scores_file(&layout, "stop@reference", Method::Gianduja);
        let text = std::fs::read_to_string(&file).unwrap();
        std::fs::write(&file, text.replace("\"stop@reference\"", "\"decision\"")).unwrap();
        let e = format!("{:#}", read_scores(&layout, &plan).unwrap_err());
        assert!(e.contains("stop-reference-gianduja.json") && e.contains("remove it"), "{e}");
        assert!(score(&plan, &layout, 1, |_| {}).is_err(), "a bad file is not silently kept");
        std::fs::write(&file, text.replace("\"seed\": 3", "\"seed\": 4")).unwrap();
        assert!(format!("{:#}", read_scores(&layout, &plan).unwrap_err()).contains("from seed 4"));
        let mut huge: serde_json::Value = serde_json::from_str(&text).unwrap();
        huge["designs"][0]["design"][0] = serde_json::json!(1e308);
        std::fs::write(&file, huge.to_string()).unwrap();
        assert!(format!("{:#}", read_scores(&layout, &plan).unwrap_err()).contains("not a score"));
        let mut other: serde_json::Value = serde_json::from_str(&text).unwrap();
        other["designs"][0]["pseudo-reality"] = serde_json::json!([5.0]);
        std::fs::write(&file, other.to_string()).unwrap();
        let e = format!("{:#}", read_scores(&layout, &plan).unwrap_err());
        assert!(e.contains("runs under pseudo-reality, a model the plan does not evaluate in"), "{e}");
        // Found by the twelfth probe: a field no version writes was ignored.
        let mut extra: serde_json::Value = serde_json::from_str(&text).unwrap();
        extra["evaluations"] = serde_json::json!(99);
        std::fs::write(&file, extra.to_string()).unwrap();
        let e = format!("{:#}", read_scores(&layout, &plan).unwrap_err());
        assert!(e.contains("unknown field `evaluations`"), "{e}");
        std::fs::write(&file, "{").unwrap();
        assert!(format!("{:#}", read_scores(&layout, &plan).unwrap_err()).contains("not a paper scores file"));
        // A hand-edited plan with no methods is refused when read back, not left to panic later.
        std::fs::write(dir.join("plan.toml"), "name = \"p\"\nmethods = []\nmissions = [\"stop\"]\ndesigns = 1\nbudget = 1350\nseed = 3\nevaluations = 1\nmodels = [\"design\"]\n").unwrap();
        assert!(format!("{:#}", layout.plan().unwrap_err()).contains("`methods` is empty"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_plan_with_no_paper_designs_is_refused_before_its_directory_is_made() {
        // Found by a hostile-input probe: the refusal came after the directory was made.
        let dir = std::env::temp_dir().join(format!("gianduja-paper-none-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let plan = one_run_plan("evocom", "stop");
        let e = format!("{:#}", score(&plan, &Layout::at(dir.clone()), 1, |_| {}).unwrap_err());
        assert!(e.contains("the paper has no designs for any method and mission of this plan"), "{e}");
        assert!(!dir.exists(), "nothing is left behind");
    }
}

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
use crate::files::write_atomic;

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
    let mut out = Vec::new();
    let mut group: Option<(String, Method, usize)> = None;
    for (n, line) in TEXT.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        if let Some(header) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            let mut words = header.split_whitespace();
            let (Some(mission), Some(method), None) = (words.next(), words.next(), words.next()) else {
                bail!("paper designs, line {}: expected `[MISSION METHOD]`, found `{line}`", n + 1);
            };
            let method: Method = method.parse().with_context(|| format!("paper designs, line {}", n + 1))?;
            group = Some((mission.to_string(), method, 0));
            continue;
        }
        let Some((mission, method, index)) = &mut group else {
            bail!("paper designs, line {}: a controller before any `[MISSION METHOD]` group", n + 1);
        };
        let controller = automode::parse(*method, line, automode::Options::default())
            .with_context(|| format!("paper designs, line {}", n + 1))?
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
/// same initial conditions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PaperScores {
    /// The mission.
    pub mission: String,
    /// The method.
    pub method: Method,
    /// Per design, in the data file's order: the evaluation scores per model.
    pub designs: Vec<BTreeMap<String, Vec<f64>>>,
}

impl PaperScores {
    /// Each design's mean score under `model` (designs without runs there left out).
    pub fn means(&self, model: &str) -> Vec<f64> {
        self.designs
            .iter()
            .filter_map(|d| d.get(model).filter(|runs| !runs.is_empty()))
            .map(|runs| runs.iter().sum::<f64>() / runs.len() as f64)
            .collect()
    }
}

/// Where an experiment keeps the scores of the paper's designs for (mission, method).
fn scores_file(layout: &Layout, mission: &str, method: Method) -> PathBuf {
    layout.root.join("paper").join(format!("{}-{}.json", crate::experiment::report::file_stem(mission), method.name()))
}

/// Scores the paper's designs for every (mission, method) of `plan` that the data file has,
/// under every model of the plan, and returns the groups scored now; groups scored before are
/// kept. `progress` hears of each group before it starts.
pub fn score(plan: &Plan, layout: &Layout, threads: usize, mut progress: impl FnMut(&str)) -> Result<Vec<PaperScores>> {
    plan.check()?;
    layout.adopt(plan)?;
    let mut scored = Vec::new();
    for (mission_index, mission) in plan.missions.iter().enumerate() {
        for &method in &plan.methods {
            let file = scores_file(layout, mission, method);
            let group = of(mission, method)?;
            if group.is_empty() || file.exists() {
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
            let scores = PaperScores { mission: mission.clone(), method, designs };
            std::fs::create_dir_all(file.parent().expect("in paper/"))?;
            write_atomic(&file, serde_json::to_string_pretty(&scores)?.as_bytes())?;
            scored.push(scores);
        }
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
            let text = crate::files::read_text(&file, crate::files::limit::DATA, "paper scores")?;
            let scores: PaperScores = serde_json::from_str(&text)
                .with_context(|| format!("{} is not a paper scores file", file.display()))?;
            out.push(scores);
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
}

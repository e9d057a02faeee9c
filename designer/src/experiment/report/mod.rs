//! `gianduja report`: merges an experiment's result files into tables, figures and a report
//! (`report.md`, and `report.html` with every figure inline, readable offline).
//!
//! The report is data first ([`Report`], computed from the result files by [`Report::build`]):
//! `tables` turns the scores into its tables and tests, `render` draws its figures and renders
//! it as Markdown, HTML and CSV, and [`write_report`] writes them all.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use fsm_format::{Method, automode};

use crate::experiment::plots::Group;
use crate::experiment::stats::AverageRanks;
use crate::experiment::{DesignResult, Layout};
use crate::view::diagram;

mod render;
mod tables;

pub use render::markdown;
use render::{EARLIER_RESULTS_HEADER, Figures, HTML_START, RESULTS_HEADER, csv, html, is_report_figure};
use tables::{aggregate, mission_section, relative_medians};

/// What the report was built from, and the files it wrote.
#[derive(Debug, Clone)]
pub struct Written {
    /// `report.md`.
    pub markdown: PathBuf,
    /// `report.html`.
    pub html: PathBuf,
    /// `results.csv`.
    pub csv: PathBuf,
    /// Every figure (SVG and PNG).
    pub figures: Vec<PathBuf>,
    /// Designs found.
    pub designs: usize,
}

/// A table of text cells, as both renderings show it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    /// The first row.
    pub header: Vec<String>,
    /// The other rows, each as long as the header.
    pub rows: Vec<Vec<String>>,
}

/// One mission's section: its scores per method and model, their medians and the pairwise
/// Wilcoxon rank-sum tests per model.
#[derive(Debug, Clone)]
pub struct MissionSection {
    /// The mission's name (a built-in name or a path, as the plan gives it).
    pub mission: String,
    /// Per method: the design scores per model, as the boxplot draws them.
    pub groups: Vec<Group>,
    /// Median per method and model.
    pub medians: Table,
    /// Per model: the p-value of each pair of methods, the better one named where significant.
    pub tests: Vec<(String, Table)>,
    /// Per model, when the experiment scored the paper's designs (`experiment --paper`): each
    /// method's designs against the paper's of the same method, on the same runs.
    pub versus_paper: Vec<(String, Table)>,
    /// Per model after the first, when the paper's designs were scored: what each design loses
    /// from the first model (the design model) to it, ours against the paper's.
    pub transfer: Vec<(String, Table)>,
    /// Per model, when the paper's designs of two methods or more were scored: how often a
    /// study of a few designs per method would see the difference between the paper's groups
    /// (a share per pair of groups and number of designs, from subsamples of the paper's designs).
    pub power: Vec<(String, Table)>,
}

/// The Friedman test over missions under one model (blocks: mission × design index).
#[derive(Debug, Clone)]
pub struct Aggregate {
    /// The model.
    pub model: String,
    /// The test, when there are enough complete blocks.
    pub ranks: Option<AverageRanks>,
}

/// A designed controller, as the report shows it.
#[derive(Debug, Clone)]
pub struct DesignSection {
    /// The design's id in the plan.
    pub id: usize,
    /// "Design 3 — Gianduja on stop (#1)".
    pub heading: String,
    /// The controller.
    pub controller: fsm_format::Controller,
    /// Its AutoMoDe string, for a PFSM.
    pub automode: Option<String>,
    /// What each of its messages means (see [`diagram::message_account`]).
    pub messages: Vec<String>,
}

/// An experiment's report as data: everything [`write_report`] renders, computed from the result
/// files and nothing else.
#[derive(Debug, Clone)]
pub struct Report {
    /// The plan's name, or "Experiment report".
    pub title: String,
    /// One line on the plan: methods, missions, designs, budget, seed, evaluation.
    pub plan: String,
    /// Designs finished and planned.
    pub finished: (usize, usize),
    /// The plan's models, then `real` if any result has real-robot scores.
    pub models: Vec<String>,
    /// One section per mission.
    pub missions: Vec<MissionSection>,
    /// One Friedman test per model.
    pub aggregates: Vec<Aggregate>,
    /// The paper's Table 4: under which model, and the table.
    pub relative: (String, Table),
    /// The designed controllers that could be read.
    pub designs: Vec<DesignSection>,
    /// Every run's score, one row per run.
    pub runs: Vec<RunRow>,
}

/// One evaluation run, as `results.csv` holds it.
#[derive(Debug, Clone)]
pub struct RunRow {
    /// The design's id in the plan.
    pub design: usize,
    /// Its method.
    pub method: Method,
    /// Its mission.
    pub mission: String,
    /// Its index within (method, mission).
    pub index: u32,
    /// The model the run was simulated in (or `real`).
    pub model: String,
    /// The run's number under that model.
    pub run: usize,
    /// Its score.
    pub score: f64,
    /// The revision of the optimisers that made the design, where recorded.
    pub optimisers: Option<u32>,
}

impl Report {
    /// Computes the report of the experiment in `dir` from whatever result files exist.
    pub fn build(dir: &Path) -> Result<Report> {
        let layout = Layout::at(dir);
        let plan = layout.plan()?;
        let results = layout.results()?;
        plan.check_results(&results).with_context(|| format!("{}", dir.display()))?;
        let paper = crate::experiment::paper::read_scores(&layout, &plan)?;
        if results.is_empty() && paper.is_empty() {
            bail!("{} has no finished designs yet (and no scores of the paper's designs)", dir.display());
        }
        let mut models: Vec<String> = plan.models.clone();
        let real = results.iter().any(|r| r.scores.contains_key(super::REAL_MODEL));
        if real {
            models.push(super::REAL_MODEL.into());
        }
        let mut plan_text = plan_line(&plan, real);
        if let Some(mixed) = mixed_optimisers(&results) {
            tracing::warn!("{mixed}");
            plan_text = format!("{plan_text} Warning: {mixed}");
        }
        Ok(Report {
            title: if plan.name.trim().is_empty() { "Experiment report".to_string() } else { plan.name.clone() },
            plan: plan_text,
            finished: (results.len(), plan.planned().len()),
            missions: plan
                .missions
                .iter()
                .map(|m| mission_section(&results, &paper, &plan.methods, &models, m, plan.designs as usize))
                .collect(),
            aggregates: models.iter().map(|model| aggregate(&results, &plan, model)).collect(),
            relative: relative_medians(&results, &plan.methods, &plan.missions, &models),
            designs: design_sections(&layout, &plan, &results),
            models,
            runs: run_rows(&results),
        })
    }
}

/// One line on `plan`: methods, missions, designs, budget, seed, evaluation (and the real
/// robots' runs, where some were imported: `real`).
fn plan_line(plan: &crate::experiment::Plan, real: bool) -> String {
    // Real runs are as many as were tracked, not the plan's evaluations.
    let evaluated = plan.models.join(", ") + if real { "; and the runs of the real robots" } else { "" };
    let names = |methods: &[Method]| methods.iter().map(|m| m.paper_name()).collect::<Vec<_>>().join(", ");
    format!(
        "Plan: methods {}; missions {}; {} per pair, {} simulations each, seed {}; {} per model ({}); a design's score is the mean of its runs.",
        names(&plan.methods),
        plan.missions.join(", "),
        crate::text::counted(plan.designs as usize, "design"),
        plan.budget,
        plan.seed,
        crate::text::counted(plan.evaluations as usize, "evaluation run"),
        evaluated
    )
}

/// What the report says where `results` were designed by optimisers of different revisions
/// (an experiment finished by two builds: [`DesignResult::optimisers`]), naming the designs of
/// each; `None` where all are of one.
fn mixed_optimisers(results: &[DesignResult]) -> Option<String> {
    let mut by: std::collections::BTreeMap<Option<u32>, Vec<String>> = Default::default();
    for r in results {
        by.entry(r.optimisers).or_default().push(r.id.to_string());
    }
    if by.len() < 2 {
        return None;
    }
    let groups: Vec<String> = by
        .iter()
        .map(|(revision, ids)| match revision {
            Some(v) => format!("revision {v}: design {}", ids.join(", ")),
            None => format!(
                "before revision {} (not recorded): design {}",
                crate::optimise::journal::OPTIMISERS_REVISED,
                ids.join(", ")
            ),
        })
        .collect();
    Some(format!(
        "the designs were made by optimisers of different revisions, which draw other candidates \
         (docs/semantics.md, D8, D12-D16 and, for networks, E2); {}.",
        groups.join("; ")
    ))
}

/// Every evaluation run of `results`, one row each.
fn run_rows(results: &[DesignResult]) -> Vec<RunRow> {
    results
        .iter()
        .flat_map(|r| {
            r.scores.iter().flat_map(move |(model, scores)| {
                scores.iter().enumerate().map(move |(run, &score)| RunRow {
                    design: r.id,
                    method: r.method,
                    mission: r.mission.clone(),
                    index: r.index,
                    model: model.clone(),
                    run,
                    score,
                    optimisers: r.optimisers,
                })
            })
        })
        .collect()
}

/// The finished designs whose controller file reads back.
fn design_sections(layout: &Layout, plan: &crate::experiment::Plan, results: &[DesignResult]) -> Vec<DesignSection> {
    let planned = plan.planned();
    results
        .iter()
        .filter_map(|r| {
            let p = planned.get(r.id)?;
            let controller = match layout.design_controller(p, r) {
                Ok(c) => c,
                Err(e) => {
                    tracing::warn!("{e:#}; the report leaves design {} out of its controllers", r.id);
                    return None;
                }
            };
            Some(DesignSection {
                id: r.id,
                heading: format!("Design {} — {} on {} (#{})", r.id, r.method.paper_name(), r.mission, r.index),
                automode: automode::write(&controller).ok(),
                messages: diagram::message_account(&controller),
                controller,
            })
        })
        .collect()
}

/// Builds the report of the experiment in `dir` ([`Report::build`]) and writes it:
/// `results.csv`, the figures, `report.md` and `report.html`.
pub fn write_report(dir: &Path) -> Result<Written> {
    let report = Report::build(dir)?;
    let (csv_path, md_path, html_path) = (dir.join("results.csv"), dir.join("report.md"), dir.join("report.html"));
    let figures_dir = dir.join("figures");
    if figures_dir.exists() && !figures_dir.is_dir() {
        bail!("cannot create the figures' directory {}: a file of that name is there", figures_dir.display());
    }
    let figures = Figures::draw(&report)?;
    let figure_paths: Vec<PathBuf> = figures.files.iter().map(|(name, _)| figures_dir.join(name)).collect();
    // All checked before any is written: a report that fails leaves the last one whole.
    let mut outputs = vec![("results.csv", csv_path.as_path()), ("report.md", &md_path), ("report.html", &html_path)];
    if figures_dir.is_dir() {
        outputs.extend(figure_paths.iter().map(|p| ("figure", p.as_path())));
    }
    crate::files::check_outputs(&[], &outputs)?;
    // The report's files are its own: one that is a link would be written through, onto
    // whatever it points at (found by the eighteenth probe: a plan behind `report.md`; by the
    // twentieth: a `figures` directory that is a link).
    let is_link = |p: &Path| std::fs::symlink_metadata(p).is_ok_and(|m| m.is_symlink());
    if let Some(link) = outputs.iter().map(|(_, p)| *p).chain([figures_dir.as_path()]).find(|p| is_link(p)) {
        bail!(
            "{} is a symbolic link: the report writes its own files there, and would write through it; remove the link",
            hal::host::shown(link)
        );
    }
    refuse_foreign_outputs(&csv_path, &md_path, &html_path, &figure_paths)?;
    let (csv_text, md) = (csv(&report), markdown(&report));
    let html_text = html(&report, &md, &figures);
    // All or none: a full disk leaves the last report as it was, not half replaced.
    let mut files = vec![(csv_path.as_path(), csv_text.as_bytes()), (&md_path, md.as_bytes())];
    files.push((&html_path, html_text.as_bytes()));
    files.extend(figure_paths.iter().zip(&figures.files).map(|(path, (_, bytes))| (path.as_path(), &bytes[..])));
    let files: Vec<_> = files.into_iter().map(|(path, bytes)| (path, bytes, crate::files::Mode::Data)).collect();
    crate::files::write_all_atomic_making(&figures_dir, &files)?;
    remove_stale_figures(&figures_dir, &figure_paths);
    Ok(Written { markdown: md_path, html: html_path, csv: csv_path, figures: figure_paths, designs: report.finished.0 })
}

/// Refuses to write over a file at one of the report's paths that is not an earlier report's
/// (found by the twentieth probe: notes kept as `report.md`, a drawing of one's own at
/// `figures/boxplot-stop.svg`, were replaced without a word).
fn refuse_foreign_outputs(csv: &Path, md: &Path, html: &Path, figures: &[PathBuf]) -> Result<()> {
    let refuse = |what: &str, path: &Path, kind: &str, ours: &dyn Fn(&[u8]) -> bool| {
        hal::host::refuse_anothers(what, path, kind, ours).map_err(anyhow::Error::msg)
    };
    refuse("the results", csv, "a report's results", &|head| {
        [RESULTS_HEADER, EARLIER_RESULTS_HEADER].iter().any(|h| head.starts_with(h.as_bytes()))
    })?;
    refuse("the report", md, "a report", &|head| head.starts_with(b"# ") && contains(head, b"\nPlan: "))?;
    refuse("the report", html, "a report", &|head| head.starts_with(HTML_START.as_bytes()))?;
    // A figure of one's own under a report's figure name is not replaced either (found by the
    // twenty-third probe: a drawing at `figures/controller-0000.svg`).
    for figure in figures {
        refuse("the figure", figure, "a report's figure", &drawn_by_a_report)?;
    }
    Ok(())
}

/// Whether a file's first bytes are of a figure a report draws: a plot, or a controller's
/// diagram.
fn drawn_by_a_report(head: &[u8]) -> bool {
    crate::experiment::plots::is_plot(head) || crate::view::diagram::is_own_drawing(head)
}

fn contains(haystack: &[u8], needle: &[u8]) -> bool {
    haystack.windows(needle.len()).any(|w| w == needle)
}

/// Removes the figures of an earlier report that this one did not draw (a design whose result
/// was removed since, a test no longer possible), so that `figures/` shows this report only.
fn remove_stale_figures(dir: &Path, drawn: &[PathBuf]) {
    let ours = |name: &str| {
        is_report_figure(name) && hal::host::head(&dir.join(name), 4096).is_ok_and(|head| drawn_by_a_report(&head))
    };
    for path in crate::files::remove_stale(dir, ours, drawn) {
        tracing::info!("removed {}: this report has no such figure", path.display());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn designs_of_optimisers_of_two_revisions_are_said_to_be() {
        let of = |id: u32, optimisers| DesignResult { optimisers, ..tables::tests::result(id, &[1.0]) };
        assert_eq!(mixed_optimisers(&[of(0, Some(5)), of(1, Some(5))]), None);
        let said = mixed_optimisers(&[of(0, None), of(1, Some(5)), of(2, None)]).expect("two revisions");
        assert!(
            said.contains("before revision 5 (not recorded): design 0, 2") && said.contains("revision 5: design 1"),
            "{said}"
        );
    }
}

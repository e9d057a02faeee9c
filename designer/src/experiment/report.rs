//! `gianduja report`: merges an experiment's result files into tables, figures and a report
//! (`report.md`, and `report.html` with every figure inline, readable offline).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use fsm_format::{Method, automode};

use crate::experiment::paper::PaperScores;
use crate::experiment::plots::{self, BoxKind, Group, RankRow, boxplot, rank_plot};
use crate::experiment::stats::{AverageRanks, Summary, average_ranks, rank_sum, subsample_power};
use crate::experiment::{DesignResult, Layout, file_stem, plain_in_stem};
use crate::files::write_all_atomic;
use crate::text::{csv_field, md_text, md_unescape, split_unescaped};
use crate::view::diagram;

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

/// A designed controller's score under `model`: the mean of its evaluation runs. The statistics
/// compare design instances, so a design counts once however many runs the plan gives it.
fn design_score(r: &DesignResult, model: &str) -> Option<f64> {
    crate::experiment::mean_score(&r.scores, model)
}

fn scores_of(results: &[DesignResult], method: Method, mission: &str, model: &str) -> Vec<f64> {
    results
        .iter()
        .filter(|r| r.method == method && r.mission == mission)
        .filter_map(|r| design_score(r, model))
        .collect()
}

/// A sample's median to 0.1, or "–" for none.
fn median_text(sample: &[f64]) -> String {
    Summary::of(sample).map_or("–".into(), |s| format!("{:.1}", s.median))
}

fn p_text(p: f64) -> String {
    if p.is_nan() {
        "n/a".into()
    } else if p < 1e-4 {
        format!("{p:.1e}")
    } else {
        format!("{p:.4}")
    }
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
    /// Design id, method, mission, design index.
    pub design: usize,
    pub method: Method,
    pub mission: String,
    pub index: u32,
    /// The model, the run's number and its score.
    pub model: String,
    pub run: usize,
    pub score: f64,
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
        // Real runs are as many as were tracked, not the plan's evaluations.
        let evaluated = plan.models.join(", ") + if real { "; and the runs of the real robots" } else { "" };
        let names = |methods: &[Method]| methods.iter().map(|m| m.paper_name()).collect::<Vec<_>>().join(", ");
        let plan_line = format!(
            "Plan: methods {}; missions {}; {} designs per pair, {} simulations each, seed {}; {} evaluation run(s) per model ({}); a design's score is the mean of its runs.",
            names(&plan.methods),
            plan.missions.join(", "),
            plan.designs,
            plan.budget,
            plan.seed,
            plan.evaluations,
            evaluated
        );
        let runs = results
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
                    })
                })
            })
            .collect();
        Ok(Report {
            title: if plan.name.is_empty() { "Experiment report".to_string() } else { plan.name.clone() },
            plan: plan_line,
            finished: (results.len(), plan.designs().len()),
            missions: plan
                .missions
                .iter()
                .map(|m| mission_section(&results, &paper, &plan.methods, &models, m, plan.designs as usize))
                .collect(),
            aggregates: models.iter().map(|model| aggregate(&results, &plan, model)).collect(),
            relative: relative_medians(&results, &plan.methods, &plan.missions, &models),
            designs: design_sections(&layout, &plan, &results),
            models,
            runs,
        })
    }
}

fn mission_section(
    results: &[DesignResult],
    paper: &[PaperScores],
    methods: &[Method],
    models: &[String],
    mission: &str,
    designs: usize,
) -> MissionSection {
    let paper: Vec<&PaperScores> = paper.iter().filter(|p| p.mission == mission).collect();
    let ours = methods.iter().map(|&m| {
        let boxes = models.iter().map(|model| (BoxKind::of(model), scores_of(results, m, mission, model))).collect();
        (m.paper_name().to_string(), boxes)
    });
    let theirs = paper.iter().map(|p| {
        let boxes = models.iter().map(|model| (BoxKind::of(model), p.means(model))).collect();
        (format!("{} (paper)", p.method.paper_name()), boxes)
    });
    let groups: Vec<Group> = ours.chain(theirs).collect();
    let medians = Table {
        header: std::iter::once("method".to_string()).chain(models.iter().map(|m| format!("median ({m})"))).collect(),
        rows: groups
            .iter()
            .map(|(name, boxes)| {
                let medians = boxes.iter().map(|(_, v)| median_text(v));
                std::iter::once(name.clone()).chain(medians).collect()
            })
            .collect(),
    };
    // Under each model, every group (ours, then the paper's) against every other.
    let tests = models
        .iter()
        .enumerate()
        .map(|(j, model)| {
            let samples: Vec<(String, Vec<f64>)> =
                groups.iter().map(|(name, boxes)| (name.clone(), boxes[j].1.clone())).collect();
            (model.clone(), pairwise_tests(&samples))
        })
        .collect();
    let versus_paper = if paper.is_empty() {
        Vec::new()
    } else {
        models.iter().map(|model| (model.clone(), versus_paper(results, &paper, mission, model))).collect()
    };
    let power = if paper.len() < 2 {
        Vec::new()
    } else {
        models.iter().filter_map(|model| Some((model.clone(), power_table(&paper, model, designs)?))).collect()
    };
    // The reality gap: from the first model (the design model) to each other one.
    let transfer = match models.split_first() {
        Some((from, others)) if !paper.is_empty() => {
            others.iter().map(|to| (to.clone(), transfer_versus_paper(results, &paper, mission, from, to))).collect()
        }
        _ => Vec::new(),
    };
    MissionSection { mission: mission.to_string(), groups, medians, tests, versus_paper, transfer, power }
}

/// Subsamples drawn per cell of a power table: the share is then known to about ±1 %.
const POWER_DRAWS: usize = 2000;

/// For each pair of the paper's groups (the one with the higher median first): the share of
/// studies with n designs per method, drawn from the paper's designs, in which the first is
/// significantly better (two-sided rank-sum p < 0.05). Columns: the plan's number of designs and
/// 5, 8 and 10, each below the smaller group's size (a subsample of a whole group is no draw).
/// None where no group has more than one design under `model` (the paper's designs never ran
/// on the robots of model `real`): no study size can be drawn.
fn power_table(paper: &[&PaperScores], model: &str, designs: usize) -> Option<Table> {
    let groups: Vec<(&str, Vec<f64>)> = paper.iter().map(|p| (p.method.paper_name(), p.means(model))).collect();
    let smallest = groups.iter().map(|(_, v)| v.len()).min().unwrap_or(0);
    let mut sizes: Vec<usize> = [designs, 5, 8, 10].into_iter().filter(|&n| n > 0 && n < smallest).collect();
    sizes.sort_unstable();
    sizes.dedup();
    if sizes.is_empty() {
        return None;
    }
    let median = |v: &[f64]| Summary::of(v).map_or(f64::NEG_INFINITY, |s| s.median);
    let mut rows = Vec::new();
    for (i, a) in groups.iter().enumerate() {
        for b in &groups[i + 1..] {
            let (better, worse) = if median(&a.1) >= median(&b.1) { (a, b) } else { (b, a) };
            let cells = sizes.iter().map(|&n| {
                let seed = hal::rng::derive_seed(POWER_SEED, n as u64);
                subsample_power(&better.1, &worse.1, n, POWER_DRAWS, seed)
                    .map_or(String::new(), |p| format!("{:.0} %", 100.0 * p))
            });
            rows.push(std::iter::once(format!("{} over {}", better.0, worse.0)).chain(cells).collect());
        }
    }
    Some(Table {
        header: std::iter::once("the paper's designs".to_string())
            .chain(sizes.iter().map(|n| format!("{n} designs per method")))
            .collect(),
        rows,
    })
}

/// The seed of the power tables' subsamples: fixed, so that a report depends on its data only.
const POWER_SEED: u64 = 2020;

/// Each method's designs against the paper's under `model`: see [`ours_against_the_papers`].
fn versus_paper(results: &[DesignResult], paper: &[&PaperScores], mission: &str, model: &str) -> Table {
    ours_against_the_papers(paper, true, |p| (scores_of(results, p.method, mission, model), p.means(model)))
}

/// What each design loses from model `from` to model `to` (its mean score in `from` less its
/// mean score in `to`), each method's designs against the paper's: the reality gap, where `to`
/// stands for reality. A smaller loss is the better.
fn transfer_versus_paper(
    results: &[DesignResult],
    paper: &[&PaperScores],
    mission: &str,
    from: &str,
    to: &str,
) -> Table {
    let loss = |scores: &std::collections::BTreeMap<String, Vec<f64>>| {
        Some(crate::experiment::mean_score(scores, from)? - crate::experiment::mean_score(scores, to)?)
    };
    ours_against_the_papers(paper, false, |p| {
        let ours =
            results.iter().filter(|r| r.method == p.method && r.mission == mission).filter_map(|r| loss(&r.scores));
        (ours.collect(), p.designs.iter().filter_map(loss).collect())
    })
}

/// One row per paper group: the method, the medians of our sample and the paper's (from
/// `samples`), the two-sided rank-sum p-value, and which group is better where p < 0.05 (the
/// higher median if `higher_is_better`, else the lower).
fn ours_against_the_papers(
    paper: &[&PaperScores],
    higher_is_better: bool,
    samples: impl Fn(&PaperScores) -> (Vec<f64>, Vec<f64>),
) -> Table {
    let rows = paper
        .iter()
        .map(|p| {
            let (ours, theirs) = samples(p);
            let test = match (Summary::of(&ours), Summary::of(&theirs)) {
                (Some(a), Some(b)) => {
                    let t = rank_sum(&ours, &theirs);
                    let ours_better = (a.median >= b.median) == higher_is_better;
                    let better = if ours_better { "ours" } else { "the paper's" };
                    significance_cell(t.p_value, better)
                }
                _ => String::new(),
            };
            vec![
                p.method.paper_name().to_string(),
                format!("{} ({})", median_text(&ours), ours.len()),
                format!("{} ({})", median_text(&theirs), theirs.len()),
                test,
            ]
        })
        .collect();
    Table {
        header: ["method", "ours: median (designs)", "the paper's: median (designs)", "p"].map(String::from).to_vec(),
        rows,
    }
}

/// The level below which the report calls a difference significant.
const ALPHA: f64 = 0.05;

/// A test's cell: its p-value, with `*` and the better group where p < [`ALPHA`].
fn significance_cell(p: f64, better: &str) -> String {
    if p < ALPHA { format!("{}* ({better})", p_text(p)) } else { p_text(p) }
}

/// Two-sided rank-sum p-values of every pair of named samples; `*` and the better one where
/// p < 0.05.
fn pairwise_tests(samples: &[(String, Vec<f64>)]) -> Table {
    let rows = samples
        .iter()
        .enumerate()
        .map(|(i, (a, x))| {
            let cells = samples.iter().enumerate().map(|(j, (b, y))| {
                let (Some(sx), Some(sy)) = (Summary::of(x), Summary::of(y)) else { return String::new() };
                if i == j {
                    return String::new();
                }
                let t = rank_sum(x, y);
                let better = if sx.median >= sy.median { a } else { b };
                significance_cell(t.p_value, better)
            });
            std::iter::once(a.clone()).chain(cells).collect()
        })
        .collect();
    Table { header: std::iter::once(String::new()).chain(samples.iter().map(|(name, _)| name.clone())).collect(), rows }
}

fn aggregate(results: &[DesignResult], plan: &crate::experiment::Plan, model: &str) -> Aggregate {
    let mut blocks = Vec::new();
    for mission in &plan.missions {
        for index in 0..plan.designs {
            let block: Option<Vec<f64>> = plan
                .methods
                .iter()
                .map(|&m| {
                    results
                        .iter()
                        .find(|r| r.method == m && &r.mission == mission && r.index == index)
                        .and_then(|r| design_score(r, model))
                })
                .collect();
            blocks.extend(block);
        }
    }
    Aggregate { model: model.to_string(), ranks: average_ranks(&plan.methods, &blocks) }
}

/// The paper's Table 4 under the pseudo-reality (else the first model): each method's median
/// relative to Gianduja2's and Gianduja2E's (else to the first method's).
fn relative_medians(
    results: &[DesignResult],
    methods: &[Method],
    missions: &[String],
    models: &[String],
) -> (String, Table) {
    let pseudo_reality = crate::experiment::PSEUDO_REALITY_MODEL;
    let model = if models.iter().any(|m| m == pseudo_reality) { pseudo_reality } else { models[0].as_str() };
    let references: Vec<Method> = {
        let r: Vec<Method> =
            [Method::Gianduja2, Method::Gianduja2E].into_iter().filter(|m| methods.contains(m)).collect();
        if r.is_empty() { vec![methods[0]] } else { r }
    };
    let pairs: Vec<(Method, Method)> =
        references.iter().flat_map(|&r| methods.iter().filter(move |&&m| m != r).map(move |&m| (m, r))).collect();
    let median = |m: Method, mission: &str| Summary::of(&scores_of(results, m, mission, model)).map(|s| s.median);
    let header = std::iter::once("mission".to_string())
        .chain(pairs.iter().map(|(m, r)| format!("{} vs {}", m.paper_name(), r.paper_name())))
        .collect();
    let rows = missions
        .iter()
        .map(|mission| {
            let cells = pairs.iter().map(|&(m, r)| match (median(m, mission), median(r, mission)) {
                (Some(v), Some(r)) if r != 0.0 => format!("{:+.2} %", 100.0 * (v - r) / r.abs()),
                _ => "–".into(),
            });
            std::iter::once(mission.clone()).chain(cells).collect()
        })
        .collect();
    (model.to_string(), Table { header, rows })
}

/// The finished designs whose controller file reads back.
fn design_sections(layout: &Layout, plan: &crate::experiment::Plan, results: &[DesignResult]) -> Vec<DesignSection> {
    let planned = plan.designs();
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

/// The figures of a report, drawn: SVG text for the HTML, and the files (SVG and PNG) to write
/// in `figures/`.
struct Figures {
    /// One boxplot per mission section.
    boxplots: Vec<String>,
    /// One rank plot per aggregate that has a test.
    ranks: Vec<Option<String>>,
    /// One diagram per design section.
    diagrams: Vec<String>,
    /// File names in `figures/` and their contents.
    files: Vec<(String, Vec<u8>)>,
}

impl Figures {
    fn draw(report: &Report) -> Result<Figures> {
        let mut files = Vec::new();
        let mut both = |stem: String, drawn: plots::Drawn| {
            files.push((format!("{stem}.svg"), drawn.svg.clone().into_bytes()));
            files.push((format!("{stem}.png"), drawn.png));
            drawn.svg
        };
        let mut boxplots = Vec::new();
        for section in &report.missions {
            let drawn = boxplot(&section.mission, &section.groups)?;
            boxplots.push(both(format!("boxplot-{}", file_stem(&section.mission)), drawn));
        }
        let mut ranks = Vec::new();
        for a in &report.aggregates {
            let Some(r) = &a.ranks else {
                ranks.push(None);
                continue;
            };
            let rows: Vec<RankRow> = r
                .methods
                .iter()
                .zip(&r.ranks)
                .map(|(m, &rank)| (m.paper_name().to_string(), rank, r.half_width))
                .collect();
            let title = format!("Friedman, {} ({} blocks)", a.model, r.blocks);
            let drawn = rank_plot(&title, &rows, r.methods.len())?;
            ranks.push(Some(both(format!("friedman-{}", file_stem(&a.model)), drawn)));
        }
        let mut diagrams = Vec::new();
        for d in &report.designs {
            let svg = diagram::svg_with_ids(&d.controller, &format!("arrow-{}", d.id));
            files.push((format!("controller-{:04}.svg", d.id), svg.clone().into_bytes()));
            diagrams.push(svg);
        }
        Ok(Figures { boxplots, ranks, diagrams, files })
    }
}

/// Whether `name` in `figures/` has the name of a figure a report writes: `boxplot-STEM` and
/// `friedman-STEM` in SVG and PNG (a [`file_stem`]: letters, digits, `-` and `_`), and
/// `controller-NNNN.svg`. Any other file is left alone.
fn is_report_figure(name: &str) -> bool {
    let stem_of = |prefix: &str, extension: &str| name.strip_prefix(prefix).and_then(|n| n.strip_suffix(extension));
    let plain = |stem: &str, digits: bool| {
        !stem.is_empty() && stem.chars().all(|c| if digits { c.is_ascii_digit() } else { plain_in_stem(c) })
    };
    let plot = ["boxplot-", "friedman-"]
        .iter()
        .flat_map(|p| [stem_of(p, ".svg"), stem_of(p, ".png")])
        .any(|stem| stem.is_some_and(|s| plain(s, false)));
    plot || stem_of("controller-", ".svg").is_some_and(|s| plain(s, true))
}

fn markdown_table(md: &mut String, t: &Table) {
    if t.header.is_empty() {
        return;
    }
    let cells = |row: &[String]| row.iter().map(|c| md_text(c)).collect::<Vec<_>>().join(" | ");
    let _ = writeln!(md, "| {} |", cells(&t.header));
    let _ = writeln!(md, "|---|{}", "---|".repeat(t.header.len() - 1));
    for row in &t.rows {
        let _ = writeln!(md, "| {} |", cells(row));
    }
    md.push('\n');
}

/// One table per model, each after its caption.
fn captioned(md: &mut String, tables: &[(String, Table)], caption: impl Fn(&str) -> String) {
    for (model, table) in tables {
        let _ = writeln!(md, "{}\n", md_text(&caption(model)));
        markdown_table(md, table);
    }
}

/// The report as Markdown; its figures are the PNGs (and controller SVGs) in `figures/`.
pub fn markdown(report: &Report) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# {}\n", md_text(&report.title));
    let _ = writeln!(md, "{}\n", md_text(&report.plan));
    let _ = writeln!(md, "Designs finished: {} of {}.\n", report.finished.0, report.finished.1);
    for section in &report.missions {
        let mission = md_text(&section.mission);
        let _ = writeln!(md, "## {mission}\n");
        let _ = writeln!(md, "![{mission}](figures/boxplot-{}.png)\n", file_stem(&section.mission));
        markdown_table(&mut md, &section.medians);
        let from = report.models.first().map_or("", String::as_str);
        captioned(&mut md, &section.tests, |model| {
            format!("Wilcoxon rank-sum tests, {model} (two-sided; * = significant at 95 %, the better method named):")
        });
        captioned(&mut md, &section.versus_paper, |model| {
            format!(
                "Against the paper's own designs (designer/data/paper-designs.txt), {model}, on the same runs (two-sided rank-sum):"
            )
        });
        captioned(&mut md, &section.transfer, |model| {
            format!(
                "What each design loses from {from} to {model} (its mean score in {from} less its mean score in {model}; the smaller the better), against the paper's designs (two-sided rank-sum):"
            )
        });
        captioned(&mut md, &section.power, |model| {
            format!(
                "How often a study would see the paper's difference, {model}: the share of {POWER_DRAWS} studies, their designs drawn from the paper's without replacement, in which the first group is significantly better (p < 0.05):"
            )
        });
    }
    let _ = writeln!(md, "## Aggregate: Friedman test over missions\n");
    for a in &report.aggregates {
        let model = &md_text(&a.model);
        let Some(ranks) = &a.ranks else {
            let _ = writeln!(md, "{model}: not enough complete blocks for a Friedman test.\n");
            continue;
        };
        let _ = writeln!(md, "### {model}\n\n![Friedman {model}](figures/friedman-{}.png)\n", file_stem(&a.model));
        let _ = writeln!(
            md,
            "{} complete blocks, Friedman p = {}. Average ranks (lower is better) ± {:.3}:\n",
            ranks.blocks,
            p_text(ranks.p_value),
            ranks.half_width
        );
        for (m, r) in ranks.methods.iter().zip(&ranks.ranks) {
            let _ = writeln!(md, "- {}: {r:.3}", m.paper_name());
        }
        md.push('\n');
    }
    let (model, table) = &report.relative;
    let _ = writeln!(md, "## Relative medians ({})\n", md_text(model));
    let _ = writeln!(
        md,
        "(median of the method − median of the reference) / |median of the reference|, as the paper's Table 4.\n"
    );
    markdown_table(&mut md, table);
    let _ = writeln!(md, "## Designed controllers\n");
    for d in &report.designs {
        let _ = writeln!(md, "### {}\n\n![design {}](figures/controller-{:04}.svg)\n", md_text(&d.heading), d.id, d.id);
        if let Some(s) = &d.automode {
            let _ = writeln!(md, "`{s}`\n");
        }
        for line in &d.messages {
            let _ = writeln!(md, "- {}", md_text(line));
        }
        md.push('\n');
    }
    md
}

/// The report as one HTML page, readable offline: the Markdown's text, then every figure
/// inline. Every text from the plan or the results is escaped.
fn html(report: &Report, md: &str, figures: &Figures) -> String {
    let esc = diagram::escape;
    let mut body = String::new();
    for (section, svg) in report.missions.iter().zip(&figures.boxplots) {
        let _ = writeln!(body, "<h2>{}</h2>\n<figure>{svg}</figure>", esc(&section.mission));
    }
    let _ = writeln!(body, "<h2>Aggregate: Friedman test over missions</h2>");
    for (a, svg) in report.aggregates.iter().zip(&figures.ranks) {
        if let Some(svg) = svg {
            let _ = writeln!(body, "<h3>{}</h3>\n<figure>{svg}</figure>", esc(&a.model));
        }
    }
    let _ = writeln!(body, "<h2>Designed controllers</h2>");
    for (d, svg) in report.designs.iter().zip(&figures.diagrams) {
        let _ = writeln!(body, "<h3>{}</h3>\n<figure>{svg}</figure>", esc(&d.heading));
        if let Some(s) = &d.automode {
            let _ = writeln!(body, "<p><code>{}</code></p>", esc(s));
        }
        for line in &d.messages {
            let _ = writeln!(body, "<p>{}</p>", esc(line));
        }
    }
    format!(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{}</title><style>body{{font-family:sans-serif;max-width:1100px;margin:auto}} figure{{margin:0}} table{{border-collapse:collapse}} td,th{{border:1px solid #bbb;padding:2px 6px}}</style></head><body>\n{}\n<hr>\n{}\n</body></html>\n",
        esc(&report.title),
        markdown_to_html(md),
        body
    )
}

fn csv(report: &Report) -> String {
    let mut csv = String::from("design,method,mission,index,model,run,score\n");
    for r in &report.runs {
        let (mission, model) = (csv_field(&r.mission), csv_field(&r.model));
        let _ = writeln!(csv, "{},{},{mission},{},{model},{},{}", r.design, r.method, r.index, r.run, r.score);
    }
    csv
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
    std::fs::create_dir_all(&figures_dir)
        .with_context(|| format!("cannot create the figures' directory {}", figures_dir.display()))?;
    let (csv_text, md) = (csv(&report), markdown(&report));
    let html_text = html(&report, &md, &figures);
    // All or none: a full disk leaves the last report as it was, not half replaced.
    let mut files = vec![(csv_path.as_path(), csv_text.as_bytes()), (&md_path, md.as_bytes())];
    files.push((&html_path, html_text.as_bytes()));
    files.extend(figure_paths.iter().zip(&figures.files).map(|(path, (_, bytes))| (path.as_path(), &bytes[..])));
    write_all_atomic(&files)?;
    remove_stale_figures(&figures_dir, &figures);
    Ok(Written { markdown: md_path, html: html_path, csv: csv_path, figures: figure_paths, designs: report.finished.0 })
}

/// Removes the figures of an earlier report that this one did not draw (a design whose result
/// was removed since, a test no longer possible), so that `figures/` shows this report only.
fn remove_stale_figures(dir: &Path, figures: &Figures) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for entry in entries.filter_map(|e| e.ok()) {
        let name = entry.file_name().to_string_lossy().into_owned();
        let drawn = figures.files.iter().any(|(n, _)| *n == name);
        if !drawn && is_report_figure(&name) && entry.path().is_file() {
            match std::fs::remove_file(entry.path()) {
                Ok(()) => tracing::info!("removed {}: this report has no such figure", entry.path().display()),
                Err(e) => tracing::warn!("could not remove the old figure {}: {e}", entry.path().display()),
            }
        }
    }
}

/// A small Markdown-to-HTML conversion for the report's own Markdown: headings, tables, lists,
/// paragraphs and inline code. Images are skipped (the HTML has the figures inline).
fn markdown_to_html(md: &str) -> String {
    let esc = diagram::escape;
    let inline = |s: &str| {
        let mut out = String::new();
        for (i, part) in split_unescaped(s, '`').into_iter().map(|p| esc(&md_unescape(p))).enumerate() {
            if i % 2 == 1 {
                let _ = write!(out, "<code>{part}</code>");
            } else {
                out.push_str(&part);
            }
        }
        out
    };
    let mut out = String::new();
    let mut in_table = false;
    for line in md.lines() {
        if line.starts_with('|') {
            if line.starts_with("|---") {
                continue;
            }
            if !in_table {
                out.push_str("<table>\n");
                in_table = true;
            }
            let row = line.strip_prefix('|').unwrap_or(line);
            let row = row.strip_suffix('|').unwrap_or(row);
            let cells = split_unescaped(row, '|');
            let _ = writeln!(
                out,
                "<tr>{}</tr>",
                cells.iter().map(|c| format!("<td>{}</td>", inline(c.trim()))).collect::<String>()
            );
            continue;
        }
        if in_table {
            out.push_str("</table>\n");
            in_table = false;
        }
        if line.starts_with("![") {
            continue;
        }
        if let Some(h) = line.strip_prefix("### ") {
            // Per-design and per-model headings are repeated in the figures section.
            let _ = writeln!(out, "<h4>{}</h4>", inline(h));
        } else if let Some(h) = line.strip_prefix("## ") {
            let _ = writeln!(out, "<h3>{}</h3>", inline(h));
        } else if let Some(h) = line.strip_prefix("# ") {
            let _ = writeln!(out, "<h1>{}</h1>", inline(h));
        } else if let Some(item) = line.strip_prefix("- ") {
            let _ = writeln!(out, "<li>{}</li>", inline(item));
        } else if !line.trim().is_empty() {
            let _ = writeln!(out, "<p>{}</p>", inline(line));
        }
    }
    if in_table {
        out.push_str("</table>\n");
    }
    out
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::*;

    #[test]
    fn names_reach_markdown_as_text_and_html_unchanged() {
        let name = "T\n<img src=x onerror=alert(1)> [click](javascript:x) a|b `c` *d* &lt;";
        let md = md_text(name);
        assert_eq!(md, "T \\<img src=x onerror=alert(1)\\> \\[click\\](javascript:x) a\\|b \\`c\\` \\*d\\* \\&lt;");
        assert_eq!(md_unescape(&md), name.replace('\n', " "));
        // In a table cell and a heading the HTML page shows the name itself, escaped.
        let html = markdown_to_html(&format!("## {md}\n\n| {md} | 1 |\n|---|---|\n"));
        assert!(
            html.contains("<h3>T &lt;img src=x onerror=alert(1)&gt; [click](javascript:x) a|b `c` *d* &amp;lt;</h3>"),
            "{html}"
        );
        assert!(html.contains("<td>T &lt;img"), "{html}");
        assert_eq!(html.matches("<td>").count(), 2, "{html}");
    }

    fn result(index: u32, design_runs: &[f64]) -> DesignResult {
        DesignResult {
            id: index as usize,
            method: Method::Gianduja,
            mission: "stop".into(),
            index,
            seed: 1,
            budget: 1350,
            controller: "controller.gfsm".into(),
            controller_checksum: None,
            design_mean_score: 0.0,
            scores: [("design".to_string(), design_runs.to_vec())].into(),
            seconds: 1.0,
        }
    }

    #[test]
    fn a_design_counts_once_with_the_mean_of_its_runs() {
        let results = [result(0, &[1.0, 3.0]), result(1, &[10.0]), result(2, &[])];
        assert_eq!(scores_of(&results, Method::Gianduja, "stop", "design"), [2.0, 10.0]);
        assert!(scores_of(&results, Method::Gianduja, "stop", "pseudo-reality").is_empty());
        assert!(scores_of(&results, Method::Chocolate, "stop", "design").is_empty());
    }

    #[test]
    fn the_papers_designs_join_the_mission_as_a_reference_group() {
        let results: Vec<DesignResult> = (0..5).map(|k| result(k, &[100.0 + f64::from(k)])).collect();
        let runs = |v: f64| BTreeMap::from([("design".to_string(), vec![v, v + 2.0])]);
        let paper = PaperScores {
            mission: "stop".into(),
            method: Method::Gianduja,
            seed: 0,
            designs: (0..14).map(|k| runs(200.0 + f64::from(k))).collect(),
        };
        let elsewhere = PaperScores { mission: "decision".into(), ..paper.clone() };
        let models = ["design".to_string()];
        let section = mission_section(&results, &[paper, elsewhere], &[Method::Gianduja], &models, "stop", 5);
        assert_eq!(section.groups.len(), 2, "ours, then the paper's for this mission only");
        assert_eq!(section.groups[1].0, "Gianduja (paper)");
        assert_eq!(section.groups[1].1[0].1.len(), 14);
        assert_eq!(section.medians.rows[1], ["Gianduja (paper)", "207.5"]);
        assert_eq!(section.tests[0].1.header, ["", "Gianduja", "Gianduja (paper)"], "the paper's group is tested too");
        let (model, table) = &section.versus_paper[0];
        assert_eq!(model, "design");
        assert_eq!(table.rows[0][..3], ["Gianduja", "102.0 (5)", "207.5 (14)"]);
        assert!(table.rows[0][3].ends_with("* (the paper's)"), "{:?}", table.rows[0]);
        // Without the paper's scores, no such table.
        assert!(mission_section(&results, &[], &[Method::Gianduja], &models, "stop", 5).versus_paper.is_empty());
    }

    #[test]
    fn the_power_table_pairs_the_papers_groups_better_one_first() {
        let runs = |v: f64| BTreeMap::from([("design".to_string(), vec![v])]);
        let group = |method, offset: f64| PaperScores {
            mission: "stop".into(),
            method,
            seed: 0,
            designs: (0..14).map(|k| runs(f64::from(k) + offset)).collect(),
        };
        let (chocolate, gianduja) = (group(Method::Chocolate, 0.0), group(Method::Gianduja, 6.0));
        let models = ["design".to_string()];
        let section = mission_section(&[], &[chocolate.clone(), gianduja.clone()], &[], &models, "stop", 7);
        let (model, table) = &section.power[0];
        assert_eq!(model, "design");
        assert_eq!(
            table.header,
            [
                "the paper's designs",
                "5 designs per method",
                "7 designs per method",
                "8 designs per method",
                "10 designs per method"
            ]
        );
        assert_eq!(table.rows.len(), 1);
        assert_eq!(table.rows[0][0], "Gianduja over Chocolate");
        let shares: Vec<f64> = table.rows[0][1..].iter().map(|c| c.trim_end_matches(" %").parse().unwrap()).collect();
        assert!(shares.windows(2).all(|w| w[0] <= w[1]) && shares[0] > 0.0 && shares[3] <= 100.0, "{shares:?}");
        // A group alone has no pair; a model the paper's designs never ran in (the robots'
        // `real`) has no table at all, not one without columns.
        assert!(mission_section(&[], std::slice::from_ref(&gianduja), &[], &models, "stop", 7).power.is_empty());
        let with_real = ["design".to_string(), "real".to_string()];
        let both = mission_section(&[], &[chocolate, gianduja], &[], &with_real, "stop", 7);
        assert_eq!(both.power.iter().map(|(m, _)| m.as_str()).collect::<Vec<_>>(), ["design"]);
        // The table is in the Markdown.
        let report = Report {
            title: "t".into(),
            plan: String::new(),
            finished: (0, 0),
            models: models.to_vec(),
            missions: vec![section],
            aggregates: Vec::new(),
            relative: ("design".into(), Table::default()),
            designs: Vec::new(),
            runs: Vec::new(),
        };
        assert!(markdown(&report).contains("| Gianduja over Chocolate |"));
    }

    #[test]
    fn the_reality_gap_compares_what_each_design_loses_smaller_being_better() {
        // Ours lose 100 each from the design model to the pseudo-reality, the paper's 10 each.
        let results: Vec<DesignResult> = (0..5)
            .map(|k| {
                let mut r = result(k, &[1000.0 + f64::from(k)]);
                r.scores.insert("pseudo-reality".into(), vec![900.0 + f64::from(k)]);
                r
            })
            .collect();
        let runs =
            |v: f64| BTreeMap::from([("design".to_string(), vec![v]), ("pseudo-reality".to_string(), vec![v - 10.0])]);
        let paper = PaperScores {
            mission: "stop".into(),
            method: Method::Gianduja,
            seed: 0,
            designs: (0..14).map(|k| runs(2000.0 + f64::from(k) * 0.5)).collect(),
        };
        let models = ["design".to_string(), "pseudo-reality".to_string()];
        let section = mission_section(&results, &[paper], &[Method::Gianduja], &models, "stop", 5);
        assert_eq!(section.transfer.len(), 1, "one gap: design model to pseudo-reality");
        let (model, table) = &section.transfer[0];
        assert_eq!(model, "pseudo-reality");
        assert_eq!(table.rows[0][..3], ["Gianduja", "100.0 (5)", "10.0 (14)"]);
        assert!(table.rows[0][3].ends_with("* (the paper's)"), "the smaller loss is the better: {:?}", table.rows[0]);
        // One model: no gap to show.
        let section = mission_section(&results, &[], &[Method::Gianduja], &models[..1], "stop", 5);
        assert!(section.transfer.is_empty());
    }
}

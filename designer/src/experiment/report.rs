//! `gianduja report`: merges an experiment's result files into tables, figures and a report
//! (`report.md`, and `report.html` with every figure inline, readable offline).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use fsm_format::{Method, automode};

use crate::experiment::plots::{BoxKind, Group, RankRow, boxplot, rank_plot};
use crate::experiment::stats::{Summary, friedman, rank_sum};
use crate::experiment::{DesignResult, Layout};
use crate::files::write_atomic;
use crate::view::diagram;

/// A method's average rank in a Friedman test over blocks, with its 95 % interval half-width.
#[derive(Debug, Clone, PartialEq)]
pub struct AverageRanks {
    /// Methods in plan order.
    pub methods: Vec<Method>,
    /// Average rank of each (1 = best).
    pub ranks: Vec<f64>,
    /// Half-width of each interval: CD / (2b).
    pub half_width: f64,
    /// Blocks used.
    pub blocks: usize,
    /// Friedman p-value.
    pub p_value: f64,
}

/// The Friedman aggregate over `blocks` (each: one score per method, higher is better), with
/// the intervals the paper plots: r̄_j ± CD/(2b), CD = t_{0.975,(b−1)(k−1)} ·
/// sqrt(2(bA − ΣR²)/((b−1)(k−1))) on rank sums.
pub fn average_ranks(methods: &[Method], blocks: &[Vec<f64>]) -> Option<AverageRanks> {
    let b = blocks.len();
    let k = methods.len();
    if b < 2 || k < 2 {
        return None;
    }
    let costs: Vec<Vec<f64>> = blocks.iter().map(|row| row.iter().map(|s| -s).collect()).collect();
    let f = friedman(&costs);
    let cd = f.critical_difference(0.05);
    Some(AverageRanks {
        methods: methods.to_vec(),
        ranks: f.rank_sums.iter().map(|r| r / b as f64).collect(),
        half_width: cd / (2.0 * b as f64),
        blocks: b,
        p_value: f.p_value,
    })
}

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
    let runs = r.scores.get(model).filter(|runs| !runs.is_empty())?;
    Some(runs.iter().sum::<f64>() / runs.len() as f64)
}

fn scores_of(results: &[DesignResult], method: Method, mission: &str, model: &str) -> Vec<f64> {
    results
        .iter()
        .filter(|r| r.method == method && r.mission == mission)
        .filter_map(|r| design_score(r, model))
        .collect()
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

/// Builds the report of the experiment in `dir` from whatever result files exist.
pub fn report(dir: &Path) -> Result<Written> {
    let esc = diagram::escape;
    let layout = Layout { root: dir.to_path_buf() };
    let plan = layout.plan()?;
    let results = layout.results()?;
    if results.is_empty() {
        bail!("{} has no finished designs yet", dir.display());
    }
    let figures_dir = dir.join("figures");
    std::fs::create_dir_all(&figures_dir)?;
    let mut figures = Vec::new();
    let mut models: Vec<String> = plan.models.clone();
    if results.iter().any(|r| r.scores.contains_key("real")) {
        models.push("real".into());
    }

    // results.csv
    let mut csv = String::from("design,method,mission,index,model,run,score\n");
    for r in &results {
        for (model, scores) in &r.scores {
            for (e, s) in scores.iter().enumerate() {
                let _ = writeln!(csv, "{},{},{},{},{model},{e},{s}", r.id, r.method, r.mission, r.index);
            }
        }
    }
    let csv_path = dir.join("results.csv");
    write_atomic(&csv_path, csv.as_bytes())?;

    let mut md = String::new();
    let mut html_body = String::new();
    let title = if plan.name.is_empty() { "Experiment report".to_string() } else { plan.name.clone() };
    let _ = writeln!(md, "# {title}\n");
    let _ = writeln!(
        md,
        "Plan: methods {}; missions {}; {} designs per pair, {} simulations each, seed {}; {} evaluation run(s) per model ({}); a design's score is the mean of its runs.\n",
        plan.methods.iter().map(|m| m.paper_name()).collect::<Vec<_>>().join(", "),
        plan.missions.join(", "),
        plan.designs,
        plan.budget,
        plan.seed,
        plan.evaluations,
        models.join(", ")
    );
    let total = plan.designs().len();
    let _ = writeln!(md, "Designs finished: {} of {total}.\n", results.len());

    // Per mission: boxplots and pairwise Wilcoxon rank-sum tests.
    for mission in &plan.missions {
        let _ = writeln!(md, "## {mission}\n");
        let groups: Vec<Group> = plan
            .methods
            .iter()
            .map(|&m| {
                (
                    m.paper_name().to_string(),
                    models.iter().map(|model| (BoxKind::of(model), scores_of(&results, m, mission, model))).collect(),
                )
            })
            .collect();
        let base = figures_dir.join(format!("boxplot-{}", file_stem(mission)));
        let svg = boxplot(&base, mission, &groups)?;
        figures.push(base.with_extension("svg"));
        figures.push(base.with_extension("png"));
        let _ = writeln!(md, "![{mission}](figures/{}.png)\n", base.file_name().unwrap().to_string_lossy());
        let _ = writeln!(html_body, "<h2>{}</h2>\n<figure>{svg}</figure>", esc(mission));
        let _ = writeln!(
            md,
            "| method | {} |",
            models.iter().map(|m| format!("median ({m})")).collect::<Vec<_>>().join(" | ")
        );
        let _ = writeln!(md, "|---|{}", "---|".repeat(models.len()));
        for &m in &plan.methods {
            let medians: Vec<String> = models
                .iter()
                .map(|model| {
                    Summary::of(&scores_of(&results, m, mission, model))
                        .map_or("–".into(), |s| format!("{:.1}", s.median))
                })
                .collect();
            let _ = writeln!(md, "| {} | {} |", m.paper_name(), medians.join(" | "));
        }
        md.push('\n');
        for model in &models {
            let _ = writeln!(
                md,
                "Wilcoxon rank-sum tests, {model} (two-sided; * = significant at 95 %, the better method named):\n"
            );
            let _ =
                writeln!(md, "| | {} |", plan.methods.iter().map(|m| m.paper_name()).collect::<Vec<_>>().join(" | "));
            let _ = writeln!(md, "|---|{}", "---|".repeat(plan.methods.len()));
            for &a in &plan.methods {
                let mut row = vec![a.paper_name().to_string()];
                for &b in &plan.methods {
                    let (x, y) = (scores_of(&results, a, mission, model), scores_of(&results, b, mission, model));
                    if a == b || x.is_empty() || y.is_empty() {
                        row.push("".into());
                        continue;
                    }
                    let t = rank_sum(&x, &y);
                    let better = if Summary::of(&x).unwrap().median >= Summary::of(&y).unwrap().median { a } else { b };
                    row.push(if t.p_value < 0.05 {
                        format!("{}* ({})", p_text(t.p_value), better.paper_name())
                    } else {
                        p_text(t.p_value)
                    });
                }
                let _ = writeln!(md, "| {} |", row.join(" | "));
            }
            md.push('\n');
        }
    }

    // Aggregate Friedman test per model, blocks = (mission, design index).
    let _ = writeln!(md, "## Aggregate: Friedman test over missions\n");
    let _ = writeln!(html_body, "<h2>Aggregate: Friedman test over missions</h2>");
    for model in &models {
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
        let Some(ranks) = average_ranks(&plan.methods, &blocks) else {
            let _ = writeln!(md, "{model}: not enough complete blocks for a Friedman test.\n");
            continue;
        };
        let rows: Vec<RankRow> = plan
            .methods
            .iter()
            .zip(&ranks.ranks)
            .map(|(m, &r)| (m.paper_name().to_string(), r, ranks.half_width))
            .collect();
        let base = figures_dir.join(format!("friedman-{}", file_stem(model)));
        let svg = rank_plot(&base, &format!("Friedman, {model} ({} blocks)", ranks.blocks), &rows, plan.methods.len())?;
        figures.push(base.with_extension("svg"));
        figures.push(base.with_extension("png"));
        let _ = writeln!(md, "### {model}\n\n![Friedman {model}](figures/friedman-{}.png)\n", file_stem(model));
        let _ = writeln!(
            md,
            "{} complete blocks, Friedman p = {}. Average ranks (lower is better) ± {:.3}:\n",
            ranks.blocks,
            p_text(ranks.p_value),
            ranks.half_width
        );
        for (m, r) in plan.methods.iter().zip(&ranks.ranks) {
            let _ = writeln!(md, "- {}: {r:.3}", m.paper_name());
        }
        md.push('\n');
        let _ = writeln!(html_body, "<h3>{}</h3>\n<figure>{svg}</figure>", esc(model));
    }

    // Table 4: relative medians.
    let table_model = if models.iter().any(|m| m == "pseudo-reality") { "pseudo-reality" } else { models[0].as_str() };
    let references: Vec<Method> = {
        let r: Vec<Method> =
            [Method::Gianduja2, Method::Gianduja2E].into_iter().filter(|m| plan.methods.contains(m)).collect();
        if r.is_empty() { vec![plan.methods[0]] } else { r }
    };
    let _ = writeln!(md, "## Relative medians ({table_model})\n");
    let _ = writeln!(
        md,
        "(median of the method − median of the reference) / |median of the reference|, as the paper's Table 4.\n"
    );
    let _ = writeln!(
        md,
        "| mission | {} |",
        references
            .iter()
            .flat_map(|r| plan.methods.iter().filter(move |m| *m != r).map(move |m| format!(
                "{} vs {}",
                m.paper_name(),
                r.paper_name()
            )))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    let columns = references.iter().map(|r| plan.methods.len() - usize::from(plan.methods.contains(r))).sum::<usize>();
    let _ = writeln!(md, "|---|{}", "---|".repeat(columns));
    for mission in &plan.missions {
        let mut row = vec![mission.clone()];
        for &r in &references {
            let reference = Summary::of(&scores_of(&results, r, mission, table_model)).map(|s| s.median);
            for &m in plan.methods.iter().filter(|&&m| m != r) {
                let value = Summary::of(&scores_of(&results, m, mission, table_model)).map(|s| s.median);
                row.push(match (value, reference) {
                    (Some(v), Some(r)) if r != 0.0 => format!("{:+.2} %", 100.0 * (v - r) / r.abs()),
                    _ => "–".into(),
                });
            }
        }
        let _ = writeln!(md, "| {} |", row.join(" | "));
    }
    md.push('\n');

    // The designed controllers: diagrams and the meaning of their messages.
    let _ = writeln!(md, "## Designed controllers\n");
    let _ = writeln!(html_body, "<h2>Designed controllers</h2>");
    let planned = plan.designs();
    for r in &results {
        let Some(p) = planned.get(r.id) else { continue };
        let path = layout.design_dir(p).join(&r.controller);
        let Ok(bytes) = std::fs::read(&path) else { continue };
        let Ok(c) = fsm_format::binary::decode(&bytes) else { continue };
        let svg = diagram::svg_with_ids(&c, &format!("arrow-{}", r.id));
        let file = figures_dir.join(format!("controller-{:04}.svg", r.id));
        write_atomic(&file, svg.as_bytes())?;
        figures.push(file.clone());
        let heading = format!("Design {} — {} on {} (#{})", r.id, r.method.paper_name(), r.mission, r.index);
        let _ = writeln!(md, "### {heading}\n\n![design {}](figures/controller-{:04}.svg)\n", r.id, r.id);
        let _ = writeln!(html_body, "<h3>{}</h3>\n<figure>{svg}</figure>", esc(&heading));
        if let Ok(s) = automode::write(&c) {
            let _ = writeln!(md, "`{s}`\n");
            let _ = writeln!(html_body, "<p><code>{}</code></p>", esc(&s));
        }
        for line in diagram::message_account(&c) {
            let _ = writeln!(md, "- {line}");
            let _ = writeln!(html_body, "<p>{}</p>", esc(&line));
        }
        md.push('\n');
    }
    let md_path = dir.join("report.md");
    write_atomic(&md_path, md.as_bytes())?;
    let html = format!(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{}</title><style>body{{font-family:sans-serif;max-width:1100px;margin:auto}} figure{{margin:0}} table{{border-collapse:collapse}} td,th{{border:1px solid #bbb;padding:2px 6px}}</style></head><body>\n{}\n<hr>\n{}\n</body></html>\n",
        esc(&title),
        markdown_to_html(&md),
        html_body
    );
    let html_path = dir.join("report.html");
    write_atomic(&html_path, html.as_bytes())?;
    Ok(Written { markdown: md_path, html: html_path, csv: csv_path, figures, designs: results.len() })
}

/// A name made safe as a file name: anything but letters, digits, `-` and `_` becomes `-`
/// (mission and model names may be paths).
fn file_stem(name: &str) -> String {
    name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '-' }).collect()
}

/// A small Markdown-to-HTML conversion for the report's own Markdown: headings, tables, lists,
/// paragraphs and inline code. Images are skipped (the HTML has the figures inline).
fn markdown_to_html(md: &str) -> String {
    let esc = diagram::escape;
    let inline = |s: &str| {
        let mut out = String::new();
        for (i, part) in esc(s).split('`').enumerate() {
            if i % 2 == 1 {
                let _ = write!(out, "<code>{part}</code>");
            } else {
                out.push_str(part);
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
            let cells: Vec<&str> = line.trim_matches('|').split('|').collect();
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
    use super::*;

    #[test]
    fn average_ranks_and_intervals_worked_by_hand() {
        // Three blocks, A always best, C always worst: ranks 1, 2, 3; no within-block spread:
        // bA − ΣR² = 3·42 − (9 + 36 + 81) = 0, so the intervals have zero width.
        let methods = [Method::Gianduja, Method::Chocolate, Method::EvoCom];
        let blocks = vec![vec![30.0, 20.0, 10.0]; 3];
        let r = average_ranks(&methods, &blocks).unwrap();
        assert_eq!(r.ranks, [1.0, 2.0, 3.0]);
        assert_eq!(r.half_width, 0.0);
        // Swap A and B in one block: R = (4, 5, 9), A = 42, bA − ΣR² = 126 − 122 = 4, df = 4:
        // CD = t_{0.975,4}·sqrt(2·4/4) = 2.776445·1.414214; half = CD/6.
        let mut blocks = blocks;
        blocks[0] = vec![20.0, 30.0, 10.0];
        let r = average_ranks(&methods, &blocks).unwrap();
        assert!((r.ranks[0] - 4.0 / 3.0).abs() < 1e-12 && (r.ranks[1] - 5.0 / 3.0).abs() < 1e-12);
        assert!((r.half_width - 2.776445 * 2f64.sqrt() / 6.0).abs() < 1e-5, "{}", r.half_width);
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
}

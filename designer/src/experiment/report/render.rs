//! A report drawn and rendered as text: its figures (boxplots, rank plots, controller diagrams)
//! and their names in `figures/`, its Markdown, its HTML page and its CSV of every run.

use std::fmt::Write as _;

use anyhow::Result;

use super::tables::{POWER_DRAWS, p_text};
use super::{Report, Table};
use crate::experiment::plots::{self, RankRow, boxplot, rank_plot};
use crate::experiment::stats::ALPHA;
use crate::experiment::{file_stem, plain_in_stem};
use crate::text::{csv_field, md_text, md_unescape, split_unescaped};
use crate::view::diagram;

/// The figures of a report, drawn: SVG text for the HTML, and the files (SVG and PNG) to write
/// in `figures/`.
pub(super) struct Figures {
    /// One boxplot per mission section.
    boxplots: Vec<String>,
    /// One rank plot per aggregate that has a test.
    ranks: Vec<Option<String>>,
    /// One diagram per design section.
    diagrams: Vec<String>,
    /// File names in `figures/` and their contents.
    pub(super) files: Vec<(String, Vec<u8>)>,
}

impl Figures {
    pub(super) fn draw(report: &Report) -> Result<Figures> {
        let mut files = Vec::new();
        let mut both = |stem: String, drawn: plots::Drawn| {
            files.push((format!("{stem}.svg"), drawn.svg.clone().into_bytes()));
            files.push((format!("{stem}.png"), drawn.png));
            drawn.svg
        };
        let mut boxplots = Vec::new();
        for section in &report.missions {
            let drawn = boxplot(&section.mission, &section.groups)?;
            boxplots.push(both(boxplot_stem(&section.mission), drawn));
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
            ranks.push(Some(both(friedman_stem(&a.model), drawn)));
        }
        let mut diagrams = Vec::new();
        for d in &report.designs {
            let svg = diagram::svg_with_ids(&d.controller, &format!("arrow-{}", d.id));
            files.push((diagram_file(d.id), svg.clone().into_bytes()));
            diagrams.push(svg);
        }
        Ok(Figures { boxplots, ranks, diagrams, files })
    }
}

/// The first part of the name of each kind of figure in `figures/`.
const BOXPLOT: &str = "boxplot-";
const FRIEDMAN: &str = "friedman-";
const DIAGRAM: &str = "controller-";

/// A mission's boxplot, without its extension (`.svg` and `.png`).
fn boxplot_stem(mission: &str) -> String {
    format!("{BOXPLOT}{}", file_stem(mission))
}

/// A model's Friedman rank plot, without its extension (`.svg` and `.png`).
fn friedman_stem(model: &str) -> String {
    format!("{FRIEDMAN}{}", file_stem(model))
}

/// A design's controller diagram.
fn diagram_file(id: usize) -> String {
    format!("{DIAGRAM}{id:04}.svg")
}

/// Whether `name` in `figures/` has the name of a figure a report writes: a boxplot or a
/// Friedman plot in SVG and PNG (the stem a [`file_stem`]: letters, digits, `-` and `_`), and a
/// controller's diagram. Any other file is left alone.
pub(super) fn is_report_figure(name: &str) -> bool {
    let stem_of = |prefix: &str, extension: &str| name.strip_prefix(prefix).and_then(|n| n.strip_suffix(extension));
    let plain = |stem: &str, digits: bool| {
        !stem.is_empty() && stem.chars().all(|c| if digits { c.is_ascii_digit() } else { plain_in_stem(c) })
    };
    let plot = [BOXPLOT, FRIEDMAN]
        .iter()
        .flat_map(|p| [stem_of(p, ".svg"), stem_of(p, ".png")])
        .any(|stem| stem.is_some_and(|s| plain(s, false)));
    plot || stem_of(DIAGRAM, ".svg").is_some_and(|s| plain(s, true))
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
        let _ = writeln!(md, "![{mission}](figures/{}.png)\n", boxplot_stem(&section.mission));
        markdown_table(&mut md, &section.medians);
        let from = report.models.first().map_or("", String::as_str);
        captioned(&mut md, &section.tests, |model| {
            format!(
                "Wilcoxon rank-sum tests, {model} (two-sided; * = significant at {:.0} %, the better method named):",
                100.0 * (1.0 - ALPHA)
            )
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
                "How often a study would see the paper's difference, {model}: the share of {POWER_DRAWS} studies, their designs drawn from the paper's without replacement, in which the first group is significantly better (p < {ALPHA}):"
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
        let _ = writeln!(md, "### {model}\n\n![Friedman {model}](figures/{}.png)\n", friedman_stem(&a.model));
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
    if table.header.len() > 1 {
        let _ = writeln!(
            md,
            "(median of the method − median of the reference) / |median of the reference|, as the paper's Table 4; \
             – where either has no runs.\n"
        );
        markdown_table(&mut md, table);
    } else {
        // One method: no pair to compare (found by the twenty-seventh probe: a table of
        // missions without a column).
        let _ = writeln!(md, "The plan has one method: there is no other to compare its medians with.\n");
    }
    let _ = writeln!(md, "## Designed controllers\n");
    for d in &report.designs {
        let _ = writeln!(md, "### {}\n\n![design {}](figures/{})\n", md_text(&d.heading), d.id, diagram_file(d.id));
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
pub(super) fn html(report: &Report, md: &str, figures: &Figures) -> String {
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

/// The first line of `results.csv`. `optimisers` is the revision of the optimisers that made
/// the run's design ([`crate::experiment::DesignResult::optimisers`]; empty where an earlier
/// build made it, which did not record it).
pub(super) const RESULTS_HEADER: &str = "design,method,mission,index,model,run,score,optimisers\n";

/// The first line of the `results.csv` of earlier builds, which had no `optimisers` column.
pub(super) const EARLIER_RESULTS_HEADER: &str = "design,method,mission,index,model,run,score\n";

/// How `report.html` begins.
pub(super) const HTML_START: &str = "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>";

pub(super) fn csv(report: &Report) -> String {
    let mut csv = String::from(RESULTS_HEADER);
    for r in &report.runs {
        let (mission, model) = (csv_field(&r.mission), csv_field(&r.model));
        let optimisers = r.optimisers.map(|v| v.to_string()).unwrap_or_default();
        let _ =
            writeln!(csv, "{},{},{mission},{},{model},{},{},{optimisers}", r.design, r.method, r.index, r.run, r.score);
    }
    csv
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
}

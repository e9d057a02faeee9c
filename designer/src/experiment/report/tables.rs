//! The statistics of a report, as tables: each mission's medians and rank-sum tests, the
//! comparisons with the paper's own designs, the power tables, Friedman's test over missions and
//! the paper's Table 4.

use fsm_format::Method;

use super::{Aggregate, MissionSection, Table};
use crate::experiment::DesignResult;
use crate::experiment::paper::PaperScores;
use crate::experiment::plots::{BoxKind, Group};
use crate::experiment::stats::{ALPHA, Summary, average_ranks, rank_sum, subsample_power};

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

pub(super) fn p_text(p: f64) -> String {
    if p.is_nan() {
        "n/a".into()
    } else if p < 1e-4 {
        format!("{p:.1e}")
    } else {
        format!("{p:.4}")
    }
}

pub(super) fn mission_section(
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
pub(super) const POWER_DRAWS: usize = 2000;

/// For each pair of the paper's groups (the one with the higher median first): the share of
/// studies with n designs per method, drawn from the paper's designs, in which the first is
/// significantly better (two-sided rank-sum p < [`ALPHA`]). Columns: the plan's number of designs and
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
/// `samples`), the two-sided rank-sum p-value, and which group is better where p < [`ALPHA`] (the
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
                    let better = match higher(&a, &b) {
                        Some(ours_higher) if ours_higher == higher_is_better => "ours",
                        Some(_) => "the paper's",
                        None => EVEN,
                    };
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

/// What a significant difference's cell says where the medians and the means are equal.
const EVEN: &str = "medians and means equal";

/// Whether `a` is higher than `b`, by median and, where the medians are equal, by mean; `None`
/// where both are equal. By the medians alone, two samples of one median both read as the
/// better one in a table's two cells of the pair (found by a review against R).
fn higher(a: &Summary, b: &Summary) -> Option<bool> {
    // −0 and 0 are one median (`total_cmp` would tell them apart); NaN ranks as equal.
    let cmp = |x: f64, y: f64| x.partial_cmp(&y).unwrap_or(std::cmp::Ordering::Equal);
    match cmp(a.median, b.median).then(cmp(a.mean, b.mean)) {
        std::cmp::Ordering::Equal => None,
        order => Some(order == std::cmp::Ordering::Greater),
    }
}

/// A test's cell: its p-value, with `*` and the better group where p < [`ALPHA`].
fn significance_cell(p: f64, better: &str) -> String {
    if p < ALPHA { format!("{}* ({better})", p_text(p)) } else { p_text(p) }
}

/// Two-sided rank-sum p-values of every pair of named samples; `*` and the better one where
/// p < [`ALPHA`].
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
                let better = match higher(&sx, &sy) {
                    Some(true) => a.as_str(),
                    Some(false) => b.as_str(),
                    None => EVEN,
                };
                significance_cell(t.p_value, better)
            });
            std::iter::once(a.clone()).chain(cells).collect()
        })
        .collect();
    Table { header: std::iter::once(String::new()).chain(samples.iter().map(|(name, _)| name.clone())).collect(), rows }
}

pub(super) fn aggregate(results: &[DesignResult], plan: &crate::experiment::Plan, model: &str) -> Aggregate {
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
pub(super) fn relative_medians(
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
                // A difference relative to nothing has no value, but the runs are there.
                (Some(_), Some(_)) => "reference median 0".into(),
                _ => "–".into(),
            });
            std::iter::once(mission.clone()).chain(cells).collect()
        })
        .collect();
    (model.to_string(), Table { header, rows })
}

#[cfg(test)]
pub(super) mod tests {
    use std::collections::BTreeMap;

    use super::super::{Report, markdown};
    use super::*;

    pub(in crate::experiment::report) fn result(index: u32, design_runs: &[f64]) -> DesignResult {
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
            optimisers: Some(5),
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
    fn a_pair_of_one_median_is_told_apart_by_its_means_in_both_cells() {
        // Found by a review against R: p = 4.0e-5 and both medians 0, so each cell of the pair
        // named its own row the better one.
        let x: Vec<f64> = std::iter::repeat_n(0.0, 10).chain((1..=9).map(f64::from)).collect();
        let y: Vec<f64> = (1..=9).map(|v| -f64::from(v)).chain(std::iter::repeat_n(0.0, 10)).collect();
        let table = pairwise_tests(&[("x".to_string(), x.clone()), ("y".to_string(), y)]);
        assert!(table.rows[0][2].ends_with("* (x)") && table.rows[1][1].ends_with("* (x)"), "{:?}", table.rows);
        let table = pairwise_tests(&[("x".to_string(), x.clone()), ("again".to_string(), x)]);
        assert!(!table.rows[0][2].contains('*'), "{:?}", table.rows);
    }

    #[test]
    fn a_relative_median_against_a_reference_of_zero_says_so() {
        let with = |method, mission: &str, v: f64| DesignResult { method, mission: mission.into(), ..result(0, &[v]) };
        let results = [
            with(Method::Gianduja, "stop", 150.0),
            with(Method::Gianduja2, "stop", 100.0),
            with(Method::Gianduja, "aggregation", 5.0),
            with(Method::Gianduja2, "aggregation", 0.0),
            with(Method::Gianduja, "decision", 5.0),
        ];
        let missions = ["stop".to_string(), "aggregation".to_string(), "decision".to_string()];
        let (model, table) =
            relative_medians(&results, &[Method::Gianduja, Method::Gianduja2], &missions, &["design".to_string()]);
        assert_eq!(model, "design");
        assert_eq!(table.header, ["mission", "Gianduja vs Gianduja2"]);
        let cells: Vec<&str> = table.rows.iter().map(|r| r[1].as_str()).collect();
        assert_eq!(cells, ["+50.00 %", "reference median 0", "–"]);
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

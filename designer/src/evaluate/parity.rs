//! Side by side with ARGoS3: the same controllers scored by our simulator and by the user's
//! ARGoS3 + AutoMoDe-Gianduja, with the statistics that say whether they agree.
//!
//! Each controller runs `runs` times in each engine (different random streams: no engine
//! reproduces the other seed for seed), on the mission variant ARGoS's loop functions compute
//! (`MISSION@argos`). Two engines agree on a controller when the rank-sum test cannot tell
//! their scores apart (p > 0.01) and their means are within 5%; on DECISION and BEACON
//! DECISION, whose runs succeed or fail on the case drawn, the test is made per case.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Context, Result, bail};
use fsm_format::Controller;

use crate::evaluate::argos::{self, ArgosConfig};
use crate::evaluate::engine::{Engine, Threads};
use crate::evaluate::run_seed;
use crate::evaluate::scenario::Scenario;
use crate::experiment::stats::{Summary, rank_sum};
use crate::text::md_text;

/// A controller to compare, with the mission it was made for.
#[derive(Debug, Clone)]
pub struct Entry {
    /// What it is (its source and place).
    pub label: String,
    /// The built-in mission (without suffix).
    pub mission: String,
    /// The controller.
    pub controller: Controller,
}

/// Reads `[MISSION METHOD]` groups of AutoMoDe strings (the format of `data/paper-designs.txt`,
/// see [`crate::experiment::paper::read_groups`]), keeping the first `per_group` of each group
/// (all if `None`).
pub fn read_groups(text: &str, origin: &str, per_group: Option<usize>) -> Result<Vec<Entry>> {
    let designs = crate::experiment::paper::read_groups(text, origin)?;
    Ok(designs
        .into_iter()
        .filter(|d| per_group.is_none_or(|k| d.index < k))
        .map(|d| Entry {
            label: format!("{origin} {} {} #{}", d.mission, d.method.name(), d.index + 1),
            mission: d.mission,
            controller: d.controller,
        })
        .collect())
}

/// One engine's scores of one controller, with each run's case.
#[derive(Debug, Clone, Default)]
pub struct Scores {
    /// Score and case name of every run.
    pub runs: Vec<(f64, Option<String>)>,
    /// CPU time per run.
    pub cpu_per_run: Duration,
}

impl Scores {
    fn values(&self, case: Option<&str>) -> Vec<f64> {
        self.runs.iter().filter(|(_, c)| case.is_none() || c.as_deref() == case).map(|(s, _)| *s).collect()
    }
}

/// The two engines on one controller (and, on the decision missions, on each case).
#[derive(Debug, Clone)]
pub struct Row {
    /// The controller.
    pub entry: Entry,
    /// Our scores.
    pub ours: Scores,
    /// ARGoS3's.
    pub argos: Scores,
}

/// How two samples compare.
#[derive(Debug, Clone, Copy)]
pub struct Comparison {
    /// Runs in each sample.
    pub n: (usize, usize),
    /// Medians.
    pub median: (f64, f64),
    /// Means.
    pub mean: (f64, f64),
    /// Rank-sum p-value.
    pub p: f64,
}

impl Comparison {
    fn of(a: &[f64], b: &[f64]) -> Option<Comparison> {
        let (sa, sb) = (Summary::of(a)?, Summary::of(b)?);
        let p = if a.len() > 1 && b.len() > 1 { rank_sum(a, b).p_value } else { f64::NAN };
        Some(Comparison { n: (a.len(), b.len()), median: (sa.median, sb.median), mean: (sa.mean, sb.mean), p })
    }

    /// Ours over ARGoS3's, for the means.
    pub fn ratio(&self) -> f64 {
        self.mean.0 / self.mean.1
    }

    /// p > 0.01 and means within 5% (of the larger absolute mean, so that scores near 0 do
    /// not make any difference look huge). Runs that all tie (no p: every score the same, in
    /// both engines) agree; a single run on either side cannot.
    pub fn agree(&self) -> bool {
        let scale = self.mean.0.abs().max(self.mean.1.abs()).max(1.0);
        let all_tied = self.p.is_nan() && self.n.0 > 1 && self.n.1 > 1;
        (self.p > 0.01 || all_tied) && (self.mean.0 - self.mean.1).abs() <= 0.05 * scale
    }
}

impl Row {
    /// Whether the decision is made per case (the case decides how a run ends).
    pub fn per_case(&self) -> bool {
        self.entry.mission.ends_with("decision")
    }

    /// All runs, then each case in order of its name.
    pub fn comparisons(&self) -> Vec<(Option<String>, Option<Comparison>)> {
        let mut out = vec![(None, Comparison::of(&self.ours.values(None), &self.argos.values(None)))];
        if self.per_case() {
            let mut cases: Vec<String> =
                self.ours.runs.iter().chain(&self.argos.runs).filter_map(|(_, c)| c.clone()).collect();
            cases.sort();
            cases.dedup();
            for case in cases {
                out.push((
                    Some(case.clone()),
                    Comparison::of(&self.ours.values(Some(&case)), &self.argos.values(Some(&case))),
                ));
            }
        }
        out
    }

    /// Whether the engines agree: on all runs, or on every case for the decision missions.
    pub fn agree(&self) -> bool {
        let comparisons = self.comparisons();
        if self.per_case() {
            comparisons.len() > 1 && comparisons[1..].iter().all(|(_, c)| c.is_some_and(|c| c.agree()))
        } else {
            comparisons[0].1.is_some_and(|c| c.agree())
        }
    }
}

/// How each controller is run: `runs` times in each engine, from the run seeds of `seed`, on
/// `threads` threads (ARGoS3 processes at a time).
#[derive(Debug, Clone, Copy)]
pub struct Sampling {
    /// Runs per controller and engine.
    pub runs: u64,
    /// The evaluation seed.
    pub seed: u64,
    /// Threads, and ARGoS3 processes at a time.
    pub threads: usize,
}

/// Scores every entry in both engines as `sampling` says. The ARGoS3 side of an entry that
/// `journal` holds (from an interrupted call) is taken from it, and every other is added to it
/// as it ends.
pub fn compare(
    config: &ArgosConfig,
    entries: &[Entry],
    sampling: Sampling,
    mut journal: Option<&mut ArgosJournal>,
    mut progress: impl FnMut(usize, &Entry),
    warn: &mut dyn FnMut(&str),
) -> Result<Vec<Row>> {
    let Sampling { runs, seed, threads } = sampling;
    let mut rows = Vec::new();
    let seeds: Vec<u64> = (0..runs).map(|i| run_seed(seed, i)).collect();
    for (k, entry) in entries.iter().enumerate() {
        progress(k, entry);
        let scenario = Scenario::load(&format!("{}{}", entry.mission, sim_hal::mission::ARGOS_SUFFIX), "design")?;
        let ours = ours(&scenario, &entry.controller, &seeds, threads)?;
        // Said for kept runs too: the report tells how they were made.
        if let Some(w) = config.binary(entry.controller.method).1 {
            warn(&w);
        }
        let key = ArgosJournal::key(config, entry, sampling)?;
        let kept = match journal.as_ref() {
            Some(j) => j.kept(&key, runs, &scenario.mission, &entry.label)?,
            None => None,
        };
        let argos = match kept {
            Some(kept) => kept,
            None => {
                let (argos_runs, cpu) =
                    argos::evaluate(config, &entry.controller, &scenario.mission, &seeds, threads, warn)
                        .with_context(|| entry.label.clone())?;
                let argos = Scores {
                    runs: argos_runs.into_iter().map(|r| (r.printed.score, r.printed.case)).collect(),
                    cpu_per_run: cpu / runs.max(1) as u32,
                };
                if let Some(j) = journal.as_mut() {
                    j.record(key, &argos)?;
                }
                argos
            }
        };
        rows.push(Row { entry: entry.clone(), ours, argos });
    }
    Ok(rows)
}

/// The ARGoS3 scores of the controllers a `parity` call has run, kept beside its report (one
/// JSON object per controller, the file rewritten whole after each), so that a call stopped
/// after an hour of ARGoS3 resumes where it stopped. A controller's runs are taken again only
/// for the same controller, runs and seed (any threads), by the same gianduja version, with the same
/// ARGoS3 program and mission file (each known by its path, size and modification time: one
/// rebuilt or edited since is run again).
#[derive(Debug)]
pub struct ArgosJournal {
    path: PathBuf,
    known: HashMap<String, Scores>,
    text: String,
}

/// The mark of each line of an [`ArgosJournal`].
const JOURNAL_FORMAT: &str = "gianduja-parity-argos-runs";

#[derive(serde::Serialize, serde::Deserialize)]
struct JournalLine {
    format: String,
    key: String,
    runs: Vec<(f64, Option<String>)>,
    cpu_per_run_ns: u64,
}

impl ArgosJournal {
    /// The journal at `path`, with what an earlier call kept there (none if it is not there).
    pub fn open(path: &Path) -> Result<ArgosJournal> {
        let mut journal = ArgosJournal { path: path.to_path_buf(), known: HashMap::new(), text: String::new() };
        if std::fs::symlink_metadata(path).is_err() {
            return Ok(journal);
        }
        journal.text = crate::files::read_text(path, crate::files::limit::DATA, "parity journal")?;
        for (n, line) in journal.text.lines().enumerate() {
            let at = || format!("{}, line {}", path.display(), n + 1);
            let kept: JournalLine =
                serde_json::from_str(line).with_context(|| format!("{}: not a parity journal line", at()))?;
            if kept.format != JOURNAL_FORMAT || kept.runs.iter().any(|(s, _)| !s.is_finite()) {
                bail!("{}: not a line of `parity`'s ARGoS3 journal: remove the file to start over", at());
            }
            let cpu_per_run = Duration::from_nanos(kept.cpu_per_run_ns);
            journal.known.insert(kept.key, Scores { runs: kept.runs, cpu_per_run });
        }
        Ok(journal)
    }

    /// The runs it holds under `key`, checked as ARGoS3's own output is: `runs` of them, each of
    /// a case of `mission` (a case name reaches the report's table). `label` names the entry.
    fn kept(&self, key: &str, runs: u64, mission: &sim_hal::Mission, label: &str) -> Result<Option<Scores>> {
        let Some(kept) = self.known.get(key) else { return Ok(None) };
        let of_its_cases = kept.runs.iter().all(|(_, c)| c.as_ref().is_none_or(|c| mission.case_index(c).is_some()));
        if kept.runs.len() as u64 != runs || !of_its_cases {
            bail!("{}: its runs of {label} are not this call's: remove the file to start over", self.path.display());
        }
        Ok(Some(kept.clone()))
    }

    /// How many of `entries` it holds the ARGoS3 runs of, run as `sampling` says.
    pub fn holds(&self, config: &ArgosConfig, entries: &[Entry], sampling: Sampling) -> usize {
        entries
            .iter()
            .filter(|e| ArgosJournal::key(config, e, sampling).is_ok_and(|k| self.known.contains_key(&k)))
            .count()
    }

    /// What identifies an entry's ARGoS3 runs (see [`ArgosJournal`]).
    fn key(config: &ArgosConfig, entry: &Entry, sampling: Sampling) -> Result<String> {
        let identity = |path: &Path| -> Result<String> {
            let meta = std::fs::metadata(path).with_context(|| format!("cannot read {}", path.display()))?;
            let modified = meta.modified().ok().and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok());
            Ok(format!("{} ({} bytes, {:?})", path.display(), meta.len(), modified.unwrap_or_default()))
        };
        let program = identity(config.binary(entry.controller.method).0)?;
        let mission = identity(&config.mission_file(&entry.mission)?)?;
        let controller =
            fsm_format::automode::write(&entry.controller).unwrap_or_else(|_| format!("{:?}", entry.controller));
        // Not the threads: a run's score is its seed's, whatever else runs beside it (found by
        // the twenty-third probe: a call resumed with another --threads ran everything again).
        let Sampling { runs, seed, .. } = sampling;
        Ok(format!(
            "gianduja {}|{program}|{mission}|{}|{runs} runs|seed {seed}|{controller}",
            env!("CARGO_PKG_VERSION"),
            entry.controller.method
        ))
    }

    fn record(&mut self, key: String, scores: &Scores) -> Result<()> {
        let cpu_per_run_ns = u64::try_from(scores.cpu_per_run.as_nanos()).unwrap_or(u64::MAX);
        let line =
            JournalLine { format: JOURNAL_FORMAT.into(), key: key.clone(), runs: scores.runs.clone(), cpu_per_run_ns };
        self.text.push_str(&serde_json::to_string(&line)?);
        self.text.push('\n');
        crate::files::write_atomic(&self.path, self.text.as_bytes())?;
        self.known.insert(key, scores.clone());
        Ok(())
    }

    /// Removes the file once its report is written.
    pub fn remove(self) -> Result<()> {
        match std::fs::remove_file(&self.path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                Err(anyhow::anyhow!("cannot remove {}: {e}", self.path.display()))
            }
            _ => Ok(()),
        }
    }
}

fn ours(scenario: &Scenario, controller: &Controller, seeds: &[u64], threads: usize) -> Result<Scores> {
    let engine = Threads::new(scenario.clone(), threads);
    let tasks: Vec<_> = seeds.iter().map(|&s| crate::evaluate::engine::Task { controller, run_seed: s }).collect();
    let scores = engine.scores(&tasks)?;
    // The case of each run, from its start (cheap: the world draws it first).
    let mut runs = Vec::with_capacity(seeds.len());
    for (&s, score) in seeds.iter().zip(scores) {
        let world = sim_hal::World::new(&scenario.mission, &scenario.model, s)?;
        runs.push((score, Some(scenario.mission.cases[world.case()].name.clone())));
    }
    Ok(Scores { runs, cpu_per_run: engine.busy() / seeds.len().max(1) as u32 })
}

/// The table as Markdown: one line per controller (and per case on the decision missions).
pub fn markdown(rows: &[Row]) -> String {
    let mut s = String::new();
    s.push_str("| controller | mission | case | n | median ours | median ARGoS3 | mean ours | mean ARGoS3 | ratio | p | ms/run ours | ms/run ARGoS3 | agree |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for row in rows {
        let agree = if row.agree() { "yes" } else { "**no**" };
        for (k, (case, c)) in row.comparisons().into_iter().enumerate() {
            let Some(c) = c else { continue };
            let (label, cpu_ours, cpu_argos, verdict) = if k == 0 {
                (
                    md_text(&row.entry.label),
                    format!("{:.1}", row.ours.cpu_per_run.as_secs_f64() * 1000.0),
                    format!("{:.0}", row.argos.cpu_per_run.as_secs_f64() * 1000.0),
                    agree.to_string(),
                )
            } else {
                (String::new(), String::new(), String::new(), if c.agree() { "yes" } else { "no" }.to_string())
            };
            s.push_str(&format!(
                "| {label} | {} | {} | {}/{} | {:.0} | {:.0} | {:.0} | {:.0} | {:.3} | {:.3} | {cpu_ours} | {cpu_argos} | {verdict} |\n",
                if k == 0 { md_text(&row.entry.mission) } else { String::new() },
                case.as_deref().unwrap_or("all"),
                c.n.0,
                c.n.1,
                c.median.0,
                c.median.1,
                c.mean.0,
                c.mean.1,
                c.ratio(),
                c.p,
            ));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_are_read_with_their_missions_and_limited() {
        let text = "# c\n[stop gianduja]\n--nstates 1 --s0 1 --brd0 0\n--nstates 1 --s0 0 --rwm0 5 --brd0 0\n[aggregation chocolate]\n--nstates 1 --s0 1\n";
        let all = read_groups(text, "t", None).unwrap();
        assert_eq!(all.len(), 3);
        assert_eq!((all[0].mission.as_str(), all[2].mission.as_str()), ("stop", "aggregation"));
        assert_eq!(read_groups(text, "t", Some(1)).unwrap().len(), 2);
        assert!(
            read_groups("[nowhere gianduja]\n", "t", None).unwrap_err().to_string().contains("not a built-in mission")
        );
        assert!(read_groups("--nstates 1 --s0 1\n", "t", None).is_err());
        // A variant was taken, then failed after the earlier groups' ARGoS runs (ninth probe).
        for variant in ["stop@reference", "stop@argos"] {
            let e = read_groups(
                &format!("[stop gianduja]\n--nstates 1 --s0 1 --brd0 0\n[{variant} gianduja]\n"),
                "t",
                None,
            )
            .unwrap_err()
            .to_string();
            assert!(
                e.contains(&format!("t, line 3: `{variant}`: a group names a built-in mission alone (`stop`)")),
                "{e}"
            );
        }
    }

    #[test]
    fn agreement_needs_close_means_and_an_indistinct_rank_sum() {
        let a: Vec<f64> = (0..100).map(|i| 1000.0 + f64::from(i)).collect();
        let b: Vec<f64> = (0..100).map(|i| 1002.0 + f64::from(i)).collect();
        assert!(Comparison::of(&a, &b).unwrap().agree());
        let far: Vec<f64> = a.iter().map(|x| x * 1.2).collect();
        assert!(!Comparison::of(&a, &far).unwrap().agree());
        let shifted: Vec<f64> = a.iter().map(|x| x + 30.0).collect();
        let c = Comparison::of(&a, &shifted).unwrap();
        assert!(c.p < 0.01 && !c.agree(), "{c:?}");
        // Regression: two engines whose runs all score 0 were called different (p = 0).
        let zeros = [0.0; 20];
        assert!(Comparison::of(&zeros, &zeros).unwrap().agree());
        assert!(!Comparison::of(&[0.0], &[0.0]).unwrap().agree(), "one run is no comparison");
    }
}

//! `gianduja bench`: how fast the simulator runs the paper's missions, how it scales with
//! threads, and how a build compares with an older one (speed, interleaved; score
//! distributions, run for run).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use fsm_format::{Body, Controller, Method, Network, automode};
use hal::limits::Shown;

use crate::evaluate::engine::{Engine, Task, Threads};
use crate::evaluate::run_seed;
use crate::evaluate::scenario::Scenario;
use crate::experiment::stats::{Summary, rank_sum};

/// The six missions of the paper.
pub const MISSIONS: [&str; 6] =
    ["aggregation", "stop", "decision", "beacon-aggregation", "beacon-stop", "beacon-decision"];

/// A representative controller per built-in mission: the kind of PFSM the paper reports (for
/// another mission, AGGREGATION's, which reads every sensor but the light).
pub fn representative(mission: &str) -> Controller {
    let (method, s) = match mission {
        // Explore; on white stop and call; callers attract the others.
        "aggregation" => (
            Method::Gianduja,
            "--nstates 3 --s0 0 --rwm0 50 --brd0 0 --n0 2 --n0x0 1 --c0x0 2 --p0x0 0.9 --n0x1 0 --c0x1 6 --p0x1 3 --w0x1 10 --s1 6 --att1 4 --n1 2 --n1x0 1 --c1x0 2 --p1x0 0.9 --n1x1 0 --c1x1 5 --p1x1 0.05 --s2 1 --brd2 85 --n2 1 --n2x0 0 --c2x0 1 --p2x0 0.2",
        ),
        // Explore; stop on white or on hearing the message, and relay it.
        "stop" => (
            Method::Gianduja,
            "--nstates 2 --s0 0 --rwm0 20 --brd0 0 --n0 2 --n0x0 0 --c0x0 2 --p0x0 1 --n0x1 0 --c0x1 6 --p0x1 3 --w0x1 10 --s1 1 --brd1 85",
        ),
        // Anti-phototaxis; on white or on the message switch to phototaxis and relay.
        "decision" => (
            Method::Gianduja,
            "--nstates 2 --s0 3 --brd0 0 --n0 2 --n0x0 0 --c0x0 2 --p0x0 1 --n0x1 0 --c0x1 6 --p0x1 3 --w0x1 10 --s1 2 --brd1 85",
        ),
        // Explore; stop on the spot the beacon names (E gates on its bytes).
        "beacon-aggregation" => (
            Method::Gianduja2E,
            "--nstates 2 --s0 0 --rwm0 30 --brd0 0 --n0 2 --n0x0 0 --c0x0 0 --p0x0 1 --m0x0 10 --t0x0 0 --n0x1 0 --c0x1 2 --p0x1 1 --m0x1 160 --t0x1 0 --s1 1 --brd1 0",
        ),
        // Explore until the beacon speaks, then stop and relay.
        "beacon-stop" => (
            Method::Gianduja2E,
            "--nstates 2 --s0 0 --rwm0 20 --brd0 0 --n0 2 --n0x0 0 --c0x0 5 --p0x0 1 --m0x0 10 --t0x0 0 --n0x1 0 --c0x1 5 --p0x1 1 --m0x1 160 --t0x1 0 --s1 1 --brd1 170",
        ),
        // Phototaxis while 160 is heard, anti-phototaxis while 10 is.
        "beacon-decision" => (
            Method::Gianduja2E,
            "--nstates 2 --s0 2 --brd0 0 --n0 1 --n0x0 0 --c0x0 5 --p0x0 1 --m0x0 10 --t0x0 0 --s1 3 --brd1 10 --n1 1 --n1x0 0 --c1x0 5 --p1x0 1 --m1x0 160 --t1x0 0",
        ),
        _ => return representative("aggregation"),
    };
    automode::parse(method, s, Default::default()).expect("representative controllers are valid").controller
}

/// The EvoCom network the benchmark times (fixed weights, so that robots move).
pub fn network() -> Controller {
    let method = Method::EvoCom;
    let mut net = Network::zeros(method);
    for (k, w) in net.weights.iter_mut().enumerate() {
        *w = ((k * 37 % 101) as f64) / 20.2 - 2.5;
    }
    Controller { method, body: Body::Network(net) }
}

/// One line of the benchmark.
#[derive(Debug, Clone)]
pub struct Row {
    /// Mission.
    pub mission: String,
    /// Method of the controller.
    pub method: Method,
    /// Worker threads.
    pub threads: usize,
    /// Milliseconds of one core per run: wall time × threads / runs.
    pub ms_per_run: f64,
    /// Runs per second of wall time, all threads together.
    pub runs_per_s: f64,
    /// Robot-steps per second of wall time, all threads together.
    pub robot_steps_per_s: f64,
    /// Median score, to show the controllers do something.
    pub median_score: f64,
    /// Robots of the mission.
    pub robots: usize,
    /// Simulated seconds of one run.
    pub seconds: f64,
}

fn time(scenario: &Scenario, controller: &Controller, runs: u64, threads: usize) -> Result<Row> {
    let engine = Threads::new(scenario.clone(), threads);
    let tasks: Vec<Task<'_>> = (0..runs).map(|i| Task { controller, run_seed: run_seed(1, i) }).collect();
    let start = Instant::now();
    let scores = engine.scores(&tasks)?;
    let seconds = start.elapsed().as_secs_f64();
    let steps = runs as f64 * f64::from(scenario.mission.steps) * scenario.mission.robots as f64;
    Ok(Row {
        mission: scenario.mission.name.clone(),
        method: controller.method,
        threads: engine.threads(),
        ms_per_run: seconds * 1000.0 * engine.threads() as f64 / runs as f64,
        runs_per_s: runs as f64 / seconds,
        robot_steps_per_s: steps / seconds,
        median_score: Summary::of(&scores).map_or(0.0, |s| s.median),
        robots: scenario.mission.robots,
        seconds: f64::from(scenario.mission.steps) * sim_hal::world::STEP_S,
    })
}

/// Resident set size of this process in MiB (Linux), if known.
pub fn rss_mib() -> Option<f64> {
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: f64 = statm.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4096.0 / (1024.0 * 1024.0))
}

/// Times `runs` runs of each mission with its representative controller, plus (with `network`)
/// the EvoCom network on the first mission, on each of `threads` (the rows of each count, in
/// that order). A line's thread counts are timed one after the other, so that their ratio is of
/// moments close together on a machine whose speed moves.
pub fn bench(missions: &[String], runs: u64, threads: &[usize], network: bool) -> Result<Vec<Vec<Row>>> {
    let mut lines = Vec::new();
    for name in missions {
        let scenario = Scenario::load(name, "design")?;
        // By the mission's own name: a mission file is benchmarked as the built-in it copies.
        let base = scenario.mission.name.split('@').next().unwrap_or(name).to_string();
        let controller = representative(&base);
        lines.push((scenario, controller));
    }
    if let Some(first) = missions.first().filter(|_| network) {
        lines.push((Scenario::load(first, "design")?, self::network()));
    }
    let mut all = vec![Vec::new(); threads.len()];
    for (scenario, controller) in &lines {
        for (rows, &t) in all.iter_mut().zip(threads) {
            rows.push(time(scenario, controller, runs, t)?);
        }
    }
    Ok(all)
}

// ---- against an older binary ---------------------------------------------------------------

/// One line of a speed comparison: the same benchmark line under two binaries.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// Mission.
    pub mission: String,
    /// Method name, as the binaries print it.
    pub method: String,
    /// Milliseconds per run of each round, older binary.
    pub old_ms: Vec<f64>,
    /// The same, this binary.
    pub new_ms: Vec<f64>,
}

impl Comparison {
    /// Old over new, per round, and their median: the speed-up.
    pub fn ratio(&self) -> f64 {
        let ratios: Vec<f64> = self.old_ms.iter().zip(&self.new_ms).map(|(o, n)| o / n).collect();
        Summary::of(&ratios).map_or(f64::NAN, |s| s.median)
    }
}

/// The (mission, method, ms/run) lines of a `gianduja bench` output of the mission named
/// `mission` (a built-in's name, or the `name` a mission file gives).
fn parse_bench(text: &str, mission: &str) -> Vec<(String, String, f64)> {
    text.lines()
        .filter_map(|line| {
            // The name as it begins the row, spaces and all, then the method and the time.
            let rest = line.strip_prefix(mission).filter(|rest| rest.starts_with(char::is_whitespace))?;
            let mut words = rest.split_whitespace();
            let (method, ms) = (words.next()?, words.next()?.parse().ok()?);
            Some((mission.to_string(), method.to_string(), ms))
        })
        .collect()
}

/// The longest time per run an older binary's bench may report, ms: a run of 20 robots takes
/// milliseconds, so more than an hour is no time a bench measured.
const MAX_MS_PER_RUN: f64 = 3.6e6;

/// A command for the `gianduja` binary `path` (an older one, or this one): a bare name of a file
/// here runs that file, as the user means, not a program of that name on `PATH`.
fn command_for(path: &Path) -> Command {
    if path.components().count() == 1 && path.is_file() {
        Command::new(Path::new(".").join(path))
    } else {
        Command::new(path)
    }
}

/// How long a binary's bench or evaluation may take for `runs` runs: a minute, and two seconds
/// per run (a bench times two controllers), fifty times what a run takes on a slow machine.
fn time_limit(runs: u64) -> std::time::Duration {
    std::time::Duration::from_secs(60 + 2 * runs)
}

/// Refuses, before any round, what is not an older `gianduja` binary: a directory (which the
/// system would only say it has no permission to run; twenty-first probe), nothing at all, a
/// binary that fails to start, or another program (its `--version` does not begin "gianduja ";
/// twenty-second probe: `/bin/true` failed on "EOF while parsing", the runtime binary on its
/// last hint line, a missing file only once a round had begun).
fn check_older_binary(binary: &Path) -> Result<()> {
    let shown = hal::host::shown(binary);
    if binary.is_dir() {
        bail!("{shown} is a directory: give the older `gianduja` binary itself");
    }
    let finished = crate::process::run_within_capped(
        command_for(binary).arg("--version"),
        b"",
        time_limit(0),
        crate::process::MAX_OUTPUT,
    )
    .with_context(|| format!("the older binary {shown}"))?;
    if !finished.status.success() {
        bail!("the older binary {shown} --version failed {}", how_it_failed(&finished));
    }
    let said = String::from_utf8_lossy(&finished.stdout);
    if !said.starts_with("gianduja ") {
        let first = crate::text::printable_line(said.lines().next().unwrap_or("").trim());
        let what = if first.is_empty() { "nothing".to_string() } else { first };
        bail!("{shown} is not a `gianduja` binary (its --version says: {what})");
    }
    Ok(())
}

/// Runs a binary's `command` within [`time_limit`] of `runs`.
fn run_binary(binary: &Path, command: &mut Command, runs: u64) -> Result<crate::process::Finished> {
    // Its JSON is about 130 bytes a run: room for four times that.
    let cap = runs.saturating_mul(512).saturating_add(crate::process::MAX_OUTPUT);
    crate::process::run_within_capped(command, b"", time_limit(runs), cap)
        .with_context(|| format!("{}", binary.display()))
}

/// How a program ended and the last it said, on one line: `(exit status: 1): the message`.
fn how_it_failed(out: &crate::process::Finished) -> String {
    let said = String::from_utf8_lossy(&out.stderr);
    let last = said.lines().rev().find(|l| !l.trim().is_empty()).unwrap_or("");
    let last = crate::text::shortened(&crate::text::printable_line(last.trim()), crate::text::LINE_CHARS);
    if last.is_empty() { format!("({})", out.status) } else { format!("({}): {last}", out.status) }
}

/// The benchmark lines of `binary bench --mission mission`, with `extra` arguments for the bench
/// (options only this binary has), whose rows name the mission `name`.
fn bench_process(
    binary: &Path,
    mission: &str,
    name: &str,
    runs: u64,
    extra: &[&str],
) -> Result<Vec<(String, String, f64)>> {
    let runs_text = runs.to_string();
    let args = [&["bench", "--mission", mission, "--runs", &runs_text][..], extra].concat();
    tracing::debug!(
        "timing {} {}",
        hal::host::shown(binary),
        args.iter().map(|a| crate::text::shell_word(a)).collect::<Vec<_>>().join(" ")
    );
    let out = run_binary(binary, command_for(binary).args(&args), runs)?;
    if !out.status.success() {
        bail!("{} bench --mission {mission} failed {}", binary.display(), how_it_failed(&out));
    }
    let rows = parse_bench(&String::from_utf8_lossy(&out.stdout), name);
    if rows.is_empty() {
        bail!("{} bench --mission {mission} printed no benchmark line for the mission {name}", binary.display());
    }
    if let Some((m, method, ms)) = rows.iter().find(|(_, _, ms)| !(*ms > 0.0 && *ms <= MAX_MS_PER_RUN)) {
        bail!(
            "{} bench --mission {mission}: {m} {method} took {} ms per run, not a time",
            binary.display(),
            Shown(*ms)
        );
    }
    Ok(rows)
}

/// Times each mission under `old` and this binary, `rounds` times, alternating (old, new, old,
/// new...), each in its own process on one core: the machine's load hits both alike.
pub fn compare(
    old: &Path,
    missions: &[String],
    runs: u64,
    rounds: usize,
    mut progress: impl FnMut(&str),
) -> Result<Vec<Comparison>> {
    check_older_binary(old)?;
    let new = std::env::current_exe().context("cannot find this binary")?;
    let mut out: Vec<Comparison> = Vec::new();
    let names =
        missions.iter().map(|m| Ok(Scenario::load(m, "design")?.mission.name)).collect::<Result<Vec<String>>>()?;
    for round in 0..rounds {
        for (mission, name) in missions.iter().zip(&names) {
            progress(&format!("round {}/{rounds}: {mission}", round + 1));
            let (o, n) =
                (bench_process(old, mission, name, runs, &[])?, bench_process(&new, mission, name, runs, &[])?);
            for (mission, method, ms) in o {
                let Some((_, _, new_ms)) = n.iter().find(|(m, k, _)| *m == mission && *k == method) else {
                    bail!("this binary's bench has no line for {mission} {method}");
                };
                match out.iter_mut().find(|c| c.mission == mission && c.method == method) {
                    Some(c) => {
                        c.old_ms.push(ms);
                        c.new_ms.push(*new_ms);
                    }
                    None => out.push(Comparison { mission, method, old_ms: vec![ms], new_ms: vec![*new_ms] }),
                }
            }
        }
    }
    Ok(out)
}

/// Rounds of [`side_by_side`]: this machine's speed moves from one minute to the next, so a
/// round's ratio is of two measurements made one after the other, and the median is kept.
pub const SIDE_BY_SIDE_ROUNDS: usize = 3;

/// How much more `more` copies of this binary's one-thread bench of `mission` (whose rows name
/// the mission `name`) do together than `fewer` copies, per method: what this machine gives
/// separate processes, and so the most that threads can scale to on it from `fewer` to `more`
/// (a virtual machine whose host shares its cores with other work gives less than their ratio).
/// Each round times the `fewer` copies, then the `more`, each set started together (with a
/// hundred runs or more, their runs overlap all but for the milliseconds of their starts); the
/// median of the rounds' ratios is kept. The copies time the EvoCom network too only with
/// `network` (the scaling table has its line on the first mission alone).
pub fn side_by_side(
    mission: &str,
    name: &str,
    runs: u64,
    (fewer, more): (usize, usize),
    network: bool,
) -> Result<Vec<(String, f64)>> {
    let this = std::env::current_exe().context("cannot find this binary")?;
    let extra: &[&str] = if network { &[] } else { &["--without-network"] };
    let throughput = |copies: usize| -> Result<BTreeMap<String, f64>> {
        let outputs = std::thread::scope(|scope| {
            let started: Vec<_> =
                (0..copies).map(|_| scope.spawn(|| bench_process(&this, mission, name, runs, extra))).collect();
            started
                .into_iter()
                .map(|p| p.join().expect("a bench process's thread does not panic"))
                .collect::<Result<Vec<_>>>()
        })?;
        // A process's ms per run are of its one core: it ran 1000 / ms runs a second.
        let mut total: BTreeMap<String, f64> = BTreeMap::new();
        for (_, method, ms) in outputs.into_iter().flatten() {
            *total.entry(method).or_default() += 1000.0 / ms;
        }
        Ok(total)
    };
    let mut ratios: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for _ in 0..SIDE_BY_SIDE_ROUNDS {
        let (alone, together) = (throughput(fewer)?, throughput(more)?);
        for (method, one) in alone {
            if let Some(all) = together.get(&method) {
                ratios.entry(method).or_default().push(all / one);
            }
        }
    }
    Ok(ratios.into_iter().map(|(method, r)| (method, Summary::of(&r).map_or(f64::NAN, |s| s.median))).collect())
}

// ---- score distributions against an older binary ------------------------------------------

/// One controller's scores under two binaries, run for run (same seeds).
#[derive(Debug, Clone)]
pub struct Distributions {
    /// Mission.
    pub mission: String,
    /// Which controller.
    pub label: String,
    /// Scores under the older binary.
    pub old: Vec<f64>,
    /// Scores under this binary.
    pub new: Vec<f64>,
}

impl Distributions {
    /// The two-sided rank-sum p-value.
    pub fn p(&self) -> f64 {
        rank_sum(&self.old, &self.new).p_value
    }

    /// New median over old median, less 1 (0 when they are equal, zeros included).
    pub fn median_change(&self) -> f64 {
        let median = |v: &[f64]| Summary::of(v).map_or(f64::NAN, |s| s.median);
        let (old, new) = (median(&self.old), median(&self.new));
        if old == new { 0.0 } else { new / old - 1.0 }
    }

    /// Whether the distributions agree: p > 0.01 (or no p at all because every score ties: the
    /// same value throughout) and medians within 1%.
    pub fn agree(&self) -> bool {
        let p = self.p();
        (p > 0.01 || p.is_nan()) && self.median_change().abs() <= 0.01
    }
}

/// Three controllers per mission: the benchmark's, and the first design of two of the paper's
/// methods for it.
pub fn check_controllers(mission: &str) -> Result<Vec<(String, Controller)>> {
    let methods: [Method; 2] = if mission.starts_with("beacon") {
        [Method::Gianduja2, Method::Gianduja3E]
    } else {
        [Method::Chocolate, Method::Gianduja]
    };
    let mut out = vec![(format!("bench {}", representative(mission).method.name()), representative(mission))];
    for method in methods {
        let design = crate::experiment::paper::of(mission, method)?.into_iter().next().with_context(|| {
            format!("no paper design of {method} for {mission} (the check takes the six built-in missions, without @variant)")
        })?;
        out.push((format!("paper {} #1", method.name()), design.controller));
    }
    Ok(out)
}

/// Scores each controller of [`check_controllers`] `runs` times (seed 1) under `old` and this
/// binary.
pub fn distributions(
    old: &Path,
    missions: &[String],
    runs: u64,
    threads: usize,
    mut progress: impl FnMut(&str),
) -> Result<Vec<Distributions>> {
    check_older_binary(old)?;
    let scratch = crate::files::Scratch::new("gianduja-distributions")?;
    let dir = scratch.path();
    let result = (|| {
        let mut out = Vec::new();
        for mission in missions {
            let scenario = Scenario::load(mission, "design")?;
            let engine = Threads::new(scenario, threads);
            for (k, (label, controller)) in check_controllers(mission)?.into_iter().enumerate() {
                progress(&format!("{mission}: {label}"));
                let file = dir.join(format!("{mission}-{k}.gfsm"));
                crate::files::write_atomic(&file, &fsm_format::binary::encode(&controller))?;
                let old_scores = old_scores(old, &file, mission, runs, threads)?;
                let tasks: Vec<Task<'_>> =
                    (0..runs).map(|i| Task { controller: &controller, run_seed: run_seed(1, i) }).collect();
                out.push(Distributions {
                    mission: mission.clone(),
                    label,
                    old: old_scores,
                    new: engine.scores(&tasks)?,
                });
            }
        }
        Ok(out)
    })();
    drop(scratch);
    result
}

fn old_scores(old: &Path, file: &PathBuf, mission: &str, runs: u64, threads: usize) -> Result<Vec<f64>> {
    let mut command = command_for(old);
    command.arg("evaluate").arg(file).args(["--mission", mission, "--runs", &runs.to_string(), "--seed", "1"]);
    let out = run_binary(old, command.args(["--threads", &threads.to_string(), "--format", "json"]), runs)?;
    if !out.status.success() {
        bail!("{} evaluate failed {}", old.display(), how_it_failed(&out));
    }
    let json: serde_json::Value = serde_json::from_slice(&out.stdout)
        .with_context(|| format!("{} evaluate --format json printed no JSON report", hal::host::shown(old)))?;
    let scores: Vec<f64> = json["scores"]
        .as_array()
        .context("no scores in the older binary's JSON")?
        .iter()
        .map(|v| v.as_f64().context("a score that is not a number"))
        .collect::<Result<_>>()?;
    // Run for run: one score per seed, or the comparison compares nothing.
    if scores.len() as u64 != runs {
        bail!("{} evaluate --runs {runs} on {mission} returned {} scores", old.display(), scores.len());
    }
    Ok(scores)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bench_lines_are_read_back_with_their_missions_and_times() {
        let text = "200 runs per line, one core\nmission method ms/run\nstop                   gianduja           6.58          3646436          88x      34456\naggregation evocom 9.49 2529652 61x 102\nresident memory: 4.6 MiB\n";
        assert_eq!(parse_bench(text, "stop"), [("stop".to_string(), "gianduja".to_string(), 6.58)]);
        assert_eq!(parse_bench(text, "aggregation"), [("aggregation".to_string(), "evocom".to_string(), 9.49)]);
        // A mission file's rows carry its own name (regression: they were dropped, and
        // `--compare` blamed the older binary for printing nothing).
        let text = "mission method ms/run\ntiny gianduja 0.10 1 1x 1\ntiny evocom 0.20 1 1x 1\n";
        assert_eq!(parse_bench(text, "tiny").len(), 2);
        assert!(parse_bench(text, "stop").is_empty());
    }

    #[test]
    fn a_comparison_is_the_median_of_its_rounds() {
        let c = Comparison {
            mission: "stop".into(),
            method: "gianduja".into(),
            old_ms: vec![8.0, 9.0, 30.0],
            new_ms: vec![2.0, 3.0, 3.0],
        };
        assert_eq!(c.ratio(), 4.0);
    }

    /// An "older binary" that prints `text`, whatever it is asked.
    fn fake_binary(dir: &Path, name: &str, text: &str) -> PathBuf {
        use std::os::unix::fs::PermissionsExt;
        let path = dir.join(name);
        std::fs::write(&path, format!("#!/bin/sh\ncat <<'END'\n{text}\nEND\n")).unwrap();
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
        path
    }

    #[test]
    fn an_older_binary_that_gives_no_time_or_not_one_score_per_run_is_refused() {
        let dir = std::env::temp_dir().join(format!("gianduja-bench-fakes-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for (name, line) in
            [("nan", "stop gianduja NaN"), ("negative", "stop evocom -5"), ("huge", "stop evocom 1e300")]
        {
            let old = fake_binary(&dir, name, line);
            let e = format!("{:#}", bench_process(&old, "stop", "stop", 2, &[]).unwrap_err());
            assert!(e.contains("ms per run, not a time"), "{name}: {e}");
        }
        let controller = dir.join("c.gfsm");
        for (name, json, scores) in [("none", r#"{"scores": []}"#, 0), ("many", r#"{"scores": [1, 2, 3]}"#, 3)] {
            let old = fake_binary(&dir, name, json);
            let e = format!("{:#}", old_scores(&old, &controller, "stop", 2, 1).unwrap_err());
            assert!(e.contains(&format!("--runs 2 on stop returned {scores} scores")), "{name}: {e}");
        }
        let old = fake_binary(&dir, "two", r#"{"scores": [1, 2]}"#);
        assert_eq!(old_scores(&old, &controller, "stop", 2, 1).unwrap(), [1.0, 2.0]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn every_mission_has_three_controllers_to_check() {
        for mission in MISSIONS {
            assert_eq!(check_controllers(mission).unwrap().len(), 3, "{mission}");
        }
    }
}

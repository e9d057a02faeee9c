//! `gianduja bench`: simulator speed on the paper's missions, scaling with threads, and the
//! comparison with an older binary (speed, and score distributions).

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use clap::Args;

use crate::evaluate::bench::{MISSIONS, bench, compare, distributions, rss_mib, side_by_side};

#[derive(Debug, Args)]
pub(super) struct Bench {
    /// Runs per mission (per round with --compare; per controller with --distributions, where
    /// the default is 1000).
    #[arg(long, value_parser = super::values::runs)]
    runs: Option<u64>,
    /// Missions to time (default: the six of the paper), each with a PFSM; EvoCom's network is
    /// timed on the first mission only.
    #[arg(long)]
    mission: Vec<String>,
    /// Worker threads; several (1,2,4) print how throughput scales (with --distributions, the
    /// largest is used; --compare runs every process on one core).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "1",
        value_parser = super::values::some_threads,
        conflicts_with = "compare"
    )]
    threads: Vec<usize>,
    /// Time an older `gianduja` binary and this one alternately, one process each per mission
    /// and round, and print the speed-up per mission.
    #[arg(long, value_name = "OLD_BINARY", conflicts_with = "distributions")]
    compare: Option<PathBuf>,
    /// Rounds of --compare [default: 3].
    #[arg(long, value_parser = super::values::count, requires = "compare", conflicts_with = "distributions")]
    rounds: Option<usize>,
    /// Score three controllers per mission under an older `gianduja` binary and this one, run
    /// for run, and test that the distributions agree (rank-sum p > 0.01, medians within 1%).
    #[arg(long, value_name = "OLD_BINARY")]
    distributions: Option<PathBuf>,
    /// Leaves out the EvoCom line (for the one-thread processes the scaling table starts).
    #[arg(long, hide = true, conflicts_with_all = ["compare", "distributions"])]
    without_network: bool,
}

pub(super) fn run(a: Bench) -> Result<()> {
    let missions = if a.mission.is_empty() { MISSIONS.map(String::from).to_vec() } else { a.mission.clone() };
    if let Some((_, k)) = crate::experiment::first_repeat(&a.threads) {
        bail!("--threads names {} twice: each count is measured once", a.threads[k]);
    }
    crate::experiment::named_once("--mission", "mission", &missions, crate::evaluate::scenario::load_mission)?;
    distinct_names(&missions)?;
    if let Some(old) = &a.compare {
        let runs = a.runs.unwrap_or(100);
        let rounds = a.rounds.unwrap_or(3);
        let rows = compare(old, &missions, runs, rounds, |what| super::progress::say(&format!("bench: {what}")))?;
        println!(
            "{} per mission and round, {}, one core each, interleaved",
            crate::text::counted(runs as usize, "run"),
            crate::text::counted(rounds, "round")
        );
        println!("older binary: {}", hal::host::shown(old));
        println!("{:<22} {:<12} {:>12} {:>12} {:>9}", "mission", "method", "old ms/run", "new ms/run", "speed-up");
        for c in &rows {
            println!(
                "{:<22} {:<12} {:>12.2} {:>12.2} {:>8.2}x",
                c.mission,
                c.method,
                median(&c.old_ms),
                median(&c.new_ms),
                c.ratio()
            );
        }
        return name_mission_files(&missions);
    }
    if let Some(old) = &a.distributions {
        return check_distributions(old, &missions, a.runs.unwrap_or(1000), *a.threads.iter().max().unwrap_or(&1));
    }
    let runs = a.runs.unwrap_or(200);
    let before = rss_mib();
    let all = bench(&missions, runs, &a.threads, !a.without_network)?;
    let first = &all[0];
    println!(
        "{} per line, design model; {}",
        crate::text::counted(runs as usize, "run"),
        crate::text::counted(a.threads[0], "thread")
    );
    println!(
        "{:<22} {:<12} {:>10} {:>16} {:>10} {:>7} {:>7}",
        "mission", "method", "ms/run", "robot-steps/s", "median", "robots", "s/run"
    );
    for r in first {
        println!(
            "{:<22} {:<12} {:>10.2} {:>16.0} {:>10} {:>7} {:>7}",
            r.mission,
            r.method.name(),
            r.ms_per_run,
            r.robot_steps_per_s,
            r.median_score,
            r.robots,
            r.seconds
        );
    }
    if all.len() > 1 {
        print_scaling(&a.threads, &all, &missions, runs)?;
    }
    if let (Some(before), Some(after)) = (before, rss_mib()) {
        println!("resident memory: {before:.1} MiB before, {after:.1} MiB after");
    }
    name_mission_files(&missions)
}

/// The throughput of every thread count and its scaling from the first to the last, and beside
/// it how much more as many separate one-thread processes do together: the machine's own
/// ceiling for that scaling.
fn print_scaling(
    threads: &[usize],
    all: &[Vec<crate::evaluate::bench::Row>],
    missions: &[String],
    runs: u64,
) -> Result<()> {
    let (first, last) = (threads[0], threads[threads.len() - 1]);
    let mut apart: Vec<(String, String, f64)> = Vec::new();
    // The first rows are the missions', in their order, named as the processes' rows are.
    // EvoCom's line is the first mission's: the processes time it there only.
    for (k, (mission, row)) in missions.iter().zip(&all[0]).enumerate() {
        let name = row.mission.clone();
        super::progress::say(&format!("bench: {first} then {last} processes side by side: {mission}"));
        for (method, ratio) in side_by_side(mission, &name, runs, (first, last), k == 0)? {
            apart.push((name.clone(), method, ratio));
        }
    }
    println!();
    println!("throughput by threads (runs per second of wall time, all threads together)");
    print!("{:<22} {:<12}", "mission", "method");
    for &t in threads {
        print!(" {:>9}", format!("{t} thr"));
    }
    println!(" {:>9} {:>9}", "scaling", format!("{last} procs"));
    for (k, r) in all[0].iter().enumerate() {
        print!("{:<22} {:<12}", r.mission, r.method.name());
        for rows in all {
            print!(" {:>9.1}", rows[k].runs_per_s);
        }
        print!(" {:>8.2}x", all[all.len() - 1][k].runs_per_s / r.runs_per_s);
        match apart.iter().find(|(m, method, _)| *m == r.mission && method == r.method.name()) {
            Some((_, _, ratio)) => println!(" {ratio:>8.2}x"),
            None => println!(),
        }
    }
    println!(
        "(scaling: {last} threads over {first}; {last} procs: {last} one-thread processes of this binary \
         started together over {first}, the median of {} rounds: what this machine lets threads scale to)",
        crate::evaluate::bench::SIDE_BY_SIDE_ROUNDS
    );
    Ok(())
}

/// Refuses two missions of one `name` (a file copying a built-in, changed): a benchmark row is
/// named by its mission's name, and `--compare` pairs the rows of two binaries by it (found by
/// the twentieth probe: a 4-robot copy of STOP and STOP itself were timed as one mission).
fn distinct_names(missions: &[String]) -> Result<()> {
    let names = missions
        .iter()
        .map(|m| Ok(crate::evaluate::scenario::load_mission(m)?.name))
        .collect::<Result<Vec<String>>>()?;
    if let Some((first, second)) = crate::experiment::first_repeat(&names) {
        bail!(
            "`--mission` {} and {} are both named `{}`: a benchmark names its rows by the mission's name; \
             give one of them another `name`",
            missions[first],
            missions[second],
            names[first]
        );
    }
    Ok(())
}

/// Under a table, which of its rows are of mission files: a row is named by the mission's own
/// `name`, which a file copies from the built-in it changes (found by the eighteenth probe: two
/// rows `stop`, one of them a file of 1 robot, with no word of the file).
fn name_mission_files(missions: &[String]) -> Result<()> {
    for given in missions.iter().filter_map(|m| crate::evaluate::scenario::given_mission_file(m)) {
        let mission = crate::evaluate::scenario::load_mission(given)?;
        println!(
            "{}: the mission file of the rows named {}",
            hal::host::printable(given),
            hal::host::printable(&mission.name)
        );
    }
    Ok(())
}

/// `--distributions`: the table of [`distributions`], and an error when any pair differs.
fn check_distributions(old: &Path, missions: &[String], runs: u64, threads: usize) -> Result<()> {
    let rows = distributions(old, missions, runs, threads, |what| super::progress::say(&format!("bench: {what}")))?;
    println!(
        "{} per controller (evaluation seed 1, the same run seeds under both binaries)",
        crate::text::counted(runs as usize, "run")
    );
    println!("older binary: {}", hal::host::shown(old));
    println!(
        "{:<20} {:<24} {:>10} {:>10} {:>8} {:>10} {:>10} {:>8}  agree",
        "mission", "controller", "old med", "new med", "change", "old mean", "new mean", "p"
    );
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    for d in &rows {
        println!(
            "{:<20} {:<24} {:>10.1} {:>10.1} {:>+7.2}% {:>10.1} {:>10.1} {:>8.3}  {}",
            d.mission,
            d.label,
            median(&d.old),
            median(&d.new),
            d.median_change() * 100.0,
            mean(&d.old),
            mean(&d.new),
            d.p(),
            if d.agree() { "yes" } else { "NO" }
        );
    }
    let agreeing = rows.iter().filter(|d| d.agree()).count();
    println!("{agreeing} of {} agree", rows.len());
    // A check: scripts read its verdict from the exit status.
    if agreeing < rows.len() {
        bail!(
            "the score distributions differ for {} of {} controllers (the rows marked NO)",
            rows.len() - agreeing,
            rows.len()
        );
    }
    Ok(())
}

/// The median of `v` (NaN for none).
fn median(v: &[f64]) -> f64 {
    crate::experiment::stats::Summary::of(v).map_or(f64::NAN, |s| s.median)
}

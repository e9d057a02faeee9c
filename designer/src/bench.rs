//! `gianduja bench`: how fast the simulator runs the paper's missions.

use std::time::Instant;

use anyhow::Result;
use fsm_format::{Body, Controller, Method, Network, automode};

use crate::evaluate::{run_once, run_seed};
use crate::scenario::Scenario;

/// A representative controller per built-in mission: the kind of PFSM the paper reports.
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
        _ => (
            Method::Gianduja2E,
            "--nstates 2 --s0 2 --brd0 0 --n0 1 --n0x0 0 --c0x0 5 --p0x0 1 --m0x0 10 --t0x0 0 --s1 3 --brd1 10 --n1 1 --n1x0 0 --c1x0 5 --p1x0 1 --m1x0 160 --t1x0 0",
        ),
    };
    automode::parse(method, s, Default::default()).expect("representative controllers are valid").controller
}

/// One line of the benchmark.
#[derive(Debug, Clone)]
pub struct Row {
    /// Mission.
    pub mission: String,
    /// Method of the controller.
    pub method: Method,
    /// Milliseconds per run (one core).
    pub ms_per_run: f64,
    /// Robot-steps per second.
    pub robot_steps_per_s: f64,
    /// Median score, to show the controllers do something.
    pub median_score: f64,
}

fn time(scenario: &Scenario, controller: &Controller, runs: u64) -> Result<Row> {
    let start = Instant::now();
    let mut scores = Vec::new();
    for i in 0..runs {
        scores.push(run_once(controller, &scenario.mission, &scenario.model, run_seed(1, i))?);
    }
    let seconds = start.elapsed().as_secs_f64();
    let steps = runs as f64 * f64::from(scenario.mission.steps) * scenario.mission.robots as f64;
    Ok(Row {
        mission: scenario.mission.name.clone(),
        method: controller.method,
        ms_per_run: seconds * 1000.0 / runs as f64,
        robot_steps_per_s: steps / seconds,
        median_score: crate::stats::Summary::of(&scores).map_or(0.0, |s| s.median),
    })
}

/// Resident set size of this process in MiB (Linux), if known.
pub fn rss_mib() -> Option<f64> {
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: f64 = statm.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4096.0 / (1024.0 * 1024.0))
}

/// Times `runs` runs of each mission (on one core) with its representative controller, plus an
/// EvoCom network on the first mission.
pub fn bench(missions: &[String], runs: u64) -> Result<Vec<Row>> {
    let mut rows = Vec::new();
    for name in missions {
        let scenario = Scenario::load(name, "design")?;
        rows.push(time(&scenario, &representative(name.split('@').next().unwrap_or(name)), runs)?);
    }
    if let Some(first) = missions.first() {
        let scenario = Scenario::load(first, "design")?;
        let method = Method::EvoCom;
        let mut net = Network::zeros(method);
        for (k, w) in net.weights.iter_mut().enumerate() {
            *w = ((k * 37 % 101) as f64) / 20.2 - 2.5;
        }
        rows.push(time(&scenario, &Controller { method, body: Body::Network(net) }, runs)?);
    }
    Ok(rows)
}

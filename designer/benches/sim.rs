//! Quick timing of whole runs (the `gianduja bench` command gives the full table).
use std::time::Instant;

use fsm_format::{Method, automode};
use sim_hal::{Mission, SimulationModel};

fn main() {
    let c = automode::parse(Method::Gianduja, "--nstates 2 --s0 0 --rwm0 7 --brd0 0 --n0 1 --n0x0 0 --c0x0 2 --p0x0 0.9 --s1 1 --brd1 85 --n1 1 --n1x0 0 --c1x0 5 --p1x0 0.01", Default::default()).unwrap().controller;
    for name in ["aggregation", "stop", "decision"] {
        let mission = Mission::builtin(name).unwrap().unwrap();
        let model = mission.effective_model(&SimulationModel::design()).unwrap();
        let runs = 200;
        let start = Instant::now();
        let mut total = 0.0;
        for r in 0..runs {
            total += designer::evaluate::run_once(&c, &mission, &model, r).unwrap();
        }
        let ms = start.elapsed().as_secs_f64() * 1000.0 / runs as f64;
        println!("{name:<20} {ms:6.2} ms/run  mean score {:.0}", total / runs as f64);
    }
}

//! Cost of one controller step, PFSM and network: `cargo bench -p runtime --bench step`.
//!
//! Each controller runs on a rotating set of readings with neighbours and messages, so the
//! reference model's buffer, the conditions and the behaviours all do real work.

use std::hint::black_box;
use std::time::Instant;

use fsm_format::{Body, Controller, Method, Network, automode};
use hal::rng::generator;
use hal::{RabPacket, Readings};
use runtime::Executor;

fn readings(seed: u64) -> Vec<Readings> {
    use hal::rng::Draw;
    let mut g = generator(seed);
    (0..64)
        .map(|_| {
            let mut r = Readings::default();
            for i in 0..8 {
                r.proximity[i] = if g.bernoulli(0.2) { g.uniform() as f32 } else { 0.0 };
                r.light[i] = g.uniform() as f32 * 0.3;
            }
            r.ground = [if g.bernoulli(0.1) { 1.0 } else { 0.498 }; 3];
            let n = g.below(6) as u8;
            r.packets = (0..n)
                .map(|k| RabPacket {
                    payload: [k + 1, [0, 85, 10, 160][g.below(4) as usize], 0, 0],
                    range_cm: (g.uniform() * 50.0) as f32,
                    bearing_rad: g.uniform_in(-std::f64::consts::PI, std::f64::consts::PI) as f32,
                })
                .collect();
            r
        })
        .collect()
}

fn bench(name: &str, controller: &Controller) {
    let inputs = readings(1);
    let mut rng = generator(2);
    let mut executor = Executor::new(controller, 0).unwrap();
    let steps = 2_000_000;
    for r in inputs.iter().cycle().take(10_000) {
        black_box(executor.step(r, &mut rng));
    }
    let start = Instant::now();
    for r in inputs.iter().cycle().take(steps) {
        black_box(executor.step(black_box(r), &mut rng));
    }
    let ns = start.elapsed().as_nanos() as f64 / steps as f64;
    println!("{name:<40} {ns:8.1} ns/step");
}

fn main() {
    let pfsm = automode::parse(
        Method::Gianduja,
        "--nstates 4 --s0 6 --att0 3.96 --n0 4 --n0x0 2 --c0x0 5 --p0x0 0.88 --n0x1 0 --c0x1 0 --p0x1 0.38 --n0x2 1 --c0x2 3 --p0x2 6 --w0x2 16.14 --n0x3 1 --c0x3 4 --p0x3 10 --w0x3 12.63 --s1 1 --brd1 1 --n1 1 --n1x0 0 --c1x0 1 --p1x0 0.75 --s2 0 --rwm2 50 --brd2 0 --n2 4 --n2x0 2 --c2x0 5 --p2x0 0.72 --n2x1 0 --c2x1 2 --p2x1 0.95 --n2x2 0 --c2x2 7 --p2x2 3 --w2x2 3.82 --n2x3 1 --c2x3 0 --p2x3 0.33 --s3 0 --rwm3 77 --brd3 0 --n3 3 --n3x0 0 --c3x0 7 --p3x0 7 --w3x0 16.01 --n3x1 0 --c3x1 6 --p3x1 4 --w3x1 7.28 --n3x2 0 --c3x2 2 --p3x2 0.47",
        Default::default(),
    )
    .unwrap()
    .controller;
    bench("PFSM (gianduja, 4 states, 12 transitions)", &pfsm);
    for method in [Method::EvoCom, Method::EvoCom3] {
        let mut net = Network::zeros(method);
        for (k, w) in net.weights.iter_mut().enumerate() {
            *w = ((k * 37 % 101) as f64) / 10.1 - 5.0;
        }
        bench(
            &format!("network ({method}, {} inputs)", method.network_inputs()),
            &Controller { method, body: Body::Network(net) },
        );
    }
}

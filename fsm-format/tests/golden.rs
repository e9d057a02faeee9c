//! Golden controller files committed under `tests/fixtures/golden/` must keep decoding to the
//! controllers they were written from. Regenerate (only when the format version changes, keeping
//! the old files too) with `GIANDUJA_BLESS=1 cargo test -p fsm-format --test golden`.

use fsm_format::{Body, Controller, FloorInputs, Method, Network, automode, binary};

fn golden() -> Vec<(&'static str, Controller)> {
    let pfsm = |method: Method, s: &str| automode::parse(method, s, Default::default()).unwrap().controller;
    let network = |method: Method, floor: FloorInputs| {
        let mut net = Network { floor, ..Network::zeros(method) };
        for (k, w) in net.weights.iter_mut().enumerate() {
            *w = ((k * 37) % 101) as f64 / 10.1 - 5.0;
        }
        Controller { method, body: Body::Network(net) }
    };
    vec![
        (
            "chocolate-v1",
            pfsm(
                Method::Chocolate,
                "--nstates 4 --s0 4 --att0 3.29 --n0 3 --n0x0 1 --c0x0 1 --p0x0 0.89 --n0x1 1 --c0x1 0 --p0x1 0.12 --n0x2 0 --c0x2 0 --p0x2 0.53 --s1 0 --rwm1 46 --n1 4 --n1x0 0 --c1x0 5 --p1x0 0.21 --n1x1 1 --c1x1 5 --p1x1 0.47 --n1x2 2 --c1x2 5 --p1x2 0.19 --n1x3 0 --c1x3 3 --p1x3 2 --w1x3 3.25 --s2 0 --rwm2 57 --n2 1 --n2x0 0 --c2x0 5 --p2x0 0.46 --s3 1 --n3 3 --n3x0 2 --c3x0 2 --p3x0 0.05 --n3x1 0 --c3x1 1 --p3x1 0.92 --n3x2 0 --c3x2 3 --p3x2 9 --w3x2 14.84",
            ),
        ),
        (
            "gianduja-v1",
            pfsm(
                Method::Gianduja,
                "--nstates 3 --s0 0 --rwm0 7 --brd0 0 --n0 3 --n0x0 0 --c0x0 3 --p0x0 4 --w0x0 9.67 --n0x1 1 --c0x1 0 --p0x1 0.48 --n0x2 1 --c0x2 1 --p0x2 0.12 --s1 1 --brd1 85 --n1 3 --n1x0 0 --c1x0 3 --p1x0 6 --w1x0 10.95 --n1x1 0 --c1x1 1 --p1x1 0.57 --n1x2 1 --c1x2 6 --p1x2 8 --w1x2 5.63 --s2 6 --att2 4.59 --n2 2 --n2x0 0 --c2x0 1 --p2x0 0.96 --n2x1 1 --c2x1 0 --p2x1 0.75",
            ),
        ),
        (
            "gianduja2-e-v1",
            pfsm(
                Method::Gianduja2E,
                "--nstates 2 --s0 2 --brd0 0 --n0 3 --n0x0 0 --c0x0 1 --p0x0 0.21 --m0x0 10 --t0x0 0 --n0x1 0 --c0x1 1 --p0x1 0.82 --m0x1 10 --t0x1 9 --n0x2 0 --c0x2 4 --p0x2 7 --w0x2 2.97 --m0x2 160 --t0x2 0 --s1 1 --brd1 160 --n1 1 --n1x0 0 --c1x0 5 --p1x0 0.55 --m1x0 170 --t1x0 7",
            ),
        ),
        (
            "gianduja3-v1",
            pfsm(
                Method::Gianduja3,
                "--nstates 2 --s0 7 --rep0 3.5 --mes0 120 --n0 1 --n0x0 0 --c0x0 7 --w0x0 2.5 --m0x0 50 --s1 0 --rwm1 12 --brd1 100",
            ),
        ),
        // Version 1: a network of a build before a1e2b42, which reads each ground sensor;
        // version 2: the same weights, reading the filtered floor (docs/semantics.md, E2).
        ("evocom2-v1", network(Method::EvoCom2, FloorInputs::EachSensor)),
        ("evocom2-v2", network(Method::EvoCom2, FloorInputs::Filtered)),
    ]
}

#[test]
fn golden_files_keep_decoding() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/fixtures/golden");
    let bless = std::env::var_os("GIANDUJA_BLESS").is_some();
    for (name, controller) in golden() {
        let path = format!("{dir}/{name}.gfsm");
        if bless {
            std::fs::create_dir_all(dir).unwrap();
            std::fs::write(&path, binary::encode(&controller)).unwrap();
        }
        let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
        assert_eq!(binary::decode(&bytes).unwrap_or_else(|e| panic!("{path}: {e}")), controller, "{path}");
        // And encodes back to those bytes: a version-1 file stays what the builds before wrote,
        // checksum and all.
        assert_eq!(binary::encode(&controller), bytes, "{path}");
    }
}

//! Property tests of the readers of mission and model files: damaged files (numbers replaced by
//! NaN, infinities or huge values, lines dropped or repeated, random bytes) are refused with an
//! error or accepted, never a panic; whatever is accepted runs without panicking or hanging.

use proptest::prelude::*;
use sim_hal::mission::{BUILTIN, Variant};
use sim_hal::{Mission, SimulationModel, World};

/// Odd values a careless or hostile file could hold where a number is expected.
const ODD: [&str; 10] = ["nan", "inf", "-inf", "1e308", "-1e308", "0", "-0.0", "1e-300", "4294967295", "-1"];

/// `text` with its `k`-th number (counting every number in it) replaced by `value`.
fn replace_number(text: &str, k: usize, value: &str) -> String {
    let bytes = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let (mut i, mut seen) = (0, 0);
    while i < bytes.len() {
        let starts =
            bytes[i].is_ascii_digit() && (i == 0 || !(bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_'));
        if starts {
            let mut j = i;
            while j < bytes.len() && (bytes[j].is_ascii_digit() || bytes[j] == b'.' || bytes[j] == b'e') {
                j += 1;
            }
            out.push_str(if seen == k { value } else { &text[i..j] });
            seen += 1;
            i = j;
        } else {
            out.push(bytes[i] as char);
            i += 1;
        }
    }
    out
}

/// Runs a few steps of `mission` under `model`, returning normally (the point is not to panic).
fn run_briefly(mission: &Mission, model: &SimulationModel) {
    if let Ok(model) = mission.effective_model(model)
        && let Ok(mut world) = World::new(mission, &model, 3)
    {
        for _ in 0..5 {
            world.step(|i, robot| {
                use hal::Robot;
                let _ = robot.sense();
                let _ = robot.act(&hal::Command { left_m_s: 0.1, right_m_s: 0.05 * i as f32, broadcast: 1 });
            });
        }
        let _ = world.score();
    }
}

proptest! {
    // A case that runs past the timeout (a hang) fails the test instead of stalling the suite.
    #![proptest_config(ProptestConfig { cases: 96, timeout: 60_000, ..ProptestConfig::default() })]

    #[test]
    fn missions_with_an_odd_number_are_refused_or_run(which in 0usize..6, k in 0usize..60, v in 0usize..ODD.len(), reference in any::<bool>()) {
        let text = replace_number(BUILTIN[which].1, k, ODD[v]);
        let variant = if reference { Variant::Reference } else { Variant::Paper };
        if let Ok(mission) = Mission::parse(&text, "damaged", variant) {
            run_briefly(&mission, &SimulationModel::design());
        }
    }

    #[test]
    fn missions_with_lines_dropped_or_repeated_are_refused_or_run(which in 0usize..6, line in 0usize..80, repeat in any::<bool>()) {
        let mut lines: Vec<&str> = BUILTIN[which].1.lines().collect();
        if line < lines.len() {
            if repeat { lines.insert(line, lines[line]); } else { lines.remove(line); }
        }
        if let Ok(mission) = Mission::parse(&lines.join("\n"), "damaged", Variant::Argos) {
            run_briefly(&mission, &SimulationModel::design());
        }
    }

    #[test]
    fn models_with_an_odd_number_are_refused_or_run(pseudo in any::<bool>(), k in 0usize..40, v in 0usize..ODD.len()) {
        let base = if pseudo { sim_hal::model::PSEUDO_REALITY } else { sim_hal::model::DESIGN };
        if let Ok(model) = SimulationModel::parse(&replace_number(base, k, ODD[v]), "damaged") {
            run_briefly(&Mission::builtin("beacon-decision").unwrap().unwrap(), &model);
        }
    }

    #[test]
    fn random_text_is_refused_without_a_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let text = String::from_utf8_lossy(&bytes);
        prop_assert!(Mission::parse(&text, "noise", Variant::Paper).is_err());
        prop_assert!(SimulationModel::parse(&text, "noise").is_err());
    }
}

#[test]
fn the_number_replacer_replaces_the_numbers_it_counts() {
    assert_eq!(replace_number("a = 1\nb = [2.5, 3]\nc2 = 4", 1, "nan"), "a = 1\nb = [nan, 3]\nc2 = 4");
    assert_eq!(replace_number("a = 1e3", 0, "inf"), "a = inf");
}

/// Found by the property test above: a bearing-offset limit of 4294967295° made every packet's
/// bearing a huge angle, and bringing it into a half turn one turn at a time never ended.
#[test]
fn huge_bearing_offsets_are_refused_and_huge_spreads_run() {
    let with = |name: &str, value: &str| {
        let text = sim_hal::model::PSEUDO_REALITY
            .lines()
            .map(|l| if l.starts_with(name) { format!("{name} = {value}") } else { l.to_string() })
            .collect::<Vec<_>>()
            .join("\n");
        SimulationModel::parse(&text, "damaged")
    };
    for limit in ["4294967295", "1e308", "181"] {
        let e = with("limit_deg", limit).unwrap_err().to_string();
        assert!(e.contains("limit_deg") && e.contains("at most 180"), "{e}");
    }
    let spread = with("std_dev_deg", "1e308").unwrap();
    run_briefly(&Mission::builtin("beacon-decision").unwrap().unwrap(), &spread);
}

//! Property tests of the designer's file readers (plans, robots files, tracking files, traces),
//! as the controller, mission and model readers have them: random and damaged files give an
//! error or a value, never a panic, and never an allocation sized by a number in the file.

use designer::experiment::Plan;
use designer::experiment::tracking;
use designer::fleet::robots;
use designer::view::replay;
use proptest::prelude::*;

/// Values a careless or hostile file could hold where a number is expected.
const ODD: [&str; 12] = [
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "0",
    "-1",
    "4294967295",
    "18446744073709551615",
    "99999999999999999999999",
    "1e-300",
    "\"x\"",
];

const PLAN: &str = "name = \"p\"\nmethods = [\"chocolate\", \"gianduja\"]\nmissions = [\"stop\", \"decision\"]\n\
                    designs = 5\nbudget = 200000\nseed = 2020\nevaluations = 10\nmodels = [\"design\", \"pseudo-reality\"]\n";

const ROBOTS: &str = "[defaults]\nuser = \"root\"\nport = 22\ninstall_dir = \"/home/root/gianduja\"\n\
                      ssh_options = [\"-i\", \"k\"]\n\n[[robots]]\nname = \"epuck01\"\nhost = \"10.0.1.1\"\nid = 1\n\n\
                      [[robots]]\nname = \"epuck02\"\nhost = \"10.0.1.2\"\n";

fn tracking_file() -> String {
    let mut t = String::from("step,robot,x_m,y_m,heading_rad\n");
    for step in 1..=3 {
        for robot in 0..3 {
            t.push_str(&format!("{step},{robot},0.{robot}1,-0.{step}2,0.5\n"));
        }
    }
    t
}

fn trace_file() -> String {
    let mission = sim_hal::Mission::builtin("stop").unwrap().unwrap();
    // A swarm of two, as the steps have.
    let source = mission.source.replace("robots = 20", "robots = 2");
    let header = serde_json::json!({"format": "gianduja-trace", "version": 1, "case": mission.cases[0].name,
        "mission": {"name": "stop", "toml": source}, "run": 0, "seed": 1});
    let mut t = format!("{header}\n");
    for tick in 1..=3 {
        let robot = serde_json::json!([0.1, 0.2, 0.3, 0, "stop", 0]);
        t.push_str(&format!("{}\n", serde_json::json!({"tick": tick, "score": 1.5, "robots": [robot, robot]})));
    }
    t
}

/// `text` with its `k`-th number replaced by `value`.
fn replace_number(text: &str, k: usize, value: &str) -> String {
    let bytes = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let (mut i, mut seen) = (0, 0);
    while i < bytes.len() {
        let starts = bytes[i].is_ascii_digit() && (i == 0 || !bytes[i - 1].is_ascii_alphanumeric());
        if starts {
            let mut j = i;
            while j < bytes.len() && (bytes[j].is_ascii_digit() || bytes[j] == b'.') {
                j += 1;
            }
            out.push_str(if seen == k { value } else { &text[i..j] });
            seen += 1;
            i = j;
        } else {
            let c = text[i..].chars().next().unwrap();
            out.push(c);
            i += c.len_utf8();
        }
    }
    out
}

/// `text` with line `k` dropped, repeated or swapped with the next.
fn damage_lines(text: &str, k: usize, how: u8) -> String {
    let mut lines: Vec<&str> = text.lines().collect();
    let k = k % lines.len().max(1);
    match how % 3 {
        0 => {
            lines.remove(k);
        }
        1 => lines.insert(k, lines[k]),
        _ if k + 1 < lines.len() => lines.swap(k, k + 1),
        _ => {}
    }
    lines.join("\n") + "\n"
}

/// Every reader on `text`: the point is that none panics.
fn read_all(text: &str) {
    let _ = Plan::parse(text, "p.toml");
    let _ = robots::parse(text, "robots.toml");
    let _ = tracking::read(text, "t.csv");
    let _ = replay::read(text, "t.jsonl");
}

proptest! {
    // A case that runs past the timeout (a hang) fails the test instead of stalling the suite.
    #![proptest_config(ProptestConfig { cases: 200, timeout: 60_000, ..ProptestConfig::default() })]

    #[test]
    fn odd_numbers_are_refused_or_read(k in 0usize..40, odd in 0usize..ODD.len(), which in 0usize..4) {
        let text = [PLAN.to_string(), ROBOTS.to_string(), tracking_file(), trace_file()][which].clone();
        read_all(&replace_number(&text, k, ODD[odd]));
    }

    #[test]
    fn damaged_lines_are_refused_or_read(k in 0usize..40, how in 0u8..3, which in 0usize..4) {
        let text = [PLAN.to_string(), ROBOTS.to_string(), tracking_file(), trace_file()][which].clone();
        read_all(&damage_lines(&text, k, how));
    }

    #[test]
    fn random_bytes_are_refused(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        read_all(&String::from_utf8_lossy(&bytes));
    }

    #[test]
    fn truncated_files_are_refused_or_read(cut in 0usize..2000, which in 0usize..4) {
        let text = [PLAN.to_string(), ROBOTS.to_string(), tracking_file(), trace_file()][which].clone();
        let cut = cut.min(text.len());
        let cut = (0..=cut).rev().find(|&c| text.is_char_boundary(c)).unwrap_or(0);
        read_all(&text[..cut]);
    }
}

#[test]
fn the_undamaged_files_read() {
    assert!(Plan::parse(PLAN, "p.toml").is_ok());
    assert_eq!(robots::parse(ROBOTS, "robots.toml").unwrap().len(), 2);
    assert_eq!(tracking::read(&tracking_file(), "t.csv").unwrap().len(), 3);
    assert_eq!(replay::read(&trace_file(), "t.jsonl").unwrap().steps.len(), 3);
}

#[test]
fn sizes_in_files_allocate_nothing_before_they_are_checked() {
    // A plan of 4294967295 designs, and tracking steps and robots near u32::MAX, are refused
    // at once (the test would run out of memory otherwise).
    let plan = PLAN.replace("designs = 5", "designs = 4294967295");
    assert!(Plan::parse(&plan, "p.toml").is_err());
    let track = "step,robot,x_m,y_m\n4294967295,4294967295,0,0\n";
    assert!(tracking::read(track, "t.csv").is_err());
    let track = "step,robot,x_m,y_m\n1,254,0,0\n";
    let _ = tracking::read(track, "t.csv");
}

//! `gianduja evaluate`: determinism across threads and repeats, traces, and clear refusals.

mod common;

use std::path::Path;

use common::{gianduja, temp_dir};

/// A Gianduja controller for STOP: explore, stop on white or on hearing the message, relay it.
fn controller(dir: &Path) -> String {
    let file = dir.join("stop.gfsm");
    let s = "--nstates 2 --s0 0 --rwm0 20 --brd0 0 --n0 2 --n0x0 0 --c0x0 2 --p0x0 1 --n0x1 0 --c0x1 6 --p0x1 1 --w0x1 5 --s1 1 --brd1 85";
    let out =
        gianduja(&["controller", "import", "--method", "gianduja", "--automode", s, "-o", file.to_str().unwrap()]);
    assert!(out.status.success());
    file.to_str().unwrap().to_string()
}

fn scores(json: &[u8]) -> Vec<f64> {
    let v: serde_json::Value = serde_json::from_slice(json).unwrap();
    v["scores"].as_array().unwrap().iter().map(|s| s.as_f64().unwrap()).collect()
}

#[test]
fn same_seed_same_scores_whatever_the_threads_and_different_seeds_differ() {
    let dir = temp_dir("det");
    let c = controller(&dir);
    let run = |seed: &str, threads: &str| {
        let out = gianduja(&[
            "evaluate",
            &c,
            "--mission",
            "stop",
            "--runs",
            "6",
            "--seed",
            seed,
            "--threads",
            threads,
            "--format",
            "json",
        ]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        scores(&out.stdout)
    };
    let one = run("11", "1");
    assert_eq!(one, run("11", "2"));
    assert_eq!(one, run("11", "1"));
    assert_ne!(one, run("12", "1"));
    // Runs of one evaluation differ from each other too.
    assert!(one.windows(2).any(|w| w[0] != w[1]), "{one:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn json_output_has_exactly_the_documented_fields() {
    let dir = temp_dir("json");
    let c = controller(&dir);
    let out = gianduja(&["evaluate", &c, "--mission", "aggregation", "--runs", "3", "--seed", "5", "--format", "json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    assert_eq!(keys, ["controller", "method", "mission", "model", "seed", "runs", "scores", "summary"]);
    let run_keys: Vec<&str> = v["runs"][0].as_object().unwrap().keys().map(String::as_str).collect();
    assert_eq!(run_keys, ["run", "seed", "score"]);
    let summary_keys: Vec<&str> = v["summary"].as_object().unwrap().keys().map(String::as_str).collect();
    assert_eq!(summary_keys, ["median", "q1", "q3", "min", "max", "mean"]);
    assert_eq!(v["method"], "gianduja");
    assert_eq!(v["mission"], "aggregation");
    assert_eq!(v["model"], "design");
    // Run seeds are derive_seed(S, i).
    assert_eq!(v["runs"][2]["seed"].as_u64().unwrap(), hal::rng::derive_seed(5, 2));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn traces_are_identical_on_repeats_and_end_on_the_runs_score() {
    let dir = temp_dir("trace");
    let c = controller(&dir);
    let trace = |name: &str| {
        let path = dir.join(name);
        let out = gianduja(&[
            "evaluate",
            &c,
            "--mission",
            "beacon-stop",
            "--runs",
            "3",
            "--seed",
            "2",
            "--format",
            "json",
            "--trace",
            path.to_str().unwrap(),
            "--trace-run",
            "2",
        ]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        (std::fs::read_to_string(path).unwrap(), scores(&out.stdout))
    };
    let (a, scores_a) = trace("a.jsonl");
    let (b, _) = trace("b.jsonl");
    assert_eq!(a, b);
    let lines: Vec<serde_json::Value> = a.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), 1 + 1200);
    let header = &lines[0];
    assert_eq!(header["format"], "gianduja-trace");
    assert_eq!((header["seed"].as_u64(), header["run"].as_u64()), (Some(2), Some(2)));
    assert!(header["mission"]["toml"].as_str().unwrap().contains("name = \"beacon-stop\""));
    assert!(header["model"]["toml"].as_str().unwrap().contains("range_m = 0.6"));
    let last = &lines[1200];
    assert_eq!(last["tick"], 1200);
    assert_eq!(last["score"].as_f64().unwrap(), scores_a[2]);
    assert_eq!(last["robots"].as_array().unwrap().len(), 20);
    let robot = &last["robots"][0];
    assert!(robot[3].is_u64() && robot[4].is_string() && robot[5].is_u64(), "{robot}");
    assert!(last["beacon"].is_array());
    // A page that is not named .html is refused before the runs, leaving no trace behind.
    let (trace, page) = (dir.join("c.jsonl"), dir.join("page.txt"));
    let (trace, page) = (trace.to_str().unwrap(), page.to_str().unwrap());
    let out = gianduja(&["evaluate", &c, "--mission", "stop", "--runs", "2", "--trace", trace, "--replay", page]);
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && e.contains("name it .html"), "{e}");
    assert!(!Path::new(trace).exists(), "the trace was written before the refusal");
    // A trace written over the controller it traces is refused before the runs.
    let before = std::fs::read(&c).unwrap();
    let out = gianduja(&["evaluate", &c, "--mission", "stop", "--runs", "2", "--trace", &c]);
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && e.contains("the controller and --trace are the same file"), "{e}");
    assert_eq!(std::fs::read(&c).unwrap(), before);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_pseudo_reality_gives_other_scores_than_the_design_model() {
    let dir = temp_dir("pr");
    let c = controller(&dir);
    let run = |model: &str| {
        scores(
            &gianduja(&["evaluate", &c, "--mission", "stop", "--runs", "4", "--model", model, "--format", "json"])
                .stdout,
        )
    };
    assert_ne!(run("design"), run("pseudo-reality"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_arguments_are_refused_clearly() {
    let dir = temp_dir("bad");
    let c = controller(&dir);
    let out = gianduja(&["evaluate", &c, "--mission", "foraging"]);
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && e.contains("unknown mission `foraging`") && e.contains("beacon-stop@reference"),
        "{e}"
    );
    let out = gianduja(&["evaluate", &c, "--mission", "stop", "--model", "reality"]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("unknown model `reality`"));
    let bad_model = dir.join("m.toml");
    std::fs::write(&bad_model, sim_hal::model::DESIGN.replace("noise_std_dev_m", "nois_std_deviation")).unwrap();
    let out = gianduja(&["evaluate", &c, "--mission", "stop", "--model", bad_model.to_str().unwrap()]);
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && e.contains("unknown field `nois_std_deviation`"), "{e}");
    let out = gianduja(&["evaluate", &c, "--mission", "beacon-stop", "--runs", "1"]);
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success()
            && e.contains(
                "needs robots that hear message bytes 10, 160, which gianduja does not have (its bytes are 85)"
            ),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bench_sets_the_threads_scaling_beside_what_separate_processes_give() {
    let out =
        gianduja(&["bench", "--mission", "stop", "--mission", "decision", "--threads", "1,2", "--runs", "2", "-v"]);
    assert!(out.status.success(), "{out:?}");
    let text = String::from_utf8_lossy(&out.stdout);
    // The processes time the network on the first mission only: the table has no other line of it.
    let timing: Vec<String> = String::from_utf8_lossy(&out.stderr)
        .lines()
        .filter_map(|l| l.split_once("timing ").map(|(_, t)| t.to_string()))
        .collect();
    let of = |mission: &str| timing.iter().filter(|t| t.contains(&format!("--mission {mission} "))).collect::<Vec<_>>();
    assert!(!of("stop").is_empty() && of("stop").iter().all(|t| !t.contains("--without-network")), "{timing:?}");
    assert!(
        !of("decision").is_empty() && of("decision").iter().all(|t| t.ends_with("--without-network")),
        "{timing:?}"
    );
    let header = text.lines().find(|l| l.contains("scaling")).unwrap_or_else(|| panic!("no scaling table: {text}"));
    assert!(header.contains("2 procs"), "{header}");
    let table: Vec<&str> = text.lines().skip_while(|l| !l.contains("scaling")).skip(1).collect();
    // Both missions' PFSMs and the first mission's network, each with every column.
    for (mission, method) in [("stop", "gianduja"), ("decision", "gianduja"), ("stop", "evocom")] {
        let row = table
            .iter()
            .find(|l| l.split_whitespace().take(2).eq([mission, method]))
            .unwrap_or_else(|| panic!("no {mission} {method} row: {text}"));
        // mission, method, 1 thr, 2 thr, scaling, 2 procs: every figure a positive number.
        let figures: Vec<f64> =
            row.split_whitespace().skip(2).map(|w| w.trim_end_matches('x').parse().unwrap()).collect();
        assert!(figures.len() == 4 && figures.iter().all(|&f| f > 0.0), "{row}");
    }
}

#[test]
fn the_processes_of_the_scaling_table_can_leave_the_network_out() {
    let out = gianduja(&["bench", "--mission", "stop", "--runs", "2", "--without-network"]);
    assert!(out.status.success(), "{out:?}");
    let text = String::from_utf8_lossy(&out.stdout);
    let methods: Vec<&str> =
        text.lines().filter(|l| l.starts_with("stop ")).filter_map(|l| l.split_whitespace().nth(1)).collect();
    assert_eq!(methods, ["gianduja"], "{text}");
}

#[test]
fn a_trace_is_not_mixed_into_a_machine_readable_report_on_the_standard_output() {
    // Found by the twenty-first probe: `--trace /dev/stdout --format json` put the trace before
    // the JSON, which no parser then reads.
    let dir = temp_dir("evaluate-trace-stdout");
    let c = controller(&dir);
    let traced = |format: &str| {
        gianduja(&["evaluate", &c, "--mission", "stop", "--runs", "1", "--trace", "/dev/stdout", "--format", format])
    };
    for (format, name) in [("json", "JSON"), ("csv", "CSV")] {
        let out = traced(format);
        let said = String::from_utf8_lossy(&out.stderr);
        let needle = format!("--trace is the standard output, which the {name} report must have to itself");
        assert!(!out.status.success() && said.contains(&needle), "{said}");
        assert!(out.stdout.is_empty(), "{format}: {}", String::from_utf8_lossy(&out.stdout));
    }
    // A table for people may follow the trace.
    let out = traced("text");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("{\"format\":\"gianduja-trace\""));
}

//! `gianduja experiment`, `report` and `score-tracking`: a reduced plan end to end, killed midway
//! and resumed to the same results; real-robot runs from tracking files scored as the simulator
//! scores them.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{gianduja, temp_dir};

/// The smoke plan shipped in `plans/` (2 methods, 1 mission, 3 designs, the smallest budget).
const SMOKE: &str = include_str!("../../plans/smoke.toml");

fn design_dirs(root: &Path) -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(root.join("designs")).unwrap().map(|e| e.unwrap().path()).collect();
    dirs.sort();
    dirs
}

/// A design's result without its wall time, and its controller file.
fn outcome(design: &Path) -> (serde_json::Value, Vec<u8>) {
    let mut result: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(design.join("result.json")).unwrap()).unwrap();
    result.as_object_mut().unwrap().remove("seconds");
    (result, std::fs::read(design.join("controller.gfsm")).unwrap())
}

fn experiment(plan: &Path, dir: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["experiment", plan.to_str().unwrap(), "-o", dir.to_str().unwrap(), "--threads", "2"];
    args.extend_from_slice(extra);
    gianduja(&args)
}

/// Converts a simulated trace into the tracking CSV a camera system would export.
fn tracking_csv(trace: &str) -> (String, serde_json::Value) {
    let mut lines = trace.lines().map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap());
    let header = lines.next().unwrap();
    let mut csv = String::from("# exported from a gianduja trace\nstep,robot,x_m,y_m,heading_rad\n");
    for step in lines {
        for (robot, r) in step["robots"].as_array().unwrap().iter().enumerate() {
            csv.push_str(&format!("{},{robot},{},{},{}\n", step["tick"], r[0], r[1], r[2]));
        }
    }
    (csv, header)
}

/// Traces run `run` of `controller` on `mission` and returns (tracking CSV, header, the score).
fn traced(dir: &Path, controller: &str, mission: &str, run: u32) -> (String, serde_json::Value, f64) {
    let trace = dir.join(format!("{mission}-{run}.jsonl"));
    let runs = (run + 1).to_string();
    let out = gianduja(&[
        "evaluate",
        controller,
        "--mission",
        mission,
        "--runs",
        &runs,
        "--seed",
        "31",
        "--format",
        "json",
        "--trace",
        trace.to_str().unwrap(),
        "--trace-run",
        &run.to_string(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let score = v["scores"][run as usize].as_f64().unwrap();
    let (csv, header) = tracking_csv(&std::fs::read_to_string(trace).unwrap());
    (csv, header, score)
}

fn score_tracking(file: &Path, args: &[&str]) -> f64 {
    let mut all = vec!["score-tracking", file.to_str().unwrap()];
    all.extend_from_slice(args);
    let out = gianduja(&all);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    text.trim().strip_prefix("score ").unwrap().parse().unwrap()
}

/// Real robots: the schedule lists every controller once, in a random order; tracked runs
/// (here, simulated traces exported as tracking CSV) come back as the model "real".
fn import_simulated_real_runs(plan: &Path, cut: &Path, dir: &Path, dirs: &[PathBuf]) {
    let out = experiment(plan, cut, &["--robot-schedule"]);
    assert!(out.status.success());
    let schedule = std::fs::read_to_string(cut.join("robot-schedule.csv")).unwrap();
    let mut ids: Vec<usize> = schedule.lines().skip(1).map(|l| l.split(',').nth(1).unwrap().parse().unwrap()).collect();
    assert_ne!(ids, (0..6).collect::<Vec<_>>(), "not shuffled");
    ids.sort_unstable();
    assert_eq!(ids, (0..6).collect::<Vec<_>>());
    // Written again over itself, but not over notes kept there (the twentieth probe).
    assert!(experiment(plan, cut, &["--robot-schedule"]).status.success());
    std::fs::write(cut.join("robot-schedule.csv"), "notes\n").unwrap();
    let out = experiment(plan, cut, &["--robot-schedule"]);
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && e.contains("holds something that is not a robot schedule"), "{e}");
    std::fs::write(cut.join("robot-schedule.csv"), &schedule).unwrap();
    let real = dir.join("real");
    std::fs::create_dir_all(&real).unwrap();
    let mut manifest = String::from("design,file,case,beacon_start_step\n");
    let mut simulated = Vec::new();
    for (id, d) in dirs.iter().enumerate() {
        let (csv, _, score) = traced(&real, d.join("controller.gfsm").to_str().unwrap(), "stop", 0);
        std::fs::write(real.join(format!("run-{id}.csv")), csv).unwrap();
        manifest.push_str(&format!("{id},run-{id}.csv,,\n"));
        simulated.push(score);
    }
    std::fs::write(real.join("runs.csv"), manifest).unwrap();
    let out = experiment(plan, cut, &["--import-real", real.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let real_of = |d: &PathBuf| {
        let result: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("result.json")).unwrap()).unwrap();
        result["scores"]["real"][0].as_f64()
    };
    for (k, d) in dirs.iter().enumerate() {
        assert_eq!(real_of(d), Some(simulated[k]), "{}", d.display());
    }
    // Found by the thirteenth probe: a later manifest mixed with the earlier one, and one run
    // could count for two designs across two imports. A manifest lists every real run: the
    // designs it leaves out have none.
    let partial = dir.join("partial");
    std::fs::create_dir_all(&partial).unwrap();
    // Its fields quoted, as spreadsheets write them: a file name may hold a comma.
    std::fs::copy(real.join("run-0.csv"), partial.join("run 0, lab.csv")).unwrap();
    let quoted = "\"design\",\"file\",\"case\",\"beacon_start_step\"\n1,\"run 0, lab.csv\",\"\",\n";
    std::fs::write(partial.join("runs.csv"), quoted).unwrap();
    let out = experiment(plan, cut, &["--import-real", partial.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("design 0: no real runs"));
    assert_eq!((real_of(&dirs[0]), real_of(&dirs[2])), (None, None));
    assert!(real_of(&dirs[1]).is_some());
    // And into a directory that holds no experiment, nothing is imported.
    let none = dir.join("no-experiment");
    let out = experiment(plan, &none, &["--import-real", real.to_str().unwrap()]);
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("no such directory (an experiment directory holds plan.toml)")
    );
    assert!(!none.exists());
    let out = experiment(plan, cut, &["--import-real", real.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for (k, d) in dirs.iter().enumerate() {
        assert_eq!(real_of(d), Some(simulated[k]), "{}", d.display());
    }
}

/// The report of the experiment in `cut`: CSV, figures (SVG and PNG) and the documents.
fn assert_report(cut: &Path) {
    let out = gianduja(&["report", cut.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let csv = std::fs::read_to_string(cut.join("results.csv")).unwrap();
    assert_eq!(csv.lines().next(), Some("design,method,mission,index,model,run,score,optimisers"));
    // 6 designs × 2 models × 2 evaluations, and 6 real runs, each saying the optimisers' revision.
    assert_eq!(csv.lines().count(), 1 + 24 + 6);
    let revision = format!(",{}", designer::optimise::journal::OPTIMISERS_REVISED);
    assert!(csv.lines().skip(1).all(|l| l.ends_with(&revision)), "{csv}");
    assert_eq!(csv.lines().filter(|l| l.contains(",real,")).count(), 6);
    for figure in ["boxplot-stop", "friedman-design", "friedman-pseudo-reality", "friedman-real"] {
        let png = std::fs::read(cut.join("figures").join(format!("{figure}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{figure}.png");
        let svg = std::fs::read_to_string(cut.join("figures").join(format!("{figure}.svg"))).unwrap();
        assert!(svg.starts_with("<svg") || svg.starts_with("<?xml"), "{figure}.svg");
    }
    let md = std::fs::read_to_string(cut.join("report.md")).unwrap();
    for needle in ["Smoke test", "Wilcoxon", "Friedman", "Table 4", "figures/controller-0000.svg"] {
        assert!(md.contains(needle), "report.md lacks {needle}");
    }
    let html = std::fs::read_to_string(cut.join("report.html")).unwrap();
    assert!(html.contains("<svg") && !html.contains("src=\"figures/"), "report.html is not self-contained");
}

#[test]
fn a_killed_experiment_resumes_to_the_same_results_and_reports() {
    let dir = temp_dir("experiment");
    let plan = dir.join("smoke.toml");
    std::fs::write(&plan, SMOKE).unwrap();
    let cut = dir.join("cut");

    // Kill the experiment (SIGKILL, no chance to clean up) once design 1 is under way.
    let mut child = Command::new(env!("CARGO_BIN_EXE_gianduja"))
        .args(["experiment", plan.to_str().unwrap(), "-o", cut.to_str().unwrap(), "--threads", "2"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    let checkpoint_of_1 = || {
        cut.join("designs").exists()
            && design_dirs(&cut)
                .iter()
                .any(|d| d.ends_with("0001-stop-gianduja-1") && d.join("design.checkpoint").exists())
    };
    while !checkpoint_of_1() {
        assert!(started.elapsed() < Duration::from_secs(600), "design 1 never started");
        assert!(child.try_wait().unwrap().is_none(), "the experiment ended before it could be killed");
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(300));
    child.kill().unwrap();
    child.wait().unwrap();
    let finished_before = design_dirs(&cut).iter().filter(|d| d.join("result.json").exists()).count();
    assert!(finished_before < 6, "the kill came too late to test anything");

    // Re-running finishes the plan; design 1 resumes from its checkpoint.
    let out = experiment(&plan, &cut, &[]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("6 of 6 designs finished"));
    let dirs = design_dirs(&cut);
    assert_eq!(dirs.len(), 6);
    assert!(dirs.iter().all(|d| !d.join("design.checkpoint").exists()));
    // Running it again recomputes nothing.
    let out = experiment(&plan, &cut, &[]);
    assert!(out.status.success() && String::from_utf8_lossy(&out.stderr).lines().all(|l| !l.starts_with("design ")));

    // The interrupted design and a later one, run alone (as cluster jobs would) in a fresh
    // directory, give the same controllers and scores.
    let fresh = dir.join("fresh");
    for id in ["1", "4"] {
        let out = experiment(&plan, &fresh, &["--only", id]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    let alone = design_dirs(&fresh);
    assert_eq!(alone.len(), 2);
    for d in &alone {
        let twin = cut.join("designs").join(d.file_name().unwrap());
        assert_eq!(outcome(d), outcome(&twin), "{}", d.display());
    }
    let out = experiment(&plan, &fresh, &["--only", "6"]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("designs 0 to 5"));
    // Another plan in the same directory is refused.
    let other = dir.join("other.toml");
    std::fs::write(&other, SMOKE.replace("seed = 7", "seed = 8")).unwrap();
    let out = experiment(&other, &cut, &[]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("already holds another plan"));

    // Another plan cannot import into it either (found by the thirteenth probe).
    let out = experiment(&other, &cut, &["--import-real", dir.to_str().unwrap()]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("already holds another plan"));

    import_simulated_real_runs(&plan, &cut, &dir, &dirs);
    assert_report(&cut);
    // A controller swapped in by hand, of the same method, is not shown as the design's (found
    // by the thirteenth probe): the result records its checksum.
    let (first, second) = (dirs[0].join("controller.gfsm"), dirs[1].join("controller.gfsm"));
    let kept = std::fs::read(&first).unwrap();
    std::fs::copy(&second, &first).unwrap();
    let out = gianduja(&["report", cut.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("is not the controller design 0 made"));
    std::fs::write(&first, kept).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn tracked_runs_score_as_the_simulator_scored_them() {
    let dir = temp_dir("tracking");
    let controller = common::import(
        &dir,
        "c",
        "gianduja2",
        "--nstates 2 --s0 0 --rwm0 20 --brd0 0 --n0 1 --n0x0 0 --c0x0 2 --p0x0 1 --s1 1 --brd1 10",
    );
    // One case (stop), a case to name (decision: the spot colour), a beacon starting at random
    // (beacon-stop).
    for (mission, run) in [("stop", 1), ("decision", 0), ("decision", 1), ("beacon-stop", 2)] {
        let (csv, header, score) = traced(&dir, &controller, mission, run);
        let file = dir.join(format!("{mission}-{run}.csv"));
        std::fs::write(&file, &csv).unwrap();
        let case = header["case"].as_str().unwrap().to_string();
        let mut args = vec!["--mission", mission, "--case", &case];
        let start = header["beacon_start_step"].as_u64().map(|s| s.to_string());
        if let Some(s) = &start {
            args.extend(["--beacon-start", s]);
        }
        assert_eq!(score_tracking(&file, &args), score, "{mission} run {run}");
        // Without the case or the beacon's start, the run cannot be scored and we say why.
        let path = file.to_str().unwrap();
        let (missing, without) = match mission {
            "decision" => ("--case", vec!["score-tracking", path, "--mission", mission]),
            "beacon-stop" => ("--beacon-start", vec!["score-tracking", path, "--mission", mission, "--case", &case]),
            _ => continue,
        };
        let out = gianduja(&without);
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && e.contains(missing), "{e}");
    }
    // A truncated file (a robot missing from the last step) is refused, naming the step.
    let (csv, _, _) = traced(&dir, &controller, "stop", 0);
    let file = dir.join("cut.csv");
    std::fs::write(&file, &csv[..csv.trim_end().rfind('\n').unwrap()]).unwrap();
    let out = gianduja(&["score-tracking", file.to_str().unwrap(), "--mission", "stop"]);
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && e.contains("step 1200 does not list robot "), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_slurm_array_task_runs_one_design_and_the_merge_step_reports() {
    let dir = temp_dir("slurm");
    let plan = dir.join("smoke.toml");
    std::fs::write(&plan, SMOKE).unwrap();
    // Found by a hostile-input probe: the scripts' paths were not quoted, so a directory whose
    // name the shell reads as code ran that code. `#SBATCH` lines cannot quote: a space is refused.
    let spaced = experiment(&plan, &dir.join("my exp"), &["--slurm"]);
    let e = String::from_utf8_lossy(&spaced.stderr);
    assert!(!spaced.status.success() && e.contains("cannot name a directory with a space in its path"), "{e}");
    // Said as typed, not escaped as Rust's debug format does (`x5\'q`; the twentieth probe).
    let quoted = experiment(&plan, &dir.join("x5'q"), &["--slurm"]);
    let e = String::from_utf8_lossy(&quoted.stderr);
    assert!(!quoted.status.success() && e.contains("x5'q: Slurm's") && e.contains("with `'` in"), "{e}");
    let out_dir = dir.join("exp;$(touch${IFS}pwned)");
    let out = experiment(&plan, &out_dir, &["--slurm", "--cpus-per-task", "2"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("6 tasks of 2 cores"));
    let slurm = out_dir.join("slurm");
    let designs = std::fs::read_to_string(slurm.join("designs.sh")).unwrap();
    assert!(designs.contains("#SBATCH --array=0-5") && designs.contains("#SBATCH --cpus-per-task=2"), "{designs}");
    for script in ["designs.sh", "report.sh", "submit.sh"] {
        let ok = Command::new("bash").arg("-n").arg(slurm.join(script)).status().unwrap();
        assert!(ok.success(), "{script} is not valid bash");
    }
    // Play Slurm: task 4 of the array, then the merge step.
    let submit = std::fs::read_to_string(slurm.join("submit.sh")).unwrap();
    assert!(submit.contains("sbatch --parsable '/"), "absolute, quoted paths: {submit}");
    let task = Command::new("bash")
        .current_dir(&dir)
        .arg(slurm.join("designs.sh"))
        .env("SLURM_ARRAY_TASK_ID", "4")
        .env("SLURM_CPUS_PER_TASK", "2")
        .output()
        .unwrap();
    assert!(task.status.success(), "{}", String::from_utf8_lossy(&task.stderr));
    let dirs = design_dirs(&out_dir);
    assert_eq!(dirs.len(), 1);
    assert!(dirs[0].ends_with("0004-stop-evocom-1") && dirs[0].join("result.json").exists(), "{dirs:?}");
    let report = Command::new("bash").arg(slurm.join("report.sh")).output().unwrap();
    assert!(report.status.success(), "{}", String::from_utf8_lossy(&report.stderr));
    assert!(out_dir.join("report.md").exists());
    assert!(!dir.join("pwned").exists() && !Path::new("pwned").exists(), "the path ran as code");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn ctrl_c_while_a_design_is_evaluated_stops_the_experiment_and_keeps_its_checkpoint() {
    use nix::sys::signal::{Signal, kill};
    use nix::unistd::Pid;
    // Found by the twenty-first probe: the evaluation ran to its end, and the process exited 0.
    let dir = temp_dir("experiment-evaluation-signal");
    let plan = dir.join("long.toml");
    let text = "name = \"long\"\nmethods = [\"gianduja\"]\nmissions = [\"stop\"]\nseed = 1\nbudget = 1350\n\
                designs = 1\nevaluations = 100000\nmodels = [\"design\"]\n";
    std::fs::write(&plan, text).unwrap();
    let root = dir.join("out");
    let child = Command::new(env!("CARGO_BIN_EXE_gianduja"))
        .args(["experiment", plan.to_str().unwrap(), "-o", root.to_str().unwrap(), "--threads", "2"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let design = root.join("designs/0000-stop-gianduja-0");
    let started = Instant::now();
    // The controller is written when the design ends and its evaluation begins.
    while !design.join("controller.gfsm").exists() {
        assert!(started.elapsed() < Duration::from_secs(600), "the design never ended");
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(300));
    kill(Pid::from_raw(child.id() as i32), Signal::SIGINT).unwrap();
    let asked = Instant::now();
    let out = child.wait_with_output().unwrap();
    let said = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{said}");
    assert!(said.contains("design 0 interrupted while its controller was evaluated under the design model"), "{said}");
    // 100,000 runs take minutes: it stopped within a part of them.
    assert!(asked.elapsed() < Duration::from_secs(60), "it took {:?} to stop", asked.elapsed());
    assert!(design.join("design.checkpoint").exists() && !design.join("result.json").exists());
}

#[test]
fn a_plan_whose_name_gives_no_directory_of_its_own_is_refused() {
    // Found by the twenty-first probe: `...toml` put its experiment in `experiments/..`.
    let dir = temp_dir("experiment-dots");
    for name in ["...toml", "..toml"] {
        std::fs::write(dir.join(name), SMOKE).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_gianduja"))
            .args(["experiment", name, "--robot-schedule"])
            .current_dir(&dir)
            .output()
            .unwrap();
        let said = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && said.contains("name one with -o DIR"), "{name}: {said}");
        for written in [dir.to_path_buf(), dir.join("experiments")] {
            assert!(!written.join("plan.toml").exists() && !written.join("robot-schedule.csv").exists(), "{name}");
        }
    }
}

/// Rewrites the checkpoint at `path` as an earlier build's journal version 4 would have it (the
/// same layout; the version, then the CRC-32 of the body).
fn as_version_4(path: &Path) {
    let mut bytes = std::fs::read(path).unwrap();
    assert!(bytes.starts_with(b"GDCK") && bytes[4] == 5, "a version 5 checkpoint");
    bytes[4] = 4;
    let end = bytes.len() - 4;
    let crc = crc32fast::hash(&bytes[4..end]).to_le_bytes();
    bytes[end..].copy_from_slice(&crc);
    std::fs::write(path, bytes).unwrap();
}

#[test]
fn a_design_an_earlier_build_began_is_left_and_the_others_go_on() {
    // Found by the twenty-sixth probe: an iterated F-race's checkpoint of an earlier build ended
    // the experiment at its design, and `design` sent its user round in a circle (a new design
    // said to resume it, the resume said to start anew).
    let dir = temp_dir("experiment-outdated");
    let plan = dir.join("two.toml");
    std::fs::write(
        &plan,
        "name = \"two\"\nmethods = [\"chocolate\"]\nmissions = [\"stop\"]\ndesigns = 2\nbudget = 1350\nseed = 3\n\
         evaluations = 1\nmodels = [\"design\"]\n",
    )
    .unwrap();
    let (c, stale) = (dir.join("c.gfsm"), dir.join("c.gfsm.checkpoint"));
    let base = ["design", "--mission", "stop", "--method", "chocolate", "--budget", "1350", "-o"];
    let cut = gianduja(&[&base[..], &[c.to_str().unwrap(), "--stop-after", "100"]].concat());
    assert_eq!(cut.status.code(), Some(130), "{}", String::from_utf8_lossy(&cut.stderr));
    as_version_4(&stale);
    let before = std::fs::read(&stale).unwrap();
    let resumed = gianduja(&["design", "--resume", stale.to_str().unwrap()]);
    let e = String::from_utf8_lossy(&resumed.stderr);
    assert!(!resumed.status.success() && e.contains("earlier build (journal version 4)"), "{e}");
    assert!(
        e.contains("start the design again: gianduja design --mission stop --method chocolate --budget 1350"),
        "{e}"
    );
    assert!(!e.contains("designing"), "refused before the design's banner: {e}");
    let anew = gianduja(&[&base[..], &[c.to_str().unwrap()]].concat());
    let e = String::from_utf8_lossy(&anew.stderr);
    assert!(!anew.status.success() && e.contains("remove it to start this design afresh"), "{e}");
    assert_eq!(std::fs::read(&stale).unwrap(), before, "the checkpoint is left as it was");
    // In an experiment, that design is left and the other runs; the exit says which was not.
    let root = dir.join("exp");
    assert!(experiment(&plan, &root, &["--slurm"]).status.success());
    let first = root.join("designs/0000-stop-chocolate-0");
    std::fs::create_dir_all(&first).unwrap();
    std::fs::copy(&stale, first.join("design.checkpoint")).unwrap();
    let out = experiment(&plan, &root, &[]);
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && e.contains("not run, begun by an earlier build (see above): design 0."), "{e}");
    assert!(root.join("designs/0001-stop-chocolate-1/result.json").is_file(), "the other design ran: {e}");
    assert_eq!(std::fs::read(first.join("design.checkpoint")).unwrap(), before);
    assert!(!first.join("result.json").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

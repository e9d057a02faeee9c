//! The real irace (Debian's r-cran-irace) tunes Gianduja on STOP through an exported scenario;
//! its best configuration reads back as a controller that evaluates. `scripts/test.sh`
//! installs irace.

mod common;

use std::path::PathBuf;
use std::process::Command;

use common::{gianduja, temp_dir};

/// The irace command-line program of the installed R package.
fn irace() -> PathBuf {
    let out = Command::new("Rscript")
        .args(["-e", "cat(system.file('bin', 'irace', package = 'irace'))"])
        .output()
        .expect("these tests need R with the irace package (Debian: r-cran-irace; scripts/test.sh installs it)");
    let path = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim().to_string());
    assert!(path.is_file(), "the irace package is not installed (Debian: r-cran-irace)");
    path
}

fn score(stdout: &[u8]) -> f64 {
    let text = String::from_utf8_lossy(stdout);
    text.lines().nth(1).and_then(|l| l.split(',').nth(2)).and_then(|s| s.trim().parse().ok()).unwrap_or(f64::NAN)
}

#[test]
fn irace_tunes_through_our_target_runner_and_its_best_configuration_imports() {
    let dir = temp_dir("irace");
    let scenario = dir.join("scenario");
    let out = gianduja(&[
        "irace",
        "export",
        "--method",
        "gianduja",
        "--mission",
        "stop",
        "--budget",
        "1350",
        "--seed",
        "5",
        "--parallel",
        "2",
        "--instances",
        "200",
        scenario.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for file in ["parameters.txt", "scenario.txt", "instances.txt", "target-runner"] {
        assert!(scenario.join(file).exists(), "{file}");
    }

    // The target runner prints the negated score of one simulation on the instance's seed.
    let config = "--nstates 1 --s0 0 --rwm0 5 --brd0 0";
    let cost = Command::new(scenario.join("target-runner"))
        .current_dir(&scenario)
        .args(["1", "1", "77", "12345"])
        .args(config.split(' '))
        .output()
        .unwrap();
    assert!(cost.status.success(), "{}", String::from_utf8_lossy(&cost.stderr));
    let cost: f64 = String::from_utf8_lossy(&cost.stdout).trim().parse().unwrap();
    let c = common::import(&dir, "c", "gianduja", config);
    let direct = gianduja(&["evaluate", &c, "--mission", "stop", "--runs", "1", "--seed", "12345", "--format", "csv"]);
    assert_eq!(cost, -score(&direct.stdout));

    // irace's own check of the scenario passes (found by the twenty-sixth probe: it runs the
    // target runner with the configuration ids testConfig1 and testConfig2, which were refused).
    let check =
        Command::new(irace()).current_dir(&scenario).args(["--scenario", "scenario.txt", "--check"]).output().unwrap();
    assert!(check.status.success(), "irace --check failed:\n{}", String::from_utf8_lossy(&check.stdout));

    // irace itself, at the smallest budget it accepts.
    let run = Command::new(irace()).current_dir(&scenario).args(["--scenario", "scenario.txt"]).output().unwrap();
    let log = String::from_utf8_lossy(&run.stdout).into_owned();
    assert!(run.status.success(), "irace failed:\n{log}\n{}", String::from_utf8_lossy(&run.stderr));
    let marker = "# Best configurations as commandlines";
    let best = log
        .lines()
        .skip_while(|l| !l.starts_with(marker))
        .nth(1)
        .unwrap_or_else(|| panic!("no best configuration in irace's output:\n{log}"))
        .to_string();
    let file = PathBuf::from(common::import_from(&dir, "best", "gianduja", "--irace-line", &best));
    // The controller is irace's configuration, parameter for parameter.
    let exported = gianduja(&["controller", "export", file.to_str().unwrap(), "--format", "automode"]);
    let configuration = best.split_once(' ').unwrap().1.trim();
    assert_eq!(String::from_utf8_lossy(&exported.stdout).trim(), configuration);
    let evaluated =
        gianduja(&["evaluate", file.to_str().unwrap(), "--mission", "stop", "--runs", "5", "--format", "csv"]);
    assert!(evaluated.status.success() && score(&evaluated.stdout).is_finite());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_mission_file_named_relative_to_here_is_found_by_the_target_runner() {
    // Found by a hostile-input probe: the export wrote `--mission 'm.toml'` and the target
    // runner, run by irace inside the scenario directory, could not find it.
    let dir = temp_dir("irace-relative");
    std::fs::write(dir.join("m.toml"), sim_hal::mission::BUILTIN[1].1).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_gianduja"))
        .current_dir(&dir)
        .args(["irace", "export", "--method", "chocolate", "--mission", "m.toml", "--budget", "1350", "scenario"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("run: cd -- 'scenario' && irace"));
    let cost = Command::new(dir.join("scenario/target-runner"))
        .current_dir(dir.join("scenario"))
        .args(["1", "1", "77", "12345", "--nstates", "1", "--s0", "0", "--rwm0", "5"])
        .output()
        .unwrap();
    assert!(cost.status.success(), "{}", String::from_utf8_lossy(&cost.stderr));
    assert!(String::from_utf8_lossy(&cost.stdout).trim().parse::<f64>().is_ok());
    std::fs::remove_dir_all(&dir).unwrap();
}

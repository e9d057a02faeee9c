//! `gianduja design`: the same controller whatever the threads, after an interruption and a
//! resume as without, and clear refusals before any work.

mod common;

use common::{gianduja, temp_dir};

fn design(dir: &std::path::Path, name: &str, extra: &[&str]) -> std::process::Output {
    let out = dir.join(name);
    let mut args = vec![
        "design",
        "--mission",
        "stop",
        "--method",
        "gianduja",
        "--budget",
        "1500",
        "--seed",
        "3",
        "-o",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    gianduja(&args)
}

#[test]
fn one_and_two_threads_and_an_interrupted_design_give_the_same_controller() {
    let dir = temp_dir("design");
    let one = design(&dir, "one.gfsm", &["--threads", "1"]);
    let said = String::from_utf8_lossy(&one.stderr);
    assert!(one.status.success(), "{said}");
    // What a good score is, and what the best on the progress line is a mean of.
    assert!(said.contains("a run scores at most 48000 (higher is better"), "{said}");
    assert!(said.contains(" runs)  elapsed"), "{said}");
    // The budget an iterated F-race could not spend is said, with why (irace 3.5 stops there).
    let wrote = String::from_utf8_lossy(&one.stdout);
    assert!(
        wrote.contains(" of the 1500 simulations (the ") && wrote.contains(" left were too few for another race"),
        "{wrote}"
    );
    // A log by default, next to the output, as irace keeps one.
    assert!(std::fs::read_to_string(dir.join("one.gfsm.log")).unwrap().lines().count() >= 1);
    let two = design(&dir, "two.gfsm", &["--threads", "2", "--log", dir.join("two.log").to_str().unwrap()]);
    assert!(two.status.success());
    let a = std::fs::read(dir.join("one.gfsm")).unwrap();
    assert_eq!(a, std::fs::read(dir.join("two.gfsm")).unwrap());
    // The log has one line per iteration with its elites.
    let log = std::fs::read_to_string(dir.join("two.log")).unwrap();
    let first: serde_json::Value = serde_json::from_str(log.lines().next().unwrap()).unwrap();
    assert_eq!(first["iteration"], 1);
    assert!(first["elites"][0]["automode"].as_str().unwrap().starts_with("--nstates"));

    // Interrupted after 600 simulations: exit code 130, a checkpoint, no controller yet.
    let cut = design(&dir, "cut.gfsm", &["--stop-after", "600"]);
    assert_eq!(cut.status.code(), Some(130), "{}", String::from_utf8_lossy(&cut.stderr));
    let stderr = String::from_utf8_lossy(&cut.stderr);
    assert!(stderr.contains("continue with: gianduja design --resume"), "{stderr}");
    let checkpoint = dir.join("cut.gfsm.checkpoint");
    assert!(checkpoint.exists() && !dir.join("cut.gfsm").exists());
    // Starting over on top of it is refused; resuming finishes with the same controller, but not
    // written with -o over a finished design's (found by the review of the twelfth probe's fixes).
    let again = design(&dir, "cut.gfsm", &[]);
    assert!(!again.status.success() && String::from_utf8_lossy(&again.stderr).contains("already exists"));
    let onto = dir.join("one.gfsm");
    let again = gianduja(&["design", "--resume", checkpoint.to_str().unwrap(), "-o", onto.to_str().unwrap()]);
    let said = String::from_utf8_lossy(&again.stderr);
    assert!(!again.status.success() && said.contains("one.gfsm is already there"), "{said}");
    // A file put where the controller goes since, notes or a controller of the method: resuming
    // would have replaced it without a word when it ended (found by the twentieth probe, and by
    // the twenty-seventh for a controller imported there). Only --force replaces it.
    let notes = dir.join("cut.gfsm");
    let imported = gianduja(
        &["controller", "import", "--method", "gianduja", "--automode", "--nstates 1 --s0 0 --rwm0 5 --brd0 0"]
            .into_iter()
            .chain(["-o", notes.to_str().unwrap()])
            .collect::<Vec<_>>(),
    );
    assert!(imported.status.success(), "{}", String::from_utf8_lossy(&imported.stderr));
    let placed = std::fs::read(&notes).unwrap();
    for (what, bytes) in [("a controller", placed.clone()), ("notes", b"my notes\n".to_vec())] {
        std::fs::write(&notes, &bytes).unwrap();
        let again = gianduja(&["design", "--resume", checkpoint.to_str().unwrap()]);
        let said = String::from_utf8_lossy(&again.stderr);
        assert!(!again.status.success(), "{what}: {said}");
        assert!(said.contains("cut.gfsm is there, and the resumed design would replace it"), "{what}: {said}");
        assert!(said.contains("resume with --force"), "{what}: {said}");
        assert_eq!(std::fs::read(&notes).unwrap(), bytes, "{what}");
    }
    let resumed = gianduja(&["design", "--resume", checkpoint.to_str().unwrap(), "--threads", "2", "--force"]);
    assert!(resumed.status.success(), "{}", String::from_utf8_lossy(&resumed.stderr));
    assert!(String::from_utf8_lossy(&resumed.stdout).contains("read from the checkpoint"));
    assert_eq!(a, std::fs::read(dir.join("cut.gfsm")).unwrap());
    // A finished design leaves no checkpoint behind. The same command again would empty its log
    // at once and replace its controller (found by the twelfth probe): refused, naming both,
    // unless --force says to replace them.
    assert!(!checkpoint.exists() && !dir.join("one.gfsm.checkpoint").exists());
    let log = std::fs::read(dir.join("one.gfsm.log")).unwrap();
    let rerun = design(&dir, "one.gfsm", &["--threads", "2"]);
    let said = String::from_utf8_lossy(&rerun.stderr);
    assert_eq!(rerun.status.code(), Some(1), "{said}");
    assert!(
        said.contains("one.gfsm is already there (and ") && said.contains("one.gfsm.log the log of its design)"),
        "{said}"
    );
    assert!(said.contains("give another -o, or --force"), "{said}");
    assert_eq!(std::fs::read(dir.join("one.gfsm.log")).unwrap(), log, "the log untouched");
    assert_eq!(a, std::fs::read(dir.join("one.gfsm")).unwrap());
    let rerun = design(&dir, "one.gfsm", &["--threads", "2", "--force"]);
    assert!(rerun.status.success(), "{}", String::from_utf8_lossy(&rerun.stderr));
    assert_eq!(a, std::fs::read(dir.join("one.gfsm")).unwrap());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Starts a design of the paper's budget into `dir/name.gfsm` (`nohup` first, if `nohup`), and
/// waits until it runs: its log made (after its signal handlers are in place), then a moment.
fn long_design(dir: &std::path::Path, name: &str, nohup: bool) -> std::process::Child {
    let out = dir.join(format!("{name}.gfsm"));
    let gianduja = env!("CARGO_BIN_EXE_gianduja");
    let mut command = std::process::Command::new(if nohup { "nohup" } else { gianduja });
    if nohup {
        command.arg(gianduja);
    }
    let args = ["design", "--mission", "stop", "--method", "gianduja", "--budget", "200000", "--threads", "1"];
    let child = command
        .args(args)
        .args(["-o", out.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Not a fixed wait: on a machine busy with the rest of the suite, starting can take longer.
    let log = dir.join(format!("{name}.gfsm.log"));
    let start = std::time::Instant::now();
    while !log.exists() && start.elapsed() < std::time::Duration::from_secs(60) {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    child
}

/// Waits up to a minute for `child` to end after `what`.
fn ended(mut child: std::process::Child, what: &str) -> std::process::Output {
    let start = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > std::time::Duration::from_secs(60) {
            child.kill().unwrap();
            panic!("{what} did not end the design");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

#[test]
fn a_terminating_signal_saves_the_checkpoint_as_ctrl_c_does() {
    use nix::sys::signal::{Signal, kill};
    use nix::unistd::Pid;
    // Slurm ends a preempted or timed-out task with SIGTERM; a closed terminal sends SIGHUP.
    let dir = temp_dir("design-signals");
    let send = |child: &std::process::Child, signal| kill(Pid::from_raw(child.id() as i32), signal).unwrap();
    for signal in [Signal::SIGTERM, Signal::SIGHUP] {
        let child = long_design(&dir, signal.as_str(), false);
        send(&child, signal);
        let out = ended(child, signal.as_str());
        let said = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(130), "{signal}: {said}");
        assert!(said.contains("continue with: gianduja design --resume"), "{signal}: {said}");
        assert!(dir.join(format!("{signal}.gfsm.checkpoint")).exists(), "{signal}: no checkpoint");
    }
    // Under nohup, a hangup changes nothing; SIGTERM still stops it with its checkpoint.
    let mut child = long_design(&dir, "nohup", true);
    send(&child, Signal::SIGHUP);
    std::thread::sleep(std::time::Duration::from_millis(1500));
    if let Some(status) = child.try_wait().unwrap() {
        let out = child.wait_with_output().unwrap();
        panic!("a hangup ended a design under nohup ({status}): {}", String::from_utf8_lossy(&out.stderr));
    }
    send(&child, Signal::SIGTERM);
    assert_eq!(ended(child, "SIGTERM under nohup").status.code(), Some(130));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_interrupted_evolution_resumes_to_the_same_network() {
    let dir = temp_dir("design-evo");
    let run = |name: &str, extra: &[&str]| {
        let out = dir.join(name);
        let mut args = vec![
            "design",
            "--mission",
            "aggregation",
            "--method",
            "EvoCom",
            "--budget",
            "1200",
            "--seed",
            "5",
            "-o",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        gianduja(&args)
    };
    assert!(run("full.toml", &[]).status.success());
    assert_eq!(run("cut.toml", &["--stop-after", "500"]).status.code(), Some(130));
    let resumed = gianduja(&["design", "--resume", dir.join("cut.toml.checkpoint").to_str().unwrap()]);
    assert!(resumed.status.success(), "{}", String::from_utf8_lossy(&resumed.stderr));
    let full = std::fs::read_to_string(dir.join("full.toml")).unwrap();
    assert!(full.contains("method = \"evocom\"") && full.contains("[network]"));
    assert_eq!(full, std::fs::read_to_string(dir.join("cut.toml")).unwrap());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_requests_are_refused_before_any_work() {
    let dir = temp_dir("design-bad");
    let o = dir.join("x.gfsm");
    let o = o.to_str().unwrap();
    let fails = |args: &[&str], expected: &str| {
        let out = gianduja(args);
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && e.contains(expected), "{args:?}: {e}");
    };
    fails(&["design", "--mission", "foraging", "--method", "gianduja", "-o", o], "unknown mission `foraging`");
    fails(
        &["design", "--mission", "beacon-stop", "--method", "gianduja", "-o", o],
        "needs robots that hear message bytes 10, 160, which gianduja does not have",
    );
    fails(
        &["design", "--mission", "stop", "--method", "gianduja", "--budget", "1000", "-o", o],
        "needs at least 1350 simulations",
    );
    fails(&["design", "--mission", "stop", "--method", "evocom", "--budget", "900", "-o", o], "needs at least 1200");
    fails(
        &["design", "--mission", "stop", "--method", "evocom", "-o", dir.join("n.automode").to_str().unwrap()],
        "networks have no AutoMoDe form",
    );
    fails(&["design", "--mission", "stop", "--method", "vanilla", "-o", o], "unknown method `vanilla`");
    let corrupt = dir.join("c.checkpoint");
    std::fs::write(&corrupt, b"GDCKjunk").unwrap();
    fails(&["design", "--resume", corrupt.to_str().unwrap()], "not a usable design checkpoint");
    // Found by a hostile-input probe: each of these ran, and destroyed a file or failed only at
    // the end of the budget.
    fn stop<'a>(extra: &[&'a str]) -> Vec<&'a str> {
        [&["design", "--mission", "stop", "--method", "chocolate"][..], extra].concat()
    }
    fails(&stop(&["-o", o, "--checkpoint", o]), "the controller (-o) and the checkpoint are the same file");
    fails(&stop(&["-o", o, "--log", o]), "the controller (-o) and the log are the same file");
    let mission = dir.join("m.toml");
    std::fs::write(&mission, sim_hal::mission::BUILTIN[1].1).unwrap();
    let m = mission.to_str().unwrap();
    fails(
        &["design", "--mission", m, "--method", "chocolate", "-o", m],
        "the mission and the controller (-o) are the same file",
    );
    fails(&stop(&["-o", dir.to_str().unwrap()]), "is a directory");
    fails(&stop(&["-o", dir.join("no/such/x.gfsm").to_str().unwrap()]), "does not exist");
    assert_eq!(std::fs::read_to_string(&mission).unwrap(), sim_hal::mission::BUILTIN[1].1, "the mission is intact");
    assert!(!dir.join("x.gfsm").exists());
    let help = String::from_utf8(gianduja(&["design", "--help"]).stdout).unwrap();
    assert!(help.contains("Smallest budgets:") && help.contains("gianduja-e") && help.contains("1350"), "{help}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_design_does_not_resume_on_a_mission_file_edited_since_its_checkpoint() {
    // Found by a hostile-input probe: the resumed design mixed the runs of two missions.
    let dir = temp_dir("design-edited");
    let mission = dir.join("m.toml");
    let stop = sim_hal::mission::BUILTIN[1].1;
    std::fs::write(&mission, stop).unwrap();
    let out = dir.join("c.gfsm");
    // Begun with paths relative to its directory.
    let cut = std::process::Command::new(env!("CARGO_BIN_EXE_gianduja"))
        .current_dir(&dir)
        .args(["design", "--mission", "m.toml", "--method", "chocolate", "--budget", "1500"])
        .args(["-o", "c.gfsm", "--stop-after", "300"])
        .output()
        .unwrap();
    assert_eq!(cut.status.code(), Some(130), "{}", String::from_utf8_lossy(&cut.stderr));
    assert!(!dir.join("c.gfsm.lock").exists() && !dir.join("c.gfsm.checkpoint.lock").exists(), "no lock kept");
    std::fs::write(&mission, stop.replace("robots = 20", "robots = 3")).unwrap();
    let checkpoint = dir.join("c.gfsm.checkpoint");
    let resumed = gianduja(&["design", "--resume", checkpoint.to_str().unwrap()]);
    let e = String::from_utf8_lossy(&resumed.stderr);
    assert!(!resumed.status.success() && e.contains("has changed since checkpoint"), "{e}");
    // Restored, it resumes, from another directory too: the controller goes where the design
    // began, not into the directory it was resumed from.
    std::fs::write(&mission, stop).unwrap();
    std::fs::create_dir_all(dir.join("other")).unwrap();
    let copy = dir.join("other/copy.checkpoint");
    std::fs::copy(&checkpoint, &copy).unwrap();
    // The copy, resumed without -o while the original waits, would write beside the original
    // (found by the twenty-sixth probe): refused.
    let early = gianduja(&["design", "--resume", copy.to_str().unwrap()]);
    let e = String::from_utf8_lossy(&early.stderr);
    assert!(!early.status.success() && e.contains("copy or the move of a checkpoint") && e.contains("give -o"), "{e}");
    assert!(copy.exists() && checkpoint.exists() && !out.exists(), "nothing written, nothing removed");
    // Resumed from `other/`, the checkpoint named through `..`.
    let resume_from_other = |extra: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_gianduja"))
            .current_dir(dir.join("other"))
            .args(["design", "--resume", "../c.gfsm.checkpoint"])
            .args(extra)
            .output()
            .unwrap()
    };
    let resumed = resume_from_other(&[]);
    assert!(resumed.status.success(), "{}", String::from_utf8_lossy(&resumed.stderr));
    assert!(!String::from_utf8_lossy(&resumed.stderr).contains("taking over"), "no lock was left to take over");
    assert!(out.exists() && !dir.join("other/c.gfsm").exists() && !checkpoint.exists());
    // Found by the eighth probe: a copy of the checkpoint, resumed, wrote over the finished
    // design's controller and log. It is refused; with -o it writes there, the same design.
    let designed = std::fs::read(&out).unwrap();
    let again = gianduja(&["design", "--resume", copy.to_str().unwrap()]);
    let e = String::from_utf8_lossy(&again.stderr);
    assert!(!again.status.success() && e.contains("copy or the move of a checkpoint") && e.contains("give -o"), "{e}");
    let elsewhere = dir.join("other/again.gfsm");
    let again = gianduja(&["design", "--resume", copy.to_str().unwrap(), "-o", elsewhere.to_str().unwrap()]);
    assert!(again.status.success(), "{}", String::from_utf8_lossy(&again.stderr));
    assert_eq!(std::fs::read(&elsewhere).unwrap(), designed, "the same design, written elsewhere");
    assert_eq!(std::fs::read(&out).unwrap(), designed, "the first one untouched");
    assert!(dir.join("other/again.gfsm.log").is_file() && !copy.exists());
    // A new design over an earlier one's controller, interrupted, resumes where it began.
    let cut = gianduja(&[
        "design",
        "--mission",
        mission.to_str().unwrap(),
        "--method",
        "chocolate",
        "--budget",
        "1500",
        "--seed",
        "2",
        "-o",
        out.to_str().unwrap(),
        "--force",
        "--stop-after",
        "300",
    ]);
    assert_eq!(cut.status.code(), Some(130), "{}", String::from_utf8_lossy(&cut.stderr));
    // Its resume replaces that controller as it was told, when told again (a file put there
    // since would have been replaced without a word: the twenty-seventh probe); the hint says so.
    let said = String::from_utf8_lossy(&cut.stderr);
    assert!(said.contains("c.gfsm.checkpoint --force"), "{said}");
    let refused = resume_from_other(&[]);
    assert!(!refused.status.success() && String::from_utf8_lossy(&refused.stderr).contains("resume with --force"));
    assert_eq!(std::fs::read(&out).unwrap(), designed, "not replaced unasked");
    // Named through `..`: the same file, not a move.
    let resumed = resume_from_other(&["--force"]);
    assert!(resumed.status.success(), "{}", String::from_utf8_lossy(&resumed.stderr));
    assert_ne!(std::fs::read(&out).unwrap(), designed, "the new design's controller");
    std::fs::remove_dir_all(&dir).unwrap();
}

//! `gianduja evaluate --engine argos` against a fake `automode_main`: the arguments it is given,
//! the scores and cases read back, the warnings, and what a missing installation says.

mod common;

use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};

use common::{gianduja, temp_dir};

/// A stand-in for AutoMoDe-Gianduja's `automode_main`: it appends its arguments to `args.log`
/// and prints what the beacon-decision loop functions print, with a score made from the seed.
fn fake_automode(dir: &Path, name: &str) -> PathBuf {
    let path = dir.join(name);
    let log = dir.join(format!("{name}.log"));
    let script = format!(
        "#!/bin/sh\nprintf '%s\\n' \"$*\" >> {}\nwhile [ \"$1\" != --seed ]; do shift; done\necho '[INFO] loaded'\necho 'becmes: 160'\necho 'Score' $(( $2 % 1000 ))\n",
        log.display()
    );
    std::fs::write(&path, script).unwrap();
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    path
}

fn installation(dir: &Path, with_e: bool) -> PathBuf {
    let missions = dir.join("missions");
    std::fs::create_dir_all(&missions).unwrap();
    for m in ["aggregation", "stop", "decision", "beacon_aggregation", "beacon_stop", "beacon_decision"] {
        std::fs::write(missions.join(format!("{m}.argos")), "<argos-configuration/>").unwrap();
    }
    let main = fake_automode(dir, "automode_main");
    let mut config = format!("automode_main = \"{}\"\nmissions = \"missions\"\n", main.display());
    if with_e {
        config.push_str(&format!("automode_main_e = \"{}\"\n", fake_automode(dir, "automode_main_e").display()));
    }
    let file = dir.join("argos.toml");
    std::fs::write(&file, config).unwrap();
    file
}

fn import(dir: &Path, method: &str, s: &str) -> String {
    let file = dir.join(format!("{method}.gfsm"));
    let out = gianduja(&["controller", "import", "--method", method, "--automode", s, "-o", file.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    file.to_str().unwrap().to_string()
}

const GIANDUJA2E: &str = "--nstates 2 --s0 2 --brd0 0 --n0 1 --n0x0 0 --c0x0 5 --p0x0 1 --m0x0 10 --t0x0 0 --s1 3 --brd1 10 --n1 1 --n1x0 0 --c1x0 5 --p1x0 1 --m1x0 160 --t1x0 0";

#[test]
fn runs_go_to_automode_main_with_the_controllers_string_and_come_back_as_our_own() {
    let dir = temp_dir("argos-fake");
    let config = installation(&dir, true);
    let c = import(&dir, "gianduja2-e", GIANDUJA2E);
    let out = gianduja(&[
        "evaluate",
        &c,
        "--mission",
        "beacon-decision",
        "--engine",
        "argos",
        "--argos-config",
        config.to_str().unwrap(),
        "--runs",
        "3",
        "--seed",
        "4",
        "--threads",
        "2",
        "--format",
        "json",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["engine"], "argos3");
    assert_eq!(v["compare_with"], "beacon-decision@argos");
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 3);
    for r in runs {
        let seed = r["argos_seed"].as_u64().unwrap();
        assert_eq!(r["score"].as_f64().unwrap(), (seed % 1000) as f64);
        assert_eq!(r["case"], "black-first", "the beacon's first message 160 names BEACON DECISION's case");
    }
    // The E method went to the experiment-period build, with the mission file, seed, method flag
    // and the string as separate tokens.
    let log = std::fs::read_to_string(dir.join("automode_main_e.log")).unwrap();
    assert!(!dir.join("automode_main.log").exists());
    let first = log.lines().next().unwrap();
    let mission = dir.join("missions/beacon_decision.argos");
    assert!(first.starts_with(&format!("-n -c {} --seed ", mission.display())), "{first}");
    assert!(first.contains(" -m 2E --fsm-config --nstates 2 --s0 2 --brd0 0 --n0 1"), "{first}");
    assert_eq!(log.lines().count(), 3);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn chocolate_gets_the_broadcasts_giandujaneo_needs_and_e_methods_warn_without_their_build() {
    let dir = temp_dir("argos-flags");
    let config = installation(&dir, false);
    let config = config.to_str().unwrap();
    let c = import(&dir, "chocolate", "--nstates 1 --s0 1");
    let out =
        gianduja(&["evaluate", &c, "--mission", "stop", "--engine", "argos", "--argos-config", config, "--runs", "1"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("engine: argos3") && text.contains("compare with stop@argos"), "{text}");
    let log = std::fs::read_to_string(dir.join("automode_main.log")).unwrap();
    assert!(log.contains("-m 1 --fsm-config --nstates 1 --s0 1 --brd0 0"), "{log}");
    let e = import(&dir, "gianduja2-e", GIANDUJA2E);
    let out =
        gianduja(&["evaluate", &e, "--mission", "stop", "--engine", "argos", "--argos-config", config, "--runs", "1"]);
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no automode_main_e") && err.contains("released E rule"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_missing_installation_says_what_is_missing() {
    let dir = temp_dir("argos-missing");
    let c = import(&dir, "gianduja2-e", GIANDUJA2E);
    let nowhere = dir.join("nowhere.toml");
    let out = gianduja(&[
        "evaluate",
        &c,
        "--mission",
        "stop",
        "--engine",
        "argos",
        "--argos-config",
        nowhere.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no ARGoS3 configuration at") && err.contains("automode_main ="), "{err}");
    // A configuration naming a binary that is not there.
    std::fs::write(&nowhere, "automode_main = \"/no/such/automode_main\"\nmissions = \".\"\n").unwrap();
    let out = gianduja(&[
        "evaluate",
        &c,
        "--mission",
        "stop",
        "--engine",
        "argos",
        "--argos-config",
        nowhere.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("automode_main = /no/such/automode_main does not exist"), "{err}");
    // A directory or a device is not a configuration that is missing, but the wrong file.
    for special in [dir.to_str().unwrap(), "/dev/zero"] {
        let out = gianduja(&["evaluate", &c, "--mission", "stop", "--engine", "argos", "--argos-config", special]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(&format!("{special} is not a regular file")), "{err}");
    }
    // Networks cannot run there, and neither can mission files or other models.
    let config = installation(&dir, true);
    let out = gianduja(&[
        "evaluate",
        &c,
        "--mission",
        "stop",
        "--model",
        "pseudo-reality",
        "--engine",
        "argos",
        "--argos-config",
        config.to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("the mission files' own model"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_relative_configuration_works_from_its_directory_and_a_timeout_stops_the_whole_run() {
    let dir = temp_dir("argos-relative");
    installation(&dir, false);
    // Paths relative to the configuration, the configuration relative to the working directory.
    std::fs::write(dir.join("relative.toml"), "automode_main = \"automode_main\"\nmissions = \"missions\"\n").unwrap();
    let c = import(&dir, "chocolate", "--nstates 1 --s0 1");
    let run = |config: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_gianduja"))
            .args(["evaluate", &c, "--mission", "stop", "--engine", "argos", "--argos-config", config, "--runs", "1"])
            .current_dir(&dir)
            .output()
            .unwrap()
    };
    let out = run("./relative.toml");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // A wrapper that starts the simulator as a child of its own: on a timeout both are stopped.
    let wrapper = dir.join("wrapper.sh");
    std::fs::write(&wrapper, format!("#!/bin/sh\nsleep 30 &\necho $! > {}\nwait\n", dir.join("child.pid").display()))
        .unwrap();
    std::fs::set_permissions(&wrapper, std::fs::Permissions::from_mode(0o755)).unwrap();
    std::fs::write(dir.join("slow.toml"), "automode_main = \"wrapper.sh\"\nmissions = \"missions\"\ntimeout_s = 1\n")
        .unwrap();
    let out = run("slow.toml");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("took longer than 1 s"), "{err}");
    let child = std::fs::read_to_string(dir.join("child.pid")).unwrap();
    std::thread::sleep(std::time::Duration::from_millis(200));
    let alive = Path::new(&format!("/proc/{}", child.trim())).exists()
        && !std::fs::read_to_string(format!("/proc/{}/stat", child.trim())).unwrap_or_default().contains(") Z ");
    assert!(!alive, "the wrapper's child {} outlived the timeout", child.trim());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_parity_report_is_checked_before_its_runs_and_quotes_names_as_text() {
    let dir = temp_dir("parity-report");
    let config = installation(&dir, false);
    let log = dir.join("automode_main.log");
    // A list whose name a Markdown table or code span would act on.
    let list = dir.join("a|b <img src=x onerror=alert(1)> `tick`.txt");
    let text = "[stop gianduja]\n--nstates 1 --s0 1 --brd0 0\n";
    std::fs::write(&list, text).unwrap();
    let parity = |markdown: &Path| {
        let args = ["parity", list.to_str().unwrap(), "--runs", "2", "--threads", "1", "--argos-config"];
        let mut args: Vec<&str> = args.to_vec();
        args.extend([config.to_str().unwrap(), "--markdown", markdown.to_str().unwrap()]);
        gianduja(&args)
    };
    // Refused before any run: the list itself, the configuration or the program it names, a
    // directory, a directory that does not exist.
    std::fs::create_dir_all(dir.join("a-dir")).unwrap();
    // A plan, notes, or a plan behind a link named .md (found by the eighteenth probe): not a
    // parity report, so not replaced.
    let plan = dir.join("plan.toml");
    std::fs::write(&plan, "name = \"p\"\n").unwrap();
    std::fs::write(dir.join("notes.md"), "# my notes\n").unwrap();
    std::os::unix::fs::symlink(&plan, dir.join("link.md")).unwrap();
    for (markdown, needle) in [
        (plan.clone(), "this output is a Markdown report"),
        (dir.join("notes.md"), "is not a parity report"),
        (dir.join("link.md"), "is not a parity report"),
        (list.clone(), "same file"),
        (config.clone(), "same file"),
        (dir.join("automode_main"), "same file"),
        (dir.join("a-dir"), "is a directory"),
        (dir.join("no/such/x.md"), "does not exist"),
    ] {
        let out = parity(&markdown);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && stderr.contains(needle), "{}: {stderr}", markdown.display());
        assert!(!log.exists(), "{}: ARGoS3 ran before the refusal", markdown.display());
    }
    assert_eq!(std::fs::read_to_string(&list).unwrap(), text, "the list was written over");
    assert_eq!(std::fs::read_to_string(&plan).unwrap(), "name = \"p\"\n", "the plan was written over");
    assert!(!dir.join("no").exists(), "a missing directory was created");
    let report = dir.join("parity.md");
    let out = parity(&report);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let md = std::fs::read_to_string(&report).unwrap();
    let row = md.lines().find(|l| l.contains("stop gianduja #1")).expect("the controller's row");
    assert!(row.starts_with(r"| a\|b \<img src=x onerror=alert(1)\> \`tick\`.txt stop"), "{row}");
    // The command sits in an indented code block, where Markdown acts on nothing, on one line.
    let command = md.lines().find(|l| l.starts_with("    ") && l.contains(" parity ")).expect("the command");
    assert!(command.contains("'") && command.contains("--markdown"), "{command}");
    let raw = |l: &str| !l.starts_with("    ") && l.replace(r"\<", "").contains('<');
    assert!(!md.lines().any(raw), "raw markup:\n{md}");
    // An earlier report is replaced.
    assert!(parity(&report).status.success());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_interrupted_parity_resumes_from_the_argos_runs_it_kept() {
    // Found by the eighteenth probe: an interrupted `parity` (an hour of ARGoS3 for the full
    // comparison) lost every run. The runs of each controller are kept as they end.
    let dir = temp_dir("parity-resume");
    let config = installation(&dir, false);
    // The second controller's ARGoS3 run fails while `fail` is there: the call ends after the
    // first controller's runs, as an interrupted one would.
    let main = dir.join("automode_main");
    let script = std::fs::read_to_string(&main).unwrap();
    let failing = format!("case \"$*\" in *rwm0*) [ -e {} ] && exit 3;; esac\n", dir.join("fail").display());
    std::fs::write(&main, script.replacen('\n', &format!("\n{failing}"), 1)).unwrap();
    std::fs::write(dir.join("fail"), "").unwrap();
    let list = dir.join("l.txt");
    std::fs::write(&list, "[stop gianduja]\n--nstates 1 --s0 1 --brd0 0\n--nstates 1 --s0 0 --rwm0 5 --brd0 0\n")
        .unwrap();
    let report = dir.join("parity.md");
    let journal = dir.join("parity.md.argos-runs.jsonl");
    let parity = || {
        gianduja(&[
            "parity",
            list.to_str().unwrap(),
            "--runs",
            "2",
            "--threads",
            "1",
            "--argos-config",
            config.to_str().unwrap(),
            "--markdown",
            report.to_str().unwrap(),
        ])
    };
    assert!(!parity().status.success());
    assert_eq!(std::fs::read_to_string(&journal).unwrap().lines().count(), 1, "the first controller's runs");
    std::fs::remove_file(dir.join("fail")).unwrap();
    let out = parity();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("holds the ARGoS3 runs of 1 of this call's 2 controllers"));
    let log = std::fs::read_to_string(dir.join("automode_main.log")).unwrap();
    assert_eq!(log.lines().filter(|l| l.contains("--s0 1")).count(), 2, "the first controller ran again:\n{log}");
    assert!(std::fs::read_to_string(&report).unwrap().contains("stop gianduja #2"));
    assert!(!journal.exists(), "the journal outlived its report");
    // The runs of an ARGoS3 program rebuilt since are run again, not taken.
    std::fs::write(dir.join("fail"), "").unwrap();
    assert!(!parity().status.success());
    std::fs::write(&main, std::fs::read_to_string(&main).unwrap() + "# rebuilt\n").unwrap();
    std::fs::remove_file(dir.join("fail")).unwrap();
    assert!(parity().status.success());
    let log = std::fs::read_to_string(dir.join("automode_main.log")).unwrap();
    assert_eq!(log.lines().filter(|l| l.contains("--s0 1")).count(), 6, "kept runs of another program:\n{log}");
    // Kept runs are taken only as ARGoS3's own output would be: of the mission's cases.
    std::fs::write(dir.join("fail"), "").unwrap();
    assert!(!parity().status.success());
    std::fs::remove_file(dir.join("fail")).unwrap();
    let kept = std::fs::read_to_string(&journal).unwrap();
    assert!(kept.contains("null]"), "{kept}");
    std::fs::write(&journal, kept.replacen("null]", "\"<b>\"]", 1)).unwrap();
    let out = parity();
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("are not this call's"));
    // A journal that is not one is refused, not replaced.
    std::fs::write(&journal, "my notes\n").unwrap();
    let out = parity();
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("not a parity journal line"));
    assert_eq!(std::fs::read_to_string(&journal).unwrap(), "my notes\n");
    std::fs::remove_dir_all(&dir).unwrap();
}

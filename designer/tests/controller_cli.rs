//! `gianduja controller ...` end to end, and the robot binary accepting what it writes: every
//! public AutoMoDe string of the fixture file goes through import → export → re-import, and
//! `epuck-runtime verify` accepts the imported file.

mod common;

use std::path::PathBuf;
use std::process::Command;

use common::{epuck_runtime, gianduja, temp_dir};
use fsm_format::{Method, automode};

fn fixture_strings() -> Vec<(Method, String)> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/fixtures/automode-strings.txt");
    let mut method = None;
    let mut out = Vec::new();
    for line in std::fs::read_to_string(path).unwrap().lines().map(str::trim) {
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        if let Some(group) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            method = Some(group.parse().unwrap());
        } else {
            out.push((method.unwrap(), line.to_string()));
        }
    }
    out
}

#[test]
fn every_fixture_imports_exports_and_verifies_on_the_robot_binary() {
    let dir = temp_dir("fixtures");
    let runtime = epuck_runtime();
    for (k, (method, string)) in fixture_strings().into_iter().enumerate() {
        let file = dir.join(format!("fixture-{k}.gfsm"));
        let file = file.to_str().unwrap();
        let out = gianduja(&["controller", "import", "--method", method.name(), "--automode", &string, "-o", file]);
        assert!(out.status.success(), "import {k}: {}", String::from_utf8_lossy(&out.stderr));
        let out = gianduja(&["controller", "export", file, "--format", "automode"]);
        assert!(out.status.success(), "export {k}: {}", String::from_utf8_lossy(&out.stderr));
        let exported = String::from_utf8(out.stdout).unwrap();
        let original = automode::parse(method, &string, Default::default()).unwrap().controller;
        let again = automode::parse(method, exported.trim(), automode::Options { strict: true }).unwrap().controller;
        assert_eq!(again, original, "fixture {k}");
        let out = Command::new(&runtime).args(["verify", file]).output().unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success() && stdout.starts_with("ok: "),
            "verify {k}: {stdout} {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(stdout.contains(method.name()), "{stdout}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn convert_goes_through_every_form_and_show_draws_the_machine() {
    let dir = temp_dir("convert");
    let s = "--nstates 2 --s0 0 --rwm0 12 --brd0 0 --n0 1 --n0x0 0 --c0x0 2 --p0x0 0.9 --s1 1 --brd1 85 --n1 1 --n1x0 0 --c1x0 5 --p1x0 0.01";
    let gfsm = dir.join("c.gfsm");
    let toml = dir.join("c.toml");
    let auto = dir.join("c.automode");
    let back = dir.join("back.gfsm");
    let p = |p: &PathBuf| p.to_str().unwrap().to_string();
    assert!(
        gianduja(&["controller", "import", "--method", "Gianduja", "--automode", s, "-o", &p(&gfsm)]).status.success()
    );
    assert!(gianduja(&["controller", "convert", &p(&gfsm), &p(&toml)]).status.success());
    assert!(gianduja(&["controller", "convert", &p(&toml), &p(&auto)]).status.success());
    let written = std::fs::read_to_string(&auto).unwrap();
    assert_eq!(written, format!("# method: gianduja\n{s}\n"), "a method line, the string, a final newline");
    assert!(gianduja(&["controller", "convert", &p(&auto), &p(&back)]).status.success());
    assert_eq!(std::fs::read(&gfsm).unwrap(), std::fs::read(&back).unwrap());
    let out = gianduja(&["controller", "show", &p(&toml), "--dot"]);
    let dot = String::from_utf8(out.stdout).unwrap();
    assert!(dot.starts_with("digraph") && dot.contains("s0 -> s1") && dot.contains("white-floor p = 0.9"), "{dot}");
    let out = gianduja(&["controller", "show", &p(&gfsm)]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("state 1: stop: stand still; broadcasts message 1 (byte 85)"), "{text}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_string_in_a_file_or_on_standard_input_imports_as_the_string_does() {
    let dir = temp_dir("import-file");
    let s = "--nstates 2 --s0 0 --rwm0 12 --brd0 0 --n0 1 --n0x0 0 --c0x0 2 --p0x0 0.9 --s1 1 --brd1 85 --n1 1 --n1x0 0 --c1x0 5 --p1x0 0.01";
    let p = |name: &str| dir.join(name).to_str().unwrap().to_string();
    std::fs::write(dir.join("best.txt"), format!("# irace's best, 2019\n\n  {s}  \n")).unwrap();
    assert!(
        gianduja(&["controller", "import", "--method", "gianduja", "--automode", s, "-o", &p("a.gfsm")])
            .status
            .success()
    );
    assert!(
        gianduja(&["controller", "import", &p("best.txt"), "--method", "gianduja", "-o", &p("b.gfsm")])
            .status
            .success()
    );
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_gianduja"))
        .args(["controller", "import", "-", "--method", "gianduja", "-o", &p("c.gfsm")])
        .stdin(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::io::Write::write_all(&mut child.stdin.take().unwrap(), s.as_bytes()).unwrap();
    assert!(child.wait().unwrap().success());
    let a = std::fs::read(dir.join("a.gfsm")).unwrap();
    assert_eq!(a, std::fs::read(dir.join("b.gfsm")).unwrap());
    assert_eq!(a, std::fs::read(dir.join("c.gfsm")).unwrap());
    // Two strings in one file: which one? Refused, and nothing written.
    std::fs::write(dir.join("two.txt"), format!("{s}\n{s}\n")).unwrap();
    let out = gianduja(&["controller", "import", &p("two.txt"), "--method", "gianduja", "-o", &p("d.gfsm")]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("expected one AutoMoDe string"));
    assert!(!dir.join("d.gfsm").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_input_fails_with_a_clear_message_and_no_file() {
    let dir = temp_dir("bad");
    let out_file = dir.join("x.gfsm");
    let out = gianduja(&[
        "controller",
        "import",
        "--method",
        "chocolate",
        "--automode",
        "--nstates 1 --s0 0 --rwm0 abc",
        "-o",
        out_file.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("token 6 `abc` (column 27): expected a number"), "{stderr}");
    assert!(!out_file.exists());
    let out =
        gianduja(&["controller", "import", "--method", "vanilla", "--automode", "--nstates 1 --s0 1", "-o", "x.gfsm"]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("unknown method `vanilla`"));
    let corrupt = dir.join("corrupt.gfsm");
    std::fs::write(&corrupt, b"GFSM\x01\x00\x00\x01\x05\x00\x00\x00hello\x00\x00\x00\x00").unwrap();
    let out = gianduja(&["controller", "show", corrupt.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success()
            && stderr.contains("corrupt.gfsm is not a valid controller")
            && stderr.contains("checksum"),
        "{stderr}"
    );
    let out = Command::new(epuck_runtime()).args(["verify", corrupt.to_str().unwrap()]).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("checksum"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_reader_that_stops_early_ends_gianduja_quietly() {
    // `gianduja controller show ... | head -1`: once the reader has gone, stdout is a broken
    // pipe; the process must end with the SIGPIPE status, without a panic message.
    let dir = temp_dir("pipe");
    let file = common::import(&dir, "c", "gianduja", "--nstates 1 --s0 0 --rwm0 5 --brd0 85");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_gianduja"))
        .args(["controller", "show", &file])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(matches!(out.status.code(), Some(0) | Some(141)), "{:?}", out.status);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_network_s_floor_inputs_are_marked_by_convert() {
    // A network a build from a1e2b42 to 075f1e1 designed with the filtered floor, written as a
    // version-1 file (each sensor's level): `convert --floor filtered` marks it, as version 2.
    let dir = temp_dir("controller-floor");
    let golden = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/fixtures/golden/evocom2-v1.gfsm");
    let show = |file: &str| String::from_utf8_lossy(&gianduja(&["controller", "show", file]).stdout).into_owned();
    assert!(show(golden).contains("ground inputs: each sensor's level"), "{}", show(golden));
    let marked = dir.join("marked.gfsm").display().to_string();
    let out = gianduja(&["controller", "convert", golden, &marked, "--floor", "filtered"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let bytes = std::fs::read(&marked).unwrap();
    assert_eq!(bytes[4..6], [2, 0], "version 2");
    assert!(!show(&marked).contains("each sensor"), "{}", show(&marked));
    // The same weights, the other floor.
    let (a, b) = (
        fsm_format::binary::decode(&std::fs::read(golden).unwrap()).unwrap(),
        fsm_format::binary::decode(&bytes).unwrap(),
    );
    assert_eq!(a.network().unwrap().weights, b.network().unwrap().weights);
    // And back; a PFSM has no floor to mark.
    let back = dir.join("back.gfsm").display().to_string();
    assert!(gianduja(&["controller", "convert", &marked, &back, "--floor", "each-sensor"]).status.success());
    assert_eq!(std::fs::read(&back).unwrap(), std::fs::read(golden).unwrap());
    let pfsm = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/fixtures/golden/gianduja-v1.gfsm");
    let out =
        gianduja(&["controller", "convert", pfsm, &dir.join("p.gfsm").display().to_string(), "--floor", "filtered"]);
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("--floor marks a network's ground inputs, and this is a PFSM")
    );
}

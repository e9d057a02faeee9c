//! Every public AutoMoDe controller string of the repository's fixture file imports under its
//! group's method and survives every form.

use fsm_format::{Method, automode, binary, text};

/// (method, line number, string) for every controller line of the fixture file.
fn fixture_strings() -> Vec<(Method, usize, String)> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/fixtures/automode-strings.txt");
    let content = std::fs::read_to_string(path).expect("fixture file is in the repository");
    let mut method = None;
    let mut out = Vec::new();
    for (n, line) in content.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        if let Some(group) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            method = Some(group.parse::<Method>().expect("fixture groups are method names"));
            continue;
        }
        out.push((method.expect("a group before the first string"), n + 1, line.to_string()));
    }
    out
}

#[test]
fn fixture_file_has_every_group() {
    let strings = fixture_strings();
    for m in [Method::Chocolate, Method::Gianduja, Method::Gianduja2E] {
        assert!(strings.iter().any(|(method, _, _)| *method == m), "no {m} strings");
    }
    assert!(strings.len() >= 20, "{} strings", strings.len());
}

#[test]
fn every_fixture_imports_without_warnings_and_round_trips() {
    for (method, line, string) in fixture_strings() {
        let parsed = automode::parse(method, &string, automode::Options { strict: true })
            .unwrap_or_else(|e| panic!("line {line} ({method}): {e}"));
        let controller = parsed.controller;
        let exported = automode::write(&controller).unwrap();
        let again = automode::parse(method, &exported, automode::Options { strict: true })
            .unwrap_or_else(|e| panic!("line {line}: re-import of `{exported}`: {e}"));
        assert_eq!(again.controller, controller, "line {line}");
        assert_eq!(binary::decode(&binary::encode(&controller)).unwrap(), controller, "line {line}");
        assert_eq!(text::parse(&text::write(&controller)).unwrap(), controller, "line {line}");
    }
}

#[test]
fn exports_of_the_fixtures_match_their_sources_token_for_token_up_to_message_bytes() {
    // Our writer keeps the reference key set; the only changes are the 2017 byte 1 written as
    // 85, and key order within a block.
    for (method, line, string) in fixture_strings() {
        let controller = automode::parse(method, &string, automode::Options::default()).unwrap().controller;
        let exported = automode::write(&controller).unwrap();
        let mut ours: Vec<&str> = exported.split_whitespace().collect();
        let mut theirs: Vec<String> = string.split_whitespace().map(str::to_string).collect();
        // 2017 strings broadcast byte 1; the writer emits 85 for message 1.
        for w in 1..theirs.len() {
            if theirs[w - 1].starts_with("--brd") && theirs[w] == "1" {
                theirs[w] = "85".to_string();
            }
        }
        ours.sort_unstable();
        let mut theirs: Vec<&str> = theirs.iter().map(String::as_str).collect();
        theirs.sort_unstable();
        assert_eq!(ours, theirs, "line {line}");
    }
}

#[test]
fn a_machine_tells_its_size_in_words() {
    let size = |s: &str| {
        let parsed = automode::parse(Method::Chocolate, s, automode::Options { strict: true }).unwrap();
        parsed.controller.pfsm().unwrap().size_text()
    };
    assert_eq!(size("--nstates 1 --s0 0 --rwm0 5"), "1 state, 0 transitions");
    assert_eq!(
        size(
            "--nstates 2 --s0 0 --rwm0 5 --n0 1 --n0x0 0 --c0x0 0 --p0x0 0.5 --s1 1 --n1 1 --n1x0 0 --c1x0 1 --p1x0 0.5"
        ),
        "2 states, 2 transitions"
    );
}

#[test]
fn numbers_far_from_one_are_written_in_scientific_notation_and_read_back() {
    // `p = 5e-324` was printed as 0.000…0005, 330 characters (found by the twentieth probe).
    let s = "--nstates 2 --s0 0 --rwm0 5 --brd0 0 --n0 1 --n0x0 0 --c0x0 5 --p0x0 5e-324 --s1 1 --brd1 0 \
             --n1 1 --n1x0 0 --c1x0 3 --p1x0 2 --w1x0 0.00001";
    let c = automode::parse(Method::Gianduja, s, automode::Options { strict: true }).unwrap().controller;
    let written = automode::write(&c).unwrap();
    assert!(written.contains("--p0x0 5e-324") && written.contains("--w1x0 1e-5"), "{written}");
    let back = automode::parse(Method::Gianduja, &written, automode::Options { strict: true }).unwrap().controller;
    assert_eq!(back, c);
    let shown = fsm_format::describe::describe(&c);
    assert!(shown.contains("with probability 5e-324") && shown.contains("e^(1e-5·"), "{shown}");
    assert!(shown.lines().all(|l| l.len() < 200), "{shown}");
}

//! Bad input gets a clear error that names what and where.

use fsm_format::automode::{self, Options};
use fsm_format::{Behaviour, Condition, Gate, Method, binary, text};

fn parse(method: Method, s: &str) -> Result<automode::Parsed, automode::ParseError> {
    automode::parse(method, s, Options::default())
}

fn err(method: Method, s: &str) -> String {
    parse(method, s).expect_err(s).to_string()
}

#[test]
fn target_indices_skip_the_source_state() {
    // State 1's index 0 is state 0, index 1 is state 2; state 0's index 0 is state 1.
    let s = "--nstates 3 --s0 1 --brd0 0 --n0 1 --n0x0 0 --c0x0 5 --p0x0 0.5 \
             --s1 1 --brd1 0 --n1 2 --n1x0 0 --c1x0 5 --p1x0 0.5 --n1x1 1 --c1x1 5 --p1x1 0.5 \
             --s2 1 --brd2 0 --n2 1 --n2x0 1 --c2x0 5 --p2x0 0.5";
    let c = parse(Method::Gianduja, s).unwrap().controller;
    let targets: Vec<Vec<u8>> =
        c.pfsm().unwrap().states.iter().map(|s| s.transitions.iter().map(|t| t.target).collect()).collect();
    assert_eq!(targets, [vec![1], vec![0, 2], vec![1]]);
    assert_eq!(automode::write(&c).unwrap(), s.split_whitespace().collect::<Vec<_>>().join(" "));
}

#[test]
fn a_negative_zero_is_read_as_zero() {
    // Found by a hostile-input probe: `-0` was written back as `-0` ("with probability -0").
    let s = "--nstates 2 --s0 1 --n0 1 --n0x0 0 --c0x0 5 --p0x0 -0 --s1 1";
    let c = parse(Method::Chocolate, s).unwrap().controller;
    let written = automode::write(&c).unwrap();
    assert!(written.contains("--p0x0 0 ") && !written.contains("-0"), "{written}");
}

#[test]
fn an_index_past_the_other_states_is_refused_like_the_reference() {
    // The 2017 absolute form `--n0x0 1` in a 2-state machine: the reference's vector::at throws.
    let e = err(Method::Chocolate, "--nstates 2 --s0 1 --n0 1 --n0x0 1 --c0x0 5 --p0x0 0.3 --s1 1");
    assert!(e.contains("token 8 `1` (column 34)") && e.contains("target index 1 is out of range"), "{e}");
}

#[test]
fn malformed_numbers_name_the_token_and_column() {
    let e = err(Method::Chocolate, "--nstates 1 --s0 0 --rwm0 7x");
    assert!(e.contains("token 6 `7x` (column 27)") && e.contains("expected a number"), "{e}");
    let e = err(Method::Chocolate, "--nstates two --s0 1");
    assert!(e.contains("token 2 `two`") && e.contains("number of states"), "{e}");
    let e = err(Method::Chocolate, "--nstates 1 --s0 0 --rwm0 nan");
    assert!(e.contains("expected a number, found `nan`"), "{e}");
    let e = err(Method::Chocolate, "--nstates 1 --s0 0 --rwm0 1e400");
    assert!(e.contains("`1e400` is beyond the largest number (about 1.8e308)"), "{e}");
}

#[test]
fn missing_pieces_are_named() {
    assert!(err(Method::Chocolate, "--s0 1").contains("missing `--nstates N`"));
    assert!(err(Method::Chocolate, "--nstates 2 --s0 1").contains("state 1: missing `--s1`"));
    let e = err(Method::Chocolate, "--nstates 1 --s0 0");
    assert!(e.contains("behaviour 0 (exploration) needs `--rwm0`"), "{e}");
    let e = err(Method::Chocolate, "--nstates 2 --s0 1 --n0 2 --n0x0 0 --c0x0 5 --p0x0 1 --s1 1");
    assert!(e.contains("missing `--n0x1`"), "{e}");
    let e = err(Method::Chocolate, "--nstates 1 --s0 0 --rwm0");
    assert!(e.contains("`--rwm0` has no value"), "{e}");
}

#[test]
fn brd_is_mandatory_in_gianduja_and_absent_in_chocolate() {
    let e = err(Method::Gianduja, "--nstates 1 --s0 1");
    assert!(e.contains("needs `--brd0`"), "{e}");
    // Behaviours 6 and 7 take no brd.
    assert!(parse(Method::Gianduja, "--nstates 1 --s0 6 --att0 2").is_ok());
    let p = parse(Method::Chocolate, "--nstates 1 --s0 1 --brd0 0").unwrap();
    assert_eq!(p.warnings.len(), 1);
    assert!(p.warnings[0].to_string().contains("`--brd0 0` ignored: chocolate does not use it"), "{}", p.warnings[0]);
    let strict = automode::parse(Method::Chocolate, "--nstates 1 --s0 1 --brd0 0", Options { strict: true });
    // Found by the twentieth probe: the refusal said "ignored ... (strict mode)".
    let e = strict.unwrap_err().to_string();
    assert!(e.contains("`--brd0 0`: chocolate does not use it here; refused in strict mode"), "{e}");
    assert!(!e.contains("ignored"), "{e}");
    let strict = |s: &str| automode::parse(Method::Chocolate, s, Options { strict: true }).unwrap_err().to_string();
    let e = strict("--nstates 1 --s0 0 --rwm0 2.5");
    assert!(e.contains("`--rwm0` 2.5 is not an integer; refused in strict mode"), "{e}");
    let e = strict("--nstates 1 --s0 1 extra");
    assert!(e.contains("`extra` is not part of the grammar; refused in strict mode"), "{e}");
}

#[test]
fn message_bytes_become_ids_and_foreign_bytes_are_refused() {
    let c = parse(Method::Gianduja, "--nstates 1 --s0 1 --brd0 85").unwrap().controller;
    assert_eq!(c.pfsm().unwrap().states[0].behaviour, Behaviour::Stop { broadcast: 1 });
    // The 2017 value 1 is message 1 as well, and is written back as 85.
    let parsed = parse(Method::Gianduja, "--nstates 1 --s0 1 --brd0 1").unwrap();
    let w: Vec<String> = parsed.warnings.iter().map(|w| w.to_string()).collect();
    assert!(
        w.len() == 1 && w[0].contains("`--brd0 1` read as message 1, which gianduja sends as byte 85"),
        "the user is told of the new byte: {w:?}"
    );
    let legacy = parsed.controller;
    assert_eq!(legacy, c);
    // Even in strict mode: the 2017 byte is legal, not a stray key.
    assert!(automode::parse(Method::Gianduja, "--nstates 1 --s0 1 --brd0 1", Options { strict: true }).is_ok());
    assert_eq!(automode::write(&legacy).unwrap(), "--nstates 1 --s0 1 --brd0 85");
    let e = err(Method::Gianduja2, "--nstates 1 --s0 1 --brd0 85");
    assert!(e.contains("85 is not a message byte of gianduja2 (allowed: 0, 10, 160, 170)"), "{e}");
    let c = parse(Method::Gianduja3, "--nstates 1 --s0 7 --rep0 2.5 --mes0 120").unwrap().controller;
    assert_eq!(c.pfsm().unwrap().states[0].behaviour, Behaviour::RepulsionFromMessage { rep: 2.5, message: 7 });
    let e = err(Method::Gianduja3, "--nstates 1 --s0 7 --rep0 2.5 --mes0 0");
    assert!(e.contains("`--mes0` 0 is not a message byte"), "{e}");
}

#[test]
fn method_two_message_counts_need_no_xi_and_get_the_reference_filler_back() {
    let s = "--nstates 2 --s0 1 --brd0 10 --n0 1 --n0x0 0 --c0x0 6 --w0x0 3.5 --m0x0 160 --s1 1 --brd1 0";
    let p = parse(Method::Gianduja2, s).unwrap();
    assert!(p.warnings.is_empty());
    let t = &p.controller.pfsm().unwrap().states[0].transitions[0];
    assert_eq!(t.condition, Condition::MessageCount { xi: 0, eta: 3.5, message: 2 });
    let out = automode::write(&p.controller).unwrap();
    assert!(out.contains("--c0x0 6 --p0x0 0 --w0x0 3.5 --m0x0 160"), "{out}");
    assert_eq!(parse(Method::Gianduja2, &out).unwrap().controller, p.controller);
}

#[test]
fn e_gates_read_m_and_t_and_other_methods_ignore_them_with_a_warning() {
    let s = "--nstates 2 --s0 1 --brd0 0 --n0 1 --n0x0 0 --c0x0 5 --p0x0 0.5 --m0x0 85 --t0x0 3 --s1 1 --brd1 85";
    let c = parse(Method::GiandujaE, s).unwrap().controller;
    assert_eq!(c.pfsm().unwrap().states[0].transitions[0].gate, Gate { message: 1, threshold: 3 });
    let e = err(Method::GiandujaE, "--nstates 2 --s0 1 --brd0 0 --n0 1 --n0x0 0 --c0x0 5 --p0x0 0.5 --s1 1 --brd1 0");
    assert!(e.contains("needs `--m0x0`"), "{e}");
    let p = parse(Method::Gianduja, s).unwrap();
    assert_eq!(p.warnings.len(), 2, "{:?}", p.warnings);
    let e = err(
        Method::GiandujaE,
        "--nstates 2 --s0 1 --brd0 0 --n0 1 --n0x0 0 --c0x0 6 --p0x0 1 --w0x0 1 --s1 1 --brd1 0",
    );
    assert!(e.contains("condition code 6 is not available in gianduja-e"), "{e}");
}

#[test]
fn integer_parameters_are_truncated_as_the_reference_casts_them() {
    let p = parse(Method::Chocolate, "--nstates 1 --s0 0 --rwm0 7.9").unwrap();
    assert_eq!(p.controller.pfsm().unwrap().states[0].behaviour, Behaviour::Exploration { rwm: 7, broadcast: 0 });
    assert!(p.warnings[0].message.contains("truncated to 7"));
    let e = err(Method::Chocolate, "--nstates 1 --s0 0 --rwm0 0");
    assert!(e.contains("parameter `rwm` is 0, expected an integer in [1, 100]"), "{e}");
    // A small negative value truncates to 0, not to "-0".
    let e = err(Method::Chocolate, "--nstates 1 --s0 0 --rwm0 -0.5");
    assert!(e.contains("`-0.5`") && e.contains("parameter `rwm` is 0, expected"), "{e}");
    // A value out of range only once truncated is named as written too.
    let e = err(Method::Chocolate, "--nstates 1 --s0 0 --rwm0 0.5");
    assert!(
        e.ends_with(
            "parameter `rwm` is 0, expected an integer in [1, 100] (`0.5` truncated: AutoMoDe stores it as an integer)"
        ),
        "{e}"
    );
    let e = err(Method::Chocolate, "--nstates 1 --s0 0 --rwm0 0");
    assert!(!e.contains("truncated"), "{e}");
}

#[test]
fn a_key_outside_its_block_is_said_to_be() {
    let e = err(Method::Gianduja, "--brd0 1 --nstates 1 --s0 0 --rwm0 5 --n0 0");
    assert!(e.ends_with("needs `--brd0` in its block; the `--brd0` at token 1 is outside it"), "{e}");
    let e = err(Method::Gianduja, "--nstates 1 --s0 0 --rwm0 5 --n0 0");
    assert!(e.ends_with("needs `--brd0`"), "{e}");
}

#[test]
fn unknown_tokens_are_reported_with_their_position() {
    let p = parse(Method::Chocolate, "--nstates 1 --s0 1 --bogus 3 stray").unwrap();
    let w: Vec<String> = p.warnings.iter().map(ToString::to_string).collect();
    assert_eq!(
        w,
        [
            "token 5 `--bogus` (column 20): `--bogus 3` ignored: chocolate does not use it here",
            "token 7 `stray` (column 30): `stray` ignored: not part of the grammar",
        ]
    );
}

#[test]
fn a_flood_of_unknown_tokens_is_told_in_a_few_lines() {
    // Found by the fifteenth probe: 90,000 unknown keys printed 90,000 warnings.
    let keys: Vec<String> = (0..1000).map(|i| format!("--x{i} 1")).collect();
    let p = parse(Method::Chocolate, &format!("--nstates 1 --s0 1 {}", keys.join(" "))).unwrap();
    assert_eq!(p.warnings.len(), automode::MAX_WARNINGS + 1);
    assert!(p.warnings[0].to_string().contains("`--x0 1` ignored"), "{}", p.warnings[0]);
    let last = p.warnings.last().unwrap().to_string();
    assert!(last.contains(&format!("and {} more warnings", 1000 - automode::MAX_WARNINGS)), "{last}");
}

#[test]
fn binary_refusals_say_why() {
    let c = parse(Method::Gianduja, "--nstates 1 --s0 1 --brd0 85").unwrap().controller;
    let good = binary::encode(&c);
    let mut future = good.clone();
    future[4] = 9;
    assert!(binary::decode(&future).unwrap_err().to_string().contains("version 9 is newer"));
    assert!(binary::decode(&good[..good.len() - 1]).unwrap_err().to_string().contains("truncated"));
    let png = b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR";
    assert_eq!(
        binary::decode(png).unwrap_err().to_string(),
        "not a gianduja controller file (it starts with the bytes 89 50 4e 47, where one starts with `GFSM`)"
    );
    let text = binary::decode(b"hello\n").unwrap_err().to_string();
    assert!(text.ends_with("(it starts with the bytes 68 65 6c 6c (`hell`), where one starts with `GFSM`)"), "{text}");
    let one = binary::decode(b"x").unwrap_err().to_string();
    assert!(one.ends_with("(it starts with the byte 78 (`x`), where one starts with `GFSM`)"), "{one}");
    let mut corrupt = good.clone();
    corrupt[13] ^= 0xff;
    assert!(binary::decode(&corrupt).unwrap_err().to_string().contains("corrupt: checksum"));
    let mut longer = good.clone();
    longer.push(0);
    assert!(binary::decode(&longer).unwrap_err().to_string().contains("has 1 unexpected byte after"));
    longer.push(0);
    assert!(binary::decode(&longer).unwrap_err().to_string().contains("has 2 unexpected bytes after"));
    // An intact file (its checksum recomputed) whose body is not this format's: the error says
    // that the file is not damaged but foreign, not only postcard's own words.
    let mut foreign = good.clone();
    let body_end = foreign.len() - 4;
    foreign[12] = 0xff;
    let crc = crc32fast::hash(&foreign[..body_end]);
    foreign[body_end..].copy_from_slice(&crc.to_le_bytes());
    let message = binary::decode(&foreign).unwrap_err().to_string();
    assert!(message.contains("does not decode") && message.contains("correct checksum"), "{message}");
    // ...in words: postcard's own ("Serde Deserialization Error") said nothing (twentieth probe).
    assert!(!message.contains("Serde") && !message.contains("varint"), "{message}");
    assert!(message.contains("decode: a field holds a value or kind number this build does not know ("), "{message}");
}

#[test]
fn text_refusals_name_the_field() {
    let e =
        text::parse("method = \"gianduja\"\n[[state]]\nbehaviour = \"stop\"\nbroadcast = 0\nspeed = 3\n").unwrap_err();
    assert!(e.to_string().contains("unknown field `speed`") && e.to_string().contains("line 5"), "{e}");
    let e =
        text::parse("method = \"gianduja\"\n[[state]]\nbehaviour = \"stop\"\nbroadcast = 0\nrwm = 3\n").unwrap_err();
    assert!(e.to_string().contains("state 0: behaviour `stop` takes no `rwm`"), "{e}");
    // An integer parameter given a huge or fractional number is said short, where it is.
    for (rwm, said) in
        [("1e308", "1e308 is beyond the numbers a parameter takes"), ("7.5", "7.5 is not a whole number")]
    {
        let e = text::parse(&format!("method = \"chocolate\"\n[[state]]\nbehaviour = \"exploration\"\nrwm = {rwm}\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains(said) && e.contains("line 4") && e.len() < 400, "{e}");
    }
    // A whole value written as a float is that number.
    assert!(text::parse("method = \"chocolate\"\n[[state]]\nbehaviour = \"exploration\"\nrwm = 7.0\n").is_ok());
    let e = text::parse("method = \"gianduja\"\n[[state]]\nbehaviour = \"stop\"\n").unwrap_err();
    assert!(e.to_string().contains("missing parameter `broadcast`"), "{e}");
    let e = text::parse("method = \"vanilla\"\n").unwrap_err();
    assert!(e.to_string().contains("unknown method `vanilla`"), "{e}");
    let e = text::parse("method = \"evocom\"\n[network]\nweights = [[1.0], [2.0], [3.0]]\n").unwrap_err();
    assert!(e.to_string().contains("row 0 has 1 weights, expected 30"), "{e}");
    let row = |w: &str| format!("[{}]", vec![w; 30].join(", "));
    let huge =
        format!("method = \"evocom\"\n[network]\nweights = [{}, {}, {}]\n", row("1e308"), row("0.5"), row("0.5"));
    let e = text::parse(&huge).unwrap_err();
    assert!(e.to_string().contains("[output 0, input 0]: is 1e308, expected"), "{e}");
    let e = text::parse("method = \"chocolate\"\n[[state]]\nbehaviour = \"stop\"\n[[state.transition]]\nto = 1\ncondition = \"fixed-probability\"\np = 1e300\n[[state]]\nbehaviour = \"stop\"\n").unwrap_err();
    assert!(e.to_string().contains("`p` is 1e300, expected"), "{e}");
    let e = text::parse("method = \"chocolate\"\n[[state]]\nbehaviour = \"stop\"\n[[state.transition]]\nto = 0\ncondition = \"fixed-probability\"\np = 0.5\n").unwrap_err();
    assert!(e.to_string().contains("state 0, transition 0: goes to state 0"), "{e}");
}

#[test]
fn a_key_given_twice_is_refused() {
    // Issue 15, item 13: the first used to win silently, and the warning named the wrong cause.
    let e = err(Method::Gianduja, "--nstates 1 --s0 2 --rep0 1 --brd0 0 --rep0 4");
    assert!(e.contains("`--rep0` is given twice (tokens 5 and 9)"), "{e}");
}

#[test]
fn two_method_lines_are_refused() {
    let bytes = b"# method: gianduja\n# method: chocolate\n--nstates 1 --s0 1\n";
    let e = fsm_format::decode(fsm_format::Form::AutoMoDe, bytes, None, Options::default()).unwrap_err().to_string();
    assert!(e.contains("two `# method:` lines (lines 1 and 2)"), "{e}");
}

#[test]
fn a_method_other_than_the_files_is_refused() {
    use fsm_format::Form;
    let bytes = b"# method: chocolate\n--nstates 1 --s0 1\n";
    let e = fsm_format::decode(Form::AutoMoDe, bytes, Some(Method::Gianduja), Options::default()).unwrap_err();
    assert!(e.to_string().contains("holds a chocolate controller, not a gianduja one"), "{e}");
    // The same method, or none, reads it; a file without the line takes the one given.
    assert!(fsm_format::decode(Form::AutoMoDe, bytes, Some(Method::Chocolate), Options::default()).is_ok());
    let bare = b"--nstates 1 --s0 1 --brd0 0\n";
    let read = fsm_format::decode(Form::AutoMoDe, bare, Some(Method::Gianduja), Options::default()).unwrap();
    assert_eq!(read.controller.method, Method::Gianduja);
    // A binary controller carries its method.
    let c = parse(Method::Chocolate, "--nstates 1 --s0 1").unwrap().controller;
    let binary = fsm_format::encode(Form::Binary, &c).unwrap();
    let e = fsm_format::decode(Form::Binary, &binary, Some(Method::Gianduja), Options::default()).unwrap_err();
    assert!(e.to_string().contains("holds a chocolate controller"), "{e}");
}

#[test]
fn text_version_zero_is_refused() {
    let c = parse(Method::Chocolate, "--nstates 1 --s0 1").unwrap().controller;
    let written = text::write(&c);
    assert!(text::parse(&written).is_ok());
    let zero = format!("version = 0\n{written}");
    let e = text::parse(&zero).unwrap_err().to_string();
    assert!(e.contains("version 0 is not a valid version"), "{e}");
}

#[test]
fn an_automode_file_may_begin_with_a_byte_order_mark() {
    // Found by the eighth probe: the mark was read as part of the first token, so the file's
    // `# method:` line, or its `--nstates`, went unseen.
    let file = "\u{feff}# method: chocolate\r\n--nstates 1 --s0 1\r\n";
    let decoded = fsm_format::decode(fsm_format::Form::AutoMoDe, file.as_bytes(), None, Default::default()).unwrap();
    assert_eq!(decoded.controller.method, Method::Chocolate);
    assert!(decoded.warnings.is_empty(), "{:?}", decoded.warnings);
    let bare = "\u{feff}--nstates 1 --s0 1";
    let decoded =
        fsm_format::decode(fsm_format::Form::AutoMoDe, bare.as_bytes(), Some(Method::Chocolate), Default::default());
    assert!(decoded.is_ok_and(|d| d.warnings.is_empty()));
}

#[test]
fn an_automode_file_of_several_lines_is_placed_by_line_and_column() {
    // Found by the twenty-third probe: columns were counted in the lines joined into one string.
    let decode = |file: &str| fsm_format::decode(fsm_format::Form::AutoMoDe, file.as_bytes(), None, Default::default());
    let e = decode("# method: gianduja\n--nstates 1\n--s0 0 --rwm0 0.5\n--brd0 0\n").unwrap_err().to_string();
    assert!(e.contains("token 6 `0.5` (line 3, column 15)"), "{e}");
    let e = decode("# method: gianduja\n--nstates 2\n--s0 0 --rwm0 5\n--brd0 0\n").unwrap_err().to_string();
    assert!(e.contains("end of string (line 4, column 9)"), "{e}");
    let w = decode("# method: gianduja\n--nstates 1 --s0 0 --rwm0 5\n  --brd0 0 --bogus 3").unwrap().warnings;
    assert_eq!(
        w[0].to_string(),
        "token 9 `--bogus` (line 3, column 12): `--bogus 3` ignored: gianduja does not use it here"
    );
    // A file of one line keeps the string's columns, which are the line's.
    let e = fsm_format::decode(
        fsm_format::Form::AutoMoDe,
        b"--nstates 1 --s0 0 --rwm0 0.5 --brd0 0",
        Some(Method::Gianduja),
        Default::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("token 6 `0.5` (column 27)"), "{e}");
}

#[test]
fn a_negative_zero_is_zero_in_every_form() {
    // Found by the twenty-first probe: `p = -0.0` in the text form gave another checksum than the
    // AutoMoDe string written from it (`--p1x0 -0`, read back as 0).
    let text = |p: &str| {
        format!(
            "method = \"chocolate\"\n[[state]]\nbehaviour = \"exploration\"\nrwm = 5\n\
             [[state.transition]]\nto = 1\ncondition = \"fixed-probability\"\np = {p}\n\
             [[state]]\nbehaviour = \"stop\"\n"
        )
    };
    let negative = text::parse(&text("-0.0")).unwrap();
    let positive = text::parse(&text("0.0")).unwrap();
    assert_eq!(binary::checksum(&negative), binary::checksum(&positive));
    let string = automode::write(&negative).unwrap();
    assert!(!string.contains("-0"), "{string}");
    let again = automode::parse(Method::Chocolate, &string, Options::default()).unwrap().controller;
    assert_eq!(binary::checksum(&again), binary::checksum(&negative));
}

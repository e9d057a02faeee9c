//! Property tests: random valid controllers survive every form; random input never panics a
//! decoder and is refused with an error.

use std::collections::HashMap;

use fsm_format::{
    Architecture, Body, Controller, Domain, FloorInputs, Key, Method, Network, Pfsm, State, Transition, automode,
    binary, text,
};
use fsm_format::{Behaviour, Form};
use proptest::prelude::*;

/// SplitMix64: a tiny seeded source for building random controllers from a proptest seed.
struct Source(u64);

impl Source {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn value(&mut self, domain: Domain) -> f64 {
        match domain {
            Domain::Integer { min, max } => (min + self.below((max - min + 1) as usize) as i64) as f64,
            // Half the time a 2-digit value as irace writes, else full precision.
            Domain::Real { min, max } => {
                let v = min + (max - min) * self.unit();
                if self.next().is_multiple_of(2) { ((v * 100.0).round() / 100.0).clamp(min, max) } else { v }
            }
            Domain::Message { max, with_none } => {
                let lo = u64::from(!with_none);
                (lo + self.next() % (u64::from(max) + 1 - lo)) as f64
            }
        }
    }
}

/// A random controller valid for `method`, built from the method's own parameter specs.
fn random_controller(method: Method, seed: u64) -> Controller {
    let mut src = Source(seed);
    let body = match method.architecture() {
        Architecture::Network => {
            let mut net = Network::zeros(method);
            if src.below(2) == 1 {
                net.floor = FloorInputs::EachSensor;
            }
            for w in &mut net.weights {
                *w = -5.0 + 10.0 * src.unit();
            }
            Body::Network(net)
        }
        Architecture::Pfsm => {
            let n = 1 + src.below(4);
            let mut states = Vec::new();
            for i in 0..n {
                let kinds = method.behaviours();
                let kind = kinds[src.below(kinds.len())];
                let values: HashMap<Key, f64> =
                    method.behaviour_params(kind).iter().map(|s| (s.key, src.value(s.domain))).collect();
                let behaviour = Behaviour::from_params(method, kind, |k| values.get(&k).copied()).unwrap();
                let count = if n == 1 { 0 } else { src.below(5) };
                let mut transitions = Vec::new();
                for _ in 0..count {
                    let others: Vec<u8> = (0..n as u8).filter(|&s| usize::from(s) != i).collect();
                    let target = others[src.below(others.len())];
                    let kinds = method.conditions();
                    let kind = kinds[src.below(kinds.len())];
                    let values: HashMap<Key, f64> =
                        method.condition_params(kind).iter().map(|s| (s.key, src.value(s.domain))).collect();
                    transitions
                        .push(Transition::from_params(method, target, kind, |k| values.get(&k).copied()).unwrap());
                }
                states.push(State { behaviour, transitions });
            }
            Body::Pfsm(Pfsm { states })
        }
    };
    let controller = Controller { method, body };
    controller.validate().expect("built from the specs, so valid");
    controller
}

fn any_method() -> impl Strategy<Value = Method> {
    prop::sample::select(Method::ALL.to_vec())
}

proptest! {
    // A case that runs past the timeout (a hang) fails the test instead of stalling the suite.
    #![proptest_config(ProptestConfig { cases: 400, timeout: 60_000, ..ProptestConfig::default() })]

    #[test]
    fn valid_controllers_round_trip_through_every_form(method in any_method(), seed in any::<u64>()) {
        let c = random_controller(method, seed);
        prop_assert_eq!(&binary::decode(&binary::encode(&c)).unwrap(), &c);
        prop_assert_eq!(&text::parse(&text::write(&c)).unwrap(), &c);
        if method.architecture() == Architecture::Pfsm {
            let s = automode::write(&c).unwrap();
            let back = automode::parse(method, &s, automode::Options { strict: true });
            prop_assert!(back.is_ok(), "{s}: {:?}", back.err());
            prop_assert_eq!(&back.unwrap().controller, &c);
        }
        for form in [Form::Binary, Form::Text, Form::AutoMoDe] {
            if let Ok(bytes) = fsm_format::encode(form, &c) {
                let back = fsm_format::decode(form, &bytes, None, automode::Options { strict: true }).unwrap();
                prop_assert_eq!(&back.controller, &c);
            }
        }
    }

    #[test]
    fn random_bytes_are_refused(bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        prop_assert!(binary::decode(&bytes).is_err());
    }

    #[test]
    fn random_bytes_after_a_valid_header_are_refused(mut bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        let mut file = b"GFSM\x01\x00".to_vec();
        file.append(&mut bytes);
        prop_assert!(binary::decode(&file).is_err());
    }

    #[test]
    fn damaged_files_are_refused(method in any_method(), seed in any::<u64>(), at in any::<prop::sample::Index>(), flip in 1u8..) {
        let mut bytes = binary::encode(&random_controller(method, seed));
        let i = at.index(bytes.len());
        bytes[i] ^= flip;
        prop_assert!(binary::decode(&bytes).is_err());
        let mut truncated = binary::encode(&random_controller(method, seed));
        truncated.truncate(i);
        prop_assert!(binary::decode(&truncated).is_err());
    }

    #[test]
    fn random_token_strings_are_refused(tokens in prop::collection::vec(
        prop_oneof![
            "[ -~]{0,6}",
            prop::sample::select(vec!["--nstates", "--s0", "--s1", "--n0", "--n0x0", "--c0x0", "--p0x0", "--rwm0", "--brd0", "--s9"]).prop_map(str::to_string),
            any::<i16>().prop_map(|n| n.to_string()),
        ], 0..30), method in any_method()) {
        // Without `--nstates` followed by state blocks no string is a controller; the reader must
        // say so, not panic. (Strings with `--nstates` are covered by the mutation test below.)
        let s = tokens.iter().filter(|t| t.as_str() != "--nstates").cloned().collect::<Vec<_>>().join(" ");
        prop_assert!(automode::parse(method, &s, automode::Options::default()).is_err());
    }

    #[test]
    fn mutated_strings_never_panic_and_are_valid_when_accepted(
        method in any_method(), seed in any::<u64>(), at in any::<prop::sample::Index>(),
        replacement in prop_oneof!["[ -~]{0,5}", any::<i16>().prop_map(|n| n.to_string())], delete in any::<bool>(),
    ) {
        prop_assume!(method.architecture() == Architecture::Pfsm);
        let c = random_controller(method, seed);
        let mut tokens: Vec<String> = automode::write(&c).unwrap().split_whitespace().map(str::to_string).collect();
        let i = at.index(tokens.len());
        if delete { tokens.remove(i); } else { tokens[i] = replacement; }
        if let Ok(parsed) = automode::parse(method, &tokens.join(" "), automode::Options::default()) {
            prop_assert!(parsed.controller.validate().is_ok());
        }
    }

    #[test]
    fn random_text_never_panics(s in "[ -~\n]{0,300}") {
        let _ = text::parse(&s);
    }
}

#[test]
fn a_network_s_floor_inputs_are_said_by_its_version_and_its_text() {
    // A network reading the filtered floor is version 2, which earlier builds refuse; one of an
    // earlier build's, and every PFSM, stay version 1, byte for byte what those builds wrote.
    let filtered = random_controller(Method::EvoCom2, 7);
    let Body::Network(net) = &filtered.body else { panic!("a network") };
    let earlier = Controller {
        body: Body::Network(Network { floor: FloorInputs::EachSensor, ..net.clone() }),
        ..filtered.clone()
    };
    let filtered =
        Controller { body: Body::Network(Network { floor: FloorInputs::Filtered, ..net.clone() }), ..filtered };
    assert_eq!(binary::encode(&filtered)[4..6], [2, 0]);
    assert_eq!(binary::encode(&earlier)[4..6], [1, 0]);
    assert_eq!(binary::encode(&random_controller(Method::Gianduja, 7))[4..6], [1, 0]);
    for c in [&filtered, &earlier] {
        assert_eq!(&binary::decode(&binary::encode(c)).unwrap(), c);
    }
    // The text says it for the filtered floor, as version 2; an earlier build's network is written
    // as those builds wrote it (no floor, version 1), which they read.
    let text_of = text::write(&filtered);
    assert!(text_of.contains("floor = \"filtered\"") && text_of.contains("version = 2"), "{text_of}");
    let earlier_text = text::write(&earlier);
    assert!(!earlier_text.contains("floor") && !earlier_text.contains("version"), "{earlier_text}");
    assert_eq!(text::parse(&earlier_text).unwrap(), earlier);
    // Without `floor`, a version-2 text's network reads the filtered floor, a version-1 text's
    // each sensor.
    let without: String = text_of.lines().filter(|l| !l.starts_with("floor")).map(|l| format!("{l}\n")).collect();
    assert_eq!(text::parse(&without).unwrap(), filtered);
    assert_eq!(text::parse(&without.replace("version = 2\n", "")).unwrap(), earlier);
    // No build writes a PFSM of version 2: one is refused, not said to be of version 1.
    let mut bytes = binary::encode(&random_controller(Method::Gianduja, 7));
    bytes[4] = 2;
    let n = bytes.len();
    let crc = crc32fast::hash(&bytes[..n - 4]);
    bytes[n - 4..].copy_from_slice(&crc.to_le_bytes());
    let e = binary::decode(&bytes).unwrap_err().to_string();
    assert!(e.contains("a PFSM of format version 2, which only networks have"), "{e}");
    let wrong = text_of.replace("floor = \"filtered\"", "floor = \"<b>raw</b>\"");
    let e = text::parse(&wrong).unwrap_err().to_string();
    assert!(e.contains("network: floor is `<b>raw</b>`, expected `filtered`"), "{e}");
}

//! The PFSM step rules and the EvoCom network, through the public executor.

use fsm_format::{Body, Controller, FloorInputs, Method, Network, automode};
use hal::rng::Scripted;
use hal::{Command, RabPacket, Readings};
use runtime::Executor;
use runtime::network::NetworkExecutor;
use runtime::reference::Perceiver;

const ID: u8 = 9;

fn pfsm(method: Method, s: &str) -> Executor {
    let c = automode::parse(method, s, automode::Options { strict: true }).unwrap().controller;
    Executor::new(&c, ID).unwrap()
}

fn packet(sender: u8, byte: u8, range_cm: f32, bearing_deg: f32) -> RabPacket {
    RabPacket { payload: [sender, byte, 0, 0], range_cm, bearing_rad: bearing_deg.to_radians() }
}

const STRAIGHT: (f32, f32) = (0.12, 0.12);
const STILL: (f32, f32) = (0.0, 0.0);

/// Wheel speeds rounded to 0.1 mm/s (cos 90° is not exactly 0).
fn wheels(c: Command) -> (f32, f32) {
    let round = |v: f32| (v * 10_000.0).round() / 10_000.0 + 0.0;
    (round(c.left_m_s), round(c.right_m_s))
}

#[test]
fn no_transition_is_evaluated_on_the_step_a_state_is_entered() {
    let mut e = pfsm(
        Method::Gianduja,
        "--nstates 2 --s0 1 --brd0 85 --n0 1 --n0x0 0 --c0x0 5 --p0x0 1 --s1 0 --rwm1 5 --brd1 0 --n1 1 --n1x0 0 --c1x0 5 --p1x0 1",
    );
    let r = Readings::default();
    // Step 1 enters state 0: Stop runs, broadcasting 85; nothing is drawn.
    let c = e.step(&r, &mut Scripted::none());
    assert_eq!((wheels(c), c.broadcast, e.current_state()), (STILL, 85, Some(0)));
    // Step 2: state 0 still runs, then its transition (p = 1) fires: one draw.
    let c = e.step(&r, &mut Scripted::new(&[0.99]));
    assert_eq!((wheels(c), c.broadcast, e.current_state()), (STILL, 85, Some(1)));
    // Step 3 enters state 1: exploration runs (straight, broadcasting nothing), no evaluation.
    let c = e.step(&r, &mut Scripted::none());
    assert_eq!((wheels(c), c.broadcast, e.current_state()), (STRAIGHT, 0, Some(1)));
    assert_eq!(e.current_behaviour(), Some(fsm_format::BehaviourKind::Exploration));
    let c = e.step(&r, &mut Scripted::new(&[0.0]));
    assert_eq!((wheels(c), e.current_state()), (STRAIGHT, Some(0)));
}

#[test]
fn transitions_are_tried_in_a_shuffled_order_and_the_first_that_fires_wins() {
    let s = "--nstates 3 --s0 1 --brd0 0 --n0 2 --n0x0 0 --c0x0 5 --p0x0 1 --n0x1 1 --c0x1 5 --p0x1 1 --s1 1 --brd1 0 --s2 1 --brd2 0";
    // Shuffle draw ⌊0.9·2⌋ = 1 keeps the order [0, 1]: transition 0 (to state 1) wins, and
    // transition 1 is not evaluated (exactly 2 draws).
    let mut e = pfsm(Method::Gianduja, s);
    e.step(&Readings::default(), &mut Scripted::none());
    let mut rng = Scripted::new(&[0.9, 0.5]);
    e.step(&Readings::default(), &mut rng);
    assert_eq!((e.current_state(), rng.remaining()), (Some(1), 0));
    // Shuffle draw 0 swaps them: transition 1 (to state 2) is tried first.
    let mut e = pfsm(Method::Gianduja, s);
    e.step(&Readings::default(), &mut Scripted::none());
    e.step(&Readings::default(), &mut Scripted::new(&[0.0, 0.5]));
    assert_eq!(e.current_state(), Some(2));
    // When the first tried does not fire, the next one is evaluated.
    let s = "--nstates 3 --s0 1 --brd0 0 --n0 2 --n0x0 0 --c0x0 5 --p0x0 0.2 --n0x1 1 --c0x1 5 --p0x1 1 --s1 1 --brd1 0 --s2 1 --brd2 0";
    let mut e = pfsm(Method::Gianduja, s);
    e.step(&Readings::default(), &mut Scripted::none());
    e.step(&Readings::default(), &mut Scripted::new(&[0.9, 0.5, 0.5]));
    assert_eq!(e.current_state(), Some(2));
}

#[test]
fn a_state_without_transitions_is_absorbing() {
    let mut e = pfsm(Method::Chocolate, "--nstates 2 --s0 1 --s1 0 --rwm1 3 --n1 1 --n1x0 0 --c1x0 5 --p1x0 1");
    for _ in 0..20 {
        e.step(&Readings::default(), &mut Scripted::none());
    }
    assert_eq!(e.current_state(), Some(0));
}

#[test]
fn multi_message_methods_broadcast_their_bytes() {
    let cases = [
        (Method::Gianduja2, "--nstates 1 --s0 1 --brd0 170", 170),
        (Method::Gianduja2E, "--nstates 1 --s0 0 --rwm0 3 --brd0 160", 160),
        (Method::Gianduja3, "--nstates 1 --s0 2 --brd0 120", 120),
        (Method::Gianduja3E, "--nstates 1 --s0 4 --att0 2 --brd0 20", 20),
        (Method::GiandujaE, "--nstates 1 --s0 1 --brd0 85", 85),
        (Method::Gianduja3, "--nstates 1 --s0 6 --att0 2 --mes0 50", 0),
        (Method::Chocolate, "--nstates 1 --s0 1", 0),
    ];
    for (method, s, byte) in cases {
        let c = pfsm(method, s).step(&Readings::default(), &mut Scripted::none());
        assert_eq!(c.broadcast, byte, "{method}: {s}");
    }
}

#[test]
fn message_behaviours_hear_the_bytes_of_their_method() {
    // Gianduja2: attraction to message 2 (byte 160); a sender of 160 on the left pulls.
    let mut e = pfsm(Method::Gianduja2, "--nstates 1 --s0 6 --att0 3 --mes0 160");
    let left = Readings { packets: vec![packet(1, 160, 10.0, 90.0)], ..Readings::default() };
    assert_eq!(wheels(e.step(&left, &mut Scripted::none())), (0.0, 0.12));
    // Byte 10 (message 1) is ignored by this behaviour: straight ahead.
    let mut e = pfsm(Method::Gianduja2, "--nstates 1 --s0 6 --att0 3 --mes0 160");
    let other = Readings { packets: vec![packet(1, 10, 10.0, 90.0)], ..Readings::default() };
    assert_eq!(wheels(e.step(&other, &mut Scripted::none())), STRAIGHT);
    // Gianduja listens to 85 only: the 2017 byte 1 is not its message on the air.
    let mut e = pfsm(Method::Gianduja, "--nstates 1 --s0 6 --att0 3");
    let legacy = Readings { packets: vec![packet(1, 1, 10.0, 90.0)], ..Readings::default() };
    assert_eq!(wheels(e.step(&legacy, &mut Scripted::none())), STRAIGHT);
}

#[test]
fn an_invalid_controller_is_refused() {
    let c = Controller { method: Method::EvoCom, body: Body::Network(Network::new(vec![0.0; 3])) };
    assert!(Executor::new(&c, 0).unwrap_err().to_string().contains("expected 3 outputs × 30 inputs"));
}

// --- EvoCom -------------------------------------------------------------------------------

fn readings(packets: Vec<RabPacket>) -> Readings {
    let mut r = Readings { packets, ..Readings::default() };
    for i in 0..8 {
        r.proximity[i] = 0.1 * i as f32;
        r.light[i] = 0.05 * i as f32;
    }
    r.ground = [0.05, 0.5, 0.97];
    r
}

fn inputs(method: Method, r: &Readings) -> Vec<f64> {
    let p = Perceiver::new(method, ID).perceive(r);
    NetworkExecutor::new(method, Network::zeros(method)).inputs(r, &p)
}

/// z(x) = 1 − 2 / (1 + eˣ)
fn z(x: f64) -> f64 {
    1.0 - 2.0 / (1.0 + x.exp())
}

/// Projections of (x, y) on the unit vectors at 45°, 135°, 225°, 315°.
fn projections(x: f64, y: f64) -> [f64; 4] {
    let h = std::f64::consts::FRAC_1_SQRT_2;
    [h * (x + y), h * (-x + y), h * (-x - y), h * (x - y)]
}

fn sensor_inputs() -> Vec<f64> {
    let mut v: Vec<f64> = (0..8).map(|i| f64::from(0.1 * i as f32)).collect();
    v.extend((0..8).map(|i| f64::from(0.05 * i as f32)));
    // One step of readings: the floor filter says gray until it holds more than 10 black or
    // white values.
    v.extend([0.5, 0.5, 0.5]);
    v
}

#[test]
fn evocom_ground_inputs_are_the_reference_model_s_floor() {
    // docs/semantics.md, E2: the filtered floor colour in all three inputs, as the code of the
    // paper's EvoCom reads it, not each sensor's reading thresholded.
    let method = Method::EvoCom;
    let mut perceiver = Perceiver::new(method, ID);
    let net = NetworkExecutor::new(method, Network::zeros(method));
    let mut r = readings(vec![]);
    r.ground = [0.02, 0.99, 0.99];
    let mut ground = |r: &Readings| net.inputs(r, &perceiver.perceive(r))[16..19].to_vec();
    // Two white values a step fill the 5-step window with 10, never more than 10: gray, where
    // each sensor thresholded would give black, white, white.
    let seen: Vec<Vec<f64>> = (0..6).map(|_| ground(&r)).collect();
    assert!(seen.iter().all(|g| g == &[0.5; 3]), "{seen:?}");
    r.ground = [0.99; 3];
    let white: Vec<Vec<f64>> = (0..4).map(|_| ground(&r)).collect();
    assert_eq!(white.last().unwrap(), &[1.0; 3], "{white:?}");
    r.ground = [0.01; 3];
    let black: Vec<Vec<f64>> = (0..4).map(|_| ground(&r)).collect();
    assert_eq!(black.last().unwrap(), &[0.0; 3], "{black:?}");
}

#[test]
fn an_earlier_build_s_network_reads_each_ground_sensor_as_it_was_designed_with() {
    // A network of format version 1 (FloorInputs::EachSensor): each sensor's own level, 0 up to
    // 0.1, 1 from 0.95, 0.5 between, from the first step, whatever the filtered floor says.
    let method = Method::EvoCom;
    let mut perceiver = Perceiver::new(method, ID);
    let earlier = Network { floor: FloorInputs::EachSensor, ..Network::zeros(method) };
    let net = NetworkExecutor::new(method, earlier);
    let mut r = readings(vec![]);
    for (ground, expected) in [([0.02, 0.99, 0.5], [0.0, 1.0, 0.5]), ([0.1, 0.95, 0.94], [0.0, 1.0, 0.5])] {
        r.ground = ground;
        assert_eq!(net.inputs(&r, &perceiver.perceive(&r))[16..19], expected, "{ground:?}");
    }
}

fn assert_inputs(actual: &[f64], expected: &[f64]) {
    assert_eq!(actual.len(), expected.len());
    for (k, (a, e)) in actual.iter().zip(expected).enumerate() {
        assert!((a - e).abs() < 1e-6, "input {k}: {a} != {e}\n{actual:?}");
    }
}

#[test]
fn evocom_inputs_for_one_bit() {
    // A sender of 85 10 cm to the left, a silent one 30 cm to the right, and our own echo.
    // (Not straight ahead: a bearing of exactly 0 marks an invalid packet.)
    let r = readings(vec![packet(1, 85, 10.0, 90.0), packet(2, 0, 30.0, -90.0), packet(ID, 85, 5.0, 45.0)]);
    let mut expected = sensor_inputs();
    expected.push(z(2.0));
    expected.extend(projections(0.0, 1.0 / 11.0 - 1.0 / 31.0));
    expected.push(z(1.0));
    expected.extend(projections(0.0, 1.0 / 11.0));
    expected.push(1.0);
    assert_eq!(expected.len(), 30);
    assert_inputs(&inputs(Method::EvoCom, &r), &expected);
}

#[test]
fn evocom2_inputs_combine_messages_by_bit() {
    // h = 3 (byte 170, bits 0 and 1) on the left at 10 cm, h = 2 (160, bit 1) on the right at
    // 30 cm, h = 1 (10, bit 0) behind at 20 cm.
    let r = readings(vec![packet(1, 170, 10.0, 90.0), packet(2, 160, 30.0, -90.0), packet(4, 10, 20.0, 180.0)]);
    let mut expected = sensor_inputs();
    expected.push(z(3.0));
    expected.extend(projections(-1.0 / 21.0, 1.0 / 11.0 - 1.0 / 31.0));
    expected.extend([z(2.0), z(2.0)]); // γ0 = b1 + b3, γ1 = b2 + b3
    expected.extend(projections(-1.0 / 21.0, 1.0 / 11.0)); // Γ0 = V1 + V3
    expected.extend(projections(0.0, 1.0 / 11.0 - 1.0 / 31.0)); // Γ1 = V2 + V3
    expected.push(1.0);
    assert_eq!(expected.len(), 35);
    assert_inputs(&inputs(Method::EvoCom2, &r), &expected);
}

#[test]
fn evocom3_inputs_combine_messages_by_bit() {
    // h = 7 (byte 120, bits 0-2) left at 10 cm, h = 4 (20, bit 2) right at 30 cm, h = 5 (50,
    // bits 0 and 2) behind at 20 cm.
    let r = readings(vec![packet(1, 120, 10.0, 90.0), packet(2, 20, 30.0, -90.0), packet(4, 50, 20.0, 180.0)]);
    let mut expected = sensor_inputs();
    expected.push(z(3.0));
    expected.extend(projections(-1.0 / 21.0, 1.0 / 11.0 - 1.0 / 31.0));
    expected.extend([z(2.0), z(1.0), z(3.0)]); // γ0 = b7 + b5, γ1 = b7, γ2 = b7 + b4 + b5
    expected.extend(projections(-1.0 / 21.0, 1.0 / 11.0)); // Γ0 = V7 + V5
    expected.extend(projections(0.0, 1.0 / 11.0)); // Γ1 = V7
    expected.extend(projections(-1.0 / 21.0, 1.0 / 11.0 - 1.0 / 31.0)); // Γ2 = V7 + V4 + V5
    expected.push(1.0);
    assert_eq!(expected.len(), 40);
    assert_inputs(&inputs(Method::EvoCom3, &r), &expected);
}

#[test]
fn evocom_outputs_are_logistic_wheels_and_message_bits() {
    let method = Method::EvoCom2;
    let n = method.network_inputs();
    let mut net = Network::zeros(method);
    let bias = n - 1;
    net.weights[n + bias] = 5.0; // right wheel: o = 1/(1 + e^−5) → (2o − 1)·0.12
    net.weights[2 * n + bias] = 3.0; // bit 0 set
    net.weights[3 * n + bias] = -3.0; // bit 1 clear
    net.weights[0] = 2.0; // left wheel: 2 · prox0 (0.5) = 1 → o = 0.731 → (2o − 1)·0.12
    let c = Controller { method, body: Body::Network(net) };
    let mut e = Executor::new(&c, ID).unwrap();
    let mut r = Readings::default();
    r.proximity[0] = 0.5;
    let cmd = e.step(&r, &mut Scripted::none());
    let o = 1.0 / (1.0 + (-1.0f64).exp());
    assert!((f64::from(cmd.left_m_s) - (2.0 * o - 1.0) * 0.12).abs() < 1e-6, "{cmd:?}");
    let o5 = 1.0 / (1.0 + (-5.0f64).exp());
    assert!((f64::from(cmd.right_m_s) - (2.0 * o5 - 1.0) * 0.12).abs() < 1e-6, "{cmd:?}");
    assert_eq!(cmd.broadcast, 10); // h = 1
    assert_eq!(e.current_state(), None);
    // All-zero weights: every output 0.5, wheels still, no bit above 0.5.
    let zero = Controller { method: Method::EvoCom3, body: Body::Network(Network::zeros(Method::EvoCom3)) };
    let cmd = Executor::new(&zero, ID).unwrap().step(&Readings::default(), &mut Scripted::none());
    assert_eq!(cmd, Command { left_m_s: 0.0, right_m_s: 0.0, broadcast: 0 });
}

#[test]
fn a_pfsm_needs_only_the_sensors_its_modules_read() {
    let needs = |method: Method, s: &str| {
        runtime::sensing(&automode::parse(method, s, automode::Options { strict: true }).unwrap().controller)
    };
    let stop_only = needs(Method::Chocolate, "--nstates 1 --s0 1");
    assert_eq!(stop_only, hal::Sensing { proximity: false, light: false, ground: false, packets: false });
    let explorer = needs(
        Method::Gianduja,
        "--nstates 2 --s0 0 --rwm0 5 --brd0 0 --n0 1 --n0x0 0 --c0x0 2 --p0x0 1 --s1 1 --brd1 85",
    );
    assert_eq!(explorer, hal::Sensing { proximity: true, light: false, ground: true, packets: false });
    let phototaxis = needs(
        Method::Gianduja,
        "--nstates 2 --s0 2 --brd0 0 --n0 1 --n0x0 0 --c0x0 3 --p0x0 2 --w0x0 1 --s1 1 --brd1 0",
    );
    assert_eq!(phototaxis, hal::Sensing { proximity: true, light: true, ground: false, packets: true });
    let gated = needs(
        Method::GiandujaE,
        "--nstates 2 --s0 1 --brd0 0 --n0 1 --n0x0 0 --c0x0 5 --p0x0 1 --m0x0 85 --t0x0 0 --s1 1 --brd1 0",
    );
    assert!(gated.packets && !gated.ground);
    let net = Controller { method: Method::EvoCom, body: Body::Network(Network::zeros(Method::EvoCom)) };
    assert_eq!(runtime::sensing(&net), hal::Sensing::ALL);
}

/// The bytes `heard_bytes` lets through, or `None` for all.
fn heard(method: Method, s: &str) -> Option<Vec<u8>> {
    let bytes = pfsm(method, s).heard_bytes()?;
    Some((0..=u8::MAX).filter(|&b| bytes[usize::from(b)]).collect())
}

#[test]
fn a_pfsm_that_reads_some_messages_hears_only_their_bytes() {
    // A message count (Gianduja's one message, 85) and nothing else: only 85.
    let count = "--nstates 2 --s0 0 --rwm0 20 --brd0 0 --n0 1 --n0x0 0 --c0x0 6 --p0x0 3 --w0x0 10 --s1 1 --brd1 85";
    assert_eq!(heard(Method::Gianduja, count), Some(vec![85]));
    // Reading no packet at all: none.
    assert_eq!(heard(Method::Gianduja, "--nstates 1 --s0 0 --rwm0 5 --brd0 85"), Some(vec![]));
    // Gianduja2: counts of message 2 (byte 160) and message 3 (byte 170).
    let messages = "--nstates 2 --s0 0 --rwm0 5 --brd0 0 --n0 1 --n0x0 0 --c0x0 7 --w0x0 2 --m0x0 160 \
                    --s1 1 --brd1 170 --n1 1 --n1x0 0 --c1x0 6 --w1x0 2 --m1x0 170";
    assert_eq!(heard(Method::Gianduja2, messages), Some(vec![160, 170]));
    // Steering by a message's vector reads that message's packets (its vector is theirs alone:
    // `reference_model.rs::a_message_s_count_and_vector_do_not_depend_on_the_other_packets`).
    let vector = "--nstates 2 --s0 6 --att0 3 --mes0 160 --n0 1 --n0x0 0 --c0x0 0 --p0x0 1 \
                  --s1 1 --brd1 170 --n1 1 --n1x0 0 --c1x0 6 --w1x0 2 --m1x0 170";
    assert_eq!(heard(Method::Gianduja2, vector), Some(vec![160, 170]));
    let away = "--nstates 2 --s0 7 --rep0 2 --mes0 10 --n0 1 --n0x0 0 --c0x0 0 --p0x0 1 --s1 1 --brd1 170";
    assert_eq!(heard(Method::Gianduja2, away), Some(vec![10]));
    // Gianduja2E: a floor condition gated on message 1 (byte 10).
    let gated =
        "--nstates 2 --s0 0 --rwm0 20 --brd0 0 --n0 1 --n0x0 0 --c0x0 0 --p0x0 1 --m0x0 10 --t0x0 0 --s1 1 --brd1 170";
    assert_eq!(heard(Method::Gianduja2E, gated), Some(vec![10]));
    // A neighbour count or the attraction of all neighbours reads every packet.
    let neighbours =
        "--nstates 2 --s0 0 --rwm0 20 --brd0 0 --n0 1 --n0x0 0 --c0x0 3 --p0x0 2 --w0x0 5 --s1 1 --brd1 85";
    assert_eq!(heard(Method::Gianduja, neighbours), None);
    assert_eq!(heard(Method::Gianduja, "--nstates 1 --s0 4 --att0 3 --brd0 0"), None);
    // A network reads them all.
    let network = Controller { method: Method::EvoCom, body: Body::Network(Network::zeros(Method::EvoCom)) };
    assert!(Executor::new(&network, ID).unwrap().heard_bytes().is_none());
}

#[test]
fn an_exploration_turning_on_the_spot_reads_no_proximity() {
    // One Exploration state (rwm 5) with no transitions: an obstacle in front starts a turn of
    // ⌊0.9·5⌋ = 4 steps, during which the behaviour reads nothing.
    let mut e = pfsm(Method::Gianduja, "--nstates 1 --s0 0 --rwm0 5 --brd0 0");
    let mut obstacle = Readings::default();
    obstacle.proximity[0] = 0.9;
    assert!(e.needs().proximity);
    e.step(&obstacle, &mut Scripted::new(&[0.9]));
    let seen = e.last_perception().proximity;
    // Whatever the proximity readings say while it turns (an obstacle on the other side, noise,
    // nonsense), the turn goes on as drawn and the perception is not recomputed.
    let mut elsewhere = Readings::default();
    elsewhere.proximity[5] = 0.8;
    let nonsense = Readings { proximity: [f32::NAN; 8], ..Readings::default() };
    let mut turns = Vec::new();
    for readings in [&elsewhere, &nonsense, &Readings::default(), &obstacle, &elsewhere] {
        if e.needs().proximity {
            break;
        }
        turns.push(wheels(e.step(readings, &mut Scripted::none())));
        assert_eq!(e.last_perception().proximity, seen);
    }
    // The obstacle at sensor 0 (+18°, on the left) turns the robot clockwise: 4 steps.
    assert_eq!(turns, vec![(0.12, -0.12); 4]);
    // Then the random walk reads the proximity again, and the obstacle starts another turn.
    assert!(e.needs().proximity);
    e.step(&obstacle, &mut Scripted::new(&[0.0]));
    assert!(!e.needs().proximity);
}

#[test]
fn a_state_entered_during_a_turn_reads_the_proximity_again() {
    // Exploration in state 0 leaves for state 1 (another Exploration) with probability 1: the
    // transition fires while the robot turns, and the state entered starts its random walk,
    // which reads the proximity at once.
    let mut e = pfsm(
        Method::Gianduja,
        "--nstates 2 --s0 0 --rwm0 5 --brd0 0 --n0 1 --n0x0 0 --c0x0 5 --p0x0 1 --s1 0 --rwm1 5 --brd1 0",
    );
    let mut obstacle = Readings::default();
    obstacle.proximity[0] = 0.9;
    // Entering state 0: the obstacle starts a turn; no transition is tried on entering.
    e.step(&obstacle, &mut Scripted::new(&[0.9]));
    assert!(!e.needs().proximity);
    // Turning, then the transition fires.
    e.step(&obstacle, &mut Scripted::new(&[0.5, 0.5]));
    assert_eq!(e.current_state(), Some(1));
    assert!(e.needs().proximity, "the state entered walks, and reads the proximity");
    let c = e.step(&obstacle, &mut Scripted::new(&[0.0, 0.5]));
    assert_eq!(wheels(c), STRAIGHT);
}

//! The reference model's preprocessing against values worked out by hand.

use fsm_format::Method;
use hal::sensors::PROXIMITY_ANGLES_RAD;
use hal::{RabPacket, Readings};
use runtime::reference::{Perceiver, Perception};
use runtime::vector::Vec2;

const OWN_ID: u8 = 3;

fn packet(sender: u8, message: u8, range_cm: f32, bearing_deg: f32) -> RabPacket {
    RabPacket { payload: [sender, message, 0, 0], range_cm, bearing_rad: bearing_deg.to_radians() }
}

fn with_packets(packets: Vec<RabPacket>) -> Readings {
    Readings { packets, ..Readings::default() }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-6
}

#[test]
fn proximity_vector_sums_the_sensors_at_their_reported_angles_and_caps_at_one() {
    let mut model = Perceiver::new(Method::Gianduja, OWN_ID);
    let mut r = Readings::default();
    r.proximity[0] = 0.5;
    let p = model.perceive(&r);
    assert!(close(p.proximity.length(), 0.5));
    assert!((p.proximity.angle().to_degrees() - 17.0).abs() < 1e-3, "{}", p.proximity.angle().to_degrees());

    // Sensors 0 (17°) and 7 (343.05°) at 1: |sum| = 2·cos(≈17°) ≈ 1.91, capped to 1, pointing
    // almost straight ahead (the two angles are not exactly symmetric).
    r.proximity = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
    let p = model.perceive(&r);
    let (a0, a7) = (f64::from(PROXIMITY_ANGLES_RAD[0]), f64::from(PROXIMITY_ANGLES_RAD[7]));
    assert!(close(p.proximity.length(), 1.0));
    assert!(close(p.proximity.angle(), (a0.sin() + a7.sin()).atan2(a0.cos() + a7.cos())));
}

#[test]
fn light_vector_takes_the_sum_direction_and_sensor_seven_length() {
    let mut model = Perceiver::new(Method::Gianduja, OWN_ID);
    let mut r = Readings::default();
    r.light[2] = 0.9; // at 90°
    r.light[7] = 0.3; // at 343.05°
    let p = model.perceive(&r);
    let a7 = f64::from(PROXIMITY_ANGLES_RAD[7]);
    let expected_angle = (0.9 + 0.3 * a7.sin()).atan2(0.3 * a7.cos());
    assert!(close(p.light.length(), 0.3), "{}", p.light.length());
    assert!(close(p.light.angle(), expected_angle));
    // Light only on sensor 2: sensor 7 reads 0, so the light vector vanishes (the reference quirk).
    r.light = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    assert!(close(model.perceive(&r).light.length(), 0.0));
}

fn ground_sequence(model: &mut Perceiver, values: &[f32]) -> Vec<f64> {
    values.iter().map(|&v| model.perceive(&Readings { ground: [v; 3], ..Readings::default() }).ground).collect()
}

#[test]
fn ground_filter_needs_more_than_ten_of_fifteen_values() {
    let mut model = Perceiver::new(Method::Gianduja, OWN_ID);
    // 3, 6, 9 black values: not yet more than 10; the 4th reading makes 12.
    assert_eq!(ground_sequence(&mut model, &[0.0, 0.0, 0.0, 0.0, 0.0]), [0.5, 0.5, 0.5, 0.0, 0.0]);
    // Whites replace blacks one reading at a time: 12 black, 9 black, 6, 3 (12 white), 0.
    assert_eq!(ground_sequence(&mut model, &[1.0, 1.0, 1.0, 1.0, 1.0]), [0.0, 0.5, 0.5, 1.0, 1.0]);
    // Gray floor (0.498) never counts.
    assert_eq!(ground_sequence(&mut model, &[0.498; 3]), [1.0, 0.5, 0.5]);
}

#[test]
fn ground_thresholds_are_strict() {
    let mut model = Perceiver::new(Method::Gianduja, OWN_ID);
    assert_eq!(ground_sequence(&mut model, &[0.03; 5]), [0.5; 5]);
    let mut model = Perceiver::new(Method::Gianduja, OWN_ID);
    assert_eq!(ground_sequence(&mut model, &[0.0299; 4]), [0.5, 0.5, 0.5, 0.0]);
    let mut model = Perceiver::new(Method::Gianduja, OWN_ID);
    assert_eq!(ground_sequence(&mut model, &[0.85; 5]), [0.5; 5]);
    let mut model = Perceiver::new(Method::Gianduja, OWN_ID);
    assert_eq!(ground_sequence(&mut model, &[0.8501; 4]), [0.5, 0.5, 0.5, 1.0]);
}

#[test]
fn one_packet_per_sender_own_packets_dropped_zero_bearing_rejected() {
    let mut model = Perceiver::new(Method::Gianduja, OWN_ID);
    let p = model.perceive(&with_packets(vec![
        packet(OWN_ID, 85, 5.0, 10.0), // own echo: dropped
        packet(1, 0, 20.0, 90.0),      // replaced below
        packet(2, 85, 10.0, 0.0),      // new sender with bearing exactly 0: rejected
        packet(1, 85, 10.0, 90.0),     // replaces sender 1's first packet
        packet(4, 0, 30.0, -90.0),
    ]));
    assert_eq!(p.neighbours, 2);
    assert_eq!(p.message(1).count, 1);
    // V = polar(1/11, 90°) + polar(1/31, -90°)
    assert!(close(p.attraction.x, 0.0) && close(p.attraction.y, 1.0 / 11.0 - 1.0 / 31.0), "{:?}", p.attraction);
    assert!(close(p.message(1).vector.y, 1.0 / 11.0));
}

#[test]
fn a_later_packet_with_zero_bearing_still_replaces_the_kept_one() {
    let mut model = Perceiver::new(Method::Gianduja, OWN_ID);
    let p = model.perceive(&with_packets(vec![packet(1, 0, 20.0, 90.0), packet(1, 85, 10.0, 0.0)]));
    assert_eq!(p.neighbours, 1);
    assert_eq!(p.message(1).count, 1);
    assert!(close(p.attraction.x, 1.0 / 11.0) && close(p.attraction.y, 0.0));
}

#[test]
fn packets_stay_in_the_buffer_for_eleven_steps_and_count_as_packets() {
    let mut model = Perceiver::new(Method::Gianduja, OWN_ID);
    let heard = with_packets(vec![packet(1, 85, 10.0, 90.0)]);
    let silent = Readings::default();
    // Heard on steps 0, 1 and 2: b counts packets, not robots.
    let mut counts = Vec::new();
    let mut neighbours = Vec::new();
    for step in 0..15 {
        let p: Perception = model.perceive(if step < 3 { &heard } else { &silent });
        counts.push(p.message(1).count);
        neighbours.push(p.neighbours);
    }
    assert_eq!(counts, [1, 2, 3, 3, 3, 3, 3, 3, 3, 3, 3, 2, 1, 0, 0]);
    // n counts only this step's senders.
    assert_eq!(neighbours, [1, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]);
}

#[test]
fn packets_without_positive_range_count_but_do_not_pull() {
    let mut model = Perceiver::new(Method::Gianduja, OWN_ID);
    let p = model.perceive(&with_packets(vec![packet(1, 85, -2.0, 45.0), packet(2, 85, 0.0, 45.0)]));
    assert_eq!((p.neighbours, p.message(1).count), (2, 2));
    assert_eq!(p.attraction, Vec2::ZERO);
    assert_eq!(p.message(1).vector, Vec2::ZERO);
}

#[test]
fn message_bytes_map_to_the_methods_ids() {
    let packets = vec![
        packet(1, 10, 10.0, 90.0),
        packet(2, 160, 10.0, 90.0),
        packet(5, 160, 10.0, 90.0),
        packet(6, 120, 10.0, 90.0),
        packet(7, 85, 10.0, 90.0),
    ];
    let counts = |method: Method| {
        let p = Perceiver::new(method, OWN_ID).perceive(&with_packets(packets.clone()));
        (1..=7).map(|h| p.message(h).count).collect::<Vec<_>>()
    };
    assert_eq!(counts(Method::Gianduja2), [1, 2, 0, 0, 0, 0, 0]);
    assert_eq!(counts(Method::Gianduja3), [1, 2, 0, 0, 0, 0, 1]);
    assert_eq!(counts(Method::Gianduja), [1, 0, 0, 0, 0, 0, 0]);
    // Every sender is a neighbour, whatever its message.
    assert_eq!(Perceiver::new(Method::Gianduja, OWN_ID).perceive(&with_packets(packets)).neighbours, 5);
}

#[test]
fn a_counts_only_model_counts_as_the_full_one_and_sums_no_vector() {
    let steps = [
        vec![packet(1, 85, 10.0, 90.0), packet(4, 0, 30.0, -90.0), packet(5, 85, 12.0, 45.0)],
        vec![packet(1, 0, 20.0, 90.0)],
        vec![],
        vec![packet(2, 85, 40.0, 10.0), packet(4, 85, 15.0, -30.0)],
    ];
    let mut full = Perceiver::new(Method::Gianduja, OWN_ID);
    let mut counts = Perceiver::new(Method::Gianduja, OWN_ID).counts_only();
    for packets in steps {
        let (f, c) = (full.perceive(&with_packets(packets.clone())), counts.perceive(&with_packets(packets)));
        assert_eq!(c.neighbours, f.neighbours);
        assert_eq!(c.message(1).count, f.message(1).count);
        assert_eq!((c.attraction, c.message(1).vector), (Vec2::ZERO, Vec2::ZERO));
        assert!(f.attraction.length() > 0.0, "the full model did sum vectors: {:?}", f.attraction);
    }
}

#[test]
fn a_message_s_count_and_vector_do_not_depend_on_the_other_packets() {
    // What lets a simulator leave out the packets of messages a PFSM does not read (docs/
    // semantics.md, R7): fed every packet, or only those of the messages read (here 1 and 3 of
    // Gianduja3's seven), the model perceives those messages the same, bit for bit, step after
    // step. Without the reset of a message's vector when its last packet leaves, rounding left a
    // vector behind while the other packets kept the buffer from emptying. One packet per
    // sender and step, as a simulator gives them.
    let method = Method::Gianduja3;
    let read = [1u8, 3];
    let bytes: Vec<u8> = (0..=method.max_message()).map(|h| method.message_byte(h).unwrap()).collect();
    let mut state = 0x9e37_79b9_u32;
    let mut next = |n: u32| {
        state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        (state >> 8) % n
    };
    let mut all = Perceiver::new(method, OWN_ID);
    let mut only = Perceiver::new(method, OWN_ID);
    let mut left_out = 0;
    for step in 0..3000 {
        let packets: Vec<RabPacket> = (0..next(8) as u8)
            .map(|sender| {
                let byte = bytes[next(bytes.len() as u32) as usize];
                packet(10 + sender, byte, 3.0 + next(9000) as f32 / 100.0, next(3600) as f32 / 10.0 - 180.0)
            })
            .collect();
        let heard: Vec<RabPacket> = packets
            .iter()
            .copied()
            .filter(|p| read.iter().any(|&h| method.message_byte(h) == Some(p.payload[1])))
            .collect();
        left_out += packets.len() - heard.len();
        let (a, b) = (all.perceive(&with_packets(packets)), only.perceive(&with_packets(heard)));
        for h in read {
            assert_eq!(a.message(h).count, b.message(h).count, "step {step}, message {h}");
            assert_eq!(a.message(h).vector, b.message(h).vector, "step {step}, message {h}");
        }
    }
    assert!(left_out > 5000, "{left_out}");
}

#[test]
fn a_sender_s_last_packet_of_a_step_is_the_one_kept() {
    // Why a filter needs one packet per sender: of two packets of one sender in a step, the
    // model keeps the last, so leaving out the second (another message's) would change what
    // it perceives of the first's message.
    let mut model = Perceiver::new(Method::Gianduja, OWN_ID);
    let p = model.perceive(&with_packets(vec![packet(1, 85, 10.0, 90.0), packet(1, 0, 20.0, 45.0)]));
    assert_eq!((p.neighbours, p.message(1).count), (1, 0));
}

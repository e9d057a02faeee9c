//! Each sensor's reading at set distances and angles against the reference responses.

mod common;

use common::*;
use hal::Robot;
use hal::sensors::PROXIMITY_ANGLES_RAD;
use sim_hal::World;

fn proximity_response(d: f64) -> f64 {
    if d > 0.05 { 0.0 } else { (298.701 * d * d - 36.8961 * d + 1.08212).clamp(0.0, 1.0) }
}

fn close(a: f32, b: f64) -> bool {
    (f64::from(a) - b).abs() < 1e-5
}

#[test]
fn proximity_sees_a_robot_at_the_reference_response() {
    let (mission, model) = (mission(2, ""), exact_model());
    for d in [0.0, 0.01, 0.02, 0.03, 0.045, 0.06] {
        let mut world = World::new(&mission, &model, 1).unwrap();
        world.set_pose(0, pose(0.0, 0.0, 0.0));
        // Robot 1 centred on ray 0 (11.25°), its edge d beyond the ring.
        let a = 11.25f64.to_radians();
        let r = 0.036 + d + 0.035;
        world.set_pose(1, pose(r * a.cos(), r * a.sin(), 0.0));
        world.step(drive(wheels(0.0, 0.0)));
        let p = world.readings(0).proximity;
        assert!(close(p[0], proximity_response(d)), "d = {d}: {p:?}");
        assert!(p[1..].iter().all(|&v| v == 0.0), "d = {d}: {p:?}");
    }
    // Sample values of the response from the reference.
    assert!((proximity_response(0.01) - 0.743).abs() < 1e-3);
    assert!((proximity_response(0.02) - 0.464).abs() < 1e-3);
    assert!((proximity_response(0.03) - 0.244).abs() < 1e-3);
}

#[test]
fn proximity_sees_walls_along_each_ray() {
    let (mission, model) = (mission(1, ""), exact_model());
    let mut world = World::new(&mission, &model, 1).unwrap();
    // Ray 0 points along +x, at face 0 (inner face x = 1.226): 2 cm from the ring.
    world.set_pose(0, pose(1.17, 0.0, -11.25));
    world.step(drive(wheels(0.0, 0.0)));
    let p = world.readings(0).proximity;
    let side = (1.226 - (1.17 + 0.036 * 45f64.to_radians().cos())) / 45f64.to_radians().cos();
    assert!(close(p[0], proximity_response(0.02)), "{p:?}");
    assert!(close(p[1], proximity_response(side)) && close(p[7], proximity_response(side)), "{p:?} {side}");
    assert!(p[2..7].iter().all(|&v| v == 0.0), "{p:?}");
}

#[test]
fn proximity_noise_is_uniform_and_clamped() {
    let mission = mission(1, "");
    let model = sim_hal::SimulationModel::design();
    let mut world = World::new(&mission, &model, 3).unwrap();
    world.set_pose(0, pose(0.0, 0.0, 0.0));
    let mut values = Vec::new();
    for _ in 0..500 {
        world.step(drive(wheels(0.0, 0.0)));
        values.extend(world.readings(0).proximity);
    }
    // Nothing in range: 0 + U(−0.05, 0.05), clamped: half the readings are exactly 0.
    let zeros = values.iter().filter(|&&v| v == 0.0).count() as f64 / values.len() as f64;
    assert!((zeros - 0.5).abs() < 0.05, "{zeros}");
    assert!(values.iter().all(|&v| (0.0..0.05).contains(&v)));
}

const LIGHT: &str = "[[lights]]\nposition_m = [0.0, -1.3, 0.4]\nintensity = 3.0\n";

fn light_response(distance: f64, intensity: f64, delta: f64) -> f64 {
    let d = distance / intensity;
    if delta < std::f64::consts::FRAC_PI_2 {
        (-2.0 * d).exp() * (1.0 - 2.0 * delta / std::f64::consts::PI)
    } else {
        0.0
    }
}

#[test]
fn light_follows_distance_and_angle_and_is_occluded_by_robots() {
    let (mission, model) = (mission(2, LIGHT), exact_model());
    let mut world = World::new(&mission, &model, 1).unwrap();
    // Facing +y, the light (straight below) is at 180° in the robot frame.
    world.set_pose(0, pose(0.0, 0.0, 90.0));
    world.set_pose(1, pose(0.8, 0.8, 0.0));
    world.step(drive(wheels(0.0, 0.0)));
    let l = world.readings(0).light;
    let distance = (1.3f64.powi(2) + 0.4f64.powi(2)).sqrt();
    for j in 0..8 {
        let a = f64::from(PROXIMITY_ANGLES_RAD[j]);
        let delta = (std::f64::consts::PI - a).abs();
        let delta = if delta > std::f64::consts::PI { std::f64::consts::TAU - delta } else { delta };
        assert!(close(l[j], light_response(distance, 3.0, delta)), "sensor {j}: {l:?}");
    }
    assert!(l[3] > 0.2 && l[4] > 0.2 && l[0] == 0.0);
    // A robot 10 cm toward the light: the ray enters it 3.5 cm lower than its top.
    world.set_pose(1, pose(0.0, -0.1, 0.0));
    world.step(drive(wheels(0.0, 0.0)));
    assert!(world.readings(0).light.iter().all(|&v| v == 0.0), "{:?}", world.readings(0).light);
    // 50 cm away the ray passes above it.
    world.set_pose(1, pose(0.0, -0.5, 0.0));
    world.step(drive(wheels(0.0, 0.0)));
    assert!(world.readings(0).light[3] > 0.2);
}

/// Regression: the angle between the light and a sensor is wrapped into [0, π] whatever the
/// heading (an earlier simulator wrapped it once, so that for some headings a sensor got more
/// than the light's full value).
#[test]
fn light_shares_follow_the_wrapped_angle_at_every_heading() {
    let (mission, model) = (mission(1, LIGHT), exact_model());
    let distance = (0.9f64.powi(2) + 0.4f64.powi(2)).sqrt();
    for step in 0..48 {
        let heading = step as f64 * 7.5;
        let mut world = World::new(&mission, &model, 1).unwrap();
        world.set_pose(0, pose(0.0, -0.4, heading));
        world.step(drive(wheels(0.0, 0.0)));
        let l = world.readings(0).light;
        // The light is straight below: at −90° in the world.
        for j in 0..8 {
            let relative = -std::f64::consts::FRAC_PI_2 - heading.to_radians() - f64::from(PROXIMITY_ANGLES_RAD[j]);
            let delta = relative.sin().atan2(relative.cos()).abs();
            assert!(
                (f64::from(l[j]) - light_response(distance, 3.0, delta)).abs() < 1e-5,
                "heading {heading}°, sensor {j}: {l:?}"
            );
        }
        assert!(l.iter().all(|&v| f64::from(v) <= (-2.0 * distance / 3.0).exp() + 1e-6), "{l:?}");
    }
}

#[test]
fn light_is_occluded_by_a_wall_when_the_robot_hugs_it() {
    let low = "[[lights]]\nposition_m = [0.0, -1.5, 0.4]\nintensity = 3.0\n";
    let (mission, model) = (mission(1, low), exact_model());
    let mut world = World::new(&mission, &model, 1).unwrap();
    // Touching the wall facing the light: the ray crosses the wall 3.6 cm out, 4.6 cm high < 8 cm.
    world.set_pose(0, pose(0.0, -1.19, 270.0));
    world.step(drive(wheels(0.0, 0.0)));
    assert!(world.readings(0).light.iter().all(|&v| v == 0.0));
    // The Study A light at 1.3 m is above the wall there.
    let study_a = common::mission(1, LIGHT);
    let mut world = World::new(&study_a, &model, 1).unwrap();
    world.set_pose(0, pose(0.0, -1.19, 270.0));
    world.step(drive(wheels(0.0, 0.0)));
    assert!(world.readings(0).light[0] > 0.5, "{:?}", world.readings(0).light);
}

const SPOTS: &str = "[[regions]]\nname = \"white\"\ndisc = { center_m = [0.5, 0.5], radius_m = 0.3 }\n[[regions]]\nname = \"black\"\ndisc = { center_m = [-0.5, 0.5], radius_m = 0.3 }\n[[floor]]\nregion = \"white\"\ncolor = \"white\"\n[[floor]]\nregion = \"black\"\ncolor = \"black\"\n";

#[test]
fn ground_sensors_read_the_floor_under_each_point() {
    let (mission, model) = (mission(1, SPOTS), exact_model());
    let mut world = World::new(&mission, &model, 1).unwrap();
    let gray = 127.0 / 255.0;
    for (x, y, heading, expected) in [
        (0.5, 0.5, 0.0, [1.0, 1.0, 1.0]),
        (-0.5, 0.5, 0.0, [0.0, 0.0, 0.0]),
        (0.0, -0.5, 0.0, [gray, gray, gray]),
        // At the white spot's left edge, facing +y: the left sensor (x − 0.009) is outside.
        (0.205, 0.47, 90.0, [gray, 1.0, 1.0]),
    ] {
        world.set_pose(0, pose(x, y, heading));
        world.step(drive(wheels(0.0, 0.0)));
        let g = world.readings(0).ground;
        assert!(g.iter().zip(expected).all(|(&a, b)| close(a, b)), "at ({x}, {y}): {g:?}");
    }
}

#[test]
fn packets_carry_range_bearing_and_the_last_steps_message() {
    let (mission, model) = (mission(2, ""), exact_model());
    let mut world = World::new(&mission, &model, 1).unwrap();
    world.set_pose(0, pose(0.0, 0.0, 90.0));
    world.set_pose(1, pose(0.3, 0.0, 0.0));
    let mut seen = Vec::new();
    for step in 0..4 {
        world.step(|i, robot| {
            if i == 0 {
                seen.push(robot.sense().unwrap().packets.clone());
            }
            // Robot 1 starts sending 85 in its second control step.
            let byte = if i == 1 && step >= 1 { 85 } else { 0 };
            robot.act(&hal::Command { broadcast: byte, ..wheels(0.0, 0.0) }).unwrap();
        });
    }
    for packets in &seen {
        assert_eq!(packets.len(), 1);
        let p = packets[0];
        assert_eq!(p.sender_id(), 1);
        assert!((f64::from(p.range_cm) - 23.0).abs() < 1e-4, "{p:?}");
        assert!((f64::from(p.bearing_rad) + std::f64::consts::FRAC_PI_2).abs() < 1e-6, "{p:?}");
    }
    // Sent in step 2, heard in step 3.
    let messages: Vec<u8> = seen.iter().map(|p| p[0].message()).collect();
    assert_eq!(messages, [0, 0, 85, 85]);
}

#[test]
fn packets_stop_at_the_senders_range_and_behind_other_robots() {
    let (mission, model) = (mission(3, ""), exact_model());
    let mut world = World::new(&mission, &model, 1).unwrap();
    let heard = |world: &mut World<'_>| {
        world.step(drive(wheels(0.0, 0.0)));
        world.readings(0).packets.iter().map(|p| p.sender_id()).collect::<Vec<_>>()
    };
    world.set_pose(0, pose(0.0, 0.0, 0.0));
    world.set_pose(1, pose(0.49, 0.0, 0.0));
    world.set_pose(2, pose(-0.8, 0.6, 0.0));
    assert_eq!(heard(&mut world), [1]);
    world.set_pose(1, pose(0.51, 0.0, 0.0));
    assert_eq!(heard(&mut world), Vec::<u8>::new());
    // Robot 2 between 0 and 1 blocks the line of sight; just off the line it does not.
    world.set_pose(1, pose(0.4, 0.0, 0.0));
    world.set_pose(2, pose(0.2, 0.02, 0.0));
    assert_eq!(heard(&mut world), [2]);
    world.set_pose(2, pose(0.2, 0.08, 0.0));
    assert_eq!(heard(&mut world), [1, 2]);
}

#[test]
fn packets_are_lost_with_the_loss_probability() {
    let mission = mission(2, "");
    let model = sim_hal::SimulationModel::design();
    let mut world = World::new(&mission, &model, 9).unwrap();
    world.set_pose(0, pose(0.0, 0.0, 0.0));
    world.set_pose(1, pose(0.2, 0.0, 0.0));
    let mut received = 0;
    let steps = 4000;
    for _ in 0..steps {
        world.step(drive(wheels(0.0, 0.0)));
        received += world.readings(0).packets.len();
    }
    let rate = received as f64 / steps as f64;
    assert!((rate - 0.2).abs() < 0.02, "delivery rate {rate}");
}

#[test]
fn a_packet_limit_caps_deliveries_per_step() {
    let text = sim_hal::model::DESIGN
        .replace("max_packets = 0", "max_packets = 2")
        .replace("loss_probability = 0.8", "loss_probability = 0.0");
    let model = sim_hal::SimulationModel::parse(&text, "limited").unwrap();
    let mission = mission(5, "");
    let mut world = World::new(&mission, &model, 2).unwrap();
    for (i, (x, y)) in [(0.0, 0.0), (0.2, 0.0), (-0.2, 0.0), (0.0, 0.2), (0.0, -0.2)].into_iter().enumerate() {
        world.set_pose(i, pose(x, y, 0.0));
    }
    let mut senders = std::collections::BTreeSet::new();
    for _ in 0..50 {
        world.step(drive(wheels(0.0, 0.0)));
        assert_eq!(world.readings(0).packets.len(), 2);
        senders.extend(world.readings(0).packets.iter().map(|p| p.sender_id()));
    }
    // Shuffled each step: every neighbour gets through sometimes.
    assert_eq!(senders.into_iter().collect::<Vec<_>>(), [1, 2, 3, 4]);
}

#[test]
fn leaving_a_sensor_out_does_not_change_the_others() {
    let mission = mission(6, LIGHT);
    let model = sim_hal::SimulationModel::design();
    let mut full = World::new(&mission, &model, 11).unwrap();
    let mut part = World::new(&mission, &model, 11).unwrap();
    part.set_sensing(hal::Sensing { light: false, ground: false, ..hal::Sensing::ALL });
    for _ in 0..200 {
        full.step(drive(wheels(0.1, 0.12)));
        part.step(drive(wheels(0.1, 0.12)));
        for i in 0..6 {
            let (a, b) = (full.readings(i), part.readings(i));
            assert_eq!((a.proximity, &a.packets), (b.proximity, &b.packets));
            assert_eq!((b.light, b.ground), ([0.0; 8], [0.0; 3]));
        }
    }
    assert!(full.readings(0).light.iter().any(|&v| v > 0.0));
}

//! Motion and contacts, against values worked out by hand.

mod common;

use common::*;
use sim_hal::World;
use sim_hal::world::{BODY_RADIUS_M, WHEEL_DISTANCE_M};

const EPS: f64 = 1e-9;

#[test]
fn a_robot_driving_straight_covers_speed_times_time() {
    let (mission, model) = (mission(1, ""), exact_model());
    let mut world = World::new(&mission, &model, 1).unwrap();
    world.set_pose(0, pose(-0.5, 0.0, 0.0));
    // The command of step k acts during step k + 1: 10 steps move the robot for 9 × 0.1 s.
    for _ in 0..10 {
        world.step(drive(wheels(0.1, 0.1)));
    }
    let p = world.poses()[0];
    let v = f64::from(0.1f32);
    assert!((p.position.x - (-0.5 + v * 0.9)).abs() < EPS, "{p:?}");
    assert!(p.position.y.abs() < EPS && p.heading.abs() < EPS);
}

#[test]
fn differential_drive_follows_the_exact_arc() {
    let (mission, model) = (mission(1, ""), exact_model());
    let mut world = World::new(&mission, &model, 1).unwrap();
    world.set_pose(0, pose(0.0, 0.0, 0.0));
    // v = 0.1 m/s, ω = 0.02 / 0.053 rad/s for one step of 0.1 s: radius v/ω.
    world.step(drive(wheels(0.09, 0.11)));
    world.step(drive(wheels(0.09, 0.11)));
    let (l, r) = (f64::from(0.09f32), f64::from(0.11f32));
    let (v, w) = ((l + r) / 2.0, (r - l) / WHEEL_DISTANCE_M);
    let (r, a) = (v / w, w * 0.1);
    let p = world.poses()[0];
    assert!((p.position.x - r * a.sin()).abs() < EPS && (p.position.y - r * (1.0 - a.cos())).abs() < EPS, "{p:?}");
    assert!((p.heading - a).abs() < EPS);
}

#[test]
fn turning_in_place_and_back_returns_to_the_heading() {
    let (mission, model) = (mission(1, ""), exact_model());
    let mut world = World::new(&mission, &model, 1).unwrap();
    world.set_pose(0, pose(0.2, -0.1, 37.0));
    // 23 turning commands act in steps 2 to 24 (the 24th step already sends the reverse).
    for _ in 0..23 {
        world.step(drive(wheels(-0.12, 0.12)));
    }
    world.step(drive(wheels(0.12, -0.12)));
    let turned = world.poses()[0].heading;
    // 23 steps at ω = 0.24 / 0.053 rad/s.
    let w = 2.0 * f64::from(0.12f32) / WHEEL_DISTANCE_M;
    let expected = (37f64.to_radians() + 23.0 * 0.1 * w).rem_euclid(std::f64::consts::TAU);
    assert!((turned - expected).abs() < 1e-9, "{turned} {expected}");
    for _ in 0..22 {
        world.step(drive(wheels(0.12, -0.12)));
    }
    world.step(drive(wheels(0.0, 0.0)));
    let p = world.poses()[0];
    assert!((p.heading - 37f64.to_radians()).abs() < 1e-9, "{p:?}");
    assert!((p.position.x - 0.2).abs() < 1e-9 && (p.position.y + 0.1).abs() < 1e-9);
}

/// Distance from the robot's centre to the arena's inner wall faces.
fn clearance(x: f64, y: f64) -> f64 {
    let inner = sim_hal::mission::DODECAGON_APOTHEM_M - sim_hal::mission::WALL_THICKNESS_M / 2.0;
    (0..12)
        .map(|k| {
            let a = k as f64 * std::f64::consts::PI / 6.0;
            inner - (a.cos() * x + a.sin() * y)
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn a_robot_driving_into_a_wall_stops_there_and_never_crosses() {
    let (mission, model) = (mission(1, ""), exact_model());
    for heading in [0.0, 15.0, 45.0, 90.0, 200.0] {
        let mut world = World::new(&mission, &model, 1).unwrap();
        world.set_pose(0, pose(0.0, 0.0, heading));
        let mut touched = false;
        for _ in 0..300 {
            world.step(drive(wheels(0.12, 0.12)));
            let p = world.poses()[0].position;
            let c = clearance(p.x, p.y);
            assert!(c >= BODY_RADIUS_M - 1e-9, "heading {heading}: clearance {c} at {p:?}");
            touched |= c < BODY_RADIUS_M + 1e-6;
        }
        assert!(touched, "heading {heading}: never reached the wall");
    }
}

#[test]
fn a_robot_at_an_angle_to_a_wall_slides_along_it() {
    let (mission, model) = (mission(1, ""), exact_model());
    let mut world = World::new(&mission, &model, 1).unwrap();
    // Face 0's normal is +x: drive at 45° toward it.
    world.set_pose(0, pose(1.1, 0.0, 45.0));
    for _ in 0..20 {
        world.step(drive(wheels(0.12, 0.12)));
    }
    let p = world.poses()[0].position;
    assert!((clearance(p.x, p.y) - BODY_RADIUS_M).abs() < 1e-6);
    assert!(p.y > 0.1, "should have slid up along the wall: {p:?}");
}

#[test]
fn two_robots_driving_into_each_other_never_overlap() {
    let (mission, model) = (mission(2, ""), exact_model());
    let mut world = World::new(&mission, &model, 1).unwrap();
    world.set_pose(0, pose(-0.3, 0.0, 0.0));
    world.set_pose(1, pose(0.3, 0.01, 180.0));
    for _ in 0..100 {
        world.step(drive(wheels(0.12, 0.12)));
        let [a, b] = [world.poses()[0].position, world.poses()[1].position];
        assert!((a - b).norm() >= 2.0 * BODY_RADIUS_M - 1e-9, "{a:?} {b:?}");
    }
}

#[test]
fn robots_faster_than_a_step_of_12_mm_still_never_overlap() {
    // Regression (a reviewer's find): under a wheel noise the model files allow (up to 10),
    // robots move many times a step's 12 mm, and a pair that met within one step was never
    // listed for separation: the two robots below drove into each other.
    // They start 15 cm apart, 2 cm beyond the distance that lists a pair under the built-in
    // models, and face each other.
    let mission = mission(2, "");
    let mut model = sim_hal::SimulationModel::design();
    model.wheels.noise_std_dev = 10.0;
    for seed in 1..=100 {
        let mut world = World::new(&mission, &model, seed).unwrap();
        world.set_pose(0, pose(-0.075, 0.0, 0.0));
        world.set_pose(1, pose(0.075, 0.0, 180.0));
        for _ in 0..3 {
            world.step(drive(wheels(0.12, 0.12)));
            let [a, b] = [world.poses()[0].position, world.poses()[1].position];
            assert!((a - b).norm() >= 2.0 * BODY_RADIUS_M - 1e-9, "seed {seed}: {a:?} {b:?}");
        }
    }
}

#[test]
fn a_crowded_swarm_keeps_bodies_apart_and_inside() {
    // 20 noisy robots turning and driving for two minutes: no pair overlaps by more than a
    // millimetre, nobody leaves the arena.
    let mission = mission(20, "");
    let model = sim_hal::SimulationModel::design();
    let mut world = World::new(&mission, &model, 7).unwrap();
    let mut worst = 0.0f64;
    while !world.is_done() {
        let t = world.steps_done();
        world.step(|i, robot| {
            use hal::Robot;
            let turn = if (t / 30 + i as u32).is_multiple_of(3) { 0.06 } else { 0.12 };
            robot.act(&wheels(0.12, turn)).unwrap();
        });
        let poses = world.poses();
        for i in 0..poses.len() {
            let p = poses[i].position;
            assert!(clearance(p.x, p.y) >= BODY_RADIUS_M - 1e-9);
            for q in &poses[i + 1..] {
                worst = worst.max(2.0 * BODY_RADIUS_M - (p - q.position).norm());
            }
        }
    }
    assert!(worst < 1e-3, "worst overlap {worst} m");
}

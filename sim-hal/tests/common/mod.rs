//! Helpers shared by the scenario tests: noise-free models, small missions, scripted robots.
#![allow(dead_code, unreachable_pub)]

use hal::{Command, Readings, Robot};
use nalgebra::Vector2;
use sim_hal::world::Pose;
use sim_hal::{Mission, SimRobot, SimulationModel};

/// The design model without any noise or loss.
pub fn exact_model() -> SimulationModel {
    let text = sim_hal::model::DESIGN
        .replace("noise_std_dev = 0.05", "noise_std_dev = 0.0")
        .replace("noise_level = 0.05", "noise_level = 0.0")
        .replace("noise_level = 0.002", "noise_level = 0.0")
        .replace("loss_probability = 0.8", "loss_probability = 0.0");
    SimulationModel::parse(&text, "exact model").unwrap()
}

/// A mission of `robots` robots in the reference arena with `extra` TOML appended (regions,
/// floor, lights...), objective: in-region on a tiny disc by a wall (no test here scores).
pub fn mission(robots: usize, extra: &str) -> Mission {
    let text = format!(
        "name = \"test\"\nrobots = {robots}\nduration_s = 120\n[arena]\nkind = \"dodecagon\"\n[start]\nx_m = [-0.8, 0.8]\ny_m = [-0.8, 0.8]\n{extra}\n"
    );
    let text = if text.contains("[objective]") {
        text
    } else {
        format!(
            "{text}\n[[regions]]\nname = \"nowhere\"\ndisc = {{ center_m = [1.2, 0.0], radius_m = 0.001 }}\n[objective]\nkind = \"in-region\"\nconstant = 0\ntarget = \"nowhere\"\n"
        )
    };
    Mission::parse(&text, "test mission", sim_hal::mission::Variant::Paper).unwrap()
}

pub fn pose(x: f64, y: f64, heading_deg: f64) -> Pose {
    Pose { position: Vector2::new(x, y), heading: heading_deg.to_radians().rem_euclid(std::f64::consts::TAU) }
}

/// Sends `command` from every robot.
pub fn drive(command: Command) -> impl FnMut(usize, &mut SimRobot<'_>) {
    move |_, robot| robot.act(&command).unwrap()
}

pub fn wheels(left: f32, right: f32) -> Command {
    Command { left_m_s: left, right_m_s: right, broadcast: 0 }
}

/// The readings robot `i` sees in the next step.
pub fn read(robot: &mut SimRobot<'_>) -> Readings {
    robot.sense().unwrap().clone()
}

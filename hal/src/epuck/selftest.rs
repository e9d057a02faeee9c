//! The technician's self-test of a real e-puck: every sensor read and printed, each message
//! colour shown on the LEDs, each wheel turned.

use std::io::Write;

use super::{EpuckRobot, Error, I2c};
use crate::{Command, Robot};

/// The operation of an [`Error::Serial`] that is the self-test's own output failing (a closed
/// pipe), not the serial link.
pub const PRINTING: &str = "printing the self-test";

/// Checks a robot for a technician: reads every sensor for a second and prints raw and
/// calibrated values and the packets heard, shows each message colour on the LEDs, then spins
/// the left wheel, the right wheel, and both backwards, one second each, saying what it does.
pub fn selftest<S, B>(robot: &mut EpuckRobot<S, B>, out: &mut dyn Write) -> Result<(), Error>
where
    S: std::io::Read + std::io::Write,
    B: I2c,
{
    let period = crate::CONTROL_PERIOD;
    // A signal (Ctrl-C) ends the test at the next step, with the wheels stopped.
    let step = |robot: &mut EpuckRobot<S, B>, command: &Command| -> Result<crate::Readings, Error> {
        if (robot.settings.stopped)() {
            robot.halt()?;
            return Err(Error::Stopped { during: "running the self-test (wheels stopped)" });
        }
        let readings = robot.sense()?.clone();
        robot.act(command)?;
        std::thread::sleep(period);
        Ok(readings)
    };
    let mut sums = (crate::Readings::default(), [0f64; 8], [0f64; 8], [0f64; 3]);
    let mut heard: std::collections::BTreeMap<u8, (u32, f64, f64)> = Default::default();
    const SAMPLES: usize = 10;
    for _ in 0..SAMPLES {
        let r = step(robot, &Command::STOP)?;
        let raw = robot.raw();
        for i in 0..8 {
            sums.0.proximity[i] += r.proximity[i] / SAMPLES as f32;
            sums.0.light[i] += r.light[i] / SAMPLES as f32;
            sums.1[i] += f64::from(raw.frame.proximity[i]) / SAMPLES as f64;
            sums.2[i] += f64::from(raw.frame.light[i]) / SAMPLES as f64;
        }
        for i in 0..3 {
            sums.0.ground[i] += r.ground[i] / SAMPLES as f32;
            sums.3[i] += f64::from(raw.ground[i]) / SAMPLES as f64;
        }
        for p in &r.packets {
            let e = heard.entry(p.sender_id()).or_default();
            *e = (e.0 + 1, e.1 + f64::from(p.range_cm), e.2 + f64::from(p.bearing_rad));
        }
    }
    let list = |v: &[f32]| v.iter().map(|x| format!("{x:.3}")).collect::<Vec<_>>().join(" ");
    let raw_list = |v: &[f64]| v.iter().map(|x| format!("{x:.0}")).collect::<Vec<_>>().join(" ");
    let io = |e: std::io::Error| Error::Serial { operation: PRINTING, source: e };
    writeln!(out, "robot {}: battery {}", robot.id(), if robot.battery_low() { "LOW" } else { "ok" }).map_err(io)?;
    writeln!(out, "proximity raw (base order IR0..IR7): {}", raw_list(&sums.1)).map_err(io)?;
    writeln!(out, "proximity (readings 0..7, front left, counter-clockwise): {}", list(&sums.0.proximity))
        .map_err(io)?;
    writeln!(out, "light raw (base order IR0..IR7): {}", raw_list(&sums.2)).map_err(io)?;
    writeln!(out, "light (readings 0..7): {}", list(&sums.0.light)).map_err(io)?;
    if robot.has_boards() {
        writeln!(out, "ground raw (left centre right): {}", raw_list(&sums.3)).map_err(io)?;
        writeln!(out, "ground (0 black, 1 white): {}", list(&sums.0.ground)).map_err(io)?;
        if heard.is_empty() {
            writeln!(out, "range-and-bearing: no packets in 1 s (no robot in range, or the board is silent)")
                .map_err(io)?;
        }
        for (id, (n, range, bearing)) in &heard {
            let n_f = f64::from(*n);
            writeln!(
                out,
                "range-and-bearing: robot {id}: {n} packets, mean range {:.1} cm, mean bearing {:.0}°",
                range / n_f,
                (bearing / n_f).to_degrees()
            )
            .map_err(io)?;
        }
        for (byte, colour) in [(85u8, "green"), (160, "blue"), (170, "red")] {
            writeln!(out, "LEDs: {colour} (broadcasting byte {byte}) for 0.5 s").map_err(io)?;
            for _ in 0..5 {
                step(robot, &Command { broadcast: byte, ..Command::STOP })?;
            }
        }
    } else {
        writeln!(
            out,
            "ground, range-and-bearing, LEDs: not tested (no I2C bus: --i2c none, a bare e-puck without its extension boards)"
        )
        .map_err(io)?;
    }
    let speed = 0.05;
    for (what, left, right) in [
        ("left wheel forward", speed, 0.0),
        ("right wheel forward", 0.0, speed),
        ("both wheels backward", -speed, -speed),
    ] {
        writeln!(out, "wheels: {what} at 5 cm/s for 1 s").map_err(io)?;
        for _ in 0..10 {
            step(robot, &Command { left_m_s: left, right_m_s: right, broadcast: 0 })?;
        }
    }
    step(robot, &Command::STOP)?;
    writeln!(out, "self-test done: wheels stopped").map_err(io)?;
    Ok(())
}

//! The real e-puck: its transports, its calibration, the technician's self-test, and stopping a
//! base that a killed run left turning. Linux only (the Overo's serial port and I2C bus).

use crate::cli::{BoardArgs, Failure, failed};

#[cfg(target_os = "linux")]
pub(crate) use self::linux::{selftest, start, stop_wheels};

#[cfg(target_os = "linux")]
mod linux {
    use std::path::PathBuf;
    use std::time::Duration;

    use fsm_format::Controller;
    use hal::epuck::calibration::Calibration;
    use hal::epuck::linux::{I2C_BUS, I2cdev, SERIAL_PORT, TTYPort, open_i2c, open_serial};
    use hal::epuck::{EpuckRobot, Settings};
    use hal::host::{hostname, id_from_hostname};

    use super::*;
    use crate::cli::usage;

    /// Opens the transports, reads the calibration and wakes the base up.
    pub(crate) fn start(
        a: &BoardArgs,
        id: u8,
        controller: Option<&Controller>,
    ) -> Result<EpuckRobot<TTYPort, I2cdev>, Failure> {
        let dir = a.calibration.clone().unwrap_or_else(|| {
            PathBuf::from(std::env::var_os("HOME").unwrap_or_else(|| "/home/root".into())).join("gianduja/calibration")
        });
        let calibration = if dir.is_dir() {
            let (calibration, missing) = Calibration::load(&dir).map_err(|e| failed(e.to_string()))?;
            if !missing.is_empty() {
                tracing::warn!(
                    "{} has no {}: those sensors use uncalibrated defaults (docs/robot.md)",
                    hal::host::shown(&dir),
                    missing.join(", ")
                );
            }
            calibration
        } else if dir.exists() {
            // A file where the directory should be is a mistake, not a robot left uncalibrated
            // (which `gianduja swarm start`, naming every robot's directory, must allow).
            return Err(failed(format!("calibration directory {}: not a directory", hal::host::shown(&dir))));
        } else {
            tracing::warn!(
                "no calibration directory {}: every sensor uses uncalibrated defaults (docs/robot.md)",
                hal::host::shown(&dir)
            );
            Calibration::default()
        };
        let serial_path = a.serial.as_deref().unwrap_or(SERIAL_PORT);
        let serial = open_serial(serial_path).map_err(|e| failed(e.to_string()))?;
        let bus = match a.i2c.as_deref().unwrap_or(I2C_BUS) {
            "none" => {
                if let Some(c) = controller {
                    refuse_without_boards(c)?;
                }
                None
            }
            path => Some(open_i2c(path).map_err(|e| failed(e.to_string()))?),
        };
        EpuckRobot::start(serial, bus, calibration, settings(id, a.serial_wait))
            .map_err(|e| failed(format!("robot {id}: {e} (on {serial_path})")))
    }

    /// A bare e-puck (no I2C bus) cannot run a controller that needs the boards: say which
    /// board and why.
    fn refuse_without_boards(c: &Controller) -> Result<(), Failure> {
        let needs = runtime::sensing(c);
        // (A network senses everything, so `needs` already refuses it.)
        let broadcasts = c.pfsm().is_some_and(|p| p.states.iter().any(|s| s.behaviour.broadcast() > 0));
        let mut reasons = Vec::new();
        if needs.ground {
            reasons.push("reads the ground sensors");
        }
        if needs.packets {
            reasons.push("listens to the range-and-bearing board");
        }
        if broadcasts {
            reasons.push("broadcasts messages on the range-and-bearing board");
        }
        if reasons.is_empty() {
            return Ok(());
        }
        Err(usage(format!(
            "--i2c none: this controller {}, which is on the I2C bus (give the bus, e.g. --i2c {I2C_BUS})",
            reasons.join(" and ")
        )))
    }

    /// `epuck-runtime selftest`.
    pub(crate) fn selftest(a: &BoardArgs) -> Result<(), Failure> {
        crate::signals::install().map_err(failed)?;
        let id = a.id.or_else(|| hostname().and_then(|h| id_from_hostname(&h))).unwrap_or(0);
        let mut robot = start(a, id, None)?;
        // Each line as it happens ("wheels: left wheel forward ..."), not all at the end.
        match hal::epuck::selftest::selftest(&mut robot, &mut std::io::stdout()) {
            Ok(()) => Ok(()),
            // A closed stdout (`| head`, a dropped ssh session): quietly, as `out` ends.
            Err(hal::epuck::Error::Serial { operation: hal::epuck::selftest::PRINTING, source })
                if source.kind() == std::io::ErrorKind::BrokenPipe =>
            {
                Err(Failure { code: 141, message: String::new() })
            }
            // Ctrl-C: the test ends with its wheels stopped, as a run stopped by a signal does.
            Err(e @ hal::epuck::Error::Stopped { .. }) => crate::out(&format!("self-test: {e}\n")),
            Err(e) => Err(failed(format!("self-test: {e}"))),
        }
    }

    /// The link's settings for robot `id`, with `--serial-wait` if given.
    fn settings(id: u8, serial_wait: Option<Duration>) -> Settings {
        let defaults = Settings::default();
        Settings {
            id,
            probe_wait: serial_wait.unwrap_or(defaults.probe_wait),
            stopped: || crate::signals::STOP.load(std::sync::atomic::Ordering::SeqCst),
            ..defaults
        }
    }

    /// `epuck-runtime stop-wheels`: the base stopped and reset, whatever a killed run left.
    pub(crate) fn stop_wheels(serial: Option<&str>, serial_wait: Option<Duration>) -> Result<(), Failure> {
        let path = serial.unwrap_or(SERIAL_PORT);
        let port = open_serial(path).map_err(|e| failed(e.to_string()))?;
        hal::epuck::stop_wheels(port, settings(0, serial_wait))
            .map_err(|e| failed(format!("cannot stop the wheels on {path}: {e}")))?;
        crate::out(&format!("wheels stopped, base reset (on {path})\n"))
    }
}

/// Without Linux there is no serial port or I2C bus to drive.
#[cfg(not(target_os = "linux"))]
mod elsewhere {
    use super::*;

    pub(crate) fn start(
        _: &BoardArgs,
        _: u8,
        _: Option<&fsm_format::Controller>,
    ) -> Result<hal::null::NullRobot, Failure> {
        Err(failed("the epuck backend needs Linux (the Overo's serial port and I2C bus)"))
    }

    pub(crate) fn selftest(_: &BoardArgs) -> Result<(), Failure> {
        Err(failed("selftest needs Linux (the Overo's serial port and I2C bus)"))
    }

    pub(crate) fn stop_wheels(_: Option<&str>, _: Option<std::time::Duration>) -> Result<(), Failure> {
        Err(failed("stop-wheels needs Linux (the Overo's serial port)"))
    }
}

#[cfg(not(target_os = "linux"))]
pub(crate) use self::elsewhere::{selftest, start, stop_wheels};

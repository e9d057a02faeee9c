//! The real e-puck (feature `epuck`): the dsPIC base over the serial port, the ground sensor,
//! range-and-bearing and RGB LED boards over I2C, and per-robot calibration, behind the
//! [`Robot`] trait.
//!
//! [`EpuckRobot`] is generic over its transports, a serial link (`Read + Write`) and an I2C bus
//! ([`embedded_hal::i2c::I2c`]): on the Overo they are `/dev/ttyS0` and `/dev/i2c-3`
//! ([`linux`]); in tests, byte-exact emulators.
//!
//! # A control step
//! [`Robot::sense`] reads the sensor frame the base sent after the previous actuator frame
//! (waiting at most [`Settings::frame_timeout`]), then the ground module, then up to
//! `packets_per_step` packets from the range-and-bearing board. [`Robot::act`] shows the message
//! on the RGB LEDs, queues the payload `[id, message, 0, 0]` `sends_per_step` times on the
//! range-and-bearing board, and writes the actuator frame last; the base answers it with the
//! next sensor frame.
//!
//! # Failures
//! A frame that does not arrive in time, a short frame, a frame with impossible values, or an
//! I2C transaction that fails [`Settings::i2c_attempts`] times is an [`Error`]; the caller stops
//! the robot (the run loop sends [`crate::Command::STOP`]) and gives up. The actuator frame is
//! written even when the I2C part of [`Robot::act`] failed, so a stop command always reaches the
//! wheels. Dropping the robot sends the base the reset frame: wheels stopped, LEDs off, the base
//! back to waiting for a wake-up byte (so the next run starts without a power cycle).
//!
//! # Layout
//! - [`base`]: the serial frames and the wheel conversion.
//! - [`boards`]: the I2C boards' registers and transactions.
//! - [`calibration`]: raw values to readings, per robot, from TOML files.
//! - [`linux`]: opening the Overo's serial port and I2C bus.
//! - [`selftest`]: the technician's check of every sensor, the LEDs and each wheel;
//!   [`stop_wheels`]: stop a base that a killed process left turning.

pub mod base;
pub mod boards;
pub mod calibration;
#[cfg(target_os = "linux")]
pub mod linux;
pub mod selftest;

use std::io::{Read, Write};
use std::time::{Duration, Instant};

pub use embedded_hal::i2c::I2c;

use crate::{Command, RabPacket, Readings, Robot};
use base::{ACTUATOR_FRAME_LEN, ActuatorFrame, Garbled, SENSOR_FRAME_LEN, SensorFrame};
use boards::{Board, Device, I2cFailure};
use calibration::Calibration;

/// How a robot talks to its boards.
#[derive(Debug, Clone, Copy)]
pub struct Settings {
    /// The robot id sent in payload byte 0.
    pub id: u8,
    /// While starting, how long to wait for an answer after each byte sent to the base (see
    /// [`EpuckRobot::start`]); the base answers within milliseconds.
    pub probe_wait: Duration,
    /// Longest wait for a sensor frame during the run. The base sends it right after our
    /// actuator frame, so it is normally waiting already when we read it.
    pub frame_timeout: Duration,
    /// Attempts per I2C transaction (argos3-epuck tries 10 times, without noticing failures).
    pub i2c_attempts: u32,
    /// Show the message on the RGB LEDs.
    pub leds: bool,
    /// Whether the process has been asked to stop (a signal): waking the base up, which can
    /// take seconds, gives up between bytes when it says so.
    pub stopped: fn() -> bool,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            id: 0,
            probe_wait: Duration::from_millis(100),
            frame_timeout: Duration::from_millis(300),
            i2c_attempts: 3,
            leds: true,
            stopped: || false,
        }
    }
}

/// Why the real robot cannot go on.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The serial port failed.
    #[error("serial link to the dsPIC base: {operation}: {source}")]
    Serial {
        /// What was being done.
        operation: &'static str,
        /// The system's error.
        source: std::io::Error,
    },
    /// A sensor frame did not arrive, or only part of it, in time.
    #[error(
        "the dsPIC base sent {got} of {expected} bytes of its sensor frame in {} ms: the serial link stalled",
        waited.as_millis()
    )]
    Stalled {
        /// Bytes received.
        got: usize,
        /// Bytes expected.
        expected: usize,
        /// How long we waited.
        waited: Duration,
    },
    /// The base never answered the wake-up.
    #[error(
        "the dsPIC base does not answer: no sensor frame after {} bytes in {:.1} s, enough to wake \
         it and to complete any frame it was waiting for. Is the robot switched on (its LEDs blink \
         while the base waits), and is the serial port the base's?",
        ACTUATOR_FRAME_LEN,
        waited.as_secs_f64()
    )]
    NoBase {
        /// How long we waited in all.
        waited: Duration,
    },
    /// Asked to stop (a signal) while waking the base up, or during the self-test.
    #[error("stopped by a signal while {during}")]
    Stopped {
        /// What was being done.
        during: &'static str,
    },
    /// The serial port never fell quiet before the wake-up: the base sends nothing unasked, so
    /// another device, or line noise, is talking.
    #[error(
        "the serial port kept sending for {:.1} s without a quiet {} ms before the base was woken up: \
         is it the dsPIC base's port (--serial), and is its cable sound?",
        waited.as_secs_f64(),
        DRAIN_QUIET.as_millis()
    )]
    Noisy {
        /// How long we listened.
        waited: Duration,
    },
    /// A sensor frame with impossible values.
    #[error("garbled sensor frame from the dsPIC base: {0} (corrupted bytes, or the link is out of step)")]
    Garbled(Garbled),
    /// An I2C board failed.
    #[error(transparent)]
    I2c(#[from] I2cFailure),
}

/// The raw values of the last step, before calibration (for the self-test and calibration).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Raw {
    /// The base's sensor frame.
    pub frame: SensorFrame,
    /// The ground module's values, left, centre, right.
    pub ground: [u16; 3],
}

/// A real e-puck.
#[derive(Debug)]
pub struct EpuckRobot<S: Read + Write, B: I2c> {
    serial: S,
    /// `None` on a bare e-puck without the extension boards.
    bus: Option<B>,
    calibration: Calibration,
    settings: Settings,
    ground: Device,
    rab: Device,
    leds: Device,
    /// The first frame, read while starting, for the first `sense`.
    pending: Option<SensorFrame>,
    raw: Raw,
    readings: Readings,
    /// The message byte the LEDs show.
    shown: Option<u8>,
}

impl<S: Read + Write, B: I2c> EpuckRobot<S, B> {
    /// Wakes the base up, receives its first sensor frame and sets the range-and-bearing board
    /// up.
    ///
    /// The base may be waiting for its wake-up byte (the normal case: its last run ended with
    /// the reset frame), in the middle of the 4 configuration bytes, or anywhere in an actuator
    /// frame (its last process was killed). Whatever the case, it answers with a sensor frame as
    /// soon as it has what it waits for, and the link is in step exactly then. So the robot
    /// sends zero bytes one at a time (a zero is a valid wake-up byte, configuration byte and
    /// actuator byte), waits [`Settings::probe_wait`] after each, and stops at the first answer:
    /// 5 bytes for a waiting base, at most 12 for one in a frame (which then gets zero wheel
    /// speeds for the bytes it still needed).
    ///
    /// Without a `bus` (a bare e-puck), the ground readings are 0 and no packet is received or
    /// sent.
    pub fn start(serial: S, bus: Option<B>, calibration: Calibration, settings: Settings) -> Result<Self, Error> {
        let attempts = settings.i2c_attempts;
        let mut robot = EpuckRobot {
            serial,
            bus,
            calibration,
            settings,
            ground: Device::new(Board::Ground, attempts),
            rab: Device::new(Board::RangeAndBearing, attempts),
            leds: Device::new(Board::Leds, attempts),
            pending: None,
            raw: Raw::default(),
            readings: Readings::default(),
            shown: None,
        };
        robot.discard_input()?;
        let first = robot.wake_up()?;
        // The wake-up's answer is the first reading: the battery flag says something from now.
        robot.raw.frame = first;
        robot.pending = Some(first);
        if let Some(bus) = &mut robot.bus {
            boards::init_rab(bus, &robot.rab, robot.calibration.range_and_bearing.tx_power, || {
                std::thread::sleep(Duration::from_millis(20))
            })?;
            if robot.settings.leds {
                boards::set_leds(bus, &robot.leds, [[0; 3]; 3])?;
                robot.shown = Some(0);
            }
        }
        Ok(robot)
    }

    /// Whether the extension boards (ground sensors, range-and-bearing, LEDs) are on an I2C
    /// bus: false for a bare e-puck (`--i2c none`).
    pub fn has_boards(&self) -> bool {
        self.bus.is_some()
    }

    /// The calibration in use.
    pub fn calibration(&self) -> &Calibration {
        &self.calibration
    }

    /// The raw values behind the last readings.
    pub fn raw(&self) -> &Raw {
        &self.raw
    }

    /// Sends zero bytes one at a time until the base answers (see [`EpuckRobot::start`]).
    fn wake_up(&mut self) -> Result<SensorFrame, Error> {
        let started = Instant::now();
        for _ in 0..ACTUATOR_FRAME_LEN {
            if (self.settings.stopped)() {
                return Err(Error::Stopped { during: "waking the base up" });
            }
            self.write_all(&[0], "waking the base up")?;
            match self.read_frame(self.settings.probe_wait) {
                Ok(frame) => return Ok(frame),
                // Nothing yet: the base wants another byte.
                Err(Error::Stalled { got: 0, .. }) => {}
                // An answer that began but did not finish in time is a stall like any other.
                Err(e) => return Err(e),
            }
        }
        Err(Error::NoBase { waited: started.elapsed() })
    }

    fn write_all(&mut self, bytes: &[u8], operation: &'static str) -> Result<(), Error> {
        self.serial
            .write_all(bytes)
            .and_then(|()| self.serial.flush())
            .map_err(|source| Error::Serial { operation, source })
    }

    fn write_frame(&mut self, frame: &ActuatorFrame) -> Result<(), Error> {
        self.write_all(&frame.encode(), "sending an actuator frame")
    }

    /// Reads and drops whatever is waiting (a previous process's last frame) until the port has
    /// been quiet for [`DRAIN_QUIET`]; gives up after [`DRAIN_LIMIT`] of input, or at a signal.
    fn discard_input(&mut self) -> Result<(), Error> {
        let mut buf = [0u8; 256];
        let started = Instant::now();
        let mut last = started;
        while last.elapsed() < DRAIN_QUIET {
            if (self.settings.stopped)() {
                return Err(Error::Stopped { during: "waking the base up" });
            }
            if started.elapsed() >= DRAIN_LIMIT {
                return Err(Error::Noisy { waited: started.elapsed() });
            }
            match self.serial.read(&mut buf) {
                Ok(0) => std::thread::sleep(Duration::from_millis(1)),
                Ok(_) => last = Instant::now(),
                Err(e) if transient(&e) => {}
                Err(source) => return Err(Error::Serial { operation: "draining old input", source }),
            }
        }
        Ok(())
    }

    /// Reads one sensor frame within `timeout` and checks it.
    fn read_frame(&mut self, timeout: Duration) -> Result<SensorFrame, Error> {
        let mut buf = [0u8; SENSOR_FRAME_LEN];
        let start = Instant::now();
        let mut got = 0;
        while got < SENSOR_FRAME_LEN {
            match self.serial.read(&mut buf[got..]) {
                Ok(0) => std::thread::sleep(Duration::from_millis(1)),
                Ok(n) => got += n,
                Err(e) if transient(&e) => {}
                Err(source) => return Err(Error::Serial { operation: "reading a sensor frame", source }),
            }
            if got < SENSOR_FRAME_LEN && start.elapsed() >= timeout {
                return Err(Error::Stalled { got, expected: SENSOR_FRAME_LEN, waited: start.elapsed() });
            }
        }
        let frame = SensorFrame::decode(&buf);
        frame.check().map_err(Error::Garbled)?;
        Ok(frame)
    }

    fn packet(&self, raw: &boards::RawPacket) -> RabPacket {
        RabPacket {
            payload: raw.payload,
            range_cm: self.calibration.range_cm(raw.range),
            bearing_rad: self.calibration.bearing_rad(raw.bearing),
        }
    }

    fn show_and_send(&mut self, broadcast: u8) -> Result<(), Error> {
        let Some(bus) = &mut self.bus else { return Ok(()) };
        if self.settings.leds && self.shown != Some(broadcast) {
            boards::set_leds(bus, &self.leds, [boards::message_colour(broadcast); 3])?;
            self.shown = Some(broadcast);
        }
        for _ in 0..self.calibration.range_and_bearing.sends_per_step {
            boards::send_rab(bus, &self.rab, [self.settings.id, broadcast, 0, 0])?;
        }
        Ok(())
    }
}

/// How long the serial port must stay quiet before the base is woken up: what it sent to a
/// killed process has arrived by then.
const DRAIN_QUIET: Duration = Duration::from_millis(50);

/// The longest the wake-up listens for the port to fall quiet: a base sends one frame per frame
/// it is sent, so input for longer is not the base's.
const DRAIN_LIMIT: Duration = Duration::from_secs(2);

/// Read errors that only mean "nothing yet".
fn transient(e: &std::io::Error) -> bool {
    matches!(e.kind(), std::io::ErrorKind::TimedOut | std::io::ErrorKind::WouldBlock | std::io::ErrorKind::Interrupted)
}

impl<S: Read + Write, B: I2c> Robot for EpuckRobot<S, B> {
    type Error = Error;

    fn id(&self) -> u8 {
        self.settings.id
    }

    fn sense(&mut self) -> Result<&Readings, Error> {
        let frame = match self.pending.take() {
            Some(frame) => frame,
            None => self.read_frame(self.settings.frame_timeout)?,
        };
        let (ground, ground_levels, raw_packets) = match &mut self.bus {
            Some(bus) => {
                let max = usize::from(self.calibration.range_and_bearing.packets_per_step);
                let ground = boards::read_ground(bus, &self.ground)?;
                let packets = boards::receive_rab(bus, &self.rab, max)?;
                (ground, self.calibration.ground(&ground), packets)
            }
            None => ([0; 3], [0.0; 3], Vec::new()),
        };
        let packets = raw_packets.iter().map(|p| self.packet(p)).collect();
        self.raw = Raw { frame, ground };
        self.readings = Readings {
            proximity: self.calibration.proximity(&frame.proximity),
            light: self.calibration.light(&frame.light),
            ground: ground_levels,
            packets,
        };
        Ok(&self.readings)
    }

    fn act(&mut self, command: &Command) -> Result<(), Error> {
        let command = command.clamped();
        // The step's messages go out before its frame, which ends the step for the base; the
        // frame goes out whatever the boards did. (The stop that ends a run does not wait on
        // the boards: see `halt`.)
        let boards = self.show_and_send(command.broadcast);
        self.write_frame(&ActuatorFrame::wheels(command.left_m_s, command.right_m_s))?;
        boards
    }

    fn battery_low(&self) -> bool {
        self.raw.frame.battery_ok == 0
    }

    fn halt(&mut self) -> Result<(), Error> {
        // The wheels alone, so that a stuck I2C bus (each transfer waits for the kernel's
        // timeout) does not delay them; the boards (LEDs off) are left to the reset at the end.
        self.write_frame(&ActuatorFrame::wheels(0.0, 0.0))
    }
}

/// Stops a base that a killed process left turning (the dsPIC keeps the last wheel speeds
/// until told otherwise): wakes it up wherever it is in its protocol, sends it a stop, then the
/// reset frame. Touches no I2C board.
pub fn stop_wheels<S: Read + Write>(serial: S, settings: Settings) -> Result<(), Error> {
    // No bus: the boards are left as they are; the type of the absent bus is any I2C bus.
    let mut robot: EpuckRobot<S, NoBus> =
        EpuckRobot::start(serial, None, calibration::Calibration::default(), Settings { leds: false, ..settings })?;
    robot.act(&crate::Command::STOP)?;
    Ok(())
    // Dropping the robot sends the reset frame.
}

/// The I2C bus of a robot without one.
#[derive(Debug)]
pub enum NoBus {}

impl embedded_hal::i2c::ErrorType for NoBus {
    type Error = core::convert::Infallible;
}

impl I2c for NoBus {
    fn transaction(&mut self, _: u8, _: &mut [embedded_hal::i2c::Operation<'_>]) -> Result<(), Self::Error> {
        match *self {}
    }
}

impl<S: Read + Write, B: I2c> Drop for EpuckRobot<S, B> {
    fn drop(&mut self) {
        // Best effort: the link may be what failed.
        let _ = self.write_frame(&ActuatorFrame::RESET);
        if let Some(bus) = &mut self.bus
            && self.settings.leds
        {
            let _ = boards::set_leds(bus, &self.leds, [[0; 3]; 3]);
        }
    }
}

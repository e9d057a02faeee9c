//! The boundary between a controller and an e-puck, simulated or real.
//!
//! Everything that crosses it is plain data: [`Readings`] come in, a [`Command`] goes out, once
//! per control step, through one [`Robot`] trait. The same controller code runs against the
//! simulator (`sim-hal`) and the real robot, so this crate fixes the contract both honour:
//! units, ranges, frames and timing.
//!
//! # Frames and units
//! The robot frame has x forward, y to the left (toward the left wheel), angles counter-clockwise
//! from the front, in radians. Wheel speeds are linear speeds of the wheel rims in m/s. The
//! range-and-bearing board reports ranges in centimetres, edge to edge (centre distance minus the
//! two body radii), as the e-puck and the ARGoS model do.
//!
//! # Timing
//! One control step every [`CONTROL_PERIOD`] (100 ms, 10 steps/s). In a step the caller first
//! calls [`Robot::sense`], which returns what the robot perceived since the previous command took
//! effect, then [`Robot::act`], whose command holds until the next `act`. A message broadcast by
//! one robot in step k is received by its neighbours in step k + 1.
//!
//! # Layout
//! - [`Readings`], [`RabPacket`], [`Command`]: the data that crosses the boundary.
//! - [`Robot`]: the trait every back end implements.
//! - [`sensors`]: the fixed sensor layout (the angles the e-puck reports).
//! - [`rng`]: the seeded generator every random draw comes from, and how seeds are derived.
//! - [`limits`]: numbers from users, checked where they are read.
//! - [`host`]: the machine: hostname, the robot id it gives, Unix time; bounded file reads; text
//!   made safe for a terminal.
//! - [`null`]: a robot without hardware, for dry runs.
//! - `lockstep` (feature `lockstep`): the wire protocol between the simulator and robot processes.
//! - `epuck` (feature `epuck`): the real robot's boards, calibration and Linux transports.

#[cfg(feature = "epuck")]
pub mod epuck;
pub mod host;
pub mod limits;
#[cfg(feature = "lockstep")]
pub mod lockstep;
pub mod null;
pub mod rng;
pub mod sensors;

use std::time::Duration;

/// Period of the control loop: 100 ms, as on the e-puck and in the reference experiments.
pub const CONTROL_PERIOD: Duration = Duration::from_millis(100);

/// Control steps per second of simulated or real time (10).
pub const STEPS_PER_SECOND: u32 = (1000 / CONTROL_PERIOD.as_millis()) as u32;
const _: () = assert!(STEPS_PER_SECOND as u128 * CONTROL_PERIOD.as_millis() == 1000);

/// Fastest wheel speed a controller may command, in cm/s (AutoMoDe's 12 cm/s): the unit of the
/// reference models' behaviours.
pub const MAX_WHEEL_SPEED_CM_S: f64 = 12.0;

/// [`MAX_WHEEL_SPEED_CM_S`] in m/s, the unit of [`Command`].
pub const MAX_WHEEL_SPEED_M_S: f32 = (MAX_WHEEL_SPEED_CM_S / 100.0) as f32;

/// One packet received by the range-and-bearing board in the last control period.
#[cfg_attr(any(feature = "lockstep", feature = "epuck"), derive(serde::Serialize, serde::Deserialize))]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RabPacket {
    /// The 4-byte payload as sent: byte 0 is the sender's robot id, byte 1 its message byte
    /// (0 = no message), bytes 2 and 3 are 0 for every AutoMoDe controller.
    pub payload: [u8; 4],
    /// Distance to the sender in cm, edge to edge. May be slightly negative for touching robots
    /// or under noise; the runtime ignores packets with a range ≤ 0 where the reference does.
    pub range_cm: f32,
    /// Direction of the sender in the robot frame, radians in (−π, π]. Exactly 0 means the board
    /// could not compute a bearing (the reference treats such a packet from a new sender as invalid).
    pub bearing_rad: f32,
}

impl RabPacket {
    /// The sender's robot id (payload byte 0).
    pub fn sender_id(&self) -> u8 {
        self.payload[0]
    }

    /// The sender's message byte (payload byte 1); 0 means no message.
    pub fn message(&self) -> u8 {
        self.payload[1]
    }
}

/// What the robot perceived, sampled once per control step, after the previous command acted.
#[cfg_attr(any(feature = "lockstep", feature = "epuck"), derive(serde::Serialize, serde::Deserialize))]
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Readings {
    /// Infrared proximity, in [0, 1]: 0 = nothing within ~5 cm, 1 = touching. Index i is the sensor
    /// at [`sensors::PROXIMITY_ANGLES_RAD`]`[i]`, counter-clockwise from front-left.
    pub proximity: [f32; 8],
    /// Ambient light, in [0, 1], same sensors and order as `proximity`.
    pub light: [f32; 8],
    /// Floor reflectance under the three ground sensors, in [0, 1] (0 = black, 1 = white),
    /// order: left, centre, right.
    pub ground: [f32; 3],
    /// Range-and-bearing packets received since the previous step, in arrival order, possibly
    /// several from one sender and possibly one's own echo (the runtime filters both).
    pub packets: Vec<RabPacket>,
}

/// What the robot does until the next command.
#[cfg_attr(any(feature = "lockstep", feature = "epuck"), derive(serde::Serialize, serde::Deserialize))]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Command {
    /// Left wheel speed in m/s, within ±[`MAX_WHEEL_SPEED_M_S`].
    pub left_m_s: f32,
    /// Right wheel speed in m/s, within ±[`MAX_WHEEL_SPEED_M_S`].
    pub right_m_s: f32,
    /// The message byte to broadcast (payload byte 1); 0 = no message. The back end sends
    /// `[robot id, broadcast, 0, 0]` on every step.
    pub broadcast: u8,
}

impl Command {
    /// Wheels stopped, nothing broadcast: what every back end applies on exit.
    pub const STOP: Command = Command { left_m_s: 0.0, right_m_s: 0.0, broadcast: 0 };

    /// This command with both wheel speeds clamped to ±[`MAX_WHEEL_SPEED_M_S`] (NaN becomes 0).
    pub fn clamped(self) -> Command {
        let clamp = |v: f32| {
            if v.is_nan() { 0.0 } else { v.clamp(-MAX_WHEEL_SPEED_M_S, MAX_WHEEL_SPEED_M_S) }
        };
        Command { left_m_s: clamp(self.left_m_s), right_m_s: clamp(self.right_m_s), ..self }
    }
}

/// Which sensors a controller reads. A simulator may skip the others (they read zeros); a real
/// robot reads everything anyway.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sensing {
    /// Proximity sensors.
    pub proximity: bool,
    /// Light sensors.
    pub light: bool,
    /// Ground sensors.
    pub ground: bool,
    /// Range-and-bearing packets.
    pub packets: bool,
}

impl Sensing {
    /// Every sensor.
    pub const ALL: Sensing = Sensing { proximity: true, light: true, ground: true, packets: true };
    /// No sensor.
    pub const NONE: Sensing = Sensing { proximity: false, light: false, ground: false, packets: false };

    /// The sensors either names.
    pub fn union(self, other: Sensing) -> Sensing {
        Sensing {
            proximity: self.proximity | other.proximity,
            light: self.light | other.light,
            ground: self.ground | other.ground,
            packets: self.packets | other.packets,
        }
    }

    /// The sensors `self` names and `other` does not.
    pub fn without(self, other: Sensing) -> Sensing {
        Sensing {
            proximity: self.proximity & !other.proximity,
            light: self.light & !other.light,
            ground: self.ground & !other.ground,
            packets: self.packets & !other.packets,
        }
    }
}

/// An e-puck, simulated or real, seen from the controller.
///
/// A back end must be safe to stop: after an error from either method the caller sends
/// [`Command::STOP`] (best effort) and gives up; back ends never retry silently.
pub trait Robot {
    /// Why sensing or acting failed (a dead link, a short frame, ...).
    type Error: std::error::Error + Send + Sync + 'static;

    /// This robot's id, as sent in payload byte 0 (the number in its `epuckNN` hostname).
    fn id(&self) -> u8;

    /// Samples every sensor for this control step. The returned readings stay valid until the
    /// next call to `sense`.
    fn sense(&mut self) -> Result<&Readings, Self::Error>;

    /// Samples at least the sensors `needs` names for this control step: the others may keep
    /// older values. A simulator computes only what is asked (the controller says what its
    /// current state reads); a real robot reads everything, which is the default.
    fn sense_for(&mut self, needs: Sensing) -> Result<&Readings, Self::Error> {
        let _ = needs;
        self.sense()
    }

    /// Applies `command` until the next call. Every back end clamps speeds outside ±0.12 m/s
    /// itself ([`Command::clamped`]), and may clamp again to its own hardware's limits: a caller
    /// need not.
    fn act(&mut self, command: &Command) -> Result<(), Self::Error>;

    /// Whether the robot's battery is low, as of the last readings (the e-puck's base says so in
    /// every frame): a robot with a flat battery stalls and loses its boards, which would
    /// otherwise look like faults of their own. False where nothing says so.
    fn battery_low(&self) -> bool {
        false
    }

    /// Stops the wheels, as soon as the robot can: what ends every run. [`Command::STOP`] by
    /// default; a back end whose other actuators could delay it (the e-puck's boards on a stuck
    /// I2C bus) sends the wheels' stop alone.
    fn halt(&mut self) -> Result<(), Self::Error> {
        self.act(&Command::STOP)
    }
}

impl<R: Robot + ?Sized> Robot for &mut R {
    type Error = R::Error;

    fn id(&self) -> u8 {
        (**self).id()
    }

    fn sense(&mut self) -> Result<&Readings, Self::Error> {
        (**self).sense()
    }

    fn sense_for(&mut self, needs: Sensing) -> Result<&Readings, Self::Error> {
        (**self).sense_for(needs)
    }

    fn act(&mut self, command: &Command) -> Result<(), Self::Error> {
        (**self).act(command)
    }

    fn halt(&mut self) -> Result<(), Self::Error> {
        (**self).halt()
    }

    fn battery_low(&self) -> bool {
        (**self).battery_low()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_top_speed_is_automode_s_in_both_units() {
        assert_eq!(MAX_WHEEL_SPEED_M_S, 0.12_f32);
        assert_eq!(MAX_WHEEL_SPEED_CM_S, 12.0);
    }

    #[test]
    fn clamping_limits_speeds_and_zeroes_nan() {
        let c = Command { left_m_s: 0.5, right_m_s: f32::NAN, broadcast: 7 }.clamped();
        assert_eq!(c, Command { left_m_s: MAX_WHEEL_SPEED_M_S, right_m_s: 0.0, broadcast: 7 });
        let c = Command { left_m_s: -1.0, right_m_s: 0.05, broadcast: 0 }.clamped();
        assert_eq!(c.left_m_s, -MAX_WHEEL_SPEED_M_S);
        assert_eq!(c.right_m_s, 0.05);
    }

    #[test]
    fn packet_accessors_read_the_payload_bytes() {
        let p = RabPacket { payload: [7, 160, 0, 0], range_cm: 10.0, bearing_rad: 0.5 };
        assert_eq!((p.sender_id(), p.message()), (7, 160));
    }
}

//! The dsPIC base over the serial port: the handshake bytes, the 72-byte sensor frame it sends
//! and the 12-byte actuator frame it expects, field by field, and the conversions between their
//! raw values and the units of [`crate::Readings`] and [`crate::Command`].
//!
//! The link has no header and no checksum: both sides count bytes. Every multi-byte field is
//! little-endian (ARM and dsPIC), floats are IEEE-754 single precision, and the layout is the C
//! struct of argos3-epuck's `real_epuck_base.h` (every 4-byte field 4-aligned, so no hidden
//! padding).
//!
//! # The handshake
//! The base waits for one wake-up byte (any value; argos3-epuck sends 1), then the 4-byte
//! sensor configuration (range-and-bearing range, enabled, 2 bytes of padding; all zero here:
//! Linux drives the range-and-bearing board itself), then sends its first sensor frame. From
//! then on each actuator frame it receives is answered by a sensor frame; an actuator frame with
//! [`RESET`] sends it back to waiting for a wake-up byte.

/// Bytes the base needs after waking up before its first sensor frame: the wake-up byte and
/// the 4 configuration bytes.
pub const HANDSHAKE_LEN: usize = 5;

/// Size of the sensor frame, base to Linux.
pub const SENSOR_FRAME_LEN: usize = 72;

/// Size of the actuator frame, Linux to base.
pub const ACTUATOR_FRAME_LEN: usize = 12;

/// `Reset` byte of an actuator frame: carry on.
pub const NORMAL: u8 = b'N';

/// `Reset` byte of an actuator frame: apply this (zeroed) frame, stop, and wait for a new
/// wake-up byte, so that the next process can start without power-cycling the robot.
pub const RESET: u8 = b'R';

/// Motor steps per second for one cm/s of wheel speed: argos3-epuck's value
/// (`real_epuck_wheels_actuator.cpp`, 1000 steps per turn over a 12.99 cm wheel perimeter):
/// 76.978157. (An earlier 76.978 put 0.11% of speeds within ±13 cm/s one step off.)
pub const STEPS_PER_CM: f64 = 76.978157;

/// The base's speed limit, in steps per second (≈ 12.99 cm/s).
pub const MAX_STEPS_PER_S: i16 = 1000;

/// Largest magnitude of a raw proximity value (12-bit ADC, ambient minus lit reading).
pub const MAX_RAW_PROXIMITY: i16 = 4095;

/// Largest raw ambient-light value (12-bit ADC).
pub const MAX_RAW_LIGHT: i16 = 4095;

/// The sensor frame, decoded, fields in the base's order (hardware sensor order, not the order
/// of [`crate::Readings`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SensorFrame {
    /// Range-and-bearing data relayed by the base (only when the base drives the board: never
    /// here). Offset 0.
    pub rb_data: u16,
    /// Offset 2.
    pub rb_range: u16,
    /// Offset 4.
    pub rb_bearing: f32,
    /// Raw proximity, hardware IR order (IR0 = front right, clockwise). Offset 8.
    pub proximity: [i16; 8],
    /// The BATT_LOW pin: 1 normally, 0 when the battery is low. Offset 24.
    pub battery_ok: u16,
    /// Accelerometer (not filled by the firmware). Offset 26.
    pub accelerometer: [i16; 3],
    /// Microphones and padding (not filled by the firmware). Offset 32.
    pub microphone: [i16; 4],
    /// Raw ambient light, hardware IR order; higher is darker. Offset 40.
    pub light: [i16; 8],
    /// Offset 56.
    pub rb_has_received: u16,
    /// Offset 58.
    pub ircom_has_received: u16,
    /// Offset 60 (61 is padding).
    pub ircom_data: u8,
    /// Offset 62.
    pub ircom_sensor: u16,
    /// Offset 64.
    pub ircom_range: f32,
    /// Offset 68.
    pub ircom_bearing: f32,
}

/// A sensor frame that cannot have come from a working base: the stream is out of step or
/// the bytes were corrupted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("{field}[{index}] = {value} is outside {min}..={max}")]
pub struct Garbled {
    /// Which field.
    pub field: &'static str,
    /// Which element.
    pub index: usize,
    /// Its raw value.
    pub value: i32,
    /// The smallest value a working base sends.
    pub min: i32,
    /// The largest.
    pub max: i32,
}

fn u16_at(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([b[at], b[at + 1]])
}

fn i16_at(b: &[u8], at: usize) -> i16 {
    i16::from_le_bytes([b[at], b[at + 1]])
}

fn f32_at(b: &[u8], at: usize) -> f32 {
    f32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

impl SensorFrame {
    /// Decodes a frame. No value is checked: see [`SensorFrame::check`].
    pub fn decode(b: &[u8; SENSOR_FRAME_LEN]) -> SensorFrame {
        SensorFrame {
            rb_data: u16_at(b, 0),
            rb_range: u16_at(b, 2),
            rb_bearing: f32_at(b, 4),
            proximity: std::array::from_fn(|i| i16_at(b, 8 + 2 * i)),
            battery_ok: u16_at(b, 24),
            accelerometer: std::array::from_fn(|i| i16_at(b, 26 + 2 * i)),
            microphone: std::array::from_fn(|i| i16_at(b, 32 + 2 * i)),
            light: std::array::from_fn(|i| i16_at(b, 40 + 2 * i)),
            rb_has_received: u16_at(b, 56),
            ircom_has_received: u16_at(b, 58),
            ircom_data: b[60],
            ircom_sensor: u16_at(b, 62),
            ircom_range: f32_at(b, 64),
            ircom_bearing: f32_at(b, 68),
        }
    }

    /// Encodes the frame as the base sends it (for emulators and tests).
    pub fn encode(&self) -> [u8; SENSOR_FRAME_LEN] {
        let mut b = [0u8; SENSOR_FRAME_LEN];
        let mut put = |at: usize, bytes: &[u8]| b[at..at + bytes.len()].copy_from_slice(bytes);
        put(0, &self.rb_data.to_le_bytes());
        put(2, &self.rb_range.to_le_bytes());
        put(4, &self.rb_bearing.to_le_bytes());
        for (i, v) in self.proximity.iter().enumerate() {
            put(8 + 2 * i, &v.to_le_bytes());
        }
        put(24, &self.battery_ok.to_le_bytes());
        for (i, v) in self.accelerometer.iter().enumerate() {
            put(26 + 2 * i, &v.to_le_bytes());
        }
        for (i, v) in self.microphone.iter().enumerate() {
            put(32 + 2 * i, &v.to_le_bytes());
        }
        for (i, v) in self.light.iter().enumerate() {
            put(40 + 2 * i, &v.to_le_bytes());
        }
        put(56, &self.rb_has_received.to_le_bytes());
        put(58, &self.ircom_has_received.to_le_bytes());
        put(60, &[self.ircom_data]);
        put(62, &self.ircom_sensor.to_le_bytes());
        put(64, &self.ircom_range.to_le_bytes());
        put(68, &self.ircom_bearing.to_le_bytes());
        b
    }

    /// Checks the values a working base can send: proximity within ±4095 (12-bit ADC
    /// differences), light within 0..=4095, the battery flag 0 or 1. Random bytes pass this with
    /// a probability below 10⁻⁹, so a failure means a corrupted frame or a stream out of step.
    pub fn check(&self) -> Result<(), Garbled> {
        let bad = |field, index, value: i16, min: i16, max: i16| {
            (!(min..=max).contains(&value)).then_some(Garbled {
                field,
                index,
                value: value.into(),
                min: min.into(),
                max: max.into(),
            })
        };
        for (i, &v) in self.proximity.iter().enumerate() {
            if let Some(e) = bad("proximity", i, v, -MAX_RAW_PROXIMITY, MAX_RAW_PROXIMITY) {
                return Err(e);
            }
        }
        for (i, &v) in self.light.iter().enumerate() {
            if let Some(e) = bad("light", i, v, 0, MAX_RAW_LIGHT) {
                return Err(e);
            }
        }
        if self.battery_ok > 1 {
            return Err(Garbled { field: "battery_ok", index: 0, value: self.battery_ok.into(), min: 0, max: 1 });
        }
        Ok(())
    }
}

/// The actuator frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ActuatorFrame {
    /// Left motor, steps per second (the base clamps to ±1000). Offset 0.
    pub left_steps_s: i16,
    /// Right motor, steps per second. Offset 2.
    pub right_steps_s: i16,
    /// Range-and-bearing data (only when the base drives the board: never here). Offset 4.
    pub rb_data: u16,
    /// Ring LEDs, bit k = hardware LED k. Offset 6.
    pub base_leds: u8,
    /// Bit 0 front LED, bit 1 body LED. Offset 7.
    pub other_leds: u8,
    /// Nonzero: the base runs infrared communication. Offset 8.
    pub ircom_enabled: u8,
    /// Offset 9.
    pub ircom_data: u8,
    /// [`NORMAL`] or [`RESET`]. Offset 10 (11 is padding).
    pub reset: u8,
}

impl ActuatorFrame {
    /// The frame that stops the motors, switches the LEDs off and returns the base to its
    /// wake-up wait: what argos3-epuck sends on exit.
    pub const RESET: ActuatorFrame = ActuatorFrame {
        left_steps_s: 0,
        right_steps_s: 0,
        rb_data: 0,
        base_leds: 0,
        other_leds: 0,
        ircom_enabled: 0,
        ircom_data: 0,
        reset: RESET,
    };

    /// A normal frame driving the wheels at the given speeds (m/s), everything else off.
    pub fn wheels(left_m_s: f32, right_m_s: f32) -> ActuatorFrame {
        ActuatorFrame {
            left_steps_s: steps_per_s(left_m_s),
            right_steps_s: steps_per_s(right_m_s),
            reset: NORMAL,
            ..ActuatorFrame::RESET
        }
    }

    /// Encodes the frame.
    pub fn encode(&self) -> [u8; ACTUATOR_FRAME_LEN] {
        let [l0, l1] = self.left_steps_s.to_le_bytes();
        let [r0, r1] = self.right_steps_s.to_le_bytes();
        let [d0, d1] = self.rb_data.to_le_bytes();
        [l0, l1, r0, r1, d0, d1, self.base_leds, self.other_leds, self.ircom_enabled, self.ircom_data, self.reset, 0]
    }

    /// Decodes a frame (for emulators and tests).
    pub fn decode(b: &[u8; ACTUATOR_FRAME_LEN]) -> ActuatorFrame {
        ActuatorFrame {
            left_steps_s: i16_at(b, 0),
            right_steps_s: i16_at(b, 2),
            rb_data: u16_at(b, 4),
            base_leds: b[6],
            other_leds: b[7],
            ircom_enabled: b[8],
            ircom_data: b[9],
            reset: b[10],
        }
    }
}

/// Motor steps per second for a wheel speed in m/s: truncated toward zero as argos3-epuck does,
/// then clamped to the base's ±1000 (NaN gives 0).
pub fn steps_per_s(speed_m_s: f32) -> i16 {
    let steps = (f64::from(speed_m_s) * 100.0 * STEPS_PER_CM).trunc();
    if steps.is_nan() { 0 } else { steps.clamp(-f64::from(MAX_STEPS_PER_S), f64::from(MAX_STEPS_PER_S)) as i16 }
}

/// The wheel speed in m/s that `steps` motor steps per second give.
pub fn speed_m_s(steps: i16) -> f32 {
    (f64::from(steps) / STEPS_PER_CM / 100.0) as f32
}

/// Hardware IR sensor `i` (IR0 front right, clockwise) is reading `7 − i` of
/// [`crate::Readings`] (reading 0 front left, counter-clockwise).
pub fn reading_index(hardware: usize) -> usize {
    7 - hardware
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sensor frame built byte by byte from the documented layout.
    fn hand_built() -> [u8; SENSOR_FRAME_LEN] {
        let mut b = [0u8; SENSOR_FRAME_LEN];
        b[0..2].copy_from_slice(&[0x34, 0x12]); // rb data 0x1234
        b[2..4].copy_from_slice(&[0x02, 0x01]); // rb range 0x0102
        b[4..8].copy_from_slice(&1.5f32.to_le_bytes());
        // Proximity IR0..IR7 = 10, -3, 4095, 0, 1, 2, 3, 300.
        for (i, v) in [10i16, -3, 4095, 0, 1, 2, 3, 300].iter().enumerate() {
            b[8 + 2 * i..10 + 2 * i].copy_from_slice(&v.to_le_bytes());
        }
        b[24] = 1; // battery fine
        b[26..28].copy_from_slice(&[0xff, 0xff]); // accel x = -1
        b[38..40].copy_from_slice(&[0x07, 0x00]); // micro pad = 7
        // Light IR0..IR7 = 4000, 3999, ..., 3993.
        for i in 0..8 {
            b[40 + 2 * i..42 + 2 * i].copy_from_slice(&(4000 - i as i16).to_le_bytes());
        }
        b[56] = 1; // rb has received
        b[58] = 1;
        b[60] = 0xab;
        b[61] = 0xee; // padding, ignored
        b[62..64].copy_from_slice(&[0x05, 0x00]);
        b[64..68].copy_from_slice(&2.25f32.to_le_bytes());
        b[68..72].copy_from_slice(&(-0.5f32).to_le_bytes());
        b
    }

    #[test]
    fn sensor_frames_decode_field_by_field() {
        let f = SensorFrame::decode(&hand_built());
        assert_eq!((f.rb_data, f.rb_range, f.rb_bearing), (0x1234, 0x0102, 1.5));
        assert_eq!(f.proximity, [10, -3, 4095, 0, 1, 2, 3, 300]);
        assert_eq!(f.battery_ok, 1);
        assert_eq!(f.accelerometer, [-1, 0, 0]);
        assert_eq!(f.microphone, [0, 0, 0, 7]);
        assert_eq!(f.light, [4000, 3999, 3998, 3997, 3996, 3995, 3994, 3993]);
        assert_eq!((f.rb_has_received, f.ircom_has_received, f.ircom_data, f.ircom_sensor), (1, 1, 0xab, 5));
        assert_eq!((f.ircom_range, f.ircom_bearing), (2.25, -0.5));
        assert_eq!(f.check(), Ok(()));
        // Encoding gives the same bytes back, padding zeroed.
        let mut expected = hand_built();
        expected[61] = 0;
        assert_eq!(f.encode(), expected);
    }

    #[test]
    fn implausible_frames_are_garbled() {
        let mut b = hand_built();
        b[40 + 2 * 3..42 + 2 * 3].copy_from_slice(&5000i16.to_le_bytes());
        let e = SensorFrame::decode(&b).check().unwrap_err();
        assert_eq!((e.field, e.index, e.value), ("light", 3, 5000));
        assert_eq!(e.to_string(), "light[3] = 5000 is outside 0..=4095");
        let mut b = hand_built();
        b[8..10].copy_from_slice(&(-5000i16).to_le_bytes());
        assert_eq!(SensorFrame::decode(&b).check().unwrap_err().field, "proximity");
        let mut b = hand_built();
        b[24] = 2;
        assert_eq!(SensorFrame::decode(&b).check().unwrap_err().field, "battery_ok");
        // Random bytes essentially never pass.
        let mut x: u32 = 12345;
        let passed = (0..1000)
            .filter(|_| {
                let mut b = [0u8; SENSOR_FRAME_LEN];
                for byte in &mut b {
                    x = x.wrapping_mul(1_103_515_245).wrapping_add(12345);
                    *byte = (x >> 16) as u8;
                }
                SensorFrame::decode(&b).check().is_ok()
            })
            .count();
        assert_eq!(passed, 0);
    }

    #[test]
    fn actuator_frames_encode_field_by_field() {
        let f = ActuatorFrame {
            left_steps_s: -2,
            right_steps_s: 923,
            rb_data: 0xbeef,
            base_leds: 0b1000_0001,
            other_leds: 2,
            ircom_enabled: 0,
            ircom_data: 9,
            reset: NORMAL,
        };
        let bytes = [0xfe, 0xff, 0x9b, 0x03, 0xef, 0xbe, 0x81, 0x02, 0x00, 0x09, b'N', 0x00];
        assert_eq!(f.encode(), bytes);
        assert_eq!(ActuatorFrame::decode(&bytes), f);
        assert_eq!(ActuatorFrame::RESET.encode(), [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0x52, 0]);
    }

    #[test]
    fn wheel_speeds_become_truncated_clamped_steps() {
        // 12 cm/s × 76.978157 = 923.7 → 923; −5 cm/s → −384.89 → −384 (toward zero); the
        // regression of an earlier factor (76.978): 11.691629 cm/s is 900.00006 steps, not 899.998.
        assert_eq!(steps_per_s(0.116_916_29), 900);
        assert_eq!(steps_per_s(-0.116_916_29), -900);
        assert_eq!(steps_per_s(0.12), 923);
        assert_eq!(steps_per_s(-0.05), -384);
        assert_eq!(steps_per_s(0.0), 0);
        assert_eq!(steps_per_s(0.2), 1000);
        assert_eq!(steps_per_s(-1.0), -1000);
        assert_eq!(steps_per_s(f32::NAN), 0);
        assert!((speed_m_s(923) - 0.119_904).abs() < 1e-6);
        assert_eq!(ActuatorFrame::wheels(0.12, -0.05).encode()[..4], [0x9b, 0x03, 0x80, 0xfe]);
        assert_eq!(reading_index(0), 7);
        assert_eq!(reading_index(7), 0);
    }
}

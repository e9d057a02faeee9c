//! The I2C extension boards on `/dev/i2c-3`: the ground sensor module (0x60), the
//! range-and-bearing board (0x20) and the RGB LEDs (0x61), written against
//! [`embedded_hal::i2c::I2c`] so that the Linux bus and the emulators are interchangeable.
//!
//! Register access is as argos3-epuck does it, because the boards' firmware expects exactly
//! that: a read is a 1-byte write of the register number then a separate 1-byte read (no
//! repeated start, and never a multi-byte read: the range-and-bearing board returns the first
//! register twice); a write is one 2-byte `[register, value]` transaction.

use embedded_hal::i2c::{Error as _, I2c};

/// 7-bit address of the ground sensor module.
pub const GROUND_ADDRESS: u8 = 0x60;
/// 7-bit address of the range-and-bearing board.
pub const RAB_ADDRESS: u8 = 0x20;
/// 7-bit address of the RGB LEDs.
pub const LEDS_ADDRESS: u8 = 0x61;

/// Range-and-bearing registers (the board's `I2CSlaveDrv.c`).
pub mod rab_register {
    /// Read: pop one received packet into the registers below; 1 if there was one, else 0.
    pub const POP: u8 = 0;
    /// Read: payload bits 15..8.
    pub const DATA_1: u8 = 1;
    /// Read: payload bits 7..0.
    pub const DATA_0: u8 = 2;
    /// Read: bearing, high byte.
    pub const BEARING_HI: u8 = 3;
    /// Read: bearing, low byte.
    pub const BEARING_LO: u8 = 4;
    /// Read: range, high byte.
    pub const RANGE_HI: u8 = 5;
    /// Read: range, low byte.
    pub const RANGE_LO: u8 = 6;
    /// Read: payload bits 31..24.
    pub const DATA_3: u8 = 10;
    /// Read: payload bits 23..16.
    pub const DATA_2: u8 = 11;
    /// Write: transmission power (0 = longest range).
    pub const TX_POWER: u8 = 12;
    /// Write: the highest payload byte into the send buffer.
    pub const SEND_BYTE_3: u8 = 13;
    /// Write: the lowest payload byte, and send the buffer on all 12 emitters.
    pub const SEND: u8 = 14;
    /// Write: store the ambient infrared baseline.
    pub const STORE_AMBIENT: u8 = 16;
    /// Write: 0 = range and bearing computed on the board.
    pub const ON_BOARD: u8 = 17;
    /// Write: shift the next payload byte into the send buffer (byte 2).
    pub const SEND_BYTE_2: u8 = 19;
    /// Write: shift the next payload byte into the send buffer (byte 1).
    pub const SEND_BYTE_1: u8 = 20;
    /// Write: payload length in bits (8, 16, 24 or 32).
    pub const PAYLOAD_BITS: u8 = 21;
}

/// Which board an I2C failure concerns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Board {
    /// The ground sensor module.
    Ground,
    /// The range-and-bearing board.
    RangeAndBearing,
    /// The RGB LEDs.
    Leds,
}

impl Board {
    /// Its 7-bit I2C address.
    pub const fn address(self) -> u8 {
        match self {
            Board::Ground => GROUND_ADDRESS,
            Board::RangeAndBearing => RAB_ADDRESS,
            Board::Leds => LEDS_ADDRESS,
        }
    }
}

impl std::fmt::Display for Board {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let name = match self {
            Board::Ground => "ground sensor module",
            Board::RangeAndBearing => "range-and-bearing board",
            Board::Leds => "RGB LEDs",
        };
        write!(f, "{name} (I2C 0x{:02x})", self.address())
    }
}

/// An I2C transaction that failed every attempt.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{board}: {operation} failed {attempts} times: {cause}")]
pub struct I2cFailure {
    /// Which board.
    pub board: Board,
    /// What was attempted, e.g. "reading register 5".
    pub operation: String,
    /// How many times.
    pub attempts: u32,
    /// The bus's last error.
    pub cause: String,
}

/// Access to one board, with bounded retries.
#[derive(Debug, Clone, Copy)]
pub struct Device {
    board: Board,
    /// Its 7-bit address ([`Board::address`]).
    address: u8,
    /// Attempts per transaction before giving up: at least 1.
    attempts: u32,
}

impl Device {
    /// The device of `board` with `attempts` attempts per transaction (at least 1).
    pub fn new(board: Board, attempts: u32) -> Device {
        Device { board, address: board.address(), attempts: attempts.max(1) }
    }

    fn retry<I: I2c, T>(
        &self,
        bus: &mut I,
        operation: impl Fn() -> String,
        mut attempt: impl FnMut(&mut I) -> Result<T, I::Error>,
    ) -> Result<T, I2cFailure> {
        let mut last = None;
        for _ in 0..self.attempts {
            match attempt(bus) {
                Ok(v) => return Ok(v),
                Err(e) => last = Some(format!("{:?} ({e:?})", e.kind())),
            }
        }
        Err(I2cFailure {
            board: self.board,
            operation: operation(),
            attempts: self.attempts,
            cause: last.unwrap_or_default(),
        })
    }

    /// Reads one register: write `[register]`, then read one byte.
    pub fn read_register<I: I2c>(&self, bus: &mut I, register: u8) -> Result<u8, I2cFailure> {
        self.retry(
            bus,
            || format!("reading register {register}"),
            |bus| {
                bus.write(self.address, &[register])?;
                let mut b = [0u8];
                bus.read(self.address, &mut b)?;
                Ok(b[0])
            },
        )
    }

    /// Writes one register.
    pub fn write_register<I: I2c>(&self, bus: &mut I, register: u8, value: u8) -> Result<(), I2cFailure> {
        self.retry(
            bus,
            || format!("writing {value} to register {register}"),
            |bus| bus.write(self.address, &[register, value]),
        )
    }

    /// Writes raw bytes with no register number.
    pub fn write_raw<I: I2c>(&self, bus: &mut I, bytes: &[u8]) -> Result<(), I2cFailure> {
        self.retry(bus, || format!("writing {} bytes", bytes.len()), |bus| bus.write(self.address, bytes))
    }
}

/// Reads the three ground sensors' raw 16-bit values (left, centre, right): registers 0..5,
/// big-endian pairs.
pub fn read_ground<I: I2c>(bus: &mut I, device: &Device) -> Result<[u16; 3], I2cFailure> {
    let mut r = [0u8; 6];
    for (register, byte) in r.iter_mut().enumerate() {
        *byte = device.read_register(bus, register as u8)?;
    }
    Ok([u16::from_be_bytes([r[0], r[1]]), u16::from_be_bytes([r[2], r[3]]), u16::from_be_bytes([r[4], r[5]])])
}

/// A packet as the range-and-bearing board reports it, before calibration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RawPacket {
    /// Payload bytes 0..3 (byte 0 = bits 7..0).
    pub payload: [u8; 4],
    /// The bearing register pair, (high << 8) | low.
    pub bearing: u16,
    /// The range register pair; larger is closer.
    pub range: u16,
}

/// Sets the range-and-bearing board up as argos3-epuck's actuator then sensor do: transmission
/// power `tx_power`, 32-bit payloads; then range and bearing computed on the board, the ambient
/// baseline stored, 32-bit payloads again. `pause` is called after each of the sensor's first two
/// writes (argos3-epuck waits 20 ms there).
pub fn init_rab<I: I2c>(bus: &mut I, device: &Device, tx_power: u8, mut pause: impl FnMut()) -> Result<(), I2cFailure> {
    use rab_register::*;
    device.write_register(bus, TX_POWER, tx_power)?;
    device.write_register(bus, PAYLOAD_BITS, 32)?;
    device.write_register(bus, ON_BOARD, 0)?;
    pause();
    device.write_register(bus, STORE_AMBIENT, 0)?;
    pause();
    device.write_register(bus, PAYLOAD_BITS, 32)
}

/// Queues `payload` for sending on all emitters: bytes 3, 2, 1 into the buffer, then byte 0,
/// which sends it. The buffer shifts on every write, so a failed write is not retried alone:
/// the whole sequence starts again from byte 3, which resets the buffer.
pub fn send_rab<I: I2c>(bus: &mut I, device: &Device, payload: [u8; 4]) -> Result<(), I2cFailure> {
    use rab_register::*;
    let once = Device::new(device.board, 1);
    let mut last = None;
    for _ in 0..device.attempts {
        let attempt = once
            .write_register(bus, SEND_BYTE_3, payload[3])
            .and_then(|()| once.write_register(bus, SEND_BYTE_2, payload[2]))
            .and_then(|()| once.write_register(bus, SEND_BYTE_1, payload[1]))
            .and_then(|()| once.write_register(bus, SEND, payload[0]));
        match attempt {
            Ok(()) => return Ok(()),
            Err(e) => last = Some(e),
        }
    }
    let mut e = last.expect("at least one attempt");
    e.attempts = device.attempts;
    e.operation = format!("sending a payload ({})", e.operation);
    Err(e)
}

/// Pops at most `max` received packets from the board, oldest first. (A pop whose read fails
/// after the board popped is retried and loses that packet: one more loss among the many the
/// medium already has.)
pub fn receive_rab<I: I2c>(bus: &mut I, device: &Device, max: usize) -> Result<Vec<RawPacket>, I2cFailure> {
    use rab_register::*;
    let mut packets = Vec::new();
    while packets.len() < max {
        if device.read_register(bus, POP)? == 0 {
            break;
        }
        let mut read = |register| device.read_register(bus, register);
        let (d3, d2, d1, d0) = (read(DATA_3)?, read(DATA_2)?, read(DATA_1)?, read(DATA_0)?);
        let bearing = u16::from_be_bytes([read(BEARING_HI)?, read(BEARING_LO)?]);
        let range = u16::from_be_bytes([read(RANGE_HI)?, read(RANGE_LO)?]);
        packets.push(RawPacket { payload: [d0, d1, d2, d3], bearing, range });
    }
    Ok(packets)
}

/// Sets the three RGB LEDs (0 = front left, 1 = front right, 2 = back): one raw 9-byte write,
/// LED 2 first.
pub fn set_leds<I: I2c>(bus: &mut I, device: &Device, rgb: [[u8; 3]; 3]) -> Result<(), I2cFailure> {
    let [l0, l1, l2] = rgb;
    device.write_raw(bus, &[l2[0], l2[1], l2[2], l1[0], l1[1], l1[2], l0[0], l0[1], l0[2]])
}

/// The colour that shows a message byte on the RGB LEDs: off for none, one colour per byte the
/// methods use (85 and 10 green, 160 blue, 170 red, 20 yellow, 50 cyan, 100 magenta, 120
/// white), dim white for any other.
pub fn message_colour(byte: u8) -> [u8; 3] {
    match byte {
        0 => [0, 0, 0],
        85 | 10 => [0, 255, 0],
        160 => [0, 0, 255],
        170 => [255, 0, 0],
        20 => [255, 255, 0],
        50 => [0, 255, 255],
        100 => [255, 0, 255],
        120 => [255, 255, 255],
        _ => [64, 64, 64],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use embedded_hal::i2c::{ErrorKind, ErrorType, Operation};

    /// A bus that records every transaction and answers reads from a script.
    #[derive(Default)]
    struct Recorder {
        log: Vec<(u8, Vec<u8>)>,
        answers: std::collections::VecDeque<u8>,
        fail_first: u32,
        /// Transaction number (from 0) that fails once.
        fail_at: Option<usize>,
        count: usize,
    }

    #[derive(Debug)]
    struct Nak;
    impl embedded_hal::i2c::Error for Nak {
        fn kind(&self) -> ErrorKind {
            ErrorKind::NoAcknowledge(embedded_hal::i2c::NoAcknowledgeSource::Address)
        }
    }

    impl ErrorType for Recorder {
        type Error = Nak;
    }

    impl I2c for Recorder {
        fn transaction(&mut self, address: u8, operations: &mut [Operation<'_>]) -> Result<(), Nak> {
            self.count += 1;
            if self.fail_at == Some(self.count - 1) {
                return Err(Nak);
            }
            if self.fail_first > 0 {
                self.fail_first -= 1;
                return Err(Nak);
            }
            for op in operations {
                match op {
                    Operation::Write(bytes) => self.log.push((address, bytes.to_vec())),
                    Operation::Read(buf) => {
                        for b in buf.iter_mut() {
                            *b = self.answers.pop_front().expect("scripted answer");
                        }
                        self.log.push((address, vec![]));
                    }
                }
            }
            Ok(())
        }
    }

    #[test]
    fn ground_values_are_big_endian_register_pairs() {
        let mut bus = Recorder { answers: [0x01, 0x2c, 0x03, 0x84, 0x00, 0x05].into(), ..Default::default() };
        let raw = read_ground(&mut bus, &Device::new(Board::Ground, 3)).unwrap();
        assert_eq!(raw, [300, 900, 5]);
        // Each register: write [r], then a separate read.
        let expected: Vec<(u8, Vec<u8>)> = (0..6u8).flat_map(|r| [(0x60, vec![r]), (0x60, vec![])]).collect();
        assert_eq!(bus.log, expected);
    }

    #[test]
    fn rab_packets_are_popped_register_by_register() {
        // One packet: payload [7, 85, 0, 0], bearing 0xC2A5, range 0x0258 = 600; then empty.
        let answers = [1, 0, 0, 85, 7, 0xc2, 0xa5, 0x02, 0x58, 0];
        let mut bus = Recorder { answers: answers.into(), ..Default::default() };
        let packets = receive_rab(&mut bus, &Device::new(Board::RangeAndBearing, 3), 5).unwrap();
        assert_eq!(packets, [RawPacket { payload: [7, 85, 0, 0], bearing: 0xc2a5, range: 600 }]);
        let registers: Vec<u8> = bus.log.iter().filter(|(_, w)| !w.is_empty()).map(|(_, w)| w[0]).collect();
        assert_eq!(registers, [0, 10, 11, 1, 2, 3, 4, 5, 6, 0]);
        // At most `max` per call: the board keeps the rest.
        let mut bus = Recorder { answers: [1, 0, 0, 0, 1, 0, 1, 0, 9].into(), ..Default::default() };
        assert_eq!(receive_rab(&mut bus, &Device::new(Board::RangeAndBearing, 3), 1).unwrap().len(), 1);
        assert!(bus.answers.is_empty());
    }

    #[test]
    fn rab_setup_and_sending_write_the_documented_registers() {
        let mut bus = Recorder::default();
        let device = Device::new(Board::RangeAndBearing, 3);
        let mut pauses = 0;
        init_rab(&mut bus, &device, 115, || pauses += 1).unwrap();
        send_rab(&mut bus, &device, [7, 160, 0, 0]).unwrap();
        let writes: Vec<Vec<u8>> = bus
            .log
            .iter()
            .map(|(a, w)| {
                assert_eq!(*a, 0x20);
                w.clone()
            })
            .collect();
        assert_eq!(
            writes,
            [
                vec![12, 115],
                vec![21, 32],
                vec![17, 0],
                vec![16, 0],
                vec![21, 32],
                vec![13, 0],
                vec![19, 0],
                vec![20, 160],
                vec![14, 7]
            ]
        );
        assert_eq!(pauses, 2);
    }

    #[test]
    fn a_failed_send_starts_again_from_the_top_byte() {
        // The write of byte 1 (the third) fails once: the buffer may have shifted already, so
        // the whole sequence is written again.
        let mut bus = Recorder { fail_at: Some(2), ..Default::default() };
        send_rab(&mut bus, &Device::new(Board::RangeAndBearing, 3), [7, 160, 0, 0]).unwrap();
        let registers: Vec<u8> = bus.log.iter().map(|(_, w)| w[0]).collect();
        assert_eq!(registers, [13, 19, 13, 19, 20, 14]);
        let mut bus = Recorder { fail_first: 100, ..Default::default() };
        let e = send_rab(&mut bus, &Device::new(Board::RangeAndBearing, 3), [7, 160, 0, 0]).unwrap_err();
        assert_eq!(e.attempts, 3);
        assert!(e.to_string().contains("sending a payload (writing 0 to register 13)"), "{e}");
    }

    #[test]
    fn leds_are_one_raw_write_back_led_first() {
        let mut bus = Recorder::default();
        set_leds(&mut bus, &Device::new(Board::Leds, 1), [[1, 2, 3], [4, 5, 6], [7, 8, 9]]).unwrap();
        assert_eq!(bus.log, [(0x61, vec![7, 8, 9, 4, 5, 6, 1, 2, 3])]);
    }

    #[test]
    fn failures_are_retried_a_bounded_number_of_times_then_named() {
        let device = Device::new(Board::Ground, 3);
        let mut bus = Recorder { fail_first: 2, answers: [0, 1, 0, 2, 0, 3].into(), ..Default::default() };
        assert_eq!(read_ground(&mut bus, &device).unwrap(), [1, 2, 3]);
        let mut bus = Recorder { fail_first: 3, ..Default::default() };
        let e = read_ground(&mut bus, &device).unwrap_err();
        assert_eq!(e.attempts, 3);
        assert_eq!(
            e.to_string(),
            "ground sensor module (I2C 0x60): reading register 0 failed 3 times: NoAcknowledge(Address) (Nak)"
        );
    }
}

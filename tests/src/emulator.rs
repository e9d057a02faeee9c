//! Byte-exact emulators of the e-puck's boards, for driving the real back end
//! ([`hal::epuck::EpuckRobot`]) without a robot.
//!
//! - [`Dspic`]: the dsPIC base on the master side of a pseudo-terminal pair; the back end opens
//!   the slave side as it would open `/dev/ttyS0`.
//! - [`Boards`] and [`EmulatedBus`]: the ground sensor module, the range-and-bearing board and
//!   the RGB LEDs as an [`embedded_hal::i2c::I2c`] bus, with the register semantics of their
//!   firmware (including the range-and-bearing board's packet queue of 10 and its one-register
//!   read quirk), and injectable faults.
//! - [`sensor_frame`] and [`Boards::load`]: what the boards report for given readings, through a
//!   calibration's inverse conversions.
//! - [`pty`]: the pseudo-terminal pair the base and the back end talk over.

use std::collections::{HashMap, VecDeque};
use std::io::{Read, Write};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use embedded_hal::i2c::{ErrorKind, ErrorType, I2c, NoAcknowledgeSource, Operation};
use hal::Readings;
use hal::epuck::base::{ACTUATOR_FRAME_LEN, ActuatorFrame, HANDSHAKE_LEN, SENSOR_FRAME_LEN, SensorFrame};
use hal::epuck::boards::{GROUND_ADDRESS, LEDS_ADDRESS, RAB_ADDRESS, RawPacket, rab_register};
use hal::epuck::calibration::Calibration;

/// A pseudo-terminal pair standing in for the e-puck's serial link: the base's side, the
/// robot's side (both reading with a 10 ms timeout) and the robot side's path, which a process
/// can open as it would `/dev/ttyS0`. Keep the robot's side (or a clone of it) open until the
/// test ends, so that nothing written last is lost.
pub fn pty() -> (serialport::TTYPort, serialport::TTYPort, String) {
    use serialport::SerialPort;
    let (mut base, mut robot) = serialport::TTYPort::pair().expect("a pseudo-terminal pair");
    base.set_timeout(Duration::from_millis(10)).unwrap();
    robot.set_timeout(Duration::from_millis(10)).unwrap();
    let path = robot.name().expect("the robot side's path");
    (base, robot, path)
}

/// Packets the range-and-bearing board keeps before it drops new ones.
pub const RAB_QUEUE: usize = 10;

/// The I2C boards' state.
#[derive(Debug, Default)]
pub struct Boards {
    /// Raw ground values served in registers 0..5 (left, centre, right).
    pub ground: [u16; 3],
    /// Received packets waiting to be popped, oldest first.
    pub rab_queue: VecDeque<RawPacket>,
    /// Packets dropped because the queue was full.
    pub rab_dropped: usize,
    /// The packet last popped (registers 1..11).
    rab_popped: RawPacket,
    /// The send buffer's upper bytes.
    rab_aux: u32,
    /// Every payload sent (one per write of register 14), in order.
    pub rab_sent: Vec<[u8; 4]>,
    /// The last value written to each configuration register (12, 16, 17, 21).
    pub rab_config: HashMap<u8, u8>,
    /// The last 9-byte LED write.
    pub leds: Option<[u8; 9]>,
    /// The register each board's last 1-byte write selected.
    selected: HashMap<u8, u8>,
    /// Transactions so far, per board address.
    pub transactions: HashMap<u8, usize>,
    /// The board whose transactions fail (any board if `None`).
    pub fail_board: Option<u8>,
    /// Its transactions number `fail_from..fail_from + fail_count` (counted from 0, on that
    /// board, or on the whole bus) fail with NoAcknowledge.
    pub fail_from: Option<usize>,
    /// How many fail from `fail_from` (`usize::MAX`: all of them, a dead board).
    pub fail_count: usize,
    /// Failing transactions take effect on the board before reporting the error (a lost
    /// acknowledgement), instead of failing before anything happens.
    pub fail_after_effect: bool,
}

impl Boards {
    /// Loads what the boards should report for `readings`: the ground values, and the packets
    /// queued on the range-and-bearing board (dropping what does not fit).
    pub fn load(&mut self, readings: &Readings, calibration: &Calibration) {
        self.ground = calibration.ground_raw(&readings.ground);
        for p in &readings.packets {
            if self.rab_queue.len() == RAB_QUEUE {
                self.rab_dropped += 1;
                continue;
            }
            self.rab_queue.push_back(RawPacket {
                payload: p.payload,
                bearing: Calibration::bearing_raw(p.bearing_rad),
                range: calibration.range_raw(p.range_cm),
            });
        }
    }

    fn read(&mut self, address: u8, register: u8) -> u8 {
        match address {
            GROUND_ADDRESS => {
                let pair = self.ground.get(usize::from(register / 2)).copied().unwrap_or(0).to_be_bytes();
                pair[usize::from(register % 2)]
            }
            RAB_ADDRESS => {
                let p = &self.rab_popped;
                match register {
                    rab_register::POP => match self.rab_queue.pop_front() {
                        Some(packet) => {
                            self.rab_popped = packet;
                            1
                        }
                        None => 0,
                    },
                    rab_register::DATA_0 => p.payload[0],
                    rab_register::DATA_1 => p.payload[1],
                    rab_register::DATA_2 => p.payload[2],
                    rab_register::DATA_3 => p.payload[3],
                    rab_register::BEARING_HI => p.bearing.to_be_bytes()[0],
                    rab_register::BEARING_LO => p.bearing.to_be_bytes()[1],
                    rab_register::RANGE_HI => p.range.to_be_bytes()[0],
                    rab_register::RANGE_LO => p.range.to_be_bytes()[1],
                    _ => 0,
                }
            }
            _ => 0,
        }
    }

    fn write(&mut self, address: u8, bytes: &[u8]) {
        match (address, bytes) {
            (GROUND_ADDRESS | RAB_ADDRESS, [register]) => {
                self.selected.insert(address, *register);
            }
            (RAB_ADDRESS, [register, value]) => match *register {
                rab_register::SEND_BYTE_3 => self.rab_aux = u32::from(*value),
                rab_register::SEND_BYTE_2 | rab_register::SEND_BYTE_1 => {
                    self.rab_aux = (self.rab_aux << 8) | u32::from(*value)
                }
                rab_register::SEND => {
                    let data = (self.rab_aux << 8) | u32::from(*value);
                    self.rab_sent.push(data.to_le_bytes());
                }
                r => {
                    self.rab_config.insert(r, *value);
                }
            },
            (LEDS_ADDRESS, bytes) if bytes.len() == 9 => self.leds = Some(bytes.try_into().expect("9 bytes")),
            _ => {}
        }
    }
}

/// A failed transaction of the emulated bus.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Nak;

impl embedded_hal::i2c::Error for Nak {
    fn kind(&self) -> ErrorKind {
        ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address)
    }
}

/// The emulated I2C bus, shared with whoever plays the world.
#[derive(Debug, Clone, Default)]
pub struct EmulatedBus(pub Arc<Mutex<Boards>>);

impl ErrorType for EmulatedBus {
    type Error = Nak;
}

impl I2c for EmulatedBus {
    fn transaction(&mut self, address: u8, operations: &mut [Operation<'_>]) -> Result<(), Nak> {
        let mut b = self.0.lock().expect("boards");
        let counted = b.fail_board.unwrap_or(0xff);
        let n = b.transactions.get(&counted).copied().unwrap_or(0);
        let mut fails = false;
        if b.fail_board.is_none_or(|a| a == address) {
            b.transactions.insert(counted, n + 1);
            fails = b.fail_from.is_some_and(|from| n >= from && n - from < b.fail_count);
        }
        if fails && !b.fail_after_effect {
            return Err(Nak);
        }
        if ![GROUND_ADDRESS, RAB_ADDRESS, LEDS_ADDRESS].contains(&address) {
            return Err(Nak);
        }
        // The boards' firmware handles one operation per transaction: a write, or a read of
        // the register the previous write selected (argos3-epuck never uses a repeated start).
        if operations.len() != 1 {
            return Err(Nak);
        }
        for op in operations {
            match op {
                Operation::Write(bytes) => b.write(address, bytes),
                Operation::Read(buf) => {
                    // The boards return the selected register, then (the range-and-bearing
                    // firmware's quirk) the same register again, then the next ones.
                    let first = b.selected.get(&address).copied().unwrap_or(0);
                    for (k, byte) in buf.iter_mut().enumerate() {
                        let register = first.wrapping_add(k.saturating_sub(1) as u8);
                        *byte = b.read(address, register);
                    }
                }
            }
        }
        if fails { Err(Nak) } else { Ok(()) }
    }
}

/// The sensor frame a base sends for `readings` (proximity and light through the calibration's
/// inverses), battery fine.
pub fn sensor_frame(readings: &Readings, calibration: &Calibration) -> SensorFrame {
    SensorFrame {
        proximity: calibration.proximity_raw(&readings.proximity),
        light: calibration.light_raw(&readings.light),
        battery_ok: 1,
        ..SensorFrame::default()
    }
}

/// What went wrong on the emulator's side.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Link {
    /// Nothing (or not all) arrived in time.
    Timeout {
        /// Bytes received.
        got: usize,
    },
    /// The other side closed the port.
    Closed,
}

/// The dsPIC base's end of the serial link.
#[derive(Debug)]
pub struct Dspic<P: Read + Write> {
    port: P,
    /// Every actuator frame received, in order.
    pub received: Vec<ActuatorFrame>,
}

impl<P: Read + Write> Dspic<P> {
    /// The base on `port` (the master side of a pty, with a short read timeout).
    pub fn new(port: P) -> Dspic<P> {
        Dspic { port, received: Vec::new() }
    }

    /// Reads exactly `buf.len()` bytes within `timeout`.
    pub fn read_exact(&mut self, buf: &mut [u8], timeout: Duration) -> Result<(), Link> {
        let start = Instant::now();
        let mut got = 0;
        while got < buf.len() {
            match self.port.read(&mut buf[got..]) {
                Ok(0) => return Err(Link::Closed),
                Ok(n) => got += n,
                Err(e) if matches!(e.kind(), std::io::ErrorKind::TimedOut | std::io::ErrorKind::WouldBlock) => {}
                // A pty master reads EIO once the slave side is closed.
                Err(_) => return Err(Link::Closed),
            }
            if got < buf.len() && start.elapsed() > timeout {
                return Err(Link::Timeout { got });
            }
        }
        Ok(())
    }

    /// Waits for the wake-up byte and the 4 configuration bytes; returns them.
    pub fn handshake(&mut self, timeout: Duration) -> Result<[u8; HANDSHAKE_LEN], Link> {
        let mut hello = [0u8; HANDSHAKE_LEN];
        self.read_exact(&mut hello, timeout)?;
        Ok(hello)
    }

    /// Sends raw bytes.
    pub fn send(&mut self, bytes: &[u8]) {
        self.port.write_all(bytes).and_then(|()| self.port.flush()).expect("writing to the pty");
    }

    /// Sends a sensor frame.
    pub fn send_frame(&mut self, frame: &SensorFrame) {
        self.send(&frame.encode());
    }

    /// Receives one actuator frame within `timeout` and records it.
    pub fn receive(&mut self, timeout: Duration) -> Result<ActuatorFrame, Link> {
        let mut b = [0u8; ACTUATOR_FRAME_LEN];
        self.read_exact(&mut b, timeout)?;
        let frame = ActuatorFrame::decode(&b);
        self.received.push(frame);
        Ok(frame)
    }

    /// Records actuator frames until `quiet` passes without one or the port closes.
    pub fn drain(&mut self, quiet: Duration) {
        while self.receive(quiet).is_ok() {}
    }
}

/// A sensor frame of random bytes (from `seed`) that no working base would send.
pub fn garbage(seed: u32) -> [u8; SENSOR_FRAME_LEN] {
    let mut x = seed;
    let mut b = [0u8; SENSOR_FRAME_LEN];
    for byte in &mut b {
        x = x.wrapping_mul(1_103_515_245).wrapping_add(12_345);
        *byte = (x >> 16) as u8;
    }
    assert!(SensorFrame::decode(&b).check().is_err());
    b
}

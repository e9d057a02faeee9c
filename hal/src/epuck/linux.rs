//! The Overo's transports: the UART to the dsPIC base and the I2C bus of the extension boards.

use std::time::Duration;

pub use linux_embedded_hal::I2cdev;
pub use serialport::TTYPort;

/// The base's serial port on the Overo.
pub const SERIAL_PORT: &str = "/dev/ttyS0";

/// The extension boards' I2C bus on the Overo.
pub const I2C_BUS: &str = "/dev/i2c-3";

/// A transport that cannot be opened.
#[derive(Debug, thiserror::Error)]
#[error("cannot open {what} {path}: {message}")]
pub struct OpenError {
    /// "the serial port" or "the I2C bus".
    pub what: &'static str,
    /// The device path.
    pub path: String,
    /// The system's reason.
    pub message: String,
}

/// Opens the base's serial port: 115200 baud, 8N1, raw, no flow control, exclusive, with a short
/// read timeout (the robot waits for frames in its own loop, up to its own deadline).
pub fn open_serial(path: &str) -> Result<TTYPort, OpenError> {
    serialport::new(path, 115_200)
        .data_bits(serialport::DataBits::Eight)
        .parity(serialport::Parity::None)
        .stop_bits(serialport::StopBits::One)
        .flow_control(serialport::FlowControl::None)
        .timeout(Duration::from_millis(10))
        .open_native()
        .map_err(|e| {
            let mut message = e.to_string();
            // The kernel's answer (ENOTTY) when the file is no terminal device (found by the
            // twenty-first probe: a controller file given as --serial was "Not a typewriter").
            if message.contains("Not a typewriter") || message.contains("Inappropriate ioctl") {
                message = format!(
                    "it is not a serial port (a terminal device such as {SERIAL_PORT} or /dev/ttyUSB0): {message}"
                );
            }
            OpenError { what: "the serial port", path: path.into(), message }
        })
}

/// Opens the I2C bus.
pub fn open_i2c(path: &str) -> Result<I2cdev, OpenError> {
    I2cdev::new(path).map_err(|e| {
        let mut message = e.to_string();
        // The kernel's answer when the file is not an I2C adapter.
        if message.starts_with("ENOTTY") {
            message.push_str(" (not an I2C adapter; the e-puck's boards are on /dev/i2c-3)");
        }
        OpenError { what: "the I2C bus", path: path.into(), message }
    })
}

//! A robot with no hardware: every reading is zero, every command is dropped. For dry runs of
//! the robot binary and for tests of the loop.

use std::convert::Infallible;

use crate::{Command, Readings, Robot};

/// The no-hardware back end.
#[derive(Debug, Default)]
pub struct NullRobot {
    id: u8,
    readings: Readings,
}

impl NullRobot {
    /// A null robot with id `id`.
    pub fn new(id: u8) -> NullRobot {
        NullRobot { id, ..NullRobot::default() }
    }
}

impl Robot for NullRobot {
    type Error = Infallible;

    fn id(&self) -> u8 {
        self.id
    }

    fn sense(&mut self) -> Result<&Readings, Infallible> {
        Ok(&self.readings)
    }

    fn act(&mut self, _command: &Command) -> Result<(), Infallible> {
        Ok(())
    }
}

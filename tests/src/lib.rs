//! Cross-crate integration tests (in `tests/`) and what they share: the byte-exact emulators of
//! the e-puck's boards ([`emulator`]) that let the real back end run without a robot.

pub mod emulator;

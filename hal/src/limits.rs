//! Numbers from users, checked where they are read: finite, in range, and sizes bounded before
//! anything is allocated. The command lines and the file readers of every crate use these, so
//! that a NaN, an infinity or a count of 2⁶⁴ is refused with the name of what it was, instead of
//! hanging, panicking or exhausting memory later.

use std::time::Duration;

/// Longest timeout, delay or run a user may give, in seconds: a week (beyond it, no timeout is
/// meant, and a `Duration` of it may not exist).
pub const MAX_SECONDS: f64 = 7.0 * 24.0 * 3600.0;

/// A number that is not acceptable where it was given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{what} is {value}, expected {expected}")]
pub struct Refused {
    /// What the number is (a flag, a field).
    pub what: String,
    /// The number as given.
    pub value: String,
    /// What would have been accepted.
    pub expected: String,
}

/// A number as an error message shows it: as written when it is of a size people write
/// (`35.5`, `0.001`), in scientific notation beyond that (`1e308`, `2.5e-12`), so that a huge
/// number given by mistake does not print as three hundred digits. (fsm-format, which does not
/// depend on this crate, has the same rule in `fsm_format::controller::shown`.)
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shown(pub f64);

impl std::fmt::Display for Shown {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let size = self.0.abs();
        if !self.0.is_finite() || size == 0.0 || (1e-4..1e9).contains(&size) {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:e}", self.0)
        }
    }
}

fn refuse(what: &str, value: impl std::fmt::Display, expected: impl Into<String>) -> Refused {
    Refused { what: what.to_string(), value: value.to_string(), expected: expected.into() }
}

/// `v` if it is finite.
pub fn finite(what: &str, v: f64) -> Result<f64, Refused> {
    if v.is_finite() { Ok(v) } else { Err(refuse(what, Shown(v), "a finite number")) }
}

/// `v` if it is finite and in [lo, hi].
pub fn within(what: &str, v: f64, lo: f64, hi: f64) -> Result<f64, Refused> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(refuse(what, Shown(v), format!("a number from {lo} to {hi}")))
    }
}

/// `seconds` if it is a whole number of control steps ([`crate::CONTROL_PERIOD`] each): how long
/// a run may last, on a robot as in a mission file.
pub fn whole_steps(what: &str, seconds: f64) -> Result<f64, Refused> {
    let exact = seconds * f64::from(crate::STEPS_PER_SECOND);
    let steps = exact.round();
    // Absolute: a week's 6 million steps still resolve to the step.
    if seconds.is_finite() && steps >= 1.0 && (exact - steps).abs() <= 1e-6 {
        Ok(seconds)
    } else {
        let step = 1.0 / f64::from(crate::STEPS_PER_SECOND);
        Err(refuse(what, Shown(seconds), format!("a whole number of control steps ({step} s each)")))
    }
}

/// `v` if it is finite and above 0.
pub fn positive(what: &str, v: f64) -> Result<f64, Refused> {
    if v.is_finite() && v > 0.0 { Ok(v) } else { Err(refuse(what, Shown(v), "a finite number above 0")) }
}

/// `v` if it is finite and at least 0.
pub fn non_negative(what: &str, v: f64) -> Result<f64, Refused> {
    if v.is_finite() && v >= 0.0 { Ok(v) } else { Err(refuse(what, Shown(v), "a finite number ≥ 0")) }
}

/// `n` if it is from 1 to `max` (a count that sizes something).
pub fn count(what: &str, n: u64, max: u64) -> Result<u64, Refused> {
    if (1..=max).contains(&n) { Ok(n) } else { Err(refuse(what, n, format!("a whole number from 1 to {max}"))) }
}

/// A duration of `seconds` if it is finite and from `min` to `max` seconds.
pub fn seconds(what: &str, seconds: f64, min: f64, max: f64) -> Result<Duration, Refused> {
    if seconds.is_finite() && seconds >= min && seconds <= max {
        Ok(Duration::from_secs_f64(seconds))
    } else {
        Err(refuse(what, Shown(seconds), format!("a number of seconds from {min} to {max}")))
    }
}

/// Reads a number written as text (a flag's value), naming `what` if it is not one.
pub fn parse<T: std::str::FromStr>(what: &str, text: &str, expected: &str) -> Result<T, Refused> {
    text.trim().parse().map_err(|_| refuse(what, format!("`{text}`"), expected))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_numbers_are_refused_with_their_name() {
        assert_eq!(finite("x", 1.5), Ok(1.5));
        let e = finite("--join-timeout", f64::NAN).unwrap_err().to_string();
        assert_eq!(e, "--join-timeout is NaN, expected a finite number");
        assert!(positive("p", 0.0).is_err() && positive("p", f64::INFINITY).is_err());
        assert!(non_negative("n", -1e-9).is_err() && non_negative("n", 0.0).is_ok());
        assert!(within("p", 1.0, 0.0, 1.0).is_ok() && within("p", 1.01, 0.0, 1.0).is_err());
        assert!(count("--runs", 0, 10).is_err() && count("--runs", u64::MAX, 1_000_000).is_err());
        assert_eq!(count("--runs", 7, 10), Ok(7));
        assert!(seconds("--timeout", f64::INFINITY, 0.001, 86_400.0).is_err());
        assert!(seconds("--timeout", -1.0, 0.001, 86_400.0).is_err());
        assert_eq!(seconds("t", 2.5, 0.001, 10.0), Ok(Duration::from_millis(2500)));
        let e = parse::<u64>("--runs", "many", "a whole number").unwrap_err().to_string();
        assert_eq!(e, "--runs is `many`, expected a whole number");
        let e = within("p", 1e308, 0.0, 1.0).unwrap_err().to_string();
        assert_eq!(e, "p is 1e308, expected a number from 0 to 1");
    }

    #[test]
    fn numbers_of_everyday_size_are_shown_as_written_and_others_in_scientific_notation() {
        let shown = |x: f64| Shown(x).to_string();
        assert_eq!(shown(35.5), "35.5");
        assert_eq!(shown(-0.001), "-0.001");
        assert_eq!(shown(0.0), "0");
        assert_eq!(shown(123_456_789.0), "123456789");
        assert_eq!(shown(1e12), "1e12");
        assert_eq!(shown(-2.5e-12), "-2.5e-12");
        assert_eq!(shown(f64::NAN), "NaN");
        assert_eq!(shown(f64::NEG_INFINITY), "-inf");
    }
}

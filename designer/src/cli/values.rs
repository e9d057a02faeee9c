//! Parsers of the command lines' numbers, on `hal::limits`: a flag's value is checked when it
//! is read (finite, in range, sizes bounded), so that `--runs 18446744073709551615` or
//! `--join-timeout nan` is refused at once with the flag's name instead of failing later.

use std::time::Duration;

use hal::limits;

/// Most runs of one evaluation (their scores and seeds take 16 bytes each).
pub(super) const MAX_RUNS: u64 = 10_000_000;
/// Most simulations of one design.
pub(super) const MAX_BUDGET: u64 = 1_000_000_000;
/// Most worker threads.
pub(super) const MAX_THREADS: u64 = 4096;

fn whole(text: &str, max: u64) -> Result<u64, String> {
    // The range in both messages: a number past u64 fails to parse, but is a whole number.
    let expected = format!("a whole number from 1 to {max}");
    let n: u64 = limits::parse("the value", text, &expected).map_err(|e| e.to_string())?;
    limits::count("the value", n, max).map_err(|e| e.to_string())
}

/// A number of runs: 1 to 10 million.
pub(super) fn runs(text: &str) -> Result<u64, String> {
    whole(text, MAX_RUNS)
}

/// A simulation budget: 1 to a billion.
pub(super) fn budget(text: &str) -> Result<u64, String> {
    whole(text, MAX_BUDGET)
}

/// A number of threads: 0 (one per core) to 4096.
pub(super) fn threads(text: &str) -> Result<usize, String> {
    if text.trim() == "0" {
        return Ok(0);
    }
    whole(text, MAX_THREADS).map(|n| n as usize).map_err(|e| format!("{e} (or 0: one per core)"))
}

/// A number of threads, at least one (`bench` measures each count it is given): 1 to 4096.
pub(super) fn some_threads(text: &str) -> Result<usize, String> {
    whole(text, MAX_THREADS).map(|n| n as usize)
}

/// A number of cores or of jobs at once, as `--threads` (a cluster's task or irace's
/// `parallel`): 1 to 4096.
pub(super) fn cores(text: &str) -> Result<usize, String> {
    some_threads(text)
}

/// irace's seed: a whole number from 0 to 2^31 − 2 (irace keeps its seeds below 2^31 − 1; a
/// larger one would have to be reduced, and two seeds would then be one).
pub(super) fn irace_seed(text: &str) -> Result<u64, String> {
    let max = crate::optimise::interop::MAX_IRACE_SEED;
    let expected = format!("a whole number from 0 to {max} (irace's seeds)");
    let n: u64 = limits::parse("the value", text, &expected).map_err(|e| e.to_string())?;
    if n > max {
        return Err(format!("the value is {n}, expected {expected}"));
    }
    Ok(n)
}

/// A seed, or a run's index: any whole number a 64-bit word holds, the range said when it is
/// not one (found by the nineteenth probe: "number too large to fit in target type").
pub(super) fn seed(text: &str) -> Result<u64, String> {
    from_zero(text, u64::MAX)
}

/// A whole number from 0 to `T`'s largest, the range said when it is not one (found by the
/// twentieth probe: "invalid digit found in string" for `--only abc`).
fn from_zero<T: std::str::FromStr + std::fmt::Display>(text: &str, largest: T) -> Result<T, String> {
    let expected = format!("a whole number from 0 to {largest}");
    limits::parse("the value", text, &expected).map_err(|e| e.to_string())
}

/// A design's index in a plan (`experiment --only`).
pub(super) fn index(text: &str) -> Result<usize, String> {
    from_zero(text, u32::MAX).map(|n| n as usize)
}

/// A TCP port (0: any free one).
pub(super) fn port(text: &str) -> Result<u16, String> {
    from_zero(text, u16::MAX)
}

/// A control step of a run.
pub(super) fn step(text: &str) -> Result<u32, String> {
    from_zero(text, u32::MAX)
}

/// A positive count of at most a million (rounds, instances, frames...).
pub(super) fn count(text: &str) -> Result<usize, String> {
    whole(text, 1_000_000).map(|n| n as usize)
}

/// A timeout: more than a millisecond, at most a week.
pub(super) fn timeout(text: &str) -> Result<Duration, String> {
    let s: f64 = limits::parse("the value", text, "a number of seconds").map_err(|e| e.to_string())?;
    limits::seconds("the value", s, 0.001, limits::MAX_SECONDS).map_err(|e| e.to_string())
}

/// Seconds from `lo` to `hi`.
fn seconds_within(text: &str, lo: f64, hi: f64) -> Result<f64, String> {
    let s: f64 = limits::parse("the value", text, "a number of seconds").map_err(|e| e.to_string())?;
    limits::within("the value", s, lo, hi).map_err(|e| e.to_string())
}

/// The delay to a swarm's start: 0 to a day, the furthest start a robot accepts
/// (`epuck-runtime run --start-at`).
pub(super) fn start_delay(text: &str) -> Result<f64, String> {
    seconds_within(text, 0.0, 24.0 * 3600.0)
}

/// How long a robot runs: one control step (0.1 s) to a week, in whole steps, what the robot
/// accepts (`epuck-runtime run --duration`).
pub(super) fn run_duration(text: &str) -> Result<f64, String> {
    let s = seconds_within(text, 0.1, limits::MAX_SECONDS)?;
    limits::whole_steps("the value", s).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_swarm_start_is_refused_where_the_robots_would_refuse_it() {
        assert_eq!(start_delay("5"), Ok(5.0));
        assert!(start_delay("100000").unwrap_err().contains("from 0 to 86400"));
        assert!(run_duration("0").unwrap_err().contains("from 0.1 to"));
        assert_eq!(run_duration("120"), Ok(120.0));
        assert!(run_duration("0.15").unwrap_err().contains("a whole number of control steps (0.1 s each)"));
    }

    #[test]
    fn absurd_numbers_are_refused_when_read() {
        assert_eq!(runs("10"), Ok(10));
        assert!(runs("0").is_err() && runs("18446744073709551615").is_err() && runs("4000000000").is_err());
        assert!(runs("-1").unwrap_err().contains("expected a whole number"));
        assert!(budget("18446744073709551615").is_err());
        assert!(budget("99999999999999999999").unwrap_err().contains("from 1 to 1000000000"), "past u64");
        assert!(threads("100000").unwrap_err().contains("or 0: one per core"));
        assert!(some_threads("0").unwrap_err().contains("from 1 to 4096"));
        assert_eq!(threads("0"), Ok(0));
        assert!(threads("100000").is_err());
        // `--parallel` and `--cpus-per-task` (left from the seventh probe: 100000 was taken).
        assert!(cores("100000").unwrap_err().contains("from 1 to 4096"));
        assert_eq!(cores("16"), Ok(16));
        for bad in ["nan", "inf", "-1", "0", "1e300"] {
            assert!(timeout(bad).is_err(), "{bad}");
        }
        assert_eq!(timeout("2.5"), Ok(Duration::from_millis(2500)));
        assert!(start_delay("inf").is_err() && start_delay("-5").is_err() && start_delay("0") == Ok(0.0));
    }
}

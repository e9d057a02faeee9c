//! A progress line on stderr for long commands.

use std::time::{Duration, Instant};

use crate::optimise::design::{Best, Progress};

/// A progress line on stderr: redrawn in place on a terminal, every 15 s otherwise.
pub(super) struct Line {
    start: Instant,
    last: Option<Instant>,
    tty: bool,
    /// The last update, where it was not shown (too soon after the one before).
    unshown: Option<String>,
}

impl Progress for Line {
    fn update(&mut self, used: u64, budget: u64, simulated: u64, phase: &str, best: Option<Best>) {
        let every = if self.tty { Duration::from_millis(200) } else { Duration::from_secs(15) };
        let text = self.text(simulated, used, budget, phase, best);
        if self.last.is_some_and(|t| t.elapsed() < every) && used < budget {
            self.unshown = Some(text);
            return;
        }
        self.last = Some(Instant::now());
        self.show(&text);
    }
}

impl Line {
    /// A line that redraws in place on a terminal (`tty`), or prints every 15 s otherwise.
    pub(super) fn new(tty: bool) -> Line {
        // Redrawn in place is no JSON line.
        Line { start: Instant::now(), last: None, tty: tty && !super::logging::json(), unshown: None }
    }

    /// Restarts the clock (a new design of an experiment).
    pub(super) fn restart(&mut self) {
        *self = Line { tty: self.tty, ..Line::new(false) };
    }

    /// The line after `simulated` simulations of this process, `used` of `budget` in all.
    fn text(&self, simulated: u64, used: u64, budget: u64, phase: &str, best: Option<Best>) -> String {
        let fraction = used as f64 / budget.max(1) as f64;
        let elapsed = self.start.elapsed().as_secs_f64();
        let eta = eta(elapsed, simulated, budget.saturating_sub(used));
        let bar: String = (0..30).map(|i| if (i as f64) < fraction * 30.0 { '#' } else { '.' }).collect();
        let best = best_text(best);
        format!(
            "[{bar}] {:>5.1}% {used}/{budget} sims  {phase}  best {best}  elapsed {}  ETA {}",
            fraction * 100.0,
            clock(elapsed),
            eta.map_or_else(|| "-".to_string(), clock)
        )
    }

    fn show(&mut self, text: &str) {
        self.unshown = None;
        if self.tty {
            hal::host::say_on_stderr(format_args!("\r{text}\x1b[K"));
        } else {
            say(text);
        }
    }

    /// Shows the last update if it was held back, so that the line ends on the job's last
    /// state (a design may end short of its budget, where no update is held back).
    pub(super) fn finish(&mut self) {
        if let Some(text) = self.unshown.take() {
            self.show(&text);
        }
    }
}

/// A progress line on stderr: as it reads, or as a JSON object where diagnostics are JSON lines
/// (`--log-format json`), so that a collector reads every line.
pub(super) fn say(text: &str) {
    // Written here, not through `tracing`: progress stays under -q, as in text. A stderr that
    // cannot be written (a closed pipe) must not end a design.
    let line = if super::logging::json() {
        use tracing_subscriber::fmt::time::FormatTime as _;
        let mut timestamp = String::new();
        let _ = tracing_subscriber::fmt::time::SystemTime
            .format_time(&mut tracing_subscriber::fmt::format::Writer::new(&mut timestamp));
        let fields = serde_json::json!({"message": text.trim(), "progress": true});
        serde_json::json!({"timestamp": timestamp, "level": "INFO", "fields": fields, "target": "gianduja::progress"})
            .to_string()
    } else {
        text.to_string()
    };
    hal::host::say_on_stderr(format_args!("{line}\n"));
}

/// The seconds left at the rate of this process so far: `simulated` simulations in `elapsed`
/// seconds, `left` to run. None before the first simulation (a resumed design replays its
/// checkpoint's runs in no time, so its rate is not the fraction done over the time taken).
fn eta(elapsed: f64, simulated: u64, left: u64) -> Option<f64> {
    (simulated > 0).then(|| elapsed / simulated as f64 * left as f64)
}

/// "best 31293.4 (mean of 24 runs)": the elite's mean, which moves as it gets more runs.
fn best_text(best: Option<Best>) -> String {
    match best {
        None => "-".into(),
        Some(Best { score, runs: 0 }) => format!("{score:.1}"),
        Some(Best { score, runs: 1 }) => format!("{score:.1} (1 run)"),
        Some(Best { score, runs }) => format!("{score:.1} (mean of {runs} runs)"),
    }
}

/// Hours and minutes, or minutes and seconds.
pub(super) fn clock(seconds: f64) -> String {
    let s = seconds.round() as u64;
    if s >= 3600 { format!("{}h{:02}m", s / 3600, (s % 3600) / 60) } else { format!("{}m{:02}s", s / 60, s % 60) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_best_says_what_it_is_a_mean_of() {
        assert_eq!(best_text(None), "-");
        assert_eq!(best_text(Some(Best { score: 31293.44, runs: 24 })), "31293.4 (mean of 24 runs)");
        assert_eq!(best_text(Some(Best { score: 5.0, runs: 1 })), "5.0 (1 run)");
        assert_eq!(clock(3725.0), "1h02m");
        assert_eq!(clock(61.0), "1m01s");
    }

    #[test]
    fn a_resumed_design_s_eta_counts_only_what_this_process_ran() {
        assert_eq!(eta(10.0, 0, 500), None);
        assert_eq!(eta(10.0, 100, 500), Some(50.0));
        // Resumed at 900 of 1000 (replayed, none simulated yet): no ETA yet.
        let line = Line::new(false);
        assert!(line.text(0, 900, 1000, "iteration 3", None).ends_with("ETA -"));
        assert!(!line.text(50, 950, 1000, "iteration 3", None).ends_with("ETA -"));
    }
}

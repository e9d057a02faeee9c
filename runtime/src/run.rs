//! The control loop: [`tick`] once, or [`run`] every 100 ms until told to stop.
//!
//! Whatever ends a run (the step budget, the stop flag, an error of the robot, a panic), the
//! last thing sent to the robot is a stop of its wheels ([`Robot::halt`]); a run that ends
//! says whether it was sent ([`RunError::wheels_stopped`]), and a guard sends it when a panic
//! unwinds the loop.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use hal::rng::Draw;
use hal::{Command, Robot};

use crate::Executor;

/// Sense, step, act: one control step on `robot`.
pub fn tick<R: Robot + ?Sized, G: Draw + ?Sized>(
    robot: &mut R,
    executor: &mut Executor,
    rng: &mut G,
) -> Result<Command, R::Error> {
    let readings = robot.sense_for(executor.needs())?;
    let command = executor.step(readings, rng);
    robot.act(&command)?;
    Ok(command)
}

/// Where time comes from: the system clock on a robot, a scripted one in tests.
pub trait Clock {
    /// Time since an arbitrary origin fixed for the clock's life.
    fn now(&self) -> Duration;
    /// Returns at or after `deadline` (immediately if it has passed).
    fn sleep_until(&self, deadline: Duration);
}

/// The monotonic system clock.
#[derive(Debug, Clone, Copy)]
pub struct SystemClock {
    origin: Instant,
}

impl SystemClock {
    /// A clock whose origin is now.
    pub fn new() -> SystemClock {
        SystemClock { origin: Instant::now() }
    }
}

impl Default for SystemClock {
    fn default() -> Self {
        SystemClock::new()
    }
}

impl Clock for SystemClock {
    fn now(&self) -> Duration {
        self.origin.elapsed()
    }

    fn sleep_until(&self, deadline: Duration) {
        if let Some(wait) = deadline.checked_sub(self.now()) {
            std::thread::sleep(wait);
        }
    }
}

/// How long and how fast to run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunOptions {
    /// Control period (100 ms on the e-puck).
    pub period: Duration,
    /// Stop after this many steps (`None`: until the stop flag).
    pub max_steps: Option<u64>,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions { period: hal::CONTROL_PERIOD, max_steps: None }
    }
}

/// Why a run ended normally.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ended {
    /// The step budget was used up.
    Steps,
    /// The stop flag was raised.
    Stopped,
}

/// What a finished run did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunReport {
    /// Steps executed.
    pub steps: u64,
    /// Steps that ended after their period's deadline.
    pub overruns: u64,
    /// The largest lateness of an overrun step.
    pub worst_overrun: Duration,
    /// Why it ended.
    pub ended: Ended,
}

/// A run that ended on a robot error, or whose last stop could not be sent.
#[derive(Debug)]
pub struct RunError<E> {
    /// The step at which it failed, counted from 1 as the status file and the step log count
    /// them (where only the last stop failed: the steps run).
    pub step: u64,
    /// What the robot reported.
    pub source: E,
    /// Whether the stop that ends every run reached the robot ([`Robot::halt`]). Where it did
    /// not (the link that failed the step failed the stop too), the wheels may still turn.
    pub wheels_stopped: bool,
    /// Whether the steps all went well and only that stop failed (`source` is its error).
    pub only_the_stop: bool,
}

impl<E: std::fmt::Display> std::fmt::Display for RunError<E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.only_the_stop {
            return write!(
                f,
                "after {} steps, the stop could not be sent: {}: the wheels may still be turning",
                self.step, self.source
            );
        }
        write!(f, "step {}: {}", self.step, self.source)?;
        if self.wheels_stopped {
            write!(f, "; wheels stopped")
        } else {
            write!(f, "; the stop could not be sent either: the wheels may still be turning")
        }
    }
}

impl<E: std::error::Error + 'static> std::error::Error for RunError<E> {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.source)
    }
}

/// Stops the robot's wheels ([`Robot::halt`]) when dropped, on every exit path including
/// panics; a run that ends by itself stops them through [`StopGuard::halt`], which says whether
/// the stop was sent.
struct StopGuard<'a, R: Robot + ?Sized> {
    robot: &'a mut R,
    halted: bool,
}

impl<R: Robot + ?Sized> StopGuard<'_, R> {
    fn halt(&mut self) -> Result<(), R::Error> {
        self.halted = true;
        self.robot.halt()
    }
}

impl<R: Robot + ?Sized> Drop for StopGuard<'_, R> {
    fn drop(&mut self) {
        if !self.halted {
            // A panic: nothing is left to report the stop to.
            let _ = self.robot.halt();
        }
    }
}

/// What one step of [`run_observed`] did, for logs and status files.
#[derive(Debug)]
pub struct StepDone<'a> {
    /// Steps executed so far, this one included.
    pub steps: u64,
    /// What the robot sensed for this step.
    pub readings: &'a hal::Readings,
    /// The command sent.
    pub command: Command,
    /// The executor after the step (its current state, ...).
    pub executor: &'a Executor,
    /// How late the step ended, if it overran its period.
    pub late: Option<Duration>,
    /// Whether the robot said its battery was low ([`Robot::battery_low`]).
    pub battery_low: bool,
}

/// Runs `executor` on `robot`, one [`tick`] per period, on absolute deadlines (start + k·period)
/// so that the schedule does not drift. A step that ends after its deadline is an overrun: the
/// next step starts at once, and if a whole period was lost the schedule restarts from now
/// instead of catching up in a burst.
pub fn run<R, G, C>(
    robot: &mut R,
    executor: &mut Executor,
    rng: &mut G,
    clock: &C,
    options: RunOptions,
    stop: &AtomicBool,
) -> Result<RunReport, RunError<R::Error>>
where
    R: Robot + ?Sized,
    G: Draw + ?Sized,
    C: Clock + ?Sized,
{
    run_observed(robot, executor, rng, clock, options, stop, &mut |_| {})
}

/// [`run`], calling `observe` after every step.
pub fn run_observed<R, G, C>(
    robot: &mut R,
    executor: &mut Executor,
    rng: &mut G,
    clock: &C,
    options: RunOptions,
    stop: &AtomicBool,
    observe: &mut dyn FnMut(&StepDone<'_>),
) -> Result<RunReport, RunError<R::Error>>
where
    R: Robot + ?Sized,
    G: Draw + ?Sized,
    C: Clock + ?Sized,
{
    let mut guard = StopGuard { robot, halted: false };
    let ran = steps(guard.robot, executor, rng, clock, options, stop, observe);
    let halted = guard.halt();
    match (ran, halted) {
        (Ok(report), Ok(())) => Ok(report),
        (Ok(report), Err(source)) => {
            Err(RunError { step: report.steps, source, wheels_stopped: false, only_the_stop: true })
        }
        (Err((step, source)), halted) => {
            Err(RunError { step, source, wheels_stopped: halted.is_ok(), only_the_stop: false })
        }
    }
}

/// The steps of [`run_observed`], until the step budget, the stop flag or a robot error (the
/// step it failed at, and why).
fn steps<R, G, C>(
    robot: &mut R,
    executor: &mut Executor,
    rng: &mut G,
    clock: &C,
    options: RunOptions,
    stop: &AtomicBool,
    observe: &mut dyn FnMut(&StepDone<'_>),
) -> Result<RunReport, (u64, R::Error)>
where
    R: Robot + ?Sized,
    G: Draw + ?Sized,
    C: Clock + ?Sized,
{
    let mut report = RunReport { steps: 0, overruns: 0, worst_overrun: Duration::ZERO, ended: Ended::Steps };
    let mut origin = clock.now();
    let mut k: u32 = 0;
    let mut readings = hal::Readings::default();
    loop {
        if options.max_steps.is_some_and(|max| report.steps >= max) {
            report.ended = Ended::Steps;
            return Ok(report);
        }
        if stop.load(Ordering::SeqCst) {
            report.ended = Ended::Stopped;
            return Ok(report);
        }
        // tick(), keeping the readings for `observe`; this step's number, from 1.
        let at = report.steps + 1;
        let sensed = robot.sense_for(executor.needs()).map_err(|source| (at, source))?;
        readings.clone_from(sensed);
        let command = executor.step(&readings, rng);
        robot.act(&command).map_err(|source| (at, source))?;
        report.steps += 1;
        k += 1;
        let deadline = origin + options.period * k;
        let now = clock.now();
        let late = (now > deadline).then(|| now - deadline);
        let battery_low = robot.battery_low();
        observe(&StepDone { steps: report.steps, readings: &readings, command, executor, late, battery_low });
        if let Some(late) = late {
            report.overruns += 1;
            report.worst_overrun = report.worst_overrun.max(late);
            if late >= options.period {
                origin = now;
                k = 0;
            }
        } else {
            clock.sleep_until(deadline);
        }
    }
}

//! The timed loop on a scripted clock: no drift, overruns, the stop flag, and the wheels
//! stopped on every exit path.

use std::cell::{Cell, RefCell};
use std::rc::Rc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use fsm_format::{Method, automode};
use hal::rng::generator;
use hal::{Command, Readings, Robot};
use runtime::run::{Clock, Ended};
use runtime::{Executor, RunOptions, run};

/// A clock that only moves when told to: by sleeping, or by a robot that "takes time".
#[derive(Default)]
struct FakeClock {
    now: Cell<Duration>,
}

impl Clock for FakeClock {
    fn now(&self) -> Duration {
        self.now.get()
    }
    fn sleep_until(&self, deadline: Duration) {
        self.now.set(self.now.get().max(deadline));
    }
}

#[derive(Debug, thiserror::Error)]
#[error("link lost")]
struct LinkLost;

/// A robot whose sensing costs `cost` of clock time, failing or panicking at a given step.
struct Mock<'c> {
    clock: &'c FakeClock,
    cost: Vec<Duration>,
    readings: Readings,
    sensed_at: Vec<Duration>,
    acted: Rc<RefCell<Vec<Command>>>,
    fail_at: Option<usize>,
    panic_at: Option<usize>,
    raise_stop_at: Option<(usize, &'c AtomicBool)>,
    /// The link is dead for the final stop too.
    halt_fails: bool,
}

impl<'c> Mock<'c> {
    fn new(clock: &'c FakeClock, cost: Vec<Duration>) -> Mock<'c> {
        Mock {
            clock,
            cost,
            readings: Readings::default(),
            sensed_at: Vec::new(),
            acted: Rc::default(),
            fail_at: None,
            panic_at: None,
            raise_stop_at: None,
            halt_fails: false,
        }
    }
}

impl Robot for Mock<'_> {
    type Error = LinkLost;
    fn id(&self) -> u8 {
        1
    }
    fn sense(&mut self) -> Result<&Readings, LinkLost> {
        let step = self.sensed_at.len();
        self.sensed_at.push(self.clock.now());
        if self.panic_at == Some(step) {
            panic!("driver bug");
        }
        if self.fail_at == Some(step) {
            return Err(LinkLost);
        }
        if let Some((at, flag)) = self.raise_stop_at
            && at == step
        {
            flag.store(true, Ordering::SeqCst);
        }
        let cost = self.cost[step % self.cost.len()];
        self.clock.now.set(self.clock.now() + cost);
        Ok(&self.readings)
    }
    fn act(&mut self, command: &Command) -> Result<(), LinkLost> {
        self.acted.borrow_mut().push(*command);
        Ok(())
    }
    fn halt(&mut self) -> Result<(), LinkLost> {
        if self.halt_fails {
            return Err(LinkLost);
        }
        self.act(&Command::STOP)
    }
}

fn explorer() -> Executor {
    let c = automode::parse(Method::Gianduja, "--nstates 1 --s0 0 --rwm0 5 --brd0 85", Default::default())
        .unwrap()
        .controller;
    Executor::new(&c, 1).unwrap()
}

fn ms(n: u64) -> Duration {
    Duration::from_millis(n)
}

#[test]
fn steps_start_on_the_period_grid_without_drift() {
    let clock = FakeClock::default();
    let mut robot = Mock::new(&clock, vec![ms(30), ms(70), ms(5)]);
    let stop = AtomicBool::new(false);
    let options = RunOptions { period: ms(100), max_steps: Some(50) };
    let report = run(&mut robot, &mut explorer(), &mut generator(1), &clock, options, &stop).unwrap();
    assert_eq!((report.steps, report.overruns, report.ended), (50, 0, Ended::Steps));
    let expected: Vec<Duration> = (0..50).map(|k| ms(100 * k)).collect();
    assert_eq!(robot.sensed_at, expected);
    // 50 controller commands, then the stop command.
    let acted = robot.acted.borrow();
    assert_eq!(acted.len(), 51);
    assert_eq!(acted[0], Command { left_m_s: 0.12, right_m_s: 0.12, broadcast: 85 });
    assert_eq!(*acted.last().unwrap(), Command::STOP);
}

#[test]
fn an_overrun_is_counted_and_the_schedule_resumes_without_catching_up() {
    let clock = FakeClock::default();
    // Step 2 takes 250 ms: more than a whole period late, so the grid restarts from its end.
    let mut robot = Mock::new(&clock, vec![ms(10), ms(10), ms(250), ms(10), ms(10)]);
    let options = RunOptions { period: ms(100), max_steps: Some(5) };
    let report = run(&mut robot, &mut explorer(), &mut generator(1), &clock, options, &AtomicBool::new(false)).unwrap();
    assert_eq!((report.overruns, report.worst_overrun), (1, ms(150)));
    assert_eq!(robot.sensed_at, [ms(0), ms(100), ms(200), ms(450), ms(550)]);
    // A small overrun (40 ms late) starts the next step at once and keeps the grid.
    let clock = FakeClock::default();
    let mut robot = Mock::new(&clock, vec![ms(10), ms(140), ms(10), ms(10)]);
    let options = RunOptions { period: ms(100), max_steps: Some(4) };
    let report = run(&mut robot, &mut explorer(), &mut generator(1), &clock, options, &AtomicBool::new(false)).unwrap();
    assert_eq!((report.overruns, report.worst_overrun), (1, ms(40)));
    assert_eq!(robot.sensed_at, [ms(0), ms(100), ms(240), ms(300)]);
}

#[test]
fn the_stop_flag_ends_the_run_and_stops_the_wheels() {
    let clock = FakeClock::default();
    let stop = AtomicBool::new(false);
    let mut robot = Mock::new(&clock, vec![ms(1)]);
    robot.raise_stop_at = Some((3, &stop));
    let report = run(&mut robot, &mut explorer(), &mut generator(1), &clock, RunOptions::default(), &stop).unwrap();
    assert_eq!((report.steps, report.ended), (4, Ended::Stopped));
    assert_eq!(*robot.acted.borrow().last().unwrap(), Command::STOP);
}

#[test]
fn a_robot_error_ends_the_run_with_the_wheels_stopped() {
    let clock = FakeClock::default();
    let mut robot = Mock::new(&clock, vec![ms(1)]);
    robot.fail_at = Some(2);
    let err =
        run(&mut robot, &mut explorer(), &mut generator(1), &clock, RunOptions::default(), &AtomicBool::new(false))
            .unwrap_err();
    assert_eq!(err.to_string(), "step 3: link lost; wheels stopped");
    assert!(err.wheels_stopped);
    let acted = robot.acted.borrow();
    assert_eq!(acted.len(), 3);
    assert_eq!(acted[2], Command::STOP);
}

#[test]
fn a_stop_that_cannot_be_sent_is_not_called_sent() {
    // Found by a review: the stop's own failure was dropped, and the run said "wheels stopped".
    let clock = FakeClock::default();
    let mut robot = Mock::new(&clock, vec![ms(1)]);
    robot.fail_at = Some(2);
    robot.halt_fails = true;
    let err =
        run(&mut robot, &mut explorer(), &mut generator(1), &clock, RunOptions::default(), &AtomicBool::new(false))
            .unwrap_err();
    assert!(!err.wheels_stopped);
    assert_eq!(
        err.to_string(),
        "step 3: link lost; the stop could not be sent either: the wheels may still be turning"
    );
    // A run that ends by itself and cannot stop the wheels fails too.
    let mut robot = Mock::new(&clock, vec![ms(1)]);
    robot.halt_fails = true;
    let options = RunOptions { period: ms(100), max_steps: Some(3) };
    let err =
        run(&mut robot, &mut explorer(), &mut generator(1), &clock, options, &AtomicBool::new(false)).unwrap_err();
    assert_eq!((err.step, err.wheels_stopped, err.only_the_stop), (3, false, true));
    assert_eq!(
        err.to_string(),
        "after 3 steps, the stop could not be sent: link lost: the wheels may still be turning"
    );
}

#[test]
fn a_panic_inside_the_loop_still_stops_the_wheels() {
    let clock = FakeClock::default();
    let mut robot = Mock::new(&clock, vec![ms(1)]);
    robot.panic_at = Some(3);
    let acted = robot.acted.clone();
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        run(&mut robot, &mut explorer(), &mut generator(1), &clock, RunOptions::default(), &AtomicBool::new(false))
    }));
    assert!(outcome.is_err());
    let acted = acted.borrow();
    assert_eq!(acted.len(), 4);
    assert_eq!(acted[3], Command::STOP);
}

#[test]
fn same_seed_same_commands() {
    let commands = |seed| {
        let clock = FakeClock::default();
        let mut robot = Mock::new(&clock, vec![ms(1)]);
        robot.readings.proximity = [0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3];
        let options = RunOptions { period: ms(100), max_steps: Some(40) };
        run(&mut robot, &mut explorer(), &mut generator(seed), &clock, options, &AtomicBool::new(false)).unwrap();

        robot.acted.borrow().clone()
    };
    assert_eq!(commands(7), commands(7));
    assert_ne!(commands(7), commands(8));
}

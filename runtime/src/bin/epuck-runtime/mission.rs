//! `run`: a controller on a back end, until its duration, a signal or an error, with its status
//! file and its step log; the wheels stop whatever happens.

use std::cell::RefCell;
use std::path::PathBuf;
use std::sync::atomic::Ordering;

use fsm_format::{Controller, binary};
use hal::Robot;
use hal::host::{hostname, id_from_hostname, unix_ms};
use hal::lockstep::{LinkError, LockstepRobot};
use hal::null::NullRobot;
use hal::rng::{generator, robot_seed};
use runtime::run::{Ended, RunOptions, StepDone, SystemClock};
use runtime::{Executor, tick};

use crate::cli::{Backend, Failure, RunArgs, WHEELS_MAY_TURN, failed, usage};
use crate::signals::STOP;
use crate::status::{Claim, MAX_START_DELAY, State, Status, idle_until};
use crate::steplog::StepLog;

/// `epuck-runtime run`.
pub(crate) fn run(a: &RunArgs) -> Result<(), Failure> {
    let controller = crate::load(&a.file, a.method)?;
    if let Backend::Sim(address) = &a.backend {
        return lockstep(address, a, &controller);
    }
    // Before anything moves: a signal must be able to stop the wheels.
    crate::signals::install().map_err(failed)?;
    let run = Run::new(a, &controller)?;
    match a.backend {
        Backend::Null => {
            let mut robot = NullRobot::new(run.id);
            run.go(&mut robot, &controller)
        }
        Backend::Epuck => {
            let mut robot = match crate::board::start(&a.board, run.id, Some(&controller)) {
                Ok(robot) => robot,
                // A signal while the base was being woken up stopped the run, as one before the
                // start time does; it did not fail.
                Err(_) if STOP.load(Ordering::SeqCst) => {
                    let message = format!("robot {}: stopped by a signal while waking the base up", run.id);
                    run.record_stop(&message);
                    return run.say(&message);
                }
                Err(f) => {
                    run.record_failure(&f.message);
                    return Err(f);
                }
            };
            run.go(&mut robot, &controller)
            // Dropping the robot sends the base its reset frame.
        }
        Backend::Sim(_) => unreachable!("handled above"),
    }
}

/// One robot of a `gianduja sim-serve` world: the simulator sets the pace.
fn lockstep(address: &str, a: &RunArgs, controller: &Controller) -> Result<(), Failure> {
    // A signal ends this robot's part between steps, with exit status 0 as on a real robot.
    crate::signals::install().map_err(failed)?;
    let mut robot = match LockstepRobot::connect_stoppable(address, a.timeout, Some(&STOP)) {
        Ok(robot) => robot,
        // A signal while a server that took the connection has not welcomed it.
        Err(LinkError::Stopped) => return crate::out("stopped by a signal before the run began\n"),
        Err(e) => return Err(failed(format!("cannot join the simulator at {address}: {e}"))),
    };
    let mut executor = Executor::new(controller, robot.id()).map_err(|e| failed(e.to_string()))?;
    let mut rng = generator(robot.controller_seed());
    // Between steps, or while waiting for the server (its first reading comes once the swarm
    // has filled: a robot stopped before it leaves a place the server frees).
    let stopped = |robot: &LockstepRobot| {
        let how = if robot.sensed() == 0 { " before the run began" } else { "; the simulator goes on without it" };
        crate::out(&format!("robot {}: stopped by a signal{how}\n", robot.id()))
    };
    loop {
        if STOP.load(Ordering::SeqCst) {
            return stopped(&robot);
        }
        match tick(&mut robot, &mut executor, &mut rng) {
            Ok(_) => {}
            Err(LinkError::Stopped) => return stopped(&robot),
            Err(LinkError::Finished(score)) => {
                let score = hal::limits::Shown(score);
                return crate::out(&format!("robot {}: run over, mission score {score}\n", robot.id()));
            }
            // Not a score to report: scripts that read the robots' output must not take it.
            Err(e) => return Err(failed(format!("robot {}: {e}", robot.id()))),
        }
    }
}

/// A timed run on a robot of this process (null or real), with its status file.
struct Run {
    id: u8,
    seed: u64,
    max_steps: Option<u64>,
    start_at_ms: Option<u64>,
    status_path: Option<PathBuf>,
    status: RefCell<Status>,
    /// Why the status file could not be written, once it could not: the run stops (a robot
    /// whose status nobody can read must not keep moving).
    status_broken: RefCell<Option<String>>,
    steps_log: Option<RefCell<StepLog>>,
    /// This run's hold on its status file and step log.
    _claims: Vec<Claim>,
}

/// The robot's id: `--id`, 0 for a dry run, else the number of its `epuckNN` hostname.
fn robot_id(a: &RunArgs) -> Result<u8, Failure> {
    match (a.board.id, &a.backend) {
        (Some(id), _) => Ok(id),
        (None, Backend::Null) => Ok(0),
        (None, _) => {
            let name = hostname().unwrap_or_default();
            id_from_hostname(&name).ok_or_else(|| {
                usage(format!("cannot tell the robot id from the hostname `{name}` (expected epuckNN): give --id"))
            })
        }
    }
}

/// Refuses a `--start-at` (Unix milliseconds) that is no time in milliseconds, or further away
/// than [`MAX_START_DELAY`] by this robot's clock.
fn check_start_at(at: u64) -> Result<(), Failure> {
    let now = unix_ms();
    // 10¹² ms is September 2001: a smaller number is a time in seconds, or no time.
    if at < 1_000_000_000_000 {
        return Err(usage(format!(
            "--start-at {at} is before September 2001 in milliseconds (it is now {now}): is it in seconds?"
        )));
    }
    if at > now + MAX_START_DELAY.as_millis() as u64 {
        return Err(usage(format!(
            "--start-at {at} is more than {} hours away (it is now {now} by this robot's clock): is it in \
             milliseconds, and is this robot's clock set (NTP)?",
            MAX_START_DELAY.as_secs() / 3600
        )));
    }
    // As far the other way (found by the twenty-fifth probe: 25 years ago ran at once): a
    // start agreed a day ago is no start to keep, or this robot's clock is wrong.
    if at + (MAX_START_DELAY.as_millis() as u64) < now {
        return Err(usage(format!(
            "--start-at {at} is more than {} hours ago (it is now {now} by this robot's clock): is this robot's \
             clock set (NTP)?",
            MAX_START_DELAY.as_secs() / 3600
        )));
    }
    Ok(())
}

/// Checks the run's output files (the status file, the step log) against the controller and
/// each other, claims them for the run (no other run may write them meanwhile), and creates
/// the step log.
fn claim_outputs(a: &RunArgs) -> Result<(Vec<Claim>, Option<RefCell<StepLog>>), Failure> {
    // A status file or step log written over the controller (or over each other) would
    // destroy it.
    let mut files: Vec<(&str, &std::path::Path)> = vec![("the controller", std::path::Path::new(&a.file))];
    files.extend(a.status.as_deref().map(|p| ("--status", p)));
    files.extend(a.steps_log.as_deref().map(|p| ("--steps", p)));
    for &(what, path) in &files[1..] {
        hal::host::not_a_dash(what, path).map_err(usage)?;
    }
    hal::host::distinct_files(&files).map_err(usage)?;
    if let Some(path) = a.steps_log.as_deref().filter(|p| hal::host::named_fifo(p)) {
        return Err(usage(format!(
            "--steps {} is a named FIFO: the robot would wait there for a reader; give a file",
            hal::host::shown(path)
        )));
    }
    // A step log or a status file is replaced by the run: never a file of another kind.
    if let Some(path) = a.steps_log.as_deref() {
        hal::host::refuse_anothers("--steps", path, "a step log", StepLog::is_one).map_err(usage)?;
    }
    if let Some(path) = a.status.as_deref() {
        hal::host::refuse_anothers("--status", path, "a status file", Status::is_one).map_err(usage)?;
    }
    let mut claims = Vec::new();
    for (what, path) in files.iter().skip(1) {
        claims.extend(Claim::take(what, path).map_err(usage)?);
    }
    let steps_log = match &a.steps_log {
        Some(path) => Some(RefCell::new(StepLog::create(path).map_err(|e| {
            let shown = hal::host::shown(path);
            if e.kind() == std::io::ErrorKind::WouldBlock {
                usage(format!(
                    "--steps {shown} is written by another epuck-runtime that is still running (under this \
                     name or another: a hard link): stop that one first, or give another file"
                ))
            } else {
                failed(format!("cannot create the step log {shown}: {e}"))
            }
        })?)),
        None => None,
    };
    Ok((claims, steps_log))
}

impl Run {
    /// Prints how the run ended: on standard output, or on standard error where the step log or
    /// the status file is standard output (found by the twenty-second probe: the line ended
    /// `--steps /dev/stdout`'s JSON Lines).
    fn say(&self, message: &str) -> Result<(), Failure> {
        let mut logs = self.status_path.iter().cloned().chain(self.steps_log.iter().map(|l| l.borrow().path.clone()));
        if logs.any(|p| hal::host::standard_stream(&p) == Some(hal::host::Stream::Out)) {
            hal::host::say_on_stderr(format_args!("{message}\n"));
            Ok(())
        } else {
            crate::out(&format!("{message}\n"))
        }
    }

    fn new(a: &RunArgs, controller: &Controller) -> Result<Run, Failure> {
        let id = robot_id(a)?;
        if let Some(at) = a.start_at_ms {
            check_start_at(at)?;
        }
        let (claims, steps_log) = claim_outputs(a)?;
        let status = Status {
            pid: std::process::id(),
            robot: id,
            controller: std::fs::canonicalize(&a.file).map_or(a.file.clone(), |p| p.display().to_string()),
            method: controller.method.name().to_string(),
            checksum: binary::checksum(controller),
            state: State::Starting,
            step: 0,
            pfsm_state: None,
            started_unix_ms: a.start_at_ms.unwrap_or_else(unix_ms),
            message: String::new(),
            battery_low: false,
        };
        let run = Run {
            id,
            seed: a.seed,
            max_steps: a.max_steps,
            start_at_ms: a.start_at_ms,
            status_path: a.status.clone(),
            status: RefCell::new(status),
            status_broken: RefCell::new(None),
            steps_log,
            _claims: claims,
        };
        run.update(|_| {});
        if let Some(why) = run.status_broken.borrow().as_ref() {
            return Err(failed(format!(
                "robot {id}: {why}: refusing to run where nobody could see it; the wheels did not move"
            )));
        }
        Ok(run)
    }

    /// Changes the status and rewrites the file. If the file cannot be written, the run is
    /// stopped (the wheels stop) and ends as a failure: see docs/robot.md, "The status file".
    fn update(&self, change: impl FnOnce(&mut Status)) {
        let mut status = self.status.borrow_mut();
        change(&mut status);
        if let Some(path) = &self.status_path
            && let Err(e) = status.write(path)
            && self.status_broken.borrow().is_none()
        {
            *self.status_broken.borrow_mut() =
                Some(format!("cannot write the status file {}: {e}", hal::host::shown(path)));
            STOP.store(true, Ordering::SeqCst);
        }
    }

    /// Records that the run failed, and why.
    fn record_failure(&self, message: &str) {
        self.update(|s| {
            s.state = State::Failed;
            s.message = message.to_string();
        });
    }

    fn record_stop(&self, message: &str) {
        self.update(|s| {
            s.state = State::Stopped;
            s.message = message.to_string();
        });
    }

    /// Waits for the start time, if there is one. `Some(note)` to start now (the note says how
    /// late, if it is), `None` if a signal came first (the status then says so).
    fn wait_for_start<R: Robot>(&self, robot: &mut R) -> Result<Option<String>, Failure>
    where
        R::Error: std::fmt::Display,
    {
        let Some(at) = self.start_at_ms else { return Ok(Some(String::new())) };
        self.update(|s| s.state = State::Waiting);
        tracing::info!(robot = self.id, start_unix_ms = at, "waiting for the start time");
        let came = idle_until(robot, at, hal::CONTROL_PERIOD, &STOP).map_err(|e| {
            let e = format!("robot {} failed while waiting to start: {e}", self.id);
            self.record_failure(&e);
            failed(e)
        })?;
        if !came {
            if let Some(why) = self.status_broken.borrow().clone() {
                return Err(failed(format!("robot {}: {why}, while waiting to start; wheels stopped", self.id)));
            }
            let message = format!("robot {}: stopped by a signal before its start time; wheels stopped", self.id);
            self.record_stop(&message);
            self.say(&message)?;
            return Ok(None);
        }
        let late = unix_ms().saturating_sub(at);
        if late <= 1000 {
            return Ok(Some(String::new()));
        }
        tracing::warn!("the start time passed {late} ms ago; starting now");
        Ok(Some(format!("started {late} ms after the agreed start time; ")))
    }

    /// Waits for the start time, then runs `controller` on `robot` until the duration, a signal
    /// or an error; the wheels are stopped whatever happens.
    fn go<R: Robot>(&self, robot: &mut R, controller: &Controller) -> Result<(), Failure>
    where
        R::Error: std::fmt::Display,
    {
        let fail = |e: String| {
            self.record_failure(&e);
            failed(e)
        };
        // Before the wait: a controller this robot cannot run fails now, recorded, not at the
        // start time with the others moving.
        let mut executor = Executor::new(controller, self.id)
            .map_err(|e| fail(format!("robot {}: cannot run its controller: {e}", self.id)))?;
        let Some(late_note) = self.wait_for_start(robot)? else { return Ok(()) };
        self.update(|s| {
            s.state = State::Running;
            s.started_unix_ms = unix_ms();
            s.message = late_note.clone();
        });
        tracing::info!(robot = self.id, method = controller.method.name(), "running");
        let options = RunOptions { period: hal::CONTROL_PERIOD, max_steps: self.max_steps };
        let (mut overruns, mut log_failed) = (0u64, None);
        let mut observe = |done: &StepDone<'_>| self.after_step(done, options.period, &mut overruns, &mut log_failed);
        let rng = &mut generator(robot_seed(self.seed, u64::from(self.id)));
        let report =
            runtime::run::run_observed(robot, &mut executor, rng, &SystemClock::new(), options, &STOP, &mut observe)
                .map_err(|e| {
                    let battery = if self.status.borrow().battery_low { " (its battery was low)" } else { "" };
                    let failure = fail(format!("robot {}: {e}{battery}", self.id));
                    // The supervisor of `gianduja swarm start` then tries `stop-wheels` itself.
                    if e.wheels_stopped { failure } else { Failure { code: WHEELS_MAY_TURN, ..failure } }
                })?;
        if let Some(log) = &self.steps_log
            && let Err(e) = log.borrow_mut().flush()
        {
            log_failed.get_or_insert(e);
        }
        if let Some(why) = self.status_broken.borrow().clone() {
            return Err(failed(format!("robot {}: {why}; stopped at step {}, wheels stopped", self.id, report.steps)));
        }
        let (state, how) = match report.ended {
            Ended::Steps => (State::Finished, "ran its duration"),
            Ended::Stopped => (State::Stopped, "stopped by a signal"),
        };
        // The status file says what the exit status says (found by the twenty-fifth probe:
        // "finished" beside an exit of 1 for a step log that could not be written).
        let log_path = self.steps_log.as_ref().map(|l| hal::host::shown(&l.borrow().path)).unwrap_or_default();
        let log_note = match &log_failed {
            Some(e) => format!("; but its step log {log_path} could not be written: {e}"),
            None => String::new(),
        };
        let message = format!(
            "robot {}: {late_note}{how}: {}, {} (worst {} ms); wheels stopped{log_note}",
            self.id,
            hal::host::counted(report.steps as usize, "step"),
            hal::host::counted(report.overruns as usize, "overrun"),
            report.worst_overrun.as_millis()
        );
        let state = if log_failed.is_some() { State::Failed } else { state };
        self.update(|s| {
            s.state = state;
            s.step = report.steps;
            s.pfsm_state = executor.current_state();
            s.message = message.clone();
        });
        self.say(&message)?;
        // The run went on without its log (the wheels matter more), but the bench asked for one.
        match log_failed {
            Some(e) => {
                Err(failed(format!("robot {}: the step log (--steps) {log_path} could not be written: {e}", self.id)))
            }
            None => Ok(()),
        }
    }

    /// What a run does after each step: the debug line, the step log (given up, once, where it
    /// cannot be written), a low battery said once, overruns, and the status every ten steps.
    fn after_step(
        &self,
        done: &StepDone<'_>,
        period: std::time::Duration,
        overruns: &mut u64,
        log_failed: &mut Option<std::io::Error>,
    ) {
        tracing::debug!(
            step = done.steps,
            state = done.executor.current_state(),
            left_m_s = done.command.left_m_s,
            right_m_s = done.command.right_m_s,
            broadcast = done.command.broadcast,
            packets = done.readings.packets.len(),
            "step"
        );
        if let Some(log) = &self.steps_log
            && log_failed.is_none()
        {
            // The log's borrow ends with this statement: the warning below borrows it again.
            let written =
                log.borrow_mut().write(done.steps, done.executor.current_state(), done.readings, &done.command);
            if let Err(e) = written {
                tracing::warn!("the step log {} stopped: {e}", hal::host::shown(&log.borrow().path));
                *log_failed = Some(e);
            }
        }
        if done.battery_low && !self.status.borrow().battery_low {
            tracing::warn!(
                "robot {}: the base reports a low battery at step {}: expect stalls and failing boards; \
                 charge it",
                self.id,
                done.steps
            );
            self.update(|s| s.battery_low = true);
        }
        if let Some(late) = done.late {
            *overruns += 1;
            // The first ten, then one in a hundred: enough to see a pattern, not a flood.
            if *overruns <= 10 || overruns.is_multiple_of(100) {
                tracing::warn!(
                    "step {} overran its {} ms period by {} ms ({overruns} overruns so far)",
                    done.steps,
                    period.as_millis(),
                    late.as_millis()
                );
            }
        }
        if done.steps.is_multiple_of(10) {
            self.update(|s| {
                s.step = done.steps;
                s.pfsm_state = done.executor.current_state();
            });
        }
    }
}

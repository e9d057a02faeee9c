//! The real back end, unchanged, on emulated boards: the dsPIC base over a pseudo-terminal and
//! the I2C boards in process, driven by a simulated world. It moves the robot as the simulated
//! back end does, and every fault (a stalled link, a garbled frame, a dead board, a panic) ends
//! with the wheels stopped and the base reset.

use std::panic::AssertUnwindSafe;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use fsm_format::{Controller, Method, automode};
use gianduja_tests::emulator::{Boards, Dspic, EmulatedBus, Link, garbage, pty, sensor_frame};
use hal::epuck::base::{self, ActuatorFrame, NORMAL, RESET};
use hal::epuck::calibration::{Calibration, Ground, Light, Proximity};
use hal::epuck::{EpuckRobot, Error, Settings};
use hal::rng::{generator, robot_seed};
use hal::{Command, Readings, Robot, Sensing};
use runtime::run::{RunOptions, SystemClock};
use runtime::{Executor, tick};
use serialport::TTYPort;
use sim_hal::{Mission, SimulationModel, World};

const SEED: u64 = 20;

/// Explore; stop on white or on hearing the message; relay it while stopped (Gianduja, STOP).
fn controller() -> Controller {
    let s = "--nstates 2 --s0 0 --rwm0 20 --brd0 0 --n0 2 --n0x0 0 --c0x0 2 --p0x0 1 --n0x1 0 --c0x1 6 --p0x1 1 --w0x1 5 --s1 1 --brd1 85";
    automode::parse(Method::Gianduja, s, automode::Options::default()).unwrap().controller
}

/// Runs the test controller on `robot` fast (1 ms periods, seed 1) for at most `max_steps`.
fn run_fast<R: Robot + ?Sized>(
    robot: &mut R,
    max_steps: Option<u64>,
) -> Result<runtime::run::RunReport, runtime::run::RunError<R::Error>> {
    let mut executor = Executor::new(&controller(), 0).unwrap();
    let options = RunOptions { period: Duration::from_millis(1), max_steps };
    runtime::run(robot, &mut executor, &mut generator(1), &SystemClock::new(), options, &AtomicBool::new(false))
}

/// A plausible robot's calibration; all packets taken every step, so that the real back end
/// sees exactly the simulator's packets.
/// The robot's settings against the emulated base. Waking the base up relies on it answering
/// within `probe_wait` (a real dsPIC takes microseconds); the emulated base is a thread that a
/// loaded machine can hold back for more than the default 100 ms, and a robot that sends one
/// zero byte too many then leaves the base a byte out of step (seen once in the suite, with the
/// machine at load 6). Half a second keeps the emulation's assumption true.
fn settings() -> Settings {
    Settings { probe_wait: Duration::from_millis(500), ..Settings::default() }
}

fn calibration() -> Calibration {
    let mut c = Calibration {
        proximity: Proximity { base: [50.0; 8], max: [3500.0; 8], disabled: [false; 8] },
        light: Light { base: [100.0; 8], disabled: [false; 8] },
        ground: Ground { black: [300.0; 3], white: [900.0; 3], disabled: [false; 3] },
        ..Calibration::default()
    };
    c.range_and_bearing.packets_per_step = 10;
    c
}

/// The robot as seen through the real back end, recording what it read.
struct Recording<R> {
    inner: R,
    readings: Vec<Readings>,
    commands: Vec<Command>,
}

impl<R: Robot> Robot for Recording<R> {
    type Error = R::Error;
    fn id(&self) -> u8 {
        self.inner.id()
    }
    fn sense(&mut self) -> Result<&Readings, R::Error> {
        let r = self.inner.sense()?.clone();
        self.readings.push(r);
        Ok(self.readings.last().expect("just pushed"))
    }
    fn act(&mut self, command: &Command) -> Result<(), R::Error> {
        self.commands.push(*command);
        self.inner.act(command)
    }
    fn halt(&mut self) -> Result<(), R::Error> {
        self.inner.halt()
    }
    fn battery_low(&self) -> bool {
        self.inner.battery_low()
    }
}

fn scenario() -> (Mission, SimulationModel) {
    let mission = Mission::builtin("stop").unwrap().unwrap();
    let model = mission.effective_model(&SimulationModel::design()).unwrap();
    (mission, model)
}

struct Trajectory {
    commands: Vec<Command>,
    positions: Vec<(f64, f64)>,
}

/// Robot 0's first `steps` commands and positions, evaluated as the designer evaluates (run
/// seed `SEED`).
fn simulated(steps: usize) -> Trajectory {
    let (mission, model) = scenario();
    let mut t = Trajectory { commands: vec![], positions: vec![] };
    designer::evaluate::run_observed(&controller(), &mission, &model, SEED, |world, _| {
        if t.commands.len() < steps {
            t.commands.push(*world.command(0));
            let p = world.poses()[0].position;
            t.positions.push((p.x, p.y));
        }
    })
    .unwrap();
    t
}

/// What the emulated world saw of robot 0: its readings, its position, every frame.
struct Emulated {
    readings: Vec<Readings>,
    positions: Vec<(f64, f64)>,
    frames: Vec<ActuatorFrame>,
    sent: Vec<Vec<[u8; 4]>>,
}

#[test]
fn the_real_back_end_moves_the_robot_as_the_simulated_back_end_does() {
    const STEPS: usize = 300;
    let reference = simulated(STEPS);
    let (mission, model) = scenario();
    let c = controller();
    let cal = calibration();
    let (master, slave, _) = pty();
    let _keep = slave.try_clone_native().expect("a second handle on the pty");
    let bus = EmulatedBus::default();
    let boards = bus.0.clone();

    let (emulated, backend) = std::thread::scope(|scope| {
        let world_side = scope.spawn(|| {
            let mut dspic = Dspic::new(master);
            let hello = dspic.handshake(Duration::from_secs(5)).expect("wake-up and configuration");
            assert_eq!(hello, [0; 5]);
            let mut world = World::new(&mission, &model, SEED).unwrap();
            world.set_sensing(Sensing::ALL);
            let (mut executors, mut rngs) = designer::evaluate::swarm(&c, mission.robots, SEED).unwrap();
            let mut e = Emulated { readings: vec![], positions: vec![], frames: vec![], sent: vec![] };
            let mut broadcast = 0;
            for _ in 0..STEPS {
                world.step(|i, robot| {
                    if i > 0 {
                        tick(robot, &mut executors[i], &mut rngs[i]).unwrap();
                        return;
                    }
                    // Robot 0 is the real one: its readings go out through the boards, its
                    // command comes back as an actuator frame and range-and-bearing sends.
                    let readings = robot.sense().unwrap().clone();
                    boards.lock().unwrap().load(&readings, &cal);
                    dspic.send_frame(&sensor_frame(&readings, &cal));
                    let frame = dspic.receive(Duration::from_secs(5)).expect("an actuator frame");
                    let sent: Vec<[u8; 4]> = boards.lock().unwrap().rab_sent.drain(..).collect();
                    if let Some(p) = sent.last() {
                        broadcast = p[1];
                    }
                    robot
                        .act(&Command {
                            left_m_s: base::speed_m_s(frame.left_steps_s),
                            right_m_s: base::speed_m_s(frame.right_steps_s),
                            broadcast,
                        })
                        .unwrap();
                    e.readings.push(readings);
                    e.sent.push(sent);
                });
                let p = world.poses()[0].position;
                e.positions.push((p.x, p.y));
            }
            // The stop and reset frames that follow the last step.
            dspic.drain(Duration::from_millis(500));
            e.frames = dspic.received;
            e
        });
        let robot = EpuckRobot::start(slave, Some(bus.clone()), cal.clone(), settings()).unwrap();
        let mut robot = Recording { inner: robot, readings: vec![], commands: vec![] };
        let mut executor = Executor::new(&c, 0).unwrap();
        let options = RunOptions { period: Duration::from_millis(1), max_steps: Some(STEPS as u64) };
        let stop = AtomicBool::new(false);
        let rng = &mut generator(robot_seed(SEED, 0));
        let report = runtime::run(&mut robot, &mut executor, rng, &SystemClock::new(), options, &stop).unwrap();
        assert_eq!(report.steps, STEPS as u64);
        drop(robot.inner);
        (world_side.join().unwrap(), (robot.readings, robot.commands))
    });
    let (readings, commands) = backend;

    // The board setup argos3-epuck does.
    let config = &boards.lock().unwrap().rab_config;
    assert_eq!((config[&17], config[&16], config[&21], config[&12]), (0, 0, 32, 115));

    // What the back end read is what the world showed, to the boards' resolution.
    assert_eq!(readings.len(), STEPS);
    let mut packets = 0;
    for (k, (real, sim)) in readings.iter().zip(&emulated.readings).enumerate() {
        for j in 0..8 {
            assert!((real.proximity[j] - sim.proximity[j]).abs() <= 0.5 / 3450.0 + 1e-6, "step {k} proximity {j}");
            assert!((real.light[j] - sim.light[j]).abs() <= 0.5 / 3996.0 + 1e-6, "step {k} light {j}");
        }
        for j in 0..3 {
            assert!((real.ground[j] - sim.ground[j]).abs() <= 0.5 / 600.0 + 1e-6, "step {k} ground {j}");
        }
        assert_eq!(real.packets.len(), sim.packets.len(), "step {k}");
        for (a, b) in real.packets.iter().zip(&sim.packets) {
            assert_eq!(a.payload, b.payload, "step {k}");
            if b.range_cm > 0.0 {
                assert!((a.range_cm - b.range_cm).abs() <= 0.01 * b.range_cm + 0.01, "step {k}: {a:?} vs {b:?}");
            }
            assert!((a.bearing_rad - b.bearing_rad).abs() <= 2e-4, "step {k}: {a:?} vs {b:?}");
            packets += 1;
        }
    }
    assert!(packets > 50, "only {packets} packets: the test does not exercise the range-and-bearing path");

    // Every step the payload [id, message, 0, 0] went out five times, with the message the
    // controller chose; the actuator frames carry its wheel speeds.
    for (k, (sent, command)) in emulated.sent.iter().zip(&commands).enumerate() {
        let (this_step, later) = sent.split_at(sent.len().min(5));
        assert_eq!(this_step, vec![[0, command.broadcast, 0, 0]; 5], "step {k}");
        // The world may read the last step's sends after the run has ended with its stop command
        // (wheels still, message 0), whose payloads then follow.
        assert!(later.is_empty() || (k == STEPS - 1 && later.iter().all(|p| *p == [0; 4])), "step {k}: {sent:?}");
        let frame = &emulated.frames[k];
        assert_eq!(frame.reset, NORMAL);
        assert_eq!(
            (frame.left_steps_s, frame.right_steps_s),
            (base::steps_per_s(command.left_m_s), base::steps_per_s(command.right_m_s))
        );
    }
    assert!(commands.iter().any(|c| c.broadcast == 85), "robot 0 never relayed the message");

    // Same first commands as on the simulated back end, and the same path to within millimetres
    // (wheel speeds reach the base in whole motor steps, 0.13 mm/s apart).
    let same_commands = commands.iter().zip(&reference.commands).take_while(|(a, b)| {
        a.broadcast == b.broadcast && (a.left_m_s - b.left_m_s).abs() < 1e-3 && (a.right_m_s - b.right_m_s).abs() < 1e-3
    });
    let same = same_commands.count();
    let gap = |k: usize| {
        let (a, b) = (emulated.positions[k], reference.positions[k]);
        ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt()
    };
    eprintln!(
        "same commands for {same} steps; robot 0 {:.2} / {:.2} / {:.2} mm from its simulated twin after 10 / 50 / {STEPS} steps",
        gap(10) * 1e3,
        gap(50) * 1e3,
        gap(STEPS - 1) * 1e3
    );
    assert!(same >= 50, "the commands diverge within 50 steps");
    for k in [10, 25, 50] {
        assert!(gap(k) < 0.003, "step {k}: {} m apart", gap(k));
    }

    // After the last step: a stop frame, then the reset frame.
    let tail = &emulated.frames[STEPS..];
    assert_eq!(tail.len(), 2, "{tail:?}");
    assert_eq!((tail[0].left_steps_s, tail[0].right_steps_s, tail[0].reset), (0, 0, NORMAL));
    assert_eq!(tail[1], ActuatorFrame::RESET);
}

/// A base that answers with constant readings until `fault` strikes at step `at`.
#[derive(Clone, Copy, PartialEq)]
enum Fault {
    None,
    Stall,
    Garbage,
}

fn constant_readings() -> Readings {
    Readings {
        proximity: [0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.3, 0.0],
        light: [0.2; 8],
        ground: [0.5; 3],
        packets: vec![hal::RabPacket { payload: [5, 85, 0, 0], range_cm: 30.0, bearing_rad: -1.0 }],
    }
}

/// Plays the base: handshake, then `at` exchanges, then the fault; records every frame.
fn base_side(
    master: TTYPort,
    boards: std::sync::Arc<std::sync::Mutex<Boards>>,
    fault: Fault,
    at: usize,
) -> Vec<ActuatorFrame> {
    let cal = calibration();
    let mut dspic = Dspic::new(master);
    dspic.handshake(Duration::from_secs(5)).unwrap();
    let readings = constant_readings();
    for k in 0.. {
        if k == at {
            match fault {
                Fault::None => {}
                Fault::Stall => break,
                Fault::Garbage => {
                    dspic.send(&garbage(7));
                    break;
                }
            }
        }
        boards.lock().unwrap().load(&readings, &cal);
        dspic.send_frame(&sensor_frame(&readings, &cal));
        match dspic.receive(Duration::from_secs(5)) {
            Ok(f) if f.reset == RESET => break,
            Ok(_) => {}
            Err(Link::Closed) => break,
            Err(e) => panic!("the back end went quiet: {e:?}"),
        }
    }
    dspic.drain(Duration::from_millis(500));
    dspic.received
}

/// Runs the test controller on the emulated base until it fails; returns the error and the
/// frames the base received.
fn run_until_failure(fault: Fault, at: usize, ground_fails_from: Option<usize>) -> (String, Vec<ActuatorFrame>) {
    let (master, slave, _) = pty();
    let _keep = slave.try_clone_native().expect("a second handle on the pty");
    let bus = EmulatedBus::default();
    {
        let mut b = bus.0.lock().unwrap();
        b.fail_board = Some(hal::epuck::boards::GROUND_ADDRESS);
        b.fail_from = ground_fails_from;
        b.fail_count = usize::MAX;
    }
    let boards = bus.0.clone();
    std::thread::scope(|scope| {
        let base = scope.spawn(move || base_side(master, boards, fault, at));
        let robot = EpuckRobot::start(slave, Some(bus), calibration(), settings()).unwrap();
        let mut robot = Recording { inner: robot, readings: vec![], commands: vec![] };
        let message = run_fast(&mut robot, Some(10_000)).expect_err("the run must fail").to_string();
        drop(robot);
        (message, base.join().unwrap())
    })
}

fn assert_stopped_and_reset(frames: &[ActuatorFrame]) {
    let n = frames.len();
    assert!(n >= 2, "{frames:?}");
    assert_eq!((frames[n - 2].left_steps_s, frames[n - 2].right_steps_s, frames[n - 2].reset), (0, 0, NORMAL));
    assert_eq!(frames[n - 1], ActuatorFrame::RESET);
    // Before the fault the robot was driving.
    assert!(frames[..n - 2].iter().any(|f| f.left_steps_s != 0 || f.right_steps_s != 0));
}

#[test]
fn a_stalled_link_stops_the_wheels_within_the_frame_timeout() {
    let started = Instant::now();
    let (message, frames) = run_until_failure(Fault::Stall, 20, None);
    assert!(message.contains("step 21: ") && message.contains("the serial link stalled"), "{message}");
    assert!(message.contains("sent 0 of 72 bytes"), "{message}");
    assert_stopped_and_reset(&frames);
    assert_eq!(frames.len(), 20 + 2);
    assert!(started.elapsed() < Duration::from_secs(10), "took {:?}", started.elapsed());
}

#[test]
fn a_garbled_frame_stops_the_wheels() {
    let (message, frames) = run_until_failure(Fault::Garbage, 15, None);
    assert!(message.contains("step 16: ") && message.contains("garbled sensor frame"), "{message}");
    assert_stopped_and_reset(&frames);
}

#[test]
fn a_dead_i2c_board_stops_the_wheels_and_is_named() {
    // The ground module answers 12 transactions a step (6 registers, each a write and a read),
    // then dies in step 11, on its 4th transaction: the read of register 1.
    let started = Instant::now();
    let (message, frames) = run_until_failure(Fault::None, 0, Some(10 * 12 + 3));
    assert!(message.contains("step 11: "), "{message}");
    assert!(message.contains("ground sensor module (I2C 0x60): reading register 1 failed 3 times"), "{message}");
    assert!(started.elapsed() < Duration::from_secs(10), "took {:?}", started.elapsed());
    assert_stopped_and_reset(&frames);
}

#[test]
fn a_panic_in_the_loop_still_stops_the_wheels_and_resets_the_base() {
    struct Bug<R>(R, u32);
    impl<R: Robot> Robot for Bug<R> {
        type Error = R::Error;
        fn id(&self) -> u8 {
            self.0.id()
        }
        fn sense(&mut self) -> Result<&Readings, R::Error> {
            self.1 += 1;
            assert!(self.1 < 12, "a bug in step 12");
            self.0.sense()
        }
        fn act(&mut self, c: &Command) -> Result<(), R::Error> {
            self.0.act(c)
        }
        fn halt(&mut self) -> Result<(), R::Error> {
            self.0.halt()
        }
    }
    let (master, slave, _) = pty();
    let _keep = slave.try_clone_native().expect("a second handle on the pty");
    let bus = EmulatedBus::default();
    let boards = bus.0.clone();
    let frames = std::thread::scope(|scope| {
        let base = scope.spawn(move || base_side(master, boards, Fault::None, 0));
        let outcome = std::panic::catch_unwind(AssertUnwindSafe(|| {
            let robot = EpuckRobot::start(slave, Some(bus), calibration(), settings()).unwrap();
            let _ = run_fast(&mut Bug(robot, 0), None);
        }));
        assert!(outcome.is_err());
        base.join().unwrap()
    });
    assert_eq!(frames.len(), 11 + 2);
    assert_stopped_and_reset(&frames);
}

#[test]
fn a_base_left_anywhere_in_a_frame_is_brought_back_in_step() {
    // The base's last process was killed after sending `k` bytes of a frame (k = 0: a whole
    // frame, the usual case after `kill -9`): the base waits for the 12 − k others, and answers
    // only then.
    for k in [0usize, 3, 8, 11] {
        let (master, slave, _) = pty();
        let _keep = slave.try_clone_native().expect("a second handle on the pty");
        let bus = EmulatedBus::default();
        let boards = bus.0.clone();
        let cal = calibration();
        std::thread::scope(|scope| {
            let base = scope.spawn(|| {
                let mut dspic = Dspic::new(master);
                let mut rest = vec![0u8; 12 - k];
                dspic.read_exact(&mut rest, Duration::from_secs(10)).expect("the bytes the base waits for");
                assert!(rest.iter().all(|&b| b == 0), "k = {k}: {rest:?}");
                let readings = constant_readings();
                loop {
                    boards.lock().unwrap().load(&readings, &cal);
                    dspic.send_frame(&sensor_frame(&readings, &cal));
                    match dspic.receive(Duration::from_secs(5)) {
                        Ok(f) if f.reset == RESET => break,
                        Ok(_) => {}
                        Err(e) => panic!("k = {k}: {e:?}"),
                    }
                }
                dspic.received
            });
            let mut robot = EpuckRobot::start(slave, Some(bus), cal.clone(), settings()).unwrap();
            assert_eq!(robot.sense().unwrap().ground, [0.5; 3]);
            robot.act(&Command { left_m_s: 0.1, right_m_s: -0.1, broadcast: 0 }).unwrap();
            drop(robot);
            // In step: our frame arrives whole, then the reset.
            let frames = base.join().unwrap();
            assert_eq!(frames.len(), 2, "k = {k}: {frames:?}");
            assert_eq!((frames[0].left_steps_s, frames[0].right_steps_s, frames[0].reset), (769, -769, NORMAL));
            assert_eq!(frames[1], ActuatorFrame::RESET);
        });
    }
}

#[test]
fn a_board_that_loses_acknowledgements_corrupts_nothing() {
    // Range-and-bearing transactions that take effect but report a failure: retries must not
    // shift the send buffer twice (a corrupt payload).
    let (master, slave, _) = pty();
    let _keep = slave.try_clone_native().expect("a second handle on the pty");
    let bus = EmulatedBus::default();
    {
        let mut b = bus.0.lock().unwrap();
        b.fail_board = Some(hal::epuck::boards::RAB_ADDRESS);
        b.fail_after_effect = true;
    }
    let boards = bus.0.clone();
    let cal = calibration();
    let sent = std::thread::scope(|scope| {
        let base = scope.spawn(|| {
            let mut dspic = Dspic::new(master);
            dspic.handshake(Duration::from_secs(10)).unwrap();
            let mut sent = Vec::new();
            for step in 0..40 {
                {
                    let mut b = boards.lock().unwrap();
                    b.load(&constant_readings(), &cal);
                    // From step 5 on, one lost acknowledgement per step: on the pop (the
                    // step's transactions start with 20 for popping one packet), then on each
                    // of the 4 writes of the first send in turn.
                    let n = b.transactions.get(&hal::epuck::boards::RAB_ADDRESS).copied().unwrap_or(0);
                    let offset = [0, 20, 21, 22, 23][step % 5];
                    b.fail_from = (step >= 5).then_some(n + offset);
                    b.fail_count = 1;
                }
                dspic.send_frame(&sensor_frame(&constant_readings(), &cal));
                let frame = dspic.receive(Duration::from_secs(5)).unwrap();
                sent.append(&mut boards.lock().unwrap().rab_sent);
                if frame.reset == RESET {
                    break;
                }
            }
            dspic.drain(Duration::from_millis(300));
            sent
        });
        let mut robot = EpuckRobot::start(slave, Some(bus), cal.clone(), settings()).unwrap();
        run_fast(&mut robot, Some(39)).expect("transient failures are retried");
        drop(robot);
        base.join().unwrap()
    });
    // Every payload that went out is well formed: our id, a message byte of the method, zeros.
    assert!(sent.len() >= 39 * 5, "{}", sent.len());
    assert!(sent.iter().any(|p| p[1] == 85), "the robot never relayed the message: the test misses its point");
    for p in &sent {
        assert!(p[0] == 0 && (p[1] == 0 || p[1] == 85) && p[2] == 0 && p[3] == 0, "corrupt payload {p:?}");
    }
}

/// A serial port that never falls quiet (another device, line noise).
#[derive(Debug)]
struct Chatter;

impl std::io::Read for Chatter {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        std::thread::sleep(Duration::from_millis(5));
        buf.fill(0x55);
        Ok(buf.len().min(16))
    }
}

impl std::io::Write for Chatter {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn a_port_that_never_falls_quiet_is_reported_not_waited_on() {
    // Found by a review: the drain before the wake-up had no end, and no signal ended it.
    let started = Instant::now();
    let e = EpuckRobot::start(Chatter, Some(EmulatedBus::default()), calibration(), Settings::default()).unwrap_err();
    assert!(matches!(e, Error::Noisy { .. }), "{e}");
    assert!(e.to_string().contains("is it the dsPIC base's port (--serial)"), "{e}");
    assert!(started.elapsed() < Duration::from_secs(5), "{:?}", started.elapsed());
    let stopped = Settings { stopped: || true, ..Settings::default() };
    let e = EpuckRobot::start(Chatter, Some(EmulatedBus::default()), calibration(), stopped).unwrap_err();
    assert!(matches!(e, Error::Stopped { .. }), "{e}");
}

#[test]
fn a_base_that_never_answers_is_reported() {
    let (master, slave, _) = pty();
    let _keep = slave.try_clone_native().expect("a second handle on the pty");
    let started = Instant::now();
    let e = EpuckRobot::start(slave, Some(EmulatedBus::default()), calibration(), Settings::default()).unwrap_err();
    assert!(matches!(e, Error::NoBase { .. }), "{e}");
    assert!(e.to_string().contains("the dsPIC base does not answer: no sensor frame after 12 bytes"), "{e}");
    // 12 bytes, 100 ms apart.
    assert!(started.elapsed() < Duration::from_secs(5), "{:?}", started.elapsed());
    drop(master);
}

#[test]
fn the_self_test_reports_what_the_boards_see_and_spins_each_wheel() {
    let (master, slave, _) = pty();
    let _keep = slave.try_clone_native().expect("a second handle on the pty");
    let bus = EmulatedBus::default();
    let boards = bus.0.clone();
    let (output, frames) = std::thread::scope(|scope| {
        let base = scope.spawn(move || base_side(master, boards, Fault::None, 0));
        let mut robot = EpuckRobot::start(slave, Some(bus), calibration(), Settings { id: 3, ..settings() }).unwrap();
        let mut out = Vec::new();
        hal::epuck::selftest::selftest(&mut robot, &mut out).unwrap();
        drop(robot);
        (String::from_utf8(out).unwrap(), base.join().unwrap())
    });
    assert!(output.contains("robot 3: battery ok"), "{output}");
    assert!(output.contains("ground raw (left centre right): 600 600 600"), "{output}");
    assert!(output.contains("ground (0 black, 1 white): 0.500 0.500 0.500"), "{output}");
    assert!(output.contains("proximity (readings 0..7, front left, counter-clockwise): 0.000 0.100 0.000"), "{output}");
    // 30 cm reaches the board as a whole raw value, read back as 29.9 cm.
    assert!(
        output.contains("range-and-bearing: robot 5: 10 packets, mean range 29.9 cm, mean bearing -57°"),
        "{output}"
    );
    // 10 still steps, 15 showing colours, then 10 per wheel test, a stop, the reset.
    let wheels: Vec<(i16, i16)> = frames.iter().map(|f| (f.left_steps_s, f.right_steps_s)).collect();
    assert_eq!(wheels[..25], [(0, 0); 25]);
    assert_eq!(wheels[25..35], [(384, 0); 10]);
    assert_eq!(wheels[35..45], [(0, 384); 10]);
    assert_eq!(wheels[45..55], [(-384, -384); 10]);
    assert_eq!(frames[55..], [ActuatorFrame { reset: NORMAL, ..ActuatorFrame::RESET }, ActuatorFrame::RESET]);
}

/// Raised by the test below, read by its robot's settings.
static SELFTEST_STOPPED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

#[test]
fn a_signal_ends_the_self_test_with_the_wheels_stopped() {
    // Found by a review: the self-test ignored Ctrl-C until it had spun every wheel.
    let (master, slave, _) = pty();
    let _keep = slave.try_clone_native().expect("a second handle on the pty");
    let bus = EmulatedBus::default();
    let boards = bus.0.clone();
    let stopped = || SELFTEST_STOPPED.load(std::sync::atomic::Ordering::SeqCst);
    let (result, frames) = std::thread::scope(|scope| {
        let base = scope.spawn(move || base_side(master, boards, Fault::None, 0));
        let mut robot = EpuckRobot::start(slave, Some(bus), calibration(), Settings { stopped, ..settings() }).unwrap();
        // A second in: the test is still reading its sensors (its wheels turn from 2.5 s on).
        scope.spawn(|| {
            std::thread::sleep(Duration::from_secs(1));
            SELFTEST_STOPPED.store(true, std::sync::atomic::Ordering::SeqCst);
        });
        let result = hal::epuck::selftest::selftest(&mut robot, &mut std::io::sink());
        drop(robot);
        (result, base.join().unwrap())
    });
    let e = result.unwrap_err();
    assert!(matches!(e, Error::Stopped { .. }), "{e}");
    assert!(e.to_string().contains("running the self-test"), "{e}");
    assert!(frames.iter().all(|f| f.left_steps_s == 0 && f.right_steps_s == 0), "{frames:?}");
    assert_eq!(frames.last(), Some(&ActuatorFrame::RESET));
}

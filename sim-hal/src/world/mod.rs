//! One simulated run: bodies, physics, sensors, the range-and-bearing medium, and the step.
//!
//! Geometry and sensor models follow argos3-epuck (see `epuck-hardware.md` §2-§3):
//! - bodies are discs of radius 0.035 m, 0.076 m tall; wheels 0.053 m apart;
//! - proximity: 8 rays of 0.05 m from a ring of radius 0.036 m at 11.25° + k·45° (the simulated
//!   directions; readings are reported at the control interface's angles), value
//!   f(d) = 298.701 d² − 36.8961 d + 1.08212 clamped to [0, 1], then uniform noise;
//! - light: for each light not occluded (robots 0.076 m and walls 0.08 m tall, along the ray from
//!   the robot's base to the light), g = e^(−2d) with d = distance / intensity (none beyond
//!   2.5), each sensor within 90° of the light direction gets g·(1 − 2Δ/π), then noise;
//! - ground: 3 points at (0.03, 0.009), (0.03, 0), (0.03, −0.009) in the robot frame (left,
//!   centre, right) read the floor's grey level, then noise;
//! - range-and-bearing: a sender is heard within its own range if no other body cuts the segment
//!   between the two boards; each packet is lost with the loss probability; range = 100·distance
//!   − 7 cm, bearing in the receiver's frame; what a robot sends at step k is heard at k + 1.
//!
//! Physics: each step integrates the exact arc of each robot's differential drive over 100 ms,
//! then separates overlapping bodies (equal shares; the beacon does not move) and projects robots
//! back inside the walls, so no robot ever crosses a wall or another robot.
//!
//! How a step is computed: the motion in f64 (`physics`); then the bodies are copied into f32
//! lanes (`geometry`), where each sensor tests a robot against all bodies at once
//! (`sensors`, `medium`). Sensing happens when a controller asks for it
//! ([`hal::Robot::sense_for`]): a robot is sensed just before its controller runs, and only the
//! sensors it reads this step are simulated. Every random number comes from counter-based
//! noise (`crate::noise`), so what is simulated, and in which order, changes no value.
//!
//! # Layout
//! - this file: [`World`], the step, [`SimRobot`];
//! - `physics`: acting, motion, collisions, walls;
//! - `geometry`: the bodies in f32 lanes;
//! - `sensors`: proximity, light, ground;
//! - `medium`: the range-and-bearing medium (loss, occlusion, packets).

mod geometry;
mod medium;
mod physics;
mod sensors;

use std::convert::Infallible;
use std::f64::consts::TAU;

use hal::rng::{Draw, Generator, derive_seed, generator};
use hal::{Command, Readings, Robot, Sensing};
use nalgebra::Vector2;

use crate::SimError;
use crate::mission::{Mission, StartStep, WALL_THICKNESS_M};
use crate::model::{SimulationModel, Warp};
use crate::noise::{Kind, Noise, StepKey};
use crate::objective::{Account, BeaconSchedule, StepContext};

use self::geometry::{Bodies, LANES, for_each_bit};

/// Radius of an e-puck body, m.
pub const BODY_RADIUS_M: f64 = 0.035;
/// Height of an e-puck body, m.
pub const BODY_HEIGHT_M: f64 = 0.076;
/// Distance between the wheels, m.
pub const WHEEL_DISTANCE_M: f64 = 0.053;
/// Radius of the proximity sensor ring, m.
pub const PROXIMITY_RING_M: f64 = 0.036;
/// Length of a proximity ray, m.
pub const PROXIMITY_RANGE_M: f64 = 0.05;
/// The range the board reports is the centre distance minus this, cm (two body radii).
pub const RAB_RANGE_OFFSET_CM: f64 = 7.0;
/// Positions of the ground sensors in the robot frame (left, centre, right), m.
pub const GROUND_SENSORS_M: [[f64; 2]; 3] = [[0.03, 0.009], [0.03, 0.0], [0.03, -0.009]];
/// The beacon's robot id: one no robot has (the reference's 0 collides with robot 0).
pub const BEACON_ID: u8 = 255;
/// Control period, s ([`hal::CONTROL_PERIOD`]: 0.1).
pub const STEP_S: f64 = hal::CONTROL_PERIOD.as_secs_f64();
/// Placement tries per robot before giving up, as the reference loop functions.
pub const PLACEMENT_TRIES: u32 = 1000;
/// Bodies closer than this can be seen by proximity rays (ring + ray + body radius = 0.121 m)
/// or, under the built-in models, touch within the next step (see [`contact_distance`]).
const CLOSE_M: f64 = 0.13;

/// A body's pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Position of the wheel-axis midpoint, m.
    pub position: Vector2<f64>,
    /// Heading, radians counter-clockwise from +x, in [0, 2π).
    pub heading: f64,
}

/// Per-robot pseudo-reality warps: (α, convex).
#[derive(Debug, Clone, Copy, Default)]
struct RobotWarps {
    range: (f64, bool),
    wheels: [(f64, bool); 2],
    proximity: [(f64, bool); 8],
}

/// The beacon's state during a run.
#[derive(Debug, Clone, Copy)]
pub struct BeaconState {
    /// When it speaks and what, as the mission sees it.
    pub schedule: BeaconSchedule,
    /// What its control step wants to send (`None` while silent).
    desired: Option<u8>,
    /// What it sends this step (applied at the act phase, as any robot's payload).
    pub on_air: Option<u8>,
}

/// What stays fixed during a run: the mission, the model, the case, the arena's walls, the
/// pseudo-reality's warps.
#[derive(Debug, Clone)]
struct Arena<'a> {
    mission: &'a Mission,
    model: &'a SimulationModel,
    case: usize,
    robots: usize,
    /// Unit normals of the wall faces and the distance of the inner faces from the centre.
    faces: [Vector2<f64>; 12],
    inner_apothem: f64,
    /// The proximity rays' directions in the robot frame.
    ray_x: wide::f32x8,
    ray_y: wide::f32x8,
    /// The lights that shine (intensity > 0), and each light sensor's angle in all lanes.
    lights: Vec<LightSource>,
    light_angles: [wide::f32x8; 8],
    warps: Vec<RobotWarps>,
    noise: Noise,
    /// Pairs of bodies closer than this after a step may touch in the next
    /// ([`contact_distance`]), m.
    contact_m: f32,
    /// The model's packet loss probability in 16-bit steps ([`medium::loss_threshold`]).
    loss_threshold: u32,
    /// Whether packets carry the model's noise or the pseudo-reality's warps.
    rab_perturbed: bool,
}

/// A light as the sensors use it.
#[derive(Debug, Clone, Copy)]
struct LightSource {
    x: f32,
    y: f32,
    z: f32,
    inverse_intensity: f32,
}

/// The noise keys of one step, one per kind of draw.
#[derive(Debug, Clone, Copy)]
struct StepKeys {
    proximity: StepKey,
    light: StepKey,
    ground: StepKey,
    loss: StepKey,
    packet: StepKey,
    order: StepKey,
}

impl StepKeys {
    fn new(noise: &Noise, tick: u32) -> StepKeys {
        StepKeys {
            proximity: noise.key(Kind::Proximity, tick),
            light: noise.key(Kind::Light, tick),
            ground: noise.key(Kind::Ground, tick),
            loss: noise.key(Kind::Loss, tick),
            packet: noise.key(Kind::Packet, tick),
            order: noise.key(Kind::Order, tick),
        }
    }
}

/// Everything a robot's sensors read during the control phase of a step (none of it changes
/// until the next step's physics).
#[derive(Debug, Clone, Copy)]
struct Scene<'w> {
    arena: &'w Arena<'w>,
    /// The bodies' poses (f64).
    poses: &'w [Pose],
    bodies: &'w Bodies,
    /// The payload byte each robot sent this step.
    payloads: &'w [u8],
    /// The beacon's byte on air this step, if it speaks.
    beacon_on_air: Option<u8>,
    /// Per chunk, the bodies whose packets this step can matter to a receiver (see
    /// [`World::set_heard_bytes`]).
    audible: &'w [u32],
    /// No body's packets matter this step.
    silent: bool,
    keys: StepKeys,
}

/// One robot's side of a step: its readings, what of them is current, its command.
#[derive(Debug, Clone)]
struct Slot {
    readings: Readings,
    /// The sensors read at this step so far.
    sensed: Sensing,
    command: Command,
    /// Scratch for the medium.
    order: Vec<usize>,
}

impl Default for Slot {
    fn default() -> Self {
        Slot { readings: Readings::default(), sensed: Sensing::NONE, command: Command::STOP, order: Vec::new() }
    }
}

/// One robot as its controller sees it during [`World::step`].
#[derive(Debug)]
pub struct SimRobot<'w> {
    id: u8,
    scene: &'w Scene<'w>,
    slot: &'w mut Slot,
    /// The sensors the world simulates at all (see [`World::set_sensing`]).
    simulated: Sensing,
}

impl SimRobot<'_> {
    /// Simulates what of `needs` robot `id` has not sensed at this step (when its controller
    /// asks for more than it said it would read).
    fn ensure(&mut self, needs: Sensing) {
        let missing = needs.without(self.slot.sensed);
        let missing = Sensing {
            proximity: missing.proximity & self.simulated.proximity,
            light: missing.light & self.simulated.light,
            ground: missing.ground & self.simulated.ground,
            packets: missing.packets & self.simulated.packets,
        };
        if missing == Sensing::NONE {
            return;
        }
        let i = usize::from(self.id);
        let bit = |on: bool| u32::from(on) << (i % LANES);
        let lanes = [bit(missing.proximity), bit(missing.light), bit(missing.ground)];
        sense_chunk(self.scene, i / LANES, lanes, std::slice::from_mut(self.slot), i % LANES);
        if missing.packets {
            receive(self.scene, i, self.slot);
        }
    }
}

impl Robot for SimRobot<'_> {
    type Error = Infallible;

    fn id(&self) -> u8 {
        self.id
    }

    fn sense(&mut self) -> Result<&Readings, Infallible> {
        self.sense_for(Sensing::ALL)
    }

    fn sense_for(&mut self, needs: Sensing) -> Result<&Readings, Infallible> {
        self.ensure(needs);
        Ok(&self.slot.readings)
    }

    fn act(&mut self, command: &Command) -> Result<(), Infallible> {
        self.slot.command = command.clamped();
        Ok(())
    }
}

/// Simulates, for the robots of chunk `chunk`, proximity in the lanes `lanes[0]`, light in
/// `lanes[1]` and ground in `lanes[2]`, into `slots`, which hold the robots of lanes `first`
/// and on.
fn sense_chunk(scene: &Scene<'_>, chunk: usize, lanes: [u32; 3], slots: &mut [Slot], first: usize) {
    let [proximity, light, ground] = lanes;
    if proximity != 0 {
        let readings = sensors::proximity(scene, chunk, proximity);
        for_each_bit(proximity, 0, |lane| {
            let slot = &mut slots[lane - first];
            slot.readings.proximity = readings[lane];
            slot.sensed.proximity = true;
        });
    }
    if light != 0 {
        let readings = sensors::light(scene, chunk, light);
        for_each_bit(light, 0, |lane| {
            let slot = &mut slots[lane - first];
            slot.readings.light = readings[lane];
            slot.sensed.light = true;
        });
    }
    if ground != 0 {
        let readings = sensors::ground(scene, chunk, ground);
        for_each_bit(ground, 0, |lane| {
            let slot = &mut slots[lane - first];
            slot.readings.ground = readings[lane];
            slot.sensed.ground = true;
        });
    }
}

/// The packets robot `i` receives at this step, into its slot.
fn receive(scene: &Scene<'_>, i: usize, slot: &mut Slot) {
    medium::receive(scene, i, &mut slot.readings.packets, &mut slot.order);
    slot.sensed.packets = true;
}

/// Simulates for every robot what `needs` says its controller reads at this step (and the world
/// simulates at all), chunk by chunk.
fn sense_all(scene: &Scene<'_>, slots: &mut [Slot], simulated: Sensing, needs: impl Fn(usize) -> Sensing) {
    for (chunk, slots) in slots.chunks_mut(LANES).enumerate() {
        let mut lanes = [0u32; 3];
        for (lane, slot) in slots.iter_mut().enumerate() {
            let i = chunk * LANES + lane;
            let want = needs(i);
            slot.sensed = Sensing::NONE;
            lanes[0] |= u32::from(want.proximity & simulated.proximity) << lane;
            lanes[1] |= u32::from(want.light & simulated.light) << lane;
            lanes[2] |= u32::from(want.ground & simulated.ground) << lane;
            if want.packets & simulated.packets {
                receive(scene, i, slot);
            }
        }
        sense_chunk(scene, chunk, lanes, slots, 0);
    }
}

/// One run of a mission.
#[derive(Debug, Clone)]
pub struct World<'a> {
    arena: Arena<'a>,
    tick: u32,
    /// Robots, then the beacon.
    poses: Vec<Pose>,
    /// Heading sine and cosine of every body, kept with the poses.
    turns: Vec<(f64, f64)>,
    payloads: Vec<u8>,
    slots: Vec<Slot>,
    simulated: Sensing,
    /// The payload bytes whose packets are simulated (`None`: all), and per chunk the bodies
    /// sending one of them this step.
    heard_bytes: Option<Box<[bool; 256]>>,
    audible: Vec<u32>,
    beacon: Option<BeaconState>,
    account: Account,
    /// Pairs closer than the arena's `contact_m` after the last step: the only ones that can
    /// touch in the next.
    contacts: Vec<(usize, usize)>,
    /// The bodies in f32 lanes, for the sensors, as they stand after the physics.
    bodies: Bodies,
    keys: StepKeys,
    /// Scratch for the objective.
    positions: Vec<Vector2<f64>>,
}

impl<'a> World<'a> {
    /// Sets up run `seed` of `mission` under `model` (already carrying the mission's overrides,
    /// see [`Mission::effective_model`]): draws the case, the beacon's schedule, the start poses
    /// and the pseudo-reality's warps, each from its own stream of `seed`.
    pub fn new(mission: &'a Mission, model: &'a SimulationModel, seed: u64) -> Result<World<'a>, SimError> {
        let mut placement = generator(derive_seed(seed, 1));
        let noise = Noise::new(derive_seed(seed, 2));
        let mut perturbation = generator(derive_seed(seed, 3));
        let robots = mission.robots;
        let case = placement.below(mission.cases.len() as u32) as usize;
        let faces = crate::mission::wall_normals();
        let inner_apothem = mission.apothem_m - WALL_THICKNESS_M / 2.0;
        let mut placed: Vec<Pose> = Vec::with_capacity(robots + 1);
        let beacon = mission.beacon.as_ref().map(|b| {
            placed.push(Pose { position: b.position, heading: 0.0 });
            let start_step = match b.start_step {
                StartStep::Fixed(s) => s,
                StartStep::Uniform(lo, hi) => lo + placement.below(hi - lo),
            };
            let message = mission.cases[case].beacon_message.expect("missions with a beacon give its message per case");
            BeaconState { schedule: BeaconSchedule::new(start_step, message), desired: None, on_air: None }
        });
        let (ray_x, ray_y) = sensors::ray_directions();
        let lights = mission
            .lights
            .iter()
            .filter(|l| l.intensity > 0.0)
            .map(|l| LightSource {
                x: l.position[0] as f32,
                y: l.position[1] as f32,
                z: l.position[2] as f32,
                inverse_intensity: (1.0 / l.intensity) as f32,
            })
            .collect();
        let light_angles = hal::sensors::LIGHT_ANGLES_RAD.map(wide::f32x8::splat);
        let mut arena = Arena {
            mission,
            model,
            case,
            robots,
            faces,
            inner_apothem,
            ray_x,
            ray_y,
            lights,
            light_angles,
            warps: Vec::new(),
            noise,
            contact_m: CLOSE_M as f32,
            loss_threshold: medium::loss_threshold(model.rab.loss_probability),
            rab_perturbed: model.rab.noise_std_dev_m > 0.0
                || model.perturbation.rab_range.is_some()
                || model.perturbation.rab_bearing.is_some(),
        };
        let ([x0, x1], [y0, y1]) = mission.start;
        for robot in 0..robots {
            let mut tries = 0;
            let pose = loop {
                if tries == PLACEMENT_TRIES {
                    return Err(SimError::Placement { mission: mission.name.clone(), robot, tries });
                }
                tries += 1;
                let p = Vector2::new(placement.uniform_in(x0, x1), placement.uniform_in(y0, y1));
                let heading = placement.uniform_in(0.0, TAU);
                let inside = arena.wall_clearance(p) >= BODY_RADIUS_M;
                let free = placed.iter().all(|o| (o.position - p).norm_squared() >= (2.0 * BODY_RADIUS_M).powi(2));
                if inside && free {
                    break Pose { position: p, heading };
                }
            };
            placed.push(pose);
        }
        // Robots first, then the beacon (it was placed first so that robots avoid it).
        if beacon.is_some() {
            placed.rotate_left(1);
        }
        arena.warps = (0..robots).map(|_| draw_warps(model, &mut perturbation)).collect();
        arena.contact_m = contact_distance(model, &arena.warps) as f32;
        let starts: Vec<Vector2<f64>> = placed.iter().map(|p| p.position).collect();
        let mut world = World {
            keys: StepKeys::new(&arena.noise, 0),
            arena,
            tick: 0,
            turns: Vec::new(),
            poses: placed,
            payloads: vec![0; robots],
            slots: vec![Slot::default(); robots],
            simulated: Sensing::ALL,
            heard_bytes: None,
            audible: Vec::new(),
            beacon,
            account: Account::new(mission, &starts),
            contacts: Vec::with_capacity(4 * robots),
            bodies: Bodies::default(),
            positions: Vec::with_capacity(robots + 1),
        };
        world.update_turns();
        world.update_bodies();
        world.update_audible();
        Ok(world)
    }

    /// Simulates only the sensors `sensing` names (all by default). A sensor left out reads
    /// zeros (no packets) and costs nothing; the other sensors read exactly what they read with
    /// everything on (the noise is counter-based).
    pub fn set_sensing(&mut self, sensing: Sensing) {
        self.simulated = sensing;
        for slot in &mut self.slots {
            slot.readings = Readings::default();
            slot.sensed = Sensing::NONE;
        }
    }

    /// Simulates only the packets whose payload byte `bytes` holds (`None`, the default: every
    /// packet), for controllers that ignore the others (`runtime::Executor::heard_bytes`): the
    /// packets of those bytes are exactly what they are with every packet simulated (loss draws
    /// are counter-based, and lines of sight are cut by every body, heard or not). With a packet
    /// budget (`rab.max_packets`) every packet takes its share of it, so all are simulated.
    pub fn set_heard_bytes(&mut self, bytes: Option<[bool; 256]>) {
        self.heard_bytes = bytes.filter(|_| self.arena.model.rab.max_packets == 0).map(Box::new);
        self.update_audible();
    }

    /// The mission.
    pub fn mission(&self) -> &Mission {
        self.arena.mission
    }

    /// Steps done so far.
    pub fn steps_done(&self) -> u32 {
        self.tick
    }

    /// Whether the mission's duration is over.
    pub fn is_done(&self) -> bool {
        self.tick >= self.arena.mission.steps
    }

    /// The run's case (index into `mission().cases`).
    pub fn case(&self) -> usize {
        self.arena.case
    }

    /// Poses of the robots, then of the beacon if any.
    pub fn poses(&self) -> &[Pose] {
        &self.poses
    }

    /// The payload byte each robot sent this step.
    pub fn payloads(&self) -> &[u8] {
        &self.payloads
    }

    /// The beacon's state, if the mission has one.
    pub fn beacon(&self) -> Option<&BeaconState> {
        self.beacon.as_ref()
    }

    /// Everything robot `i` senses at this step (computing what its controller did not ask for).
    pub fn readings(&mut self, i: usize) -> &Readings {
        let scene = Scene {
            arena: &self.arena,
            poses: &self.poses,
            bodies: &self.bodies,
            payloads: &self.payloads,
            beacon_on_air: self.beacon.and_then(|b| b.on_air),
            audible: &self.audible,
            silent: self.audible.iter().all(|&a| a == 0),
            keys: self.keys,
        };
        let mut robot = SimRobot { id: i as u8, scene: &scene, slot: &mut self.slots[i], simulated: self.simulated };
        robot.ensure(Sensing::ALL);
        &self.slots[i].readings
    }

    /// The command robot `i` gave at the last step (a frozen robot's stays in force).
    pub fn command(&self, i: usize) -> &Command {
        &self.slots[i].command
    }

    /// The score so far (the final score once [`is_done`](Self::is_done)).
    pub fn score(&self) -> f64 {
        self.account.score()
    }

    /// Places body `i` (robots, then beacon) at `pose`, for scenario tests and tools. Before the
    /// first step this is also the body's start pose for the objective.
    pub fn set_pose(&mut self, i: usize, pose: Pose) {
        self.poses[i] = pose;
        if self.tick == 0 {
            self.account.set_start(i, pose.position);
        }
        self.update_turns();
        self.update_bodies();
        for slot in &mut self.slots {
            slot.sensed = Sensing::NONE;
        }
    }

    /// One control step: act (last commands, with noise), physics, sensing, then
    /// `control(i, robot)` for every robot in id order, the beacon, and the objective. Every
    /// sensor is simulated; see [`step_with`](Self::step_with) to simulate only what the
    /// controllers read.
    pub fn step(&mut self, control: impl FnMut(usize, &mut SimRobot<'_>)) {
        self.step_with(|_| Sensing::ALL, control);
    }

    /// As [`step`](Self::step), simulating for robot `i` only the sensors `needs(i)` names (a
    /// controller that asks for more gets it, one robot at a time). What is simulated changes
    /// no reading: the noise is counter-based.
    pub fn step_with(&mut self, needs: impl Fn(usize) -> Sensing, mut control: impl FnMut(usize, &mut SimRobot<'_>)) {
        self.tick += 1;
        self.act_and_move();
        self.update_bodies();
        self.update_audible();
        self.keys = StepKeys::new(&self.arena.noise, self.tick);
        let scene = Scene {
            arena: &self.arena,
            poses: &self.poses,
            bodies: &self.bodies,
            payloads: &self.payloads,
            beacon_on_air: self.beacon.and_then(|b| b.on_air),
            audible: &self.audible,
            silent: self.audible.iter().all(|&a| a == 0),
            keys: self.keys,
        };
        sense_all(&scene, &mut self.slots, self.simulated, needs);
        for (i, slot) in self.slots.iter_mut().enumerate() {
            let mut robot = SimRobot { id: i as u8, scene: &scene, slot, simulated: self.simulated };
            control(i, &mut robot);
        }
        self.beacon_control();
        self.post_step();
    }

    /// Advances one step without simulating robots, sensors or controllers, if the world is
    /// still: no robot is commanded to move, no two bodies overlap and no robot presses on a
    /// wall, so the step would move nothing. Returns false, doing nothing, otherwise.
    ///
    /// Only valid when every controller would give its last command again (see
    /// `runtime::Executor::is_frozen`): the step is then exactly what [`step`](Self::step)
    /// would do (the beacon and the objective run as usual).
    pub fn coast(&mut self) -> bool {
        if !self.is_still() {
            return false;
        }
        self.tick += 1;
        for (payload, slot) in self.payloads.iter_mut().zip(&self.slots) {
            *payload = slot.command.broadcast;
        }
        if let Some(b) = &mut self.beacon {
            b.on_air = b.desired;
        }
        self.beacon_control();
        self.post_step();
        true
    }

    fn is_still(&self) -> bool {
        let d_min2 = (2.0 * BODY_RADIUS_M).powi(2);
        let limit = self.arena.inner_apothem - BODY_RADIUS_M;
        let idle = self.slots.iter().all(|s| s.command.left_m_s == 0.0 && s.command.right_m_s == 0.0);
        let apart = self
            .contacts
            .iter()
            .all(|&(i, j)| (self.poses[j].position - self.poses[i].position).norm_squared() >= d_min2);
        let inside = self.poses[..self.arena.robots]
            .iter()
            .all(|p| self.arena.faces.iter().all(|n| n.dot(&p.position) - limit <= 0.0));
        idle && apart && inside
    }

    /// Runs the mission to its end with `control`, returning the score.
    pub fn run(&mut self, mut control: impl FnMut(usize, &mut SimRobot<'_>)) -> f64 {
        while !self.is_done() {
            self.step(&mut control);
        }
        self.score()
    }

    /// Marks, per chunk, the bodies whose byte on air this step is one of the heard bytes.
    fn update_audible(&mut self) {
        let chunks = self.bodies.x.len();
        self.audible.clear();
        let Some(heard) = &self.heard_bytes else {
            self.audible.resize(chunks, u32::MAX);
            return;
        };
        self.audible.resize(chunks, 0);
        let beacon = self.beacon.and_then(|b| b.on_air).map(|byte| (self.arena.robots, byte));
        for (k, byte) in self.payloads.iter().copied().enumerate().chain(beacon) {
            self.audible[k / LANES] |= u32::from(heard[usize::from(byte)]) << (k % LANES);
        }
    }

    /// Copies the bodies into the sensors' lanes and lists the pairs that may touch next step.
    fn update_bodies(&mut self) {
        self.bodies.update(&self.poses, &self.turns, &self.arena);
        self.bodies.contacts(self.arena.contact_m, &mut self.contacts);
    }

    // ---- beacon and objective ----------------------------------------------------------

    /// Whether the beacon's broadcast condition holds at this step (control step s = tick − 1
    /// exceeds TBar).
    fn beacon_broadcasting(&self) -> bool {
        self.beacon.is_some_and(|b| b.schedule.broadcasting(self.tick))
    }

    fn beacon_control(&mut self) {
        let broadcasting = self.beacon_broadcasting();
        if let Some(b) = &mut self.beacon {
            b.desired = broadcasting.then_some(b.schedule.message);
        }
    }

    fn post_step(&mut self) {
        self.positions.clear();
        self.positions.extend(self.poses.iter().map(|p| p.position));
        let context = StepContext {
            positions: &self.positions,
            robots: self.arena.robots,
            case: self.arena.case,
            beacon_message: self.beacon.map(|b| b.schedule.message),
            beacon_broadcasting: self.beacon_broadcasting(),
        };
        self.account.step(self.arena.mission, context);
        // The mission's message switch comes after the step's accounting, as in the reference.
        if let Some(b) = &mut self.beacon {
            b.schedule.end_of_step(self.arena.mission, self.tick);
        }
    }
}

impl Arena<'_> {
    /// Distance from `p` to the nearest inner wall face (negative outside).
    fn wall_clearance(&self, p: Vector2<f64>) -> f64 {
        self.faces.iter().map(|n| self.inner_apothem - n.dot(&p)).fold(f64::INFINITY, f64::min)
    }
}

/// The distance within which two bodies may touch after one more step: two radii, twice the
/// most a robot's centre moves in a step (its fastest wheel at the largest noise draw, through
/// its warp), and a centimetre for the pushes of the overlaps resolved; at least [`CLOSE_M`]
/// (which the design model keeps: its fastest step is 15.5 mm; the pseudo-reality's wheel warps
/// reach 25 mm, 13.03 cm). A larger distance lists more pairs, which changes no value where the
/// narrower one missed no contact.
fn contact_distance(model: &SimulationModel, warps: &[RobotWarps]) -> f64 {
    let noisy = f64::from(hal::MAX_WHEEL_SPEED_M_S) * (1.0 + model.wheels.noise_std_dev * crate::noise::NORMAL_MOST);
    let fastest = match model.perturbation.wheels {
        None => noisy,
        Some(w) => warps
            .iter()
            .flat_map(|r| r.wheels)
            .map(|(alpha, convex)| Warp::apply(alpha, convex, w.scale_m_s.unwrap_or(1.0), noisy))
            .fold(0.0, f64::max),
    };
    CLOSE_M.max(2.0 * BODY_RADIUS_M + 2.0 * fastest * STEP_S + 0.01)
}

fn draw_warps(model: &SimulationModel, rng: &mut Generator) -> RobotWarps {
    let mut draw = |max_alpha: Option<f64>| match max_alpha {
        Some(m) => (m * rng.uniform(), rng.bernoulli(0.5)),
        None => (0.0, true),
    };
    let p = &model.perturbation;
    RobotWarps {
        range: draw(p.rab_range.map(|w| w.max_alpha)),
        wheels: [draw(p.wheels.map(|w| w.max_alpha)), draw(p.wheels.map(|w| w.max_alpha))],
        proximity: std::array::from_fn(|_| draw(p.proximity.map(|w| w.max_alpha))),
    }
}

#[cfg(test)]
mod costs {
    //! What each part of a step costs, on a crowded swarm (`cargo test --release -p sim-hal
    //! costs -- --ignored --nocapture`): a guide for optimising, not a test of speed.

    use std::time::Instant;

    use super::*;

    fn crowded<'a>(mission: &'a Mission, model: &'a SimulationModel, seed: u64) -> World<'a> {
        let mut world = World::new(mission, model, seed).unwrap();
        let mut rng = generator(seed);
        let mut placed: Vec<Vector2<f64>> = Vec::new();
        for i in 0..mission.robots {
            let p = loop {
                let p = Vector2::new(rng.uniform_in(-0.45, 0.45), rng.uniform_in(-0.6, 0.3));
                if placed.iter().all(|q| (q - p).norm() > 0.075) {
                    break p;
                }
            };
            placed.push(p);
            world.set_pose(i, Pose { position: p, heading: rng.uniform_in(0.0, TAU) });
        }
        world
    }

    #[test]
    #[ignore]
    fn component_costs() {
        let mission = Mission::builtin("decision").unwrap().unwrap();
        let model = SimulationModel::design();
        let rounds = 20_000u32;
        let per = |t: Instant, calls: u32| t.elapsed().as_nanos() as f64 / f64::from(calls);
        let mut world = crowded(&mission, &model, 3);
        world.step(|_, r| {
            let _ = r.act(&Command { left_m_s: 0.1, right_m_s: 0.09, broadcast: 1 });
        });
        let scene = Scene {
            arena: &world.arena,
            poses: &world.poses,
            bodies: &world.bodies,
            payloads: &world.payloads,
            beacon_on_air: None,
            audible: &world.audible,
            silent: false,
            keys: world.keys,
        };
        let robots = mission.robots;
        let mut slot = Slot::default();
        // The fastest of 9 repeats: the machine is shared.
        let best = |f: &mut dyn FnMut() -> f64| (0..9).map(|_| f()).fold(f64::INFINITY, f64::min);
        let mut heard = 0;
        let receive = best(&mut || {
            let t = Instant::now();
            for k in 0..rounds {
                let i = k as usize % robots;
                medium::receive(&scene, i, &mut slot.readings.packets, &mut slot.order);
                heard += slot.readings.packets.len();
            }
            per(t, rounds)
        });
        println!("receive     {receive:7.1} ns/robot ({:.2} packets)", heard as f64 / f64::from(rounds) / 9.0);
        for (name, kind) in [("proximity", 0), ("light", 1), ("ground", 2)] {
            let mut sink = 0.0;
            let cost = best(&mut || {
                let t = Instant::now();
                for k in 0..rounds / 8 {
                    let chunk = k as usize % robots.div_ceil(LANES);
                    let lanes = if chunk == robots / LANES { (1 << (robots % LANES)) - 1 } else { 0xff };
                    sink += match kind {
                        0 => sensors::proximity(&scene, chunk, lanes)[0][0],
                        1 => sensors::light(&scene, chunk, lanes)[0][0],
                        _ => sensors::ground(&scene, chunk, lanes)[0][0],
                    };
                }
                per(t, rounds / 8 * 8)
            });
            println!("{name:11} {cost:7.1} ns/robot ({sink:.1})");
        }
        let steps = 2000;
        let t = Instant::now();
        for _ in 0..steps {
            world.act_and_move();
        }
        println!("act+move    {:7.1} ns/robot", per(t, steps * robots as u32));
        let t = Instant::now();
        for _ in 0..steps {
            world.update_bodies();
        }
        println!("bodies      {:7.1} ns/robot", per(t, steps * robots as u32));
    }
}

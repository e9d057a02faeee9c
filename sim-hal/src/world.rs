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

use std::convert::Infallible;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

use hal::rng::{Draw, Generator, derive_seed, generator};
use hal::sensors::{PROXIMITY_ANGLES_RAD, normalize_angle};
use hal::{Command, RabPacket, Readings, Robot, Sensing};
use nalgebra::Vector2;

use crate::SimError;
use crate::mission::{Mission, StartStep, WALL_HEIGHT_M, WALL_THICKNESS_M};
use crate::model::{Model, Warp};
use crate::objective::{Account, BeaconSchedule, StepContext};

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
/// Control period, s.
pub const STEP_S: f64 = 0.1;
/// Placement tries per robot before giving up, as the reference loop functions.
pub const PLACEMENT_TRIES: u32 = 1000;
/// Overlap-resolution passes per step.
const COLLISION_PASSES: usize = 4;
/// Bodies closer than this can be seen by proximity rays (ring + ray + body radius = 0.121 m)
/// or touch within the next step (2 radii + twice a step's 12 mm, with margin).
const CLOSE_M: f64 = 0.13;

/// A body's pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Position of the wheel-axis midpoint, m.
    pub position: Vector2<f64>,
    /// Heading, radians counter-clockwise from +x, in [0, 2π).
    pub heading: f64,
}

/// What every sensor of a body needs, computed once per step after the physics.
#[derive(Debug, Clone, Copy, Default)]
struct Frame {
    sin: f64,
    cos: f64,
    /// Distance to the nearest inner wall face.
    clearance: f64,
}

/// One random stream per kind of noise, so that leaving a sensor out (see [`Sensing`]) does not
/// change what the others draw.
#[derive(Debug, Clone)]
struct NoiseStreams {
    wheels: Generator,
    proximity: Generator,
    light: Generator,
    ground: Generator,
    packets: Generator,
}

impl NoiseStreams {
    fn new(seed: u64) -> NoiseStreams {
        let s = |k| generator(derive_seed(seed, k));
        NoiseStreams { wheels: s(1), proximity: s(2), light: s(3), ground: s(4), packets: s(5) }
    }
}

/// Per-robot pseudo-reality warps: (α, convex).
#[derive(Debug, Clone, Copy, Default)]
struct Warps {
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

/// One robot as its controller sees it during [`World::step`].
#[derive(Debug)]
pub struct SimRobot<'w> {
    id: u8,
    readings: &'w Readings,
    command: &'w mut Command,
}

impl Robot for SimRobot<'_> {
    type Error = Infallible;

    fn id(&self) -> u8 {
        self.id
    }

    fn sense(&mut self) -> Result<&Readings, Infallible> {
        Ok(self.readings)
    }

    fn act(&mut self, command: &Command) -> Result<(), Infallible> {
        *self.command = command.clamped();
        Ok(())
    }
}

/// One run of a mission.
#[derive(Debug, Clone)]
pub struct World<'a> {
    mission: &'a Mission,
    model: &'a Model,
    case: usize,
    tick: u32,
    robots: usize,
    /// Robots, then the beacon.
    poses: Vec<Pose>,
    commands: Vec<Command>,
    payloads: Vec<u8>,
    readings: Vec<Readings>,
    noise: NoiseStreams,
    sensing: Sensing,
    warps: Vec<Warps>,
    beacon: Option<BeaconState>,
    account: Account,
    /// Unit normals of the wall faces and the distance of the inner faces from the centre.
    faces: [Vector2<f64>; 12],
    inner_apothem: f64,
    /// Per step: squared distances between bodies, row-major.
    distance2: Vec<f64>,
    /// Per step and body: the bodies within `near_radius` (every interaction is shorter) and
    /// within `CLOSE_M` (what proximity rays can reach).
    near_flat: Vec<usize>,
    near_len: Vec<usize>,
    close_flat: Vec<usize>,
    close_len: Vec<usize>,
    near_radius: f64,
    /// The same for pairs with the beacon, whose range may be longer.
    beacon_radius: f64,
    /// Pairs closer than `CLOSE_M` after the last step: the only ones that can touch in the
    /// next (a step moves a robot by 12 mm at most).
    contacts: Vec<(usize, usize)>,
    /// Per step: heading sine and cosine and wall clearance of every body.
    frames: Vec<Frame>,

    /// Scratch for the medium and the objective.
    candidates: Vec<usize>,
    positions: Vec<Vector2<f64>>,
    ring: [Vector2<f64>; 8],
    ground_points: [Vector2<f64>; 3],
}

impl<'a> World<'a> {
    /// Sets up run `seed` of `mission` under `model` (already carrying the mission's overrides,
    /// see [`Mission::effective_model`]): draws the case, the beacon's schedule, the start poses
    /// and the pseudo-reality's warps, each from its own stream of `seed`.
    pub fn new(mission: &'a Mission, model: &'a Model, seed: u64) -> Result<World<'a>, SimError> {
        let mut placement = generator(derive_seed(seed, 1));
        let noise = NoiseStreams::new(derive_seed(seed, 2));
        let mut perturbation = generator(derive_seed(seed, 3));
        let robots = mission.robots;
        let case = placement.below(mission.cases.len() as u32) as usize;
        let faces = std::array::from_fn(|k| {
            let a = (k as f64) * PI / 6.0;
            Vector2::new(a.cos(), a.sin())
        });
        let inner_apothem = mission.apothem_m - WALL_THICKNESS_M / 2.0;
        let mut poses: Vec<Pose> = Vec::with_capacity(robots + 1);
        let beacon = mission.beacon.as_ref().map(|b| {
            poses.push(Pose { position: b.position, heading: 0.0 });
            let start_step = match b.start_step {
                StartStep::Fixed(s) => s,
                StartStep::Uniform(lo, hi) => lo + placement.below(hi - lo),
            };
            let message = mission.cases[case].beacon_message.expect("missions with a beacon give its message per case");
            BeaconState { schedule: BeaconSchedule::new(start_step, message), desired: None, on_air: None }
        });
        let mut world = World {
            mission,
            model,
            case,
            tick: 0,
            robots,
            poses: Vec::new(),
            commands: vec![Command::STOP; robots],
            payloads: vec![0; robots],
            readings: vec![Readings::default(); robots],
            noise,
            sensing: Sensing::ALL,
            warps: Vec::new(),
            beacon,
            account: Account::new(mission, &[]),
            faces,
            inner_apothem,
            distance2: vec![0.0; (robots + 1) * (robots + 1)],
            near_flat: vec![0; (robots + 1) * (robots + 1)],
            near_len: vec![0; robots + 1],
            close_flat: vec![0; (robots + 1) * (robots + 1)],
            close_len: vec![0; robots + 1],
            contacts: Vec::with_capacity(4 * robots),
            beacon_radius: model.rab.range_m.max(mission.beacon.as_ref().map_or(0.0, |b| b.range_m)).max(0.2)
                + BODY_RADIUS_M,
            near_radius: model.rab.range_m.max(0.2) + BODY_RADIUS_M,
            frames: Vec::new(),

            candidates: Vec::with_capacity(robots + 1),
            positions: Vec::with_capacity(robots + 1),
            ring: std::array::from_fn(|j| {
                let a = PI / 16.0 + j as f64 * PI / 4.0;
                Vector2::new(a.cos(), a.sin())
            }),
            ground_points: GROUND_SENSORS_M.map(|[x, y]| Vector2::new(x, y)),
        };
        let ([x0, x1], [y0, y1]) = mission.start;
        let mut placed: Vec<Pose> = poses;
        for robot in 0..robots {
            let mut tries = 0;
            let pose = loop {
                if tries == PLACEMENT_TRIES {
                    return Err(SimError::Placement { mission: mission.name.clone(), robot, tries });
                }
                tries += 1;
                let p = Vector2::new(placement.uniform_in(x0, x1), placement.uniform_in(y0, y1));
                let heading = placement.uniform_in(0.0, TAU);
                let inside = world.wall_clearance(p) >= BODY_RADIUS_M;
                let free = placed.iter().all(|o| (o.position - p).norm_squared() >= (2.0 * BODY_RADIUS_M).powi(2));
                if inside && free {
                    break Pose { position: p, heading };
                }
            };
            placed.push(pose);
        }
        // Robots first, then the beacon (it was placed first so that robots avoid it).
        if world.beacon.is_some() {
            placed.rotate_left(1);
        }
        world.poses = placed;
        world.update_frames();
        world.update_distances();
        world.warps = (0..robots).map(|_| draw_warps(model, &mut perturbation)).collect();
        let starts: Vec<Vector2<f64>> = world.poses.iter().map(|p| p.position).collect();
        world.account = Account::new(mission, &starts);
        Ok(world)
    }

    /// Simulates only the sensors `sensing` names (all by default). A sensor left out reads
    /// zeros (no packets), costs nothing and draws nothing: every noise kind has its own random
    /// stream, so the other sensors read exactly what they read with everything on.
    pub fn set_sensing(&mut self, sensing: Sensing) {
        self.sensing = sensing;
    }

    /// The mission.
    pub fn mission(&self) -> &Mission {
        self.mission
    }

    /// Steps done so far.
    pub fn tick(&self) -> u32 {
        self.tick
    }

    /// Whether the mission's duration is over.
    pub fn is_done(&self) -> bool {
        self.tick >= self.mission.steps
    }

    /// The run's case (index into `mission().cases`).
    pub fn case(&self) -> usize {
        self.case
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

    /// The readings robot `i` sensed this step.
    pub fn readings(&self, i: usize) -> &Readings {
        &self.readings[i]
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
        self.update_frames();
        self.update_distances();
    }

    /// One control step: act (last commands, with noise), physics, the medium, sensing, then
    /// `control(i, robot)` for every robot in id order, the beacon, and the objective.
    pub fn step(&mut self, mut control: impl FnMut(usize, &mut SimRobot<'_>)) {
        self.tick += 1;
        self.act_and_move();
        self.update_distances();
        let sensing = self.sensing;
        for i in 0..self.robots {
            if sensing.packets {
                self.sense_packets(i);
            }
            if sensing.proximity {
                self.sense_proximity(i);
            }
            if sensing.light {
                self.sense_light(i);
            }
            if sensing.ground {
                self.sense_ground(i);
            }
        }
        for i in 0..self.robots {
            let mut robot = SimRobot { id: i as u8, readings: &self.readings[i], command: &mut self.commands[i] };
            control(i, &mut robot);
        }
        self.beacon_control();
        self.post_step();
    }

    /// Runs the mission to its end with `control`, returning the score.
    pub fn run(&mut self, mut control: impl FnMut(usize, &mut SimRobot<'_>)) -> f64 {
        while !self.is_done() {
            self.step(&mut control);
        }
        self.score()
    }

    // ---- act and physics ---------------------------------------------------------------

    fn act_and_move(&mut self) {
        let sigma = self.model.wheels.noise_std_dev;
        let wheel_warp = self.model.perturbation.wheels;
        for i in 0..self.robots {
            let c = self.commands[i];
            let wheel = |v: f32, k: usize, normal: f64| {
                let mut v = f64::from(v);
                v += v * sigma * normal;
                if let Some(w) = wheel_warp {
                    let (alpha, convex) = self.warps[i].wheels[k];
                    v = v.signum() * Warp::apply(alpha, convex, w.scale_m_s.unwrap_or(1.0), v.abs());
                }
                v
            };
            let (noise_left, noise_right) =
                if sigma > 0.0 { self.noise.wheels.standard_normal_pair() } else { (0.0, 0.0) };
            let left = wheel(c.left_m_s, 0, noise_left);
            let right = wheel(c.right_m_s, 1, noise_right);
            self.payloads[i] = c.broadcast;
            let pose = &mut self.poses[i];
            let v = (left + right) / 2.0;
            let w = (right - left) / WHEEL_DISTANCE_M;
            let (s0, c0) = (self.frames[i].sin, self.frames[i].cos);
            if w.abs() < 1e-9 {
                pose.position += Vector2::new(c0, s0) * (v * STEP_S);
            } else {
                let turn = w * STEP_S;
                let heading = pose.heading + turn;
                let (st, ct) = small_sin_cos(turn);
                let (s1, c1) = (s0 * ct + c0 * st, c0 * ct - s0 * st);
                pose.position += Vector2::new(s1 - s0, c0 - c1) * (v / w);
                (self.frames[i].sin, self.frames[i].cos) = (s1, c1);
                pose.heading = if heading < 0.0 {
                    heading + TAU
                } else if heading >= TAU {
                    heading - TAU
                } else {
                    heading
                };
            }
        }
        if let Some(b) = &mut self.beacon {
            b.on_air = b.desired;
        }
        self.resolve_collisions();
    }

    /// Distance from `p` to the nearest inner wall face (negative outside).
    fn wall_clearance(&self, p: Vector2<f64>) -> f64 {
        self.faces.iter().map(|n| self.inner_apothem - n.dot(&p)).fold(f64::INFINITY, f64::min)
    }

    fn resolve_collisions(&mut self) {
        let d_min = 2.0 * BODY_RADIUS_M;
        for _ in 0..COLLISION_PASSES {
            let mut overlapping = false;
            for &(i, j) in &self.contacts {
                let d = self.poses[j].position - self.poses[i].position;
                let dist2 = d.norm_squared();
                if dist2 >= d_min * d_min {
                    continue;
                }
                overlapping = true;
                let dist = dist2.sqrt();
                let dir = if dist > 1e-12 { d / dist } else { Vector2::new(1.0, 0.0) };
                let push = dir * (d_min - dist);
                // The beacon (index `robots`) stands still; robots share the correction.
                match (i >= self.robots, j >= self.robots) {
                    (false, true) => self.poses[i].position -= push,
                    (true, false) => self.poses[j].position += push,
                    _ => {
                        self.poses[i].position -= push * 0.5;
                        self.poses[j].position += push * 0.5;
                    }
                }
            }
            self.keep_inside_walls();
            if !overlapping {
                break;
            }
        }
    }

    fn keep_inside_walls(&mut self) {
        let limit = self.inner_apothem - BODY_RADIUS_M;
        // A robot within the offset polygon's inscribed circle cannot touch a wall.
        for pose in &mut self.poses[..self.robots] {
            if pose.position.norm_squared() <= limit * limit {
                continue;
            }
            for _ in 0..2 {
                for n in &self.faces {
                    let excess = n.dot(&pose.position) - limit;
                    if excess > 0.0 {
                        pose.position -= n * excess;
                    }
                }
            }
        }
    }

    /// Recomputes every body's heading sine and cosine and wall clearance.
    fn update_frames(&mut self) {
        self.frames.clear();
        for pose in &self.poses {
            let (sin, cos) = pose.heading.sin_cos();
            self.frames.push(Frame { sin, cos, clearance: 0.0 });
        }
        self.update_clearances();
    }

    fn update_clearances(&mut self) {
        for (frame, pose) in self.frames.iter_mut().zip(&self.poses) {
            frame.clearance =
                self.faces.iter().map(|n| self.inner_apothem - n.dot(&pose.position)).fold(f64::INFINITY, f64::min);
        }
    }

    /// After the physics: wall clearances, squared distances between bodies, and near lists.
    fn update_distances(&mut self) {
        self.update_clearances();
        let n = self.poses.len();
        let near2 = self.near_radius * self.near_radius;
        let beacon2 = self.beacon_radius * self.beacon_radius;
        self.near_len[..n].fill(0);
        self.close_len[..n].fill(0);
        self.contacts.clear();
        for i in 0..n {
            let p = self.poses[i].position;
            for j in (i + 1)..n {
                let d2 = (self.poses[j].position - p).norm_squared();
                self.distance2[i * n + j] = d2;
                self.distance2[j * n + i] = d2;
                // The beacon, if any, is the last body.
                if d2 >= if j < self.robots { near2 } else { beacon2 } {
                    continue;
                }
                self.near_flat[i * n + self.near_len[i]] = j;
                self.near_len[i] += 1;
                self.near_flat[j * n + self.near_len[j]] = i;
                self.near_len[j] += 1;
                if d2 < CLOSE_M * CLOSE_M {
                    self.close_flat[i * n + self.close_len[i]] = j;
                    self.close_len[i] += 1;
                    self.close_flat[j * n + self.close_len[j]] = i;
                    self.close_len[j] += 1;
                    self.contacts.push((i, j));
                }
            }
        }
    }

    /// The bodies within `near_radius` of body `i`, in index order.
    fn near(&self, i: usize) -> &[usize] {
        let n = self.poses.len();
        &self.near_flat[i * n..i * n + self.near_len[i]]
    }

    /// The bodies within `CLOSE_M` of body `i`, in index order.
    fn close(&self, i: usize) -> &[usize] {
        let n = self.poses.len();
        &self.close_flat[i * n..i * n + self.close_len[i]]
    }

    fn distance2(&self, i: usize, j: usize) -> f64 {
        self.distance2[i * self.poses.len() + j]
    }

    // ---- sensors -----------------------------------------------------------------------

    /// Whether a body other than `a` and `b` cuts the segment between their centres.
    fn occluded(&self, a: usize, b: usize) -> bool {
        let (pa, pb) = (self.poses[a].position, self.poses[b].position);
        let ab = pb - pa;
        let length2 = self.distance2(a, b);
        // An occluder's centre lies within length + radius of both ends.
        let reach = (length2.sqrt() + BODY_RADIUS_M).powi(2);
        // An occluder is within length + radius of a, so in a's near list. Testing each one
        // outright is cheaper than pre-filtering by distance (fewer unpredictable branches).
        let _ = reach;
        let inverse = 1.0 / length2;
        let mut cut = false;
        for &k in self.near(a) {
            let ak = self.poses[k].position - pa;
            let t = (ak.dot(&ab) * inverse).clamp(0.0, 1.0);
            cut |= (k != b) & ((ak - ab * t).norm_squared() < BODY_RADIUS_M * BODY_RADIUS_M);
        }
        cut
    }

    fn sense_packets(&mut self, receiver: usize) {
        let loss = self.model.rab.loss_probability;
        let max_packets = self.model.rab.max_packets;
        let robot_range2 = self.model.rab.range_m.powi(2);
        let beacon_range2 = match (&self.mission.beacon, &self.beacon) {
            (Some(b), Some(state)) if state.on_air.is_some() => b.range_m.powi(2),
            _ => -1.0,
        };
        let n = self.poses.len();
        let in_range = |world: &World<'_>, sender: usize| {
            let range2 = if sender < world.robots { robot_range2 } else { beacon_range2 };
            world.distance2[receiver * n + sender] < range2
        };
        let mut packets = std::mem::take(&mut self.readings[receiver].packets);
        packets.clear();
        if max_packets == 0 {
            // Without a budget the order is irrelevant and range, loss and occlusion are
            // independent: draw a loss for every near body (branch-free), then test occlusion
            // only for the packets that are in range and survive.
            self.candidates.clear();
            self.candidates.resize(self.near_len[receiver], 0);
            let mut kept = 0;
            for k in 0..self.near_len[receiver] {
                let sender = self.near_flat[receiver * n + k];
                let survives = self.noise.packets.uniform() >= loss;
                self.candidates[kept] = sender;
                kept += usize::from(survives & in_range(self, sender));
            }
            for k in 0..kept {
                let sender = self.candidates[k];
                if !self.occluded(sender, receiver) {
                    packets.push(self.packet(sender, receiver));
                }
            }
        } else {
            // As argos3-epuck: senders in random order; occluded ones do not use the budget,
            // lost ones do.
            self.candidates.clear();
            for k in 0..self.near_len[receiver] {
                let sender = self.near_flat[receiver * n + k];
                if in_range(self, sender) {
                    self.candidates.push(sender);
                }
            }
            let mut order = std::mem::take(&mut self.candidates);
            self.noise.packets.shuffle(&mut order);
            let mut budget = max_packets;
            for &sender in &order {
                if budget == 0 {
                    break;
                }
                if self.occluded(sender, receiver) {
                    continue;
                }
                budget -= 1;
                if loss > 0.0 && self.noise.packets.bernoulli(loss) {
                    continue;
                }
                packets.push(self.packet(sender, receiver));
            }
            self.candidates = order;
        }
        self.readings[receiver].packets = packets;
    }

    fn packet(&mut self, sender: usize, receiver: usize) -> RabPacket {
        let mut v = self.poses[sender].position - self.poses[receiver].position;
        let mut vz = 0.0;
        let sigma = self.model.rab.noise_std_dev_m;
        if sigma > 0.0 {
            let length = sigma * self.noise.packets.standard_normal();
            let inclination = self.noise.packets.uniform_in(0.0, PI);
            let azimuth = self.noise.packets.uniform_in(0.0, TAU);
            v += Vector2::new(azimuth.cos(), azimuth.sin()) * (length * inclination.sin());
            vz = length * inclination.cos();
        }
        let mut range_cm = 100.0 * (v.norm_squared() + vz * vz).sqrt() - RAB_RANGE_OFFSET_CM;
        if let Some(w) = self.model.perturbation.rab_range {
            let (alpha, convex) = self.warps[receiver].range;
            if range_cm > 0.0 {
                range_cm = Warp::apply(alpha, convex, w.scale_cm.unwrap_or(100.0), range_cm);
            }
        }
        let mut bearing = normalize_angle(atan2(v.y, v.x) - self.poses[receiver].heading);
        if let Some(b) = self.model.perturbation.rab_bearing {
            bearing = normalize_angle(
                bearing + truncated_normal(&mut self.noise.packets, b.std_dev_deg, b.limit_deg).to_radians(),
            );
        }
        let (id, byte) = if sender < self.robots {
            (sender as u8, self.payloads[sender])
        } else {
            (BEACON_ID, self.beacon.and_then(|b| b.on_air).unwrap_or(0))
        };
        RabPacket { payload: [id, byte, 0, 0], range_cm: range_cm as f32, bearing_rad: bearing as f32 }
    }

    fn sense_proximity(&mut self, i: usize) {
        let pose = self.poses[i];
        let Frame { sin: s, cos: c, clearance } = self.frames[i];
        let rotate = |v: Vector2<f64>| Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y);
        let near = self.close(i);
        let near_wall = clearance < PROXIMITY_RING_M + PROXIMITY_RANGE_M;
        // Only faces within the rays' reach can be hit (one or two, at a corner).
        let mut walls = [Vector2::zeros(); 12];
        let mut wall_count = 0;
        if near_wall {
            for n in &self.faces {
                if self.inner_apothem - n.dot(&pose.position) < PROXIMITY_RING_M + PROXIMITY_RANGE_M {
                    walls[wall_count] = *n;
                    wall_count += 1;
                }
            }
        }
        let mut hits = [f64::INFINITY; 8];
        // A ray's line passes through the robot's centre, so it can hit a body only if the body
        // subtends it: at most the ray nearest the body's direction and one neighbour (the body's
        // half-width is below 30°, the rays 45° apart). Test those three.
        for &k in near {
            let rel = self.poses[k].position - pose.position;
            let local = Vector2::new(c * rel.x + s * rel.y, -s * rel.x + c * rel.y);
            let sector = ((atan2(local.y, local.x) - PI / 16.0) / (PI / 4.0)).round() as i64;
            for offset in [-1, 0, 1] {
                let j = (sector + offset).rem_euclid(8) as usize;
                let dir = self.ring[j];
                let oc = dir * PROXIMITY_RING_M - local;
                let b = dir.dot(&oc);
                let cc = oc.norm_squared() - BODY_RADIUS_M * BODY_RADIUS_M;
                let disc = b * b - cc;
                if disc < 0.0 {
                    continue;
                }
                let t = if cc <= 0.0 { 0.0 } else { -b - disc.sqrt() };
                if t >= 0.0 {
                    hits[j] = hits[j].min(t);
                }
            }
        }
        for n in &walls[..wall_count] {
            for (j, hit) in hits.iter_mut().enumerate() {
                let dir = rotate(self.ring[j]);
                let towards = n.dot(&dir);
                if towards > 0.0 {
                    let origin = pose.position + dir * PROXIMITY_RING_M;
                    *hit = hit.min(((self.inner_apothem - n.dot(&origin)) / towards).max(0.0));
                }
            }
        }
        let mut values = [0.0f64; 8];
        for (value, &hit) in values.iter_mut().zip(&hits) {
            if hit <= PROXIMITY_RANGE_M {
                *value = (298.701 * hit * hit - 36.8961 * hit + 1.08212).clamp(0.0, 1.0);
            }
        }
        let level = self.model.proximity.noise_level;
        let warp = self.model.perturbation.proximity;
        let noise: [f64; 8] = if level > 0.0 { self.noise.proximity.uniforms_in(-level, level) } else { [0.0; 8] };
        let readings = &mut self.readings[i].proximity;
        for j in 0..8 {
            let mut v = (values[j] + noise[j]).clamp(0.0, 1.0);
            if warp.is_some() {
                let (alpha, convex) = self.warps[i].proximity[j];
                v = Warp::apply(alpha, convex, 1.0, v).clamp(0.0, 1.0);
            }
            readings[j] = v as f32;
        }
    }

    /// Whether the ray from the base of robot `i` to the light at `light` is blocked.
    fn light_blocked(&self, i: usize, light: [f64; 3]) -> bool {
        let p = self.poses[i].position;
        let to = Vector2::new(light[0], light[1]) - p;
        let horizontal = to.norm();
        if horizontal <= 0.0 {
            return false;
        }
        let dir = to / horizontal;
        let rise = light[2] / horizontal;
        // How far the ray travels horizontally per metre of height.
        let run = horizontal / light[2].max(1e-12);
        // Bodies: the ray enters body k at horizontal distance t, at height rise·t.
        let body_reach = BODY_HEIGHT_M * run + BODY_RADIUS_M;
        // Only bodies ahead, within a radius of the ray and before the light, can block it.
        // Tested without branches: most candidates fail, unpredictably.
        let mut blocked = false;
        let mut test = |k: usize| {
            let oc = self.poses[k].position - p;
            let along = oc.dot(&dir);
            let across = dir.x * oc.y - dir.y * oc.x;
            let enter = along - (BODY_RADIUS_M * BODY_RADIUS_M - across * across).max(0.0).sqrt();
            blocked |= (across.abs() < BODY_RADIUS_M)
                & (along > -BODY_RADIUS_M)
                & (along <= body_reach)
                & (along - BODY_RADIUS_M <= horizontal)
                & (rise * enter.max(0.0) < BODY_HEIGHT_M);
        };
        if body_reach <= CLOSE_M {
            self.close(i).iter().for_each(|&k| test(k));
        } else if body_reach <= self.near_radius {
            self.near(i).iter().for_each(|&k| test(k));
        } else {
            (0..self.poses.len()).filter(|&k| k != i).for_each(test);
        }
        if blocked {
            return true;
        }
        // Walls: the ray leaves the arena through an inner face at horizontal distance t.
        let wall_reach = WALL_HEIGHT_M * run;
        if self.frames[i].clearance < wall_reach {
            // Only faces the ray can reach while still lower than the walls matter.
            let exit = self
                .faces
                .iter()
                .filter_map(|n| {
                    let gap = self.inner_apothem - n.dot(&p);
                    let towards = n.dot(&dir);
                    (towards > 0.0 && gap < wall_reach).then(|| gap / towards)
                })
                .fold(f64::INFINITY, f64::min);
            if exit < horizontal && rise * exit.max(0.0) < WALL_HEIGHT_M {
                return true;
            }
        }
        false
    }

    fn sense_light(&mut self, i: usize) {
        let mut values = [0.0f64; 8];
        let pose = self.poses[i];
        for light in &self.mission.lights {
            if light.intensity <= 0.0 {
                continue;
            }
            let to = Vector2::new(light.position[0], light.position[1]) - pose.position;
            let d = (to.norm_squared() + light.position[2].powi(2)).sqrt() / light.intensity;
            if d > 2.5 || self.light_blocked(i, light.position) {
                continue;
            }
            let g = (-2.0 * d).exp();
            // The light's direction in the robot frame, in [0, 2π) like the sensor angles.
            let mut angle = atan2(to.y, to.x) - pose.heading;
            if angle < 0.0 {
                angle += TAU;
            }
            for (j, value) in values.iter_mut().enumerate() {
                let mut delta = (angle - f64::from(PROXIMITY_ANGLES_RAD[j])).abs();
                if delta > PI {
                    delta = TAU - delta;
                }
                if delta < FRAC_PI_2 {
                    *value += g * (1.0 - delta * (2.0 / PI));
                }
            }
        }
        let level = self.model.light.noise_level;
        let noise: [f64; 8] = if level > 0.0 { self.noise.light.uniforms_in(-level, level) } else { [0.0; 8] };
        for j in 0..8 {
            self.readings[i].light[j] = (values[j] + noise[j]).clamp(0.0, 1.0) as f32;
        }
    }

    fn sense_ground(&mut self, i: usize) {
        let pose = self.poses[i];
        let Frame { sin: s, cos: c, .. } = self.frames[i];
        let level = self.model.ground.noise_level;
        let noise: [f64; 3] = if level > 0.0 { self.noise.ground.uniforms_in(-level, level) } else { [0.0; 3] };
        for (j, local) in self.ground_points.iter().enumerate() {
            let p = pose.position + Vector2::new(c * local.x - s * local.y, s * local.x + c * local.y);
            let v = self.mission.floor_level(self.case, p) + noise[j];
            self.readings[i].ground[j] = v.clamp(0.0, 1.0) as f32;
        }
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
            robots: self.robots,
            case: self.case,
            beacon_message: self.beacon.map(|b| b.schedule.message),
            beacon_broadcasting: self.beacon_broadcasting(),
        };
        self.account.step(self.mission, context);
        // The mission's message switch comes after the step's accounting, as in the reference.
        if let Some(b) = &mut self.beacon {
            b.schedule.end_of_step(self.mission, self.tick);
        }
    }
}

/// atan2(y, x) in (−π, π] to within 1e-9 rad, about three times cheaper than libm's: the
/// octant reduction and a degree-19 odd polynomial fitted to atan on [0, 1].
fn atan2(y: f64, x: f64) -> f64 {
    const C: [f64; 10] = [
        0.9999999805781068,
        -0.333_331_804_977_192_6,
        0.1999643917726148,
        -0.14247243423602438,
        0.1087810747883565,
        -0.082_140_288_276_803_38,
        0.055_032_491_107_969_58,
        -0.028_495_038_582_540_24,
        0.009_569_592_409_544_105,
        -0.001509802093165446,
    ];
    let (ax, ay) = (x.abs(), y.abs());
    if ax == 0.0 && ay == 0.0 {
        return if x.is_sign_negative() { if y.is_sign_negative() { -PI } else { PI } } else { y };
    }
    let (a, swapped) = if ay > ax { (ax / ay, true) } else { (ay / ax, false) };
    // Estrin's scheme: a shallow dependency chain instead of Horner's nine sequential steps.
    let t = a * a;
    let t2 = t * t;
    let t4 = t2 * t2;
    let t8 = t4 * t4;
    let p01 = C[0] + C[1] * t;
    let p23 = C[2] + C[3] * t;
    let p45 = C[4] + C[5] * t;
    let p67 = C[6] + C[7] * t;
    let p89 = C[8] + C[9] * t;
    let p = (p01 + p23 * t2) + (p45 + p67 * t2) * t4 + p89 * t8;
    let mut r = a * p;
    if swapped {
        r = FRAC_PI_2 - r;
    }
    if x < 0.0 {
        r = PI - r;
    }
    if y < 0.0 { -r } else { r }
}

/// sin and cos of a small angle (a step turns at most 0.46 rad; beyond 0.5, libm): Taylor series
/// to the 12th order, error below 1e-12, several times cheaper than `sin_cos`.
fn small_sin_cos(x: f64) -> (f64, f64) {
    if x.abs() > 0.5 {
        return x.sin_cos();
    }
    let x2 = x * x;
    let sin = x * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0 * (1.0 - x2 / 72.0 * (1.0 - x2 / 110.0)))));
    let cos = 1.0
        - x2 / 2.0 * (1.0 - x2 / 12.0 * (1.0 - x2 / 30.0 * (1.0 - x2 / 56.0 * (1.0 - x2 / 90.0 * (1.0 - x2 / 132.0)))));
    (sin, cos)
}

/// N(0, σ) truncated to ±limit by rejection (σ = 0 gives 0).
fn truncated_normal(rng: &mut Generator, sigma: f64, limit: f64) -> f64 {
    if sigma <= 0.0 {
        return 0.0;
    }
    loop {
        let x = sigma * rng.standard_normal();
        if x.abs() <= limit {
            return x;
        }
    }
}

fn draw_warps(model: &Model, rng: &mut Generator) -> Warps {
    let mut draw = |max_alpha: Option<f64>| match max_alpha {
        Some(m) => (m * rng.uniform(), rng.bernoulli(0.5)),
        None => (0.0, true),
    };
    let p = &model.perturbation;
    Warps {
        range: draw(p.rab_range.map(|w| w.max_alpha)),
        wheels: [draw(p.wheels.map(|w| w.max_alpha)), draw(p.wheels.map(|w| w.max_alpha))],
        proximity: std::array::from_fn(|_| draw(p.proximity.map(|w| w.max_alpha))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_atan2_matches_libm() {
        let mut worst: f64 = 0.0;
        for i in 0..2000 {
            let a = i as f64 / 2000.0 * TAU - PI;
            for r in [1e-6, 0.3, 1.0, 250.0] {
                let (y, x) = (r * a.sin(), r * a.cos());
                worst = worst.max((atan2(y, x) - y.atan2(x)).abs());
            }
        }
        assert!(worst < 2e-9, "{worst}");
        assert_eq!(atan2(0.0, 1.0), 0.0);
        assert_eq!(atan2(0.0, -1.0), PI);
        assert!((atan2(1.0, 0.0) - FRAC_PI_2).abs() < 1e-12);
        assert!((atan2(-1.0, -1.0) + 3.0 * PI / 4.0).abs() < 1e-9);
    }

    #[test]
    fn small_sin_cos_matches_libm() {
        for i in -100..=100 {
            let x = i as f64 / 50.0;
            let (s, c) = small_sin_cos(x);
            assert!((s - x.sin()).abs() < 1e-10 && (c - x.cos()).abs() < 1e-10, "{x}");
        }
    }
}

//! The eight behaviour modules, as AutoMoDe-Gianduja runs them.
//!
//! Each step a behaviour turns the [`Perception`] into wheel speeds. The vector-following
//! behaviours steer toward a vector `v` with [`wheels_toward`]: the faster wheel always runs at
//! 12 cm/s. When `v` is shorter than 0.1 they go straight instead.

use fsm_format::Behaviour;
use hal::rng::Draw;

use crate::reference::Perception;
use crate::vector::Vec2;

/// The reference models' top wheel speed, in cm/s (the hal's, one home for the fact).
pub const MAX_SPEED_CM_S: f64 = hal::MAX_WHEEL_SPEED_CM_S;

/// Below this length a steering vector is replaced by "straight ahead".
const SHORT_VECTOR: f64 = 0.1;

/// Proximity magnitude from which Exploration sees an obstacle.
const OBSTACLE: f64 = 0.1;

/// Wheel speeds in cm/s (the reference models' unit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wheels {
    /// Left wheel.
    pub left_cm_s: f64,
    /// Right wheel.
    pub right_cm_s: f64,
}

impl Wheels {
    /// Both wheels stopped.
    pub const STOPPED: Wheels = Wheels { left_cm_s: 0.0, right_cm_s: 0.0 };
    /// Both wheels at top speed.
    pub const STRAIGHT: Wheels = Wheels { left_cm_s: MAX_SPEED_CM_S, right_cm_s: MAX_SPEED_CM_S };
}

/// Steers toward `v`: with θ = angle(v) in [0, 2π), a target on the left (0 < θ < π) gives
/// (cos θ, 1), anything else (cos θ on the right wheel) gives (1, cos θ), scaled so that the
/// faster wheel runs at 12 cm/s. The zero vector stops.
pub fn wheels_toward(v: Vec2) -> Wheels {
    toward(v, v.length())
}

/// [`wheels_toward`] for a `v` whose length is known.
fn toward(v: Vec2, length: f64) -> Wheels {
    if v == Vec2::ZERO {
        return Wheels::STOPPED;
    }
    // cos θ without trigonometry; 0 < θ < π exactly when y > 0.
    let c = v.x / length;
    let (l, r) = if v.y > 0.0 { (c, 1.0) } else { (1.0, c) };
    // One wheel is at 1, the other at |cos θ| ≤ 1: the scale is 12 but where rounding makes
    // |cos θ| exceed 1 (the division is kept for that case only, so the result is the same).
    let largest = l.abs().max(r.abs());
    let scale = if largest == 1.0 { MAX_SPEED_CM_S } else { MAX_SPEED_CM_S / largest };
    Wheels { left_cm_s: l * scale, right_cm_s: r * scale }
}

/// Steers toward `v`, or straight ahead if `v` is shorter than 0.1.
fn steer(v: Vec2) -> Wheels {
    let length = v.length();
    if length < SHORT_VECTOR { Wheels::STRAIGHT } else { toward(v, length) }
}

/// α as the reference uses it: `att`/`rep` are stored in an 8-bit integer, so truncated.
fn strength(alpha: f64) -> f64 {
    alpha.trunc()
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    RandomWalk,
    /// Turning on the spot: steps left, counter-clockwise (true) or clockwise.
    Avoiding {
        steps_left: i32,
        counter_clockwise: bool,
    },
}

/// The only behaviour state: Exploration's random walk.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BehaviourState {
    mode: Mode,
}

impl Default for BehaviourState {
    fn default() -> Self {
        BehaviourState { mode: Mode::RandomWalk }
    }
}

impl BehaviourState {
    /// Back to the random walk, as on entering a state.
    pub fn reset(&mut self) {
        self.mode = Mode::RandomWalk;
    }

    /// Whether Exploration is turning on the spot: its next step reads nothing (it counts the
    /// turn down and sets the wheels), unless the state is entered afresh.
    pub fn is_turning(&self) -> bool {
        matches!(self.mode, Mode::Avoiding { .. })
    }
}

/// One step of `behaviour`. Draws from `rng` only when Exploration starts a turn.
pub fn step<R: Draw + ?Sized>(
    behaviour: &Behaviour,
    state: &mut BehaviourState,
    p: &Perception,
    rng: &mut R,
) -> Wheels {
    match *behaviour {
        Behaviour::Exploration { rwm, .. } => explore(rwm, state, p, rng),
        Behaviour::Stop { .. } => Wheels::STOPPED,
        Behaviour::Phototaxis { .. } => steer(p.light - 5.0 * p.proximity),
        Behaviour::AntiPhototaxis { .. } => steer(-p.light - 5.0 * p.proximity),
        Behaviour::Attraction { att, .. } => steer(strength(att) * p.attraction - 6.0 * p.proximity),
        Behaviour::Repulsion { rep, .. } => steer(-(strength(rep) * p.attraction) - 5.0 * p.proximity),
        Behaviour::AttractionToMessage { att, message } => {
            steer(strength(att) * p.message(message).vector - 6.0 * p.proximity)
        }
        Behaviour::RepulsionFromMessage { rep, message } => {
            steer(-(strength(rep) * p.message(message).vector) - 6.0 * p.proximity)
        }
    }
}

fn explore<R: Draw + ?Sized>(rwm: u8, state: &mut BehaviourState, p: &Perception, rng: &mut R) -> Wheels {
    match state.mode {
        Mode::RandomWalk => {
            // The angle is in [−π/2, π/2] exactly when x ≥ 0, and negative when y < 0.
            let in_front = p.proximity.x >= 0.0;
            if p.proximity.length() >= OBSTACLE && in_front {
                // ARGoS integer ranges exclude their maximum: a draw in [0, rwm).
                let steps = rng.below(u32::from(rwm)) as i32;
                // An obstacle on the right (negative angle) makes the robot turn left.
                state.mode = Mode::Avoiding { steps_left: steps, counter_clockwise: p.proximity.y < 0.0 };
            }
            Wheels::STRAIGHT
        }
        Mode::Avoiding { steps_left, counter_clockwise } => {
            let steps_left = steps_left - 1;
            state.mode =
                if steps_left <= 0 { Mode::RandomWalk } else { Mode::Avoiding { steps_left, counter_clockwise } };
            if counter_clockwise {
                Wheels { left_cm_s: -MAX_SPEED_CM_S, right_cm_s: MAX_SPEED_CM_S }
            } else {
                Wheels { left_cm_s: MAX_SPEED_CM_S, right_cm_s: -MAX_SPEED_CM_S }
            }
        }
    }
}

//! Behaviours and conditions against values worked out by hand from the reference formulas.

use fsm_format::{Behaviour, Condition, Gate, MessageCounting};
use hal::rng::Scripted;
use runtime::behaviours::{self, BehaviourState, Wheels, wheels_toward};
use runtime::conditions::fires;
use runtime::reference::{MessageStats, Perception};
use runtime::vector::Vec2;

fn wheels(l: f64, r: f64) -> Wheels {
    Wheels { left_cm_s: l, right_cm_s: r }
}

fn assert_wheels(actual: Wheels, expected: Wheels) {
    assert!(
        (actual.left_cm_s - expected.left_cm_s).abs() < 1e-9 && (actual.right_cm_s - expected.right_cm_s).abs() < 1e-9,
        "{actual:?} != {expected:?}"
    );
}

fn deg(d: f64) -> f64 {
    d.to_radians()
}

fn run(b: &Behaviour, p: &Perception) -> Wheels {
    behaviours::step(b, &mut BehaviourState::default(), p, &mut Scripted::none())
}

#[test]
fn steering_puts_the_faster_wheel_at_twelve() {
    assert_wheels(wheels_toward(Vec2::polar(1.0, 0.0)), wheels(12.0, 12.0));
    assert_wheels(wheels_toward(Vec2::polar(1.0, deg(90.0))), wheels(0.0, 12.0));
    assert_wheels(wheels_toward(Vec2::polar(1.0, deg(45.0))), wheels(12.0 * deg(45.0).cos(), 12.0));
    // θ = π falls in the "else" branch: left 1, right cos π.
    assert_wheels(wheels_toward(Vec2 { x: -1.0, y: 0.0 }), wheels(12.0, -12.0));
    assert_wheels(wheels_toward(Vec2::polar(1.0, deg(-90.0))), wheels(12.0, 0.0));
    assert_wheels(wheels_toward(Vec2::polar(0.3, deg(-60.0))), wheels(12.0, 6.0));
    assert_wheels(wheels_toward(Vec2::ZERO), Wheels::STOPPED);
}

#[test]
fn stop_stands_still() {
    assert_wheels(run(&Behaviour::Stop { broadcast: 1 }, &Perception::default()), Wheels::STOPPED);
}

#[test]
fn phototaxis_follows_light_minus_five_proximity_or_goes_straight() {
    let b = Behaviour::Phototaxis { broadcast: 0 };
    // Nothing perceived: the vector is shorter than 0.1, so straight ahead.
    assert_wheels(run(&b, &Perception::default()), Wheels::STRAIGHT);
    let light_left = Perception { light: Vec2::polar(0.5, deg(90.0)), ..Perception::default() };
    assert_wheels(run(&b, &light_left), wheels(0.0, 12.0));
    // Light ahead (0.5), obstacle ahead-left at 45° (0.2): v = (0.5, 0) − 5·0.2·(cos45, sin45).
    let p =
        Perception { light: Vec2::polar(0.5, 0.0), proximity: Vec2::polar(0.2, deg(45.0)), ..Perception::default() };
    let v = Vec2 { x: 0.5 - deg(45.0).cos(), y: -deg(45.0).sin() };
    assert_wheels(run(&b, &p), wheels_toward(v));
    assert_wheels(run(&b, &p), wheels(12.0, 12.0 * v.angle().cos()));
}

#[test]
fn anti_phototaxis_flees_the_light() {
    let b = Behaviour::AntiPhototaxis { broadcast: 0 };
    let light_left = Perception { light: Vec2::polar(0.5, deg(90.0)), ..Perception::default() };
    assert_wheels(run(&b, &light_left), wheels(12.0, 0.0));
}

#[test]
fn attraction_truncates_alpha_and_weighs_obstacles_six_times() {
    // One neighbour 10 cm to the left: V(1) = (0, 1/11) ≈ 0.091.
    let p = Perception { attraction: Vec2 { x: 0.0, y: 1.0 / 11.0 }, ..Perception::default() };
    // att 1.99 is used as 1: |V| < 0.1, straight ahead.
    assert_wheels(run(&Behaviour::Attraction { att: 1.99, broadcast: 0 }, &p), Wheels::STRAIGHT);
    // att 2 doubles it past 0.1: turn left.
    assert_wheels(run(&Behaviour::Attraction { att: 2.0, broadcast: 0 }, &p), wheels(0.0, 12.0));
    // Obstacle of 0.02 straight ahead and no neighbour: −6P = (−0.12, 0), length ≥ 0.1: turn around.
    let wall = Perception { proximity: Vec2 { x: 0.02, y: 0.0 }, ..Perception::default() };
    assert_wheels(run(&Behaviour::Attraction { att: 3.0, broadcast: 0 }, &wall), wheels(12.0, -12.0));
}

#[test]
fn repulsion_flees_neighbours_with_five_times_the_obstacle() {
    let p = Perception { attraction: Vec2 { x: 0.0, y: 1.0 / 11.0 }, ..Perception::default() };
    assert_wheels(run(&Behaviour::Repulsion { rep: 2.7, broadcast: 0 }, &p), wheels(12.0, 0.0));
    // Obstacle of 0.018 ahead: 5P = 0.09 < 0.1, so straight; RepulsionFromMessage uses 6P = 0.108.
    let wall = Perception { proximity: Vec2 { x: 0.018, y: 0.0 }, ..Perception::default() };
    assert_wheels(run(&Behaviour::Repulsion { rep: 1.0, broadcast: 0 }, &wall), Wheels::STRAIGHT);
    assert_wheels(run(&Behaviour::RepulsionFromMessage { rep: 1.0, message: 1 }, &wall), wheels(12.0, -12.0));
}

fn with_message(h: u8, count: u32, vector: Vec2) -> Perception {
    let mut p = Perception { attraction: vector, ..Perception::default() };
    p.messages[usize::from(h) - 1] = MessageStats { count, vector };
    p
}

#[test]
fn message_behaviours_follow_only_their_message() {
    let p = with_message(2, 1, Vec2::polar(0.3, deg(90.0)));
    // Message 2 on the left: attracted by 2, indifferent to 1 (straight ahead).
    assert_wheels(run(&Behaviour::AttractionToMessage { att: 1.0, message: 2 }, &p), wheels(0.0, 12.0));
    assert_wheels(run(&Behaviour::AttractionToMessage { att: 1.0, message: 1 }, &p), Wheels::STRAIGHT);
    assert_wheels(run(&Behaviour::RepulsionFromMessage { rep: 1.0, message: 2 }, &p), wheels(12.0, 0.0));
    // att truncation applies here too: 0.3·⌊1.5⌋ = 0.3, still ≥ 0.1; 0.05·1 is not.
    let faint = with_message(1, 1, Vec2::polar(0.05, deg(90.0)));
    assert_wheels(run(&Behaviour::AttractionToMessage { att: 1.5, message: 1 }, &faint), Wheels::STRAIGHT);
    assert_wheels(run(&Behaviour::AttractionToMessage { att: 2.0, message: 1 }, &faint), wheels(0.0, 12.0));
}

#[test]
fn exploration_turns_away_for_a_random_number_of_steps() {
    let b = Behaviour::Exploration { rwm: 7, broadcast: 0 };
    let mut state = BehaviourState::default();
    let free = Perception::default();
    // No obstacle: straight, and no random draw (the scripted generator would panic).
    assert_wheels(behaviours::step(&b, &mut state, &free, &mut Scripted::none()), Wheels::STRAIGHT);
    // Obstacle ahead-right (−30°, 0.2): this step still straight; the draw ⌊0.5·7⌋ = 3 turning
    // steps, counter-clockwise (away from the right).
    let right = Perception { proximity: Vec2::polar(0.2, deg(-30.0)), ..Perception::default() };
    let mut rng = Scripted::new(&[0.5]);
    assert_wheels(behaviours::step(&b, &mut state, &right, &mut rng), Wheels::STRAIGHT);
    for _ in 0..3 {
        assert_wheels(behaviours::step(&b, &mut state, &right, &mut Scripted::none()), wheels(-12.0, 12.0));
    }
    // Back to the random walk: the obstacle is seen again (next draw 0 → a single turning step).
    let mut rng = Scripted::new(&[0.0]);
    assert_wheels(behaviours::step(&b, &mut state, &right, &mut rng), Wheels::STRAIGHT);
    assert_wheels(behaviours::step(&b, &mut state, &free, &mut Scripted::none()), wheels(-12.0, 12.0));
    assert_wheels(behaviours::step(&b, &mut state, &free, &mut Scripted::none()), Wheels::STRAIGHT);
    // An obstacle on the left turns clockwise; one behind is ignored.
    let left = Perception { proximity: Vec2::polar(0.2, deg(30.0)), ..Perception::default() };
    behaviours::step(&b, &mut state, &left, &mut Scripted::new(&[0.9]));
    assert_wheels(behaviours::step(&b, &mut state, &free, &mut Scripted::none()), wheels(12.0, -12.0));
    let mut fresh = BehaviourState::default();
    let behind = Perception { proximity: Vec2::polar(0.9, deg(150.0)), ..Perception::default() };
    assert_wheels(behaviours::step(&b, &mut fresh, &behind, &mut Scripted::none()), Wheels::STRAIGHT);
    // Below 0.1 nothing is an obstacle.
    let faint = Perception { proximity: Vec2::polar(0.099, 0.0), ..Perception::default() };
    assert_wheels(behaviours::step(&b, &mut fresh, &faint, &mut Scripted::none()), Wheels::STRAIGHT);
}

#[test]
fn exploration_reset_abandons_a_turn() {
    let b = Behaviour::Exploration { rwm: 50, broadcast: 0 };
    let mut state = BehaviourState::default();
    let wall = Perception { proximity: Vec2::polar(0.5, 0.1), ..Perception::default() };
    behaviours::step(&b, &mut state, &wall, &mut Scripted::new(&[0.9]));
    state.reset();
    assert_wheels(behaviours::step(&b, &mut state, &Perception::default(), &mut Scripted::none()), Wheels::STRAIGHT);
}

fn floor(ground: f64) -> Perception {
    Perception { ground, ..Perception::default() }
}

fn check(c: &Condition, gate: Gate, counting: MessageCounting, p: &Perception, draws: &[f64]) -> bool {
    let mut rng = Scripted::new(draws);
    let fired = fires(c, gate, counting, p, &mut rng);
    assert_eq!(rng.remaining(), 0, "{c:?} did not draw {draws:?}");
    fired
}

const L: MessageCounting = MessageCounting::Logistic;

#[test]
fn floor_conditions_test_the_filtered_colour_then_draw() {
    let black = Condition::BlackFloor { p: 0.5 };
    assert!(check(&black, Gate::NONE, L, &floor(0.0), &[0.49]));
    assert!(!check(&black, Gate::NONE, L, &floor(0.0), &[0.5]));
    assert!(!check(&black, Gate::NONE, L, &floor(0.5), &[]));
    let gray = Condition::GrayFloor { p: 1.0 };
    assert!(check(&gray, Gate::NONE, L, &floor(0.5), &[0.999]));
    assert!(!check(&gray, Gate::NONE, L, &floor(1.0), &[]));
    assert!(!check(&gray, Gate::NONE, L, &floor(0.0), &[]));
    let white = Condition::WhiteFloor { p: 0.3 };
    assert!(check(&white, Gate::NONE, L, &floor(1.0), &[0.29]));
    assert!(!check(&white, Gate::NONE, L, &floor(0.5), &[]));
    assert!(!check(&Condition::FixedProbability { p: 0.0 }, Gate::NONE, L, &floor(0.5), &[0.0]));
    assert!(check(&Condition::FixedProbability { p: 0.7 }, Gate::NONE, L, &floor(0.5), &[0.69]));
}

#[test]
fn neighbour_counts_use_the_logistic_of_xi_minus_n() {
    // ξ = 3, η = 2, n = 4: z = 1/(1 + e^(2·(3−4))) = 1/(1 + e^−2) ≈ 0.880797.
    let z = 1.0 / (1.0 + (-2.0f64).exp());
    let p = Perception { neighbours: 4, ..Perception::default() };
    let c = Condition::NeighborCount { xi: 3, eta: 2.0 };
    assert!(check(&c, Gate::NONE, L, &p, &[z - 1e-6]));
    assert!(!check(&c, Gate::NONE, L, &p, &[z + 1e-6]));
    let inverted = Condition::InvertedNeighborCount { xi: 3, eta: 2.0 };
    assert!(check(&inverted, Gate::NONE, L, &p, &[1.0 - z - 1e-6]));
    assert!(!check(&inverted, Gate::NONE, L, &p, &[1.0 - z + 1e-6]));
    // η = 0: z = 1/2 whatever n.
    assert!(check(&Condition::NeighborCount { xi: 9, eta: 0.0 }, Gate::NONE, L, &Perception::default(), &[0.4999]));
}

#[test]
fn gianduja_message_counts_are_logistic_in_the_buffered_count() {
    // ξ = 1, η = 1, b = 2: z = 1/(1 + e^−1) ≈ 0.731059.
    let z = 1.0 / (1.0 + (-1.0f64).exp());
    let p = with_message(1, 2, Vec2::ZERO);
    let c = Condition::MessageCount { xi: 1, eta: 1.0, message: 1 };
    assert!(check(&c, Gate::NONE, L, &p, &[z - 1e-6]));
    assert!(!check(&c, Gate::NONE, L, &p, &[z + 1e-6]));
    let inverted = Condition::InvertedMessageCount { xi: 1, eta: 1.0, message: 1 };
    assert!(check(&inverted, Gate::NONE, L, &p, &[1.0 - z - 1e-6]));
}

#[test]
fn gianduja2_message_counts_are_deterministic_thresholds() {
    let t = MessageCounting::Threshold;
    let c = Condition::MessageCount { xi: 0, eta: 2.5, message: 3 };
    assert!(check(&c, Gate::NONE, t, &with_message(3, 3, Vec2::ZERO), &[]));
    assert!(!check(&c, Gate::NONE, t, &with_message(3, 2, Vec2::ZERO), &[]));
    // Another message does not count.
    assert!(!check(&c, Gate::NONE, t, &with_message(2, 9, Vec2::ZERO), &[]));
    let inverted = Condition::InvertedMessageCount { xi: 0, eta: 2.0, message: 3 };
    assert!(check(&inverted, Gate::NONE, t, &with_message(3, 1, Vec2::ZERO), &[]));
    assert!(!check(&inverted, Gate::NONE, t, &with_message(3, 2, Vec2::ZERO), &[]));
}

#[test]
fn the_e_gate_opens_when_more_than_tau_packets_carry_nu() {
    let c = Condition::FixedProbability { p: 1.0 };
    let gate = Gate { message: 1, threshold: 2 };
    // b = 2 is not more than τ = 2: closed, nothing drawn.
    assert!(!check(&c, gate, L, &with_message(1, 2, Vec2::ZERO), &[]));
    assert!(check(&c, gate, L, &with_message(1, 3, Vec2::ZERO), &[0.5]));
    // τ = 0 is allowed and means "any packet with ν".
    let any = Gate { message: 2, threshold: 0 };
    assert!(check(&c, any, L, &with_message(2, 1, Vec2::ZERO), &[0.5]));
    assert!(!check(&c, any, L, &Perception::default(), &[]));
    // ν = 0: ungated, whatever τ.
    assert!(check(&c, Gate { message: 0, threshold: 20 }, L, &Perception::default(), &[0.5]));
    // The gate and the condition's own test both hold: on gray floor a gated black-floor fails.
    let black = Condition::BlackFloor { p: 1.0 };
    assert!(!check(&black, any, L, &Perception { ground: 0.5, ..with_message(2, 5, Vec2::ZERO) }, &[]));
    assert!(check(&black, any, L, &Perception { ground: 0.0, ..with_message(2, 5, Vec2::ZERO) }, &[0.1]));
}

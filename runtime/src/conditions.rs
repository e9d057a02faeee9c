//! The eight condition modules and the E methods' message gate.

use fsm_format::{Condition, Gate, MessageCounting};
use hal::rng::Draw;

use crate::reference::Perception;

/// z(x) = 1 / (1 + e^(η(ξ − x))), the logistic of the count conditions.
fn logistic(eta: f64, xi: f64, x: f64) -> f64 {
    1.0 / (1.0 + (eta * (xi - x)).exp())
}

/// Whether a transition with `condition` and `gate` fires this step.
///
/// The gate (ν > 0) closes the transition unless more than τ buffered packets carry message ν
/// (τ = 0 allowed: any packet opens it). Then the condition decides, drawing one Bernoulli
/// variable from `rng` when its floor test passes (none for Gianduja2/3 message counts).
pub fn fires<R: Draw + ?Sized>(
    condition: &Condition,
    gate: Gate,
    counting: MessageCounting,
    p: &Perception,
    rng: &mut R,
) -> bool {
    if gate.message > 0 && p.message(gate.message).count <= u32::from(gate.threshold) {
        return false;
    }
    let n = f64::from(p.neighbours);
    match *condition {
        Condition::BlackFloor { p: prob } => p.ground <= 0.1 && rng.bernoulli(prob),
        Condition::GrayFloor { p: prob } => p.ground > 0.1 && p.ground < 0.95 && rng.bernoulli(prob),
        Condition::WhiteFloor { p: prob } => p.ground >= 0.95 && rng.bernoulli(prob),
        Condition::FixedProbability { p: prob } => rng.bernoulli(prob),
        Condition::NeighborCount { xi, eta } => rng.bernoulli(logistic(eta, f64::from(xi), n)),
        Condition::InvertedNeighborCount { xi, eta } => rng.bernoulli(1.0 - logistic(eta, f64::from(xi), n)),
        Condition::MessageCount { xi, eta, message } => {
            let b = f64::from(p.message(message).count);
            match counting {
                MessageCounting::Threshold => b > eta,
                _ => rng.bernoulli(logistic(eta, f64::from(xi), b)),
            }
        }
        Condition::InvertedMessageCount { xi, eta, message } => {
            let b = f64::from(p.message(message).count);
            match counting {
                MessageCounting::Threshold => b < eta,
                _ => rng.bernoulli(1.0 - logistic(eta, f64::from(xi), b)),
            }
        }
    }
}

//! Executing an EvoCom network.
//!
//! Inputs, in order (30 / 35 / 40 for ℓ = 1 / 2 / 3):
//! - 8 proximity readings, 8 light readings (raw, in [0, 1]);
//! - 3 ground values: the reference model's filtered floor colour, 0 (black), 0.5 (gray) or 1
//!   (white), the same in all three (docs/semantics.md, E2); in a network an earlier build
//!   designed ([`FloorInputs::EachSensor`]), each sensor's own level, 0 (≤ 0.1), 1 (≥ 0.95) or
//!   0.5, as it was designed with;
//! - z(n) = 1 − 2 / (1 + eⁿ), then V projected on the unit vectors at 45°, 135°, 225°, 315°;
//! - for each bit p < ℓ: z(γ_p), where γ_p = Σ b(h) over the messages h with bit p set; then for
//!   each bit p: the 4 projections of Γ_p = Σ V_h over the same messages;
//! - the bias, 1.
//!
//! Outputs o = 1 / (1 + e^(−w·x)): left and right wheel speeds mapped linearly from [0, 1] to
//! [−12, 12] cm/s, then one output per message bit, set when above 0.5. The bits form the id
//! h = Σ bit_p·2^p of the message broadcast (Table 3 of the paper).

use std::sync::LazyLock;

use fsm_format::{FloorInputs, Method, Network};

use crate::behaviours::{MAX_SPEED_CM_S, Wheels};
use crate::reference::Perception;
use crate::vector::Vec2;
use hal::Readings;

/// Largest input count (EvoCom3).
const MAX_INPUTS: usize = 40;

/// z(x) = 1 − 2 / (1 + eˣ): 0 for no one, toward 1 for many.
fn squash(x: f64) -> f64 {
    1.0 - 2.0 / (1.0 + x.exp())
}

/// [`squash`] of a count: from a table below 256 (the same values, computed once).
fn squash_count(count: u32) -> f64 {
    static TABLE: LazyLock<[f64; 256]> = LazyLock::new(|| std::array::from_fn(|k| squash(k as f64)));
    match TABLE.get(count as usize) {
        Some(&z) => z,
        None => squash(f64::from(count)),
    }
}

/// Whether the output 1 / (1 + e^(−s)) is above 0.5, without the exponential where the sign
/// of `s` decides: e^(−s) ≥ 1 for s ≤ 0, and clearly below 1 from 1e−9 on.
fn above_half(s: f64) -> bool {
    if s <= 0.0 {
        false
    } else if s >= 1e-9 {
        true
    } else {
        1.0 / (1.0 + (-s).exp()) > 0.5
    }
}

/// A ground sensor's level as the networks of builds before a1e2b42 read it
/// ([`FloorInputs::EachSensor`]).
fn ground_level(v: f32) -> f64 {
    if v <= 0.1 {
        0.0
    } else if v >= 0.95 {
        1.0
    } else {
        0.5
    }
}

/// The unit vectors the neighbour and message vectors are projected on.
fn projection_axes() -> [Vec2; 4] {
    [45.0f64, 135.0, 225.0, 315.0].map(|deg| Vec2::polar(1.0, deg.to_radians()))
}

/// The names of the inputs of a `method` network that reads the floor as `floor`, in the order
/// [`NetworkExecutor::inputs`] fills them (for diagrams and logs).
pub fn input_names(method: Method, floor: FloorInputs) -> Vec<String> {
    let mut names: Vec<String> = (0..8).map(|i| format!("prox{i}")).collect();
    names.extend((0..8).map(|i| format!("light{i}")));
    // The three ground inputs each hold the filtered floor colour (E2), named by the sensor
    // whose place they take; or, in an earlier build's network, that sensor's own level.
    let ground = match floor {
        FloorInputs::Filtered => ["floor (L)", "floor (C)", "floor (R)"],
        FloorInputs::EachSensor => ["ground L", "ground C", "ground R"],
    };
    names.extend(ground.map(String::from));
    names.push("z(n)".into());
    names.extend(["V·45°", "V·135°", "V·225°", "V·315°"].map(String::from));
    let bits = usize::from(method.message_bits());
    names.extend((0..bits).map(|p| format!("z(γ{p})")));
    for p in 0..bits {
        names.extend(["45°", "135°", "225°", "315°"].map(|a| format!("Γ{p}·{a}")));
    }
    names.push("bias".into());
    names
}

/// Lanes of the widest networks' sums: EvoCom3's 5 outputs (2 wheels, 3 bits) rounded up.
const MAX_OUTPUTS: usize = 8;

/// The weighted sums of all outputs at once: `columns` holds, input by input, the weight of each
/// of `L` outputs (zeros past the real ones). Each lane adds its products in input order from
/// −0.0, as `Iterator::sum` does along a row, so every sum is bit for bit the row's; the lanes
/// only let the processor add several outputs in one instruction.
#[inline(always)]
fn sums<const L: usize>(columns: &[f64], x: &[f64]) -> [f64; MAX_OUTPUTS] {
    let mut acc = [-0.0; L];
    for (column, &v) in columns.chunks_exact(L).zip(x) {
        for (a, &w) in acc.iter_mut().zip(column) {
            *a += w * v;
        }
    }
    let mut out = [0.0; MAX_OUTPUTS];
    out[..L].copy_from_slice(&acc);
    out
}

/// A network ready to run.
#[derive(Debug, Clone)]
pub struct NetworkExecutor {
    network: Network,
    bits: usize,
    inputs: usize,
    axes: [Vec2; 4],
    /// The weights input by input, [`lanes`](Self::lanes) outputs each (see [`sums`]).
    columns: Vec<f64>,
    /// Outputs rounded up to 4 or 8.
    lanes: usize,
}

impl NetworkExecutor {
    /// Prepares `network` (already valid for `method`).
    pub fn new(method: Method, network: Network) -> NetworkExecutor {
        let (inputs, outputs) = (method.network_inputs(), method.network_outputs());
        let lanes = if outputs <= 4 { 4 } else { MAX_OUTPUTS };
        let mut columns = vec![0.0; inputs * lanes];
        for (k, column) in columns.chunks_exact_mut(lanes).enumerate() {
            for (o, w) in column[..outputs].iter_mut().enumerate() {
                *w = network.weights[o * inputs + k];
            }
        }
        NetworkExecutor {
            network,
            bits: usize::from(method.message_bits()),
            inputs,
            axes: projection_axes(),
            columns,
            lanes,
        }
    }

    /// The network.
    pub fn network(&self) -> &Network {
        &self.network
    }

    /// The input vector for this step (see the module documentation for the order).
    pub fn inputs(&self, readings: &Readings, p: &Perception) -> Vec<f64> {
        let mut x = [0.0; MAX_INPUTS];
        self.fill_inputs(readings, p, &mut x);
        x[..self.inputs].to_vec()
    }

    fn fill_inputs(&self, readings: &Readings, p: &Perception, x: &mut [f64; MAX_INPUTS]) {
        let mut k = 0;
        let mut push = |v: f64| {
            x[k] = v;
            k += 1;
        };
        readings.proximity.iter().for_each(|&v| push(f64::from(v)));
        readings.light.iter().for_each(|&v| push(f64::from(v)));
        match self.network.floor {
            // The floor as RM2 gives it, as the paper's networks read it (the reference code
            // copies the filtered colour to the three inputs), not each sensor's own reading.
            FloorInputs::Filtered => (0..3).for_each(|_| push(p.ground)),
            FloorInputs::EachSensor => readings.ground.iter().for_each(|&v| push(ground_level(v))),
        }
        push(squash_count(p.neighbours));
        self.axes.iter().for_each(|a| push(p.attraction.dot(*a)));
        let mut gamma = [0u32; 3];
        let mut big_gamma = [Vec2::ZERO; 3];
        for h in 1..(1usize << self.bits) {
            let m = p.message(h as u8);
            for bit in 0..self.bits {
                if h & (1 << bit) != 0 {
                    gamma[bit] += m.count;
                    big_gamma[bit] += m.vector;
                }
            }
        }
        gamma[..self.bits].iter().for_each(|&g| push(squash_count(g)));
        for v in &big_gamma[..self.bits] {
            self.axes.iter().for_each(|a| push(v.dot(*a)));
        }
        push(1.0);
        debug_assert_eq!(k, self.inputs);
    }

    /// The weighted sums of the outputs for inputs `x` (the first `outputs` lanes).
    fn sums(&self, x: &[f64]) -> [f64; MAX_OUTPUTS] {
        match self.lanes {
            4 => sums::<4>(&self.columns, x),
            _ => sums::<MAX_OUTPUTS>(&self.columns, x),
        }
    }

    /// One control step: the wheels and the message id to broadcast.
    pub fn step(&self, readings: &Readings, p: &Perception) -> (Wheels, u8) {
        let mut x = [0.0; MAX_INPUTS];
        self.fill_inputs(readings, p, &mut x);
        let x = &x[..self.inputs];
        let sum = self.sums(x);
        let speed = |s: f64| (2.0 * (1.0 / (1.0 + (-s).exp())) - 1.0) * MAX_SPEED_CM_S;
        let wheels = Wheels { left_cm_s: speed(sum[0]), right_cm_s: speed(sum[1]) };
        let h = (0..self.bits).filter(|&bit| above_half(sum[2 + bit])).fold(0u8, |h, bit| h | (1 << bit));
        (wheels, h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_input_buffer_holds_every_methods_inputs() {
        let most = [Method::EvoCom, Method::EvoCom2, Method::EvoCom3].map(Method::network_inputs);
        assert_eq!(most.into_iter().max(), Some(MAX_INPUTS));
    }

    #[test]
    fn the_shortcuts_give_what_the_exponentials_give() {
        for count in [0, 1, 2, 7, 20, 255, 256, 300, 5000] {
            assert_eq!(squash_count(count), squash(f64::from(count)), "{count}");
        }
        let sigmoid = |s: f64| 1.0 / (1.0 + (-s).exp()) > 0.5;
        let mut values = vec![0.0, -0.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e-9, -1e-9, 5.0, -5.0];
        for k in 0..400 {
            let tiny = 10f64.powf(-(k as f64) / 10.0);
            values.extend([tiny, -tiny, f64::MIN_POSITIVE * tiny]);
        }
        for s in values {
            assert_eq!(above_half(s), sigmoid(s), "{s:e}");
        }
    }

    #[test]
    fn the_outputs_sums_are_each_rows_bit_for_bit() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            // Some exact zeros and negative weights, so that signed zeros are met too.
            let u = (state >> 11) as f64 / (1u64 << 53) as f64;
            if u < 0.1 { 0.0 } else { (u - 0.5) * 7.0 }
        };
        for method in [Method::EvoCom, Method::EvoCom2, Method::EvoCom3] {
            let (inputs, outputs) = (method.network_inputs(), method.network_outputs());
            for _ in 0..200 {
                let mut net = Network::zeros(method);
                net.weights.iter_mut().for_each(|w| *w = next());
                let x: Vec<f64> = (0..inputs).map(|_| next().abs() / 3.5).collect();
                let sum = NetworkExecutor::new(method, net.clone()).sums(&x);
                for (o, row) in net.weights.chunks_exact(inputs).enumerate() {
                    let expected: f64 = row.iter().zip(&x).map(|(w, v)| w * v).sum();
                    assert_eq!(sum[o].to_bits(), expected.to_bits(), "{method} output {o}");
                }
                assert_eq!(net.weights.len(), inputs * outputs);
            }
            // All products −0.0: the sum is −0.0 both ways.
            let mut net = Network::zeros(method);
            net.weights.iter_mut().for_each(|w| *w = -1.0);
            let sum = NetworkExecutor::new(method, net).sums(&vec![0.0; inputs]);
            let expected: f64 = vec![-1.0; inputs].iter().map(|w| w * 0.0).sum();
            assert_eq!(sum[0].to_bits(), expected.to_bits(), "{method}");
        }
    }

    #[test]
    fn the_names_follow_the_inputs() {
        for method in [Method::EvoCom, Method::EvoCom2, Method::EvoCom3] {
            let names = input_names(method, FloorInputs::Filtered);
            assert_eq!(names.len(), method.network_inputs(), "{method}");
            let exec = NetworkExecutor::new(method, Network::zeros(method));
            let mut readings = Readings::default();
            readings.light[3] = 0.75;
            let p = Perception { neighbours: 0, ground: 1.0, ..Perception::default() };
            let x = exec.inputs(&readings, &p);
            let at = |name: &str| x[names.iter().position(|n| n == name).unwrap()];
            assert_eq!(at("light3"), 0.75);
            assert_eq!(at("floor (R)"), 1.0);
            assert_eq!(at("bias"), 1.0);
            assert_eq!(names.last().map(String::as_str), Some("bias"));
        }
    }
}

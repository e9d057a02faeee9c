//! The range-and-bearing medium: what one robot receives in a step.
//!
//! A sender is heard if the receiver is within the sender's range and no other body cuts the
//! line between the two; each packet is then lost with the model's loss probability. Without a
//! packet budget (every built-in model) packets arrive in sender order. With a budget, as
//! argos3-epuck: senders in random order, occluded ones not using the budget, lost ones using it.

use std::f64::consts::{PI, TAU};

use hal::RabPacket;
use hal::rng::{Draw, generator};
use hal::sensors::normalize_angle;
use nalgebra::Vector2;

use wide::{CmpGt, CmpLt, f32x8, i16x8};

use super::geometry::{Bodies, LANES, bit_of, for_each_bit, mask};
use super::{BEACON_ID, BODY_RADIUS_M, RAB_RANGE_OFFSET_CM, Scene};
use crate::fastmath::{atan2, atan2_f32};
use crate::model::Warp;
use crate::noise::{StepKey, counter, sixteen_bit_lanes, truncated_normal};

/// Most chunks of lanes a world has (its robots and a beacon).
const MAX_CHUNKS: usize = (crate::mission::MAX_ROBOTS + 1).div_ceil(LANES);

/// The packets robot `receiver` hears this step, into `packets`; `order` is scratch.
///
/// Per chunk of senders at once: in range (a sender's own range decides: the beacon's may be
/// longer, and counts only while it speaks) and lost. Then the line of sight to each sender
/// left is tested against every body, a chunk at a time: with the models' losses (0.8, 0.9),
/// most receivers hear no sender that survives, so testing the few lines of sight left against
/// every body costs less than first finding the bodies near enough to cut one.
pub(super) fn receive(scene: &Scene<'_>, receiver: usize, packets: &mut Vec<RabPacket>, order: &mut Vec<usize>) {
    packets.clear();
    if scene.silent {
        return;
    }
    let bodies = scene.bodies;
    let (xr, yr) = (bodies.xs[receiver], bodies.ys[receiver]);
    let (px, py) = (f32x8::splat(xr), f32x8::splat(yr));
    let chunks = bodies.x.len();
    let beacon_silent = u32::from(scene.beacon_on_air.is_none());
    let mut in_range = [0u32; MAX_CHUNKS];
    let in_range = &mut in_range[..chunks];
    let mut heard_any = 0;
    let per_chunk = bodies.x.iter().zip(&bodies.y).zip(&bodies.range2).zip(bodies.reals()).zip(scene.audible);
    for (chunk, (heard, ((((&x, &y), &range2), &real), &audible))) in in_range.iter_mut().zip(per_chunk).enumerate() {
        let (dx, dy) = (x - px, y - py);
        let others = !bit_of(receiver, chunk) & real & !(beacon_silent * bodies.beacon_bit(chunk));
        *heard = mask((dx * dx + dy * dy).cmp_lt(range2)) & others & audible;
        heard_any |= *heard;
    }
    if heard_any == 0 {
        return;
    }
    let rab = &scene.arena.model.rab;
    let threshold = scene.arena.loss_threshold;
    let loss = scene.keys.loss;
    if rab.max_packets == 0 {
        // Without a budget, a lost packet takes nothing: the losses first, lines of sight only
        // for the packets that survive them.
        let mut survived = 0;
        for (chunk, heard) in in_range.iter_mut().enumerate() {
            if *heard != 0 {
                *heard &= !lost(loss, receiver, chunk, threshold);
                survived |= *heard;
            }
        }
        if survived == 0 {
            return;
        }
        for (chunk, &survivors) in in_range.iter().enumerate() {
            for_each_bit(survivors, chunk, |sender| {
                if !occluded(bodies, (xr, yr), sender) {
                    packets.push(packet(scene, sender, receiver));
                }
            });
        }
        return;
    }
    order.clear();
    for (chunk, &heard) in in_range.iter().enumerate() {
        for_each_bit(heard, chunk, |sender| order.push(sender));
    }
    generator(scene.keys.order.bits(counter(receiver, 0, 0))).shuffle(order);
    let mut left = rab.max_packets;
    for &sender in order.iter() {
        if left == 0 {
            break;
        }
        if occluded(bodies, (xr, yr), sender) {
            continue;
        }
        left -= 1;
        let chunk = sender / LANES;
        if lost(loss, receiver, chunk, threshold) & bit_of(sender, chunk) != 0 {
            continue;
        }
        packets.push(packet(scene, sender, receiver));
    }
}

/// Whether a body cuts the segment from the receiver at `(xr, yr)` to `sender`, testing every
/// body, a chunk at a time.
///
/// Bodies stand at least two radii apart (less the physics' fraction of a millimetre), so a
/// body can only cut the segment where it projects strictly between its ends: there, at a
/// distance |k × j| / |j| from it. The sender projects onto its own end, the receiver onto the
/// other: neither counts. A body that passes is within √(|j|² + r²) of the receiver (as
/// (k·j)² + (k × j)² = |k|²|j|²), and |j| is below the sender's range: far inside the largest
/// range plus a radius (a margin of centimetres, far beyond f32's rounding), the bodies the
/// test once gathered. The far bodies and the padding lanes cut nothing.
#[inline(always)]
fn occluded(bodies: &Bodies, (xr, yr): (f32, f32), sender: usize) -> bool {
    let r2 = (BODY_RADIUS_M * BODY_RADIUS_M) as f32;
    let (jx, jy) = (bodies.xs[sender] - xr, bodies.ys[sender] - yr);
    let length2 = jx * jx + jy * jy;
    let (length2, reach) = (f32x8::splat(length2), f32x8::splat(r2 * length2));
    (0..bodies.x.len()).any(|chunk| {
        let (kx, ky) = bodies.relative(chunk, xr, yr);
        let along = kx * jx + ky * jy;
        let across = kx * jy - ky * jx;
        mask(along.cmp_gt(f32x8::ZERO) & along.cmp_lt(length2) & (across * across).cmp_lt(reach)) != 0
    })
}

/// The loss probability in 16-bit steps: a packet is lost when its 16-bit uniform is below this
/// (so probabilities are resolved to 1/65536).
pub(super) fn loss_threshold(p: f64) -> u32 {
    (p.clamp(0.0, 1.0) * 65536.0 + 0.5) as u32
}

/// Which packets to `receiver` from the senders of chunk `chunk` are lost: 8 uniforms of 16
/// bits, from two 64-bit values, compared at once.
#[inline(always)]
fn lost(key: StepKey, receiver: usize, chunk: usize, threshold: u32) -> u32 {
    match threshold {
        0 => 0,
        65536.. => (1 << LANES) - 1,
        _ => {
            let words = [key.bits(counter(receiver, 2 * chunk, 0)), key.bits(counter(receiver, 2 * chunk + 1, 0))];
            // Unsigned order through the signed comparison: flip the top bit of both sides. Lane
            // k holds bits 16k to 16k + 15 of the pair (the first word's low half first).
            let values = i16x8::new(sixteen_bit_lanes(words.map(|w| w ^ 0x8000_8000_8000_8000)));
            let bound = i16x8::splat((threshold as u16 ^ 0x8000) as i16);
            values.cmp_lt(bound).move_mask() as u32
        }
    }
}

/// The packet `receiver` gets from `sender`: range and bearing with the model's noise and the
/// pseudo-reality's warps, the sender's payload.
#[inline(always)]
fn packet(scene: &Scene<'_>, sender: usize, receiver: usize) -> RabPacket {
    let arena = scene.arena;
    let (id, byte) = if sender < arena.robots {
        (sender as u8, scene.payloads[sender])
    } else {
        (BEACON_ID, scene.beacon_on_air.unwrap_or(0))
    };
    let payload = [id, byte, 0, 0];
    if arena.rab_perturbed {
        return perturbed_packet(scene, sender, receiver, payload);
    }
    // The design model: the exact range, and the bearing in the receiver's frame.
    let bodies = scene.bodies;
    let (vx, vy) = (bodies.xs[sender] - bodies.xs[receiver], bodies.ys[sender] - bodies.ys[receiver]);
    let (s, c) = (bodies.sin[receiver], bodies.cos[receiver]);
    let range_cm = 100.0 * (vx * vx + vy * vy).sqrt() - RAB_RANGE_OFFSET_CM as f32;
    let bearing_rad = atan2_f32(c * vy - s * vx, c * vx + s * vy);
    RabPacket { payload, range_cm, bearing_rad }
}

/// [`packet`] under a model with range-and-bearing noise or warps (`Arena::rab_perturbed`).
fn perturbed_packet(scene: &Scene<'_>, sender: usize, receiver: usize, payload: [u8; 4]) -> RabPacket {
    let arena = scene.arena;
    let model = arena.model;
    let key = scene.keys.packet;
    // Value 0: the noise's normal; 1: its inclination and azimuth; 2: the bearing offset.
    let draw = |k: usize| key.uniform_pair(counter(receiver, sender, k));
    let receiver_pose = scene.poses[receiver];
    let mut v = scene.poses[sender].position - receiver_pose.position;
    let mut vz = 0.0;
    let sigma = model.rab.noise_std_dev_m;
    if sigma > 0.0 {
        // A random 3-D vector: length N(0, σ), inclination U(0, π), azimuth U(0, 2π).
        let (normal, _) = key.normal_pair(counter(receiver, sender, 0));
        let length = sigma * f64::from(normal);
        let (a, b) = draw(1);
        let inclination = PI * f64::from(a);
        let azimuth = TAU * f64::from(b);
        v += Vector2::new(azimuth.cos(), azimuth.sin()) * (length * inclination.sin());
        vz = length * inclination.cos();
    }
    let mut range_cm = 100.0 * (v.norm_squared() + vz * vz).sqrt() - RAB_RANGE_OFFSET_CM;
    if let Some(w) = model.perturbation.rab_range {
        let (alpha, convex) = arena.warps[receiver].range;
        if range_cm > 0.0 {
            range_cm = Warp::apply(alpha, convex, w.scale_cm.unwrap_or(100.0), range_cm);
        }
    }
    let mut bearing = normalize_angle(atan2(v.y, v.x) - receiver_pose.heading);
    if let Some(b) = model.perturbation.rab_bearing {
        let offset_deg = truncated_normal(f64::from(draw(2).0), b.std_dev_deg, b.limit_deg);
        bearing = normalize_angle(bearing + offset_deg.to_radians());
    }
    RabPacket { payload, range_cm: range_cm as f32, bearing_rad: bearing as f32 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::geometry::FAR_M;

    /// `n` bodies at least two radii apart in a square of side `side` m, in lanes.
    fn scattered(n: usize, side: f64, seed: u64) -> Bodies {
        let mut rng = generator(seed);
        let mut at: Vec<(f32, f32)> = Vec::new();
        while at.len() < n {
            let p = ((rng.uniform() * side) as f32, (rng.uniform() * side) as f32);
            let apart = |q: &(f32, f32)| (p.0 - q.0).hypot(p.1 - q.1) >= 2.0 * BODY_RADIUS_M as f32;
            if at.iter().all(apart) {
                at.push(p);
            }
        }
        let lanes = |pick: fn(&(f32, f32)) -> f32| -> Vec<f32x8> {
            at.chunks(LANES).map(|c| f32x8::new(std::array::from_fn(|l| c.get(l).map_or(FAR_M, pick)))).collect()
        };
        let mut bodies = Bodies::default();
        bodies.count = n;
        (bodies.x, bodies.y) = (lanes(|p| p.0), lanes(|p| p.1));
        bodies.xs = at.iter().map(|p| p.0).collect();
        bodies.ys = at.iter().map(|p| p.1).collect();
        bodies
    }

    #[test]
    fn every_body_tested_cuts_the_same_lines_of_sight_as_the_bodies_within_reach() {
        // The rule before: only the bodies within the range plus a radius of the receiver,
        // one at a time. Crowded and sparse swarms, every pair in range: a robot's 0.5 m, and a
        // beacon's longer range.
        let r = BODY_RADIUS_M as f32;
        let mut cut = 0;
        for (seed, side, range) in [(1, 0.6, 0.5f32), (2, 0.9, 0.5), (3, 1.5, 0.5), (4, 1.5, 0.9)] {
            let bodies = scattered(20, side, seed);
            for receiver in 0..bodies.count {
                let (xr, yr) = (bodies.xs[receiver], bodies.ys[receiver]);
                for sender in (0..bodies.count).filter(|&s| s != receiver) {
                    let (jx, jy) = (bodies.xs[sender] - xr, bodies.ys[sender] - yr);
                    let length2 = jx * jx + jy * jy;
                    if length2 >= range * range {
                        continue;
                    }
                    let near = (0..bodies.count).filter(|&k| k != receiver).any(|k| {
                        let (kx, ky) = (bodies.xs[k] - xr, bodies.ys[k] - yr);
                        let (along, across) = (kx * jx + ky * jy, kx * jy - ky * jx);
                        kx * kx + ky * ky < (range + r) * (range + r)
                            && along > 0.0
                            && along < length2
                            && across * across < r * r * length2
                    });
                    assert_eq!(occluded(&bodies, (xr, yr), sender), near, "seed {seed}, {receiver} → {sender}");
                    cut += usize::from(near);
                }
            }
        }
        assert!(cut > 100, "only {cut} lines of sight cut: the test would not see a difference");
    }
}

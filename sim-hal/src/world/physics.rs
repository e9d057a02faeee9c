//! Acting and moving: wheel noise and warps, the exact arc of each differential drive over a
//! step, then overlaps resolved and robots kept inside the walls. In f64.

use std::f64::consts::TAU;

use nalgebra::Vector2;

use super::{BODY_RADIUS_M, STEP_S, WHEEL_DISTANCE_M, World};
use crate::fastmath::small_sin_cos;
use crate::model::Warp;
use crate::noise::{Kind, counter};

/// Overlap-resolution passes per step.
const COLLISION_PASSES: usize = 4;

impl World<'_> {
    /// Applies the commands of the last step (with noise and warps), moves the robots, puts the
    /// beacon's byte on air, and separates bodies.
    pub(super) fn act_and_move(&mut self) {
        let sigma = self.arena.model.wheels.noise_std_dev;
        let wheel_warp = self.arena.model.perturbation.wheels;
        let key = self.arena.noise.key(Kind::Wheels, self.tick);
        for i in 0..self.arena.robots {
            let c = self.slots[i].command;
            let warps = &self.arena.warps[i];
            let wheel = |v: f32, k: usize, normal: f32| {
                let mut v = f64::from(v);
                v += v * sigma * f64::from(normal);
                if let Some(w) = wheel_warp {
                    let (alpha, convex) = warps.wheels[k];
                    v = v.signum() * Warp::apply(alpha, convex, w.scale_m_s.unwrap_or(1.0), v.abs());
                }
                v
            };
            // Noise scales the speed: a stopped robot's draw would change nothing.
            let moving = c.left_m_s != 0.0 || c.right_m_s != 0.0;
            let (noise_left, noise_right) =
                if sigma > 0.0 && moving { key.normal_pair(counter(i, 0, 0)) } else { (0.0, 0.0) };
            let left = wheel(c.left_m_s, 0, noise_left);
            let right = wheel(c.right_m_s, 1, noise_right);
            self.payloads[i] = c.broadcast;
            let pose = &mut self.poses[i];
            let v = (left + right) / 2.0;
            let w = (right - left) / WHEEL_DISTANCE_M;
            let (s0, c0) = self.turns[i];
            if w.abs() < 1e-9 {
                pose.position += Vector2::new(c0, s0) * (v * STEP_S);
            } else {
                let turn = w * STEP_S;
                let heading = pose.heading + turn;
                let (st, ct) = small_sin_cos(turn);
                let (s1, c1) = (s0 * ct + c0 * st, c0 * ct - s0 * st);
                pose.position += Vector2::new(s1 - s0, c0 - c1) * (v / w);
                self.turns[i] = (s1, c1);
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

    fn resolve_collisions(&mut self) {
        let d_min = 2.0 * BODY_RADIUS_M;
        let robots = self.arena.robots;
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
                match (i >= robots, j >= robots) {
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
        let limit = self.arena.inner_apothem - BODY_RADIUS_M;
        // A robot within the offset polygon's inscribed circle cannot touch a wall.
        for pose in &mut self.poses[..self.arena.robots] {
            if pose.position.norm_squared() <= limit * limit {
                continue;
            }
            // Two rounds (a corner pushes back along two faces); a round that corrects
            // nothing would be followed by one that corrects nothing either.
            for _ in 0..2 {
                let mut moved = false;
                for n in &self.arena.faces {
                    let excess = n.dot(&pose.position) - limit;
                    if excess > 0.0 {
                        pose.position -= n * excess;
                        moved = true;
                    }
                }
                if !moved {
                    break;
                }
            }
        }
    }

    /// Recomputes every body's heading sine and cosine from its heading.
    pub(super) fn update_turns(&mut self) {
        self.turns.clear();
        self.turns.extend(self.poses.iter().map(|p| p.heading.sin_cos()));
    }
}

//! Proximity, light and ground sensors, as argos3-epuck models them (see the module
//! documentation of [`super`]), computed for the robots of one chunk of lanes at once: each
//! function takes a chunk and the lanes (robots) to compute, and returns one reading per lane.

use std::f32::consts::{FRAC_PI_2, PI, TAU};

use wide::{CmpGe, CmpGt, CmpLe, CmpLt, f32x8};

use super::geometry::{LANES, bit_of, for_each_bit, mask};
use super::{BODY_HEIGHT_M, BODY_RADIUS_M, CLOSE_M, GROUND_SENSORS_M, PROXIMITY_RANGE_M, PROXIMITY_RING_M, Scene};
use crate::mission::WALL_HEIGHT_M;
use crate::model::Warp;
use crate::noise::counter;

const RING: f32 = PROXIMITY_RING_M as f32;
const REACH: f32 = PROXIMITY_RANGE_M as f32;
const RADIUS: f32 = BODY_RADIUS_M as f32;

/// The proximity rays' directions in the robot frame: 11.25° + k·45°.
pub(super) fn ray_directions() -> (f32x8, f32x8) {
    let angle = |j: usize| std::f64::consts::PI / 16.0 + j as f64 * std::f64::consts::PI / 4.0;
    (
        f32x8::new(std::array::from_fn(|j| angle(j).cos() as f32)),
        f32x8::new(std::array::from_fn(|j| angle(j).sin() as f32)),
    )
}

/// Where each of the 8 rays of every robot in `lanes` of chunk `chunk` first meets another body
/// or a wall (∞ for none), m from the ring: per lane (robot), the rays in lanes.
fn ray_hits(scene: &Scene<'_>, chunk: usize, lanes: u32) -> [f32x8; LANES] {
    let bodies = scene.bodies;
    let (rx, ry) = (scene.arena.ray_x, scene.arena.ray_y);
    let mut hits = [f32x8::splat(f32::INFINITY); LANES];
    let (px, py) = (bodies.x[chunk], bodies.y[chunk]);
    let close2 = f32x8::splat((CLOSE_M * CLOSE_M) as f32);
    let ring = f32x8::splat(RING);
    for (k, (&xk, &yk)) in bodies.xs.iter().zip(&bodies.ys).enumerate() {
        let (dx, dy) = (f32x8::splat(xk) - px, f32x8::splat(yk) - py);
        let close = mask((dx * dx + dy * dy).cmp_lt(close2)) & lanes & !bit_of(k, chunk);
        if close == 0 {
            continue;
        }
        let (dx, dy) = (dx.to_array(), dy.to_array());
        for_each_bit(close, 0, |lane| {
            // Body k in robot i's frame; each ray against its disc.
            let i = chunk * LANES + lane;
            let (s, c) = (bodies.sin[i], bodies.cos[i]);
            let (wx, wy) = (dx[lane], dy[lane]);
            let (lx, ly) = (c * wx + s * wy, -s * wx + c * wy);
            let far = f32x8::splat(lx * lx + ly * ly - RADIUS * RADIUS);
            let along = rx * lx + ry * ly;
            // Ray origin o = RING·dir, oc = o − L: b = dir·oc, cc = |oc|² − r².
            let b = ring - along;
            let cc = f32x8::splat(RING * RING) - along * (2.0 * RING) + far;
            let disc = b * b - cc;
            let inside = cc.cmp_le(f32x8::ZERO);
            let t = inside.blend(f32x8::ZERO, -b - disc.fast_max(f32x8::ZERO).sqrt());
            let hit = disc.cmp_ge(f32x8::ZERO) & t.cmp_ge(f32x8::ZERO);
            hits[lane] = hit.blend(hits[lane].fast_min(t), hits[lane]);
        });
    }
    // Walls: only faces within the rays' reach can be hit (one or two, at a corner).
    let arena = scene.arena;
    let near_wall = mask(bodies.clearance[chunk].cmp_lt(f32x8::splat(RING + REACH))) & lanes;
    for_each_bit(near_wall, 0, |lane| {
        let i = chunk * LANES + lane;
        let (s, c) = (bodies.sin[i], bodies.cos[i]);
        let (x, y) = (f64::from(bodies.xs[i]), f64::from(bodies.ys[i]));
        let (dx, dy) = (rx * c - ry * s, rx * s + ry * c);
        for n in &arena.faces {
            let gap = (arena.inner_apothem - (n.x * x + n.y * y)) as f32;
            if gap >= RING + REACH {
                continue;
            }
            let towards = dx * n.x as f32 + dy * n.y as f32;
            let t = ((f32x8::splat(gap) - towards * RING) / towards).fast_max(f32x8::ZERO);
            hits[lane] = towards.cmp_gt(f32x8::ZERO).blend(hits[lane].fast_min(t), hits[lane]);
        }
    });
    hits
}

/// The 8 proximity readings of each robot in `lanes` of chunk `chunk`.
pub(super) fn proximity(scene: &Scene<'_>, chunk: usize, lanes: u32) -> [[f32; 8]; LANES] {
    let hits = ray_hits(scene, chunk, lanes);
    let model = scene.arena.model;
    let level = model.proximity.noise_level as f32;
    let mut out = [[0.0; 8]; LANES];
    for_each_bit(lanes, 0, |lane| {
        let i = chunk * LANES + lane;
        let h = hits[lane];
        let value = (h * h * 298.701 - h * 36.8961 + 1.08212).fast_max(f32x8::ZERO).fast_min(f32x8::ONE);
        let value = h.cmp_le(f32x8::splat(REACH)).blend(value, f32x8::ZERO);
        let noise = scene.keys.proximity.symmetric_lanes(counter(i, 0, 0), level);
        out[lane] = (value + noise).fast_max(f32x8::ZERO).fast_min(f32x8::ONE).to_array();
        if model.perturbation.proximity.is_some() {
            for (j, v) in out[lane].iter_mut().enumerate() {
                let (alpha, convex) = scene.arena.warps[i].proximity[j];
                *v = Warp::apply(alpha, convex, 1.0, f64::from(*v)).clamp(0.0, 1.0) as f32;
            }
        }
    });
    out
}

/// The 8 light readings of each robot in `lanes` of chunk `chunk`: the robots in lanes, each
/// light's share summed per sensor, then transposed to one reading per robot.
pub(super) fn light(scene: &Scene<'_>, chunk: usize, lanes: u32) -> [[f32; 8]; LANES] {
    let bodies = scene.bodies;
    let arena = scene.arena;
    let (px, py) = (bodies.x[chunk], bodies.y[chunk]);
    let (s, c) = (bodies.sin_lanes[chunk], bodies.cos_lanes[chunk]);
    // values[j]: sensor j of every robot of the chunk.
    let mut values = [f32x8::ZERO; 8];
    for light in &arena.lights {
        let (tx, ty) = (f32x8::splat(light.x) - px, f32x8::splat(light.y) - py);
        let horizontal2 = tx * tx + ty * ty;
        let horizontal = horizontal2.sqrt();
        let d = (horizontal2 + light.z * light.z).sqrt() * light.inverse_intensity;
        let shines = d.cmp_le(f32x8::splat(2.5)) & !blocked(scene, chunk, lanes, (tx, ty), horizontal, light.z);
        if mask(shines) & lanes == 0 {
            continue;
        }
        let g = (d * -2.0).exp();
        // The light's direction in the robot frame, in [0, 2π) like the sensor angles.
        let angle = (c * ty - s * tx).atan2(c * tx + s * ty);
        let angle = angle.cmp_lt(f32x8::ZERO).blend(angle + TAU, angle);
        for (j, value) in values.iter_mut().enumerate() {
            let delta = (angle - arena.light_angles[j]).abs();
            let delta = delta.cmp_gt(f32x8::splat(PI)).blend(f32x8::splat(TAU) - delta, delta);
            let share = (f32x8::ONE - delta * (2.0 / PI)) * g;
            *value += (shines & delta.cmp_lt(f32x8::splat(FRAC_PI_2))).blend(share, f32x8::ZERO);
        }
    }
    let per_robot = f32x8::transpose(values);
    let level = arena.model.light.noise_level as f32;
    let mut out = [[0.0; 8]; LANES];
    for_each_bit(lanes, 0, |lane| {
        let noise = scene.keys.light.symmetric_lanes(counter(chunk * LANES + lane, 0, 0), level);
        out[lane] = (per_robot[lane] + noise).fast_max(f32x8::ZERO).fast_min(f32x8::ONE).to_array();
    });
    out
}

/// For each robot of the chunk, whether the ray from its base to a light, `to` away
/// horizontally (length `horizontal`) and `height` up, is blocked by a body or a wall.
fn blocked(
    scene: &Scene<'_>,
    chunk: usize,
    lanes: u32,
    (tx, ty): (f32x8, f32x8),
    horizontal: f32x8,
    height: f32,
) -> f32x8 {
    let bodies = scene.bodies;
    let (px, py) = (bodies.x[chunk], bodies.y[chunk]);
    // A robot right under the light sees it (horizontal = 0 makes every test below false).
    let (ux, uy) = (tx / horizontal, ty / horizontal);
    let rise = f32x8::splat(height) / horizontal;
    // How far the ray travels horizontally per metre of height.
    let run = horizontal / height.max(1e-12);
    // Bodies: the ray enters body k at horizontal distance t, at height rise·t. Only bodies
    // ahead, within a radius of the ray and before the light, can block it.
    let body_reach = run * BODY_HEIGHT_M as f32 + RADIUS;
    let (radius, body_height) = (f32x8::splat(RADIUS), f32x8::splat(BODY_HEIGHT_M as f32));
    let mut hit_lanes = 0;
    for (k, (&xk, &yk)) in bodies.xs.iter().zip(&bodies.ys).enumerate() {
        let (ox, oy) = (f32x8::splat(xk) - px, f32x8::splat(yk) - py);
        let along = ox * ux + oy * uy;
        let across = oy * ux - ox * uy;
        let beside = across.abs().cmp_lt(radius)
            & along.cmp_gt(-radius)
            & along.cmp_le(body_reach)
            & (along - radius).cmp_le(horizontal);
        // Most bodies are nowhere near the ray: the height test only for those that are.
        let candidates = mask(beside) & !bit_of(k, chunk) & !hit_lanes;
        if candidates == 0 {
            continue;
        }
        let enter = along - (radius * radius - across * across).fast_max(f32x8::ZERO).sqrt();
        let hit = beside & (enter.fast_max(f32x8::ZERO) * rise).cmp_lt(body_height);
        hit_lanes |= mask(hit) & candidates;
    }
    // Walls: the ray leaves the arena through an inner face at horizontal distance t; only
    // faces the ray reaches while still lower than the walls matter.
    let arena = scene.arena;
    let wall_reach = run * WALL_HEIGHT_M as f32;
    if mask(bodies.clearance[chunk].cmp_lt(wall_reach)) & lanes & !hit_lanes != 0 {
        let mut exit = f32x8::splat(f32::INFINITY);
        let apothem = f32x8::splat(arena.inner_apothem as f32);
        for n in &arena.faces {
            let (nx, ny) = (n.x as f32, n.y as f32);
            let gap = apothem - (px * nx + py * ny);
            let towards = ux * nx + uy * ny;
            let reached = towards.cmp_gt(f32x8::ZERO) & gap.cmp_lt(wall_reach);
            exit = reached.blend(exit.fast_min(gap / towards), exit);
        }
        let wall =
            exit.cmp_lt(horizontal) & (exit.fast_max(f32x8::ZERO) * rise).cmp_lt(f32x8::splat(WALL_HEIGHT_M as f32));
        hit_lanes |= mask(wall);
    }
    f32x8::new(std::array::from_fn(|l| if hit_lanes & (1 << l) != 0 { f32::from_bits(u32::MAX) } else { 0.0 }))
}

/// The 3 ground readings of each robot in `lanes` of chunk `chunk`.
pub(super) fn ground(scene: &Scene<'_>, chunk: usize, lanes: u32) -> [[f32; 3]; LANES] {
    let bodies = scene.bodies;
    let arena = scene.arena;
    let (px, py) = (bodies.x[chunk], bodies.y[chunk]);
    let (s, c) = (bodies.sin_lanes[chunk], bodies.cos_lanes[chunk]);
    let points: [(f32x8, f32x8); 3] = GROUND_SENSORS_M.map(|[x, y]| {
        let (x, y) = (x as f32, y as f32);
        (px + c * x - s * y, py + s * x + c * y)
    });
    let points = points.map(|(x, y)| (x.to_array(), y.to_array()));
    let level = arena.model.ground.noise_level as f32;
    let floor = arena.mission.floor_map(arena.case);
    let mut out = [[0.0; 3]; LANES];
    for_each_bit(lanes, 0, |lane| {
        let i = chunk * LANES + lane;
        let noise: [f32; 3] = scene.keys.ground.symmetric(counter(i, 0, 0), level);
        for (j, (x, y)) in points.iter().enumerate() {
            out[lane][j] = (floor.level(x[lane], y[lane]) + noise[j]).clamp(0.0, 1.0);
        }
    });
    out
}

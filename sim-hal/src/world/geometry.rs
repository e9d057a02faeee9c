//! The bodies as the sensors see them after the physics: positions in f32, as a structure of
//! arrays in chunks of [`LANES`] (SIMD vectors), so that a sensor tests one robot against every
//! body at once.
//!
//! f32 is enough: positions in a 2.5 m arena keep 0.2 µm, far below what any sensor resolves,
//! and every reading the sensors produce is an f32. The motion itself stays in f64.

use wide::{CmpLt, f32x8};

use super::{Arena, Pose};

/// Bodies tested together (one SIMD vector).
pub(super) const LANES: usize = 8;

/// Where padding lanes sit: far from everything, so that no distance, ray or segment test
/// passes on them.
pub(super) const FAR_M: f32 = 1000.0;

/// The bodies (robots, then the beacon) in chunks of lanes.
#[derive(Debug, Clone, Default)]
pub(super) struct Bodies {
    /// Real bodies; the lanes beyond are padding.
    pub(super) count: usize,
    /// Positions, m, [`LANES`] bodies per chunk.
    pub(super) x: Vec<f32x8>,
    pub(super) y: Vec<f32x8>,
    /// The same, one per real body.
    pub(super) xs: Vec<f32>,
    pub(super) ys: Vec<f32>,
    /// Heading sine and cosine, one per real body and in chunks.
    pub(super) sin: Vec<f32>,
    pub(super) cos: Vec<f32>,
    pub(super) sin_lanes: Vec<f32x8>,
    pub(super) cos_lanes: Vec<f32x8>,
    /// Distance to the nearest inner wall face, m, in chunks.
    pub(super) clearance: Vec<f32x8>,
    /// The square of each lane's emission range, m² (−1 for padding).
    pub(super) range2: Vec<f32x8>,
    /// Per chunk, the lanes that hold real bodies, as bits.
    real: Vec<u32>,
    /// The beacon's index, if the mission has one.
    pub(super) beacon: Option<usize>,
}

/// The bit of body `k` in the mask of chunk `chunk` (0 if it is in another chunk).
#[inline(always)]
pub(super) fn bit_of(k: usize, chunk: usize) -> u32 {
    if k / LANES == chunk { 1 << (k % LANES) } else { 0 }
}

/// The lanes of a comparison that hold, as bits.
#[inline(always)]
pub(super) fn mask(m: f32x8) -> u32 {
    m.move_mask() as u32
}

/// Calls `each(k)` for every body whose bit is set in the mask `bits` of chunk `chunk`.
#[inline(always)]
pub(super) fn for_each_bit(mut bits: u32, chunk: usize, mut each: impl FnMut(usize)) {
    while bits != 0 {
        each(chunk * LANES + bits.trailing_zeros() as usize);
        bits &= bits - 1;
    }
}

impl Bodies {
    /// Positions of chunk `chunk` relative to (px, py).
    #[inline(always)]
    pub(super) fn relative(&self, chunk: usize, px: f32, py: f32) -> (f32x8, f32x8) {
        (self.x[chunk] - f32x8::splat(px), self.y[chunk] - f32x8::splat(py))
    }

    /// The masks of real bodies, chunk by chunk.
    #[inline(always)]
    pub(super) fn reals(&self) -> &[u32] {
        &self.real
    }

    /// The bit of the beacon in chunk `chunk` (0 if it is not there, or there is none).
    #[inline(always)]
    pub(super) fn beacon_bit(&self, chunk: usize) -> u32 {
        self.beacon.map_or(0, |b| bit_of(b, chunk))
    }

    /// Copies `poses` (with their heading sines and cosines) into the lanes.
    pub(super) fn update(&mut self, poses: &[Pose], turns: &[(f64, f64)], arena: &Arena<'_>) {
        let n = poses.len();
        // What depends only on the bodies' number and kinds is set once per run.
        let fresh = self.count != n || self.range2.is_empty();
        self.count = n;
        self.xs.clear();
        self.ys.clear();
        self.xs.extend(poses.iter().map(|p| p.position.x as f32));
        self.ys.extend(poses.iter().map(|p| p.position.y as f32));
        self.sin.clear();
        self.cos.clear();
        self.sin.extend(turns.iter().map(|t| t.0 as f32));
        self.cos.extend(turns.iter().map(|t| t.1 as f32));
        let chunk = |v: &[f32], c: usize, pad: f32| {
            let mut lanes = [pad; LANES];
            let part = &v[c * LANES..v.len().min(c * LANES + LANES)];
            lanes[..part.len()].copy_from_slice(part);
            f32x8::new(lanes)
        };
        let chunks = n.div_ceil(LANES);
        for (lanes, v, pad) in [
            (&mut self.x, &self.xs, FAR_M),
            (&mut self.y, &self.ys, FAR_M),
            (&mut self.sin_lanes, &self.sin, 0.0),
            (&mut self.cos_lanes, &self.cos, 1.0),
        ] {
            lanes.clear();
            lanes.extend((0..chunks).map(|c| chunk(v, c, pad)));
        }
        let apothem = f32x8::splat(arena.inner_apothem as f32);
        self.clearance.clear();
        self.clearance.extend(self.x.iter().zip(&self.y).map(|(&x, &y)| {
            arena.faces.iter().fold(f32x8::splat(f32::INFINITY), |nearest, n| {
                nearest.fast_min(apothem - (x * n.x as f32 + y * n.y as f32))
            })
        }));
        if fresh {
            // Ranges are fixed for the run: the robots' model range, the mission's beacon range.
            let robot = arena.model.rab.range_m;
            let beacon = arena.mission.beacon.as_ref().map_or(0.0, |b| b.range_m);
            let range = |k: usize| match k {
                k if k < arena.robots => robot,
                k if k < n => beacon,
                _ => -1.0,
            };
            self.range2 = (0..chunks)
                .map(|c| {
                    f32x8::new(std::array::from_fn(|l| {
                        let r = range(c * LANES + l);
                        if r < 0.0 { -1.0 } else { (r * r) as f32 }
                    }))
                })
                .collect();
            self.real = (0..chunks)
                .map(|c| {
                    let left = n.saturating_sub(c * LANES);
                    if left >= LANES { (1 << LANES) - 1 } else { (1 << left) - 1 }
                })
                .collect();
            self.beacon = arena.mission.beacon.as_ref().map(|_| arena.robots);
        }
    }

    /// The pairs (i, j), i < j, of bodies closer than `close` (centre to centre), into `out`.
    pub(super) fn contacts(&self, close: f32, out: &mut Vec<(usize, usize)>) {
        out.clear();
        let close2 = f32x8::splat(close * close);
        let chunks = self.x.len();
        let (x, y, real) = (&self.x, &self.y, &self.real[..chunks]);
        for (i, (&xi, &yi)) in self.xs.iter().zip(&self.ys).enumerate() {
            let (px, py) = (f32x8::splat(xi), f32x8::splat(yi));
            // Only chunks from i's on, and in i's chunk only the lanes after i: each pair once.
            let mut after = !((2u32 << (i % LANES)) - 1);
            for chunk in i / LANES..chunks {
                let (dx, dy) = (x[chunk] - px, y[chunk] - py);
                let near = mask((dx * dx + dy * dy).cmp_lt(close2)) & after & real[chunk];
                for_each_bit(near, chunk, |j| out.push((i, j)));
                after = u32::MAX;
            }
        }
    }
}

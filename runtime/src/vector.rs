//! A plain 2-D vector in the robot frame (x forward, y left).

use std::ops::{Add, AddAssign, Mul, Neg, Sub};

/// A 2-D vector.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Vec2 {
    /// Forward component.
    pub x: f64,
    /// Leftward component.
    pub y: f64,
}

impl Vec2 {
    /// The zero vector.
    pub const ZERO: Vec2 = Vec2 { x: 0.0, y: 0.0 };

    /// The vector of length `length` at angle `angle` (radians, counter-clockwise from x).
    pub fn polar(length: f64, angle: f64) -> Vec2 {
        let (s, c) = sin_cos(angle);
        Vec2 { x: length * c, y: length * s }
    }

    /// Euclidean length.
    pub fn length(self) -> f64 {
        // Not `hypot`: its overflow care costs more than a whole behaviour step, and our
        // components are small.
        (self.x * self.x + self.y * self.y).sqrt()
    }

    /// Angle in (−π, π] (0 for the zero vector).
    pub fn angle(self) -> f64 {
        self.y.atan2(self.x)
    }

    /// Dot product.
    pub fn dot(self, other: Vec2) -> f64 {
        self.x * other.x + self.y * other.y
    }
}

/// sin and cos of `x`, to within 4e-16 for |x| ≤ 4π (bearings and sensor angles), several times
/// cheaper than libm's `sin_cos`, which a step of the reference model calls once per packet.
/// The angle is reduced to r in [−π/4, π/4] by a multiple of π/2 (in two parts, so r keeps its
/// precision), then Taylor series of r to r¹⁵ and r¹⁶; beyond 4π, libm.
pub fn sin_cos(x: f64) -> (f64, f64) {
    if !(x.abs() <= 4.0 * std::f64::consts::PI) {
        return x.sin_cos();
    }
    // π/2 as the double nearest it plus what that double misses (Cody–Waite reduction).
    const PI_2_HIGH: f64 = std::f64::consts::FRAC_PI_2;
    const PI_2_LOW: f64 = 6.123_233_995_736_766e-17;
    // Rounding to the nearest integer by the 1.5·2⁵² trick (f64::round is a libm call on
    // x86-64 without SSE4.1); |k| ≤ 8 here.
    const ROUND: f64 = 6_755_399_441_055_744.0;
    let k = (x * std::f64::consts::FRAC_2_PI + ROUND) - ROUND;
    let r = (x - k * PI_2_HIGH) - k * PI_2_LOW;
    let r2 = r * r;
    let sin = r
        * (1.0
            + r2 * (-1.0 / 6.0
                + r2 * (1.0 / 120.0
                    + r2 * (-1.0 / 5040.0
                        + r2 * (1.0 / 362_880.0
                            + r2 * (-1.0 / 39_916_800.0
                                + r2 * (1.0 / 6_227_020_800.0 + r2 * (-1.0 / 1_307_674_368_000.0))))))));
    let cos = 1.0
        + r2 * (-0.5
            + r2 * (1.0 / 24.0
                + r2 * (-1.0 / 720.0
                    + r2 * (1.0 / 40_320.0
                        + r2 * (-1.0 / 3_628_800.0
                            + r2 * (1.0 / 479_001_600.0
                                + r2 * (-1.0 / 87_178_291_200.0 + r2 * (1.0 / 20_922_789_888_000.0))))))));
    // Quadrants 0 to 3: (s, c), (c, −s), (−s, −c), (−c, s), by selects (a jump table here
    // mispredicts most of the time).
    let quadrant = (k as i64) & 3;
    let (first, second) = if quadrant & 1 == 1 { (cos, sin) } else { (sin, cos) };
    let first = if quadrant >> 1 == 1 { -first } else { first };
    let second = if ((quadrant + 1) >> 1) & 1 == 1 { -second } else { second };
    (first, second)
}

impl Add for Vec2 {
    type Output = Vec2;
    fn add(self, o: Vec2) -> Vec2 {
        Vec2 { x: self.x + o.x, y: self.y + o.y }
    }
}

impl AddAssign for Vec2 {
    fn add_assign(&mut self, o: Vec2) {
        self.x += o.x;
        self.y += o.y;
    }
}

impl Sub for Vec2 {
    type Output = Vec2;
    fn sub(self, o: Vec2) -> Vec2 {
        Vec2 { x: self.x - o.x, y: self.y - o.y }
    }
}

impl Neg for Vec2 {
    type Output = Vec2;
    fn neg(self) -> Vec2 {
        Vec2 { x: -self.x, y: -self.y }
    }
}

impl Mul<Vec2> for f64 {
    type Output = Vec2;
    fn mul(self, v: Vec2) -> Vec2 {
        Vec2 { x: self * v.x, y: self * v.y }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn sin_cos_matches_libm() {
        let mut worst: f64 = 0.0;
        for i in -40_000..=40_000 {
            let x = f64::from(i) / 40_000.0 * 4.0 * std::f64::consts::PI;
            let (s, c) = super::sin_cos(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
        }
        assert!(worst < 4e-16, "{worst}");
        assert_eq!(super::sin_cos(0.0), (0.0, 1.0));
        assert_eq!(super::sin_cos(100.0), 100f64.sin_cos());
    }
}

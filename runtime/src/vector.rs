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
        let (s, c) = angle.sin_cos();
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

//! The e-puck's fixed sensor layout, as the robot reports it.

use std::f32::consts::PI;

/// Directions of the 8 proximity sensors (and of the 8 light sensors, the same receivers) in the
/// robot frame, radians counter-clockwise from the front: ≈ 17°, 50°, 90°, 150°, 210°, 270°,
/// 310°, 343°. These are the angles the e-puck control interface reports with each reading and
/// that the reference models use to build the proximity and light vectors
/// (argos3-epuck `ci_epuck_proximity_sensor.cpp`). Index 0 is front-left, 7 front-right.
pub const PROXIMITY_ANGLES_RAD: [f32; 8] =
    [PI / 10.5884, PI / 3.5999, PI / 2.0, PI / 1.2, PI / 0.8571, PI / 0.6667, PI / 0.5806, PI / 0.5247];

/// Same as [`PROXIMITY_ANGLES_RAD`]: the light readings come from the same receivers.
pub const LIGHT_ANGLES_RAD: [f32; 8] = PROXIMITY_ANGLES_RAD;

/// Number of ground sensors (left, centre, right).
pub const GROUND_SENSORS: usize = 3;

/// An angle brought into (−π, π], as argos3-epuck reports range-and-bearing bearings: whole
/// turns taken off one by one, as it does, for angles within two turns; an exact remainder first
/// beyond that, so that no angle, however large, makes it loop long. Not a number for infinities
/// and NaN.
#[inline]
pub fn normalize_angle(mut a: f64) -> f64 {
    if !a.is_finite() {
        return f64::NAN;
    }
    if a.abs() > 2.0 * std::f64::consts::TAU {
        a %= std::f64::consts::TAU;
    }
    while a > std::f64::consts::PI {
        a -= std::f64::consts::TAU;
    }
    while a <= -std::f64::consts::PI {
        a += std::f64::consts::TAU;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn any_angle_is_brought_into_a_half_turn_at_once() {
        use std::f64::consts::PI;
        assert_eq!(normalize_angle(3.0 * PI / 2.0), -PI / 2.0);
        assert_eq!(normalize_angle(-PI), PI);
        for a in [-2.67e16, 1e300, -1e308, 4294967295.0, 1e9 + 0.5] {
            let n = normalize_angle(a);
            assert!(n > -PI && n <= PI, "{a} gave {n}");
        }
        assert!(normalize_angle(f64::INFINITY).is_nan() && normalize_angle(f64::NAN).is_nan());
    }

    #[test]
    fn reported_angles_are_the_documented_degrees() {
        let degrees: Vec<i32> = PROXIMITY_ANGLES_RAD.iter().map(|a| a.to_degrees().round() as i32).collect();
        assert_eq!(degrees, [17, 50, 90, 150, 210, 270, 310, 343]);
    }

    #[test]
    fn angles_come_into_the_half_open_turn() {
        use std::f64::consts::PI;
        assert_eq!(normalize_angle(PI), PI);
        assert_eq!(normalize_angle(-PI), PI);
        assert!((normalize_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
        assert_eq!(normalize_angle(0.25), 0.25);
    }
}

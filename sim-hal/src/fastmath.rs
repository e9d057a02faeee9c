//! The few transcendental functions a step needs, as short polynomials: cheaper than libm, free
//! of calls so that loops over lanes vectorize, and accurate to the precision of their users
//! (f32 sensor readings; f64 motion).

use std::f64::consts::{FRAC_PI_2, PI};

/// atan2(y, x) in (−π, π] to within 1e-9 rad, about three times cheaper than libm's: the
/// octant reduction and a degree-19 odd polynomial fitted to atan on [0, 1].
#[inline]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    const C: [f64; 10] = [
        0.9999999805781068,
        -0.333_331_804_977_192_6,
        0.1999643917726148,
        -0.14247243423602438,
        0.1087810747883565,
        -0.082_140_288_276_803_38,
        0.055_032_491_107_969_58,
        -0.028_495_038_582_540_24,
        0.009_569_592_409_544_105,
        -0.001509802093165446,
    ];
    let (ax, ay) = (x.abs(), y.abs());
    if ax == 0.0 && ay == 0.0 {
        return if x.is_sign_negative() { if y.is_sign_negative() { -PI } else { PI } } else { y };
    }
    let (a, swapped) = if ay > ax { (ax / ay, true) } else { (ay / ax, false) };
    // Estrin's scheme: a shallow dependency chain instead of Horner's nine sequential steps.
    let t = a * a;
    let t2 = t * t;
    let t4 = t2 * t2;
    let t8 = t4 * t4;
    let p01 = C[0] + C[1] * t;
    let p23 = C[2] + C[3] * t;
    let p45 = C[4] + C[5] * t;
    let p67 = C[6] + C[7] * t;
    let p89 = C[8] + C[9] * t;
    let p = (p01 + p23 * t2) + (p45 + p67 * t2) * t4 + p89 * t8;
    let mut r = a * p;
    if swapped {
        r = FRAC_PI_2 - r;
    }
    if x < 0.0 {
        r = PI - r;
    }
    if y < 0.0 { -r } else { r }
}

/// atan2(y, x) in (−π, π] for f32, within 3e-7 rad: [`atan2`]'s polynomial in f32.
#[inline]
pub(crate) fn atan2_f32(y: f32, x: f32) -> f32 {
    use std::f32::consts::{FRAC_PI_2, PI};
    const C: [f32; 10] = [
        0.999_999_98,
        -0.333_331_8,
        0.199_964_4,
        -0.142_472_43,
        0.108_781_07,
        -0.082_140_29,
        0.055_032_49,
        -0.028_495_04,
        0.009_569_592,
        -0.001_509_802,
    ];
    let (ax, ay) = (x.abs(), y.abs());
    if ax == 0.0 && ay == 0.0 {
        return if x.is_sign_negative() { if y.is_sign_negative() { -PI } else { PI } } else { y };
    }
    let swapped = ay > ax;
    let a = if swapped { ax / ay } else { ay / ax };
    let t = a * a;
    let t2 = t * t;
    let t4 = t2 * t2;
    let t8 = t4 * t4;
    let p = (C[0] + C[1] * t + (C[2] + C[3] * t) * t2)
        + (C[4] + C[5] * t + (C[6] + C[7] * t) * t2) * t4
        + (C[8] + C[9] * t) * t8;
    let mut r = a * p;
    if swapped {
        r = FRAC_PI_2 - r;
    }
    if x < 0.0 {
        r = PI - r;
    }
    if y < 0.0 { -r } else { r }
}

/// sin and cos of a small angle (a step turns at most 0.46 rad; beyond 0.5, libm): Taylor series
/// to the 12th order, error below 1e-12, several times cheaper than `sin_cos`.
#[inline]
pub(crate) fn small_sin_cos(x: f64) -> (f64, f64) {
    if x.abs() > 0.5 {
        return x.sin_cos();
    }
    // Products with the reciprocals, not divisions: a chain of divisions costs more than libm.
    let x2 = x * x;
    let sin = x
        * (1.0
            - x2 * (1.0 / 6.0)
                * (1.0
                    - x2 * (1.0 / 20.0)
                        * (1.0 - x2 * (1.0 / 42.0) * (1.0 - x2 * (1.0 / 72.0) * (1.0 - x2 * (1.0 / 110.0))))));
    let cos = 1.0
        - x2 * 0.5
            * (1.0
                - x2 * (1.0 / 12.0)
                    * (1.0
                        - x2 * (1.0 / 30.0)
                            * (1.0 - x2 * (1.0 / 56.0) * (1.0 - x2 * (1.0 / 90.0) * (1.0 - x2 * (1.0 / 132.0))))));
    (sin, cos)
}

/// sin and cos of x in [−π/4, π/4], in f32: Taylor series to x⁹ and x¹⁰ (error below 3e-9,
/// under f32 rounding).
#[inline(always)]
pub(crate) fn sin_cos_quarter(x: f32) -> (f32, f32) {
    let x2 = x * x;
    let sin = x
        * (1.0 - x2 * (1.0 / 6.0) * (1.0 - x2 * (1.0 / 20.0) * (1.0 - x2 * (1.0 / 42.0) * (1.0 - x2 * (1.0 / 72.0)))));
    let cos = 1.0
        - x2 * 0.5
            * (1.0
                - x2 * (1.0 / 12.0)
                    * (1.0 - x2 * (1.0 / 30.0) * (1.0 - x2 * (1.0 / 56.0) * (1.0 - x2 * (1.0 / 90.0)))));
    (sin, cos)
}

/// ln x for a positive, normal f32: x = 2ᵉ·m with m in [√½, √2), then ln m = 2 atanh(s),
/// s = (m − 1)/(m + 1), |s| ≤ 0.172, by its series to s⁹ (error below 2e-9, under f32 rounding).
#[inline(always)]
pub(crate) fn ln_f32(x: f32) -> f32 {
    let bits = x.to_bits();
    let e = ((bits >> 23) & 0xff) as i32 - 127;
    let m = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    // Selects, not branches: loops over lanes vectorize.
    let high = m > std::f32::consts::SQRT_2;
    let m = if high { m * 0.5 } else { m };
    let e = if high { e + 1 } else { e };
    let s = (m - 1.0) / (m + 1.0);
    let s2 = s * s;
    let series = 2.0 * s * (1.0 + s2 * (1.0 / 3.0 + s2 * (1.0 / 5.0 + s2 * (1.0 / 7.0 + s2 * (1.0 / 9.0)))));
    e as f32 * std::f32::consts::LN_2 + series
}

#[cfg(test)]
mod tests {
    use std::f64::consts::TAU;

    use super::*;

    #[test]
    fn fast_atan2_matches_libm() {
        let mut worst: f64 = 0.0;
        for i in 0..2000 {
            let a = i as f64 / 2000.0 * TAU - PI;
            for r in [1e-6, 0.3, 1.0, 250.0] {
                let (y, x) = (r * a.sin(), r * a.cos());
                worst = worst.max((atan2(y, x) - y.atan2(x)).abs());
            }
        }
        assert!(worst < 2e-9, "{worst}");
        assert_eq!(atan2(0.0, 1.0), 0.0);
        assert_eq!(atan2(0.0, -1.0), PI);
        assert!((atan2(1.0, 0.0) - FRAC_PI_2).abs() < 1e-12);
        assert!((atan2(-1.0, -1.0) + 3.0 * PI / 4.0).abs() < 1e-9);
    }

    #[test]
    fn fast_atan2_f32_matches_libm() {
        let mut worst: f32 = 0.0;
        for i in 0..4000 {
            let a = i as f32 / 4000.0 * std::f32::consts::TAU - std::f32::consts::PI;
            for r in [1e-4f32, 0.3, 1.0, 250.0] {
                let (y, x) = (r * a.sin(), r * a.cos());
                worst = worst.max((atan2_f32(y, x) - y.atan2(x)).abs());
            }
        }
        assert!(worst < 5e-7, "{worst}");
    }

    #[test]
    fn small_sin_cos_matches_libm() {
        for i in -100..=100 {
            let x = i as f64 / 50.0;
            let (s, c) = small_sin_cos(x);
            assert!((s - x.sin()).abs() < 1e-10 && (c - x.cos()).abs() < 1e-10, "{x}");
        }
    }

    #[test]
    fn quarter_sin_cos_matches_libm() {
        for i in -1000..=1000 {
            let x = i as f32 / 1000.0 * std::f32::consts::FRAC_PI_4;
            let (s, c) = sin_cos_quarter(x);
            assert!((s - x.sin()).abs() < 2e-7 && (c - x.cos()).abs() < 2e-7, "{x}");
        }
    }

    #[test]
    fn ln_matches_libm() {
        for i in 1..=10_000 {
            let x = i as f32 / 10_000.0;
            assert!((ln_f32(x) - x.ln()).abs() < 4e-7 * x.ln().abs().max(1.0), "{x}: {} vs {}", ln_f32(x), x.ln());
        }
        assert!((ln_f32(1.0 / 16_777_216.0) + 16.635_532).abs() < 1e-4);
        assert_eq!(ln_f32(1.0), 0.0);
    }
}

#[cfg(test)]
mod lane_tests {
    use wide::f32x8;

    #[test]
    fn the_lane_functions_the_sensors_use_match_libm() {
        let mut worst_atan: f32 = 0.0;
        let mut worst_exp: f32 = 0.0;
        for i in 0..20_000 {
            let a = i as f32 / 20_000.0 * std::f32::consts::TAU - std::f32::consts::PI;
            let (y, x) = (a.sin() * 0.7, a.cos() * 0.7);
            let got = f32x8::splat(y).atan2(f32x8::splat(x)).to_array()[0];
            worst_atan = worst_atan.max((got - y.atan2(x)).abs());
            let e = -5.0 * i as f32 / 20_000.0;
            let got = f32x8::splat(e).exp().to_array()[0];
            worst_exp = worst_exp.max((got - e.exp()).abs() / e.exp());
        }
        assert!(worst_atan < 1e-6, "atan2 {worst_atan}");
        assert!(worst_exp < 1e-6, "exp {worst_exp}");
    }
}

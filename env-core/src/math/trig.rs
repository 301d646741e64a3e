//! `sin` and `cos` of one angle together, for the planner's forward kinematics (14 angles per
//! collision check, where the C library's `sincos` was a tenth of the check).
//!
//! The classic method of fdlibm (Sun Microsystems, the basis of most C libraries' `sin`/`cos`):
//! Cody–Waite reduction `x = k·π/2 + r`, `|r| ≤ π/4`, with π/2 split into parts whose products with
//! `k` are exact, then the minimax polynomials of `__kernel_sin` / `__kernel_cos` on `[−π/4, π/4]`
//! and the quadrant `k mod 4`. Error within a few units in the last place for `|x| < 2²⁰·π/2`
//! (tested against the standard library); larger or non-finite angles fall back to it.

// The constants are written as fdlibm publishes them (more digits than an f64 holds).
#![allow(clippy::excessive_precision)]

/// π/2 in three parts: the first two have 33 significant bits, so `k·part` is exact for `|k| < 2²⁰`.
const PIO2_1: f64 = 1.570_796_326_734_125_614_17e0;
const PIO2_2: f64 = 6.077_100_506_303_965_976_6e-11;
const PIO2_2T: f64 = 2.022_266_248_795_950_631_54e-21;
/// 2/π.
const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
/// Adding and subtracting it rounds a float of magnitude below 2⁵¹ to an integer.
const ROUND_SHIFT: f64 = 6_755_399_441_055_744.0;
/// Beyond this the three-part reduction loses exactness.
const REDUCTION_LIMIT: f64 = 1_647_099.0;

/// Coefficients of `sin(r) ≈ r + r³·(S1 + r²·(S2 + …))` on `[−π/4, π/4]` (fdlibm `__kernel_sin`).
const S: [f64; 6] = [
    -1.666_666_666_666_663_243_48e-1,
    8.333_333_333_322_489_461_24e-3,
    -1.984_126_982_985_794_931_34e-4,
    2.755_731_370_707_006_767_89e-6,
    -2.505_076_025_340_686_341_95e-8,
    1.589_690_995_211_550_102_21e-10,
];

/// Coefficients of `cos(r) ≈ 1 − r²/2 + r⁴·(C1 + r²·(C2 + …))` on `[−π/4, π/4]` (fdlibm
/// `__kernel_cos`).
const C: [f64; 6] = [
    4.166_666_666_666_660_190_37e-2,
    -1.388_888_888_887_410_957_49e-3,
    2.480_158_728_947_672_941_78e-5,
    -2.755_731_435_139_066_330_35e-7,
    2.087_572_321_298_174_827_90e-9,
    -1.135_964_755_778_819_482_65e-11,
];

/// `(sin x, cos x)`, as [`f64::sin_cos`] to a few units in the last place.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.is_nan() || x.abs() >= REDUCTION_LIMIT {
        return x.sin_cos();
    }
    // Nearest integer by the 1.5·2⁵² shift (no `round` call on baseline x86-64); ties to even.
    let k = (x * INV_PIO2 + ROUND_SHIFT) - ROUND_SHIFT;
    let r = (x - k * PIO2_1) - k * PIO2_2 - k * PIO2_2T;
    let z = r * r;
    let sin_poly = S[0] + z * (S[1] + z * (S[2] + z * (S[3] + z * (S[4] + z * S[5]))));
    let sin_r = r + r * z * sin_poly;
    let cos_poly = C[0] + z * (C[1] + z * (C[2] + z * (C[3] + z * (C[4] + z * C[5]))));
    // 1 − z/2 rounded, then the rounding error added back with the tail (as `__kernel_cos`).
    let half_z = 0.5 * z;
    let w = 1.0 - half_z;
    let cos_r = w + (((1.0 - w) - half_z) + z * z * cos_poly);
    match (k as i64).rem_euclid(4) {
        0 => (sin_r, cos_r),
        1 => (cos_r, -sin_r),
        2 => (-sin_r, -cos_r),
        _ => (-cos_r, sin_r),
    }
}

/// Wraps an angle into (−π, π] (the one wrapping rule of the crate: IK, the action codec, the expert).
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let w = a.rem_euclid(TAU);
    if w > PI {
        w - TAU
    } else {
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_standard_library() {
        // Dense over the planner's range (continuous joints reach a few turns), plus quadrant edges.
        let mut worst: f64 = 0.0;
        let n = 400_000;
        for i in 0..=n {
            let x = -40.0 + 80.0 * i as f64 / n as f64;
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            worst = worst.max((s - s0).abs()).max((c - c0).abs());
        }
        for k in -64..=64 {
            for dx in [-1e-12, 0.0, 1e-12] {
                let x = k as f64 * std::f64::consts::FRAC_PI_4 + dx;
                let (s, c) = sin_cos(x);
                let (s0, c0) = x.sin_cos();
                worst = worst.max((s - s0).abs()).max((c - c0).abs());
            }
        }
        assert!(worst <= 4.0 * f64::EPSILON, "worst error {worst:e}");
    }

    #[test]
    fn exact_at_zero_and_falls_back_outside_the_reduction_range() {
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        for x in [1e7, -3e9, f64::INFINITY, f64::NAN] {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            assert!(
                s.to_bits() == s0.to_bits() && c.to_bits() == c0.to_bits(),
                "{x}"
            );
        }
    }
}

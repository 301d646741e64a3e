//! Redundancy resolution for the 7-DoF arm: a null-space step that moves the limited joints into a
//! comfortable band without moving the tool (Liégeois 1977, gradient projection).
//!
//! The band keeps each limited joint (J2, J4, J6) away from its limits *and* away from zero: on the
//! Gen3, J2 = 0 lines J1 up with J3, J4 = 0 straightens the elbow and J6 = 0 lines J5 up with J7, the
//! arm's three singular configurations. A plain mid-range objective would pull every limited joint to
//! zero (their ranges are symmetric), straight into those singularities, where following the hand
//! takes J1/J3 (or J5/J7) swinging at their velocity limits (the first tracer did exactly that: 34 mm
//! worst y–z error). The tracer applies the step before each IK solve when
//! `ExpertOptions::null_space_step` > 0; it is off by default, the tracer needing it on none of the
//! measured episodes.

use nalgebra::{SMatrix, SVector};

use crate::dynamics::{forward_kinematics, tool_jacobian, ArmData};
use crate::model::{ArmModel, NQ};

/// Fraction of the half range beyond which the joint-limit term pushes back toward the middle.
pub const LIMIT_BAND: f64 = 0.6;
/// Distance from zero (rad) within which the singularity term pushes a limited joint away from zero.
pub const SINGULAR_BAND: f64 = 0.35;

/// Step per unit of projected gradient (rad per unit), before the `max_step` cap.
pub const NULL_SPACE_GAIN: f64 = 0.05;

/// Joint `k`'s term of the band objective `max(0, |q − mid|/half − LIMIT_BAND)²
/// + max(0, 1 − |q|/SINGULAR_BAND)²` and its derivative (0 and 0 for a continuous joint).
fn band_term(model: &ArmModel, k: usize, q: f64) -> (f64, f64) {
    if !model.is_limited(k) {
        return (0.0, 0.0);
    }
    let mid = 0.5 * (model.lower[k] + model.upper[k]);
    let half = 0.5 * (model.upper[k] - model.lower[k]);
    let d = q - mid;
    let over = (d.abs() / half - LIMIT_BAND).max(0.0);
    let near_zero = (1.0 - q.abs() / SINGULAR_BAND).max(0.0);
    // At exactly zero no side is preferred (signum(0) is taken as 0).
    let sign = if q == 0.0 { 0.0 } else { q.signum() };
    (
        over * over + near_zero * near_zero,
        2.0 * over * d.signum() / half - 2.0 * near_zero * sign / SINGULAR_BAND,
    )
}

/// The band objective, summed over the limited joints (zero inside the comfortable band):
/// `max(0, |q − mid|/half − LIMIT_BAND)² + max(0, 1 − |q|/SINGULAR_BAND)²`.
pub fn band_cost(model: &ArmModel, q: &[f64; NQ]) -> f64 {
    (0..NQ).map(|k| band_term(model, k, q[k]).0).sum()
}

/// Gradient of [`band_cost`].
pub fn band_gradient(model: &ArmModel, q: &[f64; NQ]) -> SVector<f64, NQ> {
    SVector::<f64, NQ>::from_fn(|k, _| band_term(model, k, q[k]).1)
}

/// Moves `q` along the Jacobian's null space down [`band_gradient`], by at most `max_step` rad per
/// joint. Returns the new configuration (`q` itself inside the band).
pub fn null_space_limit_step(
    model: &ArmModel,
    data: &mut ArmData,
    q: &[f64; NQ],
    max_step: f64,
) -> [f64; NQ] {
    let grad = band_gradient(model, q);
    if grad.amax() == 0.0 {
        return *q;
    }
    forward_kinematics(model, data, q);
    tool_jacobian(model, data);
    let j: SMatrix<f64, 6, NQ> = data.jacobian;
    let damping = 1e-4;
    let jjt = j * j.transpose() + SMatrix::<f64, 6, 6>::identity() * damping;
    let Some(chol) = jjt.cholesky() else {
        return *q;
    };
    // Projected gradient: (I − J⁺J) ∇H with J⁺ = Jᵀ (J Jᵀ + λ I)⁻¹.
    let projected = grad - j.transpose() * chol.solve(&(j * grad));
    let largest = projected.amax();
    if largest < 1e-9 {
        return *q;
    }
    // Proportional to the projected gradient (never normalised: near a singularity the projection is
    // small, and blowing it up to a full step would swing the aligned joints), capped at `max_step`.
    let scale = NULL_SPACE_GAIN.min(max_step / largest);
    let mut out = *q;
    for k in 0..NQ {
        out[k] -= scale * projected[k];
        out[k] = out[k].clamp(model.lower[k], model.upper[k]);
    }
    out
}

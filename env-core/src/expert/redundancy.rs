//! Redundancy resolution for the 7-DoF arm: a null-space step that moves the limited joints toward
//! the middle of their range without moving the tool (Liégeois 1977, gradient projection).
//!
//! The tracer applies it after each IK solve, so a long tracing motion does not drift onto a joint
//! limit, where IK would have to jump other joints to follow the hand.

use nalgebra::{SMatrix, SVector};

use crate::dynamics::{forward_kinematics, tool_jacobian, ArmData};
use crate::model::{ArmModel, NQ};

/// Moves `q` along the Jacobian's null space down the gradient of `Σ ((q_j − mid_j) / half_range_j)²`
/// over the limited joints, by at most `max_step` rad per joint. Returns the new configuration.
pub fn null_space_limit_step(
    model: &ArmModel,
    data: &mut ArmData,
    q: &[f64; NQ],
    max_step: f64,
) -> [f64; NQ] {
    forward_kinematics(model, data, q);
    tool_jacobian(model, data);
    let j: SMatrix<f64, 6, NQ> = data.jacobian;
    let damping = 1e-4;
    let jjt = j * j.transpose() + SMatrix::<f64, 6, 6>::identity() * damping;
    let Some(chol) = jjt.cholesky() else {
        return *q;
    };
    let mut grad = SVector::<f64, NQ>::zeros();
    for k in 0..NQ {
        if model.is_limited(k) {
            let mid = 0.5 * (model.lower[k] + model.upper[k]);
            let half = 0.5 * (model.upper[k] - model.lower[k]);
            grad[k] = (q[k] - mid) / (half * half);
        }
    }
    // Projected gradient: (I − J⁺J) ∇H with J⁺ = Jᵀ (J Jᵀ + λ I)⁻¹.
    let projected = grad - j.transpose() * chol.solve(&(j * grad));
    let largest = projected.amax();
    if largest < 1e-9 {
        return *q;
    }
    let scale = max_step / largest;
    let mut out = *q;
    for k in 0..NQ {
        out[k] -= scale * projected[k];
        out[k] = out[k].clamp(model.lower[k], model.upper[k]);
    }
    out
}

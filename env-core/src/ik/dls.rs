//! Damped least-squares IK with adaptive Levenberg–Marquardt damping, joint limits, a null-space
//! limit-avoidance term and random restarts.
//!
//! Sources: damped least squares after Wampler (1986) and Nakamura & Hanafusa (1986); the damping
//! `λ² = λ₀² + E` (E the squared task error) after Sugihara (2011); the gradient projection onto the
//! null space after Liégeois (1977). Full references in the [module docs](super).
//!
//! One step, at configuration q (all vectors in the arm's base frame):
//! 1. task error `e = [p* − p(q); w · log(R* R(q)ᵀ)]`, `log` the rotation vector;
//! 2. `A = J Jᵀ + λ² I` (6 × 6, `J` the tool Jacobian with its angular rows scaled by `w`), factored by
//!    Cholesky;
//! 3. `Δq = Jᵀ A⁻¹ e + (z − Jᵀ A⁻¹ J z)`, `z` the push away from nearby limits of J2/J4/J6, faded
//!    out as `‖e‖` falls;
//! 4. active set: a limited joint that sits on its limit and whose step points out of range is taken out
//!    of the step (its Jacobian column zeroed) and the step re-solved, so the other joints do the work;
//! 5. `Δq` scaled down to at most `max_step` per joint, `q ← clamp(q + Δq)`.

use nalgebra::{Isometry3, Matrix6, SMatrix, SVector, Vector3, Vector6};
use rand::Rng;

use crate::dynamics::{forward_kinematics, tool_jacobian, ArmData};
use crate::math::rotation::rotation_vector;
use crate::math::wrap_angle;
use crate::model::{ArmModel, NQ};

use super::options::{IkOptions, IkResult};

type Jacobian = SMatrix<f64, 6, NQ>;
type JointVector = SVector<f64, NQ>;

/// Buffers of the IK solver, sized once from the model: a solve allocates nothing.
#[derive(Debug, Clone)]
pub struct IkWorkspace {
    /// Kinematics scratch pad (FK and Jacobian of the current iterate).
    data: ArmData,
    /// Current iterate of the attempt in progress.
    q: [f64; NQ],
    /// Best configuration found so far over all attempts.
    best_q: [f64; NQ],
    /// Weighted Jacobian with the columns of blocked joints zeroed, `(6 × NQ)`.
    jacobian: Jacobian,
}

impl IkWorkspace {
    /// Buffers for `model`.
    pub fn new(model: &ArmModel) -> Self {
        Self {
            data: ArmData::new(model),
            q: [0.0; NQ],
            best_q: [0.0; NQ],
            jacobian: Jacobian::zeros(),
        }
    }
}

/// Pose error of the current tool pose against the target.
#[derive(Debug, Clone, Copy)]
struct PoseError {
    /// `p* − p` (m, base frame).
    position: Vector3<f64>,
    /// Rotation vector of `R* Rᵀ` (rad, base frame).
    rotation: Vector3<f64>,
    /// `‖position‖`.
    position_norm: f64,
    /// `‖rotation‖`.
    rotation_norm: f64,
}

fn pose_error(target: &Isometry3<f64>, current: &Isometry3<f64>) -> PoseError {
    let position = target.translation.vector - current.translation.vector;
    let rotation = rotation_vector(&(target.rotation * current.rotation.inverse()));
    PoseError {
        position,
        rotation,
        position_norm: position.norm(),
        rotation_norm: rotation.norm(),
    }
}

/// `q` with its continuous joints wrapped into (−π, π].
fn wrapped(model: &ArmModel, q: &[f64; NQ]) -> [f64; NQ] {
    let mut out = *q;
    for (i, a) in out.iter_mut().enumerate() {
        if !model.is_limited(i) {
            *a = wrap_angle(*a);
        }
    }
    out
}

/// How far outside the success tolerances an error is (≤ 1 means success), used to rank attempts.
fn error_score(e: &PoseError, options: &IkOptions) -> f64 {
    let p = e.position_norm / options.position_tolerance;
    if options.position_only {
        p
    } else {
        p.max(e.rotation_norm / options.orientation_tolerance)
    }
}

fn within_limits(model: &ArmModel, q: &[f64; NQ]) -> bool {
    (0..NQ).all(|i| q[i] >= model.lower[i] && q[i] <= model.upper[i])
}

/// Null-space push `z` away from the limits of the limited joints: zero farther than `limit_margin`
/// from both limits, growing linearly to `null_space_gain` at a limit (gradient descent on a
/// quadratic penalty inside the margin).
fn limit_push(model: &ArmModel, q: &[f64; NQ], options: &IkOptions) -> JointVector {
    let mut z = JointVector::zeros();
    if options.null_space_gain <= 0.0 || options.limit_margin <= 0.0 {
        return z;
    }
    let k = options.null_space_gain / options.limit_margin;
    for i in 0..NQ {
        if !model.is_limited(i) {
            continue;
        }
        let to_lower = q[i] - model.lower[i];
        let to_upper = model.upper[i] - q[i];
        if to_lower < options.limit_margin {
            z[i] += k * (options.limit_margin - to_lower);
        }
        if to_upper < options.limit_margin {
            z[i] -= k * (options.limit_margin - to_upper);
        }
    }
    z
}

/// One damped least-squares step `Δq` at the configuration whose FK and Jacobian are in `ws.data`.
fn dls_step(
    model: &ArmModel,
    ws: &mut IkWorkspace,
    error: &PoseError,
    options: &IkOptions,
) -> JointVector {
    // Task weights: position rows 1, orientation rows w (0 when solving for position only).
    let w = if options.position_only {
        0.0
    } else {
        options.orientation_weight
    };
    let mut e = Vector6::zeros();
    e.fixed_rows_mut::<3>(0).copy_from(&error.position);
    e.fixed_rows_mut::<3>(3).copy_from(&(error.rotation * w));
    // Adaptive LM damping (Sugihara 2011): large far from the target, λ₀² close to it.
    let lambda2 = options.damping * options.damping + 0.5 * e.norm_squared();

    ws.jacobian.copy_from(&ws.data.jacobian);
    ws.jacobian.fixed_rows_mut::<3>(3).scale_mut(w);
    // Null-space push, faded out with the task error (second order in ‖e‖ near the solution).
    let fade = (e.norm() / options.null_space_error_scale).min(1.0);
    let mut z = limit_push(model, &ws.q, options) * fade;
    let mut blocked = [false; NQ];

    let mut dq = JointVector::zeros();
    // At most one re-solve per limited joint; each pass blocks at least one more joint.
    for _ in 0..=NQ {
        let j = &ws.jacobian;
        let a = j * j.transpose() + Matrix6::identity() * lambda2;
        let Some(chol) = a.cholesky() else {
            // Unreachable for λ² > 0 and finite J; a zero step ends the attempt through the stall test.
            return JointVector::zeros();
        };
        dq = j.transpose() * chol.solve(&e);
        dq += z - j.transpose() * chol.solve(&(j * z));

        let mut changed = false;
        for i in 0..NQ {
            if blocked[i] || !model.is_limited(i) {
                continue;
            }
            let on_lower = ws.q[i] <= model.lower[i] && dq[i] < 0.0;
            let on_upper = ws.q[i] >= model.upper[i] && dq[i] > 0.0;
            if on_lower || on_upper {
                blocked[i] = true;
                ws.jacobian.column_mut(i).fill(0.0);
                z[i] = 0.0;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    for i in 0..NQ {
        if blocked[i] {
            dq[i] = 0.0;
        }
    }
    let largest = dq.amax();
    if largest > options.max_step {
        dq *= options.max_step / largest;
    }
    dq
}

/// Outcome of one attempt, from the iterate it ends on (`ws.q`).
struct Attempt {
    error: PoseError,
    iterations: usize,
}

/// Runs damped least squares from `ws.q` until convergence, stall or the iteration budget.
fn attempt(
    model: &ArmModel,
    ws: &mut IkWorkspace,
    target: &Isometry3<f64>,
    options: &IkOptions,
) -> Attempt {
    let mut iterations = 0;
    let mut best = f64::INFINITY;
    let mut since_best = 0;
    loop {
        forward_kinematics(model, &mut ws.data, &ws.q);
        let error = pose_error(target, &ws.data.base_from_tool);
        let converged = error.position_norm <= options.convergence_position_tolerance
            && (options.position_only
                || error.rotation_norm <= options.convergence_orientation_tolerance);
        let score = error_score(&error, options);
        if score < best * 0.99 {
            best = score;
            since_best = 0;
        } else {
            since_best += 1;
        }
        if converged
            || iterations >= options.max_iterations
            || since_best >= options.stall_iterations
            || !score.is_finite()
        {
            return Attempt { error, iterations };
        }
        tool_jacobian(model, &mut ws.data);
        let dq = dls_step(model, ws, &error, options);
        for i in 0..NQ {
            ws.q[i] = (ws.q[i] + dq[i]).clamp(model.lower[i], model.upper[i]);
        }
        iterations += 1;
    }
}

/// Solves the inverse kinematics of the tool centre point.
///
/// # Arguments
/// - `model`: the arm.
/// - `ws`: buffers from [`IkWorkspace::new`]; reused between solves, nothing is allocated.
/// - `target`: wanted pose of the tool centre point in the arm's base frame (`base_from_tool`).
/// - `q_seed`: first guess (warm start), e.g. the previous solution when tracing a path. Limited joints
///   outside their range are clamped into it; non-finite entries are replaced by 0.
/// - `options`: see [`IkOptions`].
/// - `rng`: source of the random restarts, drawn uniformly within the limits (continuous joints in
///   (−π, π]); it is only used when the warm start fails, so a solve is deterministic per RNG state.
///
/// # Returns
/// An [`IkResult`]. `success` iff the position error is at most `position_tolerance`, the orientation
/// error at most `orientation_tolerance` (unless `position_only`) and `q` is within the limits. `q`
/// always lies within the limits, with continuous joints wrapped into (−π, π]; on failure it is the best
/// configuration found. A non-finite target fails at once. Never panics.
///
/// # Example
/// ```
/// use env_core::ik::{solve_ik, IkOptions, IkWorkspace, GEN3_HOME};
/// use env_core::model::ArmModel;
/// use nalgebra::{Isometry3, Vector3};
/// use rand::SeedableRng;
///
/// let model = ArmModel::gen3();
/// let mut ws = IkWorkspace::new(&model);
/// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
/// // 2 m from the base: out of reach (the Gen3 reaches about 1.1 m with this tool).
/// let far = Isometry3::translation(2.0, 0.0, 0.0);
/// let r = solve_ik(&model, &mut ws, &far, &GEN3_HOME, &IkOptions::default(), &mut rng);
/// assert!(!r.success);
/// ```
pub fn solve_ik(
    model: &ArmModel,
    ws: &mut IkWorkspace,
    target: &Isometry3<f64>,
    q_seed: &[f64; NQ],
    options: &IkOptions,
    rng: &mut impl Rng,
) -> IkResult {
    let target_finite = target.translation.vector.iter().all(|x| x.is_finite())
        && target.rotation.coords.iter().all(|x| x.is_finite());
    for (i, &s) in q_seed.iter().enumerate() {
        let s = if s.is_finite() { s } else { 0.0 };
        ws.q[i] = s.clamp(model.lower[i], model.upper[i]);
    }
    if !target_finite {
        return IkResult {
            q: wrapped(model, &ws.q),
            success: false,
            position_error: f64::INFINITY,
            orientation_error: f64::INFINITY,
            iterations: 0,
            restarts: 0,
        };
    }

    let mut best_score = f64::INFINITY;
    let mut best_error = None;
    let mut iterations = 0;
    let mut restarts = 0;
    loop {
        let a = attempt(model, ws, target, options);
        iterations += a.iterations;
        let score = error_score(&a.error, options);
        if score < best_score || best_error.is_none() {
            best_score = score;
            best_error = Some(a.error);
            ws.best_q = ws.q;
        }
        if best_score <= 1.0 || restarts >= options.max_restarts {
            break;
        }
        restarts += 1;
        for i in 0..NQ {
            ws.q[i] = if model.is_limited(i) {
                rng.random_range(model.lower[i]..=model.upper[i])
            } else {
                wrap_angle(rng.random_range(-std::f64::consts::PI..=std::f64::consts::PI))
            };
        }
    }

    let q = wrapped(model, &ws.best_q);
    let error = best_error.expect("at least one attempt ran");
    IkResult {
        q,
        success: best_score <= 1.0 && within_limits(model, &q),
        position_error: error.position_norm,
        orientation_error: error.rotation_norm,
        iterations,
        restarts,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    #[test]
    fn rotation_vector_matches_nalgebra() {
        for (axis, angle) in [
            (Vector3::x_axis(), 0.3),
            (Vector3::y_axis(), 3.0),
            (Vector3::z_axis(), 1e-9),
            (Vector3::x_axis(), -2.0),
        ] {
            let q = UnitQuaternion::from_axis_angle(&axis, angle);
            let r = rotation_vector(&q);
            assert!(
                (r - q.scaled_axis()).norm() < 1e-12,
                "{r} vs {}",
                q.scaled_axis()
            );
            // Same rotation, negated quaternion: same rotation vector.
            let neg = UnitQuaternion::new_unchecked(-q.into_inner());
            assert!((rotation_vector(&neg) - r).norm() < 1e-12);
        }
    }

    #[test]
    fn wrap_angle_range() {
        use std::f64::consts::PI;
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
        assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
        assert!((wrap_angle(-7.0) - (-7.0 + 2.0 * PI)).abs() < 1e-12);
    }
}

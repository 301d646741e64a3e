//! Differential inverse kinematics of the tool centre point (TCP) at physics rate: the `ee_delta`
//! control mode's step from a desired TCP pose to new joint targets
//! (docs/action.md#ee_delta-task-space-control).
//!
//! One step at joint targets `q*` (everything in the arm's base frame):
//! 1. pose error `e = [p_d − p(q*); log(R_d R(q*)ᵀ)]` (`log` the rotation vector);
//! 2. damped least squares `Δq_task = Jᵀ (J Jᵀ + λ² I)⁻¹ e` (Wampler 1986, Nakamura & Hanafusa 1986);
//! 3. null space: the posture term `−k (I − J⁺J) ∇c(q*) dt` (the band objective of
//!    [`band_gradient`]: away from the limits of J2/J4/J6 and from their singular zero angles; zero
//!    inside the band), plus the commanded elbow swivel `ψ̇ dt · n_ψ` ([`swivel_direction`]);
//! 4. the whole step scaled down uniformly until every joint moves at most `velocity_limit · dt`
//!    (direction kept, so the TCP follows its path more slowly rather than off it), then the limited
//!    joints clamped to their ranges. A pose the arm cannot reach (limit, singularity) is approached
//!    as far as these clamps allow: the targets never diverge.
//!
//! Allocation-free: link frames on the stack ([`link_frames_in`]), fixed-size 6 × 7, 6 × 6 and 7 × 7
//! matrices.

use nalgebra::{
    Isometry3, Matrix3, Matrix6, Rotation3, SMatrix, SVector, Translation3, UnitQuaternion,
    Vector3, Vector6,
};

use crate::dynamics::link_frames_in;
use crate::expert::redundancy::band_gradient;
use crate::math::rotation::rotation_vector;
use crate::model::{ArmModel, NQ};

/// Damping λ of the least-squares step (m): bounds the step near singularities, negligible away
/// from them (the Gen3's smallest task-space singular values are ≈ 0.1 in its working poses).
pub const DAMPING: f64 = 0.02;
/// Gain of the null-space posture term (rad/s per unit of the band objective's gradient).
pub const POSTURE_GAIN: f64 = 0.2;
/// Largest joint rate of the posture term (rad/s): it moves the elbow, never jerks it.
pub const POSTURE_MAX_RATE: f64 = 0.2;
/// Smallest distance (m) of the elbow (J4) from the shoulder–wrist line (J2–J6) at which the swivel
/// is defined; closer, the arm is stretched (singular) and the swivel channel does nothing.
pub const MIN_SWIVEL_RADIUS: f64 = 0.02;

type Jacobian = SMatrix<f64, 6, NQ>;
type JointVector = SVector<f64, NQ>;

/// The arm's link frames and TCP pose at one configuration (base frame), with the TCP Jacobian.
#[derive(Debug, Clone)]
pub struct ArmFrames {
    /// Link rotations, 0 the base link, `i + 1` the child of joint `i`.
    pub rotation: [Matrix3<f64>; NQ + 1],
    /// Link origins (m), indexed as `rotation`.
    pub origin: [Vector3<f64>; NQ + 1],
    /// The TCP pose (`base_from_tool`).
    pub tool: Isometry3<f64>,
    /// The TCP's geometric Jacobian, rows `[v; ω]`.
    pub jacobian: Jacobian,
}

impl ArmFrames {
    /// Forward kinematics and TCP Jacobian of `model` at `q`.
    pub fn new(model: &ArmModel, q: &[f64; NQ]) -> Self {
        let mut rotation = [Matrix3::identity(); NQ + 1];
        let mut origin = [Vector3::zeros(); NQ + 1];
        link_frames_in(
            model,
            q,
            &Matrix3::identity(),
            &Vector3::zeros(),
            &mut rotation,
            &mut origin,
        );
        let bracelet = Isometry3::from_parts(
            Translation3::from(origin[NQ]),
            // Exact for a rotation matrix, and far cheaper than the iterative `from_matrix`.
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(rotation[NQ])),
        );
        let tool = bracelet * model.bracelet_from_tool;
        let p = tool.translation.vector;
        let mut jacobian = Jacobian::zeros();
        for i in 0..NQ {
            let axis = rotation[i + 1].column(2).into_owned();
            let lin = axis.cross(&(p - origin[i + 1]));
            for k in 0..3 {
                jacobian[(k, i)] = lin[k];
                jacobian[(k + 3, i)] = axis[k];
            }
        }
        Self {
            rotation,
            origin,
            tool,
            jacobian,
        }
    }
}

/// The pose error `[p_d − p; log(R_d Rᵀ)]` of `current` against `desired`.
pub fn pose_error(desired: &Isometry3<f64>, current: &Isometry3<f64>) -> Vector6<f64> {
    let mut e = Vector6::zeros();
    e.fixed_rows_mut::<3>(0)
        .copy_from(&(desired.translation.vector - current.translation.vector));
    e.fixed_rows_mut::<3>(3).copy_from(&rotation_vector(
        &(desired.rotation * current.rotation.inverse()),
    ));
    e
}

/// `pose` moved by `translation` and turned by the rotation vector `rotation` (both in the pose's
/// own parent frame, the rotation about the TCP): `p + t`, `exp(r) R`.
pub fn displaced(
    pose: &Isometry3<f64>,
    translation: &Vector3<f64>,
    rotation: &Vector3<f64>,
) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(pose.translation.vector + translation),
        UnitQuaternion::from_scaled_axis(*rotation) * pose.rotation,
    )
}

/// The pose a fraction `alpha` ∈ [0, 1] of the way from `from` to `to`: position linearly, rotation
/// along the shortest arc (never undefined, unlike a slerp of antipodal quaternions).
pub fn interpolate(from: &Isometry3<f64>, to: &Isometry3<f64>, alpha: f64) -> Isometry3<f64> {
    let e = pose_error(to, from);
    displaced(
        from,
        &(e.fixed_rows::<3>(0) * alpha),
        &(e.fixed_rows::<3>(3) * alpha),
    )
}

/// `desired` moved toward `measured` until its position is at most `max_distance` (m) and its
/// orientation at most `max_angle` (rad) away (each shortened along its own error; `desired` itself
/// where it is within both): the `ee_delta` goal's anti-windup and its reference pose.
pub fn limit_lead(
    desired: &Isometry3<f64>,
    measured: &Isometry3<f64>,
    max_distance: f64,
    max_angle: f64,
) -> Isometry3<f64> {
    let e = pose_error(desired, measured);
    let (t, r) = (
        e.fixed_rows::<3>(0).into_owned(),
        e.fixed_rows::<3>(3).into_owned(),
    );
    if t.norm() <= max_distance && r.norm() <= max_angle {
        // Within the bounds: `desired` itself, bit for bit (no round-off to accumulate).
        return *desired;
    }
    let shrink = |v: Vector3<f64>, max: f64| {
        let n = v.norm();
        if n > max {
            v * (max / n)
        } else {
            v
        }
    };
    displaced(measured, &shrink(t, max_distance), &shrink(r, max_angle))
}

/// The Jacobian's null-space direction, scaled to unit elbow swivel rate, or `None` where the
/// swivel is undefined (a singular Jacobian, or the elbow within [`MIN_SWIVEL_RADIUS`] of the
/// shoulder–wrist line).
///
/// The swivel angle ψ is the elbow's (J4 origin's) angle about the line from the shoulder (J2
/// origin) to the wrist (J6 origin), and `j_ψ` the row with `ψ̇ = j_ψ q̇`. The returned `n_ψ` solves
/// `[J; j_ψ] n_ψ = [0; 1]` (one 7 × 7 LU): the TCP stands still and the elbow turns at ψ̇ = +1 rad/s,
/// counter-clockwise (right hand) about the shoulder → wrist direction, which fixes its sign and size.
/// It is the null vector of J (the generalised cross product of J's rows, `nᵢ = (−1)ⁱ det J₍₋ᵢ₎`)
/// divided by `j_ψ n`: deterministic, and continuous in the configuration wherever it is defined.
pub fn swivel_direction(frames: &ArmFrames) -> Option<JointVector> {
    let (shoulder, elbow, wrist) = (frames.origin[2], frames.origin[4], frames.origin[6]);
    let axis = (wrist - shoulder).try_normalize(1e-9)?;
    let r = elbow - shoulder;
    let r_perp = r - axis * r.dot(&axis);
    if r_perp.norm() < MIN_SWIVEL_RADIUS {
        return None;
    }
    // ψ̇ = axis · (r⊥ × (v_elbow − v_shoulder)) / |r⊥|², linear in q̇: one row per joint.
    let mut m = SMatrix::<f64, NQ, NQ>::zeros();
    m.fixed_rows_mut::<6>(0).copy_from(&frames.jacobian);
    for i in 0..NQ {
        let joint_axis = frames.rotation[i + 1].column(2).into_owned();
        let moved = |k: usize| {
            if i < k {
                joint_axis.cross(&(frames.origin[k] - frames.origin[i + 1]))
            } else {
                Vector3::zeros()
            }
        };
        m[(6, i)] = axis.dot(&r_perp.cross(&(moved(4) - moved(2)))) / r_perp.norm_squared();
    }
    let mut unit = SVector::<f64, NQ>::zeros();
    unit[6] = 1.0;
    let n = m.lu().solve(&unit)?;
    // Nearly singular: no usable direction (a joint would spin for a small swivel).
    (n.iter().all(|x| x.is_finite()) && n.amax() < 1e6).then_some(n)
}

/// The swivel (rad) that the null-space part of the joint displacement `dq` makes: `dq`'s
/// component along `n_ψ` (least squares), 0 where the swivel is undefined.
pub fn swivel_of(frames: &ArmFrames, dq: &[f64; NQ]) -> f64 {
    match swivel_direction(frames) {
        Some(n) => n.dot(&JointVector::from_column_slice(dq)) / n.norm_squared(),
        None => 0.0,
    }
}

/// One differential-IK step of the joint targets `q` toward the `desired` TCP pose (base frame),
/// with the posture term and the swivel rate `swivel_rate` (rad/s), over time `dt`, each joint moving
/// at most `max_step` (rad). Returns the new targets; see the module docs for the steps.
pub fn differential_ik_step(
    model: &ArmModel,
    q: &[f64; NQ],
    desired: &Isometry3<f64>,
    swivel_rate: f64,
    dt: f64,
    max_step: &[f64; NQ],
) -> [f64; NQ] {
    let frames = ArmFrames::new(model, q);
    let j = &frames.jacobian;
    let e = pose_error(desired, &frames.tool);
    let a = j * j.transpose() + Matrix6::identity() * (DAMPING * DAMPING);
    let Some(chol) = a.cholesky() else {
        // Unreachable for λ > 0 and a finite Jacobian: hold the targets.
        return *q;
    };
    let mut dq = j.transpose() * chol.solve(&e);
    // Posture: down the band objective's gradient, projected onto the null space, rate-capped.
    let grad = band_gradient(model, q);
    if grad.amax() > 0.0 {
        let mut z = -grad * POSTURE_GAIN;
        let largest = z.amax();
        if largest > POSTURE_MAX_RATE {
            z *= POSTURE_MAX_RATE / largest;
        }
        dq += (z - j.transpose() * chol.solve(&(j * z))) * dt;
    }
    if swivel_rate != 0.0 {
        if let Some(n) = swivel_direction(&frames) {
            dq += n * (swivel_rate * dt);
        }
    }
    let mut scale: f64 = 1.0;
    for i in 0..NQ {
        if dq[i].abs() > max_step[i] {
            scale = scale.min(max_step[i] / dq[i].abs());
        }
    }
    if !scale.is_finite() || dq.iter().any(|x| !x.is_finite()) {
        return *q;
    }
    std::array::from_fn(|i| (q[i] + dq[i] * scale).clamp(model.lower[i], model.upper[i]))
}

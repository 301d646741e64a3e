//! The avatar's channel servo: a critically damped second-order tracker with velocity and acceleration limits.
//!
//! The seed drives the avatar with MuJoCo position actuators (kp 2000, kv 400 on the arms; docs/avatar.md)
//! against joint stiffness and damping, i.e. a torque-driven second-order system whose motion depends on
//! link masses. Here the avatar is kinematic (docs/avatar.md): each channel `i` follows its reference
//! `(r, ṙ, r̈)` (`target`, `target_vel`, `target_acc`; the last two are zero for a set-point) as
//!
//! ```text
//! a   = clamp(r̈ + ω²·(r − q) + 2ω·(ṙ − q̇),  ±a_max)   critically damped error: poles at −ω (double)
//! q̇⁺  = clamp(q̇ + a·dt,           ±v_max)
//! q⁺  = q + q̇⁺·dt                                 semi-implicit (symplectic) Euler
//! q̈   = (q̇⁺ − q̇) / dt                             the acceleration actually applied, |q̈| ≤ a_max
//! ```
//!
//! and a position that leaves the channel range is clamped, its velocity zeroed. With the feed-forward terms
//! a feasible smooth reference (within the limits) is tracked without lag; without them a ramp would lag by
//! `2ṙ/ω` (0.14 m for a 3 s minimum-jerk squat). A step set-point is reached
//! without overshoot: while the velocity is saturated the commanded deceleration starts at zero
//! (`ω²e = 2ω·v_max`), and the unsaturated critically damped tail never crosses the target; its peak
//! deceleration is `ω·v_max/e ≈ 0.37·ω·v_max`, which the default `a_max` exceed. The torso acceleration (the
//! arm bases' acceleration, which enters the arms' moving-base dynamics) is therefore bounded by the lift's
//! `a_max` and continuous whenever the target is (the behaviour script feeds minimum-jerk references,
//! [`MinJerk`](crate::scene::motion::MinJerk)); a step target makes it jump by at most `a_max`.

use super::data::AvatarData;
#[cfg(doc)]
use super::kinematics::avatar_kinematics;
use super::kinematics::{avatar_frames, avatar_geom_poses};
use super::model::AvatarModel;
use crate::error::{Error, Result};

/// Advances every channel of `data` by `dt` seconds along its reference `data.target`, `target_vel`,
/// `target_acc` (see the module docs), then
/// recomputes the kinematics ([`avatar_kinematics`]), so poses, hand sites, mounts and the torso's linear
/// velocity/acceleration are those at the end of the step. Allocation-free.
///
/// # Errors
/// [`Error::InvalidOption`] if `dt` is not finite and positive; `data` is unchanged then.
pub fn servo_step(model: &AvatarModel, data: &mut AvatarData, dt: f64) -> Result<()> {
    servo_step_frames(model, data, dt)?;
    avatar_geom_poses(model, data);
    Ok(())
}

/// [`servo_step`] that leaves the geom poses for later ([`avatar_frames`] instead of
/// [`avatar_kinematics`]): the physics step's form; the environment writes the geoms once per
/// environment step, before its collision queries.
///
/// # Errors
/// As [`servo_step`].
pub fn servo_step_frames(model: &AvatarModel, data: &mut AvatarData, dt: f64) -> Result<()> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Error::InvalidOption {
            name: "dt".into(),
            value: dt.to_string(),
            allowed: "finite, > 0".into(),
        });
    }
    for (i, spec) in model.channels.iter().enumerate() {
        let (q, v) = (data.q[i], data.qd[i]);
        let w = spec.omega;
        // Acceleration: critically damped spring towards the target, limited.
        let a = (data.target_acc[i]
            + w * w * (data.target[i] - q)
            + 2.0 * w * (data.target_vel[i] - v))
            .clamp(-spec.max_acceleration, spec.max_acceleration);
        // Velocity, then position (semi-implicit Euler).
        let mut v_new = (v + a * dt).clamp(-spec.max_velocity, spec.max_velocity);
        let mut q_new = q + v_new * dt;
        // Range: hard stop.
        if q_new < spec.lower || q_new > spec.upper {
            q_new = spec.clamp(q_new);
            v_new = 0.0;
        }
        data.q[i] = q_new;
        data.qd[i] = v_new;
        data.qdd[i] = (v_new - v) / dt;
    }
    avatar_frames(model, data);
    Ok(())
}

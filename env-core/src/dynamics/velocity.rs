//! The velocity pass that RNEA and ABA share: link velocities `vᵢ`, velocity-product accelerations
//! `cᵢ = vᵢ ×ₘ S q̇ᵢ` and bias forces `vᵢ ×f Iᵢ vᵢ`, functions of `(q, q̇, base velocity)` alone.
//!
//! A physics step evaluates the gravity feed-forward RNEA and then ABA at the same state: the second
//! reuses the first's pass (the same operations in the same order, so the same bits).

use crate::math::{Force, Motion};
use crate::model::{ArmModel, NQ};

use super::kinematics::joint_transforms;
use super::{ArmData, BaseMotion};

/// Number of `f64`s that identify a state of the pass: the transforms' q, q̇ and the base's twist.
const KEY_LEN: usize = 2 * NQ + 6;

/// The shared pass's results and the state they belong to.
#[derive(Debug, Clone)]
pub(crate) struct VelocityPass {
    /// Bit patterns of the inputs the results were computed from: the configuration of the joint
    /// transforms (`ArmData::transforms_q`), q̇ and the base's twist `(ω, v)`; `None`: none yet.
    /// Bits, not `==`: `-0.0` and `0.0` can give different signs of zero downstream.
    key: Option<[u64; KEY_LEN]>,
    /// Link spatial velocities (link coordinates).
    pub(crate) v: [Motion; NQ],
    /// Velocity-product accelerations `vᵢ ×ₘ (e_z q̇ᵢ)`.
    pub(crate) c: [Motion; NQ],
    /// Bias forces `vᵢ ×f (Iᵢ vᵢ)` (external wrenches not included).
    pub(crate) bias: [Force; NQ],
}

impl Default for VelocityPass {
    fn default() -> Self {
        Self {
            key: None,
            v: [Motion::zero(); NQ],
            c: [Motion::zero(); NQ],
            bias: [Force::zero(); NQ],
        }
    }
}

/// The inputs' key: the bit patterns of the transforms' q, q̇ and the base's twist.
#[inline]
fn key_of(q: &[f64; NQ], qd: &[f64; NQ], base: &BaseMotion) -> [u64; KEY_LEN] {
    let mut key = [0u64; KEY_LEN];
    let twist = base
        .angular_velocity
        .iter()
        .chain(base.linear_velocity.iter());
    for (k, x) in key.iter_mut().zip(q.iter().chain(qd).chain(twist)) {
        *k = x.to_bits();
    }
    key
}

/// Computes `data.x_parent` for `q` and the velocity pass for `(q, q̇, base)`, unless the pass already
/// holds the results of these very inputs (q enters the pass only through the transforms).
#[inline]
pub(crate) fn velocity_pass(
    model: &ArmModel,
    data: &mut ArmData,
    q: &[f64; NQ],
    qd: &[f64; NQ],
    base: &BaseMotion,
) {
    joint_transforms(model, data, q);
    let key = key_of(&data.transforms_q, qd, base);
    if data.velocity.key == Some(key) {
        return;
    }
    let pass = &mut data.velocity;
    let mut v_parent = base.velocity();
    for i in 0..NQ {
        let mut v = data.x_parent[i].apply_motion(&v_parent);
        v.ang.z += qd[i];
        pass.c[i] = v.cross_joint_z(qd[i]);
        pass.bias[i] = v.cross_force(&model.link_inertia[i].mul_motion(&v));
        pass.v[i] = v;
        v_parent = v;
    }
    pass.key = Some(key);
}

#[cfg(test)]
mod tests {
    use nalgebra::Vector3;

    use crate::dynamics::{aba, rnea, ArmData, BaseMotion};
    use crate::model::{ArmModel, NQ};

    /// A shared data reuses the pass only for the very same inputs: changing q̇ alone, the base's twist
    /// alone or q alone gives what fresh data gives, bit for bit.
    #[test]
    fn the_shared_pass_is_reused_only_for_the_same_inputs() {
        let model = ArmModel::gen3();
        let mut shared = ArmData::new(&model);
        let q = [0.3, -0.6, 0.5, 1.1, -0.2, 0.7, 0.1];
        let mut q2 = q;
        q2[1] = 0.4;
        let qd = [0.2, -0.4, 0.1, 0.3, -0.5, 0.6, -0.1];
        let mut qd2 = qd;
        qd2[6] = 0.9;
        let base = BaseMotion::default();
        let mut moving = base;
        moving.linear_velocity = Vector3::new(0.1, 0.0, -0.2);
        let tau = [1.0; NQ];
        let cases = [
            (q, qd, base),
            (q, qd2, base),
            (q, qd2, moving),
            (q2, qd2, moving),
            (q, qd, base),
        ];
        for (k, (q, qd, base)) in cases.into_iter().enumerate() {
            let bias = *rnea(&model, &mut shared, &q, &qd, &[0.0; NQ], &base);
            let qdd = *aba(&model, &mut shared, &q, &qd, &tau, &[0.1; NQ], &base);
            let mut fresh = ArmData::new(&model);
            let bias_fresh = *rnea(&model, &mut fresh, &q, &qd, &[0.0; NQ], &base);
            let qdd_fresh = *aba(
                &model,
                &mut ArmData::new(&model),
                &q,
                &qd,
                &tau,
                &[0.1; NQ],
                &base,
            );
            let bits = |x: &[f64; NQ]| x.map(f64::to_bits);
            assert_eq!(bits(&bias), bits(&bias_fresh), "RNEA, case {k}");
            assert_eq!(bits(&qdd), bits(&qdd_fresh), "ABA, case {k}");
        }
    }
}

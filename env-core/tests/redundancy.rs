//! The tracer's null-space step: it leaves the tool where it is, stays still inside the comfortable
//! band, and moves limited joints out of the singular zero and away from their limits.

use env_core::dynamics::{forward_kinematics, ArmData};
use env_core::expert::redundancy::{
    band_cost, band_gradient, null_space_limit_step, SINGULAR_BAND,
};
use env_core::model::{ArmModel, NQ};

fn tool(model: &ArmModel, data: &mut ArmData, q: &[f64; NQ]) -> nalgebra::Isometry3<f64> {
    forward_kinematics(model, data, q);
    data.base_from_tool
}

/// Applies the step `n` times and returns the end configuration and the largest tool motion in one
/// step (m, rad): the tracer re-solves IK after each step, so what matters is that one step is
/// tool-neutral to first order.
fn walk(model: &ArmModel, q0: [f64; NQ], n: usize) -> ([f64; NQ], f64, f64) {
    let mut data = ArmData::new(model);
    let mut q = q0;
    let (mut dp, mut dr) = (0.0f64, 0.0f64);
    for _ in 0..n {
        let before = tool(model, &mut data, &q);
        let next = null_space_limit_step(model, &mut data, &q, 0.02);
        let after = tool(model, &mut data, &next);
        let moved = (0..NQ).map(|j| (next[j] - q[j]).abs()).fold(0.0, f64::max);
        // Relative to the joint motion of the step (a step of 0.02 rad moves a 1 m arm by 2 cm).
        if moved > 0.0 {
            dp = dp.max((after.translation.vector - before.translation.vector).norm() / moved);
            dr = dr.max(after.rotation.angle_to(&before.rotation) / moved);
        }
        q = next;
    }
    (q, dp, dr)
}

#[test]
fn inside_the_band_nothing_moves() {
    let model = ArmModel::gen3();
    let q = [0.3, 0.8, -0.5, 1.2, 0.4, 0.9, -1.0];
    assert_eq!(band_gradient(&model, &q).amax(), 0.0);
    let (end, _, _) = walk(&model, q, 10);
    assert_eq!(end, q);
}

#[test]
fn a_joint_near_zero_leaves_the_singularity_without_moving_the_tool() {
    let model = ArmModel::gen3();
    // J2 near zero lines J1 up with J3.
    let q0 = [0.2, 0.05, 0.3, 1.2, -0.4, 1.0, 0.5];
    let (q, dp, dr) = walk(&model, q0, 300);
    assert!(q[1] > q0[1] + 0.01, "J2 {} → {}", q0[1], q[1]);
    assert!(band_cost(&model, &q) < 0.9 * band_cost(&model, &q0));
    // Per radian of joint motion the tool moves by the step's second-order error only (a joint
    // step that is not in the null space moves it by up to ~1 m/rad).
    assert!(dp < 0.1 && dr < 0.1, "tool moved {dp} m/rad, {dr} rad/rad");
    // And it pushes the right way: away from zero, keeping the sign.
    let g = band_gradient(&model, &q0);
    assert!(g[1] < 0.0 && q0[1] > 0.0 && q0[1] < SINGULAR_BAND);
}

#[test]
fn a_joint_near_its_limit_is_pulled_back_toward_the_middle() {
    let model = ArmModel::gen3();
    // J2 (the shoulder) near its upper limit; the elbow J4 would not do: it sets the shoulder–wrist
    // distance and is (nearly) fixed along the self-motion.
    let mut q0 = [0.1, 0.9, 0.2, 1.0, 0.3, 1.0, 0.2];
    q0[1] = model.upper[1] - 0.05;
    let g = band_gradient(&model, &q0);
    assert!(g[1] > 0.0, "gradient {g}");
    let (q, dp, _) = walk(&model, q0, 1000);
    assert!(q[1] < q0[1] - 0.02, "J2 {} → {}", q0[1], q[1]);
    assert!(band_cost(&model, &q) < band_cost(&model, &q0));
    assert!(dp < 0.1, "tool moved {dp} m/rad");
}

//! Cross-checks of the rigid-body algorithms against each other and against physics.
#![allow(clippy::needless_range_loop)]

use env_core::dynamics::{
    aba, bias_forces, crba, forward_kinematics, rnea, step_arm, tool_jacobian, ArmData, ArmState,
    BaseMotion, StepParams,
};
use env_core::model::{arm::ArmSpec, ArmModel, NQ};
use nalgebra::{SMatrix, SVector, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_state(rng: &mut ChaCha8Rng, model: &ArmModel) -> ([f64; NQ], [f64; NQ], [f64; NQ]) {
    let mut q = [0.0; NQ];
    let mut qd = [0.0; NQ];
    let mut x = [0.0; NQ];
    for i in 0..NQ {
        q[i] = if model.is_limited(i) {
            rng.random_range(model.lower[i]..model.upper[i])
        } else {
            rng.random_range(-3.2..3.2)
        };
        qd[i] = rng.random_range(-1.5..1.5);
        x[i] = rng.random_range(-5.0..5.0);
    }
    (q, qd, x)
}

fn random_base(rng: &mut ChaCha8Rng) -> BaseMotion {
    let mut v = || {
        Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        )
    };
    BaseMotion {
        gravity: Vector3::new(0.0, 0.0, -9.81),
        angular_velocity: v(),
        linear_velocity: v(),
        angular_acceleration: v(),
        linear_acceleration: v(),
    }
}

#[test]
fn aba_inverts_rnea_through_crba_with_moving_base() {
    let model = ArmModel::gen3();
    let mut data = ArmData::new(&model);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for trial in 0..200 {
        let (q, qd, qdd) = random_state(&mut rng, &model);
        let base = if trial % 2 == 0 {
            BaseMotion::default()
        } else {
            random_base(&mut rng)
        };
        let tau = *rnea(&model, &mut data, &q, &qd, &qdd, &base);
        let bias = *bias_forces(&model, &mut data, &q, &qd, &base);
        crba(&model, &mut data, &q);
        let m = data.mass_matrix;
        let lhs = m * SVector::<f64, NQ>::from(qdd) + SVector::from(bias);
        for i in 0..NQ {
            assert!(
                (lhs[i] - tau[i]).abs() < 1e-10 * (1.0 + tau[i].abs()),
                "M qdd + b != tau at {i}"
            );
        }
        let got = *aba(&model, &mut data, &q, &qd, &tau, &[0.0; NQ], &base);
        for i in 0..NQ {
            assert!(
                (got[i] - qdd[i]).abs() < 1e-9 * (1.0 + qdd[i].abs()),
                "aba(rnea(qdd)) != qdd at {i}"
            );
        }
    }
}

#[test]
fn aba_with_armature_matches_augmented_mass_matrix() {
    let model = ArmModel::gen3();
    let mut data = ArmData::new(&model);
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let armature = [0.3, 0.25, 0.2, 0.15, 0.1, 0.05, 0.02];
    for _ in 0..50 {
        let (q, qd, tau) = random_state(&mut rng, &model);
        let base = BaseMotion::default();
        let bias = *bias_forces(&model, &mut data, &q, &qd, &base);
        crba(&model, &mut data, &q);
        let mut m = data.mass_matrix;
        for i in 0..NQ {
            m[(i, i)] += armature[i];
        }
        let rhs = SVector::<f64, NQ>::from(tau) - SVector::from(bias);
        let expected = m.cholesky().unwrap().solve(&rhs);
        let got = *aba(&model, &mut data, &q, &qd, &tau, &armature, &base);
        for i in 0..NQ {
            assert!((got[i] - expected[i]).abs() < 1e-9 * (1.0 + expected[i].abs()));
        }
    }
}

#[test]
fn mass_matrix_symmetric_positive_definite() {
    let model = ArmModel::gen3();
    let mut data = ArmData::new(&model);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..200 {
        let (q, _, _) = random_state(&mut rng, &model);
        crba(&model, &mut data, &q);
        let m = data.mass_matrix;
        assert!((m - m.transpose()).abs().max() < 1e-14);
        let eig = m.symmetric_eigenvalues();
        assert!(eig.min() > 1e-6, "M not positive definite: {eig}");
    }
}

/// Small-angle rotation vector of `r` from its skew-symmetric part (exact to O(θ³), no acos).
fn rotation_log(r: &nalgebra::Matrix3<f64>) -> Vector3<f64> {
    0.5 * Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    )
}

#[test]
fn jacobian_matches_finite_differences() {
    let model = ArmModel::gen3();
    let mut data = ArmData::new(&model);
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let h = 1e-6;
    for _ in 0..100 {
        let (q, _, _) = random_state(&mut rng, &model);
        forward_kinematics(&model, &mut data, &q);
        tool_jacobian(&model, &mut data);
        let j = data.jacobian;
        let pose0 = data.base_from_tool;
        for i in 0..NQ {
            let mut qp = q;
            qp[i] += h;
            forward_kinematics(&model, &mut data, &qp);
            let pose1 = data.base_from_tool;
            let dp = (pose1.translation.vector - pose0.translation.vector) / h;
            let dr = rotation_log(
                &(pose1.rotation.to_rotation_matrix()
                    * pose0.rotation.to_rotation_matrix().inverse())
                .into_inner(),
            ) / h;
            for k in 0..3 {
                assert!((dp[k] - j[(k, i)]).abs() < 1e-5, "linear J[{k},{i}]");
                assert!(
                    (dr[k] - j[(k + 3, i)]).abs() < 1e-5,
                    "angular J[{k},{i}] fd {dr} j {}",
                    j.column(i)
                );
            }
        }
    }
}

#[test]
fn forward_kinematics_matches_urdf_reference_points() {
    // The tip 0.22 m along the bracelet's −z, in base_link, computed from Kinova's URDF (docs/gen3.md).
    let model = ArmModel::gen3();
    let mut data = ArmData::new(&model);
    let cases = [
        ([0.0; NQ], [0.0, -0.024861, 1.345860]),
        (
            [
                2.803520, -1.243732, 1.028118, 1.446298, 2.773771, -1.364394, -2.735774,
            ],
            [-0.041397, 0.318743, 0.626324],
        ),
        (
            [
                2.845693, 0.028396, -2.211673, 0.115323, 0.872040, -0.176550, 1.506800,
            ],
            [0.015355, 0.005866, 1.341734],
        ),
        (
            [
                -2.452571, 1.550404, -2.491903, 0.780100, 1.538720, -0.261802, 0.000339,
            ],
            [-0.790983, 0.395431, 0.696411],
        ),
    ];
    for (q, expected) in cases {
        forward_kinematics(&model, &mut data, &q);
        let tip = data.base_p_link[NQ] + data.base_r_link[NQ] * Vector3::new(0.0, 0.0, -0.22);
        for k in 0..3 {
            assert!(
                (tip[k] - expected[k]).abs() < 2e-5,
                "tip {tip:?} vs {expected:?}"
            );
        }
    }
    // Tool centre point at q = 0: 0.21525 m beyond the bracelet, z axis pointing away from the wrist.
    forward_kinematics(&model, &mut data, &[0.0; NQ]);
    let t = data.base_from_tool;
    assert!((t.translation.z - (1.187385 - 0.061525 + 0.21525)).abs() < 1e-5);
    assert!((t.rotation * Vector3::z() - Vector3::z()).norm() < 1e-4);
}

#[test]
fn bracelet_merged_with_gripper_base_as_the_seed() {
    // The seed's merged bracelet inertial (docs/gen3.md#bracelet--gen3-lite-gripper-base).
    let model = ArmModel::gen3();
    let b = &model.link_inertia[NQ - 1];
    assert!((b.mass - 0.6401).abs() < 1e-12);
    let com = [-0.000218882, -0.00891946, -0.0457344];
    for k in 0..3 {
        assert!((b.com[k] - com[k]).abs() < 5e-7, "merged com {:?}", b.com);
    }
    let eig = b.inertia_com.symmetric_eigenvalues();
    let mut e: Vec<f64> = eig.iter().copied().collect();
    e.sort_by(|a, b| b.partial_cmp(a).unwrap());
    for (got, want) in e.iter().zip([0.00130083, 0.00115566, 0.000620052]) {
        assert!((got - want).abs() < 2e-8, "principal moments {e:?}");
    }
}

fn energy(model: &ArmModel, data: &mut ArmData, s: &ArmState) -> f64 {
    crba(model, data, &s.q);
    forward_kinematics(model, data, &s.q);
    let qd = SVector::<f64, NQ>::from(s.qd);
    let kinetic = 0.5 * (qd.transpose() * data.mass_matrix * qd)[0];
    let mut potential = 0.0;
    for i in 0..NQ {
        let inertia = &model.link_inertia[i];
        let com = data.base_p_link[i + 1] + data.base_r_link[i + 1] * inertia.com;
        potential += inertia.mass * 9.81 * com.z;
    }
    kinetic + potential
}

fn unlimited_model() -> ArmModel {
    let mut spec: ArmSpec = serde_json::from_str(env_core::model::arm::GEN3_JSON).unwrap();
    for j in &mut spec.joints {
        j.lower = None;
        j.upper = None;
    }
    ArmModel::from_spec(&spec).unwrap()
}

#[test]
fn passive_undamped_swing_conserves_energy() {
    let model = unlimited_model();
    let mut data = ArmData::new(&model);
    // Rotor armature makes the wrist physical (without it its tiny inertia spins up to > 100 rad/s).
    let armature = [0.05; NQ];
    let params = StepParams {
        armature,
        damping: [0.0; NQ],
        torque_limit: model.torque_limit,
    };
    let mut state = ArmState {
        q: [0.3, 1.2, -0.4, 1.0, 0.5, -0.8, 0.2],
        qd: [0.0; NQ],
    };
    let energy = |data: &mut ArmData, s: &ArmState| {
        let rotor: f64 = (0..NQ).map(|i| 0.5 * armature[i] * s.qd[i] * s.qd[i]).sum();
        energy(&model, data, s) + rotor
    };
    let e0 = energy(&mut data, &state);
    let base = BaseMotion::default();
    let dt: f64 = std::env::var("DT")
        .map(|v| v.parse().unwrap())
        .unwrap_or(1e-4);
    let mut max_dev: f64 = 0.0;
    let mut max_speed: f64 = 0.0;
    for k in 0..((2.0 / dt) as usize) {
        step_arm(
            &model, &mut data, &mut state, &[0.0; NQ], &base, &params, dt,
        );
        max_speed = max_speed.max(state.qd.iter().fold(0.0, |m: f64, v| m.max(v.abs())));
        if k % 100 == 0 {
            max_dev = max_dev.max((energy(&mut data, &state) - e0).abs());
        }
    }
    // The arm really swings (speed ≫ 0) and the symplectic integrator keeps the energy within a small band.
    assert!(max_speed > 1.0, "arm did not swing: {max_speed}");
    let scale = 6.5 * 9.81 * 1.0;
    eprintln!("dt {dt} max_dev {max_dev} max_speed {max_speed}");
    assert!(max_dev / scale < 2e-3, "energy drift {max_dev} J");
}

#[test]
fn uniform_base_acceleration_equals_changed_gravity() {
    let model = ArmModel::gen3();
    let mut data = ArmData::new(&model);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..50 {
        let (q, qd, tau) = random_state(&mut rng, &model);
        let acc = Vector3::new(
            rng.random_range(-3.0..3.0),
            rng.random_range(-3.0..3.0),
            rng.random_range(-3.0..3.0),
        );
        let g = Vector3::new(0.0, 0.0, -9.81);
        let moving = BaseMotion {
            linear_acceleration: acc,
            ..BaseMotion::fixed(g)
        };
        let a1 = *aba(&model, &mut data, &q, &qd, &tau, &[0.0; NQ], &moving);
        let a2 = *aba(
            &model,
            &mut data,
            &q,
            &qd,
            &tau,
            &[0.0; NQ],
            &BaseMotion::fixed(g - acc),
        );
        for i in 0..NQ {
            assert!((a1[i] - a2[i]).abs() < 1e-10);
        }
        // And an accelerating base really loads the arm: the torques differ from the static ones.
        let t1 = *rnea(&model, &mut data, &q, &qd, &[0.0; NQ], &moving);
        let t0 = *rnea(
            &model,
            &mut data,
            &q,
            &qd,
            &[0.0; NQ],
            &BaseMotion::fixed(g),
        );
        assert!((0..NQ).any(|i| (t1[i] - t0[i]).abs() > 1e-3));
    }
}

#[test]
fn external_wrench_enters_through_the_jacobian_transpose() {
    let model = ArmModel::gen3();
    let mut data = ArmData::new(&model);
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    for _ in 0..50 {
        let (q, qd, qdd) = random_state(&mut rng, &model);
        let base = BaseMotion::default();
        data.clear_external();
        let t0 = *rnea(&model, &mut data, &q, &qd, &qdd, &base);
        let force = Vector3::new(
            rng.random_range(-20.0..20.0),
            rng.random_range(-20.0..20.0),
            rng.random_range(-20.0..20.0),
        );
        let moment = Vector3::new(
            rng.random_range(-2.0..2.0),
            rng.random_range(-2.0..2.0),
            rng.random_range(-2.0..2.0),
        );
        forward_kinematics(&model, &mut data, &q);
        tool_jacobian(&model, &mut data);
        let tcp = data.base_from_tool.translation.vector;
        data.set_bracelet_wrench(&force, &tcp, &moment);
        let t1 = *rnea(&model, &mut data, &q, &qd, &qdd, &base);
        let w = SVector::<f64, 6>::from([force.x, force.y, force.z, moment.x, moment.y, moment.z]);
        let jt_w: SVector<f64, NQ> = data.jacobian.transpose() * w;
        for i in 0..NQ {
            assert!(
                (t0[i] - t1[i] - jt_w[i]).abs() < 1e-9,
                "tau change != J^T w"
            );
        }
        data.clear_external();
    }
    let _ = SMatrix::<f64, 1, 1>::zeros();
}

#[test]
fn torque_saturation_and_hard_joint_limits() {
    let model = ArmModel::gen3();
    let mut data = ArmData::new(&model);
    let params = StepParams::from_model(&model);
    let mut state = ArmState {
        q: [0.0, 2.0, 0.0, 2.3, 0.0, 1.9, 0.0],
        qd: [0.0; NQ],
    };
    let cmd = [0.0, 1e3, 0.0, 1e3, 0.0, 1e3, 0.0];
    // Zero gravity: the saturated torques alone must drive the limited joints onto their stops.
    let base = BaseMotion::fixed(Vector3::zeros());
    let mut reached = [false; NQ];
    for _ in 0..2000 {
        step_arm(&model, &mut data, &mut state, &cmd, &base, &params, 0.002);
        for i in 0..NQ {
            assert!(
                data.tau[i].abs() <= model.torque_limit[i] + 1e-12,
                "torque not saturated"
            );
            assert!(
                state.q[i] >= model.lower[i] && state.q[i] <= model.upper[i],
                "joint {i} left its limits {:?}",
                state
            );
            if state.q[i] == model.upper[i] {
                reached[i] = true;
                assert!(state.qd[i] <= 0.0, "outward velocity kept at the stop");
            }
        }
    }
    // Driven against the stops, the limited joints land exactly on them (and never pass).
    assert!(
        reached[1] && reached[3] && reached[5],
        "stops not reached: {reached:?}"
    );
}

#[test]
fn invalid_model_files_name_the_field() {
    let good: serde_json::Value = serde_json::from_str(env_core::model::arm::GEN3_JSON).unwrap();
    type Edit = Box<dyn Fn(&mut serde_json::Value)>;
    let cases: Vec<(Edit, &str)> = vec![
        (
            Box::new(|v| v["joints"][2]["inertial"]["mass"] = (-1.0).into()),
            "joints[2].inertial.mass",
        ),
        (
            Box::new(|v| v["joints"][1]["lower"] = 3.0.into()),
            "joints[1].lower/upper",
        ),
        (
            Box::new(|v| v["joints"][4]["torque_limit"] = 0.0.into()),
            "joints[4].torque_limit",
        ),
        (
            Box::new(|v| {
                v["joints"][0]["inertial"]["inertia"] =
                    serde_json::json!([1.0, 0.001, 0.001, 0.0, 0.0, 0.0])
            }),
            "joints[0].inertial.inertia",
        ),
        (
            Box::new(|v| {
                v["joints"].as_array_mut().unwrap().pop();
            }),
            "joints",
        ),
        (
            Box::new(|v| v["attachments"][0]["parent"] = "nope".into()),
            "attachments[0].parent",
        ),
        (
            Box::new(|v| v["joint_damping"][3] = (-0.1).into()),
            "joint_damping[3]",
        ),
    ];
    for (edit, field) in cases {
        let mut v = good.clone();
        edit(&mut v);
        let err = ArmModel::from_json(&v.to_string()).unwrap_err().to_string();
        assert!(err.contains(field), "error `{err}` does not name `{field}`");
    }
    assert!(ArmModel::from_json("{")
        .unwrap_err()
        .to_string()
        .contains("invalid model file"));
}

/// FK, RNEA, ABA and CRBA share the joint transforms of one configuration: interleaving them over
/// different configurations on one data must give exactly what fresh data gives.
#[test]
fn shared_joint_transforms_never_go_stale() {
    let model = ArmModel::gen3();
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let mut shared = ArmData::new(&model);
    let armature = [0.0; NQ];
    for k in 0..200 {
        let (q, qd, tau) = random_state(&mut rng, &model);
        let base = random_base(&mut rng);
        let mut fresh = ArmData::new(&model);
        // A varying order: sometimes FK first (the physics step's order), sometimes ABA first.
        if k % 2 == 0 {
            forward_kinematics(&model, &mut shared, &q);
        }
        let qdd = *aba(&model, &mut shared, &q, &qd, &tau, &armature, &base);
        let qdd_fresh = *aba(&model, &mut fresh, &q, &qd, &tau, &armature, &base);
        assert_eq!(qdd, qdd_fresh, "ABA at sample {k}");
        let bias = *rnea(&model, &mut shared, &q, &qd, &[0.0; NQ], &base);
        let bias_fresh = *rnea(
            &model,
            &mut ArmData::new(&model),
            &q,
            &qd,
            &[0.0; NQ],
            &base,
        );
        assert_eq!(bias, bias_fresh, "RNEA at sample {k}");
        forward_kinematics(&model, &mut shared, &q);
        forward_kinematics(&model, &mut fresh, &q);
        assert_eq!(
            shared.base_from_tool, fresh.base_from_tool,
            "FK at sample {k}"
        );
    }
}

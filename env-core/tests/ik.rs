//! IK round trips and properties: FK(IK(x)) = x on random and near-limit poses, warm-start
//! continuity, limits, unreachable targets, determinism.

use env_core::dynamics::{forward_kinematics, ArmData};
use env_core::ik::{solve_ik, IkOptions, IkResult, IkWorkspace, GEN3_HOME};
use env_core::model::{ArmModel, NQ};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::f64::consts::PI;

/// Counts the allocations of the current thread (for the no-allocation test).
struct CountingAllocator;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

const LIMITED: [usize; 3] = [1, 3, 5];

fn fk(model: &ArmModel, data: &mut ArmData, q: &[f64; NQ]) -> Isometry3<f64> {
    forward_kinematics(model, data, q);
    data.base_from_tool
}

/// Uniform within the limits (continuous joints in [−π, π)).
fn random_q(rng: &mut ChaCha8Rng, model: &ArmModel) -> [f64; NQ] {
    let mut q = [0.0; NQ];
    for (i, qi) in q.iter_mut().enumerate() {
        *qi = if model.is_limited(i) {
            rng.random_range(model.lower[i]..model.upper[i])
        } else {
            rng.random_range(-PI..PI)
        };
    }
    q
}

/// Random q with at least one of J2/J4/J6 within 0.05 rad of one of its limits (each independently
/// with probability 1/2).
fn near_limit_q(rng: &mut ChaCha8Rng, model: &ArmModel) -> [f64; NQ] {
    let mut q = random_q(rng, model);
    let forced = LIMITED[rng.random_range(0..3)];
    for &i in &LIMITED {
        if i == forced || rng.random_bool(0.5) {
            let d = rng.random_range(0.0..0.05);
            q[i] = if rng.random_bool(0.5) {
                model.lower[i] + d
            } else {
                model.upper[i] - d
            };
        }
    }
    q
}

fn within_limits(model: &ArmModel, q: &[f64; NQ]) -> bool {
    (0..NQ).all(|i| {
        q[i] >= model.lower[i]
            && q[i] <= model.upper[i]
            && (model.is_limited(i) || (q[i] > -PI && q[i] <= PI))
    })
}

/// Independent check of a result: FK at `r.q` against the target.
fn check_pose(model: &ArmModel, data: &mut ArmData, r: &IkResult, target: &Isometry3<f64>) -> bool {
    let pose = fk(model, data, &r.q);
    let dp = (pose.translation.vector - target.translation.vector).norm();
    let dr = pose.rotation.angle_to(&target.rotation);
    dp <= 1e-3 && dr <= 0.01
}

fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(2.0 * PI);
    if d > PI {
        d - 2.0 * PI
    } else {
        d
    }
}

fn median(v: &mut [usize]) -> usize {
    v.sort_unstable();
    v[v.len() / 2]
}

#[test]
fn round_trip_random_and_near_limit_poses() {
    let model = ArmModel::gen3();
    let mut data = ArmData::new(&model);
    let mut ws = IkWorkspace::new(&model);
    let options = IkOptions::default();
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let mut solver_rng = ChaCha8Rng::seed_from_u64(99);
    for (label, n, near) in [("uniform", 1500, false), ("near-limit", 1500, true)] {
        let mut ok = 0;
        let mut iterations = Vec::with_capacity(n);
        let mut restarts = 0;
        for _ in 0..n {
            let q_true = if near {
                near_limit_q(&mut rng, &model)
            } else {
                random_q(&mut rng, &model)
            };
            let target = fk(&model, &mut data, &q_true);
            let r = solve_ik(
                &model,
                &mut ws,
                &target,
                &GEN3_HOME,
                &options,
                &mut solver_rng,
            );
            assert!(
                within_limits(&model, &r.q),
                "{label}: q out of limits {:?}",
                r.q
            );
            assert!(r.position_error.is_finite() && r.orientation_error.is_finite());
            if r.success {
                assert!(check_pose(&model, &mut data, &r, &target), "{label}: {r:?}");
                ok += 1;
            }
            iterations.push(r.iterations);
            restarts += r.restarts;
        }
        let rate = ok as f64 / n as f64;
        eprintln!(
            "{label}: success {ok}/{n} = {:.2} %, median iterations {}, max {}, restarts {restarts}",
            100.0 * rate,
            median(&mut iterations),
            iterations.last().unwrap(),
        );
        assert!(rate >= 0.995, "{label}: success rate {rate}");
    }
}

#[test]
fn warm_start_converges_fast_and_stays_near_the_seed() {
    let model = ArmModel::gen3();
    let mut data = ArmData::new(&model);
    let mut ws = IkWorkspace::new(&model);
    let options = IkOptions::default();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut iterations = Vec::new();
    for k in 0..500 {
        let seed = if k % 2 == 0 {
            random_q(&mut rng, &model)
        } else {
            near_limit_q(&mut rng, &model)
        };
        let mut q_next = seed;
        for (i, qi) in q_next.iter_mut().enumerate() {
            *qi = (*qi + rng.random_range(-0.02..0.02)).clamp(model.lower[i], model.upper[i]);
        }
        let target = fk(&model, &mut data, &q_next);
        let r = solve_ik(&model, &mut ws, &target, &seed, &options, &mut rng);
        assert!(r.success && r.restarts == 0, "warm start failed: {r:?}");
        let jump = (0..NQ)
            .map(|i| angle_diff(r.q[i], seed[i]).abs())
            .fold(0.0, f64::max);
        assert!(jump < 0.2, "solution left the seed by {jump} rad: {r:?}");
        iterations.push(r.iterations);
    }
    let med = median(&mut iterations);
    let max = *iterations.last().unwrap();
    eprintln!("warm start: median iterations {med}, max {max}");
    assert!(med <= 4 && max <= 20, "median {med}, max {max}");
}

#[test]
fn traces_a_smooth_path_continuously() {
    // A 0.4 m straight line with a turning orientation, 200 waypoints, each solved from the last.
    let model = ArmModel::gen3();
    let mut ws = IkWorkspace::new(&model);
    let options = IkOptions::default();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut data = ArmData::new(&model);
    let start = fk(&model, &mut data, &GEN3_HOME);
    let mut q = GEN3_HOME;
    for k in 0..=200 {
        let s = k as f64 / 200.0;
        let target = Isometry3::from_parts(
            Translation3::from(start.translation.vector + Vector3::new(0.1, 0.3, -0.2) * s),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.8 * s) * start.rotation,
        );
        let r = solve_ik(&model, &mut ws, &target, &q, &options, &mut rng);
        assert!(r.success && r.restarts == 0, "waypoint {k}: {r:?}");
        let jump = (0..NQ)
            .map(|i| angle_diff(r.q[i], q[i]).abs())
            .fold(0.0, f64::max);
        assert!(jump < 0.05, "waypoint {k}: joint jump {jump} rad");
        q = r.q;
    }
}

#[test]
fn unreachable_target_fails_cleanly() {
    let model = ArmModel::gen3();
    let mut ws = IkWorkspace::new(&model);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let options = IkOptions::default();
    for target in [
        Isometry3::translation(2.0, 0.0, 0.0),
        Isometry3::translation(0.0, -1.2, 1.6),
        Isometry3::translation(0.0, 0.0, 2.0),
    ] {
        let r = solve_ik(&model, &mut ws, &target, &GEN3_HOME, &options, &mut rng);
        assert!(!r.success);
        assert!(r.position_error > 0.5, "{r:?}");
        assert!(within_limits(&model, &r.q));
        assert_eq!(r.restarts, options.max_restarts);
    }
    // Non-finite targets and seeds neither panic nor succeed.
    let nan = Isometry3::translation(f64::NAN, 0.0, 0.0);
    let r = solve_ik(&model, &mut ws, &nan, &[f64::NAN; NQ], &options, &mut rng);
    assert!(!r.success && within_limits(&model, &r.q));
}

#[test]
fn seed_outside_limits_is_projected() {
    let model = ArmModel::gen3();
    let mut ws = IkWorkspace::new(&model);
    let mut data = ArmData::new(&model);
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let target = fk(&model, &mut data, &[0.2, 1.0, 0.1, 1.5, -0.3, 1.2, 0.0]);
    let seed = [7.0, 3.0, -9.0, -3.0, 0.0, 2.5, 4.0];
    let r = solve_ik(
        &model,
        &mut ws,
        &target,
        &seed,
        &IkOptions::default(),
        &mut rng,
    );
    assert!(r.success && within_limits(&model, &r.q), "{r:?}");
}

#[test]
fn position_only_ignores_orientation() {
    let model = ArmModel::gen3();
    let mut ws = IkWorkspace::new(&model);
    let mut data = ArmData::new(&model);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let options = IkOptions {
        position_only: true,
        ..IkOptions::default()
    };
    for _ in 0..200 {
        let q = random_q(&mut rng, &model);
        let p = fk(&model, &mut data, &q).translation;
        // An orientation that generally cannot be reached at that position.
        let target = Isometry3::from_parts(p, UnitQuaternion::identity());
        let r = solve_ik(&model, &mut ws, &target, &GEN3_HOME, &options, &mut rng);
        assert!(r.success && r.position_error <= 1e-3, "{r:?}");
    }
}

#[test]
fn deterministic_per_seed() {
    let model = ArmModel::gen3();
    let mut data = ArmData::new(&model);
    let mut targets_rng = ChaCha8Rng::seed_from_u64(77);
    let targets: Vec<_> = (0..100)
        .map(|_| {
            let q = near_limit_q(&mut targets_rng, &model);
            fk(&model, &mut data, &q)
        })
        .chain(std::iter::once(Isometry3::translation(2.0, 0.0, 0.0)))
        .collect();
    let run = |reuse: bool| {
        let mut ws = IkWorkspace::new(&model);
        let mut rng = ChaCha8Rng::seed_from_u64(123);
        targets
            .iter()
            .map(|t| {
                if !reuse {
                    ws = IkWorkspace::new(&model);
                }
                solve_ik(
                    &model,
                    &mut ws,
                    t,
                    &GEN3_HOME,
                    &IkOptions::default(),
                    &mut rng,
                )
            })
            .collect::<Vec<_>>()
    };
    let a = run(true);
    let b = run(false);
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.q.map(f64::to_bits), y.q.map(f64::to_bits));
        assert_eq!(
            (x.success, x.iterations, x.restarts),
            (y.success, y.iterations, y.restarts)
        );
    }
}

#[test]
fn solve_allocates_nothing() {
    let model = ArmModel::gen3();
    let mut data = ArmData::new(&model);
    let mut ws = IkWorkspace::new(&model);
    let options = IkOptions::default();
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let targets: Vec<_> = (0..50)
        .map(|_| {
            let q = near_limit_q(&mut rng, &model);
            fk(&model, &mut data, &q)
        })
        .chain(std::iter::once(Isometry3::translation(2.0, 0.0, 0.0)))
        .collect();
    let before = ALLOCATIONS.with(Cell::get);
    let mut restarts = 0;
    for t in &targets {
        restarts += solve_ik(&model, &mut ws, t, &GEN3_HOME, &options, &mut rng).restarts;
    }
    assert_eq!(ALLOCATIONS.with(Cell::get), before, "solve_ik allocated");
    assert!(restarts > 0, "the fixture should exercise restarts");
    // The counter itself works.
    drop(std::hint::black_box(Vec::<u8>::with_capacity(8)));
    assert!(ALLOCATIONS.with(Cell::get) > before);
}

//! IK of one Gen3 on a seeded fixture of reachable targets (FK of random in-limit configurations,
//! half of them with J2/J4/J6 within 0.05 rad of a limit).
//!
//! Prints a table of per-solve times (median, p90, max), success and iterations for a cold start (from
//! `GEN3_HOME`) and a warm start (from the true configuration perturbed by ±0.05 rad per joint), then
//! runs the criterion benchmarks `gen3/ik_cold` and `gen3/ik_warm`.
//! Goal (docs/expert.md#targets): ≥ 99.5 % success, median ≤ 50 µs (IKPY here: 6–10 ms).

use criterion::{BatchSize, Criterion};
use env_core::dynamics::{forward_kinematics, ArmData};
use env_core::ik::{solve_ik, IkOptions, IkWorkspace, GEN3_HOME};
use env_core::model::{ArmModel, NQ};
use nalgebra::Isometry3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;
use std::hint::black_box;
use std::time::Instant;

const TARGETS: usize = 2000;

/// `(target, warm seed)` pairs.
fn fixture(model: &ArmModel) -> Vec<(Isometry3<f64>, [f64; NQ])> {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let mut data = ArmData::new(model);
    (0..TARGETS)
        .map(|k| {
            let mut q = [0.0; NQ];
            for (i, qi) in q.iter_mut().enumerate() {
                *qi = if model.is_limited(i) {
                    rng.random_range(model.lower[i]..model.upper[i])
                } else {
                    rng.random_range(-PI..PI)
                };
            }
            if k % 2 == 1 {
                let i = [1, 3, 5][rng.random_range(0..3)];
                let d = rng.random_range(0.0..0.05);
                q[i] = if rng.random_bool(0.5) {
                    model.lower[i] + d
                } else {
                    model.upper[i] - d
                };
            }
            forward_kinematics(model, &mut data, &q);
            let mut seed = q;
            for (i, s) in seed.iter_mut().enumerate() {
                *s = (*s + rng.random_range(-0.05..0.05)).clamp(model.lower[i], model.upper[i]);
            }
            (data.base_from_tool, seed)
        })
        .collect()
}

fn table(model: &ArmModel, targets: &[(Isometry3<f64>, [f64; NQ])]) {
    let options = IkOptions::default();
    let mut ws = IkWorkspace::new(model);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    println!(
        "IK, {} reachable targets (half near a limit)",
        targets.len()
    );
    println!(
        "{:<6} {:>9} {:>11} {:>11} {:>11} {:>10} {:>10}",
        "start", "success", "median µs", "p90 µs", "max µs", "med iters", "restarts"
    );
    for warm in [false, true] {
        let mut times = Vec::with_capacity(targets.len());
        let mut iters = Vec::with_capacity(targets.len());
        let (mut ok, mut restarts) = (0, 0);
        for (target, seed) in targets {
            let seed = if warm { seed } else { &GEN3_HOME };
            let t0 = Instant::now();
            let r = solve_ik(model, &mut ws, target, seed, &options, &mut rng);
            times.push(t0.elapsed().as_secs_f64() * 1e6);
            ok += r.success as usize;
            restarts += r.restarts;
            iters.push(r.iterations);
        }
        times.sort_by(f64::total_cmp);
        iters.sort_unstable();
        let n = times.len();
        println!(
            "{:<6} {:>8.2}% {:>11.2} {:>11.2} {:>11.1} {:>10} {:>10}",
            if warm { "warm" } else { "cold" },
            100.0 * ok as f64 / n as f64,
            times[n / 2],
            times[n * 9 / 10],
            times[n - 1],
            iters[n / 2],
            restarts
        );
    }
}

fn bench(c: &mut Criterion, model: &ArmModel, targets: &[(Isometry3<f64>, [f64; NQ])]) {
    let options = IkOptions::default();
    let mut ws = IkWorkspace::new(model);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut k = 0usize;
    let mut next = || {
        k = (k + 1) % targets.len();
        targets[k]
    };
    c.bench_function("gen3/ik_cold", |b| {
        b.iter_batched(
            &mut next,
            |(t, _)| {
                solve_ik(
                    model,
                    &mut ws,
                    black_box(&t),
                    &GEN3_HOME,
                    &options,
                    &mut rng,
                )
            },
            BatchSize::SmallInput,
        )
    });
    c.bench_function("gen3/ik_warm", |b| {
        b.iter_batched(
            &mut next,
            |(t, s)| solve_ik(model, &mut ws, black_box(&t), &s, &options, &mut rng),
            BatchSize::SmallInput,
        )
    });
}

fn main() {
    let model = ArmModel::gen3();
    let targets = fixture(&model);
    table(&model, &targets);
    let mut c = Criterion::default().configure_from_args();
    bench(&mut c, &model, &targets);
    c.final_summary();
}

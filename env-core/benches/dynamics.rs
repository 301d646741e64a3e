//! Rigid-body algorithms of one Gen3 on a seeded fixture of 64 random states.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use env_core::dynamics::{aba, crba, forward_kinematics, rnea, tool_jacobian, ArmData, BaseMotion};
use env_core::model::{ArmModel, NQ};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

fn fixture() -> Vec<([f64; NQ], [f64; NQ], [f64; NQ])> {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    (0..64)
        .map(|_| {
            let mut s = ([0.0; NQ], [0.0; NQ], [0.0; NQ]);
            for i in 0..NQ {
                s.0[i] = rng.random_range(-2.0..2.0);
                s.1[i] = rng.random_range(-1.0..1.0);
                s.2[i] = rng.random_range(-5.0..5.0);
            }
            s
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let model = ArmModel::gen3();
    let mut data = ArmData::new(&model);
    let states = fixture();
    let base = BaseMotion::default();
    let mut k = 0usize;
    let mut next = || {
        k = (k + 1) % states.len();
        states[k]
    };
    c.bench_function("gen3/forward_kinematics", |b| {
        b.iter_batched(
            &mut next,
            |(q, _, _)| forward_kinematics(&model, &mut data, black_box(&q)),
            BatchSize::SmallInput,
        )
    });
    c.bench_function("gen3/fk+jacobian", |b| {
        b.iter_batched(
            &mut next,
            |(q, _, _)| {
                forward_kinematics(&model, &mut data, black_box(&q));
                tool_jacobian(&model, &mut data);
            },
            BatchSize::SmallInput,
        )
    });
    c.bench_function("gen3/rnea", |b| {
        b.iter_batched(
            &mut next,
            |(q, v, a)| *rnea(&model, &mut data, black_box(&q), &v, &a, &base),
            BatchSize::SmallInput,
        )
    });
    c.bench_function("gen3/crba", |b| {
        b.iter_batched(
            &mut next,
            |(q, _, _)| crba(&model, &mut data, black_box(&q)),
            BatchSize::SmallInput,
        )
    });
    c.bench_function("gen3/aba", |b| {
        b.iter_batched(
            &mut next,
            |(q, v, t)| *aba(&model, &mut data, black_box(&q), &v, &t, &[0.0; NQ], &base),
            BatchSize::SmallInput,
        )
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);

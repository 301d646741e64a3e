//! Stepping costs: one physics step of the full scene, `Env::step` (joint_delta, frame_skip 10) and the
//! batch env for N = 8, 64 on 1 and 2 threads (throughput in env steps per second).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use env_core::env::batch::BatchEnv;
use env_core::env::{stages, world, ControlMode, Env, EnvConfig, ResetOptions, ACTION_SIZE};
use env_core::task::TaskVariant;
use std::hint::black_box;

/// A small constant action: joints creep, grippers closed (held tubes stay held).
fn small_action() -> [f32; ACTION_SIZE] {
    let mut a = [0.01f32; ACTION_SIZE];
    a[7] = 1.0;
    a[15] = 1.0;
    a
}

fn config() -> EnvConfig {
    let mut c = EnvConfig::for_task(TaskVariant::Assembly);
    c.control_mode = ControlMode::JointDelta;
    c.frame_skip = 10;
    c
}

fn physics(c: &mut Criterion) {
    // Stage 5 (exchange): both hands move, the tube is lifted and held by the hand and the main gripper.
    let mut env = Env::new(config()).unwrap();
    env.reset(0, ResetOptions { stage: Some(5) }).unwrap();
    let cfg = env.config().clone();
    let (w0, s0) = (env.world().clone(), env.state().unwrap().clone());
    let (mut w, mut s) = (w0.clone(), s0.clone());
    let mut n = 0;
    c.bench_function("scene/physics_step+drive_worker", |b| {
        b.iter(|| {
            // Restart from the snapshot every 2 simulated seconds so the scene stays in stage 5.
            n += 1;
            if n % 1000 == 0 {
                w.clone_from(&w0);
                s.clone_from(&s0);
            }
            black_box(stages::drive_worker(&w, &mut s, &cfg));
            world::physics_step(&mut w, &mut s, &cfg);
        })
    });
}

fn env_step(c: &mut Criterion) {
    // Restarts copy a reset env (the reset's IK is not what is measured).
    let mut env0 = Env::new(config()).unwrap();
    env0.reset(0, ResetOptions { stage: Some(3) }).unwrap();
    let mut env = env0.clone();
    let action = small_action();
    let mut group = c.benchmark_group("env");
    group.throughput(Throughput::Elements(1));
    group.bench_function("step/joint_delta/frame_skip10", |b| {
        b.iter(|| {
            let r = env.step(black_box(&action)).unwrap();
            if r.terminated || r.truncated || env.state().unwrap().steps >= 150 {
                env.clone_from(&env0);
            }
            black_box(r.reward)
        })
    });
    group.finish();
}

fn batch_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("batch");
    for n in [8usize, 64] {
        for threads in [1usize, 2] {
            let mut batch = BatchEnv::new(config(), n, threads).unwrap();
            let opts = ResetOptions { stage: Some(3) };
            batch.reset_all_with(0, opts).unwrap();
            let actions: Vec<f32> = (0..n).flat_map(|_| small_action()).collect();
            let mut obs = vec![0.0f32; n * batch.obs_size()];
            let (mut rew, mut te, mut tr) = (vec![0.0; n], vec![false; n], vec![false; n]);
            let env0 = batch.env(0).clone();
            group.throughput(Throughput::Elements(n as u64));
            group.bench_function(format!("step/n{n}/threads{threads}"), |b| {
                b.iter(|| {
                    batch
                        .step(black_box(&actions), &mut obs, &mut rew, &mut te, &mut tr)
                        .unwrap();
                    for i in 0..n {
                        if te[i] || tr[i] || batch.env(i).state().unwrap().steps >= 150 {
                            batch.env_mut(i).unwrap().clone_from(&env0);
                        }
                    }
                })
            });
        }
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3)).warm_up_time(std::time::Duration::from_secs(1));
    targets = physics, env_step, batch_step
}
criterion_main!(benches);

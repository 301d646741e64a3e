//! Measurements behind the `ee_delta` defaults (docs/action.md#ee_delta-task-space-control), run
//! by hand:
//! `cargo test --release -p srl-env-core --test ee_delta_measure -- --ignored --nocapture`.
//! They print, not assert: the asserting tests are in `tests/ee_delta.rs`.

use env_core::control::differential_ik::{pose_error, swivel_of, ArmFrames};
use env_core::env::{ControlMode, Env, EnvConfig, ResetOptions, ACTION_SIZE};
use env_core::expert::{Expert, ExpertOptions};
use env_core::model::NQ;
use env_core::task::TaskVariant;

#[path = "support/expert_episode.rs"]
mod expert_episode;
use expert_episode::expert_episode;

const TASKS: [TaskVariant; 4] = [
    TaskVariant::Reach,
    TaskVariant::Trace,
    TaskVariant::Secure,
    TaskVariant::Assembly,
];

fn percentiles(mut v: Vec<f64>) -> String {
    v.sort_by(|a, b| a.total_cmp(b));
    let at = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
    format!(
        "p50 {:.4} p90 {:.4} p99 {:.4} p99.9 {:.4} max {:.4}",
        at(0.5),
        at(0.9),
        at(0.99),
        at(0.999),
        at(1.0)
    )
}

/// Per env step, the change of the TCP pose of the joint targets (the quantity `ee_delta` commands)
/// while the expert acts in `joint_delta`: largest translation / rotation component (world axes) and
/// the swivel, over every step with motion on either arm.
#[test]
#[ignore = "measurement, run by hand"]
fn expert_tcp_steps_in_joint_delta() {
    let (mut t, mut r, mut s) = (vec![], vec![], vec![]);
    for task in TASKS {
        let config = EnvConfig::for_task(task);
        let mut env = Env::new(config.clone()).unwrap();
        let model = env.world().model.arm.clone();
        for seed in 10_000..10_005 {
            let mut expert = Expert::new(&config, ExpertOptions::default()).unwrap();
            env.reset(seed, ResetOptions::default()).unwrap();
            let mut action = [0.0f32; ACTION_SIZE];
            loop {
                let before = env.state().unwrap().joint_target;
                expert.act(env.observation(), &mut action);
                let r_step = env.step(&action).unwrap();
                let st = env.state().unwrap();
                for (a, before) in before.iter().enumerate() {
                    let f0 = ArmFrames::new(&model, before);
                    let f1 = ArmFrames::new(&model, &st.joint_target[a]);
                    let e = pose_error(&f1.tool, &f0.tool);
                    if e.amax() < 1e-9 {
                        continue;
                    }
                    let wb = env.world().data.world_from_base[a].rotation;
                    t.push((wb * e.fixed_rows::<3>(0)).amax());
                    r.push((wb * e.fixed_rows::<3>(3)).amax());
                    let dq: [f64; NQ] = std::array::from_fn(|j| st.joint_target[a][j] - before[j]);
                    s.push(swivel_of(&f0, &dq).abs());
                }
                if r_step.terminated || r_step.truncated {
                    break;
                }
            }
        }
    }
    println!("moving arm-steps: {}", t.len());
    println!("translation (m, largest component): {}", percentiles(t));
    println!("rotation (rad, largest component): {}", percentiles(r));
    println!("swivel (rad): {}", percentiles(s));
}

/// The expert's success and worst y–z tracing error in `ee_delta` on every id.
#[test]
#[ignore = "measurement, run by hand"]
fn expert_success_in_ee_delta() {
    for task in TASKS {
        let mut config = EnvConfig::for_task(task);
        config.control_mode = ControlMode::EeDelta;
        let mut env = Env::new(config.clone()).unwrap();
        let seeds = if task == TaskVariant::Assembly { 5 } else { 10 };
        let mut ok = 0;
        let mut worst: f64 = 0.0;
        for seed in 10_000..10_000 + seeds {
            let mut expert = Expert::new(&config, ExpertOptions::default()).unwrap();
            expert_episode(&mut env, &mut expert, seed, |_, _, _| {});
            let st = env.state().unwrap();
            ok += usize::from(st.status.success);
            worst = worst.max(st.metrics.max_tracking_error_yz);
            println!(
                "{task:?} seed {seed}: success {} failure {:?} max yz {:.4}",
                st.status.success, st.status.failure, st.metrics.max_tracking_error_yz
            );
        }
        println!("{task:?}: {ok}/{seeds} worst yz {:.4} m", worst);
    }
}

/// Step time of `ee_delta` against `joint_delta` (Reach, small random actions, swivel in use),
/// alternating the modes three times; prints the fastest of each.
#[test]
#[ignore = "measurement, run by hand"]
fn step_time_against_joint_delta() {
    use rand::{Rng, SeedableRng};
    let mut best = [f64::INFINITY; 2];
    for _ in 0..3 {
        for (k, mode) in [ControlMode::JointDelta, ControlMode::EeDelta]
            .into_iter()
            .enumerate()
        {
            let mut config = EnvConfig::for_task(TaskVariant::Reach);
            config.control_mode = mode;
            config.terminate_on_contact = false;
            let mut env = Env::new(config).unwrap();
            env.reset(0, ResetOptions::default()).unwrap();
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
            let start = std::time::Instant::now();
            for step in 0..3000u64 {
                let a: [f32; ACTION_SIZE] = std::array::from_fn(|_| rng.random_range(-0.3..0.3));
                let r = env.step(&a).unwrap();
                if r.terminated || r.truncated {
                    env.reset(step, ResetOptions::default()).unwrap();
                }
            }
            best[k] = best[k].min(start.elapsed().as_secs_f64() / 3000.0);
        }
    }
    println!(
        "per step: joint_delta {:.0} us, ee_delta {:.0} us",
        best[0] * 1e6,
        best[1] * 1e6
    );
}

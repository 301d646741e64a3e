//! The expert under perturbations, measured by hand (docs/perturbations.md):
//! `SRL_TASK=trace SRL_SEED=20000 SRL_EPISODES=100 SRL_PERTURBATION=mild cargo test --release -p
//! srl-env-core --test perturbation_measure -- --ignored --nocapture`. `SRL_PERTURBATION` is a preset
//! name or a JSON object of fields (over `"none"`, or over `"preset"`); `SRL_EXPERT_OFF` a comma list of
//! the expert's estimation options to switch off (`filter_mocap`, `compensate_latency`). It prints,
//! not asserts.

use env_core::env::{Env, EnvConfig};
use env_core::expert::{Expert, ExpertOptions};
use env_core::task::TaskVariant;

#[path = "support/expert_episode.rs"]
mod expert_episode;
use expert_episode::expert_episode;

fn var(name: &str, default: &str) -> String {
    std::env::var(name).unwrap_or_else(|_| default.to_string())
}

#[test]
#[ignore = "measurement, run by hand"]
fn expert_under_perturbation() {
    let task = match var("SRL_TASK", "trace").as_str() {
        "reach" => TaskVariant::Reach,
        "secure" => TaskVariant::Secure,
        "assembly" => TaskVariant::Assembly,
        _ => TaskVariant::Trace,
    };
    let first: u64 = var("SRL_SEED", "20000").parse().unwrap();
    let episodes: u64 = var("SRL_EPISODES", "100").parse().unwrap();
    let perturbation = var("SRL_PERTURBATION", "mild");
    let value = if perturbation.starts_with('{') {
        perturbation.clone()
    } else {
        format!("{perturbation:?}")
    };
    let config =
        EnvConfig::from_overrides(task, &format!("{{\"perturbation\": {value}}}")).unwrap();
    let off = var("SRL_EXPERT_OFF", "");
    let mut options = ExpertOptions::default();
    for name in off.split(',').filter(|s| !s.is_empty()) {
        match name {
            "filter_mocap" => options.filter_mocap = false,
            "compensate_latency" => options.compensate_latency = false,
            other => panic!("unknown expert option {other}"),
        }
    }
    let mut env = Env::new(config.clone()).unwrap();
    let mut expert = Expert::new(&config, options).unwrap();
    let (mut ok, mut errors) = (0, vec![]);
    for seed in first..first + episodes {
        expert_episode(&mut env, &mut expert, seed, |_, _, _| {});
        let st = env.state().unwrap();
        ok += usize::from(st.status.success);
        let e = st.metrics.max_tracking_error_yz;
        if !st.status.success || e > 0.015 {
            println!(
                "seed {seed}: success {} failure {:?} max yz {:.1} mm",
                st.status.success,
                st.status.failure,
                1000.0 * e
            );
        }
        if e.is_finite() {
            errors.push(e);
        }
    }
    errors.sort_by(|a, b| a.total_cmp(b));
    let median = errors.get(errors.len() / 2).copied().unwrap_or(f64::NAN);
    let worst = errors.last().copied().unwrap_or(f64::NAN);
    println!(
        "{task:?} {perturbation} off=[{off}]: {ok}/{episodes} worst {:.1} mm median {:.1} mm",
        1000.0 * worst,
        1000.0 * median
    );
}

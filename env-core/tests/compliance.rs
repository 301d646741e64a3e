//! The `compliance` option (docs/compliance.md): off by default (no state, the goldens pin the
//! behaviour), the admittance offset follows the tube's pushes and stays bounded, the state round-trips
//! through `get_state`/`set_state`, bad values are rejected by name, and episodes are deterministic.

use env_core::env::{Compliance, Env, EnvConfig, ResetOptions, ACTION_SIZE};
use env_core::error::Error;
use env_core::expert::{Expert, ExpertOptions};
use env_core::task::TaskVariant;
use nalgebra::Vector3;

#[path = "support/expert_episode.rs"]
mod expert_episode;
use expert_episode::expert_episode;

fn env(overrides: &str) -> Env {
    Env::new(EnvConfig::from_overrides(TaskVariant::Trace, overrides).unwrap()).unwrap()
}

/// Strong, frequent tube pushes (harsh force, long pulses), with admittance on.
const PUSHED: &str = r#"{"compliance": "admittance", "perturbation": {"tube_impulse_rate": 3.0,
    "tube_impulse_force": 40.0, "tube_impulse_duration": 0.3}}"#;

/// The study's expert for `env`.
fn expert_of(env: &Env) -> Expert {
    Expert::new(env.config(), ExpertOptions::default()).unwrap()
}

fn main_offset(env: &Env) -> Vector3<f64> {
    Vector3::from(env.state().unwrap().compliance.unwrap().arms[0].offset)
}

#[test]
fn off_by_default_with_no_state() {
    let mut e = env("{}");
    assert_eq!(e.config().compliance, Compliance::NONE);
    e.reset(1, ResetOptions::default()).unwrap();
    assert!(e.state().unwrap().compliance.is_none());
    assert!(!e.get_state().unwrap().contains("compliance"));
    // "none" spelled out is the default, field for field.
    assert_eq!(env(r#"{"compliance": "none"}"#).config(), e.config());
}

#[test]
fn the_offset_yields_to_pushes_and_stays_bounded() {
    let mut e = env(PUSHED);
    let max = e.config().compliance.max_offset;
    let (mut along, mut against, mut largest) = (0, 0, 0.0f64);
    for seed in 0..3 {
        let mut expert = expert_of(&e);
        expert_episode(&mut e, &mut expert, seed, |env, _, _| {
            let state = env.state().unwrap();
            let x = main_offset(env);
            largest = largest.max(x.norm());
            assert!(x.norm() <= max + 1e-12, "offset {x:?} beyond {max}");
            // Late in a push the offset has had time to follow it.
            let push = state.perturbation.as_ref().and_then(|p| p.tube_push);
            if let Some(p) = push.filter(|p| p.remaining < 0.15) {
                if x.norm() > 1e-3
                    && state
                        .grasps
                        .holds(env_core::scene::grasp::Holder::MainGripper)
                {
                    if x.dot(&Vector3::from(p.force)) > 0.0 {
                        along += 1;
                    } else {
                        against += 1;
                    }
                }
            }
        });
    }
    assert!(largest > 1e-3, "the gripper never yielded ({largest} m)");
    assert!(
        along > 3 * against,
        "offset along the push {along}×, against {against}×"
    );
}

#[test]
fn without_load_changes_the_offset_is_zero() {
    // Reset at rest: the tube's weight share is the static bias, so nothing moves yet.
    let mut e = env(r#"{"compliance": "admittance"}"#);
    e.reset(4, ResetOptions::default()).unwrap();
    assert_eq!(main_offset(&e), Vector3::zeros());
    let mut hold = [0.0f32; ACTION_SIZE];
    hold[7] = 1.0;
    e.step(&hold).unwrap();
    assert!(main_offset(&e).norm() < 5e-3, "{:?}", main_offset(&e));
}

#[test]
fn the_state_round_trips_and_episodes_are_deterministic() {
    let mut a = env(PUSHED);
    let mut expert = expert_of(&a);
    a.reset(2, ResetOptions::default()).unwrap();
    let mut action = [0.0f32; ACTION_SIZE];
    for _ in 0..60 {
        expert.act(a.observation(), &mut action);
        a.step(&action).unwrap();
    }
    assert!(main_offset(&a).norm() > 0.0);
    let json = a.get_state().unwrap();
    let mut b = env(PUSHED);
    b.reset(9, ResetOptions::default()).unwrap();
    b.set_state(&json).unwrap();
    assert_eq!(b.get_state().unwrap(), json);
    for _ in 0..40 {
        let ra = a.step(&action).unwrap();
        let rb = b.step(&action).unwrap();
        assert_eq!(ra, rb);
    }
    assert_eq!(a.state(), b.state());
    // The same seed twice gives the same episode.
    let (mut c, mut d) = (env(PUSHED), env(PUSHED));
    let (mut rc, mut rd) = (Vec::new(), Vec::new());
    let mut expert = expert_of(&c);
    expert_episode(&mut c, &mut expert, 5, |_, _, r| rc.push(r.clone()));
    let mut expert = expert_of(&d);
    expert_episode(&mut d, &mut expert, 5, |_, _, r| rd.push(r.clone()));
    assert_eq!(rc, rd);
}

#[test]
fn a_state_of_another_compliance_is_rejected_and_changes_nothing() {
    let mut with = env(r#"{"compliance": "admittance"}"#);
    with.reset(1, ResetOptions::default()).unwrap();
    let mut without = env("{}");
    without.reset(1, ResetOptions::default()).unwrap();
    let before = without.get_state().unwrap();
    let err = without.set_state(&with.get_state().unwrap()).unwrap_err();
    assert!(err.to_string().contains("compliance"), "{err}");
    assert_eq!(without.get_state().unwrap(), before);
    assert!(with.set_state(&before).is_err());
}

fn rejected(overrides: &str) -> (String, String) {
    match EnvConfig::from_overrides(TaskVariant::Trace, overrides) {
        Err(Error::InvalidOption { name, allowed, .. }) => (name, allowed),
        other => panic!("{overrides}: expected InvalidOption, got {other:?}"),
    }
}

#[test]
fn bad_values_are_named_with_their_range() {
    for (json, field, range) in [
        (r#"{"compliance": "soft"}"#, "compliance", "\"admittance\""),
        (r#"{"compliance": 3}"#, "compliance", "preset name"),
        (
            r#"{"compliance": {"preset": 1}}"#,
            "compliance.preset",
            "\"none\"",
        ),
        (
            r#"{"compliance": {"mass": 1}}"#,
            "compliance.mass",
            "virtual_mass",
        ),
        (
            r#"{"compliance": {"virtual_mass": 0}}"#,
            "compliance.virtual_mass",
            "(0, 100] kg",
        ),
        (
            r#"{"compliance": {"damping": -1}}"#,
            "compliance.damping",
            "[0, 10000]",
        ),
        (
            r#"{"compliance": {"stiffness": 0}}"#,
            "compliance.stiffness",
            "(0, 100000]",
        ),
        (
            r#"{"compliance": {"max_offset": 0.5}}"#,
            "compliance.max_offset",
            "(0, 0.1] m",
        ),
        (
            r#"{"compliance": {"dead_band": "x"}}"#,
            "compliance.dead_band",
            "a number",
        ),
        (
            r#"{"compliance": {"arms": "left"}}"#,
            "compliance.arms",
            "\"both\"",
        ),
        (
            r#"{"compliance": {"stages": [2, 5]}}"#,
            "compliance.stages",
            "3 <= first",
        ),
        (
            r#"{"compliance": {"stages": [5, 4]}}"#,
            "compliance.stages",
            "first <= last",
        ),
        (
            r#"{"compliance": {"enabled": 1}}"#,
            "compliance.enabled",
            "true or false",
        ),
    ] {
        let (name, allowed) = rejected(json);
        assert_eq!(name, field, "{json}");
        assert!(allowed.contains(range), "{json}: allowed {allowed:?}");
    }
}

#[test]
fn presets_and_fields_combine() {
    let c = env(r#"{"compliance": {"stiffness": 250.0, "arms": "both"}}"#)
        .config()
        .compliance;
    assert!(c.enabled && c.stiffness == 250.0);
    assert_eq!(c.virtual_mass, Compliance::ADMITTANCE.virtual_mass);
    let off = env(r#"{"compliance": {"preset": "none", "stiffness": 250.0}}"#)
        .config()
        .compliance;
    assert!(!off.enabled);
    assert_eq!(
        env(r#"{"compliance": "admittance"}"#).config().compliance,
        Compliance::ADMITTANCE
    );
}

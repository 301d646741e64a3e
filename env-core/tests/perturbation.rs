//! Perturbations (docs/perturbations.md): each changes what it says and nothing else, presets are
//! deterministic per seed, bad values are refused, the default is the unperturbed episode, and a
//! restored perturbed episode continues identically.

use env_core::env::{Env, EnvConfig, Perturbation, ResetOptions, SimState, ACTION_SIZE};
use env_core::expert::{Expert, ExpertOptions};
use env_core::task::TaskVariant;
use env_core::Error;

const ZERO: [f32; ACTION_SIZE] = [0.0; ACTION_SIZE];

fn env_with(task: TaskVariant, perturbation: &str) -> Env {
    let json = format!("{{\"perturbation\": {perturbation}}}");
    Env::new(EnvConfig::from_overrides(task, &json).unwrap()).unwrap()
}

fn trace(perturbation: &str) -> Env {
    env_with(TaskVariant::Trace, perturbation)
}

fn state(env: &Env) -> SimState {
    env.state().unwrap().clone()
}

/// The true physical state: everything but the perturbations' own state.
fn physical(env: &Env) -> SimState {
    SimState {
        perturbation: None,
        ..state(env)
    }
}

/// Indices where two observations differ.
fn differing(a: &[f32], b: &[f32]) -> Vec<usize> {
    (0..a.len())
        .filter(|&i| a[i].to_bits() != b[i].to_bits())
        .collect()
}

/// The observation indices of the named fields.
fn indices(env: &Env, names: &[&str]) -> Vec<usize> {
    let mut out = Vec::new();
    for name in names {
        let f = env.layout().field(name).unwrap();
        out.extend(f.start..f.start + f.len);
    }
    out
}

/// Steps the expert on `env` for `n` steps (or to the end); returns the observations.
fn run_expert(env: &mut Env, n: usize) -> Vec<Vec<f32>> {
    let mut expert = Expert::new(env.config(), ExpertOptions::default()).unwrap();
    let mut action = ZERO;
    let mut out = Vec::new();
    for _ in 0..n {
        expert.act(env.observation(), &mut action);
        let r = env.step(&action).unwrap();
        out.push(env.observation().to_vec());
        if r.terminated || r.truncated {
            break;
        }
    }
    out
}

#[test]
fn the_default_is_none_and_adds_nothing_to_the_state() {
    let config = EnvConfig::for_task(TaskVariant::Trace);
    assert_eq!(config.perturbation, Perturbation::NONE);
    assert!(!Perturbation::NONE.is_active());
    let mut env = Env::new(config).unwrap();
    env.reset(3, ResetOptions::default()).unwrap();
    assert!(state(&env).perturbation.is_none());
    assert!(!env.get_state().unwrap().contains("perturbation"));
    // "none" spelled out is the default.
    let mut named = trace("\"none\"");
    named.reset(3, ResetOptions::default()).unwrap();
    assert_eq!(named.config(), env.config());
}

#[test]
fn presets_are_deterministic_per_seed() {
    for preset in ["\"mild\"", "\"harsh\""] {
        let (mut a, mut b) = (trace(preset), trace(preset));
        a.reset(11, ResetOptions::default()).unwrap();
        b.reset(11, ResetOptions::default()).unwrap();
        assert_eq!(run_expert(&mut a, 60), run_expert(&mut b, 60));
        assert_eq!(state(&a), state(&b));
        let mut c = trace(preset);
        c.reset(12, ResetOptions::default()).unwrap();
        assert_ne!(
            state(&a).perturbation.unwrap().mismatch,
            state(&c).perturbation.unwrap().mismatch
        );
    }
}

#[test]
fn encoder_noise_changes_the_joint_readings_only() {
    let mut clean = trace("\"none\"");
    let mut noisy = trace(r#"{"encoder_angle_noise": 0.01, "encoder_velocity_noise": 0.1}"#);
    let joints = indices(
        &clean,
        &[
            "main/q_sincos",
            "main/q_limited",
            "main/qd",
            "secondary/q_sincos",
        ],
    );
    let joints: Vec<usize> = joints
        .into_iter()
        .chain(indices(&clean, &["secondary/q_limited", "secondary/qd"]))
        .collect();
    clean.reset(5, ResetOptions::default()).unwrap();
    noisy.reset(5, ResetOptions::default()).unwrap();
    for _ in 0..20 {
        clean.step(&ZERO).unwrap();
        noisy.step(&ZERO).unwrap();
        let diff = differing(clean.observation(), noisy.observation());
        assert!(!diff.is_empty());
        assert!(diff.iter().all(|i| joints.contains(i)), "{diff:?}");
        assert_eq!(physical(&clean), physical(&noisy));
    }
}

#[test]
fn mocap_noise_changes_the_tracked_worker_and_the_tracing_goal_only() {
    let mut clean = trace("\"none\"");
    let mut noisy = trace(r#"{"hand_position_noise": 0.01, "hand_velocity_noise": 0.05}"#);
    let allowed = indices(&clean, &["avatar/hand_pos", "avatar/hand_vel", "goal/main"]);
    let goal = indices(&clean, &["goal/main"]);
    clean.reset(5, ResetOptions::default()).unwrap();
    noisy.reset(5, ResetOptions::default()).unwrap();
    let mut goal_moved = false;
    for _ in 0..20 {
        clean.step(&ZERO).unwrap();
        noisy.step(&ZERO).unwrap();
        let diff = differing(clean.observation(), noisy.observation());
        assert!(diff.iter().all(|i| allowed.contains(i)), "{diff:?}");
        goal_moved |= diff.iter().any(|i| goal.contains(i));
        assert_eq!(physical(&clean), physical(&noisy));
    }
    assert!(
        goal_moved,
        "Trace starts traced: the goal follows the tracked hand"
    );
}

#[test]
fn mocap_latency_delivers_old_frames() {
    // Zero actions on both: the same true motion, so the delayed frames are the clean env's old ones.
    let mut clean = trace("\"none\"");
    let mut late = trace(r#"{"mocap_latency_steps": 3}"#);
    let hands = indices(&clean, &["avatar/hand_pos", "avatar/channels"]);
    let (mut late_obs, mut clean_obs) = (Vec::new(), Vec::new());
    clean.reset(8, ResetOptions::default()).unwrap();
    late.reset(8, ResetOptions::default()).unwrap();
    for _ in 0..30 {
        clean.step(&ZERO).unwrap();
        late.step(&ZERO).unwrap();
        clean_obs.push(clean.observation().to_vec());
        late_obs.push(late.observation().to_vec());
    }
    for t in 3..30 {
        for &i in &hands {
            assert_eq!(late_obs[t][i].to_bits(), clean_obs[t - 3][i].to_bits());
        }
    }
    assert_eq!(physical(&clean), physical(&late));
}

#[test]
fn mocap_dropouts_repeat_the_last_frame() {
    let mut env = trace(r#"{"mocap_dropout": 0.5}"#);
    let hand = env.layout().field("avatar/hand_pos").unwrap().start;
    env.reset(2, ResetOptions::default()).unwrap();
    let (mut repeats, mut prev) = (0, env.observation()[hand]);
    for _ in 0..60 {
        env.step(&ZERO).unwrap();
        let now = env.observation()[hand];
        repeats += usize::from(now.to_bits() == prev.to_bits());
        prev = now;
    }
    assert!(
        (15..=45).contains(&repeats),
        "{repeats} repeats in 60 frames"
    );
}

#[test]
fn action_latency_applies_actions_late_and_holds_before() {
    let mut now = trace("\"none\"");
    let mut late = trace(r#"{"action_latency_steps": 2}"#);
    now.reset(4, ResetOptions::default()).unwrap();
    late.reset(4, ResetOptions::default()).unwrap();
    let start = state(&late).joint_target;
    let mut push = ZERO;
    push[0] = 0.5;
    now.step(&push).unwrap();
    late.step(&push).unwrap();
    assert_eq!(state(&late).joint_target, start, "nothing has arrived yet");
    late.step(&ZERO).unwrap();
    assert_eq!(state(&late).joint_target, start);
    late.step(&ZERO).unwrap();
    let moved = state(&late).joint_target[0][0] - start[0][0];
    let expected = state(&now).joint_target[0][0] - start[0][0];
    assert!(expected > 0.0);
    assert_eq!(moved, expected, "the first action arrives two steps late");
}

#[test]
fn control_delay_changes_the_motion_not_the_sensing_rules() {
    let mut clean = trace("\"none\"");
    let mut delayed = trace(r#"{"control_delay_substeps": 5}"#);
    clean.reset(4, ResetOptions::default()).unwrap();
    delayed.reset(4, ResetOptions::default()).unwrap();
    run_expert(&mut clean, 20);
    run_expert(&mut delayed, 20);
    assert_ne!(state(&clean).arms, state(&delayed).arms);
    assert_eq!(
        state(&clean).avatar.q,
        state(&delayed).avatar.q,
        "the worker is unaffected"
    );
}

#[test]
fn tube_pushes_move_the_tube_and_hand_jerks_the_worker() {
    let mut clean = trace("\"none\"");
    let mut pushed = trace(
        r#"{"tube_impulse_rate": 5.0, "tube_impulse_force": 10.0, "tube_impulse_duration": 0.1}"#,
    );
    let mut jerked =
        trace(r#"{"hand_jerk_rate": 5.0, "hand_jerk_amplitude": 0.1, "hand_jerk_duration": 0.2}"#);
    for e in [&mut clean, &mut pushed, &mut jerked] {
        e.reset(6, ResetOptions::default()).unwrap();
        for _ in 0..25 {
            e.step(&ZERO).unwrap();
        }
    }
    assert_ne!(state(&clean).tube, state(&pushed).tube);
    assert_eq!(state(&clean).avatar.q, state(&pushed).avatar.q);
    assert_ne!(state(&clean).avatar.q, state(&jerked).avatar.q);
}

#[test]
fn model_mismatch_is_drawn_in_range_and_changes_the_plant() {
    let mut env = trace("\"harsh\"");
    env.reset(9, ResetOptions::default()).unwrap();
    let m = state(&env).perturbation.unwrap().mismatch;
    let h = Perturbation::HARSH;
    assert!((m.tube_mass_factor - 1.0).abs() <= h.tube_mass_spread);
    assert!(m
        .payload
        .iter()
        .all(|p| (0.0..=h.gripper_payload).contains(p)));
    assert!(m
        .friction
        .iter()
        .flatten()
        .all(|f| (0.0..=h.joint_friction).contains(f)));
    assert!(m
        .armature_factor
        .iter()
        .all(|f| (f - 1.0).abs() <= h.armature_spread));
    assert!(m
        .pid_gain_factor
        .iter()
        .all(|f| (f - 1.0).abs() <= h.pid_gain_spread));
    for field in [
        r#"{"gripper_payload": 1.0}"#,
        r#"{"joint_friction": 1.0}"#,
        r#"{"armature_spread": 0.3}"#,
        r#"{"pid_gain_spread": 0.3}"#,
        r#"{"tube_mass_spread": 0.3}"#,
        r#"{"tube_length_spread": 0.2}"#,
    ] {
        let (mut clean, mut off) = (trace("\"none\""), trace(field));
        clean.reset(9, ResetOptions::default()).unwrap();
        off.reset(9, ResetOptions::default()).unwrap();
        run_expert(&mut clean, 15);
        run_expert(&mut off, 15);
        assert_ne!(physical(&clean), physical(&off), "{field}");
    }
}

#[test]
fn a_restored_perturbed_episode_continues_identically() {
    for (task, preset) in [
        (TaskVariant::Trace, "\"harsh\""),
        (TaskVariant::Secure, "\"mild\""),
        (
            TaskVariant::Assembly,
            r#"{"preset": "mild", "tube_length_spread": 0.2}"#,
        ),
    ] {
        let mut env = env_with(task, preset);
        env.reset(21, ResetOptions::default()).unwrap();
        run_expert(&mut env, 30);
        let saved = env.get_state().unwrap();
        let obs_then = env.observation().to_vec();
        let actions: Vec<[f32; ACTION_SIZE]> = (0..30)
            .map(|k| std::array::from_fn(|i| ((k * 7 + i) % 5) as f32 * 0.1 - 0.2))
            .collect();
        let mut first = Vec::new();
        for a in &actions {
            if env.step(a).unwrap().terminated {
                break;
            }
            first.push(env.observation().to_vec());
        }
        let mut other = env_with(task, preset);
        other.reset(99, ResetOptions::default()).unwrap();
        other.set_state(&saved).unwrap();
        assert_eq!(other.observation(), &obs_then[..]);
        let tube_shape =
            |e: &Env| e.world().model.collision.geoms()[e.world().model.geoms.tube].shape;
        assert_eq!(tube_shape(&other), tube_shape(&env), "{preset}");
        let mut second = Vec::new();
        for a in actions.iter().take(first.len()) {
            other.step(a).unwrap();
            second.push(other.observation().to_vec());
        }
        assert_eq!(first, second);
    }
}

#[test]
fn a_state_must_match_the_environments_perturbation() {
    let mut clean = trace("\"none\"");
    clean.reset(1, ResetOptions::default()).unwrap();
    let mut mild = trace("\"mild\"");
    mild.reset(1, ResetOptions::default()).unwrap();
    assert!(matches!(
        mild.set_state(&clean.get_state().unwrap()),
        Err(Error::InvalidState(_))
    ));
    assert!(matches!(
        clean.set_state(&mild.get_state().unwrap()),
        Err(Error::InvalidState(_))
    ));
    let mut longer = trace(r#"{"preset": "mild", "mocap_latency_steps": 4}"#);
    longer.reset(1, ResetOptions::default()).unwrap();
    assert!(matches!(
        longer.set_state(&mild.get_state().unwrap()),
        Err(Error::InvalidState(_))
    ));
}

#[test]
fn bad_values_are_refused_naming_the_field() {
    let cases = [
        (r#""medium""#, "perturbation"),
        (r#"{"preset": 3}"#, "perturbation.preset"),
        (r#"{"mocap_dropout": 2.0}"#, "perturbation.mocap_dropout"),
        (
            r#"{"encoder_angle_noise": -1.0}"#,
            "perturbation.encoder_angle_noise",
        ),
        (
            r#"{"action_latency_steps": 11}"#,
            "perturbation.action_latency_steps",
        ),
        (
            r#"{"tube_impulse_rate": 1.0}"#,
            "perturbation.tube_impulse_duration",
        ),
        (r#"{"sensor_noise": 1.0}"#, "perturbation.sensor_noise"),
        ("17", "perturbation"),
        (
            r#"{"mocap_latency_steps": -1}"#,
            "perturbation.mocap_latency_steps",
        ),
        (
            r#"{"mocap_latency_steps": 1.5}"#,
            "perturbation.mocap_latency_steps",
        ),
        (
            r#"{"hand_jerk_rate": "often"}"#,
            "perturbation.hand_jerk_rate",
        ),
    ];
    for (value, field) in cases {
        let json = format!("{{\"perturbation\": {value}}}");
        match EnvConfig::from_overrides(TaskVariant::Trace, &json) {
            Err(Error::InvalidOption { name, .. }) => assert_eq!(name, field, "{value}"),
            other => panic!("{value}: {other:?}"),
        }
    }
    // A direct configuration is validated by Env::new.
    let mut config = EnvConfig::for_task(TaskVariant::Trace);
    config.perturbation.hand_jerk_amplitude = f64::NAN;
    assert!(matches!(Env::new(config), Err(Error::InvalidOption { .. })));
}

#[test]
fn fields_sit_over_the_preset() {
    let json = r#"{"perturbation": {"preset": "mild", "mocap_latency_steps": 4}}"#;
    let config = EnvConfig::from_overrides(TaskVariant::Trace, json).unwrap();
    let expected = Perturbation {
        mocap_latency_steps: 4,
        ..Perturbation::MILD
    };
    assert_eq!(config.perturbation, expected);
    let harsh = EnvConfig::from_overrides(TaskVariant::Trace, r#"{"perturbation": "harsh"}"#);
    assert_eq!(harsh.unwrap().perturbation, Perturbation::HARSH);
}

/// Median over steps 200–500 of the expert's episode of the holders' total vertical force on the tube
/// (the tube's weight, while it is carried).
fn carried_weight(env: &mut Env) -> f64 {
    let mut expert = Expert::new(env.config(), ExpertOptions::default()).unwrap();
    let mut action = ZERO;
    let mut support = Vec::new();
    for step in 0..500 {
        expert.act(env.observation(), &mut action);
        let r = env.step(&action).unwrap();
        assert!(
            !(r.terminated || r.truncated),
            "the episode ran to step 500"
        );
        if step >= 200 {
            support.push(r.info.grasp_forces.iter().map(|f| f[2]).sum::<f64>());
        }
    }
    support.sort_by(f64::total_cmp);
    support[support.len() / 2]
}

#[test]
fn a_tube_length_mismatch_scales_the_tube_its_weight_and_its_picture() {
    for p in [Perturbation::NONE, Perturbation::MILD, Perturbation::HARSH] {
        assert_eq!(p.tube_length_spread, 0.0, "off in every preset");
    }
    let spread = 0.2;
    let mut env = trace(&format!(r#"{{"tube_length_spread": {spread}}}"#));
    let mut clean = trace("\"none\"");
    let nominal = env.config().tube;
    let g = 9.81;
    let mut factors = Vec::new();
    for seed in [3, 4, 5] {
        env.reset(seed, ResetOptions::default()).unwrap();
        let f = state(&env)
            .perturbation
            .unwrap()
            .mismatch
            .tube_length_factor;
        assert!((f - 1.0).abs() <= spread && f != 1.0, "seed {seed}: {f}");
        factors.push(f);
        // The collision model holds the episode's tube.
        let world = env.world();
        let shape = world.model.collision.geoms()[world.model.geoms.tube].shape;
        let env_core::collision::Shape::Capsule {
            half_length,
            radius,
        } = shape
        else {
            panic!("the tube is a capsule");
        };
        assert!((half_length - 0.5 * nominal.length * f).abs() < 1e-12);
        assert_eq!(radius, nominal.radius);
        // The picture shows it.
        let mut scene = env_core::render::Scene::new();
        env_core::env::draw::draw_scene(
            env.world(),
            env.state().unwrap(),
            env.config(),
            &mut scene,
        );
        let drawn: Vec<f64> = scene
            .items()
            .iter()
            .filter_map(|item| match item.shape {
                env_core::render::Shape::Cylinder { a, b, radius } if radius == nominal.radius => {
                    Some((b - a).norm())
                }
                _ => None,
            })
            .collect();
        assert_eq!(drawn.len(), 1);
        assert!((drawn[0] - nominal.length * f).abs() < 1e-9, "{drawn:?}");
        // The carried weight follows the length (same cross-section), the clean tube's the nominal.
        let weight = carried_weight(&mut env);
        let expected = nominal.mass * f * g;
        assert!(
            (weight / expected - 1.0).abs() < 0.01,
            "seed {seed}: carried {weight:.3} N, expected {expected:.3} N"
        );
        clean.reset(seed, ResetOptions::default()).unwrap();
        let clean_weight = carried_weight(&mut clean);
        assert!((clean_weight / (nominal.mass * g) - 1.0).abs() < 0.01);
    }
    // The same seed draws the same tube again.
    env.reset(3, ResetOptions::default()).unwrap();
    assert_eq!(
        state(&env)
            .perturbation
            .unwrap()
            .mismatch
            .tube_length_factor,
        factors[0]
    );
    // A snapshot written before the field existed (none) restores with the nominal length.
    let mut mild = trace("\"mild\"");
    mild.reset(8, ResetOptions::default()).unwrap();
    run_expert(&mut mild, 20);
    let mut json: serde_json::Value = serde_json::from_str(&mild.get_state().unwrap()).unwrap();
    assert!(
        remove_key(&mut json, "tube_length_factor"),
        "the snapshot names the field"
    );
    let mut restored = trace("\"mild\"");
    restored.reset(1, ResetOptions::default()).unwrap();
    restored.set_state(&json.to_string()).unwrap();
    assert_eq!(
        state(&restored)
            .perturbation
            .unwrap()
            .mismatch
            .tube_length_factor,
        1.0
    );
    assert_eq!(run_expert(&mut restored, 20), run_expert(&mut mild, 20));
    let bad = EnvConfig::from_overrides(
        TaskVariant::Trace,
        r#"{"perturbation": {"tube_length_spread": 0.25}}"#,
    )
    .unwrap_err();
    assert!(
        bad.to_string().contains("perturbation.tube_length_spread")
            && bad.to_string().contains("[0, 0.2]"),
        "{bad}"
    );
}

/// Removes every `key` from a JSON tree; whether there was one.
fn remove_key(v: &mut serde_json::Value, key: &str) -> bool {
    let mut found = false;
    match v {
        serde_json::Value::Object(map) => {
            found = map.remove(key).is_some();
            for child in map.values_mut() {
                found |= remove_key(child, key);
            }
        }
        serde_json::Value::Array(items) => {
            for child in items {
                found |= remove_key(child, key);
            }
        }
        _ => {}
    }
    found
}

//! Golden episodes: the behaviour of the environment, pinned.
//!
//! For each task variant, two seeds and four drivers (the expert in `joint_delta` and `torque` mode, seeded
//! random actions in both modes) a hash of every observation, reward, end flag and info field of the
//! episode is compared with `tests/golden/episodes.json`. A refactoring must leave every hash unchanged;
//! a change of behaviour regenerates the file (`SRL_GOLDEN_WRITE=1 cargo test --release --test golden`)
//! and says why in its commit.
//!
//! The hashes are of exact bits, so they hold for one platform's floating point: x86_64 with the
//! system's libm, as on this project's machines and CI.

use std::collections::BTreeMap;
use std::path::PathBuf;

use env_core::env::{ControlMode, Env, EnvConfig, ResetOptions, StepResult, ACTION_SIZE};
use env_core::expert::{Expert, ExpertOptions};
use env_core::task::TaskVariant;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const VARIANTS: [(TaskVariant, &str); 4] = [
    (TaskVariant::Assembly, "assembly"),
    (TaskVariant::Reach, "reach"),
    (TaskVariant::Trace, "trace"),
    (TaskVariant::Secure, "secure"),
];
const SEEDS: [u64; 2] = [0, 7];
/// Steps of a random-action episode at most (they end much earlier, mostly).
const RANDOM_STEPS: usize = 300;
/// Steps of an expert episode in torque mode at most (its 50 Hz PID is too slow to finish).
const EXPERT_TORQUE_STEPS: usize = 400;

/// FNV-1a, 64 bit: small, dependency-free and enough to detect any changed bit.
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 ^= u64::from(x);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    fn f64(&mut self, v: f64) {
        self.bytes(&v.to_bits().to_le_bytes());
    }
    fn f32s(&mut self, v: &[f32]) {
        for x in v {
            self.bytes(&x.to_bits().to_le_bytes());
        }
    }
    fn str(&mut self, s: Option<&str>) {
        match s {
            None => self.bytes(&[0]),
            Some(s) => {
                self.bytes(&[1]);
                self.bytes(&(s.len() as u64).to_le_bytes());
                self.bytes(s.as_bytes());
            }
        }
    }
}

fn hash_step(h: &mut Fnv, r: &StepResult, obs: &[f32]) {
    h.f32s(obs);
    h.f64(r.reward);
    h.bytes(&[u8::from(r.terminated), u8::from(r.truncated)]);
    let i = &r.info;
    h.bytes(&(i.stage.number() as u64).to_le_bytes());
    h.bytes(&[u8::from(i.is_success)]);
    h.f64(i.cost);
    h.f64(i.min_human_distance);
    h.f64(i.tracking_error_yz);
    for f in i.grasp_forces.iter().flatten() {
        h.f64(*f);
    }
    for v in i.reward_terms.values() {
        h.f64(v);
    }
    h.str(i.failure.as_ref().map(|f| f.to_string()).as_deref());
    h.str(i.error.as_deref());
}

#[derive(Clone, Copy)]
enum Driver {
    Expert,
    Random,
}

/// Runs one episode and returns its step count and the hash of everything it produced.
fn episode(task: TaskVariant, mode: ControlMode, driver: Driver, seed: u64) -> (usize, u64) {
    let mut config = EnvConfig::for_task(task);
    config.control_mode = mode;
    let limit = match (driver, mode) {
        (Driver::Random, _) => RANDOM_STEPS,
        (Driver::Expert, ControlMode::Torque) => EXPERT_TORQUE_STEPS,
        (Driver::Expert, _) => config.max_episode_steps,
    };
    let mut env = Env::new(config.clone()).unwrap();
    let mut expert = Expert::new(&config, ExpertOptions::default()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
    let mut h = Fnv::new();
    let obs = env.reset(seed, ResetOptions::default()).unwrap().to_vec();
    h.f32s(&obs);
    let mut action = [0.0f32; ACTION_SIZE];
    let mut steps = 0;
    while steps < limit {
        match driver {
            Driver::Expert => expert.act(env.observation(), &mut action),
            // Slightly beyond [-1, 1], so the clipping is part of what is pinned.
            Driver::Random => action = std::array::from_fn(|_| rng.random_range(-1.2f32..=1.2)),
        }
        let r = env.step(&action).unwrap();
        steps += 1;
        hash_step(&mut h, &r, env.observation());
        if r.terminated || r.truncated {
            break;
        }
    }
    let m = &env.state().unwrap().metrics;
    h.f64(m.max_tracking_error_yz);
    h.f64(m.tracking_sq_sum);
    h.f64(m.min_human_distance);
    h.bytes(&(m.contact_steps as u64).to_le_bytes());
    for t in m.stage_start_time {
        h.f64(t);
    }
    (steps, h.0)
}

fn golden_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden/episodes.json")
}

fn record() -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    for (task, name) in VARIANTS {
        for seed in SEEDS {
            for (mode, mode_name) in [
                (ControlMode::JointDelta, "joint_delta"),
                (ControlMode::Torque, "torque"),
            ] {
                for (driver, driver_name) in
                    [(Driver::Expert, "expert"), (Driver::Random, "random")]
                {
                    let (steps, hash) = episode(task, mode, driver, seed);
                    out.insert(
                        format!("{name}/{mode_name}/{driver_name}/seed{seed}"),
                        format!("{steps} steps, {hash:016x}"),
                    );
                }
            }
        }
    }
    out
}

#[test]
fn golden_episodes_are_unchanged() {
    let got = record();
    let path = golden_path();
    if std::env::var_os("SRL_GOLDEN_WRITE").is_some() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        let text = serde_json::to_string_pretty(&got).unwrap();
        std::fs::write(&path, text + "\n").unwrap();
        return;
    }
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (write it with SRL_GOLDEN_WRITE=1)", path.display()));
    let want: BTreeMap<String, String> = serde_json::from_str(&text).unwrap();
    let changed: Vec<String> = want
        .iter()
        .filter(|(k, v)| got.get(*k) != Some(*v))
        .map(|(k, v)| format!("{k}: golden {v}, now {:?}", got.get(k)))
        .collect();
    assert!(
        changed.is_empty(),
        "behaviour changed:\n{}",
        changed.join("\n")
    );
    assert_eq!(got.len(), want.len(), "episode set changed");
}

/// The hash sees small changes: one bit flipped in the J1 action channel (1e-4 relative; J1 has no limit to clip it) changes it.
#[test]
fn the_hash_detects_a_one_bit_change() {
    let config = EnvConfig::for_task(TaskVariant::Reach);
    let run = |flip: bool| {
        let mut env = Env::new(config.clone()).unwrap();
        let mut h = Fnv::new();
        env.reset(1, ResetOptions::default()).unwrap();
        for k in 0..20 {
            let mut action = [0.25f32; ACTION_SIZE];
            if flip && k == 10 {
                action[0] = f32::from_bits(action[0].to_bits() ^ (1 << 12));
            }
            let r = env.step(&action).unwrap();
            hash_step(&mut h, &r, env.observation());
        }
        h.0
    };
    assert_eq!(run(false), run(false));
    assert_ne!(run(false), run(true));
}

use env_core::env::{Env, EnvConfig, ResetOptions};
use env_core::expert::{Expert, ExpertOptions};
use env_core::task::TaskVariant;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let task = TaskVariant::parse(args.get(1).map(|s| s.as_str()).unwrap_or("reach")).unwrap();
    let seeds: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(3);
    let verbose = args.get(3).is_some();
    let config = EnvConfig::for_task(task);
    let mut env = Env::new(config.clone()).unwrap();
    let mut opts = ExpertOptions::default();
    if let Ok(v) = std::env::var("LEAD") { opts.lookahead = v.parse().unwrap(); }
    let mut expert = Expert::new(&config, opts).unwrap();
    let mut ok = 0;
    for seed in 0..seeds {
        let mut obs = env.reset(seed, ResetOptions::default()).unwrap().to_vec();
        expert.reset();
        let mut action = [0.0f32; 16];
        let t0 = std::time::Instant::now();
        let mut last_stage = 0;
        loop {
            expert.act(&obs, &mut action);
            let r = env.step(&action).unwrap();
            obs = env.observation().to_vec();
            let s = env.state().unwrap();
            if std::env::var("BIG").is_ok() && r.info.tracking_error_yz > 0.015 {
                let tgt = expert.targets()[0];
                println!("  BIG t {:.2} stage {} err {:.4} tool {:.3?} hand {:.3?} jt {:.3?} q {:.3?} tgt {:.3?}", s.time, r.info.stage.number(), r.info.tracking_error_yz, env.world().tool[0].coords.as_slice(), s.avatar.hand_pos.iter().map(|h| (h.y, h.z)).collect::<Vec<_>>(), s.joint_target[0], s.arms[0].q, tgt);
            }
            if verbose && (r.info.stage.number() != last_stage || s.steps % 50 == 0) {
                last_stage = r.info.stage.number();
                println!("  t {:.2} stage {} tool0 {:.3?} goal0 {:.3?} tool1 {:.3?} grasps {:?} track {:.4} hd {:.3}", s.time, last_stage, env.world().tool[0].coords.as_slice(), env_core::env::sub_goals(env.world(), s, &config).main.coords.as_slice(), env.world().tool[1].coords.as_slice(), s.grasps.slots.iter().map(|g| g.is_some()).collect::<Vec<_>>(), r.info.tracking_error_yz, r.info.min_human_distance);
            }
            if r.terminated || r.truncated {
                let m = &s.metrics;
                println!("seed {seed}: success {} failure {:?} stage {} t {:.1}s steps {} wall {:.2}s max_track {:.4} min_hd {:.3} contacts {} plans {:?}", r.info.is_success, r.info.failure, r.info.stage.number(), s.time, s.steps, t0.elapsed().as_secs_f64(), m.max_tracking_error_yz, m.min_human_distance, m.contact_steps, expert.plans.iter().map(|p| (p.success, (p.time_s*1e3) as i64, p.nodes)).collect::<Vec<_>>());
                if r.info.is_success { ok += 1; }
                break;
            }
        }
    }
    println!("{ok}/{seeds} succeeded");
}

use env_core::env::{EnvConfig, Env, ResetOptions};
use env_core::task::TaskVariant;
fn main() {
    for task in [TaskVariant::Assembly, TaskVariant::Reach, TaskVariant::Trace, TaskVariant::Secure] {
        let mut env = Env::new(EnvConfig::for_task(task)).unwrap();
        for stage in 1..=8 {
            if env.reset(0, ResetOptions { stage: Some(stage) }).is_err() { continue; }
            let s = env.state().unwrap();
            println!("{:?} stage {} human_dist {:.3} tube {:?} tool0 {:?} tool1 {:?}", task, stage, env.world().human_distance, s.tube.position, env.world().tool[0], env.world().tool[1]);
            let t0 = std::time::Instant::now();
            let mut n = 0;
            for _ in 0..200 {
                let r = env.step(&[0.0; 16]).unwrap();
                n += 1;
                if r.terminated || r.truncated { println!("  ended at {} {:?} {:?} err {:?}", n, r.info.failure, r.info.stage, r.info.error); break; }
            }
            let s = env.state().unwrap();
            println!("  after {n} steps ({:.1} ms): stage {:?} tube {:?} grasps {} min_d {:.3}", t0.elapsed().as_secs_f64()*1e3, s.stage, s.tube.position, s.grasps.count(), s.metrics.min_human_distance);
        }
    }
}

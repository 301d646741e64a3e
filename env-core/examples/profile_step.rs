use env_core::env::{stages, world, ControlMode, Env, EnvConfig, ResetOptions};
use env_core::task::TaskVariant;
fn main() {
    let mut c = EnvConfig::for_task(TaskVariant::Assembly);
    c.control_mode = ControlMode::JointDelta;
    c.frame_skip = 10;
    let mut env = Env::new(c).unwrap();
    env.reset(0, ResetOptions { stage: Some(5) }).unwrap();
    let cfg = env.config().clone();
    let (w0, s0) = (env.world().clone(), env.state().unwrap().clone());
    let (mut w, mut s) = (w0.clone(), s0.clone());
    let n: usize = std::env::args()
        .nth(1)
        .map(|x| x.parse().unwrap())
        .unwrap_or(20000);
    let t = std::time::Instant::now();
    for i in 0..n {
        if i % 1000 == 999 {
            w.clone_from(&w0);
            s.clone_from(&s0);
        }
        std::hint::black_box(stages::drive_worker(&w, &mut s, &cfg));
        world::physics_step(&mut w, &mut s, &cfg);
    }
    println!("{:.3} us/step", t.elapsed().as_secs_f64() * 1e6 / n as f64);
}

use env_core::env::{EnvConfig, Env, ResetOptions};
use env_core::task::TaskVariant;
fn main() {
    let mut env = Env::new(EnvConfig::for_task(TaskVariant::Assembly)).unwrap();
    env.reset(0, ResetOptions { stage: Some(5) }).unwrap();
    let state = env.state().unwrap().clone();
    let mut world = env.world().clone();
    let t0 = std::time::Instant::now();
    for _ in 0..10000 { world.refresh_kinematics(&state); }
    println!("refresh_kinematics {:.2} us", t0.elapsed().as_secs_f64()*1e6/1e4);
    let t0 = std::time::Instant::now();
    for _ in 0..10000 { std::hint::black_box(world.refresh_collision(&state, 0.02)); }
    println!("refresh_collision {:.2} us", t0.elapsed().as_secs_f64()*1e6/1e4);
    let t0 = std::time::Instant::now();
    for _ in 0..10000 { std::hint::black_box(env_core::collision::min_distance(&world.collision, &mut world.collision_data, &env_core::collision::PairFilter::ROBOT_HUMAN)); }
    println!("min_distance {:.2} us pairs {}", t0.elapsed().as_secs_f64()*1e6/1e4, world.collision.pairs().len());
    let cfg = env.config().clone();
    let mut st = state.clone();
    let t0 = std::time::Instant::now();
    for _ in 0..10000 { env_core::env::world::physics_step(&mut world, &mut st, &cfg); }
    println!("physics_step {:.2} us", t0.elapsed().as_secs_f64()*1e6/1e4);
    let mut st = state.clone();
    let t0 = std::time::Instant::now();
    for _ in 0..10000 { env_core::env::stages::drive_worker(&world, &mut st, &cfg); }
    println!("drive_worker {:.2} us", t0.elapsed().as_secs_f64()*1e6/1e4);
}
#[allow(dead_code)]
fn extra() {}

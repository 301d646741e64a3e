//! Renders the start of each stage of `Assembly-v0` (seed 0) to PNG files: `render_stages OUT_DIR`.
use env_core::env::{draw::draw_scene, Env, EnvConfig, ResetOptions};
use env_core::render::{write_png, Camera, Renderer, Scene};
use env_core::task::TaskVariant;

fn main() {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "target/stages".into());
    std::fs::create_dir_all(&out).unwrap();
    let config = EnvConfig::for_task(TaskVariant::Assembly);
    let mut env = Env::new(config.clone()).unwrap();
    let camera = Camera::default_third_person(480, 480);
    let mut renderer = Renderer::new(480, 480);
    let mut scene = Scene::new();
    for stage in 1..=8 {
        if let Err(e) = env.reset(0, ResetOptions { stage: Some(stage) }) {
            println!("stage {stage}: {e}");
            continue;
        }
        draw_scene(env.world(), env.state().unwrap(), &config, &mut scene);
        let t0 = std::time::Instant::now();
        let rgb = renderer.render(&camera, &scene).to_vec();
        let path = format!("{out}/stage_{stage}.png");
        write_png(&path, 480, 480, &rgb).unwrap();
        println!("{path} ({:.1} ms)", t0.elapsed().as_secs_f64() * 1e3);
    }
}

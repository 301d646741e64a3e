//! Software renderer timing: a 480×480 frame of the demo scene (61 items, mostly capsules) from the default
//! third-person camera: single-threaded with a fixed camera (the background is cached), with a camera that
//! moves every frame (the background is recomputed), with rows shaded in parallel, and without shadows.
//! Run with `cargo bench -p srl-env-core --bench render`; criterion reports the median per frame.

use criterion::{criterion_group, criterion_main, Criterion};
use env_core::render::{demo_scene, Camera, RenderOptions, Renderer, Scene};
use std::hint::black_box;

fn bench_render(c: &mut Criterion) {
    let (w, h) = (480, 480);
    let camera = Camera::default_third_person(w, h);
    let mut scene = Scene::new();
    demo_scene(&mut scene);
    let mut group = c.benchmark_group("render_480x480_demo_scene");
    for (name, options) in [
        ("single_thread", RenderOptions::default()),
        (
            "parallel_rows",
            RenderOptions {
                parallel: true,
                ..RenderOptions::default()
            },
        ),
        (
            "no_shadows",
            RenderOptions {
                shadows: false,
                ..RenderOptions::default()
            },
        ),
    ] {
        let mut renderer = Renderer::with_options(w, h, options);
        group.bench_function(name, |b| {
            b.iter(|| black_box(renderer.render(black_box(&camera), &scene)[0]))
        });
    }
    for (name, parallel) in [
        ("moving_camera_single_thread", false),
        ("moving_camera_parallel_rows", true),
    ] {
        let mut renderer = Renderer::with_options(
            w,
            h,
            RenderOptions {
                parallel,
                ..RenderOptions::default()
            },
        );
        let mut moved = camera;
        moved.eye.z += 0.05;
        let mut flip = false;
        group.bench_function(name, |b| {
            b.iter(|| {
                flip = !flip;
                let cam = if flip { &moved } else { &camera };
                black_box(renderer.render(black_box(cam), &scene)[0])
            })
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(50).measurement_time(std::time::Duration::from_secs(3));
    targets = bench_render
}
criterion_main!(benches);

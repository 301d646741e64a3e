//! Planner benchmarks on a fixed, seeded 14-D synthetic scene (two 7-DoF arms' joint space): three balls
//! between start and goal, each off the straight line by a little, so every query must go around.
//!
//! Before the timings, a table over 100 seeds shows where the time goes: iterations, tree nodes and calls to
//! the collision closure (the expensive part for real dual-arm queries: multiply `checks` by the cost of one
//! scene check to estimate a real query). Timings cycle through seeds 0..32.
//!
//! Run: `cargo bench -p srl-env-core --bench planning`.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use env_core::planning::{
    plan, shortcut, smooth, Method, PlannerOptions, PostprocessOptions, Space, Trajectory,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const DIM: usize = 14;

/// The shared fixture: bounds ±π, start −0.6, goal +0.6 in every joint, balls (center, radius).
struct Scene {
    space: Space,
    start: Vec<f64>,
    goal: Vec<f64>,
    balls: Vec<([f64; DIM], f64)>,
}

impl Scene {
    fn new() -> Self {
        let on_line = |t: f64, offset_joint: usize, offset: f64| {
            let mut c = [-0.6 + 1.2 * t; DIM];
            c[offset_joint] += offset;
            c
        };
        Self {
            space: Space::new(&[-std::f64::consts::PI; DIM], &[std::f64::consts::PI; DIM]).unwrap(),
            start: vec![-0.6; DIM],
            goal: vec![0.6; DIM],
            balls: vec![
                (on_line(0.3, 2, 0.1), 0.4),
                (on_line(0.5, 9, -0.1), 0.45),
                (on_line(0.7, 5, 0.1), 0.4),
            ],
        }
    }

    fn is_free(&self, q: &[f64]) -> bool {
        self.balls
            .iter()
            .all(|(c, r)| q.iter().zip(c).map(|(a, b)| (a - b) * (a - b)).sum::<f64>() >= r * r)
    }

    fn plan(&self, method: Method, seed: u64) -> env_core::planning::PlanResult {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let options = PlannerOptions::default();
        plan(
            method,
            &self.space,
            &self.start,
            &self.goal,
            &options,
            &mut rng,
            &mut |q| self.is_free(q),
        )
        .unwrap()
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// Prints, per method over 100 seeds: success, median iterations, nodes, closure calls and wall time.
fn print_table(scene: &Scene) {
    eprintln!(
        "\n14-D synthetic scene, 3 balls, default options (2000 iterations), 100 seeds, medians:"
    );
    eprintln!(
        "{:<16} {:>8} {:>10} {:>8} {:>8} {:>10} {:>10}",
        "method", "success", "iterations", "nodes", "checks", "time", "ns/check"
    );
    for method in Method::ALL {
        let (mut ok, mut it, mut nodes, mut checks, mut time) = (0, vec![], vec![], vec![], vec![]);
        for seed in 0..100 {
            let t = Instant::now();
            let r = black_box(scene.plan(method, seed));
            time.push(t.elapsed().as_secs_f64());
            ok += r.success as usize;
            it.push(r.iterations as f64);
            nodes.push((r.nodes_start_tree + r.nodes_goal_tree) as f64);
            checks.push(r.collision_checks as f64);
        }
        let (t, c) = (median(time), median(checks.clone()));
        eprintln!(
            "{:<16} {:>7}% {:>10} {:>8} {:>8} {:>8.1}µs {:>10.0}",
            method.as_str(),
            ok,
            median(it),
            median(nodes),
            c,
            t * 1e6,
            t * 1e9 / c
        );
    }
    // Cost of the closure alone, for the ns/check column.
    let q = vec![0.3; DIM];
    let t = Instant::now();
    for _ in 0..100_000 {
        black_box(scene.is_free(black_box(&q)));
    }
    eprintln!(
        "(one synthetic closure call: {:.0} ns)\n",
        t.elapsed().as_secs_f64() * 1e9 / 100_000.0
    );
}

fn bench_planners(c: &mut Criterion) {
    let scene = Scene::new();
    print_table(&scene);
    let mut group = c.benchmark_group("plan_14d");
    for method in Method::ALL {
        let mut seed = 0;
        group.bench_function(method.as_str(), |b| {
            b.iter(|| {
                seed = (seed + 1) % 32;
                black_box(scene.plan(method, seed))
            })
        });
    }
    group.finish();

    // Post-processing of one fixed path: shortcut, smooth, time-parameterise.
    let raw = scene.plan(Method::RrtConnect, 1);
    let post = PostprocessOptions::default();
    let res = PlannerOptions::default().edge_resolution;
    let mut group = c.benchmark_group("postprocess_14d");
    group.bench_function("shortcut", |b| {
        b.iter(|| {
            let mut rng = ChaCha8Rng::seed_from_u64(1);
            black_box(shortcut(
                &raw.path,
                DIM,
                post.shortcut_attempts,
                res,
                &mut rng,
                &mut |q| scene.is_free(q),
            ))
        })
    });
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let short = shortcut(
        &raw.path,
        DIM,
        post.shortcut_attempts,
        res,
        &mut rng,
        &mut |q| scene.is_free(q),
    );
    group.bench_function("smooth", |b| {
        b.iter(|| {
            black_box(smooth(
                &short,
                DIM,
                post.max_blend_distance,
                post.blend_halvings,
                res,
                &mut |q| scene.is_free(q),
            ))
        })
    });
    let smoothed = smooth(
        &short,
        DIM,
        post.max_blend_distance,
        post.blend_halvings,
        res,
        &mut |q| scene.is_free(q),
    );
    let (vmax, amax) = ([1.2; DIM], [4.0; DIM]);
    group.bench_function("time_parameterise", |b| {
        b.iter(|| black_box(Trajectory::new(&smoothed, &vmax, &amax).unwrap()))
    });
    let traj = Trajectory::new(&smoothed, &vmax, &amax).unwrap();
    let (mut q, mut qd) = ([0.0; DIM], [0.0; DIM]);
    let mut t = 0.0;
    group.bench_function("sample", |b| {
        b.iter(|| {
            t = (t + 0.013) % traj.duration();
            traj.sample(black_box(t), &mut q, &mut qd);
            black_box(q[0])
        })
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2));
    targets = bench_planners
}
criterion_main!(benches);

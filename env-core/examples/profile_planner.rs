use env_core::expert::benchmark::{benchmark_query, plan_dual_arm};
use env_core::planning::{Method, PlannerOptions};
fn main() {
    let (mut scene, start, goal, _) = benchmark_query().unwrap();
    let m = scene.collision_model();
    println!("geoms {} pairs {}", m.geoms().len(), m.pairs().len());
    println!("reachable {}", scene.reachable_pairs());
    let n: u64 = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(30);
    let mut times = vec![];
    let mut search = vec![];
    let mut checks_t = vec![];
    for seed in 0..n {
        scene.checks = 0;
        let r = plan_dual_arm(
            &mut scene,
            Method::GoalDirectionalRrtConnect,
            &start,
            &goal,
            &PlannerOptions::default(),
            seed,
        )
        .unwrap();
        assert!(r.success);
        times.push(r.time_s * 1e3);
        search.push(r.search_time_s * 1e3);
        checks_t.push(scene.checks as f64);
    }
    let med = |mut v: Vec<f64>| {
        v.sort_by(|a, b| a.total_cmp(b));
        v[v.len() / 2]
    };
    println!(
        "median total {:.3} ms search {:.3} ms checks {}",
        med(times),
        med(search),
        med(checks_t)
    );
}
#[allow(dead_code)]
fn unused() {}

use env_core::expert::benchmark::{benchmark_query, plan_dual_arm};
use env_core::planning::{Method, PlannerOptions};
fn main() {
    let runs: u64 = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(20);
    let (mut scene, start, goal, _) = benchmark_query().unwrap();
    for method in [Method::HybridRrt, Method::RrtConnect, Method::GoalDirectionalRrtConnect] {
        let mut times = vec![]; let mut ok = 0; let mut nm = 0; let mut ns = 0;
        for seed in 0..runs {
            let mut o = PlannerOptions::default();
            if let Ok(v) = std::env::var("AREA") { o.sample_area_half_width = v.parse().unwrap(); }
            if let Ok(v) = std::env::var("STEP") { o.step_size = v.parse().unwrap(); }
            if let Ok(v) = std::env::var("RES") { o.edge_resolution = v.parse().unwrap(); }
            let r = plan_dual_arm(&mut scene, method, &start, &goal, &o, seed).unwrap();
            if seed == 0 { let c0 = scene.checks; let r2 = plan_dual_arm(&mut scene, method, &start, &goal, &o, seed).unwrap(); println!("  {:?} it {} tree {} search {:.2} ms total {:.2} ms checks {}", method, r2.iterations, r2.tree_nodes, r2.search_time_s*1e3, r2.time_s*1e3, scene.checks - c0); }
            times.push(r.time_s); if r.success { ok += 1; nm += r.nodes_main; ns += r.nodes_secondary; }
        }
        times.sort_by(|a, b| a.partial_cmp(b).unwrap());
        println!("{:?}: success {}/{} median {:.2} ms mean {:.2} ms nodes {:.0}/{:.0}", method, ok, runs, times[times.len()/2]*1e3, times.iter().sum::<f64>()/runs as f64*1e3, nm as f64/ok.max(1) as f64, ns as f64/ok.max(1) as f64);
    }
}

//! The study's cascade PID (Equations 1–5): each term on known inputs, computed by hand, then a closed
//! loop on a 1-DoF inertia.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use env_core::control::{cascade_pid, CascadePidGains, CascadePidState};
use env_core::model::NQ;
use env_core::Error;

struct CountingAlloc;
thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}
#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

const DT: f64 = 0.002;

/// One joint: gains (kp_pos, ki_pos, kd_pos, kp_vel, ki_vel, kd_vel, k_f, i_lim_pos, i_lim_vel).
#[allow(clippy::too_many_arguments)]
fn gains(
    kp_p: f64,
    ki_p: f64,
    kd_p: f64,
    kp_v: f64,
    ki_v: f64,
    kd_v: f64,
    k_f: f64,
    il_p: f64,
    il_v: f64,
) -> CascadePidGains {
    CascadePidGains::uniform(1, kp_p, ki_p, kd_p, kp_v, ki_v, kd_v, k_f, il_p, il_v)
}

fn step(g: &CascadePidGains, s: &mut CascadePidState, target: f64, q: f64, limit: f64) -> f64 {
    let mut tau = [0.0];
    cascade_pid(g, s, &[target], None, &[q], DT, None, &[limit], &mut tau).unwrap();
    tau[0]
}

fn close(a: f64, b: f64) {
    assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()), "{a} != {b}");
}

#[test]
fn proportional_terms_and_measured_velocity() {
    // P only in both loops: v_cmd = 20·e_p, τ = 40·(v_cmd − v).
    let g = gains(20.0, 0.0, 0.0, 40.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let mut s = CascadePidState::new(1);
    // First call: v = 0. e_p = 0.5 − 0.2 = 0.3, v_cmd = 6, τ = 240.
    close(step(&g, &mut s, 0.5, 0.2, 1e9), 240.0);
    close(s.velocity[0], 0.0);
    close(s.velocity_command[0], 6.0);
    // Second call, q = 0.21: v = 0.01/0.002 = 5 (Eq. 1); e_p = 0.29, v_cmd = 5.8; τ = 40·0.8 = 32.
    close(step(&g, &mut s, 0.5, 0.21, 1e9), 32.0);
    close(s.velocity[0], 5.0);
}

#[test]
fn integral_terms_are_running_sums() {
    // I only in the position loop (ki_pos = 100), P in the velocity loop (kp_vel = 1).
    let g = gains(0.0, 100.0, 0.0, 1.0, 0.0, 0.0, 0.0, 10.0, 10.0);
    let mut s = CascadePidState::new(1);
    // e_p = 1 each call, q constant so v = 0: I_p = k·dt, v_cmd = 100·k·dt, τ = v_cmd.
    for k in 1..=5 {
        let tau = step(&g, &mut s, 1.0, 0.0, 1e9);
        close(s.integral_pos[0], k as f64 * DT);
        close(tau, 100.0 * k as f64 * DT);
    }
    // I only in the velocity loop: v_cmd from kp_pos = 1, e_v = e_p = 0.5: I_v = k·0.5·dt, τ = 10·I_v.
    let g = gains(1.0, 0.0, 0.0, 0.0, 10.0, 0.0, 0.0, 10.0, 10.0);
    let mut s = CascadePidState::new(1);
    for k in 1..=5 {
        let tau = step(&g, &mut s, 0.5, 0.0, 1e9);
        close(s.integral_vel[0], k as f64 * 0.5 * DT);
        close(tau, 10.0 * k as f64 * 0.5 * DT);
    }
}

#[test]
fn derivative_goes_through_the_low_pass_filter() {
    // D only in the position loop, K_f = 0.8; velocity loop P = 1 with no velocity (q fixed at 0).
    let k_f = 0.8;
    let g = gains(0.0, 0.0, 1.0, 1.0, 0.0, 0.0, k_f, 0.0, 0.0);
    let mut s = CascadePidState::new(1);
    // The target ramps 0, 0.01, 0.02, 0.02: error differences 0, 0.01, 0.01, 0 → raw rates 0, 5, 5, 0.
    let targets = [0.0, 0.01, 0.02, 0.02];
    let mut d_prev = 0.0;
    let mut e_prev = 0.0;
    for (k, &t) in targets.iter().enumerate() {
        let tau = step(&g, &mut s, t, 0.0, 1e9);
        let raw = if k == 0 { 0.0 } else { (t - e_prev) / DT };
        let d = k_f * d_prev + (1.0 - k_f) * raw; // Eq. 5
        close(s.deriv_pos[0], d);
        close(tau, d); // τ = 1·(v_cmd − 0), v_cmd = 1·D_p
        d_prev = d;
        e_prev = t;
    }
    // By hand: D = 0, 1, 1.8, 1.44.
    close(d_prev, 1.44);
    // K_f = 0: the raw difference quotient.
    let g = gains(0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let mut s = CascadePidState::new(1);
    step(&g, &mut s, 0.0, 0.0, 1e9);
    close(step(&g, &mut s, 0.01, 0.0, 1e9), 5.0);
    // Velocity-loop derivative: q moves 0, 0.002, 0.006 → v = 0, 1, 2; with v_cmd = 0, e_v = 0, −1, −2,
    // raw rates 0, −500, −500; filtered with K_f = 0.5: 0, −250, −375; τ = 0.1·D_v.
    let g = gains(0.0, 0.0, 0.0, 0.0, 0.0, 0.1, 0.5, 0.0, 0.0);
    let mut s = CascadePidState::new(1);
    for (q, want) in [(0.0, 0.0), (0.002, -25.0), (0.006, -37.5)] {
        close(step(&g, &mut s, q, q, 1e9), want);
    }
}

#[test]
fn cascade_combination_with_feed_forwards() {
    let g = gains(10.0, 5.0, 0.5, 2.0, 3.0, 0.1, 0.5, 1.0, 1.0);
    let mut s = CascadePidState::new(1);
    let mut tau = [0.0];
    // Call 1: q = 0.1, target 0.3, qd_ff 0.2, tau_ff 1.5; first call: v = 0, differences 0.
    cascade_pid(
        &g,
        &mut s,
        &[0.3],
        Some(&[0.2]),
        &[0.1],
        DT,
        Some(&[1.5]),
        &[1e9],
        &mut tau,
    )
    .unwrap();
    let e_p1 = 0.2;
    let i_p1 = e_p1 * DT;
    let v_cmd1 = 10.0 * e_p1 + 5.0 * i_p1 + 0.2;
    let e_v1 = v_cmd1;
    let i_v1 = e_v1 * DT;
    close(tau[0], 2.0 * e_v1 + 3.0 * i_v1 + 1.5);
    // Call 2: q = 0.104 → v = 2; target 0.31.
    cascade_pid(
        &g,
        &mut s,
        &[0.31],
        Some(&[0.2]),
        &[0.104],
        DT,
        Some(&[1.5]),
        &[1e9],
        &mut tau,
    )
    .unwrap();
    let e_p2 = 0.31 - 0.104;
    let i_p2 = i_p1 + e_p2 * DT;
    let d_p2 = 0.5 * 0.0 + 0.5 * (e_p2 - e_p1) / DT;
    let v_cmd2 = 10.0 * e_p2 + 5.0 * i_p2 + 0.5 * d_p2 + 0.2;
    let e_v2 = v_cmd2 - 2.0;
    let i_v2 = i_v1 + e_v2 * DT;
    let d_v2 = 0.5 * 0.0 + 0.5 * (e_v2 - e_v1) / DT;
    close(s.velocity_command[0], v_cmd2);
    close(tau[0], 2.0 * e_v2 + 3.0 * i_v2 + 0.1 * d_v2 + 1.5);
}

#[test]
fn saturation_and_anti_windup() {
    // Large P: saturates at ±limit on each joint independently.
    let g = CascadePidGains::uniform(2, 20.0, 0.0, 0.0, 40.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let mut s = CascadePidState::new(2);
    let mut tau = [0.0; 2];
    cascade_pid(
        &g,
        &mut s,
        &[1.0, -1.0],
        None,
        &[0.0, 0.0],
        DT,
        None,
        &[39.0, 9.0],
        &mut tau,
    )
    .unwrap();
    assert_eq!(tau, [39.0, -9.0]);
    // The integral stops at its limit however long the error persists (Eq. 4 with the clamp) …
    let g = gains(1.0, 0.0, 0.0, 0.0, 100.0, 0.0, 0.0, 0.0, 0.05);
    let mut s = CascadePidState::new(1);
    for _ in 0..10_000 {
        step(&g, &mut s, 1.0, 0.0, 5.0);
    }
    close(s.integral_vel[0], 0.05);
    // … so it recovers at once when the error changes sign: one step of e_v = −1 takes I_v to
    // 0.05 − 0.002 (an unclamped sum would sit at 20 and need 10 s to unwind).
    let tau = step(&g, &mut s, -1.0, 0.0, 5.0);
    close(s.integral_vel[0], 0.05 - DT);
    close(tau, 100.0 * (0.05 - DT));
}

#[test]
fn reset_clears_the_memory() {
    let g = CascadePidGains::gen3_500hz();
    let mut s = CascadePidState::new(NQ);
    let mut tau = [0.0; NQ];
    let limits = [39.0, 39.0, 39.0, 39.0, 9.0, 9.0, 9.0];
    for k in 0..50 {
        let q = [0.01 * k as f64; NQ];
        cascade_pid(
            &g, &mut s, &[1.0; NQ], None, &q, DT, None, &limits, &mut tau,
        )
        .unwrap();
    }
    assert!(s.integral_vel.iter().any(|&i| i != 0.0) && !s.first);
    let q0 = [0.3; NQ];
    s.reset(&q0).unwrap();
    let fresh = {
        let mut f = CascadePidState::new(NQ);
        f.q_prev = q0.to_vec();
        f
    };
    assert_eq!(s, fresh);
    // After a reset the first call measures v = 0 even though q jumped.
    cascade_pid(
        &g,
        &mut s,
        &q0,
        None,
        &[0.35; NQ],
        DT,
        None,
        &limits,
        &mut tau,
    )
    .unwrap();
    assert!(s.velocity.iter().all(|&v| v == 0.0));
    // The state round-trips through serde (the environment snapshots it).
    let json = serde_json::to_string(&s).unwrap();
    assert_eq!(serde_json::from_str::<CascadePidState>(&json).unwrap(), s);
}

#[test]
fn bad_inputs_are_errors_and_change_nothing() {
    let g = CascadePidGains::gen3_500hz();
    let mut s = CascadePidState::new(NQ);
    let before = s.clone();
    let mut tau = [0.0; NQ];
    let ok = [0.0; NQ];
    let lim = [10.0; NQ];
    let r = cascade_pid(&g, &mut s, &[0.0; 6], None, &ok, DT, None, &lim, &mut tau);
    assert!(matches!(
        r,
        Err(Error::WrongLength {
            name: "q_target",
            got: 6,
            expected: 7
        })
    ));
    let mut bad = ok;
    bad[3] = f64::NAN;
    let r = cascade_pid(&g, &mut s, &ok, None, &bad, DT, None, &lim, &mut tau);
    assert!(matches!(
        r,
        Err(Error::NonFinite {
            name: "q_measured",
            index: 3
        })
    ));
    let r = cascade_pid(&g, &mut s, &ok, None, &ok, 0.0, None, &lim, &mut tau);
    assert!(matches!(r, Err(Error::InvalidOption { .. })));
    let r = cascade_pid(
        &CascadePidGains::uniform(3, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        &mut s,
        &ok,
        None,
        &ok,
        DT,
        None,
        &lim,
        &mut tau,
    );
    assert!(matches!(r, Err(Error::WrongLength { .. })));
    assert_eq!(s, before);
    let mut torn = s.clone();
    torn.deriv_vel.pop();
    assert!(matches!(
        cascade_pid(&g, &mut torn, &ok, None, &ok, DT, None, &lim, &mut tau),
        Err(Error::InvalidState(_))
    ));
    // Gains validation.
    g.validate().unwrap();
    let mut bad_gains = g.clone();
    bad_gains.k_f[2] = 1.0;
    assert!(matches!(
        bad_gains.validate(),
        Err(Error::InvalidOption { .. })
    ));
}

/// Simulates J·q̈ = τ + τ_d − b·q̇ with semi-implicit Euler at dt, the controller at every step.
fn simulate(
    g: &CascadePidGains,
    inertia: f64,
    damping: f64,
    disturbance: f64,
    target: f64,
    seconds: f64,
) -> (f64, f64, f64) {
    let mut s = CascadePidState::new(1);
    let (mut q, mut qd) = (0.0, 0.0);
    s.reset(&[q]).unwrap();
    let mut max_abs_tau: f64 = 0.0;
    for _ in 0..(seconds / DT) as usize {
        let tau = step(g, &mut s, target, q, 39.0);
        assert!(tau.is_finite() && q.is_finite());
        max_abs_tau = max_abs_tau.max(tau.abs());
        qd += DT * (tau + disturbance - damping * qd) / inertia;
        q += DT * qd;
    }
    (q, qd, max_abs_tau)
}

#[test]
fn closed_loop_reaches_the_setpoint_despite_a_constant_disturbance() {
    // A J1-like joint: J = 0.5 kg·m², b = 0.5 N·m·s/rad, a constant −8 N·m (gravity-like) disturbance.
    let g = CascadePidGains::uniform(1, 20.0, 0.0, 0.0, 40.0, 200.0, 0.0, 0.9, 0.1, 0.5);
    let (q, qd, peak) = simulate(&g, 0.5, 0.5, -8.0, 1.0, 5.0);
    assert!((q - 1.0).abs() < 1e-6, "steady-state error {}", q - 1.0);
    assert!(qd.abs() < 1e-5, "still moving: {qd}");
    assert!(peak <= 39.0);
    // Without the integral, the disturbance leaves an error (what the integral is there for):
    // at rest τ = 8 = kp_vel·kp_pos·e → e = 8 / 800.
    let g = CascadePidGains::uniform(1, 20.0, 0.0, 0.0, 40.0, 0.0, 0.0, 0.9, 0.1, 0.5);
    let (q, _, _) = simulate(&g, 0.5, 0.5, -8.0, 1.0, 5.0);
    assert!(
        (1.0 - q - 8.0 / 800.0).abs() < 1e-6,
        "P-only error {}",
        1.0 - q
    );
    // The environment's Gen3 gains on a wrist-like joint (J_eff = 0.05 kg·m² with armature, gravity
    // fed forward as the environment does): within 3 mrad after 1 s; the integrals' small overshoot
    // then creeps back, slowly (the velocity loop's PI zero is at ki_vel / kp_vel = 0.33 rad/s).
    let g = CascadePidGains::gen3_500hz();
    let wrist = CascadePidGains::uniform(
        1,
        g.kp_pos[6],
        g.ki_pos[6],
        g.kd_pos[6],
        g.kp_vel[6],
        g.ki_vel[6],
        g.kd_vel[6],
        g.k_f[6],
        g.integral_limit_pos[6],
        g.integral_limit_vel[6],
    );
    let error_after = |seconds| 0.5 - simulate(&wrist, 0.05, 0.1, 0.0, 0.5, seconds).0;
    let (early, late) = (error_after(1.0), error_after(20.0));
    assert!(
        early.abs() < 3e-3 && late.abs() < 0.2 * early.abs(),
        "wrist errors {early} after 1 s, {late} after 20 s"
    );
}

#[test]
fn controller_allocates_nothing() {
    let g = CascadePidGains::gen3_500hz();
    let mut s = CascadePidState::new(NQ);
    let mut tau = [0.0; NQ];
    let lim = [39.0, 39.0, 39.0, 39.0, 9.0, 9.0, 9.0];
    let before = ALLOCS.with(|c| c.get());
    for k in 0..1_000 {
        let q = [0.001 * k as f64; NQ];
        cascade_pid(
            &g,
            &mut s,
            &[0.5; NQ],
            Some(&[0.0; NQ]),
            &q,
            DT,
            Some(&[1.0; NQ]),
            &lim,
            &mut tau,
        )
        .unwrap();
    }
    s.reset(&[0.0; NQ]).unwrap();
    assert_eq!(ALLOCS.with(|c| c.get()) - before, 0);
}

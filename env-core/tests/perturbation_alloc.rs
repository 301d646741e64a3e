//! With every perturbation on (preset "harsh"), `Env::step` still allocates nothing after `reset`:
//! the delay lines and the delivered observation are sized at reset. Proven with a counting global
//! allocator (its own test binary, as `env_alloc.rs`).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use env_core::env::{Env, EnvConfig, ResetOptions, ACTION_SIZE};
use env_core::task::TaskVariant;

/// Counts allocations (and reallocations) per thread, so tests running in parallel do not interfere.
struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn bump() {
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        bump();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        bump();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        bump();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn perturbed_steps_allocate_nothing() {
    for task in [
        TaskVariant::Trace,
        TaskVariant::Assembly,
        TaskVariant::Secure,
    ] {
        // Frequent pushes and jerks, so that pulses start and end within the run.
        let json = r#"{"perturbation": {"preset": "harsh", "tube_impulse_rate": 5.0,
            "hand_jerk_rate": 5.0}}"#;
        let mut env = Env::new(EnvConfig::from_overrides(task, json).unwrap()).unwrap();
        env.reset(7, ResetOptions::default()).unwrap();
        let mut action = [0.0f32; ACTION_SIZE];
        action[7] = 1.0; // the main gripper stays closed
        let mut steps = 0;
        let before = ALLOCATIONS.with(Cell::get);
        for k in 0..300 {
            action[k % 7] = if k % 2 == 0 { 0.05 } else { -0.05 };
            let r = env.step(&action).unwrap();
            steps += 1;
            if r.terminated || r.truncated {
                break;
            }
        }
        let allocations = ALLOCATIONS.with(Cell::get) - before;
        assert_eq!(
            allocations, 0,
            "{task:?}: {allocations} allocations in {steps} steps"
        );
        assert!(steps > 10, "{task:?}: only {steps} steps");
    }
}

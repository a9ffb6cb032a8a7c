//! A run allocates nothing per integration step: counted with a counting global allocator.

// A global allocator is an unsafe trait; this test binary forwards to the system allocator.
#![allow(unsafe_code)]

mod common;

use design::{RunInput, Simulator, SimulatorConfig};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    // Const-initialised: reading it never allocates, so the allocator may use it.
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: every call is forwarded to the system allocator unchanged; the counter is a
// thread-local cell that needs no allocation.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: forwarded with the caller's layout.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded with the caller's pointer and layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: forwarded with the caller's pointer, layout and size.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_during<T>(f: impl FnOnce() -> T) -> (T, u64) {
    let before = ALLOCATIONS.with(Cell::get);
    let value = f();
    (value, ALLOCATIONS.with(Cell::get) - before)
}

/// Two runs with the same output grid size and far more steps in one: the same number of
/// allocations (the output, the integrator's work vectors once per run, the stop-time list),
/// so nothing is allocated per step.
#[test]
fn a_run_allocates_nothing_per_step() {
    let state = common::state_model(common::VALVE_CYLINDER);
    let solvers = [
        ("dopri5", solve::Solver::Dopri5, None),
        ("dopri5 fused", solve::Solver::Dopri5, Some(0)),
        ("stiff", solve::Solver::Stiff, None),
        ("rk4", solve::Solver::Rk4 { dt: 1e-5 }, None),
    ];
    for (name, solver, fuse_after) in solvers {
        let config = SimulatorConfig {
            fuse_after,
            ..SimulatorConfig::default()
        };
        let simulator = Simulator::new(&state, &config).expect("compiles");
        // Both spans cover both spool-ramp corners (10 and 60 ms), so both land on two stops.
        let short = RunInput::new(0.08).with_points(41).with_solver(solver);
        let long = RunInput::new(0.8).with_points(41).with_solver(solver);
        // The first run fills the simulator's buffer pool (and compiles fused stages).
        simulator.run(&long).expect("runs");
        let (a, n_short) = allocations_during(|| simulator.run(&short).expect("runs"));
        let (b, n_long) = allocations_during(|| simulator.run(&long).expect("runs"));
        let (steps_short, steps_long) = (a.stats().steps_attempted(), b.stats().steps_attempted());
        assert!(
            steps_long > 2 * steps_short,
            "{name}: {steps_short} and {steps_long} steps"
        );
        assert_eq!(
            n_short, n_long,
            "{name}: {n_short} allocations in {steps_short} steps, {n_long} in {steps_long}"
        );
        // Bounded per run: the output (one flat buffer, the column names and units), the
        // integrator's work vectors once, the stop-time list.
        assert!(n_long < 60, "{name}: {n_long} allocations per run");
        println!("{name}: {n_long} allocations per run ({steps_short} / {steps_long} steps)");
    }
}

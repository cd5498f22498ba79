//! No heap allocation per policy step after construction: a counting global
//! allocator (per thread, so the test harness's own threads do not count)
//! around 100 policy steps of the arm and of the mobile manipulator.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use mjcontrol::config::ControllerConfig;
use mjcontrol::sim::MjSim;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: defers every call to the system allocator; the counter is a
// const-initialised thread-local Cell, which itself never allocates.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        // SAFETY: same contract as our caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as our caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        // SAFETY: same contract as our caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.with(Cell::get)
}

const ASSETS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets");

/// Allocations during 100 policy steps (after one warm-up step).
fn count_policy_steps(model: &str, config: &str, action: &[f64]) -> u64 {
    let mut sim = MjSim::from_xml_path(format!("{ASSETS}/{model}")).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    sim.forward().unwrap();
    let config = ControllerConfig::from_path(format!("{ASSETS}/configs/{config}")).unwrap();
    let mut control = config.build_loop(&sim, None).unwrap();
    control.policy_step(&mut sim, action).unwrap();
    let before = allocations();
    for k in 0..100 {
        // A different action each step, so every code path of set_goal runs.
        let scale = (k as f64 * 0.1).sin();
        let action: [f64; 10] =
            std::array::from_fn(|i| action.get(i).copied().unwrap_or(0.0) * scale);
        control
            .policy_step(&mut sim, &action[..control.action_dim()])
            .unwrap();
    }
    let counted = allocations() - before;
    assert!((sim.time() - 101.0 * 0.05).abs() < 1e-9);
    counted
}

#[test]
fn policy_steps_do_not_allocate() {
    // The counter sees this thread's allocations: check it works.
    let before = allocations();
    let v = vec![1u8; 16];
    assert_eq!(allocations() - before, 1);
    drop(v);

    let arm = count_policy_steps(
        "arm7.xml",
        "arm.json",
        &[0.3, -0.2, 0.1, 0.4, -0.5, 0.2, 0.1],
    );
    assert_eq!(arm, 0, "allocations in 100 arm policy steps");
    let manipulator = count_policy_steps(
        "mobile_manipulator.xml",
        "mobile_manipulator.json",
        &[0.3, -0.2, 0.1, 0.4, -0.5, 0.2, 0.1, 0.5, -0.2, 0.3],
    );
    assert_eq!(
        manipulator, 0,
        "allocations in 100 mobile manipulator policy steps"
    );
}

#[test]
fn replay_into_a_trace_does_not_allocate() {
    use mjcontrol::replay::Replay;
    use mjcontrol::trace::TraceWriter;
    let mut sim = MjSim::from_xml_path(format!("{ASSETS}/mobile_manipulator.xml")).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    sim.forward().unwrap();
    let config =
        ControllerConfig::from_path(format!("{ASSETS}/configs/mobile_manipulator.json")).unwrap();
    let mut control = config.build_loop(&sim, None).unwrap();
    let actions: Vec<[f64; 10]> = (0..100)
        .map(|k| std::array::from_fn(|i| ((k + i) as f64 * 0.1).sin() * 0.5))
        .collect();
    let path = std::env::temp_dir().join(format!("mjcontrol-alloc-{}.csv", std::process::id()));
    let mut replay = Replay::new(&sim, &mut control).unwrap();
    let mut trace = TraceWriter::create(&path, &sim, replay.cmd_dofs()).unwrap();
    replay
        .run(&mut sim, &actions[..1], |r| trace.record(r))
        .unwrap();
    let before = allocations();
    replay
        .run(&mut sim, &actions[1..], |r| trace.record(r))
        .unwrap();
    assert_eq!(allocations() - before, 0);
    trace.finish().unwrap();
    std::fs::remove_file(path).unwrap();
}

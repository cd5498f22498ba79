//! Per-substep controller time, in the protocol of
//! `bench/compare_robosuite.py`: `set_goal` on the first of every policy
//! step's substeps, the controls computed on each, the physics stepped in
//! between (timed apart). Prints medians over policy steps.
//!
//!     cargo run --release --example controller_timing
//!
//! times the JointVelocityController on arm7 with robosuite's shipped
//! joint_velocity.json (2000 policy steps of 25 substeps, the arm back at
//! home every 40), and
//!
//!     cargo run --release --example controller_timing -- \
//!         --model M.xml --config C.json --actions A.csv [--keyframe K] [--trace T]
//!
//! times the whole loop that config builds on that model (every part, the
//! mode entry of HYBRID_MOBILE_BASE), over the actions file as one episode
//! from the keyframe (or the model's defaults), three times:
//!
//! - `controller_ns_per_substep`: the parts' `set_goal` (on the first
//!   substep), `compute`, the clip into the actuators' ctrlrange and the
//!   write into `data.ctrl`: what `ControlLoop` does between MuJoCo's
//!   steps, done here part by part through the public `Controller` trait,
//!   the bare `mj_step1` / `mj_step2` around it timed apart
//!   (`physics_ns_per_substep`);
//! - `loop_ns_per_substep`: `ControlLoop::policy_step` itself, whole, over
//!   the same actions; the run checks that it ends in the very state (bit
//!   for bit) of the part-by-part run, so the two did the same work;
//! - `replay_ns_per_substep`: `mjcontrol replay`'s own work past its
//!   start, `replay::run_traced` (the loop, every substep's row written
//!   to a trace file: `--trace T`, default in the temporary directory),
//!   whole, per substep;
//! - `part_<name>_ns_per_substep`: each part's `compute` alone, and
//!   `set_goal_ns_per_policy_step`: all the parts' `set_goal`s;
//! - `allocations_per_policy_step`: heap allocations (a counting global
//!   allocator) during the policy steps of both ways, per policy step.
//!
//! A composite that computes its parts' goals (WHOLE_BODY_IK) cannot be
//! run part by part through the public API (the composite's `set_goals` is
//! the loop's own), so for one `controller_ns_per_substep` is
//! `ControlLoop::policy_step` whole less the bare physics of the very same
//! substeps (`mj_step1`, the controls the loop wrote, `mj_step2`, replayed
//! from the same start and checked to end in the same state): the median
//! of the one less the median of the other; no `part_` lines.

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use mjcontrol::config::ControllerConfig;
use mjcontrol::controllers::{Controller, GoalUpdateMode};
use mjcontrol::controllers::{JointVelocityConfig, JointVelocityController};
use mjcontrol::sim::MjSim;
use mjcontrol::ControlLoop;

const JOINTS: [&str; 7] = [
    "joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "joint7",
];
const POLICY_STEPS: usize = 2000;
const SUBSTEPS: usize = 25;
/// Policy steps per episode (2 s), after which the arm restarts at home.
const EPISODE: usize = 40;
/// Passes over the actions file, in the config mode (each way; the parts
/// alone: one pass each).
const PASSES: usize = 3;

/// Counts allocations, to show the timed steps make none.
struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

// SAFETY: defers every call to the system allocator; the counter is an
// atomic, which never allocates.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as our caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as our caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as our caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The trace replaces an earlier run's.
const REPLACE: mjcontrol::replay::TraceOptions<'static> = mjcontrol::replay::TraceOptions {
    existing: mjcontrol::files::Existing::ReplaceFile,
    stop: None,
};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// What an empty timed region costs, to subtract.
fn timer_overhead() -> f64 {
    let timer: Vec<f64> = (0..10_000)
        .map(|_| {
            let t = Instant::now();
            t.elapsed().as_nanos() as f64
        })
        .collect();
    median(timer)
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.is_empty() {
        return arm7();
    }
    config_loop(&Args::parse(&args)?)
}

fn arm7() -> Result<()> {
    let mut sim = MjSim::from_xml_path(mjcontrol::asset("arm7.xml"))?;
    let mut arm =
        JointVelocityController::new(&sim, &JOINTS, JointVelocityConfig::robosuite_default_json())?;
    let actuators = arm.actuators().to_vec();
    let timer = timer_overhead();

    let mut controller_ns = Vec::with_capacity(POLICY_STEPS);
    let mut physics_ns = Vec::with_capacity(POLICY_STEPS);
    let mut ctrl = [0.0; 7];
    for k in 0..POLICY_STEPS {
        if k % EPISODE == 0 {
            sim.reset_to_keyframe("home")?;
            sim.forward()?;
            arm.reset(&sim)?;
        }
        let action: [f64; 7] = std::array::from_fn(|i| 0.9 * (0.7 * k as f64 + i as f64).sin());
        let (mut controller, mut physics) = (0.0, 0.0);
        for s in 0..SUBSTEPS {
            let t = Instant::now();
            sim.step1()?;
            physics += t.elapsed().as_nanos() as f64;
            let t = Instant::now();
            if s == 0 {
                arm.set_goal(&sim, &action)?;
            }
            ctrl.copy_from_slice(arm.run_controller(&sim)?);
            controller += t.elapsed().as_nanos() as f64 - timer;
            sim.write_ctrl(&actuators, &ctrl)?;
            let t = Instant::now();
            sim.step2()?;
            physics += t.elapsed().as_nanos() as f64;
        }
        controller_ns.push(controller / SUBSTEPS as f64);
        physics_ns.push((physics - 2.0 * SUBSTEPS as f64 * timer) / SUBSTEPS as f64);
    }
    println!("controller_ns_per_substep {:.1}", median(controller_ns));
    println!("physics_ns_per_substep {:.1}", median(physics_ns));
    println!("timer_overhead_ns {timer:.1}");
    Ok(())
}

/// The command line of the config mode.
struct Args {
    model: PathBuf,
    config: PathBuf,
    actions: PathBuf,
    keyframe: Option<String>,
    trace: PathBuf,
    /// The trace is ours to remove (no `--trace`).
    temporary_trace: bool,
}

impl Args {
    fn parse(args: &[String]) -> Result<Args> {
        let (mut model, mut config, mut actions, mut keyframe, mut trace) =
            (None, None, None, None, None);
        let mut it = args.iter();
        while let Some(flag) = it.next() {
            let value = it.next().with_context(|| format!("{flag} needs a value"))?;
            match flag.as_str() {
                "--model" => model = Some(PathBuf::from(value)),
                "--config" => config = Some(PathBuf::from(value)),
                "--actions" => actions = Some(PathBuf::from(value)),
                "--keyframe" => keyframe = Some(value.clone()),
                "--trace" => trace = Some(PathBuf::from(value)),
                _ => bail!(
                    "unknown option {flag}: use --model M --config C --actions A [--keyframe K]"
                ),
            }
        }
        Ok(Args {
            model: model.context("--model is required")?,
            config: config.context("--config is required")?,
            actions: actions.context("--actions is required")?,
            keyframe,
            temporary_trace: trace.is_none(),
            trace: trace.unwrap_or_else(|| {
                std::env::temp_dir().join(format!("controller_timing-{}.csv", std::process::id()))
            }),
        })
    }
}

/// Back to the start state of every pass, the controllers reset on it.
fn restart(sim: &mut MjSim, control: &mut ControlLoop, keyframe: Option<&str>) -> Result<()> {
    match keyframe {
        Some(key) => sim.reset_to_keyframe(key)?,
        None => sim.reset()?,
    }
    sim.forward()?;
    control.reset(sim)?;
    Ok(())
}

/// One part as the loop drives it: its controls and their ranges.
struct Out {
    offset: usize,
    actuators: Vec<usize>,
    ranges: Vec<(f64, f64)>,
    ctrl: Vec<f64>,
}

/// Timings of one part-by-part pass, per policy step.
#[derive(Default)]
struct Pass {
    controller_ns: Vec<f64>,
    physics_ns: Vec<f64>,
    set_goal_ns: Vec<f64>,
    /// Per part, each part's compute alone (a pass of its own).
    part_ns: Vec<Vec<f64>>,
    /// Heap allocations during the policy steps (not counting the
    /// timings' own vectors).
    allocations: u64,
}

/// `ControlLoop`'s work between the steps, one part after the other: the
/// goals on substep 0 (and the mode entry), each part's controls computed
/// and clipped, then all written into `data.ctrl`.
struct ByParts<'a> {
    control: &'a mut ControlLoop,
    outs: Vec<Out>,
    mode_entry: bool,
    timer: f64,
}

impl ByParts<'_> {
    fn set_goals(&mut self, sim: &MjSim, action: &[f64]) -> Result<()> {
        let mode = match (self.mode_entry, action.last()) {
            (true, Some(&m)) if m > 0.0 => Some(GoalUpdateMode::Desired),
            (true, _) => Some(GoalUpdateMode::Achieved),
            (false, _) => None,
        };
        for (part, out) in self.control.parts_mut().iter_mut().zip(&self.outs) {
            let controller = part.controller_mut();
            if let Some(mode) = mode {
                controller.set_goal_update_mode(mode);
            }
            let dim = controller.control_dim();
            controller.set_goal(sim, &action[out.offset..out.offset + dim])?;
        }
        Ok(())
    }

    /// Part `i`'s controls, clipped.
    fn compute(&mut self, sim: &MjSim, i: usize) -> Result<()> {
        let out = &mut self.outs[i];
        self.control.parts_mut()[i]
            .controller_mut()
            .compute(sim, &mut out.ctrl)?;
        for (c, &(lo, hi)) in out.ctrl.iter_mut().zip(&out.ranges) {
            *c = c.max(lo).min(hi); // numpy's clip, as the loop
            if !c.is_finite() {
                bail!("a non-finite control");
            }
        }
        Ok(())
    }

    fn write(&self, sim: &mut MjSim) {
        let ctrl = sim.ctrl_mut();
        for out in &self.outs {
            for (&a, &c) in out.actuators.iter().zip(&out.ctrl) {
                ctrl[a] = c;
            }
        }
    }

    /// One pass over `actions`; `part` times that part's compute alone
    /// instead of the whole.
    fn pass(&mut self, sim: &mut MjSim, actions: &[Vec<f64>], part: Option<usize>) -> Result<Pass> {
        let substeps = self.control.substeps() as f64;
        let mut pass = Pass::default();
        let mut part_ns = Vec::new();
        for action in actions {
            let (mut controller, mut physics, mut one, mut set_goal) = (0.0, 0.0, 0.0, 0.0);
            let allocations = ALLOCATIONS.load(Ordering::Relaxed);
            for s in 0..self.control.substeps() {
                let t = Instant::now();
                sim.step1()?;
                physics += t.elapsed().as_nanos() as f64 - self.timer;
                let t = Instant::now();
                if s == 0 {
                    self.set_goals(sim, action)?;
                    set_goal = t.elapsed().as_nanos() as f64 - self.timer;
                }
                for i in 0..self.outs.len() {
                    if part == Some(i) {
                        let t = Instant::now();
                        self.compute(sim, i)?;
                        one += t.elapsed().as_nanos() as f64 - self.timer;
                    } else {
                        self.compute(sim, i)?;
                    }
                }
                self.write(sim);
                controller += t.elapsed().as_nanos() as f64 - self.timer;
                let t = Instant::now();
                sim.step2()?;
                physics += t.elapsed().as_nanos() as f64 - self.timer;
            }
            pass.allocations += ALLOCATIONS.load(Ordering::Relaxed) - allocations;
            pass.set_goal_ns.push(set_goal);
            pass.controller_ns.push(controller / substeps);
            pass.physics_ns.push(physics / substeps);
            part_ns.push(one / substeps);
        }
        if part.is_some() {
            pass.part_ns.push(part_ns);
        }
        Ok(pass)
    }
}

/// A loop whose composite computes goals: the loop whole, and the physics
/// of the same substeps alone (see the module's docs).
fn composite_loop(
    args: &Args,
    mut sim: MjSim,
    mut control: ControlLoop,
    actions: &[Vec<f64>],
) -> Result<()> {
    let keyframe = args.keyframe.as_deref();
    let substeps = control.substeps();
    let timer = timer_overhead();
    let (mut physics_ns, mut loop_ns, mut replay_ns) = (Vec::new(), Vec::new(), Vec::new());
    let mut allocations = 0;
    let nu = sim.ctrl_mut().len();
    let mut ctrls = vec![0.0; actions.len() * substeps * nu];
    for _ in 0..PASSES {
        // The loop, whole, timed; then once more untimed recording the controls.
        restart(&mut sim, &mut control, keyframe)?;
        let mut loop_pass = Vec::new();
        for action in actions {
            let before = ALLOCATIONS.load(Ordering::Relaxed);
            let t = Instant::now();
            control.policy_step(&mut sim, action)?;
            let ns = t.elapsed().as_nanos() as f64 - timer;
            allocations += ALLOCATIONS.load(Ordering::Relaxed) - before;
            loop_pass.push(ns / substeps as f64);
        }
        let end = sim.qpos().to_vec();
        restart(&mut sim, &mut control, keyframe)?;
        for (k, action) in actions.iter().enumerate() {
            control.policy_step_with(
                &mut sim,
                action,
                |_, _| Ok(()),
                |at, sim, _| {
                    let row = (k * substeps + at.substep) * nu;
                    ctrls[row..row + nu].copy_from_slice(sim.ctrl());
                },
            )?;
        }
        // The same substeps' physics alone.
        restart(&mut sim, &mut control, keyframe)?;
        let mut physics_pass = Vec::new();
        for k in 0..actions.len() {
            let mut physics = 0.0;
            for s in 0..substeps {
                let t = Instant::now();
                sim.step1()?;
                physics += t.elapsed().as_nanos() as f64 - timer;
                let row = (k * substeps + s) * nu;
                sim.ctrl_mut().copy_from_slice(&ctrls[row..row + nu]);
                let t = Instant::now();
                sim.step2()?;
                physics += t.elapsed().as_nanos() as f64 - timer;
            }
            physics_pass.push(physics / substeps as f64);
        }
        if sim.qpos() != end.as_slice() {
            bail!("the physics replayed alone ended in another state than the loop's");
        }
        loop_ns.extend(loop_pass);
        physics_ns.extend(physics_pass);
        restart(&mut sim, &mut control, keyframe)?;
        let t = Instant::now();
        mjcontrol::replay::run_traced(&mut sim, &mut control, actions, &args.trace, REPLACE)?;
        replay_ns.push(t.elapsed().as_nanos() as f64 / (actions.len() * substeps) as f64);
    }
    println!(
        "{}: {} parts ({}; composite {}, the loop whole less the same substeps' physics), {} policy steps x {substeps} substeps, {PASSES} passes",
        args.model.display(),
        control.parts().len(),
        control.parts().iter().map(|p| p.name()).collect::<Vec<_>>().join(", "),
        control.composite().type_name(),
        actions.len()
    );
    // The difference of the two medians: a policy step's own difference
    // pairs two noisy timings (a few us either way beside GR1's 200 us of
    // physics), each median is steady.
    let (loop_median, physics_median) = (median(loop_ns), median(physics_ns));
    println!(
        "controller_ns_per_substep {:.1}",
        loop_median - physics_median
    );
    println!("physics_ns_per_substep {physics_median:.1}");
    println!("loop_ns_per_substep {loop_median:.1}");
    println!("replay_ns_per_substep {:.1}", median(replay_ns));
    if args.temporary_trace {
        std::fs::remove_file(&args.trace)?;
    }
    let steps = (PASSES * actions.len()) as f64;
    println!("allocations_per_policy_step {}", allocations as f64 / steps);
    println!("timer_overhead_ns {timer:.1}");
    Ok(())
}

fn config_loop(args: &Args) -> Result<()> {
    let mut sim = MjSim::from_xml_path(&args.model)?;
    let keyframe = args.keyframe.as_deref();
    match keyframe {
        Some(key) => sim.reset_to_keyframe(key)?,
        None => sim.reset()?,
    }
    sim.forward()?;
    let config = ControllerConfig::from_path(&args.config)?;
    let mut control = config.build_loop(&sim, None)?;
    let actions = mjcontrol::files::read_actions(&args.actions, control.action_dim())?;
    if control.composite().driven_parts() > 0 || control.composite().lead_dim() > 0 {
        return composite_loop(args, sim, control, &actions);
    }
    let mut outs = Vec::new();
    for part in control.parts() {
        let actuators = part.controller().actuators().to_vec();
        let ranges = actuators
            .iter()
            .map(|&a| {
                Ok(sim
                    .model()
                    .actuator_ctrlrange(a)?
                    .unwrap_or((f64::NEG_INFINITY, f64::INFINITY)))
            })
            .collect::<Result<Vec<_>>>()?;
        outs.push(Out {
            offset: part.action_offset(),
            ctrl: vec![0.0; actuators.len()],
            actuators,
            ranges,
        });
    }
    let dims: usize = control
        .parts()
        .iter()
        .map(|p| p.controller().control_dim())
        .sum();
    let mode_entry = control.action_dim() > dims;
    let names: Vec<String> = control
        .parts()
        .iter()
        .map(|p| p.name().to_owned())
        .collect();
    let substeps = control.substeps();
    let timer = timer_overhead();

    let (mut controller_ns, mut physics_ns, mut set_goal_ns, mut loop_ns) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut part_ns = vec![Vec::new(); names.len()];
    let mut allocations = 0;
    let mut replay_ns = Vec::new();
    for pass_index in 0..PASSES {
        // Part by part, the pieces timed.
        restart(&mut sim, &mut control, keyframe)?;
        let mut by_parts = ByParts {
            control: &mut control,
            outs,
            mode_entry,
            timer,
        };
        let pass = by_parts.pass(&mut sim, &actions, None)?;
        let end = sim.qpos().to_vec();
        controller_ns.extend(pass.controller_ns);
        physics_ns.extend(pass.physics_ns);
        set_goal_ns.extend(pass.set_goal_ns);
        allocations += pass.allocations;
        // Each part's compute alone, on the first pass.
        for (i, ns) in part_ns.iter_mut().enumerate().filter(|_| pass_index == 0) {
            restart(&mut sim, by_parts.control, keyframe)?;
            ns.extend(by_parts.pass(&mut sim, &actions, Some(i))?.part_ns.concat());
        }
        outs = by_parts.outs;
        // The loop itself, whole.
        restart(&mut sim, &mut control, keyframe)?;
        for action in &actions {
            let before = ALLOCATIONS.load(Ordering::Relaxed);
            let t = Instant::now();
            control.policy_step(&mut sim, action)?;
            let ns = t.elapsed().as_nanos() as f64 - timer;
            allocations += ALLOCATIONS.load(Ordering::Relaxed) - before;
            loop_ns.push(ns / substeps as f64);
        }
        if sim.qpos() != end.as_slice() {
            bail!("ControlLoop::policy_step and the part-by-part run ended in different states");
        }
        // What `mjcontrol replay` runs once started: the loop, traced.
        restart(&mut sim, &mut control, keyframe)?;
        let t = Instant::now();
        mjcontrol::replay::run_traced(&mut sim, &mut control, &actions, &args.trace, REPLACE)?;
        replay_ns.push(t.elapsed().as_nanos() as f64 / (actions.len() * substeps) as f64);
    }
    println!(
        "{}: {} parts ({}), {} policy steps x {substeps} substeps, {PASSES} passes",
        args.model.display(),
        names.len(),
        names.join(", "),
        actions.len()
    );
    println!("controller_ns_per_substep {:.1}", median(controller_ns));
    println!("physics_ns_per_substep {:.1}", median(physics_ns));
    println!("loop_ns_per_substep {:.1}", median(loop_ns));
    println!("replay_ns_per_substep {:.1}", median(replay_ns));
    println!("set_goal_ns_per_policy_step {:.1}", median(set_goal_ns));
    for (name, ns) in names.iter().zip(part_ns) {
        println!("part_{name}_ns_per_substep {:.1}", median(ns));
    }
    if args.temporary_trace {
        std::fs::remove_file(&args.trace)?;
    }
    let steps = (2 * PASSES * actions.len()) as f64;
    println!("allocations_per_policy_step {}", allocations as f64 / steps);
    println!("timer_overhead_ns {timer:.1}");
    Ok(())
}

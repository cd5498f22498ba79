//! What the control loop costs beside the physics, measured side by side.
//!
//!     cargo bench --bench loop_overhead [-- NAME]
//!
//! Per model (arm7, arm7 in the tabletop scene, mobile base, mobile
//! manipulator): one `ControlLoop` policy step, then the same substeps as
//! bare `mj_step1` + ctrl copy + `mj_step2` on a second sim, following the
//! identical trajectory (the bare sim replays the ctrl the loop wrote). The two are timed alternately, in
//! ABBA order, many thousands of times, so that clock drift and neighbours
//! on the machine hit both alike, and the two sims swap parts every episode,
//! so that where each sits in memory cancels out too. Run apart (as in the
//! criterion bench `controllers`) the difference drowns in about 1% of noise;
//! two fixed sims replaying the same ctrl already differ by up to 0.5%.
//!
//! Overhead = the median over rounds of loop time / bare time - 1, in each
//! of 15 fresh processes (where code, data and libmujoco land in memory,
//! which changes from process to process, moves it by tens of ns per
//! substep); shown is the median over the processes, the middle half of
//! them and all of them. The last line times the bare stepping against
//! itself: what the method reads when there is no difference.

use std::hint::black_box;
use std::time::Instant;

use mjcontrol::config::ControllerConfig;
use mjcontrol::sim::MjSim;
use mjcontrol::ControlLoop;

mod common;
use common::{restart, sim, ASSETS};

/// Policy steps per episode; both sims restart every 2 s of simulated time.
const EPISODE: usize = 40;
/// Timed rounds (one policy step each way) per process.
const ROUNDS: usize = 6_000;

/// A sim with its own control loop: each episode it plays either part.
struct Rig {
    sim: MjSim,
    control: ControlLoop,
}

impl Rig {
    fn new(model: &str, config: &ControllerConfig) -> Rig {
        let sim = sim(model);
        let control = config.build_loop(&sim, None).unwrap();
        Rig { sim, control }
    }
}

/// Two rigs that swap parts every episode (controlled, bare), so that
/// whatever differs between two sims in memory cancels out.
struct Pair {
    rigs: [Rig; 2],
    recorded: Vec<f64>,
    per_step: usize,
    action: Vec<f64>,
    /// Both parts bare: what the method reads when there is no difference.
    null_test: bool,
}

impl Pair {
    fn new(model: &str, config: &str, action: &[f64], null_test: bool) -> Pair {
        let config = ControllerConfig::from_path(format!("{ASSETS}/configs/{config}")).unwrap();
        let mut rigs = [Rig::new(model, &config), Rig::new(model, &config)];
        let mut recorded = Vec::new();
        for _ in 0..EPISODE {
            let Rig { sim, control } = &mut rigs[0];
            control
                .policy_step_observed(sim, action, |_, sim, _| {
                    recorded.extend_from_slice(sim.ctrl())
                })
                .unwrap();
        }
        rigs[1].sim.step_open_loop(&recorded).unwrap();
        assert_eq!(rigs[0].sim.qpos(), rigs[1].sim.qpos(), "same trajectory");
        let per_step = rigs[0].control.substeps() * rigs[0].sim.model().nu();
        Pair {
            rigs,
            recorded,
            per_step,
            action: action.to_vec(),
            null_test,
        }
    }

    /// Nanoseconds of policy step `k` of episode `e` through the loop.
    fn time_loop(&mut self, e: usize, k: usize) -> f64 {
        let Rig { sim, control } = &mut self.rigs[e % 2];
        if k == 0 {
            restart(sim);
            control.reset(sim).unwrap();
        }
        if self.null_test {
            return time_open_loop(
                sim,
                &self.recorded[k * self.per_step..(k + 1) * self.per_step],
            );
        }
        let t = Instant::now();
        control.policy_step(sim, black_box(&self.action)).unwrap();
        t.elapsed().as_nanos() as f64
    }

    /// Nanoseconds of the same substeps, bare, on the other rig.
    fn time_bare(&mut self, e: usize, k: usize) -> f64 {
        let sim = &mut self.rigs[(e + 1) % 2].sim;
        if k == 0 {
            restart(sim);
        }
        time_open_loop(
            sim,
            &self.recorded[k * self.per_step..(k + 1) * self.per_step],
        )
    }
}

/// Nanoseconds of stepping `sim` bare through `ctrl`.
fn time_open_loop(sim: &mut MjSim, ctrl: &[f64]) -> f64 {
    let t = Instant::now();
    sim.step_open_loop(black_box(ctrl)).unwrap();
    t.elapsed().as_nanos() as f64
}

/// One case of the bench: a model, its config and the action held.
struct Case {
    name: &'static str,
    model: &'static str,
    config: &'static str,
    action: &'static [f64],
    /// Both parts bare: what the method reads when there is no difference.
    null_test: bool,
}

const ARM: &[f64] = &[0.3, -0.2, 0.1, 0.4, -0.5, 0.2, 0.1];
const BASE: &[f64] = &[0.5, -0.2, 0.3];
const MANIPULATOR: &[f64] = &[0.3, -0.2, 0.1, 0.4, -0.5, 0.2, 0.1, 0.5, -0.2, 0.3];

const CASES: [Case; 5] = [
    Case {
        name: "arm7",
        model: "arm7.xml",
        config: "arm.json",
        action: ARM,
        null_test: false,
    },
    Case {
        name: "arm7_tabletop",
        model: "arm7_tabletop.xml",
        config: "arm.json",
        action: ARM,
        null_test: false,
    },
    Case {
        name: "mobile_base",
        model: "mobile_base.xml",
        config: "base.json",
        action: BASE,
        null_test: false,
    },
    Case {
        name: "mobile_manipulator",
        model: "mobile_manipulator.xml",
        config: "mobile_manipulator.json",
        action: MANIPULATOR,
        null_test: false,
    },
    Case {
        name: "arm7_bare_vs_bare",
        model: "arm7.xml",
        config: "arm.json",
        action: ARM,
        null_test: true,
    },
];

/// Processes per case: where the code, the data and libmujoco land in
/// memory differs from process to process (address-space randomisation and
/// physical pages), and that moves the overhead of one process anywhere
/// between about 0 and 2 % on arm7 (with randomisation off, less), so one
/// process is not enough; the median of 15 moves by about 0.1 % from run
/// to run.
const PROCESSES: usize = 15;
/// Set in the child processes, to the case they measure.
const CHILD: &str = "MJCONTROL_LOOP_OVERHEAD_CASE";

/// Measures one case in this process; prints `physics_ns overhead`.
fn measure(case: &Case) {
    let mut pair = Pair::new(case.model, case.config, case.action, case.null_test);
    let substeps = pair.rigs[0].control.substeps() as f64;
    // Warm up both paths for a few episodes.
    for r in 0..4 * EPISODE {
        pair.time_loop(r / EPISODE, r % EPISODE);
        pair.time_bare(r / EPISODE, r % EPISODE);
    }
    let mut looped = Vec::with_capacity(ROUNDS);
    let mut bare = Vec::with_capacity(ROUNDS);
    for r in 0..ROUNDS {
        let (e, k) = (r / EPISODE, r % EPISODE);
        if r % 2 == 0 {
            looped.push(pair.time_loop(e, k));
            bare.push(pair.time_bare(e, k));
        } else {
            bare.push(pair.time_bare(e, k));
            looped.push(pair.time_loop(e, k));
        }
    }
    // Per round, loop / bare - 1; the median shrugs off the rounds that an
    // interrupt or a neighbour hit.
    let ratios: Vec<f64> = looped.iter().zip(&bare).map(|(l, b)| l / b - 1.0).collect();
    println!("{} {}", median(bare) / substeps, median(ratios));
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Runs `case` in fresh processes and prints the median over them.
fn report(case: &Case) {
    let exe = std::env::current_exe().expect("the bench's own path");
    let mut physics = Vec::new();
    let mut overheads = Vec::new();
    for _ in 0..PROCESSES {
        let out = std::process::Command::new(&exe)
            .env(CHILD, case.name)
            .output()
            .expect("a child process");
        let text = String::from_utf8_lossy(&out.stdout);
        let mut fields = text.split_whitespace().map(|f| f.parse::<f64>());
        match (fields.next(), fields.next()) {
            (Some(Ok(p)), Some(Ok(o))) => {
                physics.push(p);
                overheads.push(o);
            }
            _ => panic!(
                "{}: child failed: {}",
                case.name,
                String::from_utf8_lossy(&out.stderr)
            ),
        }
    }
    let physics = median(physics);
    overheads.sort_by(f64::total_cmp);
    let overhead = overheads[PROCESSES / 2];
    println!(
        "{:<20} physics {:>6.3} us/substep   overhead {:>+6.2}% = {:>5.1} ns/substep   \
         (median of {PROCESSES} processes; middle half {:+.2}% .. {:+.2}%, all {:+.2}% .. {:+.2}%)",
        case.name,
        physics / 1000.0,
        100.0 * overhead,
        overhead * physics,
        100.0 * overheads[PROCESSES / 4],
        100.0 * overheads[PROCESSES - 1 - PROCESSES / 4],
        100.0 * overheads[0],
        100.0 * overheads[PROCESSES - 1],
    );
}

fn main() {
    if let Ok(name) = std::env::var(CHILD) {
        if let Some(case) = CASES.iter().find(|c| c.name == name) {
            measure(case);
        }
        return;
    }
    // `cargo bench --bench loop_overhead -- arm7` runs the cases whose name
    // contains "arm7"; cargo's own options (--bench) are not filters.
    let filter = std::env::args().skip(1).find(|a| !a.starts_with("--"));
    for case in CASES
        .iter()
        .filter(|c| filter.as_ref().is_none_or(|f| c.name.contains(f)))
    {
        report(case);
    }
}

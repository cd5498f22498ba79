//! What the control loop costs beside the physics, measured side by side.
//!
//!     cargo bench --bench loop_overhead
//!
//! Per model (arm7, mobile base, mobile manipulator): one `ControlLoop`
//! policy step, then the same substeps as bare `mj_step1` + ctrl copy +
//! `mj_step2` on a second sim, following the identical trajectory (the bare
//! sim replays the ctrl the loop wrote). The two are timed alternately, in
//! ABBA order, many thousands of times, so that clock drift and neighbours
//! on the machine hit both alike, and the two sims swap parts every episode,
//! so that where each sits in memory cancels out too. Run apart (as in the
//! criterion bench `controllers`) the difference drowns in about 1% of noise;
//! two fixed sims replaying the same ctrl already differ by up to 0.5%.
//!
//! Overhead = the median over rounds of loop time / bare time - 1; the
//! spread shown is that median within each of 20 consecutive blocks of
//! rounds, lowest to highest.

use std::hint::black_box;
use std::time::Instant;

use mjcontrol::config::ControllerConfig;
use mjcontrol::sim::MjSim;
use mjcontrol::ControlLoop;

const ASSETS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets");
/// Policy steps per episode; both sims restart every 2 s of simulated time.
const EPISODE: usize = 40;
/// Timed rounds (one policy step each way) per model.
const ROUNDS: usize = 24_000;
const BLOCKS: usize = 20;

fn restart(sim: &mut MjSim) {
    if sim.nkey() > 0 {
        sim.reset_to_keyframe(0).unwrap();
    } else {
        sim.reset().unwrap();
    }
    sim.forward().unwrap();
}

/// A sim with its own control loop: each episode it plays either part.
struct Rig {
    sim: MjSim,
    control: ControlLoop,
}

impl Rig {
    fn new(model: &str, config: &ControllerConfig) -> Rig {
        let mut sim = MjSim::from_xml_path(format!("{ASSETS}/{model}")).unwrap();
        restart(&mut sim);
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
                .policy_step_observed(sim, action, |_, sim| recorded.extend_from_slice(sim.ctrl()))
                .unwrap();
        }
        rigs[1].sim.step_open_loop(&recorded).unwrap();
        assert_eq!(rigs[0].sim.qpos(), rigs[1].sim.qpos(), "same trajectory");
        let per_step = rigs[0].control.substeps() * rigs[0].sim.nu();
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
            let ctrl = &self.recorded[k * self.per_step..(k + 1) * self.per_step];
            let t = Instant::now();
            sim.step_open_loop(black_box(ctrl)).unwrap();
            return t.elapsed().as_nanos() as f64;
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
        let ctrl = &self.recorded[k * self.per_step..(k + 1) * self.per_step];
        let t = Instant::now();
        sim.step_open_loop(black_box(ctrl)).unwrap();
        t.elapsed().as_nanos() as f64
    }
}

fn measure(name: &str, model: &str, config: &str, action: &[f64], null_test: bool) {
    // `cargo bench --bench loop_overhead -- arm7` runs the names containing
    // "arm7"; cargo's own options (--bench) are not filters.
    let filter = std::env::args().skip(1).find(|a| !a.starts_with("--"));
    if filter.is_some_and(|f| !name.contains(&f)) {
        return;
    }
    let mut pair = Pair::new(model, config, action, null_test);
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
    let mut ratios: Vec<f64> = looped.iter().zip(&bare).map(|(l, b)| l / b - 1.0).collect();
    let block = ROUNDS / BLOCKS;
    let mut blocks: Vec<f64> = ratios.chunks(block).map(|c| median(c.to_vec())).collect();
    blocks.sort_by(f64::total_cmp);
    let overhead = median(std::mem::take(&mut ratios));
    let physics = median(bare) / substeps;
    println!(
        "{name:<20} physics {:>6.3} us/substep   overhead {:>+6.2}% = {:>5.1} ns/substep   \
         (medians of {BLOCKS} blocks: {:+.2}% .. {:+.2}%)",
        physics / 1000.0,
        100.0 * overhead,
        overhead * physics,
        100.0 * blocks[0],
        100.0 * blocks[BLOCKS - 1],
    );
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    measure(
        "arm7",
        "arm7.xml",
        "arm.json",
        &[0.3, -0.2, 0.1, 0.4, -0.5, 0.2, 0.1],
        false,
    );
    measure(
        "mobile_base",
        "mobile_base.xml",
        "base.json",
        &[0.5, -0.2, 0.3],
        false,
    );
    measure(
        "mobile_manipulator",
        "mobile_manipulator.xml",
        "mobile_manipulator.json",
        &[0.3, -0.2, 0.1, 0.4, -0.5, 0.2, 0.1, 0.5, -0.2, 0.3],
        false,
    );
    // The method's resolution: arm7 bare against arm7 bare.
    measure(
        "arm7 bare vs bare",
        "arm7.xml",
        "arm.json",
        &[0.3, -0.2, 0.1, 0.4, -0.5, 0.2, 0.1],
        true,
    );
}

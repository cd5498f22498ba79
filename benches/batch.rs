//! Batch throughput: policy steps per second of a `Batch` against the
//! number of threads, beside the same environments' own loops run one
//! after the other.
//!
//!     cargo bench --bench batch [-- NAME]
//!
//! Per scene (arm7 in the tabletop scene, robosuite's weight; the mobile
//! manipulator): 8 environments, each with its own action, stepped 40
//! policy steps (2 s) per episode and restarted; timed in rounds that
//! alternate the serial loops, the batch on 1 thread and the batch on 2
//! threads, so that the machine's drift hits all alike. Shown: the median
//! over rounds of each, in policy steps per second (all environments
//! together, summed), and the ratios that the budgets name. A
//! fourth pair: the loops built by a factory (`Batch::with_loops`) with an
//! `after_step` hook reading an observation (joint 1's position and
//! velocity, site 0's position) on 1 thread, beside the serial loops
//! reading the same observation after each step.

use std::time::Instant;

use mjcontrol::batch::Batch;
use mjcontrol::config::ControllerConfig;
use mjcontrol::{ControlLoop, MjModel, MjSim};

mod common;
use common::{restart, ASSETS};

const ENVS: usize = 8;
const EPISODE: usize = 40;
const ROUNDS: usize = 15;

struct Scene {
    name: &'static str,
    model: &'static str,
    config: &'static str,
}

/// Environment `i`'s action at policy step `k`.
fn action(i: usize, k: usize, dim: usize) -> Vec<f64> {
    (0..dim)
        .map(|j| 0.6 * ((0.3 * k as f64) + i as f64 + 0.7 * j as f64).sin())
        .collect()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The observation the hooked runs read after each step.
fn observe(sim: &MjSim, out: &mut [f64]) -> mjcontrol::Result<()> {
    out[0] = sim.qpos()[0];
    out[1] = sim.qvel()[0];
    out[2..5].copy_from_slice(sim.site_xpos(0)?.coords.as_slice());
    Ok(())
}

const OBSERVATION: usize = 5;

/// Seconds for one episode of every environment through its own loop,
/// one environment after the other (reading the observation after each
/// step if `observed`).
fn serial(envs: &mut [(MjSim, ControlLoop)], actions: &[Vec<Vec<f64>>], observed: bool) -> f64 {
    for (sim, control) in envs.iter_mut() {
        restart(sim);
        control.reset(sim).unwrap();
    }
    let mut obs = vec![0.0; envs.len() * OBSERVATION];
    let start = Instant::now();
    for (i, (sim, control)) in envs.iter_mut().enumerate() {
        for row in &actions[i] {
            control.policy_step(sim, row).unwrap();
            if observed {
                observe(sim, &mut obs[i * OBSERVATION..(i + 1) * OBSERVATION]).unwrap();
            }
        }
    }
    std::hint::black_box(&obs);
    start.elapsed().as_secs_f64()
}

/// Seconds for one episode of the batch.
fn batched(batch: &mut Batch, rows: &[Vec<f64>]) -> f64 {
    batch.reset().unwrap();
    let start = Instant::now();
    for row in rows {
        batch.step(row).unwrap();
    }
    start.elapsed().as_secs_f64()
}

fn run(scene: &Scene) {
    let model =
        std::sync::Arc::new(MjModel::from_xml_path(format!("{ASSETS}/{}", scene.model)).unwrap());
    let config = ControllerConfig::from_path(format!("{ASSETS}/configs/{}", scene.config)).unwrap();
    let mut envs: Vec<(MjSim, ControlLoop)> = (0..ENVS)
        .map(|_| {
            let mut sim = MjSim::new(model.clone()).unwrap();
            restart(&mut sim);
            let control = config.build_loop(&sim, None).unwrap();
            (sim, control)
        })
        .collect();
    let dim = envs[0].1.action_dim();
    let actions: Vec<Vec<Vec<f64>>> = (0..ENVS)
        .map(|i| (0..EPISODE).map(|k| action(i, k, dim)).collect())
        .collect();
    // The same actions as batch rows: step k holds every environment's.
    let rows: Vec<Vec<f64>> = (0..EPISODE)
        .map(|k| (0..ENVS).flat_map(|i| actions[i][k].clone()).collect())
        .collect();
    let build = |threads| {
        Batch::builder(model.clone(), config.clone())
            .envs(ENVS)
            .keyframe(0)
            .threads(threads)
            .build()
            .unwrap()
    };
    let (mut one, mut two) = (build(1), build(2));
    let mut hooked = Batch::with_loops(model.clone(), |_, sim| config.build_loop(sim, None))
        .envs(ENVS)
        .keyframe(0)
        .after_step(OBSERVATION, |step| observe(step.sim, step.observation))
        .threads(1)
        .build()
        .unwrap();
    let (mut t_serial, mut t_one, mut t_two) = (Vec::new(), Vec::new(), Vec::new());
    let (mut t_serial_obs, mut t_hooked) = (Vec::new(), Vec::new());
    for round in 0..=ROUNDS {
        let s = serial(&mut envs, &actions, false);
        let a = batched(&mut one, &rows);
        let b = batched(&mut two, &rows);
        let so = serial(&mut envs, &actions, true);
        let h = batched(&mut hooked, &rows);
        if round > 0 {
            // Round 0 warms the caches up.
            t_serial.push(s);
            t_one.push(a);
            t_two.push(b);
            t_serial_obs.push(so);
            t_hooked.push(h);
        }
    }
    let steps = (ENVS * EPISODE) as f64;
    let (s, a, b) = (median(t_serial), median(t_one), median(t_two));
    println!(
        "{:<20} serial {:>7.0} steps/s   batch 1 thread {:>7.0} steps/s ({:+.2}% time)   2 threads {:>7.0} steps/s ({:.2}x 1 thread)",
        scene.name,
        steps / s,
        steps / a,
        100.0 * (a / s - 1.0),
        steps / b,
        a / b
    );
    let (so, h) = (median(t_serial_obs), median(t_hooked));
    println!(
        "{:<20} serial + observation {:>7.0} steps/s   factory + after_step hook, 1 thread {:>7.0} steps/s ({:+.2}% time)",
        "", steps / so, steps / h, 100.0 * (h / so - 1.0)
    );
}

fn main() {
    let scenes = [
        Scene {
            name: "arm7_tabletop",
            model: "arm7_tabletop.xml",
            config: "arm.json",
        },
        Scene {
            name: "mobile_manipulator",
            model: "mobile_manipulator.xml",
            config: "mobile_manipulator.json",
        },
    ];
    let filter = std::env::args().skip(1).find(|a| !a.starts_with("--"));
    for scene in &scenes {
        if filter
            .as_ref()
            .is_none_or(|f| scene.name.contains(f.as_str()))
        {
            run(scene);
        }
    }
}

//! Policy steps per second of a `Batch` whose environments write
//! observations declared by name: the Rust side of
//! `bench/python_vs_robosuite.py`, which runs the Python `VectorEnv` on the
//! same scene, config, observations and threads beside it.
//!
//!     cargo run --release --example batch_throughput -- MODEL CONFIG ENVS THREADS STEPS KEYFRAME TERM...
//!
//! The action is zero in every entry (robosuite's OSC then holds the
//! hand still); it prints the wall time per batch step, in seconds, after
//! 10 steps of warm-up.

use std::sync::Arc;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use mjcontrol::batch::Batch;
use mjcontrol::config::ControllerConfig;
use mjcontrol::observation::ObservationSpec;
use mjcontrol::MjModel;

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [model, config, envs, threads, steps, keyframe, terms @ ..] = args.as_slice() else {
        bail!("usage: batch_throughput MODEL CONFIG ENVS THREADS STEPS KEYFRAME TERM...");
    };
    let model = Arc::new(MjModel::from_xml_path(model)?);
    let config = ControllerConfig::from_path(config)?;
    let spec = Arc::new(ObservationSpec::new(&model, terms)?);
    let hook_spec = Arc::clone(&spec);
    let mut batch = Batch::builder(Arc::clone(&model), config)
        .envs(envs.parse().context("ENVS")?)
        .threads(threads.parse().context("THREADS")?)
        .keyframe(keyframe.as_str())
        .after_step(spec.dim(), move |step| {
            hook_spec.fill(step.sim, step.observation)
        })
        .build()?;
    let steps: usize = steps.parse().context("STEPS")?;
    let actions = vec![0.0; batch.num_envs() * batch.action_dim()];
    let mut observations = vec![0.0; batch.num_envs() * spec.dim()];
    for _ in 0..10 {
        batch.step(&actions)?;
    }
    let started = Instant::now();
    for _ in 0..steps {
        batch.step(&actions)?;
        batch.fill_observations(&mut observations)?;
    }
    println!("{:.9}", started.elapsed().as_secs_f64() / steps as f64);
    Ok(())
}

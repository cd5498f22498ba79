//! How memory and speed grow with the number of environments of one
//! scene in a `Batch`: the benchmark bench/scale.py runs, once per
//! environment count and arena.
//!
//!     cargo run --release --example scale_envs -- MODEL CONFIG KEYFRAME ACTIONS ENVS ARENA STEPS
//!
//! Loads MODEL (through the compiled-model cache when
//! `MJCONTROL_MODEL_CACHE` is set), sizes its arena as ARENA says
//! (`model`, `fit`: fitted to ACTIONS run once on the model's own, or
//! sizes), builds a batch of ENVS environments of CONFIG from KEYFRAME on
//! all cores, steps it STEPS policy steps (every environment the rows of
//! ACTIONS in turn), and prints one JSON line: the arena, the resident
//! memory after the build and after the steps (VmRSS), the peak (VmHWM),
//! the build's seconds and policy steps per second.

use std::sync::Arc;
use std::time::Instant;

use mjcontrol::batch::Batch;
use mjcontrol::config::ControllerConfig;
use mjcontrol::episodes::{EpisodeSetup, EpisodeStart, StartState};
use mjcontrol::files::read_actions;
use mjcontrol::sim::{Arena, ModelCache};
use mjcontrol::MjModel;

/// A `/proc/self/status` field in MB.
fn status_mb(field: &str) -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| {
            l.strip_prefix(field)?
                .trim()
                .strip_suffix("kB")?
                .trim()
                .parse::<f64>()
                .ok()
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [model, config, keyframe, actions, envs, arena, steps] = args.as_slice() else {
        return Err("give MODEL CONFIG KEYFRAME ACTIONS ENVS ARENA STEPS".into());
    };
    let (envs, steps): (usize, usize) = (envs.parse()?, steps.parse()?);
    let arena: Arena = arena.parse()?;
    let started = Instant::now();
    let mut model = match ModelCache::from_env() {
        Some(cache) if std::env::var_os("MJCONTROL_MODEL_CACHE").is_some() => {
            MjModel::from_xml_path_cached(model, &cache)?
        }
        _ => MjModel::from_xml_path(model)?,
    };
    let config = ControllerConfig::from_path(config)?;
    if let Some(size) = arena.size(model.arena()) {
        model.set_arena(size)?;
    }
    let start = EpisodeStart {
        state: StartState::Keyframe(keyframe.clone()),
        ..EpisodeStart::default()
    };
    let setup = EpisodeSetup::new(model, config.clone(), start)?;
    let rows = read_actions(actions.as_ref(), setup.action_dim())?;
    let setup = setup.with_arena(arena, &rows)?;
    let model = Arc::clone(setup.model());
    drop(setup);
    let loaded = started.elapsed().as_secs_f64();
    let mut batch = Batch::builder(Arc::clone(&model), config)
        .envs(envs)
        .keyframe(keyframe.as_str())
        .build()?;
    let built = started.elapsed().as_secs_f64();
    let rss_built = status_mb("VmRSS:");
    let dim = batch.action_dim();
    let mut action = vec![0.0; envs * dim];
    let clock = Instant::now();
    for k in 0..steps {
        for chunk in action.chunks_mut(dim) {
            chunk.copy_from_slice(&rows[k % rows.len()]);
        }
        batch.step(&action)?;
    }
    let seconds = clock.elapsed().as_secs_f64();
    let size = model.arena();
    println!(
        "{{\"envs\":{envs},\"arena\":\"{size}\",\"threads\":{},\"load_s\":{loaded:.3},\"build_s\":{built:.3},\
         \"rss_built_mb\":{rss_built:.1},\"rss_mb\":{:.1},\"hwm_mb\":{:.1},\"steps_per_s\":{:.1}}}",
        batch.threads(),
        status_mb("VmRSS:"),
        status_mb("VmHWM:"),
        (envs * steps) as f64 / seconds
    );
    Ok(())
}

//! Datasets of other tools, in HDF5 (feature `hdf5`): robosuite's demo
//! files read and replayed.
//!
//! robosuite's `collect_human_demonstrations.py` records episodes with its
//! `DataCollectionWrapper` and gathers them with
//! `gather_demonstrations_as_hdf5` into one HDF5 file (the layout of
//! robosuite 1.5.2, which this reader follows):
//!
//! ```text
//! data                  group; attributes env, env_info (JSON: env_name,
//!                       robots, controller_configs), date, time,
//!                       repository_version
//!   demo_1              group; attribute model_file (the scene's MJCF)
//!     states            (T, 1 + nq + nv): sim.get_state().flatten(),
//!                       time, qpos, qvel, before each action
//!     actions           (T, action dim)
//!   demo_2 ...
//! ```
//!
//! [`DemoFile`] opens one and checks that layout; [`Demo`] is one demo,
//! read whole; [`replay_demo`] runs a demo's actions on its own scene from
//! its first state, through the controllers its `env_info` names, and
//! measures how far the states drift from the recorded ones
//! ([`Drift`], by the [`DriftCheck`] sink): what `mjcontrol replay --demo`
//! runs.
//!
//! ```no_run
//! use mjcontrol::dataset::{replay_demo, DemoFile, DemoReplayOptions};
//! use mjcontrol::files::Existing;
//! use mjcontrol::sink::TraceFile;
//!
//! let file = DemoFile::open("demo.hdf5")?;
//! let config = file.controller_config()?;
//! let demo = file.demo("demo_1")?;
//! let trace = TraceFile::new("demo_1.csv", Existing::Refuse);
//! let robot = file.robots()?.into_iter().next();
//! let options = DemoReplayOptions::default();
//! let run = replay_demo(&demo, robot.as_deref(), &config, trace, options)
//!     .map_err(|e| e.to_string())?;
//! println!("largest qpos drift {:.2e} at state {}", run.drift.max_qpos, run.drift.max_qpos_at.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![forbid(unsafe_code)]

// The demo replayed, and its drift.
mod demo_replay;
// The robomimic writer.
mod robomimic;
// The reader.
mod robosuite_demo;

pub use demo_replay::{
    replay_demo, ControllerReset, DemoModel, DemoReplayOptions, DemoRun, Drift, DriftCheck,
    DEFAULT_TOLERANCE,
};
pub use robomimic::{env_args, DatasetContent, DatasetWriter, DemoOutput, DemoRecorder, Reward};
pub use robosuite_demo::{robosuite_init_qpos, Demo, DemoFile, FlatState};

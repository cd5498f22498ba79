//! Datasets of other tools, in HDF5 (feature `hdf5`): robosuite's demo
//! files read and replayed, robomimic's datasets written.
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
//!
//! robomimic's datasets ([`DatasetWriter`], the layout in its docs) hold
//! one demo per episode, each recorded by a [`DemoRecorder`] as it runs
//! (a [`Sink`](crate::sink::Sink), or fed by hand from a `Batch`
//! environment) with the observations of an
//! [`ObservationSpec`](crate::observation::ObservationSpec):
//!
//! ```
//! use mjcontrol::dataset::{env_args, DatasetContent, DatasetWriter};
//! use mjcontrol::files::Existing;
//! use mjcontrol::observation::ObservationSpec;
//! use mjcontrol::replay::Replay;
//! use mjcontrol::MjSim;
//!
//! let path = std::env::temp_dir().join(format!("mjcontrol-dataset-doc-{}.hdf5", std::process::id()));
//! let mut sim = MjSim::from_xml_path(mjcontrol::asset("arm7.xml"))?;
//! sim.reset_to_keyframe("home")?;
//! sim.forward()?;
//! let config = mjcontrol::config::ControllerConfig::from_path(mjcontrol::asset("configs/arm.json"))?;
//! let mut control = config.build_loop(&sim, None)?;
//! let observations = ObservationSpec::new(sim.model(), &["qpos", "site_pos:flange"])?;
//! let content = DatasetContent {
//!     env_args: env_args("arm7.xml".as_ref(), config.to_json(), 20.0, &observations, "home", false),
//!     observations,
//!     keys: Some(vec!["robot0_joint_pos".into(), "robot0_eef_pos".into()]),
//!     reward: None,
//!     model_file: std::fs::read_to_string(mjcontrol::asset("arm7.xml"))?,
//! };
//! let writer = DatasetWriter::create(&path, Existing::ReplaceFile, sim.model(), 7, content)?;
//! let mut demo = writer.recorder();
//! Replay::new(&sim, &mut control)?
//!     .run(&mut sim, vec![[0.2; 7]; 10], &mut demo)
//!     .map_err(|failure| failure.error)?;
//! writer.write_demo("demo_0", &demo)?;
//! assert_eq!(writer.finish()?, path);
//! # std::fs::remove_file(&path)?;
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

//! # mjcontrol
//!
//! robosuite's control stack (joint velocity, position and torque,
//! operational space, the gripper, the mobile base, the BASIC and
//! HYBRID_MOBILE_BASE composites) on the real MuJoCo physics engine
//! (Debian's `libmujoco-dev` 2.2.2), through FFI.
//!
//! A first run: the mobile manipulator from its shipped robosuite-format
//! config, one policy step (25 physics substeps) at a time.
//!
//! ```
//! use mjcontrol::config::ControllerConfig;
//! use mjcontrol::MjSim;
//!
//! let mut sim = MjSim::from_xml_path(mjcontrol::asset("mobile_manipulator.xml"))?;
//! sim.reset_to_keyframe("home")?;
//! sim.forward()?;
//! let config = ControllerConfig::from_path(mjcontrol::asset("configs/mobile_manipulator.json"))?;
//! let mut control = config.build_loop(&sim, None)?;
//! // The arm's 7 joint velocities, then the base's forward, side and yaw.
//! let action = [0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0];
//! for _ in 0..20 {
//!     control.policy_step(&mut sim, &action)?;
//! }
//! assert!((sim.time() - 1.0).abs() < 1e-9);
//! # Ok::<(), mjcontrol::Error>(())
//! ```
//!
//! The pieces, one module each:
//!
//! - [`sim`]: [`MjSim`], a safe simulator that never lets MuJoCo exit the
//!   process: MuJoCo's fatal errors come back as [`Error::Mujoco`]. Its
//!   views (poses, velocities, Jacobians, sensors, contacts, applied
//!   forces, mocap bodies) and [`State`](sim::State) snapshots serve a
//!   loop of your own.
//! - [`controllers`]: robosuite's part controllers (`JointVelocityController`,
//!   `MobileBaseJointVelocityController`, `JointPositionController`,
//!   `JointTorqueController`, `OperationalSpaceController`,
//!   `SimpleGripController`), and the [`Controller`](controllers::Controller)
//!   trait for your own.
//! - [`config`]: robosuite-format JSON configs: the registry of controller
//!   types, parts found by robosuite's naming, the composites.
//! - [`replay`]: action rows through a [`ControlLoop`], every physics
//!   substep handed to a consumer as a [`SubstepRecord`](replay::SubstepRecord).
//! - [`trace`]: the actions CSV reader, the trace writer and reader, and
//!   traced runs.
//! - [`plot`]: SVG plots of a trace.
//! - [`render`]: headless offscreen frames of a sim with MuJoCo's own
//!   renderer (EGL, no display needed), and PNG and GIF files of a trace.
//! - [`control_loop`]: [`ControlLoop`], robosuite's policy step: goals at the
//!   policy rate, controls written into `data.ctrl` every physics substep.
//! - [`episodes`]: one episode from a [`StartState`] into an output (a
//!   trace), and a pool of threads running many, each keeping its sim
//!   between them.
//! - [`rollout`]: what `mjcontrol rollout` runs on that pool: traces named
//!   after their actions files, shards, and a manifest of what each
//!   episode left.
//! - [`adapt`]: MJCF of newer MuJoCo (robosuite 1.5's robots) rewritten
//!   for 2.2.2, each change said to be exact or approximate.
//! - `dataset` (feature `hdf5`, on by default): robosuite's demo files
//!   (HDF5) read, and replayed with the drift from the recorded states.
//! - [`batch`]: a [`Batch`](batch::Batch) of controlled sims sharing one
//!   model, stepped in parallel, deterministically, without allocating.
//! - [`observation`]: observation rows declared by name (`qpos`,
//!   `site_pos:NAME`, `contact_force:A:B`, ...), as the Python
//!   `VectorEnv` and datasets take them.
//!
//! - `cli` (feature `cli`, on by default): the `mjcontrol` command line as
//!   a function, for a binary of your own with your controller types.
//!
//! Your own controller implements [`controllers::Controller`] (five
//! methods) and joins robosuite's in the same loop; see the trait's docs
//! and `examples/custom_controller.rs`; `examples/my_mjcontrol.rs` puts it
//! on the command line.
//!
//! The behaviour the controllers implement, with every deliberate
//! difference from robosuite (each a named FIX), is specified in
//! `docs/behaviour.md` in the repository.
#![warn(missing_docs)]
// All unsafe code is in the sim layer and its render sibling (the FFI);
// every other module forbids it, and each unsafe block says why it holds.
#![deny(unsafe_code)]
#![deny(unsafe_op_in_unsafe_fn)]
#![deny(clippy::undocumented_unsafe_blocks)]

pub mod adapt;
pub mod batch;
#[cfg(feature = "cli")]
pub mod cli;
pub mod config;
pub mod control_loop;
pub mod controllers;
#[cfg(feature = "hdf5")]
pub mod dataset;
mod engine;
pub mod episodes;
pub mod error;
pub mod files;
pub mod gather;
mod mjcf;
pub mod observation;
pub mod plot;
#[allow(unsafe_code)]
pub mod render;
pub mod replay;
pub mod rollout;
#[allow(unsafe_code)]
pub mod sim;
pub mod sink;
#[cfg(test)]
mod testing;
pub mod trace;

pub use control_loop::{ControlLoop, ControlLoopBuilder, LoopSnapshot};
pub use engine::start::StartState;
pub use error::{ElementKind, Error, Result};
/// The nalgebra this crate's geometry (site poses, joint axes) is in.
pub use nalgebra;
pub use sim::{MjModel, MjSim};

/// The directory of the MJCF models shipped with the crate (`assets/` in
/// its source; their controller configs are in `configs/` under it), as
/// an absolute path fixed when the crate is built: a dependent crate, or a
/// program run from any directory on the machine that built it, finds
/// them here. See [`asset`].
pub const ASSETS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets");

/// A shipped model or config by its path under [`ASSETS`].
///
/// ```
/// let sim = mjcontrol::MjSim::from_xml_path(mjcontrol::asset("arm7.xml"))?;
/// let config = mjcontrol::config::ControllerConfig::from_path(mjcontrol::asset("configs/arm.json"))?;
/// assert_eq!(config.build_loop(&sim, None)?.action_dim(), 7);
/// # Ok::<(), mjcontrol::Error>(())
/// ```
pub fn asset(relative: impl AsRef<std::path::Path>) -> std::path::PathBuf {
    std::path::Path::new(ASSETS).join(relative)
}

/// The README's examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

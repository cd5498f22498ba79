//! # mjcontrol
//!
//! robosuite's joint velocity controllers on the real MuJoCo physics engine
//! (Debian's `libmujoco-dev` 2.2.2), through FFI.
//!
//! - [`sim`]: [`MjSim`], a safe simulator that never lets MuJoCo exit the
//!   process: MuJoCo's fatal errors come back as [`Error::Mujoco`].
//! - [`controllers`]: robosuite's `JointVelocityController` and
//!   `MobileBaseJointVelocityController`, and the
//!   [`Controller`](controllers::Controller) trait for your own.
//! - [`config`]: robosuite-format JSON configs and the controller factory.
//! - [`replay`]: action rows through a [`ControlLoop`], every physics
//!   substep handed to a consumer as a [`SubstepRecord`](replay::SubstepRecord).
//! - [`trace`]: the actions CSV reader, the trace writer and reader, and
//!   traced runs.
//! - `plot` (feature `cli`, on by default): SVG plots of a trace.
//! - [`control_loop`]: [`ControlLoop`], robosuite's policy step: goals at the
//!   policy rate, controls written into `data.ctrl` every physics substep.
//! - [`batch`]: a [`Batch`](batch::Batch) of controlled sims sharing one
//!   model, stepped in parallel, deterministically, without allocating.
//!
//! The behaviour the controllers implement, with every deliberate
//! difference from robosuite (each a named FIX), is specified in
//! `docs/behaviour.md` in the repository.
#![warn(missing_docs)]

pub mod batch;
pub mod config;
pub mod control_loop;
pub mod controllers;
pub mod error;
#[cfg(feature = "cli")]
pub mod plot;
pub mod replay;
pub mod sim;
pub mod trace;

pub use control_loop::{ControlLoop, ControlLoopBuilder};
pub use error::{ElementKind, Error, Result};
/// The nalgebra this crate's geometry (site poses, joint axes) is in.
pub use nalgebra;
pub use sim::{MjModel, MjSim};

/// The README's examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

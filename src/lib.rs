//! # mjcontrol
//!
//! robosuite's joint velocity controllers on the real MuJoCo physics engine
//! (Debian's `libmujoco-dev` 2.2.2), through FFI.
//!
//! - [`sim`]: [`MjSim`], a safe simulator that never lets MuJoCo exit the
//!   process: MuJoCo's fatal errors come back as [`Error::Mujoco`].
pub mod error;
pub mod sim;

pub use error::{ElementKind, Error, Result};
pub use sim::{MjModel, MjSim};

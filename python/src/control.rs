//! `ControllerConfig` and `ControlLoop`: robosuite's controller configs and
//! its policy step.

use std::path::PathBuf;
use std::sync::{Mutex, MutexGuard, PoisonError};

use mjcontrol::config::ControllerConfig;
use mjcontrol::ControlLoop;
use numpy::PyArray1;
use pyo3::prelude::*;

use crate::errors::IntoPy;
use crate::sim::{f64_values, read_only, PySim};

/// A robosuite-format controller config (a composite's `body_parts`, or one
/// part), read with robosuite's semantics.
#[pyclass(name = "ControllerConfig", module = "mjcontrol", frozen)]
pub struct PyConfig {
    pub(crate) inner: ControllerConfig,
}

#[pymethods]
impl PyConfig {
    /// Reads a config file (robosuite's JSON, unchanged).
    #[staticmethod]
    fn from_path(path: PathBuf) -> PyResult<PyConfig> {
        Ok(PyConfig {
            inner: ControllerConfig::from_path(path).py_err()?,
        })
    }

    /// Reads config JSON text; `origin` names it in error messages.
    #[staticmethod]
    #[pyo3(signature = (text, origin = "<json>"))]
    fn from_json(text: &str, origin: &str) -> PyResult<PyConfig> {
        Ok(PyConfig {
            inner: ControllerConfig::from_json_str(text, origin).py_err()?,
        })
    }

    /// The config as robosuite-format JSON text, every setting written out.
    fn to_json(&self) -> String {
        self.inner.to_json().to_string()
    }

    /// The parts' names, in action order.
    #[getter]
    fn part_names(&self) -> Vec<String> {
        self.inner.parts.iter().map(|p| p.name.clone()).collect()
    }

    /// The control loop of this config on `sim`'s model, at the config's
    /// `policy_freq` or `control_freq` Hz.
    #[pyo3(signature = (sim, control_freq = None))]
    fn build_loop(&self, sim: &PySim, control_freq: Option<f64>) -> PyResult<PyLoop> {
        let control = self.inner.build_loop(&sim.lock(), control_freq).py_err()?;
        Ok(PyLoop::of(control))
    }

    fn __repr__(&self) -> String {
        format!("ControllerConfig(parts={:?})", self.part_names())
    }
}

/// robosuite's policy step: the parts' goals set from one action, then
/// `data.ctrl` written and the physics stepped for each substep.
#[pyclass(name = "ControlLoop", module = "mjcontrol", frozen)]
pub struct PyLoop {
    inner: Mutex<ControlLoop>,
}

impl PyLoop {
    fn of(control: ControlLoop) -> PyLoop {
        PyLoop {
            inner: Mutex::new(control),
        }
    }
    fn lock(&self) -> MutexGuard<'_, ControlLoop> {
        self.inner.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

#[pymethods]
impl PyLoop {
    /// One policy step of `sim` with `action` (`action_dim` values), the
    /// GIL released while it runs.
    fn policy_step(&self, py: Python<'_>, sim: &PySim, action: &Bound<'_, PyAny>) -> PyResult<()> {
        let action = f64_values(action, "the action")?;
        py.detach(|| self.lock().policy_step(&mut sim.lock(), &action))
            .py_err()
    }

    /// Resets every part's goal and state to `sim`'s current state
    /// (robosuite's `reset_goal`), as after construction.
    fn reset(&self, sim: &PySim) -> PyResult<()> {
        self.lock().reset(&sim.lock()).py_err()
    }

    /// The length of an action.
    #[getter]
    fn action_dim(&self) -> usize {
        self.lock().action_dim()
    }
    /// Each action entry's lower bound (robosuite's `action_limits`).
    #[getter]
    fn action_low<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        read_only(py, &self.lock().action_bounds().0)
    }
    /// Each action entry's upper bound.
    #[getter]
    fn action_high<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        read_only(py, &self.lock().action_bounds().1)
    }
    /// What each action entry means, `"<part>: <label>"`.
    #[getter]
    fn action_names(&self) -> Vec<String> {
        self.lock().action_names()
    }
    /// The parts' names, in action order.
    #[getter]
    fn part_names(&self) -> Vec<String> {
        self.lock()
            .parts()
            .iter()
            .map(|p| p.name().to_owned())
            .collect()
    }
    /// Physics substeps per policy step.
    #[getter]
    fn substeps(&self) -> usize {
        self.lock().substeps()
    }
    /// Policy steps per second.
    #[getter]
    fn control_freq(&self) -> f64 {
        self.lock().control_freq()
    }
    /// Policy steps since construction or the last reset.
    #[getter]
    fn policy_steps(&self) -> usize {
        self.lock().policy_steps()
    }

    fn __repr__(&self) -> String {
        let control = self.lock();
        format!(
            "ControlLoop(parts={:?}, action_dim={}, control_freq={})",
            control.parts().iter().map(|p| p.name()).collect::<Vec<_>>(),
            control.action_dim(),
            control.control_freq()
        )
    }
}

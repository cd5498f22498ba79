//! `mjcontrol._core`: the Python bindings of the mjcontrol crate, wrapped
//! by the pure-Python package in `python/mjcontrol/` (which adds the
//! Gymnasium classes and the docs a user reads).
//!
//! Every call that can fail returns a Python exception under
//! `mjcontrol.Error`, with the Rust error's chain of causes in its
//! message; nothing here panics on user input, and a panic would still
//! come back as an exception (PyO3 catches it), never an abort.
#![forbid(unsafe_code)]

mod batch;
mod control;
mod errors;
mod sim;

use pyo3::prelude::*;

/// The extension module.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<sim::PyModel>()?;
    m.add_class::<sim::PySim>()?;
    m.add_class::<sim::PyState>()?;
    m.add_class::<sim::PyRenderer>()?;
    m.add_class::<control::PyConfig>()?;
    m.add_class::<control::PyLoop>()?;
    m.add_class::<batch::PyBatch>()?;
    m.add("MUJOCO_VERSION", mjcontrol::sim::mujoco_version())?;
    m.add("ASSETS_AT_BUILD", mjcontrol::ASSETS)?;
    m.add_function(wrap_pyfunction!(observation_kinds, m)?)?;
    m.add_function(wrap_pyfunction!(adapt_xml, m)?)?;
    m.add_function(wrap_pyfunction!(write_png, m)?)?;
    Ok(())
}

/// Writes an image (`height × width × 3` `uint8`, as `render` returns) as
/// a PNG file; an existing file is replaced only with `overwrite=True`.
#[pyfunction]
#[pyo3(signature = (path, image, overwrite = false))]
fn write_png(path: std::path::PathBuf, image: &Bound<'_, PyAny>, overwrite: bool) -> PyResult<()> {
    use errors::IntoPy;
    use mjcontrol::files::Existing;
    use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
    let image = image
        .cast::<PyArrayDyn<u8>>()
        .map_err(|_| {
            errors::shape("the image is a numpy uint8 array of height × width × 3 (RGB)".to_owned())
        })?
        .readonly();
    let &[height, width, 3] = image.shape() else {
        return Err(errors::shape(format!(
            "the image has shape {:?}; it is height × width × 3 (RGB)",
            image.shape()
        )));
    };
    let rgb = image.as_array().iter().copied().collect();
    let too_big = |_| {
        errors::shape(format!(
            "an image of {width} × {height} pixels is too large"
        ))
    };
    let frame = mjcontrol::render::Frame::from_rgb(
        u32::try_from(width).map_err(too_big)?,
        u32::try_from(height).map_err(too_big)?,
        rgb,
    )
    .py_err()?;
    let existing = if overwrite {
        Existing::ReplaceFile
    } else {
        Existing::Refuse
    };
    mjcontrol::render::files::write_png(&path, &frame, existing).py_err()
}

/// MJCF of a newer MuJoCo (robosuite 1.5's scenes) rewritten for 2.2.2, as
/// `mjcontrol adapt` does: `(xml, changes)`, each change a line saying what
/// was done and whether the physics stays exact. Includes resolve against
/// the current directory.
#[pyfunction]
fn adapt_xml(xml: &str) -> PyResult<(String, Vec<String>)> {
    use errors::IntoPy;
    let adapted = mjcontrol::adapt::adapt_str(xml).py_err()?;
    let changes = adapted.changes.iter().map(ToString::to_string).collect();
    Ok((adapted.xml, changes))
}

/// The forms an observation term can take (`mjcontrol.observation` module
/// docs in the crate).
#[pyfunction]
fn observation_kinds() -> Vec<&'static str> {
    mjcontrol::observation::KINDS.to_vec()
}

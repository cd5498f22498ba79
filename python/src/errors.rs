//! The exception hierarchy: one base, `mjcontrol.Error`, and a subclass per
//! kind of failure a caller acts on differently.

use mjcontrol::batch::BatchError;
use mjcontrol::Error;
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(
    mjcontrol,
    MjcontrolError,
    PyException,
    "The base of every error mjcontrol raises."
);
create_exception!(
    mjcontrol,
    MujocoError,
    MjcontrolError,
    "MuJoCo refused a model or a step: a load or compile error, an \
     unstable or diverged simulation, dropped contacts, a poisoned sim."
);
create_exception!(
    mjcontrol,
    ConfigError,
    MjcontrolError,
    "A controller config (robosuite's JSON), an observation spec or an option is \
     invalid, or names elements of the model it cannot use."
);
create_exception!(
    mjcontrol,
    NotFoundError,
    MjcontrolError,
    "A name or index the model (or the control loop, or the batch) does not \
     have; the message lists the ones it has."
);
create_exception!(
    mjcontrol,
    ShapeError,
    MjcontrolError,
    "An array of the wrong length or shape, or with a NaN or infinite entry."
);
create_exception!(
    mjcontrol,
    ModelMismatchError,
    MjcontrolError,
    "A sim, state or snapshot of another model than the one it is used with."
);
create_exception!(
    mjcontrol,
    ClosedError,
    MjcontrolError,
    "The environment was closed."
);

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("Error", py.get_type::<MjcontrolError>())?;
    m.add("MujocoError", py.get_type::<MujocoError>())?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("NotFoundError", py.get_type::<NotFoundError>())?;
    m.add("ShapeError", py.get_type::<ShapeError>())?;
    m.add("ModelMismatchError", py.get_type::<ModelMismatchError>())?;
    m.add("ClosedError", py.get_type::<ClosedError>())?;
    Ok(())
}

/// The exception for a crate error, its message the error's chain of
/// causes, naming the package's way where the crate's names a Rust one
/// (the adapter of newer MJCF: `mjcontrol.adapt_xml`).
pub(crate) fn to_py(error: &Error) -> PyErr {
    let message = error.chain().replace(
        "mjcontrol::adapt::adapt_file rewrites it",
        "mjcontrol.adapt_xml rewrites it",
    );
    match innermost(error) {
        Error::Load { .. }
        | Error::VersionMismatch { .. }
        | Error::NewerMjcf { .. }
        | Error::Adapt(_)
        | Error::Mujoco { .. }
        | Error::Poisoned { .. }
        | Error::Unstable { .. }
        | Error::DroppedPhysics { .. }
        | Error::NonFiniteStart { .. }
        | Error::RenderUnavailable { .. } => MujocoError::new_err(message),
        Error::Config { .. }
        | Error::Json { .. }
        | Error::InvalidLoop { .. }
        | Error::UnusableElement { .. }
        | Error::UnsupportedModel { .. }
        | Error::RenderOption { .. }
        | Error::OutputFormat { .. }
        | Error::RunOptions { .. }
        | Error::ObservationKey { .. } => ConfigError::new_err(message),
        Error::NotFound { .. }
        | Error::IndexOutOfRange { .. }
        | Error::IndexBeyond { .. }
        | Error::UnknownPart { .. }
        | Error::NoSuchEnvironment { .. }
        | Error::Camera { .. } => NotFoundError::new_err(message),
        Error::WrongLength { .. }
        | Error::NonFinite { .. }
        | Error::FrameSize { .. }
        | Error::TraceShape { .. }
        | Error::NameCount { .. }
        | Error::StateWidth { .. } => ShapeError::new_err(message),
        Error::ModelMismatch { .. } | Error::SnapshotModel { .. } | Error::Snapshot { .. } => {
            ModelMismatchError::new_err(message)
        }
        _ => MjcontrolError::new_err(message),
    }
}

/// The error a part's wrapper ([`Error::InPart`]) is about.
fn innermost(error: &Error) -> &Error {
    match error {
        Error::InPart { source, .. } => innermost(source),
        other => other,
    }
}

/// A crate result as a Python one.
pub(crate) trait IntoPy<T> {
    fn py_err(self) -> PyResult<T>;
}

impl<T> IntoPy<T> for mjcontrol::Result<T> {
    fn py_err(self) -> PyResult<T> {
        self.map_err(|e| to_py(&e))
    }
}

/// A batch error that refused the whole call as a Python exception (the
/// failures of single environments are reported, not raised: see
/// `batch.rs`).
pub(crate) fn batch_to_py(error: &BatchError) -> PyErr {
    match error {
        BatchError::Batch(e) => to_py(e),
        other => MjcontrolError::new_err(mjcontrol::error::chain(other)),
    }
}

pub(crate) fn closed(what: &str) -> PyErr {
    ClosedError::new_err(format!("{what} is closed"))
}

pub(crate) fn shape(message: String) -> PyErr {
    ShapeError::new_err(message)
}

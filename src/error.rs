//! The crate's error type.

use std::fmt;

/// Everything that can go wrong in `mjcontrol`.
///
/// Where robosuite would crash (an `AttributeError`, a division by zero) or
/// MuJoCo would call `exit(1)`, this crate returns one of these instead.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The MuJoCo library on this machine is not the version the bindings
    /// were generated for.
    #[error(
        "MuJoCo version mismatch: headers are {header}, the loaded library is {library}; \
         rebuild against the installed libmujoco-dev"
    )]
    VersionMismatch {
        /// `mjVERSION_HEADER` of the headers the crate was built with.
        header: i32,
        /// `mj_version()` of the library loaded at run time.
        library: i32,
    },

    /// MuJoCo could not load or compile a model.
    #[error("could not load MJCF model {origin}: {message}")]
    Load {
        /// The file path, or `<string>` for a model given as text.
        origin: String,
        /// MuJoCo's message (with its line and element information).
        message: String,
    },

    /// MuJoCo raised an error (`mju_error`) inside a call; without the guard
    /// it would have exited the process.
    #[error("MuJoCo error in {call}: {message}")]
    Mujoco {
        /// The MuJoCo function that raised it, e.g. `mj_step`.
        call: &'static str,
        /// MuJoCo's message.
        message: String,
    },

    /// An earlier MuJoCo error left the simulation data inconsistent.
    #[error(
        "the simulation is poisoned by an earlier MuJoCo error ({message}); \
         call reset() to make it usable again"
    )]
    Poisoned {
        /// The message of the error that poisoned it.
        message: String,
    },

    /// The physics diverged: MuJoCo found a bad number in the state, warned
    /// and reset the state itself.
    #[error("the simulation became unstable in the step from time {time}: {warning}")]
    Unstable {
        /// What MuJoCo found and did, e.g. "NaN, Inf or huge value in qacc
        /// at dof 0; MuJoCo reset the state".
        warning: String,
        /// Simulation time at the start of the step that diverged.
        time: f64,
    },

    /// A name that the model does not have.
    #[error("the model has no {kind} named {name:?}; its {kind}s are: {}", NameList(.available))]
    NotFound {
        /// What was looked up.
        kind: ElementKind,
        /// The name asked for.
        name: String,
        /// The names the model does have.
        available: Vec<String>,
    },

    /// An index beyond the model's element count.
    #[error("{kind} index {index} is out of range: the model has {count} {kind}s")]
    IndexOutOfRange {
        /// What was indexed.
        kind: ElementKind,
        /// The index asked for.
        index: usize,
        /// How many there are.
        count: usize,
    },

    /// A value passed in (an action, a ctrl vector) has the wrong length.
    #[error("{what}: expected {expected} values, got {got}")]
    WrongLength {
        /// What was passed.
        what: String,
        /// The length required.
        expected: usize,
        /// The length given.
        got: usize,
    },

    /// A value passed in is NaN or infinite.
    #[error("{what}: entry {index} is {value}, not a finite number")]
    NonFinite {
        /// What was passed.
        what: String,
        /// The position of the first bad entry.
        index: usize,
        /// The bad value.
        value: f64,
    },

    /// A controller or loop configuration value is invalid.
    #[error("invalid controller config: {field}: {reason}")]
    Config {
        /// The configuration field, e.g. `kp` or `ramp_ratio`.
        field: String,
        /// What is wrong and what would be valid.
        reason: String,
    },

    /// An element of the model cannot be used the way it was asked to.
    #[error("{element}: {reason}")]
    Incompatible {
        /// The element, e.g. `joint "joint1"`.
        element: String,
        /// Why it cannot be used.
        reason: String,
    },

    /// A file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },

    /// An input file (e.g. an actions CSV) has a bad entry.
    #[error("{path}: line {line}, column {column}: {reason}")]
    BadInput {
        /// The file.
        path: String,
        /// 1-based line number.
        line: usize,
        /// 1-based column number.
        column: usize,
        /// What is wrong.
        reason: String,
    },

    /// A controller was called with a sim of another model than the one it
    /// was built for.
    #[error(
        "this controller was built for model #{built_for} but was given a sim of model #{got}; \
         build a controller for each model"
    )]
    ModelMismatch {
        /// The id of the model the controller was built for.
        built_for: u64,
        /// The id of the model of the sim passed in.
        got: u64,
    },
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Fails unless `values` has `expected` entries, all finite: the check of
/// every action and ctrl vector that enters the crate.
///
/// Inlined, so that on the per-substep path the passing case is one loop
/// without a branch per value (`&`, not `&&`) and no call; the error is
/// built out of line.
#[inline]
pub(crate) fn check_values(what: &str, values: &[f64], expected: usize) -> Result<()> {
    if values.len() == expected && values.iter().fold(true, |ok, v| ok & v.is_finite()) {
        Ok(())
    } else {
        Err(values_error(what, values, expected))
    }
}

/// What is wrong with `values` (see [`check_values`]).
#[cold]
#[inline(never)]
fn values_error(what: &str, values: &[f64], expected: usize) -> Error {
    if values.len() != expected {
        return Error::WrongLength {
            what: what.to_owned(),
            expected,
            got: values.len(),
        };
    }
    let index = values.iter().position(|v| !v.is_finite()).unwrap_or(0);
    Error::NonFinite {
        what: what.to_owned(),
        index,
        value: values.get(index).copied().unwrap_or(f64::NAN),
    }
}

/// Kinds of MJCF elements that are looked up by name or index.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ElementKind {
    /// `<joint>`
    Joint,
    /// `<actuator>` children
    Actuator,
    /// `<site>`
    Site,
    /// `<body>`
    Body,
    /// `<key>` (keyframe)
    Keyframe,
}

impl fmt::Display for ElementKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ElementKind::Joint => "joint",
            ElementKind::Actuator => "actuator",
            ElementKind::Site => "site",
            ElementKind::Body => "body",
            ElementKind::Keyframe => "keyframe",
        })
    }
}

/// Formats a list of names as `"a", "b", "c"`, or `(none)`.
struct NameList<'a>(&'a [String]);

impl fmt::Display for NameList<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_empty() {
            return f.write_str("(none)");
        }
        for (i, name) in self.0.iter().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            write!(f, "{name:?}")?;
        }
        Ok(())
    }
}

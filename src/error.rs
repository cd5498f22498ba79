//! The crate's error type.
#![forbid(unsafe_code)]

use std::fmt;

/// Everything that can go wrong in `mjcontrol`.
///
/// Where robosuite would crash (an `AttributeError`, a division by zero) or
/// MuJoCo would call `exit(1)`, this crate returns one of these instead.
///
/// Causes are kept, not flattened into text: an I/O error, a JSON error or
/// the error of one body part is the [`source`](std::error::Error::source)
/// of the error that wraps it, and `Display` shows only the outer error's
/// own words. Print the whole chain with anyhow's `{:#}` or by walking
/// `source()`, as the `mjcontrol` binary does.
#[derive(Debug, thiserror::Error)]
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

    /// MuJoCo 2.2.2 refused a model for an attribute of newer MuJoCo that
    /// `mjcontrol adapt` ([`crate::adapt`]) rewrites; MuJoCo's own error is
    /// the [`source`](std::error::Error::source).
    #[error(
        "{origin} uses <{} {}>, which MuJoCo {} introduced and MuJoCo 2.2.2 does not read; \
         `mjcontrol adapt IN.xml OUT.xml` rewrites it for 2.2.2",
        .construct.element, .construct.attribute, .construct.since
    )]
    NewerMjcf {
        /// The model file, or `<string>`.
        origin: String,
        /// The element and attribute, and the version that introduced them.
        construct: &'static crate::adapt::NewerConstruct,
        /// MuJoCo's load error ([`Error::Load`]).
        #[source]
        source: Box<Error>,
    },

    /// A model cannot be adapted for MuJoCo 2.2.2 ([`crate::adapt`]): the
    /// file, line, element and reason.
    #[error("{0}")]
    Adapt(Box<crate::adapt::Unadaptable>),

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

    /// MuJoCo dropped contacts or constraints in a step because a buffer of
    /// fixed size was full (2.2 sizes them when the model is compiled, from
    /// `<size nconmax njmax>`): the step completed, but with physics that
    /// is not the model's (objects sink through floors). Raise the
    /// attribute, or accept dropped contacts with
    /// [`MjSim::set_allow_dropped_contacts`](crate::MjSim::set_allow_dropped_contacts).
    #[error(
        "MuJoCo dropped physics in the step from time {time}: {warning} \
         (or accept dropped contacts: MjSim::set_allow_dropped_contacts, \
         --allow-dropped-contacts on the command line)"
    )]
    DroppedPhysics {
        /// What MuJoCo dropped and the attribute to raise, e.g. `contact
        /// buffer full (1 contacts), contacts were dropped; raise nconmax
        /// in the model's <size>`.
        warning: String,
        /// The `<size>` attribute to raise: `nconmax` or `njmax`.
        attribute: &'static str,
        /// Simulation time at the start of the step.
        time: f64,
    },

    /// An arena size (`<size njmax nconmax nstack>`, see
    /// [`sim::arena`](crate::sim::arena)) that MuJoCo cannot take, or an
    /// `--arena` that does not parse.
    #[error("invalid arena: {reason}")]
    Arena {
        /// What is wrong, and what is valid.
        reason: String,
    },

    /// A user's own code (a [`Controller`](crate::controllers::Controller)
    /// of yours, a batch hook) failed with its own error type, kept as the
    /// source: `Err(Error::user("my planner", e))`.
    #[error("{what} failed")]
    User {
        /// What failed, e.g. `my planner`.
        what: String,
        /// Its error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },

    /// There is no environment `index` in a batch of `count`.
    #[error("no environment {index}: the batch has {count} (0 to {})", .count.saturating_sub(1))]
    NoSuchEnvironment {
        /// The index asked for.
        index: usize,
        /// The batch's number of environments.
        count: usize,
    },

    /// Code the crate called back (a controller in a batch) panicked; the
    /// panic was caught, and what it was running is failed.
    #[error("{what} panicked: {message}")]
    Panicked {
        /// What panicked, e.g. `a controller`.
        what: String,
        /// The panic's message.
        message: String,
    },

    /// A long run stopped because its caller asked it to (e.g. a progress
    /// callback returned [`ControlFlow::Break`](std::ops::ControlFlow)).
    #[error("stopped on request: {what}")]
    Stopped {
        /// What was stopped, and what was kept.
        what: String,
    },

    /// The start state of an episode holds a number that is not finite (a
    /// keyframe may say `inf`: MuJoCo takes it, and a controller never
    /// overwrites the ctrl of an actuator it does not drive).
    #[error("{from} sets {field}[{index}]{detail} to {value}, not a finite number; give it a finite value")]
    NonFiniteStart {
        /// Where the state came from: `keyframe "home"` or `the model's
        /// initial state`.
        from: String,
        /// The `mjData` array: `qpos`, `qvel`, `act` or `ctrl`.
        field: &'static str,
        /// The first bad entry.
        index: usize,
        /// For `ctrl`: ` (actuator "name", ctrlrange [lo, hi])`; else empty.
        detail: String,
        /// The bad value.
        value: f64,
    },

    /// A name that the model does not have.
    #[error("the model has no {kind} named {name:?}; its {} are: {}", .kind.plural(), NameList(.available))]
    NotFound {
        /// What was looked up.
        kind: ElementKind,
        /// The name asked for.
        name: String,
        /// The names the model does have.
        available: Vec<String>,
    },

    /// An index beyond the model's element count.
    #[error("{kind} index {index} is out of range: the model has {count} {}", .kind.plural())]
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

    /// A value passed in or read from the simulation is NaN or infinite.
    #[error("{what}: entry {index} is {value}, not a finite number")]
    NonFinite {
        /// What was passed.
        what: String,
        /// The position of the first bad entry.
        index: usize,
        /// The bad value.
        value: f64,
    },

    /// A controller configuration value is invalid.
    #[error("invalid controller config: {field}: {reason}")]
    Config {
        /// The configuration field, e.g. `kp` or, read from a file,
        /// `assets/configs/arm.json: body_parts.right.kp`.
        field: String,
        /// What is wrong and what would be valid.
        reason: String,
    },

    /// A config file is not valid JSON, or a value in it has the wrong type.
    #[error("invalid controller config {origin}: {path}")]
    Json {
        /// The file (or what the text was called).
        origin: String,
        /// Where in the document, e.g. `body_parts.right.kp` (`.` for the
        /// whole document).
        path: String,
        /// serde_json's error.
        #[source]
        source: serde_json::Error,
    },

    /// An element of the model cannot be used the way it was asked to.
    #[error("{element}: {reason}")]
    Incompatible {
        /// The element, e.g. `joint "joint1"`.
        element: String,
        /// Why it cannot be used.
        reason: String,
    },

    /// The parts given to a [`ControlLoop`](crate::ControlLoop) do not make
    /// a loop: none at all, one name twice, two parts on one actuator,
    /// policy frequencies that disagree, a rate the physics cannot run.
    #[error("cannot build the control loop: {reason}")]
    InvalidLoop {
        /// What is wrong and what would be valid.
        reason: String,
    },

    /// A body part the control loop does not have.
    #[error("the control loop has no part named {name:?}; its parts are: {}", NameList(.available))]
    UnknownPart {
        /// The name asked for.
        name: String,
        /// The parts there are.
        available: Vec<String>,
    },

    /// Something went wrong in one body part: the cause is the
    /// [`source`](std::error::Error::source).
    #[error("part {part:?}")]
    InPart {
        /// The part's name, e.g. `right` or `base`.
        part: String,
        /// What went wrong there.
        #[source]
        source: Box<Error>,
    },

    /// A file could not be read or written.
    #[error("cannot {action} {}", .path.display())]
    Io {
        /// What was being done, e.g. `read the actions file`.
        action: &'static str,
        /// The file.
        path: std::path::PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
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

    /// A trace does not belong to the model it is used with.
    #[error(
        "{path}: the trace has nq, nv, nu = {trace:?} but the model has {model:?}; \
         use the model the trace was recorded on"
    )]
    TraceShape {
        /// The trace file.
        path: String,
        /// The trace's (nq, nv, nu).
        trace: (usize, usize, usize),
        /// The model's (nq, nv, nu).
        model: (usize, usize, usize),
    },

    /// A controller, control loop or renderer was given a sim of another
    /// loaded model than the one it was built for (snapshots are checked
    /// by content instead: [`Error::SnapshotModel`]).
    #[error(
        "built for model #{built_for} but given a sim of model #{got} (numbers count \
         loads in this process, not contents); build one for each loaded model"
    )]
    ModelMismatch {
        /// The id of the model the controller was built for.
        built_for: u64,
        /// The id of the model of the sim passed in.
        got: u64,
    },

    /// A snapshot ([`State`](crate::sim::State) or
    /// [`LoopSnapshot`](crate::LoopSnapshot)) was taken from another model
    /// than the sim's: their content digests
    /// ([`ModelDigest`](crate::sim::ModelDigest)) differ.
    #[error(
        "{what} is a snapshot of another model (digest {snapshot}...), not of this sim's \
         model (digest {model}...); restore it into a sim of the model it was saved from"
    )]
    SnapshotModel {
        /// What was restored, e.g. `"the state"`.
        what: String,
        /// The first digits of the snapshot's model digest.
        snapshot: String,
        /// The first digits of the sim's model digest.
        model: String,
    },

    /// A snapshot that does not fit what it is restored into: another
    /// loop's parts, a controller's state of the wrong shape, arrays of the
    /// wrong length. Nothing was restored.
    #[error("cannot restore the snapshot: {reason}")]
    Snapshot {
        /// What does not fit, and what was expected.
        reason: String,
    },

    /// Offscreen rendering cannot work on this machine: no EGL library, no
    /// EGL display or no OpenGL driver. The reason names the missing
    /// Debian package; `scripts/setup.sh` installs them all.
    #[error("cannot render offscreen: {reason}")]
    RenderUnavailable {
        /// What is missing, and which package provides it.
        reason: String,
    },

    /// A free camera with a value that cannot place it.
    #[error("invalid camera: {reason}")]
    Camera {
        /// The value, and what it must be.
        reason: String,
    },

    /// A frame size outside what the renderer makes.
    #[error("frame size {width}x{height}: {reason}")]
    FrameSize {
        /// The requested width in pixels.
        width: u32,
        /// The requested height in pixels.
        height: u32,
        /// What is wrong with it, with the valid range.
        reason: String,
    },

    /// A robosuite demo file ([`crate::dataset`], robosuite's
    /// `gather_demonstrations_as_hdf5` output) that cannot be read, or
    /// that does not hold what robosuite writes: the file and what is
    /// wrong (with HDF5's own message where HDF5 failed).
    #[error("{}: {reason}", .path.display())]
    DemoFile {
        /// The file.
        path: std::path::PathBuf,
        /// What is wrong, naming the group, dataset or attribute.
        reason: String,
    },

    /// A robomimic dataset ([`crate::dataset::DatasetWriter`]) that cannot
    /// be written: the file and what failed (with HDF5's own message
    /// where HDF5 failed).
    #[error("{}: {reason}", .path.display())]
    Dataset {
        /// The file (its `.partial` while it is written).
        path: std::path::PathBuf,
        /// What failed, naming the demo.
        reason: String,
    },

    /// A demo file has no demo of that name.
    #[error("{} has no demo named {name:?}; its demos are: {}", .path.display(), NameList(.available))]
    UnknownDemo {
        /// The file.
        path: std::path::PathBuf,
        /// The name asked for.
        name: String,
        /// The demos it has (`demo_1`, `demo_2`, ...).
        available: Vec<String>,
    },

    /// Something went wrong with one demo of a demo file (its model, its
    /// states): the cause is the [`source`](std::error::Error::source).
    #[error("demo {demo:?}")]
    InDemo {
        /// The demo's name, e.g. `demo_1`.
        demo: String,
        /// What went wrong there.
        #[source]
        source: Box<Error>,
    },
}

impl Error {
    /// [`Error::User`]: `what` failed with `source`, your own error.
    pub fn user(
        what: impl Into<String>,
        source: impl Into<Box<dyn std::error::Error + Send + Sync>>,
    ) -> Error {
        Error::User {
            what: what.into(),
            source: source.into(),
        }
    }

    /// `self` as the cause of an error in part `part`.
    pub fn in_part(self, part: &str) -> Error {
        Error::InPart {
            part: part.to_owned(),
            source: Box::new(self),
        }
    }

    /// The innermost cause: `self` without its [`InPart`](Error::InPart)
    /// wrappers (handy to match on what went wrong).
    pub fn root(&self) -> &Error {
        match self {
            Error::InPart { source, .. } => source.root(),
            other => other,
        }
    }

    /// The error and its causes on one line, `outer: inner: ...` (what the
    /// command line prints).
    pub fn chain(&self) -> String {
        chain(self)
    }
}

/// Any error and its causes on one line, `outer: inner: ...` (what
/// [`Error::chain`] gives for the crate's own; this for the others, e.g. a
/// [`BatchError`](crate::batch::BatchError)).
pub fn chain(error: &dyn std::error::Error) -> String {
    let mut text = error.to_string();
    let mut cause = error.source();
    while let Some(e) = cause {
        text.push_str(": ");
        text.push_str(&e.to_string());
        cause = e.source();
    }
    text
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Fails unless `values` has `expected` entries, all finite: the check of
/// every action and ctrl vector that enters the crate.
pub(crate) fn check_values(what: &str, values: &[f64], expected: usize) -> Result<()> {
    if values.len() != expected {
        return Err(Error::WrongLength {
            what: what.to_owned(),
            expected,
            got: values.len(),
        });
    }
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(Error::NonFinite {
            what: what.to_owned(),
            index,
            value: values[index],
        }),
    }
}

/// `v` for a message: as Rust writes it (`0.5`, `-90`, `NaN`,
/// `19.23076923076923`), but in exponent form when it is huge or tiny
/// (`1e300`, not a 301-digit number; `1e-300`, not 300 zeros).
pub(crate) fn short_number(v: f64) -> String {
    let magnitude = v.abs();
    if v.is_finite() && v != 0.0 && !(1e-6..1e15).contains(&magnitude) {
        format!("{v:e}")
    } else {
        v.to_string()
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
    /// `<camera>`
    Camera,
    /// `<sensor>` children
    Sensor,
    /// `<geom>`
    Geom,
}

impl ElementKind {
    /// The kind's plural, for messages: `joints`, `bodies`.
    pub fn plural(self) -> &'static str {
        match self {
            ElementKind::Joint => "joints",
            ElementKind::Actuator => "actuators",
            ElementKind::Site => "sites",
            ElementKind::Body => "bodies",
            ElementKind::Keyframe => "keyframes",
            ElementKind::Camera => "cameras",
            ElementKind::Sensor => "sensors",
            ElementKind::Geom => "geoms",
        }
    }
}

impl fmt::Display for ElementKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ElementKind::Joint => "joint",
            ElementKind::Actuator => "actuator",
            ElementKind::Site => "site",
            ElementKind::Body => "body",
            ElementKind::Keyframe => "keyframe",
            ElementKind::Camera => "camera",
            ElementKind::Sensor => "sensor",
            ElementKind::Geom => "geom",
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

//! The crate's error type.
#![forbid(unsafe_code)]

use std::fmt;

use crate::sim::JointType;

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
    /// [`crate::adapt`] rewrites (on the command line, `mjcontrol adapt`);
    /// MuJoCo's own error is the [`source`](std::error::Error::source).
    #[error(
        "{origin} uses <{} {}>, which MuJoCo {} introduced and MuJoCo 2.2.2 does not read; \
         mjcontrol::adapt::adapt_file rewrites it for 2.2.2",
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
         (or accept dropped contacts: MjSim::set_allow_dropped_contacts)"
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
    /// arena's text (`model`, `fit`, `njmax=N,...`) that does not parse.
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

    /// An element of the model that a controller (or the sim) cannot use
    /// the way it was asked to: in robosuite, the joints and actuators of a
    /// part controller's config (`joint_indexes`, `actuator_range`) or of
    /// a gripper, and `sim.data.set_mocap_pos` on a body. A joint no
    /// actuator drives or several do, a joint that is not a hinge or a
    /// slide, an actuator whose transmission is not a joint (or tendon, for
    /// a gripper), an actuator without a control range (robosuite reads
    /// ctrlrange (0, 0) and controls with kp = 0), one element listed
    /// twice, a body that is not a mocap body. Fix the model or name other
    /// elements in the config.
    #[error("{} {}: {why}", .kind, ElementLabel(*.id, .name))]
    UnusableElement {
        /// What the element is: a joint, an actuator or a body.
        kind: ElementKind,
        /// Its index in the model.
        id: usize,
        /// Its name (empty for an unnamed one: the message shows the index).
        name: String,
        /// Why it cannot be used (the message says what would do).
        why: Unusable,
    },

    /// The model as a whole cannot be controlled: an RK4 integrator (the
    /// control loop steps with `mj_step1`/`mj_step2`, which do not
    /// implement it; robosuite's models use Euler or implicit), or a mass
    /// matrix of the controlled joints that is not positive definite (the
    /// operational space controller cannot solve it, where robosuite's
    /// `np.linalg.inv` would raise or return garbage). Fix the model.
    #[error("{what}: {reason}")]
    UnsupportedModel {
        /// What of the model, e.g. `the model's integrator (RK4)`.
        what: String,
        /// Why it cannot be used, and what would do.
        reason: String,
    },

    /// An index of something that is not a named element of the model
    /// (those are [`Error::IndexOutOfRange`]) beyond how many there are: a
    /// dof ([`MjSim::mass_matrix_block`](crate::MjSim::mass_matrix_block)),
    /// a contact of the last collision detection (robosuite reads
    /// `sim.data.contact[i]` unchecked), a state of a demo.
    #[error("{}", .what.message(*.index, *.count))]
    IndexBeyond {
        /// What was indexed.
        what: Indexed,
        /// The index asked for.
        index: usize,
        /// How many there are.
        count: usize,
    },

    /// A trace (the CSV of a replay, [`crate::trace`]) whose content cannot
    /// be used for what it was asked: rendered, plotted or written. Use
    /// another trace, or the model it was recorded on.
    #[error("{}", .problem.message(.path))]
    BadTrace {
        /// The trace file.
        path: String,
        /// What is wrong with it (boxed: it would make every `Error` large).
        problem: Box<TraceProblem>,
    },

    /// A rendering option ([`crate::render`]) the renderer cannot take: a
    /// frame rate outside what the format plays, an animation of too many
    /// frames, a time outside the trace or given for an animation, a geom
    /// or site group beyond MuJoCo's six. Change that option.
    #[error("{option}: {reason}")]
    RenderOption {
        /// The option and its value.
        option: RenderOption,
        /// Why it cannot be taken, and what can.
        reason: String,
    },

    /// An output file that cannot be written in the format its name asks
    /// for: not `.gif`, `.mp4` or `.png`, or an `.mp4` with no ffmpeg to
    /// encode it. Name another output, or install ffmpeg.
    #[error("output {}: {reason}", .path.display())]
    OutputFormat {
        /// The output file.
        path: std::path::PathBuf,
        /// What is wrong, and what would do.
        reason: String,
    },

    /// Options that cannot run a [`Batch`](crate::batch::Batch) or an
    /// episode pool ([`crate::episodes`]): no environments, no threads, a
    /// setting given with a loop factory that would ignore it (robosuite
    /// has no such runners: its vector environments are Python's).
    #[error("{runner}: {reason}")]
    RunOptions {
        /// What cannot run.
        runner: Runner,
        /// What is wrong, and what would do.
        reason: String,
    },

    /// A list of names that must have one entry for each of something but
    /// has another number: the demo names of a rollout into a dataset
    /// (one per episode), the observation keys of a robomimic dataset
    /// (one per observation term).
    #[error("{}", .what.message(*.given, *.expected))]
    NameCount {
        /// What the names are.
        what: Names,
        /// How many were given.
        given: usize,
        /// How many there must be.
        expected: usize,
    },

    /// An observation key of a robomimic dataset
    /// ([`crate::dataset::DatasetWriter`]) that cannot name an HDF5 dataset
    /// (empty, `.`, or holding `/`), or is given twice.
    #[error("the observation key {key:?}: {reason}")]
    ObservationKey {
        /// The key.
        key: String,
        /// What is wrong with it.
        reason: String,
    },

    /// The states of a robosuite demo do not fit the model: their width is
    /// neither robosuite 1.5's `sim.get_state().flatten()` (`1 + nq + nv`)
    /// nor mujoco-py's (`1 + nq + nv + na`). The model is not the demo's.
    #[error(
        "its states ({width} values a row): the model has nq {nq}, nv {nv}, na {na}: robosuite's \
         sim.get_state().flatten() is 1 + nq + nv = {} values (time, qpos, qvel)",
        1 + .nq + .nv
    )]
    StateWidth {
        /// The demo's values a state row.
        width: usize,
        /// The model's `nq`.
        nq: usize,
        /// The model's `nv`.
        nv: usize,
        /// The model's `na`.
        na: usize,
    },

    /// Code of the caller's broke what a run already set up relies on: a
    /// sim of another model put into a batch's environment through
    /// `env_mut().sim_mut()`, a controller whose targets changed kind
    /// during a replay, an episode the rollout has no job for. Nothing in
    /// robosuite corresponds: fix the code that did it.
    #[error("{what}: {reason}")]
    Inconsistent {
        /// What is inconsistent, e.g. `environment 2's sim`.
        what: String,
        /// How, and what it should be.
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
    pub(crate) fn plural(self) -> &'static str {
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

/// An element for a message: `"name"`, or its index when it has no name.
struct ElementLabel<'a>(usize, &'a str);

impl fmt::Display for ElementLabel<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.1.is_empty() {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:?}", self.1)
        }
    }
}

/// What an [`Error::IndexBeyond`] indexed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Indexed {
    /// A degree of freedom of the model (`nv` of them).
    Dof,
    /// A contact the last collision detection found (`ncon`).
    Contact,
    /// A state of a robosuite demo (its rows of `states`).
    DemoState,
}

impl Indexed {
    fn message(self, index: usize, count: usize) -> String {
        let last = count.saturating_sub(1);
        match self {
            Indexed::Dof => format!("dof {index}: the model has {count} dofs (0 to {last})"),
            Indexed::Contact => format!(
                "contact {index}: the last collision detection found {count} contacts (ncon)"
            ),
            Indexed::DemoState => format!("state {index}: the demo has {count} (0 to {last})"),
        }
    }
}

/// What is wrong with the trace of an [`Error::BadTrace`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum TraceProblem {
    /// A record given to the trace writer does not have the shape of the
    /// trace's header: another sim's or another controller's.
    RecordShape {
        /// The header's (nq, nv, nu).
        header: (usize, usize, usize),
        /// The header's target columns.
        header_columns: Vec<String>,
        /// The record's (nq, nv, nu).
        record: (usize, usize, usize),
        /// The record's target columns.
        record_columns: Vec<String>,
    },
    /// A target column names a dof the trace's model does not have.
    TargetDof {
        /// The dof.
        dof: usize,
        /// The trace's `nv`.
        nv: usize,
    },
    /// The time goes back: more than one run's rows (rendering).
    TimeGoesBack {
        /// The 1-based row where it does.
        row: usize,
        /// The row's time.
        time: f64,
        /// The time of the row before.
        after: f64,
    },
    /// No rows to render.
    NoRows,
    /// A row's qpos has an entry beyond MuJoCo's bound on a state
    /// (`mjMAXVAL`), which nothing drawn would show (rendering).
    QposBeyondBound {
        /// The row's time.
        time: f64,
        /// The qpos entry.
        index: usize,
        /// Its value.
        value: f64,
        /// The bound.
        bound: f64,
    },
}

impl TraceProblem {
    fn message(&self, path: &str) -> String {
        match self {
            TraceProblem::RecordShape {
                header,
                header_columns,
                record,
                record_columns,
            } => format!(
                "the trace {path}: its header has nq, nv, nu = {header:?} and target columns \
                 {header_columns:?}, but the record has {record:?} and {record_columns:?}"
            ),
            TraceProblem::TargetDof { dof, nv } => {
                format!("the trace {path}: it has a target of dof {dof}, but nv = {nv}")
            }
            TraceProblem::TimeGoesBack { row, time, after } => format!(
                "trace {path}: its time goes back at row {row} ({time} after {after}); render \
                 one run's trace"
            ),
            TraceProblem::NoRows => format!("trace {path}: it has no rows to render"),
            TraceProblem::QposBeyondBound {
                time,
                index,
                value,
                bound,
            } => format!(
                "{path}: the qpos of the row at time {time}: entry {index} is {}, beyond \
                 MuJoCo's bound on a state ({bound:e}; mj_step resets a state beyond it as a bad \
                 qpos), so nothing drawn would be in view",
                short_number(*value)
            ),
        }
    }
}

/// The option of an [`Error::RenderOption`], with its value.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum RenderOption {
    /// The frame rate of an animation.
    FrameRate(f64),
    /// The frame rate of an animation of this trace, too high for its
    /// span.
    Animation {
        /// The trace.
        trace: std::path::PathBuf,
        /// The frame rate.
        fps: f64,
    },
    /// The time of the frame of a `.png`, outside the trace.
    Time(f64),
    /// A time given for an animation, which shows the whole trace.
    AnimationTime(f64),
    /// A geom or site group, as given.
    Group(String),
}

impl fmt::Display for RenderOption {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RenderOption::FrameRate(fps) => write!(f, "frame rate {fps}"),
            RenderOption::Animation { trace, fps } => write!(
                f,
                "an animation of {} at {fps} frames a second",
                trace.display()
            ),
            RenderOption::Time(t) | RenderOption::AnimationTime(t) => {
                write!(f, "time {}", short_number(*t))
            }
            RenderOption::Group(given) => write!(f, "group {given:?}"),
        }
    }
}

/// What an [`Error::RunOptions`] cannot run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Runner {
    /// A [`Batch`](crate::batch::Batch).
    Batch,
    /// An episode pool ([`crate::episodes`]).
    EpisodePool,
}

impl fmt::Display for Runner {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Runner::Batch => "the batch",
            Runner::EpisodePool => "the episode pool",
        })
    }
}

/// The names of an [`Error::NameCount`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Names {
    /// The demo names of a rollout into a dataset: one per episode.
    DemoNames,
    /// The observation keys of a robomimic dataset: one per observation
    /// term.
    ObservationKeys,
}

impl Names {
    fn message(self, given: usize, expected: usize) -> String {
        match self {
            Names::DemoNames => {
                format!("the demo names ({given}): give one per episode ({expected})")
            }
            Names::ObservationKeys => format!(
                "the observation keys ({given} given): give one per observation term ({expected})"
            ),
        }
    }
}

/// Why an element cannot be used ([`Error::UnusableElement`]).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Unusable {
    /// No actuator drives the joint (robosuite's joint controllers would
    /// write the ctrl of whatever actuator sits at the joint's index).
    NoActuator {
        /// The names of the model's actuators.
        actuators: Vec<String>,
    },
    /// Several actuators drive the joint: name the actuators instead.
    SeveralActuators {
        /// Their names.
        actuators: Vec<String>,
    },
    /// A joint controller's actuator whose transmission is not a joint.
    NotAJointTransmission,
    /// A gripper's actuator whose transmission is neither a joint nor a
    /// tendon.
    NeitherJointNorTendon,
    /// A joint controller's joint that is not 1-DoF (hinge or slide).
    NotOneDof {
        /// Its type.
        found: JointType,
    },
    /// A gripper's actuator that drives a joint that is not a hinge or a
    /// slide.
    GripperJoint {
        /// The joint's type.
        found: JointType,
    },
    /// A joint of the whole-body IK that is not a hinge or a slide.
    IkJoint {
        /// Its type.
        found: JointType,
    },
    /// An actuator without a control range (robosuite reads ctrlrange
    /// regardless, gets (0, 0), and so controls with kp = 0).
    NoControlRange,
    /// The element is listed twice.
    ListedTwice,
    /// A body that is not a mocap body (`<body mocap="true">`).
    NotMocap {
        /// The model's mocap bodies: index and name (empty if unnamed).
        mocap_bodies: Vec<(usize, String)>,
    },
}

impl fmt::Display for Unusable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Unusable::NoActuator { actuators } => write!(
                f,
                "no actuator drives it; the model's actuators are: {}",
                actuators.join(", ")
            ),
            Unusable::SeveralActuators { actuators } => write!(
                f,
                "driven by several actuators ({}); name the actuators instead",
                actuators.join(", ")
            ),
            Unusable::NotAJointTransmission => f.write_str("its transmission is not a joint"),
            Unusable::NeitherJointNorTendon => {
                f.write_str("its transmission is neither a joint nor a tendon")
            }
            Unusable::NotOneDof { found } => write!(
                f,
                "it is a {} joint; joint velocity control needs 1-DoF joints (hinge or slide)",
                found.as_str()
            ),
            Unusable::GripperJoint { found } => write!(
                f,
                "it drives a {} joint; a gripper's actuators drive hinge or slide joints or \
                 tendons",
                found.as_str()
            ),
            Unusable::IkJoint { .. } => {
                f.write_str("the whole-body IK moves hinge and slide joints only")
            }
            Unusable::NoControlRange => f.write_str(
                "it has no control range; set ctrlrange (and ctrllimited=\"true\") in the model",
            ),
            Unusable::ListedTwice => f.write_str("listed twice"),
            Unusable::NotMocap { mocap_bodies } => {
                f.write_str(
                    "not a mocap body (<body mocap=\"true\">); the model's mocap bodies are: ",
                )?;
                if mocap_bodies.is_empty() {
                    return f.write_str("(none)");
                }
                for (i, (id, name)) in mocap_bodies.iter().enumerate() {
                    if i > 0 {
                        f.write_str(", ")?;
                    }
                    write!(f, "{}", ElementLabel(*id, name))?;
                }
                Ok(())
            }
        }
    }
}

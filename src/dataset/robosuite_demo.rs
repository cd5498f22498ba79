//! The reader of robosuite's demo files: [`DemoFile`] and its [`Demo`]s.

use std::path::{Path, PathBuf};

use hdf5::types::{TypeDescriptor, VarLenAscii, VarLenUnicode};
use serde_json::Value;

use crate::config::ControllerConfig;
use crate::error::{Error, Indexed, Result};
use crate::sim::MjModel;

/// The group that holds the demos and the file's attributes.
const DATA: &str = "data";

/// A demo file as robosuite 1.5's `gather_demonstrations_as_hdf5`
/// (robosuite/scripts/collect_human_demonstrations.py) writes it, opened
/// and its layout checked: the group `data`, its attributes and the names
/// of its demos. A demo's datasets are read by [`demo`](Self::demo).
///
/// robosuite's counterpart is the `h5py.File(path)["data"]` that
/// `playback_demonstrations_from_hdf5.py` opens.
///
/// ```no_run
/// use mjcontrol::dataset::DemoFile;
///
/// let file = DemoFile::open("demo.hdf5")?;
/// println!("{} demos of {}", file.demo_names().len(), file.env());
/// let demo = file.demo("demo_1")?;
/// println!("{} actions of {} values", demo.len(), demo.action_dim());
/// # Ok::<(), mjcontrol::Error>(())
/// ```
#[derive(Debug)]
pub struct DemoFile {
    path: PathBuf,
    data: hdf5::Group,
    env: String,
    env_info: Option<String>,
    date: Option<String>,
    time: Option<String>,
    repository_version: Option<String>,
    demos: Vec<String>,
}

impl DemoFile {
    /// Opens a demo file and checks its layout: a group `data` with a
    /// string attribute `env` (robosuite's environment name) and groups
    /// `demo_N`. `env_info`, `date`, `time` and `repository_version` are
    /// read when present (robosuite 1.x writes them all).
    ///
    /// Errors ([`Error::DemoFile`], naming what is missing or wrong): a
    /// path that is not a readable regular file, a file that is not
    /// HDF5, no group `data` (a robomimic dataset, whose `data` has
    /// `env_args` instead of `env`, is said to be one), an attribute that
    /// is not a string, no demo.
    pub fn open(path: impl AsRef<Path>) -> Result<DemoFile> {
        let path = path.as_ref();
        let meta = std::fs::metadata(path).map_err(|source| Error::Io {
            action: "open the demo file",
            path: path.to_owned(),
            source,
        })?;
        if !meta.is_file() {
            // HDF5 would wait for ever on a FIFO.
            return Err(fail(path, "not a regular file".to_owned()));
        }
        let file = hdf5::File::open(path)
            .map_err(|e| fail(path, format!("not an HDF5 file that can be read ({e})")))?;
        let not_robosuite = |why: String| {
            fail(
                path,
                format!(
                    "not a robosuite demo file (collect_human_demonstrations.py's \
                     gather_demonstrations_as_hdf5): {why}"
                ),
            )
        };
        if !file.link_exists(DATA) {
            let top = file.member_names().unwrap_or_default();
            return Err(not_robosuite(format!(
                "it has no group \"data\" (its top level holds: {})",
                listed(&top)
            )));
        }
        let data = file
            .group(DATA)
            .map_err(|e| not_robosuite(format!("\"data\" is not a group ({e})")))?;
        let attr = |name: &str| read_string_attr(path, &data, "data", name);
        let Some(env) = attr("env")? else {
            let attrs = data.attr_names().unwrap_or_default();
            let hint = if attrs.iter().any(|a| a == "env_args") {
                "; it has env_args: a robomimic dataset, not robosuite's demo file"
            } else {
                ""
            };
            return Err(not_robosuite(format!(
                "group \"data\" has no attribute \"env\" (its attributes: {}){hint}",
                listed(&attrs)
            )));
        };
        let mut demos: Vec<(u64, String)> = Vec::new();
        let members = data
            .member_names()
            .map_err(|e| fail(path, format!("cannot list group \"data\" ({e})")))?;
        for name in members {
            let number = name.strip_prefix("demo_").and_then(|n| n.parse().ok());
            if let Some(number) = number {
                if data.group(&name).is_ok() {
                    demos.push((number, name));
                }
            }
        }
        if demos.is_empty() {
            return Err(not_robosuite(
                "group \"data\" holds no demo_N group (robosuite saves successful demos only)"
                    .to_owned(),
            ));
        }
        // demo_2 before demo_10, as robosuite numbers them.
        demos.sort();
        Ok(DemoFile {
            path: path.to_owned(),
            env,
            env_info: attr("env_info")?,
            date: attr("date")?,
            time: attr("time")?,
            repository_version: attr("repository_version")?,
            demos: demos.into_iter().map(|(_, name)| name).collect(),
            data,
        })
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// `data.attrs["env"]`: the environment's class name (`Lift`).
    pub fn env(&self) -> &str {
        &self.env
    }

    /// `data.attrs["env_info"]`, the JSON text robosuite's collection
    /// script writes (`{"env_name", "robots", "controller_configs"}`).
    pub fn env_info(&self) -> Option<&str> {
        self.env_info.as_deref()
    }

    /// `data.attrs["date"]` (robosuite's `month-day-year`).
    pub fn date(&self) -> Option<&str> {
        self.date.as_deref()
    }

    /// `data.attrs["time"]` (robosuite's `hour:minute:second`).
    pub fn time(&self) -> Option<&str> {
        self.time.as_deref()
    }

    /// `data.attrs["repository_version"]`: the robosuite version that
    /// wrote the file.
    pub fn repository_version(&self) -> Option<&str> {
        self.repository_version.as_deref()
    }

    /// The demos' names (`demo_1`, `demo_2`, ...), in robosuite's
    /// numbering order.
    pub fn demo_names(&self) -> &[String] {
        &self.demos
    }

    /// `env_info["robots"]`: the robot names the demos were recorded with.
    ///
    /// Errors: no `env_info`, not JSON, no `robots` list of strings.
    pub fn robots(&self) -> Result<Vec<String>> {
        let info = self.env_info_json()?;
        let robots = match info.get("robots") {
            Some(Value::String(one)) => Some(vec![one.clone()]),
            Some(Value::Array(all)) => all
                .iter()
                .map(|r| r.as_str().map(str::to_owned))
                .collect::<Option<Vec<_>>>(),
            _ => None,
        };
        robots.ok_or_else(|| {
            fail(
                &self.path,
                "data.attrs[\"env_info\"] has no \"robots\" list of names".to_owned(),
            )
        })
    }

    /// The controller stack the demos were recorded with:
    /// `env_info["controller_configs"]`, robosuite's composite controller
    /// config (as `load_composite_controller_config` returned it), read
    /// with robosuite's JSON semantics by
    /// [`ControllerConfig::from_json_str`]. robosuite's counterpart is
    /// `suite.make(**env_info)` building the robot's controllers.
    ///
    /// Errors: no `env_info`, not JSON, no `controller_configs` object (or
    /// a list of several, one per robot: one robot is replayed), an
    /// invalid config.
    pub fn controller_config(&self) -> Result<ControllerConfig> {
        let info = self.env_info_json()?;
        let config = match info.get("controller_configs") {
            Some(Value::Array(list)) if list.len() == 1 => &list[0],
            Some(Value::Array(list)) => {
                return Err(fail(
                    &self.path,
                    format!(
                        "env_info's controller_configs is a list of {} configs, one per robot; \
                         a replay drives one robot",
                        list.len()
                    ),
                ))
            }
            Some(config @ Value::Object(_)) => config,
            _ => {
                return Err(fail(
                    &self.path,
                    "data.attrs[\"env_info\"] has no \"controller_configs\" object".to_owned(),
                ))
            }
        };
        let origin = format!(
            "{}: data.attrs[\"env_info\"].controller_configs",
            self.path.display()
        );
        ControllerConfig::from_json_str(&config.to_string(), &origin)
    }

    /// `env_info` parsed.
    fn env_info_json(&self) -> Result<Value> {
        let text = self.env_info.as_deref().ok_or_else(|| {
            fail(
                &self.path,
                "group \"data\" has no attribute \"env_info\" (the environment's arguments, \
                 which robosuite's collection script writes)"
                    .to_owned(),
            )
        })?;
        serde_json::from_str(text).map_err(|e| {
            fail(
                &self.path,
                format!("data.attrs[\"env_info\"] is not JSON ({e})"),
            )
        })
    }

    /// Reads one demo: `data/<name>`'s `states` and `actions` datasets and
    /// its `model_file` attribute. robosuite's counterpart is
    /// `f["data/demo_1/states"][()]` and its siblings.
    ///
    /// Errors: no such demo ([`Error::UnknownDemo`], listing the file's);
    /// a missing dataset or attribute, a dataset that is not a 2-D array
    /// of numbers, no step, states and actions of different lengths, a
    /// number that is not finite ([`Error::DemoFile`]).
    pub fn demo(&self, name: &str) -> Result<Demo> {
        if !self.demos.iter().any(|d| d == name) {
            return Err(Error::UnknownDemo {
                path: self.path.clone(),
                name: name.to_owned(),
                available: self.demos.clone(),
            });
        }
        let at = format!("data/{name}");
        let group = (self.data.group(name))
            .map_err(|e| fail(&self.path, format!("cannot open group {at} ({e})")))?;
        let model_file =
            read_string_attr(&self.path, &group, &at, "model_file")?.ok_or_else(|| {
                fail(
                    &self.path,
                    format!("group {at} has no attribute \"model_file\" (the scene's MJCF)"),
                )
            })?;
        let (states, state_width) = self.read_table(&group, &at, "states")?;
        let (actions, action_dim) = self.read_table(&group, &at, "actions")?;
        let steps = actions.len() / action_dim;
        if states.len() / state_width != steps {
            return Err(fail(
                &self.path,
                format!(
                    "{at} has {} states and {steps} actions; robosuite records one state \
                     before each action",
                    states.len() / state_width
                ),
            ));
        }
        Ok(Demo {
            name: name.to_owned(),
            model_file,
            states,
            state_width,
            actions,
            action_dim,
        })
    }

    /// A 2-D dataset of numbers, read as `f64`, row-major, and its width.
    fn read_table(&self, group: &hdf5::Group, at: &str, name: &str) -> Result<(Vec<f64>, usize)> {
        let what = format!("{at}/{name}");
        let bad = |reason: String| fail(&self.path, format!("dataset {what}: {reason}"));
        if !group.link_exists(name) {
            let members = group.member_names().unwrap_or_default();
            return Err(fail(
                &self.path,
                format!(
                    "group {at} has no dataset \"{name}\" (it holds: {})",
                    listed(&members)
                ),
            ));
        }
        let dataset = group
            .dataset(name)
            .map_err(|e| bad(format!("not a dataset ({e})")))?;
        let dtype = (dataset.dtype().and_then(|t| t.to_descriptor()))
            .map_err(|e| bad(format!("unreadable type ({e})")))?;
        if !matches!(
            dtype,
            TypeDescriptor::Float(_) | TypeDescriptor::Integer(_) | TypeDescriptor::Unsigned(_)
        ) {
            return Err(bad(format!("holds {dtype}, not numbers")));
        }
        let shape = dataset.shape();
        let [rows, width] = shape[..] else {
            return Err(bad(format!(
                "has shape {shape:?}; robosuite writes a 2-D array (one row per step)"
            )));
        };
        if rows == 0 || width == 0 {
            return Err(bad(format!("has shape {shape:?}: no steps")));
        }
        let values: Vec<f64> = dataset
            .read_raw()
            .map_err(|e| bad(format!("cannot be read as numbers ({e})")))?;
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(bad(format!(
                "row {}, column {} is {}, not a finite number",
                i / width,
                i % width,
                values[i]
            )));
        }
        Ok((values, width))
    }
}

/// One demo of a [`DemoFile`]: robosuite's `data/demo_N` group, read
/// whole: `model_file`, `states` (one row per step, the state before its
/// action: `sim.get_state().flatten()`) and `actions`.
#[derive(Debug, Clone, PartialEq)]
pub struct Demo {
    name: String,
    model_file: String,
    states: Vec<f64>,
    state_width: usize,
    actions: Vec<f64>,
    action_dim: usize,
}

/// One recorded state, split by a model's sizes ([`Demo::state`]):
/// robosuite's `MjSimState.from_flattened`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatState<'a> {
    /// `data.time`.
    pub time: f64,
    /// `data.qpos` (`nq` values).
    pub qpos: &'a [f64],
    /// `data.qvel` (`nv` values).
    pub qvel: &'a [f64],
    /// `data.act` (`na` values) when the state holds them (mujoco-py's
    /// flatten, robosuite before 1.3); empty otherwise.
    pub act: &'a [f64],
}

impl Demo {
    /// The demo's name, e.g. `demo_1`.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The `model_file` attribute: the scene's MJCF as the recording's
    /// MuJoCo saved it (`env.sim.model.get_xml()`).
    pub fn model_file(&self) -> &str {
        &self.model_file
    }

    /// Steps: actions, and states (one before each action).
    pub fn len(&self) -> usize {
        self.actions.len() / self.action_dim
    }

    /// Whether the demo has no step (never, for a demo the reader
    /// returned).
    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }

    /// Values per action row.
    pub fn action_dim(&self) -> usize {
        self.action_dim
    }

    /// Values per state row (`1 + nq + nv` for robosuite 1.5).
    pub fn state_width(&self) -> usize {
        self.state_width
    }

    /// The action rows, in order.
    pub fn actions(&self) -> std::slice::ChunksExact<'_, f64> {
        self.actions.chunks_exact(self.action_dim)
    }

    /// State row `step` as recorded (`None` past the end).
    pub fn state_row(&self, step: usize) -> Option<&[f64]> {
        self.states
            .get(step * self.state_width..(step + 1) * self.state_width)
    }

    /// State `step` split for `model` as robosuite's
    /// `MjSimState.from_flattened` splits it: `time, qpos, qvel`
    /// (robosuite 1.5's `flatten`, `1 + nq + nv` values), or
    /// `time, qpos, qvel, act` (mujoco-py's, `1 + nq + nv + na`).
    ///
    /// Errors: a width that is neither for this model (the model is not
    /// the demo's), a step past the end.
    pub fn state(&self, step: usize, model: &MjModel) -> Result<FlatState<'_>> {
        let (nq, nv, na) = (model.nq(), model.nv(), model.na());
        let width = self.state_width;
        let with_act = na > 0 && width == 1 + nq + nv + na;
        if width != 1 + nq + nv && !with_act {
            return Err(Error::InDemo {
                demo: self.name.clone(),
                source: Box::new(Error::StateWidth { width, nq, nv, na }),
            });
        }
        let row = self.state_row(step).ok_or_else(|| Error::InDemo {
            demo: self.name.clone(),
            source: Box::new(Error::IndexBeyond {
                what: Indexed::DemoState,
                index: step,
                count: self.len(),
            }),
        })?;
        Ok(FlatState {
            time: row[0],
            qpos: &row[1..1 + nq],
            qvel: &row[1 + nq..1 + nq + nv],
            act: if with_act { &row[1 + nq + nv..] } else { &[] },
        })
    }
}

/// robosuite 1.5.2's `init_qpos` of a single-arm robot by its name (as
/// `env_info["robots"]` gives it): the arm's joint positions that
/// `Robot.reset(deterministic=True)` puts the robot at, where its
/// controllers are reset (the OSC's nullspace posture, `initial_joint`).
/// robosuite's counterpart is the robot model class's `init_qpos`
/// property (robosuite/models/robots/manipulators/*.py); `None` for the
/// robots not listed (bimanual, mobile and legged ones among them).
// Jaco's 3.142 is robosuite's number as written, not pi.
#[allow(clippy::approx_constant)]
pub fn robosuite_init_qpos(robot: &str) -> Option<&'static [f64]> {
    use std::f64::consts::PI;
    const PANDA: [f64; 7] = [
        0.0,
        PI / 16.0,
        0.0,
        -PI / 2.0 - PI / 3.0,
        0.0,
        PI - 0.2,
        PI / 4.0,
    ];
    const SAWYER: [f64; 7] = [0.0, -1.18, 0.0, 2.18, 0.0, 0.57, -1.57];
    const IIWA: [f64; 7] = [0.0, 0.650, 0.0, -1.890, 0.0, 0.600, 0.0];
    const JACO: [f64; 7] = [3.192, 3.680, -0.0, 1.170, 0.050, 3.760, 3.142];
    const KINOVA3: [f64; 7] = [0.0, 0.650, 0.0, 1.890, 0.0, 0.600, -PI / 2.0];
    const UR5E: [f64; 6] = [-0.470, -1.735, 2.480, -2.275, -1.590, -1.991];
    match robot {
        "Panda" => Some(&PANDA),
        "Sawyer" => Some(&SAWYER),
        "IIWA" => Some(&IIWA),
        "Jaco" => Some(&JACO),
        "Kinova3" => Some(&KINOVA3),
        "UR5e" => Some(&UR5E),
        _ => None,
    }
}

/// A string attribute of `location` (`None` when it has none): h5py
/// writes a `str` as a variable-length UTF-8 string, `bytes` as ASCII.
fn read_string_attr(
    path: &Path,
    location: &hdf5::Location,
    at: &str,
    name: &str,
) -> Result<Option<String>> {
    if !location
        .attr_names()
        .is_ok_and(|n| n.iter().any(|a| a == name))
    {
        return Ok(None);
    }
    let bad = |reason: String| fail(path, format!("{at}.attrs[{name:?}]: {reason}"));
    let attr = location
        .attr(name)
        .map_err(|e| bad(format!("cannot be opened ({e})")))?;
    let dtype = (attr.dtype().and_then(|t| t.to_descriptor()))
        .map_err(|e| bad(format!("unreadable type ({e})")))?;
    if attr.ndim() != 0 {
        return Err(bad(format!("has shape {:?}, not one string", attr.shape())));
    }
    let text = match dtype {
        TypeDescriptor::VarLenUnicode => attr
            .read_scalar::<VarLenUnicode>()
            .map(|s| s.as_str().to_owned()),
        TypeDescriptor::VarLenAscii => attr
            .read_scalar::<VarLenAscii>()
            .map(|s| s.as_str().to_owned()),
        other => {
            return Err(bad(format!(
                "holds {other}, not a variable-length string as robosuite writes"
            )))
        }
    };
    text.map(Some)
        .map_err(|e| bad(format!("cannot be read ({e})")))
}

/// An [`Error::DemoFile`].
fn fail(path: &Path, reason: String) -> Error {
    Error::DemoFile {
        path: path.to_owned(),
        reason,
    }
}

/// Names for a message: `"a", "b"`, or `(none)`.
fn listed(names: &[String]) -> String {
    if names.is_empty() {
        return "(none)".to_owned();
    }
    let quoted: Vec<String> = names.iter().map(|n| format!("{n:?}")).collect();
    quoted.join(", ")
}

//! `MjModel`, `MjSim`, `State` and `Renderer`: the crate's `sim` and
//! `render` layers.
//!
//! Arrays read from a sim (`qpos`, a Jacobian, a frame) are copies, marked
//! read-only so that an in-place write (`sim.qpos[0] = 1`) raises instead
//! of being lost; writes go through the setters (`sim.qpos = values`),
//! which check the length and reach the sim at once.

use std::path::PathBuf;
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

use mjcontrol::error::ElementKind;
use mjcontrol::render::{Camera, Renderer};
use mjcontrol::sim::{Arena, ArenaSize, State, VelocityFrame};
use mjcontrol::{MjModel, MjSim};
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{shape, IntoPy, NotFoundError};

/// A compiled MuJoCo model (`mjModel`), shared by every sim made from it.
#[pyclass(name = "MjModel", module = "mjcontrol", frozen)]
pub struct PyModel {
    pub(crate) inner: Arc<MjModel>,
}

/// The element kinds by the names Python passes.
fn kind_of(name: &str) -> PyResult<ElementKind> {
    Ok(match name {
        "joint" => ElementKind::Joint,
        "actuator" => ElementKind::Actuator,
        "site" => ElementKind::Site,
        "body" => ElementKind::Body,
        "keyframe" => ElementKind::Keyframe,
        "camera" => ElementKind::Camera,
        "sensor" => ElementKind::Sensor,
        "geom" => ElementKind::Geom,
        other => {
            return Err(NotFoundError::new_err(format!(
                "no element kind {other:?}; the kinds are: joint, actuator, site, body, \
                 keyframe, camera, sensor, geom"
            )))
        }
    })
}

#[pymethods]
impl PyModel {
    /// Loads and compiles an MJCF file (MuJoCo's `mj_loadXML`); `arena`
    /// sizes every sim's room for contacts and constraints before any is
    /// made: "model" (the file's `<size>`) or sizes such as
    /// "njmax=500,nconmax=200" (see the README: robosuite's scenes ask
    /// for 5000 each, about 291 MB per environment).
    #[staticmethod]
    #[pyo3(signature = (path, arena = "model"))]
    fn from_xml_path(path: PathBuf, arena: &str) -> PyResult<PyModel> {
        let arena: Arena = arena.parse().py_err()?;
        let mut model = MjModel::from_xml_path(path).py_err()?;
        let Some(size) = arena.size(model.arena()) else {
            let reason = "\"fit\" needs a warm-up episode, which loading a model has not got: \
                          give sizes, e.g. arena=\"njmax=500,nconmax=200\" (4 times what \
                          MjSim.arena_used reports after a typical episode)"
                .to_owned();
            return Err(mjcontrol::Error::Arena { reason }).py_err();
        };
        model.set_arena(size).py_err()?;
        Ok(PyModel {
            inner: Arc::new(model),
        })
    }

    /// The room each sim of this model gets: `{"njmax", "nconmax",
    /// "nstack"}` (MuJoCo 2.2's `<size>`, or what `arena=` set).
    #[getter]
    fn arena(&self) -> std::collections::BTreeMap<&'static str, usize> {
        arena_dict(self.inner.arena())
    }

    /// Compiles MJCF text (its includes resolved from the current directory).
    #[staticmethod]
    fn from_xml_string(xml: &str) -> PyResult<PyModel> {
        Ok(PyModel {
            inner: Arc::new(MjModel::from_xml_str(xml).py_err()?),
        })
    }

    #[getter]
    fn nq(&self) -> usize {
        self.inner.nq()
    }
    #[getter]
    fn nv(&self) -> usize {
        self.inner.nv()
    }
    #[getter]
    fn nu(&self) -> usize {
        self.inner.nu()
    }
    #[getter]
    fn na(&self) -> usize {
        self.inner.na()
    }
    #[getter]
    fn nbody(&self) -> usize {
        self.inner.nbody()
    }
    #[getter]
    fn njnt(&self) -> usize {
        self.inner.njnt()
    }
    #[getter]
    fn nsite(&self) -> usize {
        self.inner.nsite()
    }
    #[getter]
    fn nsensor(&self) -> usize {
        self.inner.nsensor()
    }
    #[getter]
    fn nkey(&self) -> usize {
        self.inner.nkey()
    }
    #[getter]
    fn timestep(&self) -> f64 {
        self.inner.timestep()
    }
    /// The SHA-256 of the compiled model, as hex: equal for equal models.
    #[getter]
    fn digest(&self) -> String {
        self.inner
            .digest()
            .as_bytes()
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect()
    }

    /// The names of every element of `kind` that has one, in id order.
    fn names(&self, kind: &str) -> PyResult<Vec<String>> {
        Ok(self.inner.names(kind_of(kind)?))
    }
    /// The id of the element of `kind` called `name` (`mj_name2id`).
    fn id(&self, kind: &str, name: &str) -> PyResult<usize> {
        self.inner.id_of(kind_of(kind)?, name).py_err()
    }
    /// The name of element `id` of `kind` (`mj_id2name`; "" when unnamed).
    fn name(&self, kind: &str, id: usize) -> PyResult<String> {
        self.inner.name(kind_of(kind)?, id).py_err()
    }
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.inner.names(ElementKind::Joint)
    }
    #[getter]
    fn actuator_names(&self) -> Vec<String> {
        self.inner.names(ElementKind::Actuator)
    }
    #[getter]
    fn body_names(&self) -> Vec<String> {
        self.inner.names(ElementKind::Body)
    }
    #[getter]
    fn site_names(&self) -> Vec<String> {
        self.inner.names(ElementKind::Site)
    }
    #[getter]
    fn sensor_names(&self) -> Vec<String> {
        self.inner.names(ElementKind::Sensor)
    }
    #[getter]
    fn keyframe_names(&self) -> Vec<String> {
        self.inner.names(ElementKind::Keyframe)
    }
    #[getter]
    fn camera_names(&self) -> Vec<String> {
        self.inner.names(ElementKind::Camera)
    }

    fn __repr__(&self) -> String {
        format!(
            "MjModel(nq={}, nv={}, nu={}, nbody={})",
            self.inner.nq(),
            self.inner.nv(),
            self.inner.nu(),
            self.inner.nbody()
        )
    }
}

/// A copy of `values` as a read-only numpy array.
pub(crate) fn read_only<'py>(
    py: Python<'py>,
    values: &[f64],
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let array = PyArray1::from_slice(py, values);
    array.getattr("flags")?.setattr("writeable", false)?;
    Ok(array)
}

/// Any array-like of numbers as f64 values, flattened: numpy converts it
/// (`numpy.asarray(values, dtype=float64)`), so lists and integer arrays
/// are taken; something that is not numbers is a `ShapeError`.
pub(crate) fn f64_values(values: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    let py = values.py();
    let numpy = py.import("numpy")?;
    let converted = numpy
        .call_method1("asarray", (values, "float64"))
        .map_err(|e| shape(format!("{what}: not an array of numbers ({e})")))?;
    let array = converted
        .cast::<numpy::PyArrayDyn<f64>>()
        .map_err(|e| shape(format!("{what}: {e}")))?;
    Ok(array.to_vec().unwrap_or_else(|_| {
        // Not contiguous: numpy copies it.
        array.to_owned_array().iter().copied().collect()
    }))
}

/// A point's Jacobians `(jacp, jacr)`, each `3 × nv`.
type Jacobians<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

/// A velocity frame by its Python name.
fn frame_of(name: &str) -> PyResult<VelocityFrame> {
    match name {
        "world" => Ok(VelocityFrame::World),
        "local" => Ok(VelocityFrame::Local),
        other => Err(NotFoundError::new_err(format!(
            "no velocity frame {other:?}; the frames are: \"world\", \"local\""
        ))),
    }
}

/// An element id from a name or an id.
fn id_arg(model: &MjModel, kind: ElementKind, key: &Bound<'_, PyAny>) -> PyResult<usize> {
    if let Ok(id) = key.extract::<usize>() {
        return Ok(id);
    }
    let name: String = key
        .extract()
        .map_err(|_| NotFoundError::new_err(format!("a {kind} is named by a str or an int id")))?;
    model.id_of(kind, &name).py_err()
}

/// A simulator: one `mjData` of a model, MuJoCo's errors caught.
#[pyclass(name = "MjSim", module = "mjcontrol", frozen)]
pub struct PySim {
    inner: Mutex<MjSim>,
    renderer: RendererCache,
}

/// A renderer kept for `render` calls, remade when the size changes.
#[derive(Default)]
pub(crate) struct RendererCache(Mutex<Option<Py<PyRenderer>>>);

impl RendererCache {
    /// The kept renderer if it has this size, else a new one (then kept).
    pub(crate) fn get(
        &self,
        py: Python<'_>,
        model: &Arc<MjModel>,
        width: u32,
        height: u32,
    ) -> PyResult<Py<PyRenderer>> {
        let mut cached = self.0.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some(r) = cached.as_ref() {
            if r.bind(py).borrow().size() == (width, height) {
                return Ok(r.clone_ref(py));
            }
        }
        let made = Py::new(py, PyRenderer::make(model, width, height)?)?;
        *cached = Some(made.clone_ref(py));
        Ok(made)
    }
}

impl PySim {
    pub(crate) fn lock(&self) -> MutexGuard<'_, MjSim> {
        // A panic while locked is caught by PyO3 and left the sim as the
        // crate leaves it on an error: usable or poisoned, never torn.
        self.inner.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

#[pymethods]
impl PySim {
    /// A sim of `model`: an `MjModel`, or the path of an MJCF file.
    #[new]
    fn new(model: &Bound<'_, PyAny>) -> PyResult<PySim> {
        let model = if let Ok(m) = model.cast::<PyModel>() {
            Arc::clone(&m.get().inner)
        } else {
            let path: PathBuf = model.extract().map_err(|_| {
                pyo3::exceptions::PyTypeError::new_err(
                    "MjSim(model): model is an MjModel or the path of an MJCF file",
                )
            })?;
            Arc::new(MjModel::from_xml_path(path).py_err()?)
        };
        Ok(PySim::of(MjSim::new(model).py_err()?))
    }

    /// A sim of an MJCF file.
    #[staticmethod]
    fn from_xml_path(path: PathBuf) -> PyResult<PySim> {
        Ok(PySim::of(MjSim::from_xml_path(path).py_err()?))
    }

    /// A sim of MJCF text.
    #[staticmethod]
    fn from_xml_string(xml: &str) -> PyResult<PySim> {
        Ok(PySim::of(MjSim::from_xml_str(xml).py_err()?))
    }

    /// Its model.
    #[getter]
    fn model(&self) -> PyModel {
        PyModel {
            inner: Arc::clone(self.lock().model()),
        }
    }

    /// `n` physics steps (`mj_step`), the GIL released meanwhile.
    #[pyo3(signature = (n = 1))]
    fn step(&self, py: Python<'_>, n: usize) -> PyResult<()> {
        py.detach(|| {
            let mut sim = self.lock();
            (0..n).try_for_each(|_| sim.step())
        })
        .py_err()
    }

    /// `mj_forward`: poses, sensors and contacts of the current state.
    fn forward(&self) -> PyResult<()> {
        self.lock().forward().py_err()
    }

    /// The model's default state (`mj_resetData`).
    fn reset(&self) -> PyResult<()> {
        self.lock().reset().py_err()
    }

    /// A keyframe's state (`mj_resetDataKeyframe`), by name or index.
    fn reset_to_keyframe(&self, key: &Bound<'_, PyAny>) -> PyResult<()> {
        let mut sim = self.lock();
        if let Ok(i) = key.extract::<usize>() {
            return sim.reset_to_keyframe(i).py_err();
        }
        let name: String = key
            .extract()
            .map_err(|_| NotFoundError::new_err("a keyframe is named by a str or an int index"))?;
        sim.reset_to_keyframe(name.as_str()).py_err()
    }

    /// The most of its arena this sim has used since it was made
    /// (`mjData.maxuse_efc`, `maxuse_con`, `maxuse_stack`), as
    /// `MjModel.arena`: what to size `MjModel.from_xml_path(arena=...)`
    /// from.
    #[getter]
    fn arena_used(&self) -> std::collections::BTreeMap<&'static str, usize> {
        arena_dict(self.lock().arena_used())
    }

    /// Simulated time in seconds (`data.time`).
    #[getter]
    fn time(&self) -> f64 {
        self.lock().time()
    }
    #[setter]
    fn set_time(&self, time: f64) -> PyResult<()> {
        self.lock().set_time(time).py_err()
    }

    /// `data.qpos`, a read-only copy; assign to write.
    #[getter]
    fn qpos<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        read_only(py, self.lock().qpos())
    }
    #[setter]
    fn set_qpos(&self, values: &Bound<'_, PyAny>) -> PyResult<()> {
        let values = f64_values(values, "qpos")?;
        write_all(&mut self.lock().qpos_mut()[..], &values, "qpos")
    }
    /// `data.qvel`, a read-only copy; assign to write.
    #[getter]
    fn qvel<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        read_only(py, self.lock().qvel())
    }
    #[setter]
    fn set_qvel(&self, values: &Bound<'_, PyAny>) -> PyResult<()> {
        let values = f64_values(values, "qvel")?;
        write_all(&mut self.lock().qvel_mut()[..], &values, "qvel")
    }
    /// `data.ctrl`, a read-only copy; assign to write (checked to be finite).
    #[getter]
    fn ctrl<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        read_only(py, self.lock().ctrl())
    }
    #[setter]
    fn set_ctrl(&self, values: &Bound<'_, PyAny>) -> PyResult<()> {
        let values = f64_values(values, "ctrl")?;
        self.lock().set_ctrl(&values).py_err()
    }
    /// `data.act`, a read-only copy; assign to write.
    #[getter]
    fn act<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        read_only(py, self.lock().act())
    }
    #[setter]
    fn set_act(&self, values: &Bound<'_, PyAny>) -> PyResult<()> {
        let values = f64_values(values, "act")?;
        write_all(&mut self.lock().act_mut()[..], &values, "act")
    }
    /// `data.sensordata`, a read-only copy.
    #[getter]
    fn sensordata<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        read_only(py, self.lock().sensordata())
    }

    /// A sensor's values, by name or id.
    fn sensor<'py>(
        &self,
        py: Python<'py>,
        sensor: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let sim = self.lock();
        let id = id_arg(sim.model(), ElementKind::Sensor, sensor)?;
        read_only(py, sim.sensor_data(id).py_err()?)
    }

    /// A body's world position (`data.xpos`), by name or id.
    fn body_pos<'py>(
        &self,
        py: Python<'py>,
        body: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let sim = self.lock();
        let id = id_arg(sim.model(), ElementKind::Body, body)?;
        read_only(py, sim.body_xpos(id).py_err()?.coords.as_slice())
    }
    /// A body's world orientation (`data.xquat`, `w x y z`).
    fn body_quat<'py>(
        &self,
        py: Python<'py>,
        body: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let sim = self.lock();
        let id = id_arg(sim.model(), ElementKind::Body, body)?;
        let q = sim.body_xquat(id).py_err()?;
        read_only(py, &[q.w, q.i, q.j, q.k])
    }
    /// A site's world position (`data.site_xpos`).
    fn site_pos<'py>(
        &self,
        py: Python<'py>,
        site: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let sim = self.lock();
        let id = id_arg(sim.model(), ElementKind::Site, site)?;
        read_only(py, sim.site_xpos(id).py_err()?.coords.as_slice())
    }
    /// A site's world orientation matrix (`data.site_xmat`, 3×3 row-major).
    fn site_mat<'py>(
        &self,
        py: Python<'py>,
        site: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let sim = self.lock();
        let id = id_arg(sim.model(), ElementKind::Site, site)?;
        let m = sim.site_xmat(id).py_err()?;
        let rows: Vec<Vec<f64>> = (0..3)
            .map(|r| (0..3).map(|c| m[(r, c)]).collect())
            .collect();
        let array = PyArray2::from_vec2(py, &rows).map_err(|e| shape(e.to_string()))?;
        array.getattr("flags")?.setattr("writeable", false)?;
        Ok(array)
    }
    /// A body's velocity `[angular; linear]` (`mj_objectVelocity`), in
    /// `"world"` or `"local"` axes.
    #[pyo3(signature = (body, frame = "world"))]
    fn body_velocity<'py>(
        &self,
        py: Python<'py>,
        body: &Bound<'_, PyAny>,
        frame: &str,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let sim = self.lock();
        let id = id_arg(sim.model(), ElementKind::Body, body)?;
        read_only(py, &sim.body_velocity(id, frame_of(frame)?).py_err()?)
    }
    /// A site's velocity `[angular; linear]`, in `"world"` or `"local"` axes.
    #[pyo3(signature = (site, frame = "world"))]
    fn site_velocity<'py>(
        &self,
        py: Python<'py>,
        site: &Bound<'_, PyAny>,
        frame: &str,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let sim = self.lock();
        let id = id_arg(sim.model(), ElementKind::Site, site)?;
        read_only(py, &sim.site_velocity(id, frame_of(frame)?).py_err()?)
    }
    /// A site's Jacobians `(jacp, jacr)`, each 3×nv (`mj_jacSite`).
    fn site_jacobian<'py>(
        &self,
        py: Python<'py>,
        site: &Bound<'_, PyAny>,
    ) -> PyResult<Jacobians<'py>> {
        let sim = self.lock();
        let id = id_arg(sim.model(), ElementKind::Site, site)?;
        let nv = sim.model().nv();
        let (mut jacp, mut jacr) = (vec![0.0; 3 * nv], vec![0.0; 3 * nv]);
        sim.site_jacobian(id, &mut jacp, &mut jacr).py_err()?;
        Ok((matrix(py, jacp, nv)?, matrix(py, jacr, nv)?))
    }
    /// A body's Jacobians `(jacp, jacr)` at its frame's origin (`mj_jacBody`).
    fn body_jacobian<'py>(
        &self,
        py: Python<'py>,
        body: &Bound<'_, PyAny>,
    ) -> PyResult<Jacobians<'py>> {
        let sim = self.lock();
        let id = id_arg(sim.model(), ElementKind::Body, body)?;
        let nv = sim.model().nv();
        let (mut jacp, mut jacr) = (vec![0.0; 3 * nv], vec![0.0; 3 * nv]);
        sim.body_jacobian(id, &mut jacp, &mut jacr).py_err()?;
        Ok((matrix(py, jacp, nv)?, matrix(py, jacr, nv)?))
    }

    /// The contacts the last collision detection found, each a dict:
    /// `geom1`, `geom2`, `body1`, `body2` (ids), `dist`, `pos` (3),
    /// `normal` (3), `force` (6: normal, two tangent, three torsional and
    /// rolling, in the contact frame; `mj_contactForce`).
    fn contacts<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let sim = self.lock();
        let model = sim.model();
        let mut out = Vec::new();
        for contact in sim.contacts().py_err()? {
            let dict = PyDict::new(py);
            dict.set_item("geom1", contact.geom1())?;
            dict.set_item("geom2", contact.geom2())?;
            dict.set_item("body1", model.geom_body(contact.geom1()).py_err()?)?;
            dict.set_item("body2", model.geom_body(contact.geom2()).py_err()?)?;
            dict.set_item("dist", contact.dist())?;
            dict.set_item("pos", read_only(py, contact.pos().coords.as_slice())?)?;
            dict.set_item("normal", read_only(py, contact.normal().as_slice())?)?;
            dict.set_item("force", read_only(py, &contact.force())?)?;
            out.push(dict);
        }
        Ok(out)
    }

    /// A snapshot of the whole simulation state (bit-identical on restore).
    fn get_state(&self) -> PyState {
        PyState {
            inner: self.lock().state(),
        }
    }

    /// Restores a `get_state` snapshot of a sim of the same model.
    fn set_state(&self, state: &PyState) -> PyResult<()> {
        self.lock().restore_state(&state.inner).py_err()
    }

    /// An image of the current state, `height × width × 3` `uint8`, from a
    /// model camera (by name) or, with `camera=None`, the free camera
    /// framed on the model. MuJoCo's own renderer, headless (EGL); the
    /// renderer is kept between calls of one size.
    #[pyo3(signature = (width = 640, height = 480, camera = None))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        width: u32,
        height: u32,
        camera: Option<String>,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let model = Arc::clone(self.lock().model());
        let renderer = self.renderer.get(py, &model, width, height)?;
        let mut renderer = renderer.bind(py).borrow_mut();
        renderer.draw(py, &self.lock(), camera)
    }

    fn __repr__(&self) -> String {
        let sim = self.lock();
        format!(
            "MjSim(time={}, nq={}, nu={})",
            sim.time(),
            sim.model().nq(),
            sim.model().nu()
        )
    }
}

impl PySim {
    pub(crate) fn of(sim: MjSim) -> PySim {
        PySim {
            inner: Mutex::new(sim),
            renderer: RendererCache::default(),
        }
    }
}

/// `values` into `into`, all of it, or an error that writes nothing.
fn write_all(into: &mut [f64], values: &[f64], what: &str) -> PyResult<()> {
    if into.len() != values.len() {
        return Err(shape(format!(
            "{what}: expected {} values, got {}",
            into.len(),
            values.len()
        )));
    }
    into.copy_from_slice(values);
    Ok(())
}

/// Row-major `values` as a read-only `rows × cols` array.
fn matrix(py: Python<'_>, values: Vec<f64>, cols: usize) -> PyResult<Bound<'_, PyArray2<f64>>> {
    let rows = values.len() / cols.max(1);
    let array = PyArray1::from_vec(py, values).reshape([rows, cols])?;
    array.getattr("flags")?.setattr("writeable", false)?;
    Ok(array)
}

/// A saved simulation state (`MjSim.get_state`): time, qpos, qvel, act,
/// ctrl, warm start, mocap poses, user data and applied forces, with the
/// digest of its model. Pickles bit for bit.
#[pyclass(name = "State", module = "mjcontrol", frozen)]
pub struct PyState {
    pub(crate) inner: State,
}

#[pymethods]
impl PyState {
    #[getter]
    fn time(&self) -> f64 {
        self.inner.time()
    }
    #[getter]
    fn qpos<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        read_only(py, self.inner.qpos())
    }
    #[getter]
    fn qvel<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        read_only(py, self.inner.qvel())
    }
    #[getter]
    fn act<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        read_only(py, self.inner.act())
    }
    #[getter]
    fn ctrl<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        read_only(py, self.inner.ctrl())
    }
    /// The state as JSON text (numbers written to round-trip exactly).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.inner)
            .map_err(|e| crate::errors::MjcontrolError::new_err(e.to_string()))
    }
    /// A state from `to_json`'s text.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<PyState> {
        serde_json::from_str(text)
            .map(|inner| PyState { inner })
            .map_err(|e| crate::errors::ShapeError::new_err(format!("not a saved state: {e}")))
    }
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyState>()
            .is_ok_and(|o| o.get().inner == self.inner)
    }
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let from_json = slf.get_type().getattr("from_json")?;
        Ok((from_json, (slf.get().to_json()?,)))
    }
    fn __repr__(&self) -> String {
        format!(
            "State(time={}, nq={})",
            self.inner.time(),
            self.inner.qpos().len()
        )
    }
}

/// MuJoCo's renderer on an offscreen EGL context, for one model and size.
/// Bound to the thread that made it (its OpenGL context is).
#[pyclass(name = "Renderer", module = "mjcontrol", unsendable)]
pub struct PyRenderer {
    inner: Renderer,
}

impl PyRenderer {
    fn make(model: &Arc<MjModel>, width: u32, height: u32) -> PyResult<PyRenderer> {
        Ok(PyRenderer {
            inner: Renderer::new(model, width, height).py_err()?,
        })
    }
    fn size(&self) -> (u32, u32) {
        self.inner.size()
    }
    pub(crate) fn draw<'py>(
        &mut self,
        py: Python<'py>,
        sim: &MjSim,
        camera: Option<String>,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let camera = camera.map_or_else(Camera::default, Camera::Model);
        let frame = self.inner.render(sim, &camera).py_err()?;
        let (w, h) = (frame.width() as usize, frame.height() as usize);
        PyArray1::from_slice(py, frame.rgb()).reshape([h, w, 3])
    }
}

#[pymethods]
impl PyRenderer {
    /// A renderer of `model`'s scenes, `width × height` pixels.
    #[new]
    fn new(model: &PyModel, width: u32, height: u32) -> PyResult<PyRenderer> {
        PyRenderer::make(&model.inner, width, height)
    }
    /// An image of `sim`'s current state, `height × width × 3` `uint8`.
    #[pyo3(signature = (sim, camera = None))]
    fn render<'py>(
        &mut self,
        py: Python<'py>,
        sim: &PySim,
        camera: Option<String>,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let sim = sim.lock();
        self.draw(py, &sim, camera)
    }
    #[getter]
    fn width(&self) -> u32 {
        self.size().0
    }
    #[getter]
    fn height(&self) -> u32 {
        self.size().1
    }
}

/// An arena size as a dict.
fn arena_dict(size: ArenaSize) -> std::collections::BTreeMap<&'static str, usize> {
    [
        ("njmax", size.njmax),
        ("nconmax", size.nconmax),
        ("nstack", size.nstack),
    ]
    .into_iter()
    .collect()
}

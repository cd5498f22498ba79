//! `BatchCore`: the crate's `Batch` with observations declared by name,
//! the engine under `mjcontrol.VectorEnv` (python/mjcontrol/vector.py,
//! which adds Gymnasium's semantics: spaces, rewards, autoreset, infos).
//!
//! Every call that steps or resets releases the GIL while the batch's
//! threads work, and writes into arrays the caller owns (no Python object
//! is made per step but the list of failed environments, empty when none
//! failed).

use std::sync::{Arc, Mutex, PoisonError};

use mjcontrol::batch::{Batch, BatchError, Env};
use mjcontrol::observation::ObservationSpec;
use mjcontrol::sim::JointType;
use mjcontrol::{Error, MjModel};
use numpy::{PyArray1, PyArray3, PyReadonlyArray2, PyReadwriteArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::control::PyConfig;
use crate::errors::{batch_to_py, closed, shape, to_py, IntoPy, NotFoundError};
use crate::sim::{read_only, PyModel, PyState, RendererCache};

/// The environments that failed in a call: `(index, error text)`.
type Failures = Vec<(usize, String)>;

/// A batch of controlled sims of one model, stepped on threads.
#[pyclass(name = "BatchCore", module = "mjcontrol._core", frozen)]
pub struct PyBatch {
    /// `None` once closed.
    inner: Mutex<Option<Batch>>,
    spec: Arc<ObservationSpec>,
    num_envs: usize,
    action_dim: usize,
    control_freq: f64,
    threads: usize,
    action_bounds: (Vec<f64>, Vec<f64>),
    action_names: Vec<String>,
    model: Arc<MjModel>,
    renderer: RendererCache,
}

impl PyBatch {
    /// `f` on the batch, or `ClosedError` once it is closed.
    fn with_batch<T>(&self, f: impl FnOnce(&mut Batch) -> PyResult<T>) -> PyResult<T> {
        let mut guard = self.inner.lock().unwrap_or_else(PoisonError::into_inner);
        match guard.as_mut() {
            Some(batch) => f(batch),
            None => Err(closed("the batch")),
        }
    }

    /// Environment `i` of `batch`, or the crate's error naming the count.
    fn env<'b>(&self, batch: &'b Batch, i: usize) -> PyResult<&'b Env> {
        batch.env(i).ok_or_else(|| {
            to_py(&Error::NoSuchEnvironment {
                index: i,
                count: self.num_envs,
            })
        })
    }

    /// `actions` checked to be `num_envs × action_dim` and C-contiguous.
    fn check_actions<'a>(&self, actions: &'a PyReadonlyArray2<'_, f64>) -> PyResult<&'a [f64]> {
        let want = [self.num_envs, self.action_dim];
        if actions.shape() != want {
            return Err(shape(format!(
                "the actions have shape {:?}, not (num_envs, action_dim) = {want:?}",
                actions.shape()
            )));
        }
        actions
            .as_slice()
            .map_err(|_| shape("the actions are not C-contiguous".to_owned()))
    }

    /// `obs` checked to be the `num_envs × obs_dim` C-contiguous array the
    /// observations are written into.
    fn check_obs<'a>(&self, obs: &'a mut PyReadwriteArray2<'_, f64>) -> PyResult<&'a mut [f64]> {
        let want = [self.num_envs, self.spec.dim()];
        if obs.shape() != want {
            return Err(shape(format!(
                "the observation buffer has shape {:?}, not {want:?}",
                obs.shape()
            )));
        }
        obs.as_slice_mut()
            .map_err(|_| shape("the observation buffer is not C-contiguous".to_owned()))
    }
}

/// The failures of a batch call, or the error that refused the whole call.
fn failures(result: Result<(), BatchError>) -> PyResult<Failures> {
    match result {
        Ok(()) => Ok(Vec::new()),
        Err(BatchError::Envs(envs)) => {
            Ok(envs.iter().map(|e| (e.index, e.error.chain())).collect())
        }
        Err(other) => Err(batch_to_py(&other)),
    }
}

/// SplitMix64: the start-state noise of an episode, from its seed.
struct SplitMix(u64);

impl SplitMix {
    /// Uniform in [-1, 1).
    fn next_symmetric(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        // The top 53 bits as a fraction in [0, 1).
        2.0 * ((z >> 11) as f64 / (1u64 << 53) as f64) - 1.0
    }
}

#[pymethods]
impl PyBatch {
    /// `num_envs` sims of `model`, each with the loop of `config`, started
    /// from `keyframe` (a name or index; the model's defaults when None),
    /// with `init_noise` (robosuite's uniform `initialization_noise`
    /// magnitude, in radians or metres) added to every hinge and slide
    /// joint at each episode's start, drawn from the episode's seed.
    #[new]
    #[pyo3(signature = (model, config, num_envs, *, threads = None, observations = Vec::new(), keyframe = None, seed = 0, init_noise = 0.0, control_freq = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        model: &PyModel,
        config: &PyConfig,
        num_envs: usize,
        threads: Option<usize>,
        observations: Vec<String>,
        keyframe: Option<&Bound<'_, PyAny>>,
        seed: u64,
        init_noise: f64,
        control_freq: Option<f64>,
    ) -> PyResult<PyBatch> {
        let model = Arc::clone(&model.inner);
        let spec = Arc::new(ObservationSpec::new(&model, &observations).py_err()?);
        if !(init_noise.is_finite() && init_noise >= 0.0) {
            return Err(shape(format!(
                "init_noise is {init_noise}; it is a magnitude: a finite number >= 0"
            )));
        }
        let mut builder = Batch::builder(Arc::clone(&model), config.inner.clone())
            .envs(num_envs)
            .seed(seed);
        if let Some(threads) = threads {
            builder = builder.threads(threads);
        }
        if let Some(hz) = control_freq {
            builder = builder.control_freq(hz);
        }
        if let Some(key) = keyframe {
            builder = match key.extract::<usize>() {
                Ok(i) => builder.keyframe(i),
                Err(_) => {
                    let name: String = key.extract().map_err(|_| {
                        NotFoundError::new_err("a keyframe is named by a str or an int index")
                    })?;
                    // Checked here, so the error lists the model's keyframes.
                    model.keyframe_id(&name).py_err()?;
                    builder.keyframe(name.as_str())
                }
            };
        }
        if init_noise > 0.0 {
            let mut addresses = Vec::new();
            for joint in 0..model.njnt() {
                if matches!(
                    model.joint_type(joint).py_err()?,
                    JointType::Hinge | JointType::Slide
                ) {
                    addresses.push(model.joint_qpos_addr(joint).py_err()?);
                }
            }
            builder = builder.init(move |episode, sim| {
                let mut noise = SplitMix(episode.seed);
                let qpos = sim.qpos_mut();
                for &adr in &addresses {
                    qpos[adr] += init_noise * noise.next_symmetric();
                }
                Ok(())
            });
        }
        let hook_spec = Arc::clone(&spec);
        builder = builder.after_step(spec.dim(), move |step| {
            hook_spec.fill(step.sim, step.observation)
        });
        let batch = builder.build().map_err(|e| batch_to_py(&e))?;
        let (low, high) = batch.action_bounds();
        Ok(PyBatch {
            spec,
            num_envs: batch.num_envs(),
            action_dim: batch.action_dim(),
            control_freq: batch.env(0).map_or(0.0, |e| e.control().control_freq()),
            threads: batch.threads(),
            action_bounds: (low.to_vec(), high.to_vec()),
            action_names: batch.action_names().to_vec(),
            model,
            renderer: RendererCache::default(),
            inner: Mutex::new(Some(batch)),
        })
    }

    /// One policy step of every live environment, row `i` of `actions`
    /// (`num_envs × action_dim`, float64, C-contiguous) to environment `i`;
    /// the observations are written into `obs`. Returns None, or the
    /// environments that failed, `(index, error)`: they are skipped until
    /// reset (None rather than an empty list: a step makes no object).
    fn step(
        &self,
        py: Python<'_>,
        actions: PyReadonlyArray2<'_, f64>,
        mut obs: PyReadwriteArray2<'_, f64>,
    ) -> PyResult<Option<Failures>> {
        let actions = self.check_actions(&actions)?;
        let obs = self.check_obs(&mut obs)?;
        self.with_batch(|batch| {
            let result = py.detach(|| {
                let stepped = batch.step(actions);
                batch.fill_observations(obs).map(|()| stepped)
            });
            let failed = failures(result.py_err()?)?;
            Ok((!failed.is_empty()).then_some(failed))
        })
    }

    /// For benchmarks: `n` steps as `step` runs them (the batch's step,
    /// then the observations copied into `obs`), timed in Rust without
    /// returning to Python between them; returns the seconds they took.
    /// What `step` costs beyond this is the bindings' own.
    fn time_steps(
        &self,
        py: Python<'_>,
        actions: PyReadonlyArray2<'_, f64>,
        mut obs: PyReadwriteArray2<'_, f64>,
        n: usize,
    ) -> PyResult<f64> {
        let actions = self.check_actions(&actions)?;
        let obs = self.check_obs(&mut obs)?;
        self.with_batch(|batch| {
            let timed: Result<f64, String> = py.detach(|| {
                let started = std::time::Instant::now();
                for _ in 0..n {
                    batch.step(actions).map_err(|e| e.to_string())?;
                    batch.fill_observations(obs).map_err(|e| e.chain())?;
                }
                Ok(started.elapsed().as_secs_f64())
            });
            timed.map_err(crate::errors::MjcontrolError::new_err)
        })
    }

    /// Resets every environment (with `seed`: as a batch of that seed
    /// starts, whatever ran before) and writes their first observations.
    #[pyo3(signature = (obs, seed = None))]
    fn reset(
        &self,
        py: Python<'_>,
        mut obs: PyReadwriteArray2<'_, f64>,
        seed: Option<u64>,
    ) -> PyResult<Failures> {
        let obs = self.check_obs(&mut obs)?;
        self.with_batch(|batch| {
            let result = py.detach(|| {
                let reset = match seed {
                    Some(seed) => batch.reset_with_seed(seed),
                    None => batch.reset(),
                };
                batch.fill_observations(obs).map(|()| reset)
            });
            failures(result.py_err()?)
        })
    }

    /// Resets the environments `indices` (each into its next episode) and
    /// writes their first observations into their rows of `obs`.
    fn reset_envs(
        &self,
        py: Python<'_>,
        indices: Vec<usize>,
        mut obs: PyReadwriteArray2<'_, f64>,
    ) -> PyResult<Failures> {
        let obs = self.check_obs(&mut obs)?;
        self.with_batch(|batch| {
            let result = py.detach(|| {
                let mut failed = Vec::new();
                for &i in &indices {
                    if let Err(e) = batch.reset_env(i) {
                        failed.push(e);
                    }
                }
                batch.fill_observations(obs).map(|()| failed)
            });
            let mut out = Vec::new();
            for error in result.py_err()? {
                out.extend(failures(Err(error))?);
            }
            Ok(out)
        })
    }

    /// Environment `i`'s simulation state.
    fn get_state(&self, i: usize) -> PyResult<PyState> {
        self.with_batch(|batch| {
            Ok(PyState {
                inner: self.env(batch, i)?.sim().state(),
            })
        })
    }

    /// An image of environment `i`'s current state, `height × width × 3`
    /// `uint8` (see `MjSim.render`); the renderer is kept between calls
    /// of one size.
    #[pyo3(signature = (i, width, height, camera = None))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        i: usize,
        width: u32,
        height: u32,
        camera: Option<String>,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        self.with_batch(|batch| {
            let sim = self.env(batch, i)?.sim();
            let renderer = self.renderer.get(py, &self.model, width, height)?;
            let mut renderer = renderer.bind(py).borrow_mut();
            renderer.draw(py, sim, camera)
        })
    }

    /// Stops the worker threads and frees the sims; later calls raise
    /// `ClosedError`. Closing twice is allowed.
    fn close(&self, py: Python<'_>) {
        let batch = self
            .inner
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .take();
        py.detach(move || drop(batch));
    }

    #[getter]
    fn closed(&self) -> bool {
        self.inner
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .is_none()
    }
    #[getter]
    fn num_envs(&self) -> usize {
        self.num_envs
    }
    #[getter]
    fn action_dim(&self) -> usize {
        self.action_dim
    }
    /// Policy steps per second.
    #[getter]
    fn control_freq(&self) -> f64 {
        self.control_freq
    }
    #[getter]
    fn obs_dim(&self) -> usize {
        self.spec.dim()
    }
    /// The threads stepping the batch, the calling one included.
    #[getter]
    fn threads(&self) -> usize {
        self.threads
    }
    #[getter]
    fn action_low<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        read_only(py, &self.action_bounds.0)
    }
    #[getter]
    fn action_high<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        read_only(py, &self.action_bounds.1)
    }
    #[getter]
    fn action_names(&self) -> Vec<String> {
        self.action_names.clone()
    }
    /// A name per observation column.
    #[getter]
    fn obs_names(&self) -> Vec<String> {
        self.spec.names()
    }
    /// Each observation term and its columns, `(term, start, stop)`.
    #[getter]
    fn obs_terms(&self) -> Vec<(String, usize, usize)> {
        self.spec
            .terms()
            .iter()
            .map(|t| (t.text().to_owned(), t.columns().start, t.columns().end))
            .collect()
    }
    /// The batch's model.
    #[getter]
    fn model(&self) -> PyModel {
        PyModel {
            inner: Arc::clone(&self.model),
        }
    }
}

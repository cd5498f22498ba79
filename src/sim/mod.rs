//! The simulator: a compiled model ([`MjModel`]) and its state ([`MjSim`]).
//!
//! This module is the only code that touches `mjData` and holds the
//! crate's `unsafe` code, but for the renderer's own context and EGL
//! calls (`render`); every other module forbids `unsafe`. Every MuJoCo
//! call that can raise a MuJoCo error runs through the guard, so MuJoCo
//! never exits the process: the error comes back as [`Error::Mujoco`] and
//! the simulation is marked poisoned until [`MjSim::reset`].

pub mod arena;
pub mod cache;
pub(crate) mod guard;
mod model;
mod warnings;

use std::ptr::{self, NonNull};
use std::sync::Arc;

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, UnitQuaternion};

pub use arena::{Arena, ArenaSize};
pub use cache::{CacheUse, ModelCache};
pub use model::{mujoco_version, Integrator, JointIndexes, JointType, MjModel, ModelDigest};
/// The raw MuJoCo 2.2.2 bindings (`mujoco-sys`), for the pointers of
/// [`MjSim::raw`].
pub use mujoco_sys as sys;
pub use state::State;
pub use views::{Contact, VelocityFrame};
pub use warnings::{Warning, WarningKind};

use crate::error::{check_values, ElementKind, Error, Indexed, Result};
use warnings::WarningLog;

/// A keyframe, by name or by index.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Keyframe<'a> {
    /// The `name` attribute of a `<key>`.
    Name(&'a str),
    /// The keyframe's index in the model.
    Index(usize),
}

impl<'a> From<&'a str> for Keyframe<'a> {
    fn from(name: &'a str) -> Self {
        Keyframe::Name(name)
    }
}

impl From<usize> for Keyframe<'_> {
    fn from(index: usize) -> Self {
        Keyframe::Index(index)
    }
}

/// A MuJoCo simulation: a shared compiled model and the data (`mjData`) it
/// owns; robosuite's `MjSim` (`sim.model`, `sim.data`).
///
/// Model queries go through [`model`](Self::model), as robosuite's
/// `sim.model`: `sim.model().joint_id("joint1")`, `sim.model().nq()`.
///
/// It is `Send` (it can move to another thread) but not `Sync`: one thread
/// at a time steps it.
///
/// # When views are fresh
///
/// What MuJoCo derives from the state (body, geom and site poses, centres
/// of mass, Jacobians, body and site velocities, sensors, contacts and
/// their forces, `qacc`, `qfrc_bias`, the mass matrix) is what the last
/// call that computes it left, not a function of the current `qpos` and
/// `qvel`:
/// - [`step`](Self::step) runs `mj_forward` on the state it starts from,
///   then integrates: afterwards every derived value is that of the start
///   of the step, one step behind `qpos`.
/// - [`step1`](Self::step1) computes the position and velocity stages
///   (poses, Jacobians, velocities, contacts, position and velocity
///   sensors) of the current state; [`step2`](Self::step2) the rest
///   (`qacc`, contact forces, acceleration and force sensors), then
///   integrates.
/// - After [`ControlLoop::policy_step`](crate::ControlLoop::policy_step)
///   (`mj_step1`, control, `mj_step2` per substep) they are those of the
///   start of its last substep, as robosuite sees them with
///   `lite_physics`.
/// - [`forward`](Self::forward) makes all of them fresh;
///   [`refresh_kinematics`](Self::refresh_kinematics) only poses,
///   Jacobians and body and site velocities, for less.
///
/// Writing `qpos`, `qvel`, mocap poses or the time changes none of them
/// until one of these calls.
///
/// ```compile_fail
/// fn shared_between_threads<T: Sync>() {}
/// shared_between_threads::<mjcontrol::MjSim>();
/// ```
///
/// ```
/// use mjcontrol::sim::MjSim;
/// let xml = r#"<mujoco><worldbody><body><joint name="hinge" type="hinge"/>
///              <geom size="0.1" mass="1"/></body></worldbody></mujoco>"#;
/// let mut sim = MjSim::from_xml_str(xml)?;
/// sim.qvel_mut()[0] = 1.0;
/// sim.step()?;
/// assert_eq!(sim.model().joint_id("hinge")?, 0);
/// assert!(sim.qpos()[0] > 0.0);
/// # Ok::<(), mjcontrol::Error>(())
/// ```
pub struct MjSim {
    model: Arc<MjModel>,
    data: NonNull<sys::mjData>,
    poisoned: Option<String>,
    warnings: WarningLog,
    allow_dropped_contacts: bool,
}

// SAFETY: the mjData is owned by this struct alone and only touched through
// `&self`/`&mut self`, and MuJoCo keeps no thread-affine state in it. The
// model it points to is immutable and shared through `Arc` (MjModel is Send
// and Sync). The guard's handlers and jump target are thread-local, set
// for the length of one guarded call on the calling thread and restored
// before it returns, so nothing ties a sim to the thread that made it: it
// may move to another thread between calls. It is not Sync (the raw
// pointer prevents it): one thread at a time uses it.
unsafe impl Send for MjSim {}

impl Drop for MjSim {
    fn drop(&mut self) {
        // SAFETY: `data` came from mj_makeData, is owned by this struct only
        // and is freed exactly once, here; the model it was made for is kept
        // alive by `self.model` until after this.
        unsafe { sys::mj_deleteData(self.data.as_ptr()) }
    }
}

impl std::fmt::Debug for MjSim {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MjSim")
            .field("model", &self.model)
            .field("time", &self.time())
            .field("poisoned", &self.poisoned)
            .finish()
    }
}

/// A data array as a slice, e.g. `data_array!(self, qpos, nq)`.
macro_rules! data_array {
    ($self:ident, $field:ident, $count:ident $(* $per:literal)?) => {{
        let len = $self.model.$count() $(* $per)?;
        // SAFETY: mj_makeData allocates `$field` with this many elements for
        // the model the data was made from (`self.model`), and the data lives
        // as long as `self`.
        unsafe { $crate::sim::model::raw_slice($self.data.as_ref().$field, len) }
    }};
}

/// The mutable version of `data_array!`.
macro_rules! data_array_mut {
    ($self:ident, $field:ident, $count:ident) => {{
        let len = $self.model.$count();
        let ptr = unsafe_field_ptr!($self, $field);
        if len == 0 || ptr.is_null() {
            &mut []
        } else {
            // SAFETY: as in `data_array!`; `&mut self` makes the borrow
            // exclusive.
            unsafe { std::slice::from_raw_parts_mut(ptr, len) }
        }
    }};
}

macro_rules! unsafe_field_ptr {
    ($self:ident, $field:ident) => {{
        // SAFETY: `data` is a valid mjData for the lifetime of `self`.
        unsafe { $self.data.as_ref().$field }
    }};
}

mod state;
mod views;

impl MjSim {
    /// Loads an MJCF file and makes fresh data for it.
    pub fn from_xml_path(path: impl AsRef<std::path::Path>) -> Result<MjSim> {
        MjSim::new(Arc::new(MjModel::from_xml_path(path)?))
    }

    /// Compiles an MJCF model given as text and makes fresh data for it.
    pub fn from_xml_str(xml: &str) -> Result<MjSim> {
        MjSim::new(Arc::new(MjModel::from_xml_str(xml)?))
    }

    /// Makes fresh data (`mj_makeData`) for a model that may be shared with
    /// other sims.
    pub fn new(model: Arc<MjModel>) -> Result<MjSim> {
        model::check_version()?;
        let mut out: *mut sys::mjData = ptr::null_mut();
        guard::run("mj_makeData", |err, len| {
            // SAFETY: a valid model, an out-pointer and the guard's buffer.
            unsafe { guard::mjcg_make_data(model.as_ptr(), &mut out, err, len) }
        })?;
        let data = NonNull::new(out).ok_or_else(|| Error::Mujoco {
            call: "mj_makeData",
            message: "could not allocate the simulation data".to_owned(),
        })?;
        Ok(MjSim {
            model,
            data,
            poisoned: None,
            warnings: WarningLog::default(),
            allow_dropped_contacts: false,
        })
    }

    /// The most of its arena this sim has used since it was made
    /// (`mjData.maxuse_efc`, `maxuse_con`, `maxuse_stack`): what
    /// [`ArenaSize::fitted`] sizes an arena from.
    pub fn arena_used(&self) -> ArenaSize {
        // SAFETY: `data` is a valid mjData for the lifetime of `self`.
        let d = unsafe { self.data.as_ref() };
        let count = |n: std::ffi::c_int| usize::try_from(n).unwrap_or(0);
        ArenaSize {
            njmax: count(d.maxuse_efc),
            nconmax: count(d.maxuse_con),
            nstack: count(d.maxuse_stack),
        }
    }

    /// The model, shareable with other sims.
    pub fn model(&self) -> &Arc<MjModel> {
        &self.model
    }

    /// The message of the MuJoCo error that poisoned this sim, if any.
    pub fn poisoned(&self) -> Option<&str> {
        self.poisoned.as_deref()
    }

    /// Draws the current state with a MuJoCo renderer (`mjv_updateScene`,
    /// `mjr_render`, `mjr_readPixels`) from `camera` into `rgb`: the render
    /// layer's one use of the data, here with the rest of the code that
    /// touches it.
    ///
    /// # Safety
    /// `renderer` came from `mjcg_renderer_new` for this sim's model, is
    /// not freed, and its OpenGL context is current on this thread; `rgb`
    /// holds the 3 * width * height bytes of its offscreen buffer.
    pub(crate) unsafe fn render_into(
        &self,
        renderer: NonNull<sys::mjcg_renderer>,
        camera: &mut sys::mjvCamera,
        rgb: &mut [u8],
    ) -> Result<()> {
        self.check_usable()?;
        let (r, m, d) = (renderer.as_ptr(), self.model.as_ptr(), self.data.as_ptr());
        let rgb = rgb.as_mut_ptr();
        // SAFETY: `r` and `rgb` as the caller promises; `d` is this sim's
        // data, of model `m`, not poisoned (checked above). mjv_updateScene
        // reads the state and uses only the data's scratch stack, which no
        // Rust reference points into (`&self`, and MjSim is not Sync, so no
        // other thread is in it).
        guard::run("mjv_updateScene/mjr_render", |err, len| unsafe {
            sys::mjcg_render(r, m, d, camera, rgb, err, len)
        })?;
        Ok(())
    }

    pub(crate) fn check_usable(&self) -> Result<()> {
        match &self.poisoned {
            None => Ok(()),
            Some(message) => Err(Error::Poisoned {
                message: message.clone(),
            }),
        }
    }

    /// Runs one guarded simulation call; a MuJoCo error poisons the sim.
    fn guarded_sim_call(
        &mut self,
        name: &'static str,
        call: unsafe extern "C" fn(
            *const sys::mjModel,
            *mut sys::mjData,
            *mut std::ffi::c_char,
            std::ffi::c_int,
        ) -> std::ffi::c_int,
    ) -> Result<()> {
        self.check_usable()?;
        let start_time = self.time();
        let (m, d) = (self.model.as_ptr(), self.data.as_ptr());
        // SAFETY: `call` is one of the guard's simulation wrappers; model and
        // data are valid and belong together.
        let result = guard::run(name, |err, len| unsafe { call(m, d, err, len) });
        self.after_sim_call(result, start_time)
    }

    /// Poisons on a MuJoCo error; collects warnings when the guard saw some.
    fn after_sim_call(&mut self, result: Result<guard::Outcome>, start_time: f64) -> Result<()> {
        match result {
            Ok(guard::Outcome::Clean) => Ok(()),
            Ok(guard::Outcome::Warnings) => self.collect_warnings(start_time),
            Err(e) => {
                if let Error::Mujoco { message, .. } = &e {
                    self.poisoned = Some(message.clone());
                }
                Err(e)
            }
        }
    }

    /// Tallies the warnings of the call that started at `time`.
    fn collect_warnings(&mut self, time: f64) -> Result<()> {
        let printed = guard::take_printed_warnings();
        // SAFETY: `data` is valid and exclusively borrowed through &mut self.
        let d = unsafe { self.data.as_mut() };
        let allow_dropped = self.allow_dropped_contacts;
        match self
            .warnings
            .collect(&mut d.warning, printed, time, allow_dropped)
        {
            None => Ok(()),
            Some((kind, info)) => {
                let warning = WarningLog::describe(kind, info);
                Err(match kind.size_attribute() {
                    Some(attribute) => Error::DroppedPhysics {
                        warning,
                        attribute,
                        time,
                    },
                    None => Error::Unstable { warning, time },
                })
            }
        }
    }

    /// Whether a step that made MuJoCo drop contacts or constraints (their
    /// buffers, sized by `<size nconmax njmax>`, were full) is accepted:
    /// `false` (the default) makes it an [`Error::DroppedPhysics`]; `true`
    /// only tallies it in [`warnings`](Self::warnings).
    pub fn set_allow_dropped_contacts(&mut self, allow: bool) {
        self.allow_dropped_contacts = allow;
    }

    /// See [`set_allow_dropped_contacts`](Self::set_allow_dropped_contacts).
    pub fn allow_dropped_contacts(&self) -> bool {
        self.allow_dropped_contacts
    }

    /// One physics step (`mj_step`).
    ///
    /// Errors: [`Error::Mujoco`] when MuJoCo raised an error (the sim is then
    /// poisoned), [`Error::Unstable`] when the state diverged (MuJoCo has
    /// reset it), [`Error::DroppedPhysics`] when MuJoCo dropped contacts or
    /// constraints (unless [allowed](Self::set_allow_dropped_contacts)),
    /// [`Error::Poisoned`] after an earlier MuJoCo error.
    pub fn step(&mut self) -> Result<()> {
        self.guarded_sim_call("mj_step", guard::mjcg_step)
    }

    /// The first half of a step (`mj_step1`): positions and velocities are
    /// processed, controls may be set before [`step2`](Self::step2). Not
    /// valid for RK4 (MuJoCo's own rule).
    pub fn step1(&mut self) -> Result<()> {
        self.guarded_sim_call("mj_step1", guard::mjcg_step1)
    }

    /// The second half of a step (`mj_step2`): actuation, acceleration,
    /// integration.
    pub fn step2(&mut self) -> Result<()> {
        self.guarded_sim_call("mj_step2", guard::mjcg_step2)
    }

    /// The second half of this step and the first half of the next
    /// (`mj_step2`, then `mj_step1`) in one guarded call: what the control
    /// loop runs between two substeps. Warnings of either half are
    /// reported as [`step`](Self::step) reports them.
    pub(crate) fn step2_step1(&mut self) -> Result<()> {
        self.guarded_sim_call("mj_step2/mj_step1", guard::mjcg_step2_step1)
    }

    /// Recomputes everything derived from the state without integrating
    /// (`mj_forward`): the way to make every view fresh, e.g. after a step
    /// or a policy step, or after writing `qpos` or a mocap pose
    /// ([when views are fresh](MjSim#when-views-are-fresh)).
    ///
    /// A state with a NaN or infinite `qpos`, `qvel`, `act` or `ctrl` entry
    /// is an [`Error::NonFinite`] naming it, and nothing is computed: a
    /// step reports such a state as a divergence, but `mj_forward` would
    /// turn it into NaN poses without a word (and a frame of nothing).
    pub fn forward(&mut self) -> Result<()> {
        let arrays = [
            ("qpos before mj_forward", self.qpos()),
            ("qvel before mj_forward", self.qvel()),
            ("act before mj_forward", self.act()),
            ("ctrl before mj_forward", self.ctrl()),
        ];
        for (what, values) in arrays {
            check_values(what, values, values.len())?;
        }
        self.guarded_sim_call("mj_forward", guard::mjcg_forward)
    }

    /// Resets the data to the model's defaults (`mj_resetData`) and clears
    /// the poisoned state. The warning log is kept
    /// ([`clear_warnings`](Self::clear_warnings) clears it).
    pub fn reset(&mut self) -> Result<()> {
        let (m, d) = (self.model.as_ptr(), self.data.as_ptr());
        // SAFETY: valid model and data that belong together.
        guard::run("mj_resetData", |err, len| unsafe {
            guard::mjcg_reset_data(m, d, err, len)
        })?;
        self.poisoned = None;
        Ok(())
    }

    /// Resets the data to a keyframe (`mj_resetDataKeyframe`), by name or
    /// index. Like [`reset`](Self::reset), it clears the poisoned state.
    pub fn reset_to_keyframe<'a>(&mut self, key: impl Into<Keyframe<'a>>) -> Result<()> {
        let key = match key.into() {
            Keyframe::Name(name) => self.model.keyframe_id(name)?,
            Keyframe::Index(i) => {
                let count = self.model.nkey();
                if i >= count {
                    return Err(Error::IndexOutOfRange {
                        kind: ElementKind::Keyframe,
                        index: i,
                        count,
                    });
                }
                i
            }
        };
        let (m, d) = (self.model.as_ptr(), self.data.as_ptr());
        // SAFETY: valid model and data; `key` < nkey (checked above).
        guard::run("mj_resetDataKeyframe", |err, len| unsafe {
            guard::mjcg_reset_data_keyframe(m, d, key as std::ffi::c_int, err, len)
        })?;
        self.poisoned = None;
        Ok(())
    }

    /// Steps open loop through a recorded control sequence: for each
    /// consecutive `nu` values of `ctrl`, `mj_step1`, `data.ctrl = values`,
    /// `mj_step2`; the physics alone, in one guarded call (so it also serves
    /// as the bare-physics baseline of the benchmarks). Checked like
    /// [`set_ctrl`](Self::set_ctrl): a length that is not a multiple of
    /// `nu`, or a non-finite value, is an error and nothing runs. Warnings
    /// are examined once, after the last step.
    ///
    /// Hidden: the benchmarks' and tests' baseline, not part of the API.
    #[doc(hidden)]
    pub fn step_open_loop(&mut self, ctrl: &[f64]) -> Result<()> {
        self.check_usable()?;
        let nu = self.model.nu();
        if nu == 0 || !ctrl.len().is_multiple_of(nu) {
            return Err(Error::WrongLength {
                what: format!("open-loop ctrl sequence (a multiple of nu = {nu})"),
                expected: nu * (ctrl.len() / nu.max(1)).max(1),
                got: ctrl.len(),
            });
        }
        check_values("open-loop ctrl sequence", ctrl, ctrl.len())?;
        let steps = std::ffi::c_int::try_from(ctrl.len() / nu).map_err(|_| Error::WrongLength {
            what: "open-loop ctrl sequence (too long)".to_owned(),
            expected: std::ffi::c_int::MAX as usize * nu,
            got: ctrl.len(),
        })?;
        let start_time = self.time();
        let (m, d, c) = (self.model.as_ptr(), self.data.as_ptr(), ctrl.as_ptr());
        // SAFETY: valid model and data that belong together; `c` holds
        // steps * nu values (checked above), which the guard reads nu at a
        // time into data.ctrl (nu values long).
        let result = guard::run("mj_step1/mj_step2", |err, len| unsafe {
            guard::mjcg_open_loop(m, d, c, steps, err, len)
        });
        self.after_sim_call(result, start_time)
    }

    /// The dense joint-space inertia matrix `M` (`mj_fullM` over `qM`),
    /// `nv * nv` row-major. Valid after [`forward`](Self::forward) or a step.
    pub fn full_mass_matrix(&self, out: &mut [f64]) -> Result<()> {
        self.check_usable()?;
        let nv = self.model.nv();
        if out.len() != nv * nv {
            return Err(Error::WrongLength {
                what: "mass matrix buffer".to_owned(),
                expected: nv * nv,
                got: out.len(),
            });
        }
        let m = self.model.as_ptr();
        let q_m = unsafe_field_ptr!(self, qM);
        let dst = out.as_mut_ptr();
        // SAFETY: `dst` holds nv*nv values (checked); qM is data's nM array.
        guard::run("mj_fullM", |err, len| unsafe {
            guard::mjcg_full_m(m, dst, q_m, err, len)
        })
        .map(drop)
    }

    /// The inertia matrix restricted to `dofs` (`n = dofs.len()`): `out`,
    /// `n * n` row-major, gets `M[dofs[r]][dofs[c]]` at `r * n + c`. The
    /// values are `mj_fullM`'s, read straight from the sparse `qM` without
    /// forming the `nv * nv` matrix. Valid after
    /// [`forward`](Self::forward) or a step. A dof out of range is an error.
    pub fn mass_matrix_block(&self, dofs: &[usize], out: &mut [f64]) -> Result<()> {
        self.check_usable()?;
        let n = dofs.len();
        if out.len() != n * n {
            return Err(Error::WrongLength {
                what: "mass matrix block buffer".to_owned(),
                expected: n * n,
                got: out.len(),
            });
        }
        let nv = self.model.nv();
        if let Some(&dof) = dofs.iter().find(|&&d| d >= nv) {
            return Err(Error::IndexBeyond {
                what: Indexed::Dof,
                index: dof,
                count: nv,
            });
        }
        let q_m = data_array!(self, qM, nm);
        let (madr, parent) = self.model.dof_tree();
        out.fill(0.0);
        // Row i of qM holds M[i][j] for i and its ancestors j, from i up.
        for (r, &i) in dofs.iter().enumerate() {
            let (mut j, mut adr) = (i as i32, madr[i] as usize);
            while j >= 0 {
                if let Some(c) = dofs.iter().position(|&d| d as i32 == j) {
                    out[r * n + c] = q_m[adr];
                    out[c * n + r] = q_m[adr];
                }
                j = parent[j as usize];
                adr += 1;
            }
        }
        Ok(())
    }

    /// The Jacobians of site `id` (`mj_jacSite`): `jacp` (translational)
    /// and `jacr` (rotational), each `3 * nv` row-major, so that the site's
    /// world linear velocity is `jacp · qvel` and its angular velocity
    /// `jacr · qvel`. Valid after [`forward`](Self::forward) or a step (they
    /// use `cdof` and `subtree_com`).
    pub fn site_jacobian(&self, id: usize, jacp: &mut [f64], jacr: &mut [f64]) -> Result<()> {
        self.check_usable()?;
        let id = self.site_index(id)?;
        self.check_jacobian_buffers(jacp, jacr)?;
        // SAFETY: model and data are valid and of one model; `id` is a site
        // index in range; both buffers hold 3*nv values (checked). In
        // MuJoCo 2.2.2 mj_jacSite (and the mj_jac it calls) only reads the
        // data and writes the buffers; it calls no allocator and raises no
        // MuJoCo error (its only calls are mju_zero, mju_sub3, mju_cross),
        // so it needs no guard.
        unsafe {
            sys::mj_jacSite(
                self.model.as_ptr(),
                self.data.as_ptr(),
                jacp.as_mut_ptr(),
                jacr.as_mut_ptr(),
                id as std::ffi::c_int,
            )
        };
        Ok(())
    }

    /// The Jacobians of the origin of body `id`'s frame (`mj_jacBody`),
    /// laid out as in [`site_jacobian`](Self::site_jacobian).
    pub fn body_jacobian(&self, id: usize, jacp: &mut [f64], jacr: &mut [f64]) -> Result<()> {
        self.check_usable()?;
        let id = self.model().check_index(ElementKind::Body, id)?;
        self.check_jacobian_buffers(jacp, jacr)?;
        // SAFETY: as in `site_jacobian`, with a body index in range;
        // mj_jacBody only forwards to mj_jac.
        unsafe {
            sys::mj_jacBody(
                self.model.as_ptr(),
                self.data.as_ptr(),
                jacp.as_mut_ptr(),
                jacr.as_mut_ptr(),
                id as std::ffi::c_int,
            )
        };
        Ok(())
    }

    fn check_jacobian_buffers(&self, jacp: &[f64], jacr: &[f64]) -> Result<()> {
        let expected = 3 * self.model.nv();
        for (what, buf) in [("jacp buffer", jacp), ("jacr buffer", jacr)] {
            if buf.len() != expected {
                return Err(Error::WrongLength {
                    what: what.to_owned(),
                    expected,
                    got: buf.len(),
                });
            }
        }
        Ok(())
    }

    /// World position of the origin of body `id`'s frame (`data.xpos`).
    pub fn body_xpos(&self, id: usize) -> Result<Point3<f64>> {
        let id = self.model().check_index(ElementKind::Body, id)?;
        let p = &data_array!(self, xpos, nbody * 3)[3 * id..3 * id + 3];
        Ok(Point3::new(p[0], p[1], p[2]))
    }

    /// World orientation of body `id`'s frame (`data.xmat`, row-major in
    /// MuJoCo), as MuJoCo computed it.
    pub fn body_xmat(&self, id: usize) -> Result<Rotation3<f64>> {
        let id = self.model().check_index(ElementKind::Body, id)?;
        let r = &data_array!(self, xmat, nbody * 9)[9 * id..9 * id + 9];
        Ok(Rotation3::from_matrix_unchecked(Matrix3::from_row_slice(r)))
    }

    /// Simulation time in seconds (`data.time`).
    pub fn time(&self) -> f64 {
        // SAFETY: `data` is valid for the lifetime of `self`.
        unsafe { self.data.as_ref().time }
    }

    /// Joint positions (`data.qpos`, length `nq`).
    pub fn qpos(&self) -> &[f64] {
        data_array!(self, qpos, nq)
    }
    /// Joint positions, writable. Writing NaN or Inf makes the next step
    /// report [`Error::Unstable`].
    pub fn qpos_mut(&mut self) -> &mut [f64] {
        data_array_mut!(self, qpos, nq)
    }
    /// Joint velocities (`data.qvel`, length `nv`).
    pub fn qvel(&self) -> &[f64] {
        data_array!(self, qvel, nv)
    }
    /// Joint velocities, writable. Writing NaN or Inf makes the next step
    /// report [`Error::Unstable`].
    pub fn qvel_mut(&mut self) -> &mut [f64] {
        data_array_mut!(self, qvel, nv)
    }
    /// Actuator controls (`data.ctrl`, length `nu`).
    pub fn ctrl(&self) -> &[f64] {
        data_array!(self, ctrl, nu)
    }
    /// Actuator controls, raw and unchecked: what is written here is the
    /// caller's responsibility. A NaN, or a value beyond 1e10 on an
    /// actuator that is not ctrl-limited, makes the next step report
    /// [`Error::Unstable`]; on a ctrl-limited actuator MuJoCo clamps any
    /// other value to the ctrlrange, without a warning.
    /// [`set_ctrl`](Self::set_ctrl) and [`write_ctrl`](Self::write_ctrl)
    /// check their input.
    pub fn ctrl_mut(&mut self) -> &mut [f64] {
        data_array_mut!(self, ctrl, nu)
    }
    /// Actuator activations (`data.act`, length `na`).
    pub fn act(&self) -> &[f64] {
        data_array!(self, act, na)
    }
    /// Bias forces: Coriolis, centrifugal, gravity (`data.qfrc_bias`,
    /// length `nv`); robosuite's torque compensation.
    pub fn qfrc_bias(&self) -> &[f64] {
        data_array!(self, qfrc_bias, nv)
    }
    /// Tendon velocities (`data.ten_velocity`, length `ntendon`), as of the
    /// last `mj_step1`, `mj_forward` or step.
    pub fn ten_velocity(&self) -> &[f64] {
        data_array!(self, ten_velocity, ntendon)
    }
    /// Actuator forces (`data.actuator_force`, length `nu`).
    pub fn actuator_force(&self) -> &[f64] {
        data_array!(self, actuator_force, nu)
    }

    /// World position of site `id` (`data.site_xpos`).
    pub fn site_xpos(&self, id: usize) -> Result<Point3<f64>> {
        let id = self.site_index(id)?;
        let p = &data_array!(self, site_xpos, nsite * 3)[3 * id..3 * id + 3];
        Ok(Point3::new(p[0], p[1], p[2]))
    }

    /// Centre of mass of body `id` and its descendants, in world
    /// coordinates (`data.subtree_com`; robosuite's tracking cameras look
    /// at it).
    pub fn subtree_com(&self, id: usize) -> Result<Point3<f64>> {
        let id = self.model().check_index(ElementKind::Body, id)?;
        let p = &data_array!(self, subtree_com, nbody * 3)[3 * id..3 * id + 3];
        Ok(Point3::new(p[0], p[1], p[2]))
    }

    /// World orientation of site `id` (`data.site_xmat`, which MuJoCo
    /// stores row-major), as MuJoCo computed it.
    pub fn site_xmat(&self, id: usize) -> Result<Rotation3<f64>> {
        let id = self.site_index(id)?;
        let r = &data_array!(self, site_xmat, nsite * 9)[9 * id..9 * id + 9];
        Ok(Rotation3::from_matrix_unchecked(Matrix3::from_row_slice(r)))
    }

    /// The pose of site `id` in the world frame (`site_xpos`, `site_xmat`).
    pub fn site_pose(&self, id: usize) -> Result<Isometry3<f64>> {
        let rotation = UnitQuaternion::from_rotation_matrix(&self.site_xmat(id)?);
        Ok(Isometry3::from_parts(self.site_xpos(id)?.into(), rotation))
    }

    fn site_index(&self, id: usize) -> Result<usize> {
        let count = self.model.nsite();
        if id < count {
            Ok(id)
        } else {
            Err(Error::IndexOutOfRange {
                kind: ElementKind::Site,
                index: id,
                count,
            })
        }
    }

    /// Sets every control (`data.ctrl = values`). Checked: the length must
    /// be `nu` and every value finite, else nothing is written.
    pub fn set_ctrl(&mut self, values: &[f64]) -> Result<()> {
        self.check_usable()?;
        check_values("ctrl", values, self.model.nu())?;
        self.ctrl_mut().copy_from_slice(values);
        Ok(())
    }

    /// Writes `values[i]` into the control of actuator `actuators[i]`.
    /// Checked: equal lengths, valid ids, finite values; on any error nothing
    /// is written.
    pub fn write_ctrl(&mut self, actuators: &[usize], values: &[f64]) -> Result<()> {
        self.check_usable()?;
        check_values("ctrl", values, actuators.len())?;
        let nu = self.model.nu();
        if let Some(&bad) = actuators.iter().find(|&&a| a >= nu) {
            return Err(Error::IndexOutOfRange {
                kind: ElementKind::Actuator,
                index: bad,
                count: nu,
            });
        }
        let ctrl = self.ctrl_mut();
        for (&a, &v) in actuators.iter().zip(values) {
            ctrl[a] = v;
        }
        Ok(())
    }

    /// The warnings MuJoCo raised since the log was last cleared, one entry
    /// per kind with its count and times.
    pub fn warnings(&self) -> Vec<Warning> {
        self.warnings.list()
    }

    /// Forgets the collected warnings.
    pub fn clear_warnings(&mut self) {
        self.warnings.clear();
    }
}

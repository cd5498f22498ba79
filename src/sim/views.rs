//! What a user's own loop reads and writes: body and site poses and
//! velocities, sensors, contacts, Jacobians, applied forces, mocap bodies,
//! and the escape hatch to the raw MuJoCo pointers.
//!
//! When these values are fresh is said once, on [`MjSim`]
//! ([when views are fresh](MjSim#when-views-are-fresh)).

use std::ffi::c_int;

use mujoco_sys as sys;
use nalgebra::{Isometry3, Matrix3, Point3, Quaternion, UnitQuaternion, Vector3};

use super::MjSim;
use crate::error::{check_values, ElementKind, Error, Indexed, Result, Unusable};

/// The orientation a 6D velocity is expressed in (`mj_objectVelocity`'s
/// `flg_local`). Either way it is the velocity of the object's own point
/// (a body's frame origin, a site's position).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VelocityFrame {
    /// World axes (`flg_local = 0`).
    World,
    /// The object's own axes (`flg_local = 1`): the world velocity rotated
    /// by the transpose of its orientation.
    Local,
}

/// One contact that MuJoCo's collision detection found (`mjContact`, an
/// entry of `data.contact[0..ncon]`); from [`MjSim::contacts`].
#[derive(Clone, Copy)]
pub struct Contact<'a> {
    sim: &'a MjSim,
    index: usize,
    raw: &'a sys::mjContact,
}

impl std::fmt::Debug for Contact<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Contact")
            .field("index", &self.index)
            .field("geom1", &self.geom1())
            .field("geom2", &self.geom2())
            .field("dist", &self.dist())
            .field("pos", &self.pos())
            .finish()
    }
}

impl Contact<'_> {
    /// The contact's index in `data.contact`.
    pub fn index(&self) -> usize {
        self.index
    }

    /// The first geom (`mjContact.geom1`); the normal points away from it.
    pub fn geom1(&self) -> usize {
        usize::try_from(self.raw.geom1).unwrap_or(0)
    }

    /// The second geom (`mjContact.geom2`).
    pub fn geom2(&self) -> usize {
        usize::try_from(self.raw.geom2).unwrap_or(0)
    }

    /// Distance between the geoms' nearest points (`mjContact.dist`);
    /// negative when they penetrate.
    pub fn dist(&self) -> f64 {
        self.raw.dist
    }

    /// The contact point in world coordinates, midway between the geoms
    /// (`mjContact.pos`).
    pub fn pos(&self) -> Point3<f64> {
        Point3::from_slice(&self.raw.pos)
    }

    /// The contact frame (`mjContact.frame`): its rows are the frame's axes
    /// in world coordinates, the normal (from geom1 towards geom2) first,
    /// then the two tangents. `frame().transpose() * v` turns a vector in
    /// the contact frame, such as the first three entries of
    /// [`force`](Self::force), into world coordinates.
    pub fn frame(&self) -> Matrix3<f64> {
        Matrix3::from_row_slice(&self.raw.frame)
    }

    /// The contact normal in world coordinates, from geom1 towards geom2
    /// (the first row of [`frame`](Self::frame)).
    pub fn normal(&self) -> Vector3<f64> {
        Vector3::from_row_slice(&self.raw.frame[..3])
    }

    /// The dimension of the contact's force (`mjContact.dim`): 1
    /// (frictionless), 3 (sliding friction), 4 (and torsional) or 6 (and
    /// rolling).
    pub fn dim(&self) -> usize {
        usize::try_from(self.raw.dim).unwrap_or(0)
    }

    /// The force and torque of the contact in its own
    /// [frame](Self::frame) (`mj_contactForce`): `[normal, tangent1,
    /// tangent2, torsion, roll1, roll2]`, the entries past
    /// [`dim`](Self::dim) zero. It is what geom1 exerts on geom2 (the
    /// normal force is positive, pushing them apart); geom2 exerts the
    /// opposite on geom1. All zero for a contact the constraint solver left
    /// out (in the margin's gap, or excluded).
    ///
    /// The forces are computed by the second half of a step (`mj_step2`;
    /// `step` and `forward` run it too): after [`MjSim::step1`] alone the
    /// contacts are new but the forces still those of the previous step's
    /// contacts.
    pub fn force(&self) -> [f64; 6] {
        let mut out = [0.0; 6];
        // SAFETY: model and data are valid and of one model; the index is
        // below ncon (`contacts` made it) and `out` holds 6 values. In
        // MuJoCo 2.2.2 mj_contactForce checks the index, reads efc_force at
        // the contact's efc_address (below nefc when not negative: MuJoCo
        // sets both) and writes `out`; it raises no MuJoCo error and calls
        // no allocator.
        unsafe {
            sys::mj_contactForce(
                self.sim.model.as_ptr(),
                self.sim.data.as_ptr(),
                self.index as c_int,
                out.as_mut_ptr(),
            )
        };
        out
    }
}

impl MjSim {
    /// World orientation of body `id`'s frame (`data.xquat`), as MuJoCo
    /// computed it. Fresh as of the last `mj_forward`/`mj_step1`
    /// ([when views are fresh](MjSim#when-views-are-fresh)), like every
    /// body view.
    pub fn body_xquat(&self, id: usize) -> Result<UnitQuaternion<f64>> {
        let id = self.model().check_index(ElementKind::Body, id)?;
        let q = &data_array!(self, xquat, nbody * 4)[4 * id..4 * id + 4];
        Ok(UnitQuaternion::new_unchecked(Quaternion::new(
            q[0], q[1], q[2], q[3],
        )))
    }

    /// The pose of body `id`'s frame in the world (`data.xpos`,
    /// `data.xquat`).
    pub fn body_pose(&self, id: usize) -> Result<Isometry3<f64>> {
        let rotation = self.body_xquat(id)?;
        Ok(Isometry3::from_parts(self.body_xpos(id)?.into(), rotation))
    }

    /// World position of body `id`'s centre of mass (`data.xipos`).
    pub fn body_xipos(&self, id: usize) -> Result<Point3<f64>> {
        let id = self.model().check_index(ElementKind::Body, id)?;
        Ok(Point3::from_slice(
            &data_array!(self, xipos, nbody * 3)[3 * id..3 * id + 3],
        ))
    }

    /// The velocity of the origin of body `id`'s frame
    /// (`mj_objectVelocity` with `mjOBJ_XBODY`): `[angular; linear]`, in
    /// world or body axes. This is the point [`body_jacobian`](Self::body_jacobian)
    /// describes (robosuite's `get_body_xvelp`/`get_body_xvelr` in world
    /// axes). It is computed from `cvel`: fresh as of the last
    /// `mj_forward`/`mj_step1` or [`refresh_kinematics`](Self::refresh_kinematics),
    /// of the `qvel` that was then.
    pub fn body_velocity(&self, id: usize, frame: VelocityFrame) -> Result<[f64; 6]> {
        self.check_usable()?;
        let id = self.model().check_index(ElementKind::Body, id)?;
        Ok(self.object_velocity(sys::mjOBJ_XBODY, id, frame))
    }

    /// The velocity of site `id` (`mj_objectVelocity` with `mjOBJ_SITE`):
    /// `[angular; linear]` at the site's position, in world or site axes;
    /// the point [`site_jacobian`](Self::site_jacobian) describes. Fresh as
    /// [`body_velocity`](Self::body_velocity) is.
    pub fn site_velocity(&self, id: usize, frame: VelocityFrame) -> Result<[f64; 6]> {
        self.check_usable()?;
        let id = self.model().check_index(ElementKind::Site, id)?;
        Ok(self.object_velocity(sys::mjOBJ_SITE, id, frame))
    }

    fn object_velocity(&self, kind: sys::mjtObj_, id: usize, frame: VelocityFrame) -> [f64; 6] {
        let mut out = [0.0; 6];
        let local = c_int::from(frame == VelocityFrame::Local);
        // SAFETY: model and data are valid and of one model; `kind` is
        // mjOBJ_XBODY or mjOBJ_SITE and `id` an index of that kind in range
        // (checked by the callers); `out` holds 6 values. With a valid
        // object type, mj_objectVelocity in MuJoCo 2.2.2 only reads the
        // data (cvel, subtree_com, the object's pose) and writes `out`; its
        // one mju_error is for an invalid type, so it needs no guard.
        unsafe {
            sys::mj_objectVelocity(
                self.model.as_ptr(),
                self.data.as_ptr(),
                kind as c_int,
                id as c_int,
                out.as_mut_ptr(),
                local,
            )
        };
        out
    }

    /// The Jacobians of body `id`'s centre of mass (`mj_jacBodyCom`, the
    /// point at [`body_xipos`](Self::body_xipos)), laid out as in
    /// [`site_jacobian`](Self::site_jacobian).
    pub fn body_com_jacobian(&self, id: usize, jacp: &mut [f64], jacr: &mut [f64]) -> Result<()> {
        self.check_usable()?;
        let id = self.model().check_index(ElementKind::Body, id)?;
        self.check_jacobian_buffers(jacp, jacr)?;
        // SAFETY: as in `site_jacobian`, with a body index in range;
        // mj_jacBodyCom only forwards to mj_jac.
        unsafe {
            sys::mj_jacBodyCom(
                self.model.as_ptr(),
                self.data.as_ptr(),
                jacp.as_mut_ptr(),
                jacr.as_mut_ptr(),
                id as c_int,
            )
        };
        Ok(())
    }

    /// Recomputes poses and velocities from the current `qpos`, `qvel` and
    /// mocap poses, and nothing else: `mj_kinematics`, `mj_comPos` and
    /// `mj_comVel`, the first stages of `mj_forward`, in one guarded call.
    ///
    /// After it, body, geom and site poses, `xipos`, `subtree_com`, the
    /// Jacobians and body and site velocities are fresh, bit for bit as
    /// [`forward`](Self::forward) would make them; sensors, contacts and
    /// their forces, `qacc`, `qfrc_bias` and the mass matrix are not
    /// ([when views are fresh](MjSim#when-views-are-fresh)). It costs a
    /// half to a quarter of `forward` (measured: 3.1 against 6.9 us on
    /// `assets/arm7.xml`, 4.5 against 17.8 us on
    /// `assets/mobile_manipulator_gripper.xml`). Errors as
    /// [`forward`](Self::forward).
    pub fn refresh_kinematics(&mut self) -> Result<()> {
        self.guarded_sim_call("mj_kinematics", super::guard::mjcg_kinematics)
    }

    /// Joint accelerations (`data.qacc`, length `nv`) of the last step or
    /// [`forward`](Self::forward).
    pub fn qacc(&self) -> &[f64] {
        data_array!(self, qacc, nv)
    }

    /// Generalized forces the user applies (`data.qfrc_applied`, length
    /// `nv`), added to every step's forces until changed.
    pub fn qfrc_applied(&self) -> &[f64] {
        data_array!(self, qfrc_applied, nv)
    }

    /// [`qfrc_applied`](Self::qfrc_applied), writable, unchecked: a NaN
    /// or a huge value makes the next step report [`Error::Unstable`].
    pub fn qfrc_applied_mut(&mut self) -> &mut [f64] {
        data_array_mut!(self, qfrc_applied, nv)
    }

    /// The Cartesian force and torque applied to body `id`
    /// (`data.xfrc_applied`): `[force; torque]` (MuJoCo's order, the force
    /// first), in world axes, acting at the body's centre of mass
    /// ([`body_xipos`](Self::body_xipos)).
    pub fn xfrc_applied(&self, id: usize) -> Result<[f64; 6]> {
        let id = self.model().check_index(ElementKind::Body, id)?;
        let f = &data_array!(self, xfrc_applied, nbody * 6)[6 * id..6 * id + 6];
        Ok([f[0], f[1], f[2], f[3], f[4], f[5]])
    }

    /// Sets the force and torque applied to body `id`, laid out as
    /// [`xfrc_applied`](Self::xfrc_applied) reads them; kept for every
    /// step until changed. A non-finite value is an error and nothing is
    /// written.
    pub fn set_xfrc_applied(&mut self, id: usize, wrench: [f64; 6]) -> Result<()> {
        self.check_usable()?;
        let id = self.model().check_index(ElementKind::Body, id)?;
        check_values("xfrc_applied", &wrench, 6)?;
        let nbody = self.model.nbody();
        let ptr = unsafe_field_ptr!(self, xfrc_applied);
        // SAFETY: xfrc_applied holds nbody * 6 values (mj_makeData) and
        // `&mut self` makes the borrow exclusive.
        let all = unsafe { std::slice::from_raw_parts_mut(ptr, nbody * 6) };
        all[6 * id..6 * id + 6].copy_from_slice(&wrench);
        Ok(())
    }

    /// The mocap index of body `id`, or an error naming the body and the
    /// model's mocap bodies.
    fn mocap_index(&self, id: usize) -> Result<usize> {
        if let Some(i) = self.model.body_mocap(id)? {
            return Ok(i);
        }
        let name = |b: usize| self.model.name(ElementKind::Body, b).unwrap_or_default();
        let mocap_bodies = (0..self.model.nbody())
            .filter(|&b| matches!(self.model.body_mocap(b), Ok(Some(_))))
            .map(|b| (b, name(b)))
            .collect();
        Err(Error::UnusableElement {
            kind: ElementKind::Body,
            id,
            name: name(id),
            why: Unusable::NotMocap { mocap_bodies },
        })
    }

    /// The position of mocap body `id` as set (`data.mocap_pos`), in world
    /// coordinates. An error names the body when it is not a mocap body.
    pub fn mocap_pos(&self, id: usize) -> Result<Point3<f64>> {
        let i = self.mocap_index(id)?;
        Ok(Point3::from_slice(
            &data_array!(self, mocap_pos, nmocap * 3)[3 * i..3 * i + 3],
        ))
    }

    /// The orientation of mocap body `id` as set (`data.mocap_quat`).
    pub fn mocap_quat(&self, id: usize) -> Result<UnitQuaternion<f64>> {
        let i = self.mocap_index(id)?;
        let q = &data_array!(self, mocap_quat, nmocap * 4)[4 * i..4 * i + 4];
        Ok(UnitQuaternion::new_unchecked(Quaternion::new(
            q[0], q[1], q[2], q[3],
        )))
    }

    /// Moves mocap body `id` (`data.mocap_pos`). The body's pose
    /// ([`body_xpos`](Self::body_xpos)) follows at the next
    /// [`forward`](Self::forward), [`refresh_kinematics`](Self::refresh_kinematics)
    /// or step. A non-mocap body or a non-finite value is an error and
    /// nothing is written.
    pub fn set_mocap_pos(&mut self, id: usize, pos: Point3<f64>) -> Result<()> {
        self.check_usable()?;
        let i = self.mocap_index(id)?;
        check_values("mocap_pos", pos.coords.as_slice(), 3)?;
        let ptr = unsafe_field_ptr!(self, mocap_pos);
        // SAFETY: mocap_pos holds nmocap * 3 values and i < nmocap
        // (body_mocapid); `&mut self` makes the write exclusive.
        let all = unsafe { std::slice::from_raw_parts_mut(ptr, self.model.nmocap() * 3) };
        all[3 * i..3 * i + 3].copy_from_slice(pos.coords.as_slice());
        Ok(())
    }

    /// Turns mocap body `id` (`data.mocap_quat`, MuJoCo's `w, x, y, z`
    /// order); it follows as with [`set_mocap_pos`](Self::set_mocap_pos).
    pub fn set_mocap_quat(&mut self, id: usize, quat: UnitQuaternion<f64>) -> Result<()> {
        self.check_usable()?;
        let i = self.mocap_index(id)?;
        let wxyz = [quat.w, quat.i, quat.j, quat.k];
        check_values("mocap_quat", &wxyz, 4)?;
        let ptr = unsafe_field_ptr!(self, mocap_quat);
        // SAFETY: as in `set_mocap_pos`, with nmocap * 4 values.
        let all = unsafe { std::slice::from_raw_parts_mut(ptr, self.model.nmocap() * 4) };
        all[4 * i..4 * i + 4].copy_from_slice(&wxyz);
        Ok(())
    }

    /// Sets the simulation time (`data.time`). A non-finite time is an
    /// error and nothing is written.
    pub fn set_time(&mut self, time: f64) -> Result<()> {
        check_values("time", &[time], 1)?;
        // SAFETY: `data` is valid and `&mut self` makes the write exclusive.
        unsafe { self.data.as_mut().time = time };
        Ok(())
    }

    /// Actuator activations (`data.act`, length `na`), writable,
    /// unchecked: a NaN or a huge value makes the next step report
    /// [`Error::Unstable`].
    pub fn act_mut(&mut self) -> &mut [f64] {
        data_array_mut!(self, act, na)
    }

    /// Every sensor's values (`data.sensordata`, length `nsensordata`).
    pub fn sensordata(&self) -> &[f64] {
        data_array!(self, sensordata, nsensordata)
    }

    /// The values of sensor `id` (its `sensor_dim` values of `sensordata`
    /// from `sensor_adr`), e.g. a `framepos` sensor's 3 coordinates. A
    /// sensor is computed in the stage it needs: position sensors by
    /// `mj_step1`/`forward`, velocity ones too, acceleration and force ones
    /// (accelerometer, force, touch) by `mj_step2`/`forward`; each as of
    /// the last such call ([when views are fresh](MjSim#when-views-are-fresh)).
    /// By name: `sim.sensor_data(sim.model().sensor_id("ee_pos")?)`.
    pub fn sensor_data(&self, id: usize) -> Result<&[f64]> {
        let span = self.model.sensor_span(id)?;
        Ok(&self.sensordata()[span])
    }

    /// The contacts the last collision detection found (`data.contact`,
    /// `ncon` of them; it runs in `mj_step1`, `step` and `forward`), in
    /// MuJoCo's order. An error when the sim is
    /// [poisoned](Self::poisoned): then they may be half written.
    ///
    /// ```
    /// use mjcontrol::MjSim;
    /// let mut sim = MjSim::from_xml_str(r#"<mujoco><worldbody>
    ///     <geom name="floor" type="plane" size="1 1 0.1"/>
    ///     <body pos="0 0 0.1"><freejoint/><geom name="box" type="box" size="0.1 0.1 0.1" mass="2"/></body>
    ///   </worldbody></mujoco>"#)?;
    /// for _ in 0..500 {
    ///     sim.step()?;
    /// }
    /// let floor = sim.model().geom_id("floor")?;
    /// // What the floor exerts on the box, summed over the contacts: its weight.
    /// let mut up = 0.0;
    /// for contact in sim.contacts()? {
    ///     assert_eq!(contact.geom1(), floor);
    ///     up += contact.force()[0] * contact.normal().z;
    /// }
    /// assert!((up - 2.0 * 9.81).abs() < 1e-6);
    /// # Ok::<(), mjcontrol::Error>(())
    /// ```
    pub fn contacts(&self) -> Result<impl ExactSizeIterator<Item = Contact<'_>> + '_> {
        self.check_usable()?;
        let all = self.contact_slice();
        Ok(all.iter().enumerate().map(move |(index, raw)| Contact {
            sim: self,
            index,
            raw,
        }))
    }

    /// Contact `index` of [`contacts`](Self::contacts); an index at or
    /// beyond `ncon` is an error.
    pub fn contact(&self, index: usize) -> Result<Contact<'_>> {
        self.check_usable()?;
        let all = self.contact_slice();
        match all.get(index) {
            Some(raw) => Ok(Contact {
                sim: self,
                index,
                raw,
            }),
            None => Err(Error::IndexBeyond {
                what: Indexed::Contact,
                index,
                count: all.len(),
            }),
        }
    }

    /// `data.contact[0..ncon]`.
    fn contact_slice(&self) -> &[sys::mjContact] {
        // SAFETY: `data` is valid for the lifetime of `self`.
        let d = unsafe { self.data.as_ref() };
        let nconmax = usize::try_from(self.model.raw().nconmax).unwrap_or(0);
        let ncon = usize::try_from(d.ncon).unwrap_or(0).min(nconmax);
        // SAFETY: mj_makeData allocates `contact` with nconmax entries and
        // MuJoCo keeps ncon <= nconmax; the first ncon are the contacts the
        // last collision detection wrote, and the data outlives `self`.
        unsafe { super::model::raw_slice(d.contact, ncon) }
    }

    /// The raw model and data, for MuJoCo functions this crate does not
    /// wrap. Both stay valid while `self` lives.
    ///
    /// # Safety
    ///
    /// The rest of this crate trusts what the caller may break here:
    /// - **MuJoCo errors.** A MuJoCo function called on these pointers runs
    ///   outside the crate's guard: an `mju_error` in it (a stack overflow,
    ///   a bad argument) takes MuJoCo's default path, which prints and
    ///   calls `exit(1)`, or the caller's own handler (`mju_user_error`),
    ///   which must not `longjmp` over Rust frames. Prefer this crate's
    ///   guarded calls ([`step`](Self::step), [`forward`](Self::forward),
    ///   ...) for anything that can fail; the sim is not marked
    ///   [poisoned](Self::poisoned) by errors it did not see.
    /// - **The model.** It is shared (`Arc`) by every sim and controller
    ///   built on it, which recognise it by its
    ///   [`id`](crate::sim::MjModel::id): it must not be written, freed or
    ///   replaced.
    /// - **The data's shape.** Its arrays are sized for this model
    ///   (`nq`, `nv`, `nconmax`, ...); the slices this crate hands out
    ///   assume it. Do not free the data, change its buffers or pointers,
    ///   or set counts such as `ncon` or `nefc` beyond what MuJoCo allows.
    /// - **Aliasing.** Do not write through the data pointer while a slice
    ///   or view borrowed from `self` is alive, nor use either pointer from
    ///   another thread while `self` is used.
    pub unsafe fn raw(&mut self) -> (*const sys::mjModel, *mut sys::mjData) {
        (self.model.as_ptr(), self.data.as_ptr())
    }
}

//! robosuite's `JointVelocityController` (SPEC section 2).

use super::lanes::{
    all_finite, gather, index_lanes, padded, zip_with, IndexLane, Lane, Lanes, LANES,
};
use super::ring_buffer::average_lane;
use super::{
    clip, first_of_run, ActionScaler, ControlledJoints, Controller, LinearInterpolator, RingBuffer,
    ScalarOrList,
};
use crate::error::{check_values, Error, Result};
use crate::sim::MjSim;

/// Length of the derivative term's ring buffer (robosuite: `RingBuffer(length=5)`).
const DERIVATIVE_BUFFER: usize = 5;

/// Bounds the scaled velocity goal is clipped to: robosuite's
/// `velocity_limits = [min, max]`.
#[derive(Debug, Clone, PartialEq)]
pub struct VelocityLimits {
    /// Lower bound, one number or one per joint.
    pub min: ScalarOrList,
    /// Upper bound, one number or one per joint.
    pub max: ScalarOrList,
}

/// Goal interpolation: robosuite's `interpolation` setting.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// robosuite's `"linear"`: a [`LinearInterpolator`].
    Linear,
}

/// Configuration of a [`JointVelocityController`]: the keyword arguments of
/// robosuite's `JointVelocityController`, with its defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct JointVelocityConfig {
    /// `input_max` (default 1).
    pub input_max: ScalarOrList,
    /// `input_min` (default -1).
    pub input_min: ScalarOrList,
    /// `output_max` (default 1), in joint velocity units.
    pub output_max: ScalarOrList,
    /// `output_min` (default -1).
    pub output_min: ScalarOrList,
    /// `kp` (default 0.25). A scalar is multiplied by each actuator's
    /// control range width; a list is used as given (robosuite's quirk:
    /// `3` and `[3; n]` differ).
    pub kp: ScalarOrList,
    /// `policy_freq` in Hz (default 20).
    pub policy_freq: f64,
    /// `velocity_limits` (default none).
    pub velocity_limits: Option<VelocityLimits>,
    /// `interpolation` (default none).
    pub interpolation: Option<Interpolation>,
    /// `ramp_ratio` of the interpolator (default 0.2).
    pub ramp_ratio: f64,
    /// `use_torque_compensation` (default true): add `qfrc_bias`.
    pub use_torque_compensation: bool,
}

impl Default for JointVelocityConfig {
    fn default() -> Self {
        JointVelocityConfig {
            input_max: 1.0.into(),
            input_min: (-1.0).into(),
            output_max: 1.0.into(),
            output_min: (-1.0).into(),
            kp: 0.25.into(),
            policy_freq: 20.0,
            velocity_limits: None,
            interpolation: None,
            ramp_ratio: 0.2,
            use_torque_compensation: true,
        }
    }
}

impl JointVelocityConfig {
    /// The values of robosuite's shipped `joint_velocity.json`: `kp = 3`,
    /// outputs ±0.5, `velocity_limits = [-1, 1]`, no interpolation.
    pub fn robosuite_default_json() -> Self {
        JointVelocityConfig {
            output_max: 0.5.into(),
            output_min: (-0.5).into(),
            kp: 3.0.into(),
            velocity_limits: Some(VelocityLimits {
                min: (-1.0).into(),
                max: 1.0.into(),
            }),
            ..Self::default()
        }
    }
}

/// robosuite's `JointVelocityController`: a PID on joint velocity errors,
/// plus gravity/Coriolis compensation, whose torques are clipped to the
/// actuators' control ranges.
///
/// Per substep ([`run_controller`](Self::run_controller)):
/// `err = target - qvel`, `tau = kp*err + ki*summed_err + kd*mean(derr over
/// the last 5 substeps) + qfrc_bias`, `out = clip(tau, ctrlrange)`; the
/// integrator holds while the previous output was saturated.
///
/// Differences from robosuite (the FIXes of SPEC):
/// - an actuator without a control range is an error (robosuite reads
///   `0 0` and silently gets `kp = 0`);
/// - `use_torque_compensation` works (robosuite 1.5.2 crashes at
///   construction on the attribute's name; master's semantics are used);
/// - a wrong-length, NaN or infinite action is an error that changes no
///   state (robosuite asserts on the length and propagates NaN);
/// - list-valued settings of the wrong length, `input_max == input_min` and
///   `ramp_ratio <= 0` are configuration errors;
/// - [`reset`](Self::reset) clears the PID state (robosuite needs a new
///   controller for that);
/// - NaN or infinite velocities or bias forces, and a NaN torque (gains or
///   integrated error beyond the range of f64), are errors (robosuite
///   sends them on to MuJoCo).
///
/// ```
/// use mjcontrol::controllers::{JointVelocityConfig, JointVelocityController};
/// use mjcontrol::sim::MjSim;
///
/// let mut sim = MjSim::from_xml_path(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/arm7.xml"))?;
/// sim.reset_to_keyframe("home")?;
/// let joints = ["joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "joint7"];
/// let mut arm = JointVelocityController::new(&sim, &joints, JointVelocityConfig::robosuite_default_json())?;
/// assert_eq!(arm.kp()[0], 3.0 * 174.0); // kp * ctrlrange width (87 - -87)
/// sim.forward()?;
/// arm.set_goal(&sim, &[0.2; 7])?;
/// let torques = arm.run_controller(&sim)?;
/// assert_eq!(torques.len(), 7);
/// # Ok::<(), mjcontrol::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct JointVelocityController {
    joints: ControlledJoints,
    scaler: ActionScaler,
    velocity_limits: Option<(Vec<f64>, Vec<f64>)>,
    interpolator: Option<LinearInterpolator>,
    use_torque_compensation: bool,
    policy_freq: f64,
    /// Gains as configured, for the accessors.
    kp: Vec<f64>,
    ki: Vec<f64>,
    kd: Vec<f64>,
    /// What a substep reads and writes, a lane of joints at a time.
    lanes: Vec<JointLane>,
    /// The first dof when the joints' dofs are consecutive (as in most
    /// arms): their state is then read a whole lane at a time.
    first_dof: Option<usize>,
    /// Zero bias forces, one per joint: what is added without torque
    /// compensation.
    no_bias: Vec<f64>,
    // state,
    goal: Lanes,
    has_goal: bool,
    target: Lanes,
    derr_buf: RingBuffer<DERIVATIVE_BUFFER>,
    saturated: bool,
    torques: Lanes,
}

/// One lane of joints (see `lanes`): everything a substep reads and writes
/// for them, side by side, so that the per-substep pass follows one pointer.
/// Every field is 16 bytes and the struct 16-byte aligned, so each lane is
/// aligned as a vector register and the arithmetic reads it in place.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(16))]
struct JointLane {
    /// Where their velocities and bias forces are read.
    dofs: IndexLane,
    /// 1 for a joint, 0 for padding.
    mask: Lane,
    kp: Lane,
    ki: Lane,
    kd: Lane,
    torque_min: Lane,
    torque_max: Lane,
    // state,
    last_err: Lane,
    summed_err: Lane,
    // per-substep scratch.
    vel: Lane,
    bias: Lane,
}

/// Copies `vel` and `bias` (one per joint, in lane order) into the lanes,
/// the last lane padded by its mask;
/// returns the sum of `value * 0` per lane entry, NaN exactly when a value
/// is NaN or infinite.
#[inline(always)]
fn read_run(lanes: &mut [JointLane], vel: &[f64], bias: &[f64]) -> Lane {
    /// The mask of a whole lane.
    const WHOLE: Lane = [1.0; LANES];
    let mut probe = [0.0; LANES];
    let mut read = |lane: &mut JointLane, v: Lane, b: Lane| {
        (lane.vel, lane.bias) = (v, b);
        probe = zip_with(&probe, &v, |p, v| p + v * 0.0);
        probe = zip_with(&probe, &b, |p, b| p + b * 0.0);
    };
    // The chunks first: zip stops on them without taking a lane.
    let (whole, bias_whole) = (vel.chunks_exact(LANES), bias.chunks_exact(LANES));
    let (rest, bias_rest) = (whole.remainder(), bias_whole.remainder());
    let mut lanes = lanes.iter_mut();
    for ((v, b), l) in whole.zip(bias_whole).zip(lanes.by_ref()) {
        read(l, padded(v, &WHOLE), padded(b, &WHOLE));
    }
    if let (Some(l), false) = (lanes.next(), rest.is_empty()) {
        let mask = l.mask;
        read(l, padded(rest, &mask), padded(bias_rest, &mask));
    }
    probe
}

/// What one substep's PID pass over the lanes reads and writes.
struct PidPass<'a> {
    lanes: &'a mut [JointLane],
    /// Each lane's derivative ring buffer slots, and the one to write.
    history: &'a mut [[Lane; DERIVATIVE_BUFFER]],
    next: usize,
    /// Entries in the ring buffer once this one is in.
    held: usize,
    target: &'a [Lane],
    torques: &'a mut [Lane],
}

impl PidPass<'_> {
    /// The torques into `torques`, lane by lane, the slices zipped so that
    /// nothing is indexed: the body is straight-line vector code for a lane
    /// of joints (see `lanes`). `INTEGRATE`: add the error to `summed_err`
    /// (robosuite: unless the last output was saturated). Returns, per lane
    /// entry, the sum of `|out - tau|`: non-zero (or NaN) exactly when a
    /// torque was clipped (or is NaN), as `out != tau` for some joint.
    #[inline(always)]
    fn run<const INTEGRATE: bool>(self) -> Lane {
        let next = self.next;
        let mut clipped = [0.0; LANES];
        let per_lane = self.lanes.iter_mut().zip(self.history);
        let outputs = self.target.iter().zip(self.torques);
        for ((lane, history), (target, torque)) in per_lane.zip(outputs) {
            // Read by value: the loads keep the lane's 16-byte alignment,
            // so they fold into the arithmetic.
            let JointLane {
                kp,
                ki,
                kd,
                torque_min,
                torque_max,
                last_err,
                summed_err,
                vel,
                bias,
                ..
            } = *lane;
            let err = zip_with(target, &vel, |t, v| t - v);
            history[next] = zip_with(&err, &last_err, |e, last| e - last);
            lane.last_err = err;
            if INTEGRATE {
                lane.summed_err = zip_with(&summed_err, &err, |s, e| s + e);
            }
            let derr_mean = average_lane(history, self.held);
            // robosuite's order: ((kp e + ki sum) + kd mean) + compensation
            let p = zip_with(&kp, &err, |k, e| k * e);
            let i = zip_with(&ki, &lane.summed_err, |k, s| k * s);
            let d = zip_with(&kd, &derr_mean, |k, m| k * m);
            let pi = zip_with(&p, &i, |p, i| p + i);
            let pid = zip_with(&pi, &d, |pi, d| pi + d);
            let tau = zip_with(&pid, &bias, |pid, b| pid + b);
            let out = zip_with(&tau, &torque_min, |t, lo| if t < lo { lo } else { t });
            let out = zip_with(&out, &torque_max, |t, hi| if t > hi { hi } else { t });
            let off = zip_with(&out, &tau, |o, t| (o - t).abs());
            clipped = zip_with(&clipped, &off, |c, o| c + o);
            *torque = out;
        }
        clipped
    }
}

impl JointLane {
    /// The lanes of `n` joints, from their per-joint values.
    fn build(
        dofs: &[usize],
        kp: &[f64],
        ki: &[f64],
        kd: &[f64],
        torque_min: &[f64],
        torque_max: &[f64],
    ) -> Vec<JointLane> {
        let lane = |values: &[f64], j: usize| {
            let mut lane = [0.0; LANES];
            for (l, v) in lane.iter_mut().zip(values.iter().skip(j * LANES)) {
                *l = *v;
            }
            lane
        };
        let ones = vec![1.0; dofs.len()];
        index_lanes(dofs)
            .into_iter()
            .enumerate()
            .map(|(j, dofs)| JointLane {
                dofs,
                mask: lane(&ones, j),
                kp: lane(kp, j),
                ki: lane(ki, j),
                kd: lane(kd, j),
                torque_min: lane(torque_min, j),
                torque_max: lane(torque_max, j),
                last_err: [0.0; LANES],
                summed_err: [0.0; LANES],
                vel: [0.0; LANES],
                bias: [0.0; LANES],
            })
            .collect()
    }

    /// Field `field` of every lane, joint by joint (without the padding).
    fn values(lanes: &[JointLane], n: usize, field: impl Fn(&JointLane) -> &Lane) -> Vec<f64> {
        lanes.iter().flat_map(|l| *field(l)).take(n).collect()
    }
}

impl JointVelocityController {
    /// Builds the controller for the named joints of `sim`'s model; each must
    /// be a hinge or slide joint driven by exactly one ctrl-limited actuator.
    pub fn new<S: AsRef<str>>(
        sim: &MjSim,
        joints: &[S],
        config: JointVelocityConfig,
    ) -> Result<Self> {
        Self::with_joints(
            sim,
            ControlledJoints::from_joint_names(sim, joints)?,
            config,
        )
    }

    /// Builds the controller for the named actuators of `sim`'s model; the
    /// joints are those their transmissions drive.
    pub fn from_actuators<S: AsRef<str>>(
        sim: &MjSim,
        actuators: &[S],
        config: JointVelocityConfig,
    ) -> Result<Self> {
        Self::with_joints(
            sim,
            ControlledJoints::from_actuator_names(sim, actuators)?,
            config,
        )
    }

    /// Builds the controller for joints already resolved against `sim`.
    pub fn with_joints(
        sim: &MjSim,
        joints: ControlledJoints,
        config: JointVelocityConfig,
    ) -> Result<Self> {
        joints.check_model(sim)?;
        let n = joints.len();
        if n == 0 {
            return Err(Error::Config {
                field: "joints".to_owned(),
                reason: "no joints to control".to_owned(),
            });
        }
        let scaler = ActionScaler::new(
            n,
            &config.input_min,
            &config.input_max,
            &config.output_min,
            &config.output_max,
        )?;
        let mut kp = config.kp.to_vec(n, "kp")?;
        if let ScalarOrList::Scalar(_) = config.kp {
            for (i, k) in kp.iter_mut().enumerate() {
                *k *= joints.ctrl_max[i] - joints.ctrl_min[i];
            }
        }
        if let Some(i) = kp.iter().position(|k| !k.is_finite()) {
            return Err(Error::Config {
                field: "kp".to_owned(),
                reason: format!(
                    "kp times the control range of joint {:?} is beyond the range of f64",
                    joints.names[i]
                ),
            });
        }
        let ki: Vec<f64> = kp.iter().map(|k| k * 0.005).collect();
        let kd: Vec<f64> = kp.iter().map(|k| k * 0.001).collect();
        let velocity_limits = match &config.velocity_limits {
            None => None,
            Some(limits) => {
                let lo = limits.min.to_vec(n, "velocity_limits[0]")?;
                let hi = limits.max.to_vec(n, "velocity_limits[1]")?;
                if let Some(i) = (0..n).find(|&i| lo[i] > hi[i]) {
                    return Err(Error::Config {
                        field: "velocity_limits".to_owned(),
                        reason: format!(
                            "minimum {} exceeds maximum {} for joint {i}",
                            lo[i], hi[i]
                        ),
                    });
                }
                Some((lo, hi))
            }
        };
        if !(config.policy_freq.is_finite() && config.policy_freq > 0.0) {
            return Err(Error::Config {
                field: "policy_freq".to_owned(),
                reason: format!("{} is not a positive number", config.policy_freq),
            });
        }
        let interpolator = match config.interpolation {
            None => None,
            Some(Interpolation::Linear) => Some(LinearInterpolator::new(
                n,
                1.0 / sim.timestep(),
                config.policy_freq,
                config.ramp_ratio,
            )?),
        };
        Ok(JointVelocityController {
            lanes: JointLane::build(
                &joints.dofs,
                &kp,
                &ki,
                &kd,
                &joints.ctrl_min,
                &joints.ctrl_max,
            ),
            first_dof: first_of_run(&joints.dofs),
            no_bias: vec![0.0; n],
            kp,
            ki,
            kd,
            joints,
            scaler,
            velocity_limits,
            interpolator,
            use_torque_compensation: config.use_torque_compensation,
            policy_freq: config.policy_freq,
            goal: Lanes::zeros(n),
            has_goal: false,
            target: Lanes::zeros(n),
            derr_buf: RingBuffer::new(n),
            saturated: false,
            torques: Lanes::zeros(n),
        })
    }

    /// Takes a new action (robosuite's `set_goal`): the goal velocity is the
    /// scaled action, clipped to `velocity_limits`; the interpolator, if any,
    /// starts a new ramp towards it.
    ///
    /// A wrong length, NaN or infinite entry is an error and changes nothing.
    pub fn set_goal(&mut self, sim: &MjSim, action: &[f64]) -> Result<()> {
        self.joints.check_model(sim)?;
        check_values("JOINT_VELOCITY action", action, self.joints.len())?;
        self.apply_goal(Some(action))
    }

    /// Sets the goal from `action` (`None` = zeros), already validated.
    fn apply_goal(&mut self, action: Option<&[f64]>) -> Result<()> {
        match action {
            Some(action) => self.scale_goal(action.iter().copied()),
            None => self.scale_goal(std::iter::repeat(0.0)),
        }
        self.has_goal = true;
        if let Some(interp) = &mut self.interpolator {
            interp.set_goal(self.goal.as_slice())?;
        }
        Ok(())
    }

    /// goal = clip(scaled action, velocity limits).
    fn scale_goal(&mut self, action: impl Iterator<Item = f64>) {
        let goal = self.goal.as_mut_slice();
        for ((g, a), scaling) in goal.iter_mut().zip(action).zip(self.scaler.dimensions()) {
            *g = scaling.scale(a);
        }
        if let Some((lo, hi)) = &self.velocity_limits {
            for ((g, &lo), &hi) in goal.iter_mut().zip(lo).zip(hi) {
                *g = clip(*g, lo, hi);
            }
        }
    }

    /// Computes the joint torques for one substep (robosuite's
    /// `run_controller`), from the state of `sim` (velocities and bias
    /// forces as left by `mj_step1` or `mj_forward`).
    ///
    /// Without a goal yet, the goal of a zero action is set first (the
    /// centre of the output range, faithfully).
    ///
    /// The torques are finite and within the actuators' control ranges, or
    /// this is an error: a NaN or infinite velocity or bias force (before
    /// any state changes), or a NaN torque (gains or integrated error
    /// beyond the range of f64).
    pub fn run_controller(&mut self, sim: &MjSim) -> Result<&[f64]> {
        self.joints.check_model(sim)?;
        self.read_state(sim)?;
        if !self.has_goal {
            self.apply_goal(None)?;
        }
        // Without an interpolator the target is the goal itself.
        let target = match &mut self.interpolator {
            Some(interp) => {
                interp.next_into(self.target.as_mut_slice());
                &self.target
            }
            None => &self.goal,
        };
        let held = self.derr_buf.len_after_commit();
        let (history, next) = self.derr_buf.lanes_and_next_slot();
        let pass = PidPass {
            lanes: &mut self.lanes,
            history,
            next,
            held,
            target: target.lanes(),
            torques: self.torques.lanes_mut(),
        };
        // Two copies of the pass, so that the integrator's hold is a branch
        // taken once, not a select in every lane: the next substep's torques
        // then need not wait for this one's saturation test.
        let clipped = if self.saturated {
            pass.run::<false>()
        } else {
            pass.run::<true>()
        };
        self.derr_buf.commit_next();
        let c = &clipped;
        let total = c[0] + c[1];
        self.saturated = total != 0.0;
        if total.is_nan() {
            return Err(self.nan_torque());
        }
        Ok(self.torques.as_slice())
    }

    /// The error for a NaN among the torques just computed.
    #[cold]
    fn nan_torque(&self) -> Error {
        let torques = self.torques.as_slice();
        let index = torques.iter().position(|t| t.is_nan()).unwrap_or(0);
        Error::NonFinite {
            what: format!(
                "torque of joint {:?} (gains or integrated error beyond f64)",
                self.joints.names.get(index).map_or("?", String::as_str)
            ),
            index,
            value: f64::NAN,
        }
    }

    /// Gathers the controlled joints' velocities and (with torque
    /// compensation) bias forces; a NaN or infinity among them is an error
    /// before any state changes.
    fn read_state(&mut self, sim: &MjSim) -> Result<()> {
        let (qvel, qfrc_bias) = (sim.qvel(), sim.qfrc_bias());
        let compensate = self.use_torque_compensation;
        // x * 0 is 0, or NaN exactly when x is NaN or infinite: summed over
        // all lanes and tested once.
        let mut probe = [0.0; LANES];
        let n = self.joints.len();
        let run = self
            .first_dof
            .map(|d| (qvel.get(d..d + n), qfrc_bias.get(d..d + n)));
        if let Some((Some(vel), Some(bias))) = run {
            // Consecutive dofs: whole lanes straight out of the arrays.
            let bias = if compensate { bias } else { &self.no_bias };
            probe = read_run(&mut self.lanes, vel, bias);
        } else {
            for lane in &mut self.lanes {
                // The padding gathers the lane's first joint again; the mask
                // zeroes it (and leaves a NaN or infinity a NaN).
                lane.vel = zip_with(&gather(qvel, &lane.dofs), &lane.mask, |v, m| v * m);
                probe = zip_with(&probe, &lane.vel, |p, v| p + v * 0.0);
                if compensate {
                    lane.bias = zip_with(&gather(qfrc_bias, &lane.dofs), &lane.mask, |b, m| b * m);
                    probe = zip_with(&probe, &lane.bias, |p, b| p + b * 0.0);
                }
            }
        }
        if all_finite(&probe) {
            return Ok(());
        }
        let n = self.joints.len();
        let vel = JointLane::values(&self.lanes, n, |l| &l.vel);
        let bias = JointLane::values(&self.lanes, n, |l| &l.bias);
        let index = (0..n)
            .find(|&i| !(vel[i].is_finite() && bias[i].is_finite()))
            .unwrap_or(0);
        let value = if vel[index].is_finite() {
            bias[index]
        } else {
            vel[index]
        };
        Err(Error::NonFinite {
            what: format!("qvel / qfrc_bias of joint {:?}", self.joints.names[index]),
            index,
            value,
        })
    }

    /// robosuite's `reset_goal`: the goal becomes exactly zero (not the
    /// output centre) and the interpolator ramps towards it; the PID state is
    /// kept, faithfully.
    pub fn reset_goal(&mut self) {
        self.goal.fill(0.0);
        self.has_goal = true;
        if let Some(interp) = &mut self.interpolator {
            // Same dimension by construction: cannot fail.
            let _ = interp.set_goal(self.goal.as_slice());
        }
    }

    /// Clears goal, PID state and interpolator, as if just built (FIX:
    /// robosuite only gets this by building a new controller).
    pub fn reset(&mut self) {
        self.goal.fill(0.0);
        self.has_goal = false;
        self.target.fill(0.0);
        for lane in &mut self.lanes {
            lane.last_err = [0.0; LANES];
            lane.summed_err = [0.0; LANES];
        }
        self.derr_buf.clear();
        self.saturated = false;
        self.torques.fill(0.0);
        if let Some(interp) = &mut self.interpolator {
            interp.reset();
        }
    }

    /// The controlled joints and their actuators.
    pub fn joints(&self) -> &ControlledJoints {
        &self.joints
    }
    /// The goal velocity (robosuite's `goal_vel`), `None` before the first
    /// goal.
    pub fn goal(&self) -> Option<&[f64]> {
        self.has_goal.then_some(self.goal.as_slice())
    }
    /// The velocity target (robosuite's `current_vel`): the interpolator's
    /// output of the last substep, or without an interpolator the goal.
    pub fn target(&self) -> &[f64] {
        match self.interpolator {
            Some(_) => self.target.as_slice(),
            None => self.goal.as_slice(),
        }
    }
    /// The velocity error of the last substep (`last_err`), copied out of
    /// the per-lane state.
    pub fn last_err(&self) -> Vec<f64> {
        JointLane::values(&self.lanes, self.joints.len(), |l| &l.last_err)
    }
    /// The integrated error (`summed_err`), copied out of the per-lane
    /// state.
    pub fn summed_err(&self) -> Vec<f64> {
        JointLane::values(&self.lanes, self.joints.len(), |l| &l.summed_err)
    }
    /// Whether the last output was clipped (`saturated`); the integrator
    /// holds on the next substep when it was.
    pub fn saturated(&self) -> bool {
        self.saturated
    }
    /// The derivative ring buffer (`derr_buf`).
    pub fn derivative_buffer(&self) -> &RingBuffer<DERIVATIVE_BUFFER> {
        &self.derr_buf
    }
    /// Proportional gains (`kp`).
    pub fn kp(&self) -> &[f64] {
        &self.kp
    }
    /// Integral gains (`ki = 0.005 kp`).
    pub fn ki(&self) -> &[f64] {
        &self.ki
    }
    /// Derivative gains (`kd = 0.001 kp`).
    pub fn kd(&self) -> &[f64] {
        &self.kd
    }
    /// The torques of the last substep (`torques`).
    pub fn torques(&self) -> &[f64] {
        self.torques.as_slice()
    }
    /// The velocity limits, per joint, if configured.
    pub fn velocity_limits(&self) -> Option<(&[f64], &[f64])> {
        self.velocity_limits
            .as_ref()
            .map(|(lo, hi)| (&lo[..], &hi[..]))
    }
    /// The goal interpolator, if configured.
    pub fn interpolator(&self) -> Option<&LinearInterpolator> {
        self.interpolator.as_ref()
    }
    /// The action scaling.
    pub fn scaler(&self) -> &ActionScaler {
        &self.scaler
    }
    /// Whether `qfrc_bias` is added to the torques.
    pub fn uses_torque_compensation(&self) -> bool {
        self.use_torque_compensation
    }
    /// `"JOINT_VELOCITY"` (robosuite's `name`).
    pub fn name(&self) -> &'static str {
        "JOINT_VELOCITY"
    }
    /// The action length: one per joint (`control_dim`).
    pub fn control_dim(&self) -> usize {
        self.joints.len()
    }
    /// `(input_min, input_max)` (robosuite's `control_limits`).
    pub fn control_limits(&self) -> (&[f64], &[f64]) {
        self.scaler.input_limits()
    }
    /// The actuators driven, in joint order.
    pub fn actuator_ids(&self) -> &[usize] {
        &self.joints.actuators
    }
}

impl Controller for JointVelocityController {
    fn name(&self) -> &'static str {
        JointVelocityController::name(self)
    }
    fn control_dim(&self) -> usize {
        JointVelocityController::control_dim(self)
    }
    fn control_limits(&self) -> (&[f64], &[f64]) {
        JointVelocityController::control_limits(self)
    }
    fn policy_freq(&self) -> f64 {
        self.policy_freq
    }
    fn joints(&self) -> &ControlledJoints {
        &self.joints
    }
    fn commanded_velocity(&self) -> &[f64] {
        self.target()
    }
    /// The torques are clipped to the control ranges and checked finite.
    fn output_within_limits(&self) -> bool {
        true
    }
    fn set_goal(&mut self, sim: &MjSim, action: &[f64]) -> Result<()> {
        JointVelocityController::set_goal(self, sim, action)
    }
    fn run_controller(&mut self, sim: &MjSim) -> Result<&[f64]> {
        JointVelocityController::run_controller(self, sim)
    }
    fn reset_goal(&mut self, sim: &MjSim) -> Result<()> {
        self.joints.check_model(sim)?;
        JointVelocityController::reset_goal(self);
        Ok(())
    }
    fn reset(&mut self, sim: &MjSim) -> Result<()> {
        self.joints.check_model(sim)?;
        JointVelocityController::reset(self);
        Ok(())
    }
}

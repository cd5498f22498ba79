#!/usr/bin/env python3
"""Golden reference numbers from robosuite 1.5.2's own JointVelocityController.

Drives robosuite's `robosuite.controllers.parts.generic.joint_vel.JointVelocityController`
(and, for the interpolated scenario, robosuite's `robosuite.utils.traj_utils.LinearInterpolator`)
on assets/arm7.xml through robosuite's own `robosuite.utils.binding_utils.MjSim` wrapper, with the
same substep loop robosuite's environments use when `lite_physics=True`
(robosuite/environments/base.py, MujocoEnv.step):

    for s in range(25):                      # 0.05 s policy period / 0.002 s timestep
        mj_step1(model, data)
        if s == 0: controller.set_goal(a(k))
        torques = controller.run_controller()
        data.ctrl[0:7] = clip(torques, ctrl_low, ctrl_high)
        RECORD ROW
        mj_step2(model, data)

No robosuite environment is created: only the controller and the sim.

Writes tests/data/robosuite_jv_<scenario>.csv (one row per substep, floats as repr(float)),
and tests/data/robosuite_jv_README.md. Not run by CI; see scripts/golden/README.md.

Usage:  python scripts/golden/robosuite_joint_velocity.py [--out-dir DIR]
"""

import argparse
import math
import os
import sys

import mujoco
import numpy as np

import robosuite
from robosuite.controllers.parts.generic.joint_vel import JointVelocityController
from robosuite.utils.binding_utils import MjSim
from robosuite.utils.traj_utils import LinearInterpolator

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MODEL_XML = os.path.join(REPO, "assets", "arm7.xml")


def load_sim():
    """robosuite's MjSim on arm7, loaded by path: arm7.xml includes
    arm7_robot.xml, which MjSim.from_xml_file (it reads the file into a
    string) would look for in the working directory."""
    return MjSim(mujoco.MjModel.from_xml_path(MODEL_XML))

NDOF = 7
SUBSTEPS = 25  # int(control_timestep / model_timestep) = 0.05 / 0.002
POLICY_STEPS = 12


class _BiasWithFlag(np.ndarray):
    """qfrc_bias of the controlled dofs, whose truth value is the use_torque_compensation flag.

    Any arithmetic on it yields a plain ndarray (so torques, clip results, the saturation test etc.
    are ordinary arrays with ordinary truth values).
    """

    def __bool__(self):
        return self._use

    def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
        inputs = tuple(x.view(np.ndarray) if isinstance(x, _BiasWithFlag) else x for x in inputs)
        return getattr(ufunc, method)(*inputs, **kwargs)


class PatchedJointVelocityController(JointVelocityController):
    """robosuite 1.5.2's JointVelocityController with two minimal fixes; its own run_controller,
    set_goal, scale_action, gains, RingBuffer and anti-windup logic run unchanged.

    Fix 1 -- robosuite 1.5.2 bug (crash at construction).
      joint_vel.py line 127 does
          self.torque_compensation = kwargs.get("use_torque_compensation", True)
      but `torque_compensation` is a read-only property of the base Controller
      (controller.py: returns sim.data.qfrc_bias[qvel_index]), so construction raises
          AttributeError: property 'torque_compensation' of 'JointVelocityController' object has no setter
      run_controller (line 192) then uses the same name both as the on/off flag and as the torque:
          if self.torque_compensation:
              torques = kp*err + ki*summed_err + kd*derr_buf.average + self.torque_compensation
      so even with a setter the `if` would raise "truth value of an array ... is ambiguous".
      robosuite's master branch (and 1.5.2's own joint_pos.py / joint_tor.py) store the flag as
      `self.use_torque_compensation` and test `if self.use_torque_compensation:`, adding
      qfrc_bias[qvel_index] when it is true.  Here the property gets a setter that stores the flag
      under master's name, and the getter returns qfrc_bias[qvel_index] (read from sim.data at
      call time, as in robosuite) wrapped so that its truth value is that flag.  Result: exactly
      master's semantics, with 1.5.2's run_controller code untouched.

    Fix 2 -- mujoco 4.x API change (crash at construction, in Controller.update()).
      controller.py line 227 does
          mujoco.mj_fullM(self.sim.model._model, mass_matrix, self.sim.data.qM)
      mujoco 4.x's MjData has no `qM` (AttributeError: 'MjData' object has no attribute 'qM') and
      its mj_fullM signature is mj_fullM(m, d, dst).  update() below is Controller.update()
      verbatim except for that one call.  The mass matrix is not used by the joint-velocity law;
      the state-reading logic (new_update flag, lite_physics, force) is unchanged.
    """

    @property
    def torque_compensation(self):
        bias = np.array(self.sim.data.qfrc_bias[self.qvel_index]).view(_BiasWithFlag)
        bias._use = bool(getattr(self, "use_torque_compensation", True))
        return bias

    @torque_compensation.setter
    def torque_compensation(self, flag):
        self.use_torque_compensation = bool(flag)

    def update(self, force=False):
        if self.new_update or force:
            if self.lite_physics and not force:
                pass
            else:
                self.sim.forward()

            if self.ref_name is not None:
                self.update_reference_data()

            self.joint_pos = np.array(self.sim.data.qpos[self.qpos_index])
            self.joint_vel = np.array(self.sim.data.qvel[self.qvel_index])

            nv = self.sim.model.nv
            mass_matrix = np.zeros((nv, nv), dtype=np.float64, order="C")
            mujoco.mj_fullM(self.sim.model._model, self.sim.data._data, mass_matrix)  # mujoco 4.x signature
            self.mass_matrix = mass_matrix[self.qvel_index, :][:, self.qvel_index]

            self.new_update = False


# Scenario configs.  Keys other than the controller's own arguments ("interpolation", "ramp_ratio",
# "type") are what robosuite's json configs carry; the factory consumes them as below.
SCENARIOS = {
    # robosuite's shipped controllers/config/default/parts/joint_velocity.json
    "shipped": dict(
        config=dict(type="JOINT_VELOCITY", input_max=1, input_min=-1, output_max=0.5, output_min=-0.5,
                    kp=3.0, velocity_limits=[-1, 1], interpolation=None, ramp_ratio=0.2),
        action=lambda k, i: 0.9 * math.sin(0.7 * k + i),
        action_text="a_i(k) = 0.9*sin(0.7*k + i)",
    ),
    "linear": dict(
        config=dict(type="JOINT_VELOCITY", input_max=1, input_min=-1, output_max=0.5, output_min=-0.5,
                    kp=3.0, velocity_limits=[-1, 1], interpolation="linear", ramp_ratio=0.2),
        action=lambda k, i: 0.9 * math.sin(0.7 * k + i),
        action_text="a_i(k) = 0.9*sin(0.7*k + i)",
    ),
    "saturating": dict(
        config=dict(type="JOINT_VELOCITY", input_max=1, input_min=-1, output_max=5, output_min=-5,
                    kp=3.0, velocity_limits=None, interpolation=None, ramp_ratio=0.2),
        action=lambda k, i: math.sin(1.3 * k + 2 * i),
        action_text="a_i(k) = sin(1.3*k + 2*i)",
    ),
    "list_kp": dict(
        config=dict(type="JOINT_VELOCITY", input_max=1, input_min=-1, output_max=1, output_min=-1,
                    kp=[50, 50, 50, 50, 50, 50, 50], velocity_limits=None, interpolation=None, ramp_ratio=0.2),
        action=lambda k, i: 0.5 * math.cos(0.9 * k + i),
        action_text="a_i(k) = 0.5*cos(0.9*k + i)",
    ),
}

POLICY_FREQ = 20
USE_TORQUE_COMPENSATION = True
LITE_PHYSICS = True


def build_controller(sim, config):
    """Mirror of robosuite's Robot._load_controller + arm_controller_factory for one 7-joint arm."""
    m = sim.model._model
    params = dict(config)
    params["sim"] = sim
    params["ref_name"] = None  # no end-effector site needed by the joint-velocity law
    params["part_name"] = "right"
    params["naming_prefix"] = ""
    params["ndim"] = NDOF
    params["policy_freq"] = POLICY_FREQ
    params["lite_physics"] = LITE_PHYSICS
    params["use_torque_compensation"] = USE_TORQUE_COMPENSATION
    params["joint_indexes"] = {
        "joints": list(range(NDOF)),
        "qpos": [int(m.jnt_qposadr[j]) for j in range(NDOF)],
        "qvel": [int(m.jnt_dofadr[j]) for j in range(NDOF)],
    }
    # robosuite's Robot.torque_limits: the actuators' ctrlrange
    params["actuator_range"] = (m.actuator_ctrlrange[:NDOF, 0].copy(), m.actuator_ctrlrange[:NDOF, 1].copy())

    # arm_controller_factory(name="JOINT_VELOCITY", params)
    interpolator = None
    if params["interpolation"] == "linear":
        interpolator = LinearInterpolator(
            ndim=params["ndim"],
            controller_freq=(1 / params["sim"].model.opt.timestep),
            policy_freq=params["policy_freq"],
            ramp_ratio=params["ramp_ratio"],
        )
    return PatchedJointVelocityController(interpolator=interpolator, **params)


def fmt(x):
    return repr(float(x))


def run_scenario(name, spec):
    sim = load_sim()
    m, d = sim.model._model, sim.data._data
    assert (m.nq, m.nv, m.nu) == (NDOF, NDOF, NDOF)
    assert m.opt.timestep == 0.002
    key = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home")
    assert key >= 0
    mujoco.mj_resetDataKeyframe(m, d, key)
    mujoco.mj_forward(m, d)

    ctrl = build_controller(sim, spec["config"])
    assert ctrl.use_torque_compensation is USE_TORQUE_COMPENSATION
    lo, hi = m.actuator_ctrlrange[:NDOF, 0].copy(), m.actuator_ctrlrange[:NDOF, 1].copy()

    info = {"kp": ctrl.kp.copy(), "ki": ctrl.ki.copy(), "kd": ctrl.kd.copy(), "saturated_rows": 0,
            "saturated_components": 0, "all_saturated_rows": 0, "total_steps": None}
    if ctrl.interpolator is not None:
        info["total_steps"] = ctrl.interpolator.total_steps

    rows = []
    for k in range(POLICY_STEPS):
        action = np.array([spec["action"](k, i) for i in range(NDOF)])
        for s in range(SUBSTEPS):
            mujoco.mj_step1(m, d)
            if s == 0:
                ctrl.set_goal(action)
            torques = np.array(ctrl.run_controller())
            d.ctrl[0:NDOF] = np.clip(torques, lo, hi)

            qpos = np.array(d.qpos[0:NDOF])
            qvel = np.array(d.qvel[0:NDOF])
            bias = np.array(d.qfrc_bias[0:NDOF])

            # The controller read this substep's state (after mj_step1), not a stale one.
            assert np.array_equal(ctrl.joint_pos, qpos) and np.array_equal(ctrl.joint_vel, qvel), (name, k, s)
            # robosuite master's law, re-evaluated from the controller's own internal terms
            # (checks that fix 1 adds exactly qfrc_bias of the controlled dofs).
            expect = np.clip(
                ctrl.kp * ctrl.last_err + ctrl.ki * ctrl.summed_err + ctrl.kd * ctrl.derr_buf.average + bias, lo, hi
            )
            assert np.array_equal(torques, expect), (name, k, s)

            if ctrl.saturated:
                info["saturated_rows"] += 1
            at_limit = (torques <= lo) | (torques >= hi)
            info["saturated_components"] += int(np.sum(at_limit))
            info["all_saturated_rows"] += int(np.all(at_limit))

            rows.append([k, s] + list(qpos) + list(qvel) + list(bias) + list(action) + list(torques))
            mujoco.mj_step2(m, d)
    return rows, info


HEADER = ",".join(
    ["policy_step", "substep"]
    + [f"{p}_{i}" for p in ("qpos", "qvel", "qfrc_bias", "action", "torque") for i in range(NDOF)]
)


def write_csv(path, rows):
    with open(path, "w", newline="\n") as f:
        f.write(HEADER + "\n")
        for r in rows:
            f.write(",".join([str(int(r[0])), str(int(r[1]))] + [fmt(x) for x in r[2:]]) + "\n")


def describe(cfg):
    parts = [f"kp={cfg['kp']!r}", f"input_min/max={cfg['input_min']}/{cfg['input_max']}",
             f"output_min/max={cfg['output_min']}/{cfg['output_max']}", f"velocity_limits={cfg['velocity_limits']!r}",
             f"interpolation={cfg['interpolation']!r}"]
    if cfg["interpolation"] is not None:
        parts.append(f"ramp_ratio={cfg['ramp_ratio']}")
    return ", ".join(parts)


def write_readme(path, infos):
    lines = [
        "# robosuite JointVelocityController golden data",
        "",
        "`robosuite_jv_<scenario>.csv`: reference trajectories of robosuite's own",
        "`robosuite.controllers.parts.generic.joint_vel.JointVelocityController` (and its",
        "`robosuite.utils.traj_utils.LinearInterpolator`) driving `assets/arm7.xml` from keyframe `home`,",
        "generated by `scripts/golden/robosuite_joint_velocity.py` (see `scripts/golden/README.md`).",
        "",
        f"Versions: robosuite {robosuite.__version__}, mujoco (Python) {mujoco.__version__}, numpy {np.__version__},",
        f"Python {sys.version.split()[0]}.",
        "",
        "Loop (robosuite's `lite_physics=True` env step), per policy step k, 25 substeps s:",
        "`mj_step1`; at s=0 `set_goal(a(k))`; `run_controller()`; `ctrl = clip(torque, ctrlrange)`;",
        "record; `mj_step2`. 12 policy steps, 300 rows per file. policy_freq=20, timestep 0.002,",
        "torque compensation on (qfrc_bias of dofs 0..6 added), lite_physics=True.",
        "",
        "Columns: `qpos_i`, `qvel_i`, `qfrc_bias_i` are dofs 0..6 after `mj_step1` (the state the",
        "controller read); `action_i` is the policy step's raw action; `torque_i` is what",
        "`run_controller()` returned (robosuite already clips it to the actuator ctrlrange, so the",
        "later clip is a no-op). Floats are Python `repr` (shortest round-trip).",
        "",
        "Two minimal fixes were needed to run robosuite 1.5.2 with mujoco 4.x (documented in the",
        "script): the `torque_compensation` flag/property name clash in joint_vel.py (flag stored as",
        "`use_torque_compensation`, as on robosuite master), and `Controller.update()`'s",
        "`mj_fullM(m, dst, d.qM)` call (mujoco 4.x: `mj_fullM(m, d, dst)`; mass matrix unused here).",
        "",
        "Scenarios:",
        "",
    ]
    for name, spec in SCENARIOS.items():
        info = infos[name]
        extra = (f"; saturated rows: {info['saturated_rows']}/300 (all 7 joints: {info['all_saturated_rows']}),"
                 f" saturated torque entries: {info['saturated_components']}/2100")
        if info["total_steps"] is not None:
            extra += f"; interpolator total_steps={info['total_steps']!r}"
        lines.append(f"- `{name}`: {describe(spec['config'])}; {spec['action_text']}{extra}.")
    lines += [
        "",
        "Gains: a scalar kp (Python int/float) is scaled per joint by the ctrlrange width,",
        "kp_i = kp*(high_i - low_i) (3.0 -> 522 for joints 1-4, 72 for 5-7); a list kp is used as is.",
        "ki = 0.005*kp, kd = 0.001*kp.",
        "",
        "A row is saturated when robosuite's clip changed at least one joint's torque (the controller's",
        "`saturated` flag, which freezes the integral term on the next substep).",
        "",
        "LinearInterpolator (linear scenario): total_steps = ceil(ramp_ratio*(1/timestep)/policy_freq) = 5;",
        "it keeps `start` fixed during a ramp and returns start + (goal-start)/(total_steps-step), so the",
        "setpoint goes 1/5, 1/4, 1/3, 1/2, 1 of the way to the goal on substeps 0..4 (not 0.2, 0.4, ...),",
        "then stays at the goal. The first ramp starts from 0; each later one from the previous goal.",
        "",
        "Physics is MuJoCo as shipped in the Python package named above; another MuJoCo build may",
        "differ in the last bits, so compare with a tolerance.",
        "",
    ]
    with open(path, "w", newline="\n") as f:
        f.write("\n".join(lines))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out-dir", default=os.path.join(REPO, "tests", "data"))
    args = ap.parse_args()
    os.makedirs(args.out_dir, exist_ok=True)

    infos = {}
    for name, spec in SCENARIOS.items():
        rows, info = run_scenario(name, spec)
        assert len(rows) == POLICY_STEPS * SUBSTEPS
        path = os.path.join(args.out_dir, f"robosuite_jv_{name}.csv")
        write_csv(path, rows)
        infos[name] = info
        print(f"{name}: wrote {path}; kp={info['kp'].tolist()}; saturated rows {info['saturated_rows']}/300, "
              f"saturated components {info['saturated_components']}; interpolator total_steps={info['total_steps']!r}")
    write_readme(os.path.join(args.out_dir, "robosuite_jv_README.md"), infos)


if __name__ == "__main__":
    main()

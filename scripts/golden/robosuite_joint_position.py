#!/usr/bin/env python3
"""Golden reference numbers from robosuite 1.5.2's own JointPositionController and JointTorqueController.

Builds robosuite's `robosuite.controllers.parts.generic.joint_pos.JointPositionController` and
`robosuite.controllers.parts.generic.joint_tor.JointTorqueController` through robosuite's own
`arm_controller_factory` (which also makes robosuite's `LinearInterpolator` when asked), on
assets/arm7.xml through robosuite's `robosuite.utils.binding_utils.MjSim` wrapper, and drives them
with the substep loop robosuite's environments use when `lite_physics=True`
(robosuite/environments/base.py, MujocoEnv.step; robosuite/robots/fixed_base_robot.py, control):

    controller.reset_goal()                  # as Robot.reset() -> CompositeController.reset()
    for each policy step k:
        for s in range(25):                  # 0.05 s policy period / 0.002 s timestep
            mj_step1(model, data)
            if s == 0: controller.set_goal(a(k))
            torques = controller.run_controller()
            data.ctrl[0:7] = clip(torques, ctrl_low, ctrl_high)
            RECORD ROW
            mj_step2(model, data)

No robosuite environment is created: only the controller and the sim.

Writes tests/data/robosuite_jp_<scenario>.csv and tests/data/robosuite_jt_<scenario>.csv (one row
per substep, floats as repr(float)) and tests/data/robosuite_jp_jt_README.md. Not run by CI; see
scripts/golden/README.md.

Usage:  python scripts/golden/robosuite_joint_position.py [--out-dir DIR]
"""

import argparse
import math
import os
import sys

import mujoco
import numpy as np

import robosuite
from robosuite.controllers.parts import controller as controller_module
from robosuite.controllers.parts.controller_factory import arm_controller_factory
from robosuite.utils.binding_utils import MjSim

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MODEL_XML = os.path.join(REPO, "assets", "arm7.xml")

NDOF = 7
SUBSTEPS = 25  # int(control_timestep / model_timestep) = 0.05 / 0.002
POLICY_STEPS = 12
POLICY_FREQ = 20
LITE_PHYSICS = True
HOME = [0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398]


def _update_for_mujoco_4(self, force=False):
    """robosuite 1.5.2's Controller.update(), unchanged but for its one mj_fullM call.

    controller.py does `mujoco.mj_fullM(self.sim.model._model, mass_matrix, self.sim.data.qM)`;
    mujoco 4.x has no `MjData.qM` and its signature is `mj_fullM(m, d, dst)`, so every controller
    crashes at construction.  The dense matrix is the same one (mj_fullM expands d.qM either way);
    the rest (new_update flag, lite_physics, the [qvel_index][:, qvel_index] block) is robosuite's.
    """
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
        mass_matrix = np.ndarray(shape=(nv, nv), dtype=np.float64, order="C")
        mujoco.mj_fullM(self.sim.model._model, self.sim.data._data, mass_matrix)  # mujoco 4.x signature
        mass_matrix = np.reshape(mass_matrix, (len(self.sim.data.qvel), len(self.sim.data.qvel)))
        self.mass_matrix = mass_matrix[self.qvel_index, :][:, self.qvel_index]

        self.new_update = False


# The one fix, applied to robosuite's base class so that robosuite's own factory and classes run.
controller_module.Controller.update = _update_for_mujoco_4


def load_sim():
    """robosuite's MjSim on arm7, loaded by path: arm7.xml includes arm7_robot.xml, which
    MjSim.from_xml_file (it reads the file into a string) would look for in the working directory."""
    return MjSim(mujoco.MjModel.from_xml_path(MODEL_XML))


def delta_wave(k, i):
    return 0.9 * math.sin(0.7 * k + i)


def kp_wave(k, i):
    # -50 .. 350: below and above kp_limits [0, 300] now and then
    return 150.0 + 200.0 * math.sin(0.4 * k + i)


def damping_wave(k, i):
    d = 1.0 + 0.6 * math.sin(0.3 * k + 2 * i)
    if k % 4 == 3 and i == 0:
        d = 11.0  # above damping_ratio_limits [0, 10]
    if k % 4 == 3 and i == 1:
        d = -1.0  # below
    return d


# robosuite's shipped controllers/config/default/parts/joint_position.json
JP_JSON = dict(type="JOINT_POSITION", input_max=1, input_min=-1, output_max=0.05, output_min=-0.05, kp=50,
               damping_ratio=1, impedance_mode="fixed", kp_limits=[0, 300], damping_ratio_limits=[0, 10],
               qpos_limits=None, interpolation=None, ramp_ratio=0.2)
# robosuite's shipped controllers/config/default/parts/joint_torque.json
JT_JSON = dict(type="JOINT_TORQUE", input_max=1, input_min=-1, output_max=0.1, output_min=-0.1,
               torque_limits=None, interpolation=None, ramp_ratio=0.2)

JP_SCENARIOS = {
    "default": dict(
        config=dict(JP_JSON),
        action=lambda k, i: delta_wave(k, i),
        text="a_i(k) = 0.9*sin(0.7*k + i)",
    ),
    "variable": dict(
        config=dict(JP_JSON, impedance_mode="variable"),
        action=lambda k, j: (damping_wave(k, j) if j < 7 else kp_wave(k, j - 7) if j < 14 else delta_wave(k, j - 14)),
        text="action = [damping_i, kp_i, delta_i]: damping_i(k) = 1 + 0.6*sin(0.3*k + 2*i) but 11 (joint 0) and -1 "
        "(joint 1) when k % 4 == 3; kp_i(k) = 150 + 200*sin(0.4*k + i); delta_i(k) = 0.9*sin(0.7*k + i)",
    ),
    "variable_kp": dict(
        config=dict(JP_JSON, impedance_mode="variable_kp"),
        action=lambda k, j: kp_wave(k, j) if j < 7 else delta_wave(k, j - 7),
        text="action = [kp_i, delta_i]: kp_i(k) = 150 + 200*sin(0.4*k + i); delta_i(k) = 0.9*sin(0.7*k + i)",
    ),
    "absolute": dict(
        config=dict(JP_JSON, input_type="absolute"),
        action=lambda k, i: HOME[i] + 0.2 * math.sin(0.5 * k + i),
        text="a_i(k) = home_i + 0.2*sin(0.5*k + i) (radians: the goal itself)",
    ),
    "qpos_limits": dict(
        config=dict(JP_JSON, qpos_limits=[[h - 0.03 for h in HOME], [h + 0.03 for h in HOME]]),
        action=lambda k, i: 0.9 * math.sin(0.35 * k + i),
        text="qpos_limits = [home - 0.03, home + 0.03] per joint; a_i(k) = 0.9*sin(0.35*k + i)",
    ),
    "linear": dict(
        config=dict(JP_JSON, interpolation="linear", ramp_ratio=0.5),
        action=lambda k, i: delta_wave(k, i),
        text="a_i(k) = 0.9*sin(0.7*k + i)",
    ),
    "list_gains": dict(
        config=dict(JP_JSON, kp=[100, 80, 60, 40, 30, 20, 10], damping_ratio=[1, 0.8, 1.2, 0.5, 1, 2, 0.7]),
        action=lambda k, i: delta_wave(k, i),
        text="a_i(k) = 0.9*sin(0.7*k + i)",
    ),
    "no_compensation": dict(
        config=dict(JP_JSON, use_torque_compensation=False, kd=[20, 18, 16, 14, 4, 3, 2]),
        action=lambda k, i: delta_wave(k, i),
        text="a_i(k) = 0.9*sin(0.7*k + i)",
    ),
}

JT_SCENARIOS = {
    "default": dict(
        config=dict(JT_JSON),
        action=lambda k, i: delta_wave(k, i),
        text="a_i(k) = 0.9*sin(0.7*k + i)",
    ),
    "limits": dict(
        config=dict(JT_JSON, input_max=2, input_min=-2, output_max=[20, 20, 20, 20, 5, 5, 5],
                    output_min=[-20, -20, -20, -20, -5, -5, -5],
                    torque_limits=[[-10, -10, -10, -10, -3, -3, -3], [15, 15, 15, 15, 4, 4, 4]]),
        action=lambda k, i: 2.4 * math.sin(0.7 * k + i),
        text="a_i(k) = 2.4*sin(0.7*k + i)",
    ),
    "linear": dict(
        config=dict(JT_JSON, output_max=5, output_min=-5, interpolation="linear", ramp_ratio=0.2),
        action=lambda k, i: delta_wave(k, i),
        text="a_i(k) = 0.9*sin(0.7*k + i)",
    ),
}


def build_controller(sim, config):
    """Mirror of robosuite's Robot._load_controller + arm_controller_factory for one 7-joint arm."""
    m = sim.model._model
    params = dict(config)
    params["sim"] = sim
    params["ref_name"] = None  # no end-effector site needed by the joint-space laws
    params["part_name"] = "right"
    params["naming_prefix"] = ""
    params["ndim"] = NDOF
    params["policy_freq"] = POLICY_FREQ
    params["lite_physics"] = LITE_PHYSICS
    params.setdefault("use_torque_compensation", True)
    params["joint_indexes"] = {
        "joints": list(range(NDOF)),
        "qpos": [int(m.jnt_qposadr[j]) for j in range(NDOF)],
        "qvel": [int(m.jnt_dofadr[j]) for j in range(NDOF)],
    }
    # robosuite's Robot.torque_limits: the actuators' ctrlrange
    params["actuator_range"] = (m.actuator_ctrlrange[:NDOF, 0].copy(), m.actuator_ctrlrange[:NDOF, 1].copy())
    return arm_controller_factory(params["type"], params)


def fmt(x):
    return repr(float(x))


LOWER = [(r, c) for r in range(NDOF) for c in range(r + 1)]  # the mass matrix's lower triangle, row-major


def run_scenario(kind, spec):
    sim = load_sim()
    m, d = sim.model._model, sim.data._data
    assert (m.nq, m.nv, m.nu) == (NDOF, NDOF, NDOF)
    assert m.opt.timestep == 0.002
    key = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home")
    assert key >= 0
    mujoco.mj_resetDataKeyframe(m, d, key)
    mujoco.mj_forward(m, d)

    ctrl = build_controller(sim, spec["config"])
    assert ctrl.name == kind
    lo, hi = m.actuator_ctrlrange[:NDOF, 0].copy(), m.actuator_ctrlrange[:NDOF, 1].copy()
    # What Robot.reset() does to every part controller after loading it.
    ctrl.reset_goal()

    # The interpolated setpoint is not stored by the controller: catch it on its way out.
    seen = {}
    if ctrl.interpolator is not None:
        original = ctrl.interpolator.get_interpolated_goal

        def spy():
            seen["target"] = original()
            return seen["target"]

        ctrl.interpolator.get_interpolated_goal = spy

    dim = ctrl.control_dim
    info = {"control_dim": dim, "clipped_rows": 0, "clipped_goals": 0, "total_steps": None,
            "kp0": np.array(ctrl.kp).copy() if kind == "JOINT_POSITION" else None,
            "kd0": np.array(ctrl.kd).copy() if kind == "JOINT_POSITION" else None}
    if ctrl.interpolator is not None:
        info["total_steps"] = ctrl.interpolator.total_steps

    rows = []
    for k in range(POLICY_STEPS):
        action = np.array([spec["action"](k, j) for j in range(dim)])
        for s in range(SUBSTEPS):
            mujoco.mj_step1(m, d)
            if s == 0:
                ctrl.set_goal(action)
                if kind == "JOINT_POSITION" and ctrl.position_limits is not None:
                    unclipped = ctrl.joint_pos + ctrl.scale_action(action[dim - NDOF:])
                    info["clipped_goals"] += int(np.sum(unclipped != ctrl.goal_qpos))
                if kind == "JOINT_TORQUE":
                    info["clipped_goals"] += int(np.sum(ctrl.scale_action(action) != ctrl.goal_torque))
            torques = np.array(ctrl.run_controller())
            d.ctrl[0:NDOF] = np.clip(torques, lo, hi)
            info["clipped_rows"] += int(np.any(torques != d.ctrl[0:NDOF]))

            qpos = np.array(d.qpos[0:NDOF])
            qvel = np.array(d.qvel[0:NDOF])
            bias = np.array(d.qfrc_bias[0:NDOF])
            # The controller read this substep's state (after mj_step1), not a stale one.
            assert np.array_equal(ctrl.joint_pos, qpos) and np.array_equal(ctrl.joint_vel, qvel), (kind, k, s)

            if kind == "JOINT_POSITION":
                target = seen["target"] if ctrl.interpolator is not None else np.array(ctrl.goal_qpos)
                # robosuite's law re-evaluated from the controller's own state, with its operations.
                desired = np.multiply(np.array(target - ctrl.joint_pos), np.array(ctrl.kp)) + np.multiply(
                    -ctrl.joint_vel, ctrl.kd
                )
                if ctrl.use_torque_compensation:
                    expect = np.dot(ctrl.mass_matrix, desired) + bias
                else:
                    expect = desired
                assert np.array_equal(torques, expect), (kind, k, s)
                mass = [ctrl.mass_matrix[r, c] for (r, c) in LOWER]
                gains = list(ctrl.kp) + list(ctrl.kd) if ctrl.impedance_mode != "fixed" else []
                row = (list(qpos) + list(qvel) + list(bias) + mass + list(action) + gains
                       + list(target) + list(desired) + list(torques))
            else:
                current = np.array(ctrl.current_torque)
                expect = current + bias if ctrl.use_torque_compensation else current
                assert np.array_equal(torques, expect), (kind, k, s)
                row = list(qpos) + list(qvel) + list(bias) + list(action) + list(current) + list(torques)
            rows.append([k, s] + row)
            mujoco.mj_step2(m, d)
    return rows, info


def header(kind, dim):
    variable = dim > NDOF and kind == "JOINT_POSITION"
    cols = ["policy_step", "substep"]
    cols += [f"{p}_{i}" for p in ("qpos", "qvel", "qfrc_bias") for i in range(NDOF)]
    if kind == "JOINT_POSITION":
        cols += [f"mass_{r}_{c}" for (r, c) in LOWER]
        cols += [f"action_{j}" for j in range(dim)]
        blocks = ("kp", "kd") if variable else ()
        blocks += ("desired_qpos", "desired_torque", "torque")
        cols += [f"{p}_{i}" for p in blocks for i in range(NDOF)]
    else:
        cols += [f"action_{j}" for j in range(dim)]
        cols += [f"{p}_{i}" for p in ("current_torque", "torque") for i in range(NDOF)]
    return ",".join(cols)


def write_csv(path, kind, dim, rows):
    with open(path, "w", newline="\n") as f:
        f.write(header(kind, dim) + "\n")
        for r in rows:
            f.write(",".join([str(int(r[0])), str(int(r[1]))] + [fmt(x) for x in r[2:]]) + "\n")


def describe(cfg):
    skip = {"type"}
    return ", ".join(f"{k}={v!r}" for k, v in cfg.items() if k not in skip)


def write_readme(path, infos):
    lines = [
        "# robosuite JointPositionController / JointTorqueController golden data",
        "",
        "`robosuite_jp_<scenario>.csv` and `robosuite_jt_<scenario>.csv`: reference trajectories of",
        "robosuite's own `robosuite.controllers.parts.generic.joint_pos.JointPositionController` and",
        "`...generic.joint_tor.JointTorqueController` (built by robosuite's `arm_controller_factory`,",
        "with its `LinearInterpolator` where asked) driving `assets/arm7.xml` from keyframe `home`,",
        "generated by `scripts/golden/robosuite_joint_position.py` (see `scripts/golden/README.md`).",
        "",
        f"Versions: robosuite {robosuite.__version__}, mujoco (Python) {mujoco.__version__}, numpy {np.__version__},",
        f"Python {sys.version.split()[0]}.",
        "",
        "Loop (robosuite's `lite_physics=True` env step): `reset_goal()` once after construction (what",
        "`Robot.reset()` does to every part controller), then per policy step k, 25 substeps s:",
        "`mj_step1`; at s=0 `set_goal(a(k))`; `run_controller()`; `ctrl = clip(torque, ctrlrange)`",
        "(robosuite's `FixedBaseRobot.control`); record; `mj_step2`. 12 policy steps, 300 rows per file.",
        "policy_freq=20, timestep 0.002, lite_physics=True, use_torque_compensation=True unless said.",
        "",
        "Columns (both): `qpos_i`, `qvel_i`, `qfrc_bias_i` are dofs 0..6 after `mj_step1` (the state",
        "the controller read); `action_j` is the policy step's raw action (control_dim entries);",
        "`torque_i` is what `run_controller()` returned (unclipped: robosuite clips it afterwards).",
        "JOINT_POSITION adds `mass_r_c`, the lower triangle (c <= r) of the controller's own",
        "`mass_matrix` (mj_fullM of dofs 0..6), in the variable modes `kp_i`, `kd_i` (the gains after",
        "`set_goal`; fixed gains are in the scenario list below),",
        "`desired_qpos_i` (the interpolator's output, or `goal_qpos`) and `desired_torque_i` =",
        "`(desired_qpos - qpos)*kp + (-qvel)*kd`, re-evaluated by the script with robosuite's",
        "operations and checked: `torque == mass_matrix @ desired_torque + qfrc_bias` (bit for bit),",
        "or `torque == desired_torque` without compensation. JOINT_TORQUE adds `current_torque_i`",
        "(robosuite's `current_torque`: the clipped scaled goal or the interpolator's output), checked:",
        "`torque == current_torque + qfrc_bias`. Floats are Python `repr` (shortest round-trip).",
        "",
        "One fix was needed to run robosuite 1.5.2 with mujoco 4.x (in the script):",
        "`Controller.update()`'s `mj_fullM(m, dst, d.qM)` call (mujoco 4.x: `mj_fullM(m, d, dst)`),",
        "patched on robosuite's base class so that its factory and classes run unchanged.",
        "",
        "Scenarios (JOINT_POSITION, robosuite's shipped joint_position.json unless said):",
        "",
    ]

    def extra(info):
        text = f"; control_dim {info['control_dim']}; rows with a torque beyond ctrlrange: {info['clipped_rows']}/300"
        if info["clipped_goals"]:
            text += f"; goal entries clipped to qpos_limits/torque_limits: {info['clipped_goals']}/{POLICY_STEPS * NDOF}"
        if info["total_steps"] is not None:
            text += f"; interpolator total_steps={info['total_steps']!r}"
        if info["kp0"] is not None and info["control_dim"] == NDOF:
            text += f"; kp={info['kp0'].tolist()}, kd={info['kd0'].tolist()}"
        return text

    for name, spec in JP_SCENARIOS.items():
        info = infos[("jp", name)]
        changed = {k: v for k, v in spec["config"].items() if JP_JSON.get(k, "absent") != v}
        lines.append(f"- `jp_{name}`: {describe(changed) or 'as shipped'}; {spec['text']}{extra(info)}.")
    lines += ["", "Scenarios (JOINT_TORQUE, robosuite's shipped joint_torque.json unless said):", ""]
    for name, spec in JT_SCENARIOS.items():
        info = infos[("jt", name)]
        changed = {k: v for k, v in spec["config"].items() if JT_JSON.get(k, "absent") != v}
        lines.append(f"- `jt_{name}`: {describe(changed) or 'as shipped'}; {spec['text']}{extra(info)}.")
    lines += [
        "",
        "Gains (JOINT_POSITION): kp as given (no scaling by the actuator range, unlike",
        "JOINT_VELOCITY), kd = 2*sqrt(kp)*damping_ratio unless `kd` is given; in the variable modes",
        "kp = clip(action kp, kp_limits) and kd = 2*sqrt(kp)*clip(action damping, damping_ratio_limits)",
        "(`variable_kp`: kd = 2*sqrt(kp)), from the first set_goal on.",
        "",
        "Physics is MuJoCo as shipped in the Python package named above; another MuJoCo build may",
        "differ in the last bits (bias forces, mass matrix), so compare those with a tolerance.",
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
    for prefix, kind, scenarios in (("jp", "JOINT_POSITION", JP_SCENARIOS), ("jt", "JOINT_TORQUE", JT_SCENARIOS)):
        for name, spec in scenarios.items():
            rows, info = run_scenario(kind, spec)
            assert len(rows) == POLICY_STEPS * SUBSTEPS
            path = os.path.join(args.out_dir, f"robosuite_{prefix}_{name}.csv")
            write_csv(path, kind, info["control_dim"], rows)
            infos[(prefix, name)] = info
            print(f"{prefix}_{name}: wrote {path}; control_dim {info['control_dim']}; "
                  f"clipped rows {info['clipped_rows']}/300; clipped goals {info['clipped_goals']}; "
                  f"total_steps={info['total_steps']!r}; kp={info['kp0']}; kd={info['kd0']}")
    write_readme(os.path.join(args.out_dir, "robosuite_jp_jt_README.md"), infos)


if __name__ == "__main__":
    main()

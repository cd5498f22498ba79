#!/usr/bin/env python3
"""Golden reference numbers from robosuite 1.5.2's own OperationalSpaceController.

Drives robosuite's `robosuite.controllers.parts.arm.osc.OperationalSpaceController` (built as
robosuite's `arm_controller_factory` builds it for OSC_POSE / OSC_POSITION, with its
`LinearInterpolator`s for the interpolated scenarios) on assets/arm7.xml, and on
tests/data/arm7_mounted.xml (the same arm on a translated and tilted base, written by this script),
through robosuite's own `robosuite.utils.binding_utils.MjSim` wrapper, with the substep loop
robosuite's environments use when `lite_physics=True` (robosuite/environments/base.py,
MujocoEnv.step) and its composite controller's `update_state` (the base pose from the
`right_center` site before each run_controller):

    for s in range(25):                      # 0.05 s policy period / 0.002 s timestep
        mj_step1(model, data)
        if s == 0: controller.set_goal(a(k))
        controller.update_origin(right_center pose)
        torques = controller.run_controller()
        data.ctrl[0:7] = clip(torques, ctrl_low, ctrl_high)
        RECORD ROW
        mj_step2(model, data)

Before the loop, as an environment reset does: keyframe "home", mj_forward, build the controller
(its constructor reads the initial joint positions), update_origin, reset_goal(goal_update_mode).

robosuite needs a site named "right_center" (naming_prefix "" + part "right" + "_center") at the
robot base: arm7_robot.xml has it on link0 (a site adds no physics). No robosuite environment is created: only the controller and the sim.

Writes tests/data/robosuite_osc_<scenario>.csv (one row per substep, floats as repr(float)),
tests/data/robosuite_osc_README.md and tests/data/arm7_mounted.xml. Not run by CI; see
scripts/golden/README.md.

Usage:  python scripts/golden/robosuite_osc.py [--out-dir DIR]
"""

import argparse
import json
import math
import os
import sys

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

import robosuite
import robosuite.macros as macros
from robosuite.controllers.parts.arm.osc import OperationalSpaceController
from robosuite.controllers.parts.controller_factory import arm_controller_factory
from robosuite.utils.binding_utils import MjSim

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
ASSETS = os.path.join(REPO, "assets")
CONFIG_DIR = os.path.join(os.path.dirname(robosuite.__file__), "controllers", "config", "default", "parts")

NDOF = 7
SUBSTEPS = 25  # int(control_timestep / model_timestep) = 0.05 / 0.002
POLICY_STEPS = 12
POLICY_FREQ = 20
CENTER = "right_center"

# The mounted variant: link0 (welded to the world) moved and tilted.
MOUNT_POS = "0.4 -0.3 0.2"
MOUNT_QUAT = Rotation.from_rotvec(0.6 * np.array([0.3, 0.2, 1.0]) / np.linalg.norm([0.3, 0.2, 1.0]))


def mounted_xml():
    """arm7_robot.xml with link0 at MOUNT_POS / MOUNT_QUAT, and keyframe home."""
    with open(os.path.join(ASSETS, "arm7_robot.xml")) as f:
        text = f.read()
    x, y, z, w = MOUNT_QUAT.as_quat()
    quat = f"{w!r} {x!r} {y!r} {z!r}"
    anchor = '<body name="link0">'
    assert text.count(anchor) == 1
    text = text.replace(anchor, f'<body name="link0" pos="{MOUNT_POS}" quat="{quat}">')
    head = (
        "<!--\n  arm7_mounted: arm7_robot.xml (see its comment) with its base link0 moved to\n"
        f"  pos {MOUNT_POS} and rotated by quat (w x y z) {quat}\n"
        "  (0.6 rad about (0.3, 0.2, 1)), so that the OSC's base and world frames differ.\n"
        "  Written by scripts/golden/robosuite_osc.py; do not edit by hand.\n-->\n"
    )
    start = text.index('<mujoco model="arm7_robot">')
    body = text[start:].replace('<mujoco model="arm7_robot">', '<mujoco model="arm7_mounted">')
    key = ('  <keyframe>\n    <key name="home" qpos="0 -0.785398 0 -2.356194 0 1.570796 0.785398"/>\n'
           "  </keyframe>\n\n</mujoco>")
    body = body.replace("</mujoco>", key)
    return head + body


def load_sim(path):
    # arm7_robot.xml carries the site `right_center` on link0 (first added here with MjSpec, at
    # the same place: the recorded numbers are those of either).
    return MjSim(mujoco.MjModel.from_xml_path(path))


class PatchedOSC(OperationalSpaceController):
    """robosuite 1.5.2's OperationalSpaceController with one minimal fix for mujoco >= 3.x / 4.x.

    Controller.update() (controller.py line 227) calls mujoco.mj_fullM(model, dst, data.qM); mujoco
    4.x's MjData has no `qM` and its signature is mj_fullM(m, d, dst).  update() below is
    Controller.update() verbatim except for that one call.  set_goal, run_controller, reset_goal,
    opspace_matrices, nullspace_torques, orientation_error and transform_utils run unchanged (with
    numba, robosuite's default).
    """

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


def shipped(name):
    with open(os.path.join(CONFIG_DIR, f"{name}.json")) as f:
        return json.load(f)


def delta6(k, i):
    return 0.8 * math.sin(0.9 * k + 1.3 * i)


def variable_gains(k):
    damping = [0.5 + 0.7 * math.sin(k + i) for i in range(6)]  # some below 0: clipped
    kp = [150 + 200 * math.sin(0.7 * k + i) for i in range(6)]  # some beyond [0, 300]: clipped
    return damping, kp


# Scenarios: model, base config (robosuite's shipped json), overrides, goal update mode, action(k, p0, r0)
# where p0, r0 are the site's initial position and orientation in the base frame.
def act_delta(dim):
    return lambda k, p0, r0: [delta6(k, i) for i in range(dim)]


def act_variable(k, p0, r0):
    damping, kp = variable_gains(k)
    return damping + kp + [delta6(k, i) for i in range(6)]


def act_variable_kp(k, p0, r0):
    _, kp = variable_gains(k)
    return kp + [delta6(k, i) for i in range(3)]


def act_absolute(k, p0, r0):
    pos = p0 + 0.06 * np.array([math.sin(0.5 * k), math.cos(0.4 * k) - 1.0, 0.5 * math.sin(0.3 * k)])
    rot = Rotation.from_rotvec(0.25 * np.array([math.sin(0.6 * k), 0.5 * math.sin(0.4 * k), math.cos(0.5 * k) - 1.0]))
    rotvec = (rot * Rotation.from_matrix(r0)).as_rotvec()
    return list(pos) + list(rotvec)


SCENARIOS = {
    "pose": dict(model="arm7", json="osc_pose", over={}, mode="achieved", action=act_delta(6),
                 text="OSC_POSE, shipped osc_pose.json; a_i(k) = 0.8 sin(0.9 k + 1.3 i)"),
    "position": dict(model="arm7", json="osc_position", over={}, mode="achieved", action=act_delta(3),
                     text="OSC_POSITION, shipped osc_position.json; a_i(k) = 0.8 sin(0.9 k + 1.3 i)"),
    "variable": dict(model="arm7", json="osc_pose", over={"impedance_mode": "variable"}, mode="achieved",
                     action=act_variable,
                     text="OSC_POSE, impedance_mode variable; action [damping 0.5 + 0.7 sin(k + i), "
                          "kp 150 + 200 sin(0.7 k + i), delta as pose]"),
    "variable_kp": dict(model="arm7", json="osc_position", over={"impedance_mode": "variable_kp"},
                        mode="achieved", action=act_variable_kp,
                        text="OSC_POSITION, impedance_mode variable_kp; action [kp 150 + 200 sin(0.7 k + i), "
                             "delta as position]"),
    "absolute": dict(model="arm7", json="osc_pose", over={"input_type": "absolute"}, mode="achieved",
                     action=act_absolute,
                     text="OSC_POSE, input_type absolute; position p0 + 0.06 (sin 0.5k, cos 0.4k - 1, "
                          "0.5 sin 0.3k), orientation rotvec of R(0.25 (sin 0.6k, 0.5 sin 0.4k, cos 0.5k - 1)) R0"),
    "coupled": dict(model="arm7", json="osc_pose", over={"uncouple_pos_ori": False}, mode="achieved",
                    action=act_delta(6), text="OSC_POSE, uncouple_pos_ori false; actions as pose"),
    "linear": dict(model="arm7", json="osc_pose", over={"interpolation": "linear"}, mode="achieved",
                   action=act_delta(6), text="OSC_POSE, interpolation linear, ramp_ratio 0.2; actions as pose"),
    "linear_position": dict(model="arm7", json="osc_position", over={"interpolation": "linear", "ramp_ratio": 0.5},
                            mode="achieved", action=act_delta(3),
                            text="OSC_POSITION, interpolation linear, ramp_ratio 0.5; actions as position"),
    "desired": dict(model="arm7", json="osc_pose", over={}, mode="desired", action=act_delta(6),
                    text="OSC_POSE, goal update mode desired; actions as pose"),
    "mounted_base": dict(model="mounted", json="osc_pose", over={}, mode="achieved", action=act_delta(6),
                         text="OSC_POSE on arm7_mounted, input_ref_frame base; actions as pose"),
    "mounted_world": dict(model="mounted", json="osc_pose", over={"input_ref_frame": "world"}, mode="achieved",
                          action=act_delta(6),
                          text="OSC_POSE on arm7_mounted, input_ref_frame world; actions as pose"),
    "mounted_desired": dict(model="mounted", json="osc_pose", over={}, mode="desired", action=act_delta(6),
                            text="OSC_POSE on arm7_mounted, base frame, goal update mode desired; actions as pose"),
    "mounted_absolute": dict(model="mounted", json="osc_pose", over={"input_type": "absolute"}, mode="achieved",
                             action=act_absolute,
                             text="OSC_POSE on arm7_mounted, base frame, input_type absolute; actions as absolute"),
}


def build_controller(sim, config):
    """Mirror of robosuite's Robot._load_controller + arm_controller_factory for one 7-joint arm."""
    m = sim.model._model
    params = dict(config)
    name = params.pop("type")
    params["sim"] = sim
    params["ref_name"] = "flange"
    params["part_name"] = "right"
    params["naming_prefix"] = ""
    params["ndim"] = NDOF
    params["policy_freq"] = POLICY_FREQ
    params["lite_physics"] = True
    params["joint_indexes"] = {
        "joints": list(range(NDOF)),
        "qpos": [int(m.jnt_qposadr[j]) for j in range(NDOF)],
        "qvel": [int(m.jnt_dofadr[j]) for j in range(NDOF)],
    }
    params["actuator_range"] = (m.actuator_ctrlrange[:NDOF, 0].copy(), m.actuator_ctrlrange[:NDOF, 1].copy())
    # arm_controller_factory, with the patched class in place of robosuite's.
    import robosuite.controllers.parts.arm as arm_controllers

    original = arm_controllers.OperationalSpaceController
    arm_controllers.OperationalSpaceController = PatchedOSC
    try:
        return arm_controller_factory(name, params)
    finally:
        arm_controllers.OperationalSpaceController = original


def center_pose(sim):
    sid = sim.model.site_name2id(CENTER)
    return np.array(sim.data.site_xpos[sid]), np.array(sim.data.site_xmat[sid].reshape(3, 3))


def fmt(x):
    return repr(float(x))


def run_scenario(name, spec, paths):
    sim = load_sim(paths[spec["model"]])
    m, d = sim.model._model, sim.data._data
    assert (m.nq, m.nv, m.nu) == (NDOF, NDOF, NDOF) and m.opt.timestep == 0.002
    mujoco.mj_resetDataKeyframe(m, d, mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home"))
    mujoco.mj_forward(m, d)

    config = dict(shipped(spec["json"]))
    config.update(spec["over"])
    ctrl = build_controller(sim, config)
    assert type(ctrl) is PatchedOSC and macros.ENABLE_NUMBA
    ctrl.update_origin(*center_pose(sim))
    ctrl.reset_goal(goal_update_mode=spec["mode"])
    lo, hi = m.actuator_ctrlrange[:NDOF, 0].copy(), m.actuator_ctrlrange[:NDOF, 1].copy()

    # The site's initial pose in the base frame (for absolute actions).
    o_pos, o_ori = center_pose(sim)
    p0 = o_ori.T @ (ctrl.ref_pos - o_pos)
    r0 = o_ori.T @ ctrl.ref_ori_mat

    info = {"clipped_rows": 0, "control_dim": ctrl.control_dim, "kp": ctrl.kp.tolist(), "kd": ctrl.kd.tolist()}
    if ctrl.interpolator_pos is not None:
        info["total_steps"] = float(ctrl.interpolator_pos.total_steps)
    rows = []
    for k in range(POLICY_STEPS):
        action = np.array(spec["action"](k, p0, r0), dtype=np.float64)
        assert action.shape == (ctrl.control_dim,)
        for s in range(SUBSTEPS):
            mujoco.mj_step1(m, d)
            if s == 0:
                ctrl.set_goal(action)
            ctrl.update_origin(*center_pose(sim))
            torques = np.array(ctrl.run_controller())
            clipped = np.clip(torques, lo, hi)
            d.ctrl[0:NDOF] = clipped
            info["clipped_rows"] += int(not np.array_equal(clipped, torques))

            # What the controller read (after mj_step1) and used.
            assert np.array_equal(ctrl.joint_pos, d.qpos[0:NDOF]) and np.array_equal(ctrl.joint_vel, d.qvel[0:NDOF])
            base_vel_p = sim.data.get_site_xvelp(CENTER)
            base_vel_r = sim.data.get_site_xvelr(CENTER)
            row = [k, s]
            row += list(d.qpos[0:NDOF]) + list(d.qvel[0:NDOF]) + list(d.qfrc_bias[0:NDOF])
            row += list(ctrl.ref_pos) + list(ctrl.ref_ori_mat.reshape(9)) + list(ctrl.ref_pos_vel) + list(ctrl.ref_ori_vel)
            row += list(ctrl.origin_pos) + list(ctrl.origin_ori.reshape(9)) + list(base_vel_p) + list(base_vel_r)
            row += list(ctrl.J_full.reshape(6 * NDOF)) + list(ctrl.mass_matrix.reshape(NDOF * NDOF))
            row += list(action) + list(torques)
            rows.append(row)
            mujoco.mj_step2(m, d)
    info["kp_last"] = ctrl.kp.tolist()
    return rows, info


def header(action_dim):
    cols = ["policy_step", "substep"]
    for p, n in (("qpos", NDOF), ("qvel", NDOF), ("qfrc_bias", NDOF), ("ref_pos", 3), ("ref_ori", 9),
                 ("ref_pos_vel", 3), ("ref_ori_vel", 3), ("base_pos", 3), ("base_ori", 9), ("base_pos_vel", 3),
                 ("base_ori_vel", 3), ("jac", 6 * NDOF), ("mass", NDOF * NDOF), ("action", action_dim),
                 ("torque", NDOF)):
        cols += [f"{p}_{i}" for i in range(n)]
    return ",".join(cols)


def write_csv(path, rows, action_dim):
    with open(path, "w", newline="\n") as f:
        f.write(header(action_dim) + "\n")
        for r in rows:
            f.write(",".join([str(int(r[0])), str(int(r[1]))] + [fmt(x) for x in r[2:]]) + "\n")


def write_readme(path, infos):
    lines = [
        "# robosuite OperationalSpaceController golden data",
        "",
        "`robosuite_osc_<scenario>.csv`: reference trajectories of robosuite's own",
        "`robosuite.controllers.parts.arm.osc.OperationalSpaceController` (built by robosuite's",
        "`arm_controller_factory`, with its `LinearInterpolator`s where interpolated) driving",
        "`assets/arm7.xml`, or `tests/data/arm7_mounted.xml` (the same arm with its base moved and tilted),",
        "from keyframe `home`, end-effector site `flange`, generated by `scripts/golden/robosuite_osc.py`",
        "(see `scripts/golden/README.md`).",
        "",
        f"Versions: robosuite {robosuite.__version__}, mujoco (Python) {mujoco.__version__}, numpy {np.__version__},",
        f"scipy {__import__('scipy').__version__}, numba {__import__('numba').__version__} (robosuite's ENABLE_NUMBA on),",
        f"Python {sys.version.split()[0]}.",
        "",
        "Loop (robosuite's `lite_physics=True` env step), per policy step k, 25 substeps s: `mj_step1`;",
        "at s=0 `set_goal(a(k))`; `update_origin(right_center pose)`; `run_controller()`;",
        "`ctrl = clip(torque, ctrlrange)`; record; `mj_step2`. 12 policy steps, 300 rows per file,",
        "policy_freq 20, timestep 0.002. Before it: keyframe, `mj_forward`, the controller built (nullspace",
        "posture = home), `update_origin`, `reset_goal(goal_update_mode)`. The site `right_center` robosuite",
        "reads the base pose and velocity from is added at the origin of body `link0` (MjSpec).",
        "",
        "Columns (after `mj_step1`, what the controller read and used): `qpos_i`, `qvel_i`, `qfrc_bias_i`",
        "(dofs 0..6); `ref_pos_*`, `ref_ori_*` (row-major 3x3), `ref_pos_vel_*`, `ref_ori_vel_*` of the",
        "flange; `base_pos_*`, `base_ori_*` (the origin passed to `update_origin`), `base_pos_vel_*`,",
        "`base_ori_vel_*` (of `right_center`); `jac_*` (`J_full`, 6x7 row-major: position rows, then",
        "rotation rows); `mass_*` (7x7 row-major); `action_*` the policy step's raw action; `torque_*` what",
        "`run_controller()` returned (unclipped; robosuite's robot clips it into ctrl). Floats are",
        "Python `repr`.",
        "",
        "One minimal fix was needed to run robosuite 1.5.2 on mujoco 4.x (documented in the script):",
        "`Controller.update()`'s `mj_fullM(m, dst, d.qM)` call (mujoco 4.x: `mj_fullM(m, d, dst)`).",
        "",
        "Scenarios:",
        "",
    ]
    for name, spec in SCENARIOS.items():
        info = infos[name]
        extra = f"; action dim {info['control_dim']}; rows with a torque beyond ctrlrange: {info['clipped_rows']}/300"
        if "total_steps" in info:
            extra += f"; interpolator total_steps={info['total_steps']!r}"
        lines.append(f"- `{name}`: {spec['text']}{extra}.")
    lines += [
        "",
        "Physics is MuJoCo as shipped in the Python package named above; MuJoCo 2.2.2's compiler",
        "diagonalises the links' full inertias slightly differently, so its mass matrix and bias forces",
        "differ in the 8th digit: replay the recorded state itself to compare the controllers' arithmetic.",
        "",
    ]
    with open(path, "w", newline="\n") as f:
        f.write("\n".join(lines))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out-dir", default=os.path.join(REPO, "tests", "data"))
    args = ap.parse_args()
    os.makedirs(args.out_dir, exist_ok=True)
    mounted = os.path.join(args.out_dir, "arm7_mounted.xml")
    with open(mounted, "w", newline="\n") as f:
        f.write(mounted_xml())
    paths = {"arm7": os.path.join(ASSETS, "arm7.xml"), "mounted": mounted}

    infos = {}
    for name, spec in SCENARIOS.items():
        rows, info = run_scenario(name, spec, paths)
        assert len(rows) == POLICY_STEPS * SUBSTEPS
        path = os.path.join(args.out_dir, f"robosuite_osc_{name}.csv")
        write_csv(path, rows, info["control_dim"])
        infos[name] = info
        print(f"{name}: wrote {path}; {info}")
    write_readme(os.path.join(args.out_dir, "robosuite_osc_README.md"), infos)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Golden numbers from robosuite 1.5.2's WHOLE_BODY_IK composite (`WholeBodyIK`, its `IKSolver`).

robosuite's own `WholeBodyIK` (robosuite/controllers/composite/composite_controller.py, made by
robosuite's `composite_controller_factory`, loaded by its own `load_controller_config`, so that
robosuite's `controller_factory` builds the parts: JointPositionController, the
MobileBaseJointVelocityController, SimpleGripController) with its `IKSolver`
(robosuite/utils/ik_utils.py) working on the live `MjData` of robosuite's `MjSim`, from
robosuite's own shipped whole-body configs, unchanged (read with robosuite's
`load_composite_controller_config`):

    gr1         controllers/config/robots/default_gr1.json                  (targets in "base")
    tiago       controllers/config/robots/default_tiago_whole_body_ik.json  (targets in the world)
    pandaomron  controllers/config/robots/default_pandaomron_whole_body_ik.json (in "mobilebase0_base")

on assets/whole_body.xml (two arms with Panda grippers on a torso on a holonomic base, with
robosuite's naming), with the part parameters robosuite's Robot fills in
(`Robot._load_arm_controllers`, `MobileRobot._load_base_controller`, `_load_torso_controller`,
`Robot._postprocess_part_controller_config`, which drops the parts the model lacks: head, legs)
and robosuite's `PandaGripper` formatting the gripper actions.  No robosuite Robot or environment
is created: the composite only needs `robot_model.arms` from its robot model, given here as a
plain object (as scripts/golden/robosuite_stack.py does).

Reset, as robosuite's `Robot.reset(deterministic=True)`: keyframe "home", `mj_forward`, the
composite built and its parts created in part order, `gripper.current_action = zeros(dof)`,
`update_state()`, `reset()` (every part's `reset_goal()`).

Loop, robosuite's `MujocoEnv.step` with `lite_physics=True` (25 substeps per policy step), in
`WheeledRobot.control`'s order (a robot with a mobile base; `WholeBody.update_state` is a no-op):

    for s in range(25):
        mj_step1(model, data)
        [composite.set_goal(action) if s == 0]   # the IK solve, then every part's set_goal
        applied = composite.run_controller(enabled); data.ctrl[part] = clip(applied[part], ctrlrange)
        RECORD ROW
        mj_step2(model, data)

The action: per reference site a target position and rotation vector in the config's
`ik_input_ref_frame` (computed here from a world pose near the site's start, through robosuite's
own frame: `IKSolver.transform_pose`'s inverse, from the body's model pos/quat), then the parts the
IK does not actuate (base velocities, torso positions, grippers +-1).

The base controller is robosuite's with its frame rotation turned round (R(+theta) for its
R(-theta); class PlusThetaBase below, as scenario pandaomron_plus_theta of robosuite_stack.py):
mjcontrol's convention, the one known difference in the base, checked by golden_stack.rs.

One fix for mujoco 3.3+, as in the other golden scripts: `Controller.update()`'s
`mj_fullM(m, dst, d.qM)` call (now `mj_fullM(m, d, dst)`), patched on robosuite's base class; and
the joint addresses robosuite's Robot gets from `get_joint_qpos_addr` read from `jnt_qposadr` /
`jnt_dofadr` (the same numbers for 1-dof joints).

Writes tests/data/robosuite_wbik_<scenario>.csv, tests/data/robosuite_default_<config>.json
(copies of robosuite's shipped files, which the tests read) and tests/data/robosuite_wbik_README.md.
Not run by CI; see scripts/golden/README.md.

Usage:  /work/rs3/bin/python scripts/golden/robosuite_whole_body_ik.py [--out-dir DIR]
"""

import argparse
import copy
import math
import os
import shutil
import sys
from collections import OrderedDict
from types import SimpleNamespace

import mujoco
import numpy as np

import robosuite
import robosuite.controllers.parts.controller as controller_module
import robosuite.controllers.parts.mobile_base as mobile_base_controllers
import robosuite.utils.transform_utils as T
from robosuite.controllers import composite_controller_factory
from robosuite.controllers.composite.composite_controller import WholeBodyIK
from robosuite.controllers.composite.composite_controller_factory import load_composite_controller_config
from robosuite.models.grippers import PandaGripper
from robosuite.utils.binding_utils import MjSim

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MODEL_XML = os.path.join(REPO, "assets", "whole_body.xml")
DATA = os.path.join(REPO, "tests", "data")
ROBOSUITE_CONFIGS = os.path.join(os.path.dirname(robosuite.__file__), "controllers", "config", "robots")

SUBSTEPS = 25
POLICY_FREQ = 20
POLICY_STEPS = 12

ARM_NAMES = ["shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow_pitch", "wrist_yaw", "wrist_roll",
             "wrist_pitch"]
JOINTS = {
    "right": [f"robot0_r_{n}" for n in ARM_NAMES],
    "left": [f"robot0_l_{n}" for n in ARM_NAMES],
    "torso": ["robot0_torso_waist_yaw", "robot0_torso_waist_pitch"],
    "base": [f"mobilebase0_joint_mobile_{n}" for n in ("forward", "side", "yaw")],
}
ACTUATORS = {
    "right": JOINTS["right"],
    "left": JOINTS["left"],
    "torso": JOINTS["torso"],
    "base": [f"mobilebase0_actuator_mobile_{n}" for n in ("forward", "side", "yaw")],
}
PREFIX = {"right": "robot0_", "left": "robot0_", "torso": "robot0_", "base": "mobilebase0_"}


def _update_for_mujoco_3(self, force=False):
    """robosuite 1.5.2's Controller.update(), unchanged but for its one mj_fullM call."""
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
        mujoco.mj_fullM(self.sim.model._model, mass_matrix, self.sim.data._data.qM) if False else \
            mujoco.mj_fullM(self.sim.model._model, self.sim.data._data, mass_matrix)
        mass_matrix = np.reshape(mass_matrix, (len(self.sim.data.qvel), len(self.sim.data.qvel)))
        self.mass_matrix = mass_matrix[self.qvel_index, :][:, self.qvel_index]
        self.new_update = False


def _fullm_takes_data():
    m = mujoco.MjModel.from_xml_string("<mujoco><worldbody><body><joint/><geom size='1'/></body></worldbody></mujoco>")
    d = mujoco.MjData(m)
    try:
        mujoco.mj_fullM(m, d, np.zeros((1, 1)))
        return True
    except TypeError:
        return False


if _fullm_takes_data():
    controller_module.Controller.update = _update_for_mujoco_3


class PlusThetaBase(mobile_base_controllers.MobileBaseJointVelocityController):
    """robosuite 1.5.2's MobileBaseJointVelocityController with its frame rotation turned round
    (as in scripts/golden/robosuite_stack.py, scenario pandaomron_plus_theta): robosuite maps the
    action's (x, y) with R(-theta), mjcontrol (docs/behaviour.md section 4) with R(+theta); that one
    known difference, checked by tests/it/golden_stack.rs, is taken out here so that the rest of
    the stack can be compared."""

    def set_goal(self, action, set_qpos=None):
        _, curr_ori = self.get_base_pose()
        theta = T.mat2euler(curr_ori)[2] - T.mat2euler(self.init_ori)[2]
        x, y = action[0:2]
        action[0] = x * np.cos(2 * theta) - y * np.sin(2 * theta)
        action[1] = x * np.sin(2 * theta) + y * np.cos(2 * theta)
        return super().set_goal(action, set_qpos)


def qpos_addr(m, ids):
    return [int(m.jnt_qposadr[j]) for j in ids]


def qvel_addr(m, ids):
    return [int(m.jnt_dofadr[j]) for j in ids]


class WholeBodyRobot:
    """What robosuite's Robot does around its composite controller, for our model."""

    def __init__(self, sim, config_path):
        self.sim = sim
        self.m = sim.model._model
        self.arms = ["right", "left"]
        self.composite_controller_config = load_composite_controller_config(controller=config_path)
        self.gripper = {arm: PandaGripper(idn=f"0_{arm}") for arm in self.arms}
        model = sim.model
        self.actuators = OrderedDict()
        self.joints = {}
        for part in ("right", "left", "torso", "base"):
            self.actuators[part] = [model.actuator_name2id(a) for a in ACTUATORS[part]]
            self.joints[part] = [model.joint_name2id(j) for j in JOINTS[part]]
        for arm in self.arms:
            g = self.gripper[arm]
            self.actuators[f"{arm}_gripper"] = [model.actuator_name2id(a) for a in g.actuators]
            self.joints[f"{arm}_gripper"] = [model.joint_name2id(j) for j in g.joints]

    def has_part(self, part):
        return len(self.joints.get(part, [])) > 0

    def _fill(self, cfg, part, joints, acts, prefix):
        m = self.m
        cfg["robot_name"] = "golden"
        cfg["sim"] = self.sim
        cfg["part_name"] = part
        cfg["naming_prefix"] = prefix
        cfg["ndim"] = len(joints)
        cfg["policy_freq"] = POLICY_FREQ
        cfg["lite_physics"] = True
        cfg["joint_indexes"] = {"joints": joints, "qpos": qpos_addr(m, joints), "qvel": qvel_addr(m, joints)}
        cfg["actuator_range"] = (m.actuator_ctrlrange[acts, 0].copy(), m.actuator_ctrlrange[acts, 1].copy())

    def _load_controller(self):
        sim = self.sim
        self.part_controller_config = copy.deepcopy(self.composite_controller_config.get("body_parts", {}))
        self.composite_controller = composite_controller_factory(
            type=self.composite_controller_config.get("type", "BASIC"),
            sim=sim,
            robot_model=SimpleNamespace(arms=self.arms),
            grippers={f"{arm}_gripper": self.gripper[arm] for arm in self.arms},
        )
        # Robot._load_arm_controllers
        for arm in self.arms:
            cfg = self.part_controller_config[arm]
            self._fill(cfg, arm, self.joints[arm], self.actuators[arm], "robot0_")
            cfg["ref_name"] = self.gripper[arm].important_sites["grip_site"]
            cfg["eef_rot_offset"] = None
            cfg["load_urdf"] = True
            g = f"{arm}_gripper"
            gcfg = {
                "type": cfg["gripper"]["type"],
                "use_action_scaling": cfg["gripper"].get("use_action_scaling", True),
                "eef_name": self.gripper[arm].important_sites["grip_site"],
            }
            self._fill(gcfg, g, self.joints[g], self.actuators[g], "robot0_")
            gcfg["ndim"] = self.gripper[arm].dof
            gcfg["joint_indexes"]["actuators"] = self.actuators[g]
            self.part_controller_config[g] = gcfg
        # MobileRobot._load_base_controller / _load_torso_controller (head, legs: none here)
        b = self.part_controller_config["base"]
        b["ramp_ratio"] = 1.0
        self._fill(b, "base", self.joints["base"], self.actuators["base"], "mobilebase0_")
        if "torso" in self.part_controller_config:
            self._fill(self.part_controller_config["torso"], "torso", self.joints["torso"], self.actuators["torso"],
                       "robot0_")
        # Robot._postprocess_part_controller_config
        for part, part_cfg in self.composite_controller_config.get("body_parts", {}).items():
            if not self.has_part(part):
                self.part_controller_config.pop(part, None)
                continue
            if part in self.part_controller_config:
                self.part_controller_config[part].update(part_cfg)
        self.composite_controller.load_controller_config(
            self.part_controller_config,
            self.composite_controller_config.get("composite_controller_specific_configs", {}),
        )
        self.enabled_parts = {p: True for p in self.composite_controller.part_controllers}

    def reset(self):
        self._load_controller()
        for arm in self.arms:
            self.gripper[arm].current_action = np.zeros(self.gripper[arm].dof)
        self.composite_controller.update_state()
        self.composite_controller.reset()

    def control(self, action, policy_step):
        """WheeledRobot.control, without the observation buffers."""
        cc = self.composite_controller
        if policy_step:
            cc.set_goal(action)
        applied = cc.run_controller(self.enabled_parts)
        for part, out in applied.items():
            ids = self.actuators[part]
            lo = self.sim.model.actuator_ctrlrange[ids, 0]
            hi = self.sim.model.actuator_ctrlrange[ids, 1]
            self.sim.data.ctrl[ids] = np.clip(out, lo, hi)
        return applied


def src_frame(ik):
    """IKSolver.transform_pose's X_W_src for its input_ref_frame (None: the world)."""
    frame = ik.input_ref_frame
    if frame == "world":
        return None
    body = "robot0_base" if frame == "base" else frame
    return T.make_pose(
        translation=ik.full_model.body(body).pos,
        rotation=T.quat2mat(np.roll(ik.full_model.body(body).quat, shift=-1)),
    )


def world_targets(ik, action):
    """The targets as IKSolver.solve sees them after its input frame transform: per site the world
    position and quaternion (w, x, y, z), computed with the lines of its `solve` (robosuite's own
    transform_utils, so the same bits, including its float32 quat2mat / mat2quat)."""
    target_action = np.array(action[: ik.control_dim]).reshape(len(ik.site_names), -1)
    target_pos = target_action[:, : ik.pos_dim].copy()
    target_ori = target_action[:, ik.pos_dim :]
    target_quat_wxyz = np.array([np.roll(T.axisangle2quat(target_ori[i]), 1) for i in range(len(target_ori))])
    if ik.input_ref_frame != "world":
        src_frame = "robot0_base" if ik.input_ref_frame == "base" else ik.input_ref_frame
        for i in range(len(target_pos)):
            X_B_goal = T.make_pose(translation=target_pos[i], rotation=T.quat2mat(np.roll(target_quat_wxyz[i], -1)))
            X_W_goal = ik.transform_pose(X_B_goal, src_frame=src_frame, dst_frame="world")
            target_pos[i] = X_W_goal[:3, 3]
            target_quat_wxyz[i] = np.roll(T.mat2quat(X_W_goal[:3, :3]), 1)
    return np.hstack([target_pos, target_quat_wxyz]).reshape(-1)


def rotvec_to_mat(v):
    angle = np.linalg.norm(v)
    if angle == 0:
        return np.eye(3)
    k = v / angle
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def mat_to_rotvec(R):
    angle = math.acos(max(-1.0, min(1.0, (np.trace(R) - 1) / 2)))
    if angle < 1e-12:
        return np.zeros(3)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / (2 * math.sin(angle))
    return w * angle


def targets(ik, start, k):
    """Per site: a world pose near its start pose, given in the IK's input frame."""
    X = src_frame(ik)
    out = []
    for i, (p0, R0) in enumerate(start):
        sign = 1 if i == 0 else -1
        p = p0 + np.array([0.06 * math.sin(0.7 * k + i), 0.05 * sign * math.sin(0.5 * k + 1), 0.04 * math.cos(0.6 * k)])
        R = rotvec_to_mat(np.array([0.2 * math.sin(0.8 * k), 0.15 * math.cos(0.6 * k + i), 0.1 * sign * math.sin(k)])) @ R0
        if X is not None:
            pose = np.eye(4)
            pose[:3, :3] = R
            pose[:3, 3] = p
            local = np.linalg.inv(X) @ pose
            p, R = local[:3, 3], local[:3, :3]
        out += list(p) + list(mat_to_rotvec(R))
    return out


def others(cc, k):
    """The actions of the parts the IK does not actuate, in robosuite's order."""
    out = []
    for part, (lo, hi) in cc._whole_body_controller_action_split_indexes.items():
        if part in ("right", "left") and part not in cc.part_controllers:
            continue
        if part in cc.composite_controller_specific_config["actuation_part_names"] or lo < cc.joint_action_policy.control_dim:
            continue
        n = hi - lo
        if part == "base":
            out += [0.4 * math.sin(0.6 * k), 0.3 * math.cos(0.5 * k), 0.5 * math.sin(0.4 * k + 1)][:n]
        elif part == "torso":
            out += [0.1 + 0.15 * math.sin(0.5 * k), 0.2 + 0.1 * math.cos(0.7 * k)][:n]
        elif part.endswith("gripper"):
            out += [1.0 if (k // 3) % 2 == 0 else -1.0] * n
        else:
            raise AssertionError(part)
    return out


SCENARIOS = OrderedDict(
    gr1=dict(config="default_gr1.json"),
    tiago=dict(config="default_tiago_whole_body_ik.json"),
    pandaomron=dict(config="default_pandaomron_whole_body_ik.json"),
)


def fmt(x):
    return repr(float(x))


def run_scenario(name, spec):
    sim = MjSim(mujoco.MjModel.from_xml_path(MODEL_XML))
    m, d = sim.model._model, sim.data._data
    assert m.opt.timestep == 0.002 and (m.nq, m.nv, m.nu) == (23, 23, 23)
    mujoco.mj_resetDataKeyframe(m, d, mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home"))
    mujoco.mj_forward(m, d)
    robot = WholeBodyRobot(sim, os.path.join(ROBOSUITE_CONFIGS, spec["config"]))
    original = mobile_base_controllers.MobileBaseJointVelocityController
    mobile_base_controllers.MobileBaseJointVelocityController = PlusThetaBase
    try:
        robot.reset()
    finally:
        mobile_base_controllers.MobileBaseJointVelocityController = original
    assert type(robot.composite_controller.part_controllers["base"]) is PlusThetaBase
    cc = robot.composite_controller
    assert isinstance(cc, WholeBodyIK)
    ik = cc.joint_action_policy
    start = [(d.site(s).xpos.copy(), d.site(s).xmat.reshape(3, 3).copy()) for s in ik.site_ids]
    action_dim = len(cc.action_limits[0])
    torso_ids = [ik.full_model.joint(n).id for n in ik.joint_names if "torso" in n]
    info = dict(
        parts=list(cc.part_controllers.keys()),
        splits=dict(cc._action_split_indexes),
        wb_splits=dict(cc._whole_body_controller_action_split_indexes),
        action_dim=action_dim,
        ik_joints=list(ik.joint_names),
        sites=list(ik.site_names),
        frame=ik.input_ref_frame,
        torso_ids=torso_ids,
        kn=[float(x) for x in ik.Kn],
        clipped_rows=0,
        torso_scaled=0,
        max_dq_scaled=0,
    )
    rows = []
    n_ik = len(ik.joint_names)
    for k in range(POLICY_STEPS):
        raw = np.array(targets(ik, start, k) + others(cc, k), dtype=np.float64)
        assert raw.shape == (action_dim,), (raw.shape, action_dim, info)
        action = raw.copy()
        wt = world_targets(ik, raw)
        for s in range(SUBSTEPS):
            mujoco.mj_step1(m, d)
            applied = robot.control(action, policy_step=(s == 0))
            if s == 0:
                dq = ik.dq.copy()
                info["max_dq_scaled"] += int(np.abs(dq).max() >= ik.max_dq * (1 - 1e-12))
                if torso_ids:
                    info["torso_scaled"] += int(np.abs(dq[torso_ids]).max() >= ik.max_dq_torso * (1 - 1e-12))
                q_des = ik.q_des.copy()
            raw_out = np.concatenate([np.array(applied[p], dtype=float) for p in applied])
            ctrl_ids = sum((robot.actuators[p] for p in applied), [])
            info["clipped_rows"] += int(not np.array_equal(np.array(d.ctrl[ctrl_ids]), raw_out))
            row = [k, s, d.time] + list(d.qpos) + list(d.qvel) + list(raw) + list(d.ctrl) + list(q_des) + list(dq) + list(wt)
            rows.append(row)
            mujoco.mj_step2(m, d)
    info["n_ik"] = n_ik
    info["n_sites"] = len(ik.site_names)
    return rows, info


def header(info):
    cols = ["policy_step", "substep", "time"]
    for p, n in (("qpos", 23), ("qvel", 23), ("action", info["action_dim"]), ("ctrl", 23),
                 ("q_des", info["n_ik"]), ("dq", info["n_ik"]), ("world_target", 7 * info["n_sites"])):
        cols += [f"{p}_{i}" for i in range(n)]
    return ",".join(cols)


def write_csv(path, rows, info):
    with open(path, "w", newline="\n") as f:
        f.write(header(info) + "\n")
        for r in rows:
            f.write(",".join([str(int(r[0])), str(int(r[1]))] + [fmt(x) for x in r[2:]]) + "\n")


def write_readme(path, infos):
    lines = [
        "# robosuite WHOLE_BODY_IK golden data",
        "",
        "`robosuite_wbik_<scenario>.csv`: robosuite 1.5.2's own `WholeBodyIK` composite and its `IKSolver`,",
        "from robosuite's shipped whole-body configs (copied here unchanged as `robosuite_default_gr1.json`,",
        "`robosuite_default_tiago_whole_body_ik.json`, `robosuite_default_pandaomron_whole_body_ik.json`),",
        "with the part parameters robosuite's Robot fills in, driving `assets/whole_body.xml` from",
        "keyframe `home`, generated by `scripts/golden/robosuite_whole_body_ik.py` (its docstring gives the",
        "reset and the per-substep order).",
        "",
        f"Versions: robosuite {robosuite.__version__}, mujoco (Python) {mujoco.__version__}, numpy {np.__version__},",
        f"Python {sys.version.split()[0]}.",
        "",
        "Loop: `lite_physics=True`, 12 policy steps of 25 substeps (300 rows): `mj_step1`; at the first",
        "substep `WholeBodyIK.set_goal(action)` (the IK solve on the live data, then each part's set_goal);",
        "every substep each part's `run_controller`, clipped into `data.ctrl`; record; `mj_step2`.",
        "",
        "Columns: `qpos_*`, `qvel_*` (23 each) after `mj_step1`, what the controllers read; `action_*` the",
        "policy step's action; `ctrl_*` all 23 of `data.ctrl` after `Robot.control`; `q_des_*` and `dq_*` the",
        "IK's goals and joint velocities of the policy step (robosuite's `IKSolver.q_des` and `.dq`, in the",
        "order of its joint names); `world_target_*` per site the target as `solve` sees it after its input",
        "frame transform (world position, then quaternion w x y z; through robosuite's float32 `quat2mat`",
        "and `mat2quat` when the frame is not the world). Floats are Python `repr`.",
        "",
        "Scenarios:",
        "",
    ]
    for name, spec in SCENARIOS.items():
        info = infos[name]
        lines.append(f"- `{name}`: robosuite's `{spec['config']}`. Parts {info['parts']}; part slices")
        lines.append(f"  {info['splits']}; action slices {info['wb_splits']} (action dim {info['action_dim']});")
        lines.append(f"  IK joints {info['ik_joints']}, sites {info['sites']}, input frame {info['frame']!r},")
        lines.append(f"  torso joint ids (robosuite indexes dq with them) {info['torso_ids']}, Kn {info['kn']};")
        lines.append(f"  policy steps where max_dq scaled dq: {info['max_dq_scaled']}/12, where the torso scaling bit:")
        lines.append(f"  {info['torso_scaled']}/12; rows with a controller output beyond ctrlrange: {info['clipped_rows']}/300.")
    lines += [""]
    with open(path, "w", newline="\n") as f:
        f.write("\n".join(lines))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out-dir", default=DATA)
    args = ap.parse_args()
    os.makedirs(args.out_dir, exist_ok=True)
    infos = {}
    for name, spec in SCENARIOS.items():
        shutil.copyfile(os.path.join(ROBOSUITE_CONFIGS, spec["config"]),
                        os.path.join(args.out_dir, "robosuite_" + spec["config"]))
        rows, info = run_scenario(name, spec)
        path = os.path.join(args.out_dir, f"robosuite_wbik_{name}.csv")
        write_csv(path, rows, info)
        infos[name] = info
        print(f"{name}: wrote {path}; {info}")
    write_readme(os.path.join(args.out_dir, "robosuite_wbik_README.md"), infos)


if __name__ == "__main__":
    main()

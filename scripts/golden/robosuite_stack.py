#!/usr/bin/env python3
"""Whole-stack golden numbers from robosuite 1.5.2's composite controllers.

robosuite's own composite controller classes (`CompositeController` for BASIC,
`HybridMobileBase` for HYBRID_MOBILE_BASE, from robosuite/controllers/composite/composite_controller.py,
made by robosuite's `composite_controller_factory`), loaded through their own
`load_controller_config` (which builds the parts with robosuite's `controller_factory`: the
OperationalSpaceController, the MobileBaseJointVelocityController, the SimpleGripController) from
robosuite's own default configs (read with robosuite's `load_composite_controller_config`), with the
part parameters robosuite's Robot fills in (`Robot._load_arm_controllers`,
`MobileRobot._load_base_controller`, `Robot._postprocess_part_controller_config`), and robosuite's own
`PandaGripper` formatting the gripper action, on assets/mobile_manipulator_gripper.xml through
robosuite's `MjSim` wrapper.  No robosuite Robot or environment is created: the composite only needs
`robot_model.arms` from its robot model, given here as a plain object.

Reset, as robosuite's `Robot.reset` (robot.py) does it with `deterministic=True` (the keyframe is
the initial state; the gripper's `init_qpos` is not written): keyframe "home", `mj_forward`, the
composite built and its parts created in part order (each part's constructor runs `sim.forward()`
and reads the state), `gripper.current_action = zeros(dof)`, `update_state()` (the arm's origin from
site robot0_right_center), `reset()` (every part's `reset_goal()`).

Loop, robosuite's `MujocoEnv.step` with `lite_physics=True` (25 substeps per policy step):

    for s in range(25):
        mj_step1(model, data)
        Robot.control(action, policy_step=(s == 0))
        RECORD ROW
        mj_step2(model, data)

with `Robot.control` the robot class's own order (robots/fixed_base_robot.py, robots/wheeled_robot.py):

    FixedBaseRobot: update_state(); [set_goal(action)]; applied = run_controller(enabled); ctrl = clip
    WheeledRobot:   (update_state() commented out); [set_goal(action)]; applied = ...; ctrl = clip

`run_controller` is the composite's own (it calls `update_state()` first); the clip into
`actuator_ctrlrange` and the write into `data.ctrl` are the robot's, part by part.

Two fixes for mujoco 4.x, as in the other golden scripts: `Controller.update()`'s
`mj_fullM(m, dst, d.qM)` call (mujoco 4.x: `mj_fullM(m, d, dst)`), patched on robosuite's base
class; and the joint addresses robosuite's Robot gets from `get_joint_qpos_addr` /
`get_joint_qvel_addr` (which assert on the joint type under mujoco 4.x) read from
`jnt_qposadr` / `jnt_dofadr` directly (the same numbers for 1-dof joints).

Scenario `pandaomron_plus_theta` alone swaps robosuite's MobileBaseJointVelocityController for a
subclass whose set_goal turns the base action the other way round (`PlusThetaBase`, below): robosuite
1.5.2 maps the action's (x, y) with R(-theta), mjcontrol with R(+theta).

Writes tests/data/robosuite_stack_<scenario>.csv and tests/data/robosuite_stack_README.md. Not run
by CI; see scripts/golden/README.md.

Usage:  python scripts/golden/robosuite_stack.py [--out-dir DIR]
"""

import argparse
import copy
import math
import os
import sys
from collections import OrderedDict
from types import SimpleNamespace

import mujoco
import numpy as np

import robosuite
import robosuite.controllers.parts.controller as controller_module
import robosuite.controllers.parts.mobile_base as mobile_base_controllers
import robosuite.utils.transform_utils as T
from robosuite.controllers.composite.composite_controller import CompositeController, HybridMobileBase
from robosuite.controllers import composite_controller_factory  # as robots/wheeled_robot.py imports it
from robosuite.controllers.composite.composite_controller_factory import load_composite_controller_config
from robosuite.models.grippers import PandaGripper
from robosuite.utils.binding_utils import MjSim

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MODEL_XML = os.path.join(REPO, "assets", "mobile_manipulator_gripper.xml")
DATA = os.path.join(REPO, "tests", "data")

SUBSTEPS = 25  # int(control_timestep / model_timestep) = 0.05 / 0.002
POLICY_FREQ = 20
POLICY_STEPS = 12

ROBOT_PREFIX = "robot0_"
BASE_PREFIX = "mobilebase0_"
ARM_JOINTS = [f"{ROBOT_PREFIX}joint{i}" for i in range(1, 8)]
ARM_ACTUATORS = [f"{ROBOT_PREFIX}torq_j{i}" for i in range(1, 8)]
# robot_model.base_joints / base_actuators: base XML order
BASE_JOINTS = [f"{BASE_PREFIX}joint_mobile_{n}" for n in ("forward", "side", "yaw")]
BASE_ACTUATORS = [f"{BASE_PREFIX}actuator_mobile_{n}" for n in ("forward", "side", "yaw")]


def _update_for_mujoco_4(self, force=False):
    """robosuite 1.5.2's Controller.update(), unchanged but for its one mj_fullM call
    (mujoco 4.x has no MjData.qM and takes mj_fullM(m, d, dst)); the dense matrix is the same."""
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


controller_module.Controller.update = _update_for_mujoco_4


class PlusThetaBase(mobile_base_controllers.MobileBaseJointVelocityController):
    """robosuite 1.5.2's MobileBaseJointVelocityController with its frame rotation turned round,
    for scenario `pandaomron_plus_theta` only.

    robosuite 1.5.2's set_goal maps the action's (x, y), given in the current base frame, with
    R(-theta) (theta = yaw now - yaw at reset, from mat2euler of site mobilebase0_center), and
    mjcontrol (its spec, docs/behaviour.md section 4) with R(+theta), which is what moves a base
    whose slide joints act in the initial frame along the commanded direction.  To compare the
    rest of the stack with that difference taken out, the action's (x, y) is first turned by
    R(+2 theta) (theta computed exactly as robosuite's set_goal computes it) and then handed to
    robosuite's own set_goal, which turns it by R(-theta): R(+theta) in all."""

    def set_goal(self, action, set_qpos=None):
        _, curr_ori = self.get_base_pose()
        theta = T.mat2euler(curr_ori)[2] - T.mat2euler(self.init_ori)[2]
        x, y = action[0:2]
        action[0] = x * np.cos(2 * theta) - y * np.sin(2 * theta)
        action[1] = x * np.sin(2 * theta) + y * np.cos(2 * theta)
        return super().set_goal(action, set_qpos)


def qpos_addr(m, ids):
    # robosuite: MjModel.get_joint_qpos_addr (asserts on mujoco 4.x); jnt_qposadr for 1-dof joints.
    return [int(m.jnt_qposadr[j]) for j in ids]


def qvel_addr(m, ids):
    return [int(m.jnt_dofadr[j]) for j in ids]


class StackRobot:
    """What robosuite's Robot does around its composite controller, for our model: the part
    parameters of `_load_arm_controllers` / `_load_base_controller`, the reset of `Robot.reset`,
    and `control` in the order of FixedBaseRobot or WheeledRobot."""

    def __init__(self, sim, config_path, robot_class, base_part=None):
        self.sim = sim
        self.robot_class = robot_class
        # Whether the base is a part (MobileRobot); default: WheeledRobot has one.
        self.base_part = robot_class == "WheeledRobot" if base_part is None else base_part
        self.arms = ["right"]
        self.composite_controller_config = load_composite_controller_config(controller=config_path)
        self.gripper = {"right": PandaGripper(idn="0_right")}
        model = sim.model
        m = model._model
        grip = self.gripper["right"]
        # Robot.setup_references / MobileRobot.setup_references
        self.actuators = OrderedDict()
        self.actuators["right"] = [model.actuator_name2id(a) for a in ARM_ACTUATORS]
        self.actuators["right_gripper"] = [model.actuator_name2id(a) for a in grip.actuators]
        self.joints = {
            "right": [model.joint_name2id(j) for j in ARM_JOINTS],
            "right_gripper": [model.joint_name2id(j) for j in grip.joints],
        }
        if self.base_part:
            self.actuators["base"] = [model.actuator_name2id(a) for a in BASE_ACTUATORS]
            self.joints["base"] = [model.joint_name2id(j) for j in BASE_JOINTS]
            # no torso joint or actuator in this model ("torso" substring): has_part("torso") is False
            self.joints["torso"] = []
            self.actuators["torso"] = []
        self.m = m

    def has_part(self, part):
        return len(self.joints.get(part, [])) > 0

    def _load_controller(self):
        """FixedBaseRobot._load_controller / WheeledRobot._load_controller."""
        sim, m = self.sim, self.m
        self.part_controller_config = copy.deepcopy(self.composite_controller_config.get("body_parts", {}))
        self.composite_controller = composite_controller_factory(
            type=self.composite_controller_config.get("type", "BASIC"),
            sim=sim,
            robot_model=SimpleNamespace(arms=self.arms),
            grippers={"right_gripper": self.gripper["right"]},
        )
        # Robot._load_arm_controllers
        arm = "right"
        cfg = self.part_controller_config[arm]
        joints = self.joints[arm]
        acts = self.actuators[arm]
        cfg["robot_name"] = "golden"
        cfg["sim"] = sim
        cfg["ref_name"] = self.gripper[arm].important_sites["grip_site"]
        cfg["part_name"] = arm
        cfg["naming_prefix"] = ROBOT_PREFIX
        cfg["eef_rot_offset"] = None
        cfg["ndim"] = len(joints)
        cfg["policy_freq"] = POLICY_FREQ
        cfg["lite_physics"] = True
        cfg["joint_indexes"] = {"joints": joints, "qpos": qpos_addr(m, joints), "qvel": qvel_addr(m, joints)}
        cfg["actuator_range"] = (m.actuator_ctrlrange[acts, 0].copy(), m.actuator_ctrlrange[acts, 1].copy())
        cfg["load_urdf"] = True
        g = "right_gripper"
        gj, ga = self.joints[g], self.actuators[g]
        self.part_controller_config[g] = {
            "type": cfg["gripper"]["type"],
            "use_action_scaling": cfg["gripper"].get("use_action_scaling", True),
            "robot_name": "golden",
            "sim": sim,
            "eef_name": self.gripper[arm].important_sites["grip_site"],
            "part_name": g,
            "naming_prefix": ROBOT_PREFIX,
            "ndim": self.gripper[arm].dof,
            "policy_freq": POLICY_FREQ,
            "joint_indexes": {"joints": gj, "actuators": ga, "qpos": qpos_addr(m, gj), "qvel": qvel_addr(m, gj)},
            "actuator_range": (m.actuator_ctrlrange[ga, 0], m.actuator_ctrlrange[ga, 1]),
        }
        if self.base_part:
            # MobileRobot._load_base_controller (the config has the base, no fallback)
            b = self.part_controller_config["base"]
            bj, ba = self.joints["base"], self.actuators["base"]
            b["ramp_ratio"] = 1.0
            b["robot_name"] = "golden"
            b["sim"] = sim
            b["part_name"] = "base"
            b["naming_prefix"] = BASE_PREFIX
            b["ndim"] = len(self.joints["right"])
            b["policy_freq"] = POLICY_FREQ
            b["lite_physics"] = True
            b["joint_indexes"] = {"joints": bj, "qpos": qpos_addr(m, bj), "qvel": qvel_addr(m, bj)}
            b["actuator_range"] = (m.actuator_ctrlrange[ba, 0], m.actuator_ctrlrange[ba, 1])
            # _load_head_controller / _load_torso_controller: no actuators, return None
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
        self.enabled_parts = {p: True for p in ("right", "right_gripper", "left", "left_gripper")}
        if self.robot_class == "WheeledRobot":
            self.enabled_parts.update({"torso": True, "head": True, "base": True, "legs": True})

    def reset(self):
        """Robot.reset(deterministic=True) after the keyframe."""
        self._load_controller()
        self.gripper["right"].current_action = np.zeros(self.gripper["right"].dof)
        self.composite_controller.update_state()
        self.composite_controller.reset()

    def control(self, action, policy_step):
        """FixedBaseRobot.control / WheeledRobot.control, without the observation buffers."""
        cc = self.composite_controller
        if self.robot_class == "FixedBaseRobot":
            cc.update_state()
        if policy_step:
            cc.set_goal(action)
        applied = cc.run_controller(self.enabled_parts)
        for part, out in applied.items():
            ids = self.actuators[part]
            lo = self.sim.model.actuator_ctrlrange[ids, 0]
            hi = self.sim.model.actuator_ctrlrange[ids, 1]
            self.sim.data.ctrl[ids] = np.clip(out, lo, hi)
        return applied


# Actions. Arm deltas a_i(k) = 0.6 sin(0.9 k + 1.3 i) unless held; gripper +1 closes, -1 opens
# (PandaGripper: a +-0.2 step of its current_action per policy step, by the sign only).
def arm(k, scale=0.6):
    return [scale * math.sin(0.9 * k + 1.3 * i) for i in range(6)]


PANDA_GRIP = [1, 1, 1, 0, -1, -1, 1, 1, 0.4, -0.7, -1, 1]


def panda_action(k):
    return arm(k) + [PANDA_GRIP[k]]


# HYBRID_MOBILE_BASE: [arm(6), base(3) (forward, side, yaw velocities in [-1, 1]), gripper(1), mode]
# mode > 0: "desired" (the arm's base-frame goal kept while the base moves), else "achieved".
HYBRID = [
    # arm,            base,                gripper, mode
    (arm(0),          [0.0, 0.0, 0.0],     1.0,  -1.0),  # arm mode first (reset_goal quirk)
    (arm(1),          [0.5, 0.0, 0.0],     1.0,  -1.0),  # base forward while in arm mode
    ([0.0] * 6,       [0.0, 0.0, 0.8],     0.0,   1.0),  # base mode: turn
    ([0.0] * 6,       [0.4, 0.3, 0.5],     -1.0,  1.0),  # base mode: drive and turn (theta != 0)
    (arm(4),          [0.0, 0.0, 0.0],     -1.0, -1.0),  # arm mode, base stopping
    ([0.0] * 6,       [0.0, -0.6, -0.4],   1.0,   1.0),  # base mode: sideways and back
    (arm(6, 0.4),     [0.6, 0.2, 0.0],     1.0,   0.5),  # "desired" with an arm delta
    (arm(7),          [0.0, 0.0, 0.0],     0.0,   0.0),  # 0 is not > 0: achieved
    (arm(8),          [-0.5, 0.5, 0.3],    -1.0, -1.0),  # base moves in arm mode
    ([0.0] * 6,       [0.3, -0.3, -0.9],   -1.0,  1.0),
    (arm(10),         [0.0, 0.0, 0.0],     1.0,  -1.0),
    (arm(11, 0.3),    [0.2, 0.2, 0.2],     1.0,   1.0),
]


def hybrid_action(k):
    a, base, grip, mode = HYBRID[k]
    return list(a) + list(base) + [grip, mode]


SCENARIOS = OrderedDict(
    panda=dict(
        config="robosuite_default_panda.json",
        robot_class="FixedBaseRobot",
        action=panda_action,
        text="robosuite's default_panda.json (BASIC: right OSC_POSE, right_gripper GRIP), "
        "FixedBaseRobot.control order; action [arm delta a_i(k) = 0.6 sin(0.9 k + 1.3 i), gripper g(k)] "
        f"with g = {PANDA_GRIP}; the base's actuators are no part's and stay at ctrl 0",
    ),
    pandaomron=dict(
        config="robosuite_default_pandaomron.json",
        robot_class="WheeledRobot",
        action=hybrid_action,
        text="robosuite's default_pandaomron.json (HYBRID_MOBILE_BASE: right OSC_POSE, base "
        "JOINT_VELOCITY, right_gripper GRIP; torso dropped, the model has none), WheeledRobot.control "
        "order; action [arm(6), base(3), gripper, mode], the table in the script (mode -1 first)",
    ),
    pandaomron_plus_theta=dict(
        config="robosuite_default_pandaomron.json",
        robot_class="WheeledRobot",
        plus_theta=True,
        action=hybrid_action,
        text="`pandaomron` with robosuite's base frame rotation turned round, R(+theta) for its "
        "R(-theta) (class PlusThetaBase in the script): mjcontrol's convention, so that the whole stack "
        "can be compared with that one known difference taken out",
    ),
    panda_wheeled=dict(
        config="robosuite_default_panda.json",
        robot_class="WheeledRobot",
        base_part=False,
        action=panda_action,
        text="default_panda.json as `panda` (same parts, the base no part), but in WheeledRobot.control "
        "order: no update_state before set_goal (a diagnostic: robosuite's own WheeledRobot would look "
        "for a base config the file lacks and fail, its quirk Q9)",
    ),
)


def fmt(x):
    return repr(float(x))


def run_scenario(spec):
    sim = MjSim(mujoco.MjModel.from_xml_path(MODEL_XML))
    m, d = sim.model._model, sim.data._data
    assert m.opt.timestep == 0.002 and (m.nq, m.nv, m.nu) == (12, 12, 12)
    mujoco.mj_resetDataKeyframe(m, d, mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home"))
    mujoco.mj_forward(m, d)
    robot = StackRobot(sim, os.path.join(DATA, spec["config"]), spec["robot_class"], spec.get("base_part"))
    original = mobile_base_controllers.MobileBaseJointVelocityController
    if spec.get("plus_theta"):
        mobile_base_controllers.MobileBaseJointVelocityController = PlusThetaBase
    try:
        robot.reset()
    finally:
        mobile_base_controllers.MobileBaseJointVelocityController = original
    if spec.get("plus_theta"):
        assert type(robot.composite_controller.part_controllers["base"]) is PlusThetaBase
    cc = robot.composite_controller
    hybrid = isinstance(cc, HybridMobileBase)
    assert isinstance(cc, CompositeController)
    parts = list(cc.part_controllers.keys())
    splits = dict(cc._action_split_indexes)
    action_dim = len(cc.action_limits[0])
    osc = cc.part_controllers["right"]
    base = cc.part_controllers.get("base")
    info = dict(parts=parts, splits=splits, action_dim=action_dim, composite=type(cc).__name__,
                clipped_rows=0)
    rows = []
    for k in range(POLICY_STEPS):
        raw = np.array(spec["action"](k), dtype=np.float64)
        assert raw.shape == (action_dim,), (raw.shape, action_dim)
        # The array the env hands to Robot.control; robosuite's base controller rotates its
        # entries in place (set_goal), so the raw action is kept apart for the record.
        action = raw.copy()
        for s in range(SUBSTEPS):
            mujoco.mj_step1(m, d)
            applied = robot.control(action, policy_step=(s == 0))
            torque = np.array(applied["right"], dtype=float)
            ids = robot.actuators["right"]
            info["clipped_rows"] += int(not np.array_equal(np.array(d.ctrl[ids]), torque))
            # The arm read this substep's state (after mj_step1).
            assert np.array_equal(osc.joint_pos, d.qpos[qpos_addr(m, robot.joints["right"])])
            row = [k, s, d.time] + list(d.qpos) + list(d.qvel) + list(raw) + list(d.ctrl) + list(torque)
            row += [osc._goal_update_mode == "desired"]
            if base is not None:
                row += list(np.array(base.goal_qvel, dtype=float))
            rows.append(row)
            mujoco.mj_step2(m, d)
    info["mode_entry"] = hybrid
    info["has_base"] = base is not None
    return rows, info


def header(info):
    cols = ["policy_step", "substep", "time"]
    for p, n in (("qpos", 12), ("qvel", 12), ("action", info["action_dim"]), ("ctrl", 12), ("torque", 7)):
        cols += [f"{p}_{i}" for i in range(n)]
    cols += ["desired"]
    if info["has_base"]:
        cols += [f"base_goal_{i}" for i in range(3)]
    return ",".join(cols)


def write_csv(path, rows, info):
    with open(path, "w", newline="\n") as f:
        f.write(header(info) + "\n")
        for r in rows:
            f.write(",".join([str(int(r[0])), str(int(r[1]))] + [fmt(x) for x in r[2:]]) + "\n")


def write_readme(path, infos):
    lines = [
        "# robosuite composite controller (whole-stack) golden data",
        "",
        "`robosuite_stack_<scenario>.csv`: robosuite 1.5.2's own composite controllers",
        "(`CompositeController` = BASIC, `HybridMobileBase` = HYBRID_MOBILE_BASE) built from robosuite's",
        "default robot configs (`robosuite_default_panda.json`, `robosuite_default_pandaomron.json`, read",
        "by robosuite's `load_composite_controller_config`), with the part parameters robosuite's Robot",
        "fills in, driving `assets/mobile_manipulator_gripper.xml` from keyframe `home`, generated by",
        "`scripts/golden/robosuite_stack.py` (see `scripts/golden/README.md`; it explains the reset and",
        "the per-substep order).",
        "",
        f"Versions: robosuite {robosuite.__version__}, mujoco (Python) {mujoco.__version__}, numpy {np.__version__},",
        f"Python {sys.version.split()[0]}.",
        "",
        "Loop: robosuite's `lite_physics=True` env step, 12 policy steps of 25 substeps (300 rows):",
        "`mj_step1`; `Robot.control(action, policy_step = first substep)` in the named robot class's",
        "order; record; `mj_step2`. Parts: `right` (OSC_POSE on robot0_joint1..7, ref site",
        "gripper0_right_grip_site, origin site robot0_right_center), `base` (MobileBaseJointVelocity",
        "on the three mobilebase0_ joints, site mobilebase0_center), `right_gripper` (GRIP, with",
        "robosuite's PandaGripper.format_action). Reset: robosuite's Robot.reset with deterministic=True",
        "(controllers built in part order, gripper current_action zeroed, update_state, reset_goal).",
        "",
        "Columns: `time`, `qpos_*`, `qvel_*` (all 12) after `mj_step1`, what the controllers read;",
        "`action_*` the policy step's action as given (robosuite's base controller rotates entries of",
        "the array it is handed in place; this is the value before); `ctrl_*` all 12 of `data.ctrl`",
        "after Robot.control; `torque_*` the arm OSC's unclipped output; `desired` 1 when the arm's goal",
        "update mode is \"desired\"; `base_goal_*` the base controller's `goal_qvel` (where there is a",
        "base). Floats are Python `repr`.",
        "",
        "Scenarios:",
        "",
    ]
    for name, spec in SCENARIOS.items():
        info = infos[name]
        lines.append(f"- `{name}`: {spec['text']}. Composite {info['composite']}, parts {info['parts']},")
        lines.append(f"  action slices {info['splits']}, action dim {info['action_dim']}; rows with an arm torque")
        lines.append(f"  beyond ctrlrange: {info['clipped_rows']}/300.")
    lines += [
        "",
        "Two fixes for mujoco 4.x (documented in the script): `Controller.update()`'s `mj_fullM` call,",
        "and the joint addresses read from `jnt_qposadr`/`jnt_dofadr` instead of robosuite's",
        "`get_joint_qpos_addr` (which asserts on the joint type).",
        "",
    ]
    with open(path, "w", newline="\n") as f:
        f.write("\n".join(lines))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out-dir", default=DATA)
    args = ap.parse_args()
    os.makedirs(args.out_dir, exist_ok=True)
    infos = {}
    for name, spec in SCENARIOS.items():
        rows, info = run_scenario(spec)
        assert len(rows) == POLICY_STEPS * SUBSTEPS
        path = os.path.join(args.out_dir, f"robosuite_stack_{name}.csv")
        write_csv(path, rows, info)
        infos[name] = info
        print(f"{name}: wrote {path}; {info}")
    write_readme(os.path.join(args.out_dir, "robosuite_stack_README.md"), infos)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Golden reference numbers from robosuite 1.5.2's own gripper control.

Two kinds of data:

1. Substep trajectories (tests/data/robosuite_grip_<scenario>.csv): robosuite's own
   `robosuite.controllers.parts.gripper.simple_grip.SimpleGripController`, built by robosuite's
   own `gripper_controller_factory("GRIP", params)` with the params robosuite's
   `Robot._load_arm_controllers` gives a gripper part, fed through robosuite's own
   `robosuite.models.grippers.PandaGripper().format_action` exactly as
   `CompositeController.set_goal` feeds it, on assets/mobile_manipulator_gripper.xml loaded
   through robosuite's `robosuite.utils.binding_utils.MjSim`, with the substep loop robosuite's
   environments run when `lite_physics=True` (MujocoEnv.step + FixedBaseRobot/MobileRobot.control):

       for s in range(25):                        # 0.05 s policy period / 0.002 s timestep
           mj_step1(model, data)
           if s == 0 and the policy acts:
               formatted = gripper.format_action(a(k))     # CompositeController.set_goal
               controller.set_goal(formatted)
           out = controller.run_controller()
           data.ctrl[gripper actuators] = clip(out, ctrlrange)   # Robot.control
           RECORD ROW
           mj_step2(model, data)

   An "env reset" (Robot.reset) is replayed as robosuite does it: a new controller is built
   (its constructor runs sim.forward() and reads the state), `gripper.current_action =
   zeros(gripper.dof)`, then `controller.reset_goal()` (CompositeController.reset).
   The arm's seven torque motors get the arm's gravity/Coriolis torques (qfrc_bias, clipped) so
   that the arm stays roughly in place; the base's velocity actuators get 0. Neither is under test.

2. A formatting table (tests/data/robosuite_grip_format.csv, robosuite_grip_kinds.csv): every
   gripper class in robosuite's GRIPPER_MAPPING instantiated (robosuite parses its XML), its
   `dof`, `speed` and actuator count, and the outputs of its own `format_action` for a fixed
   sequence of inputs, with `current_action = zeros(dof)` (Robot.reset) between the two halves.

Not run by CI; see scripts/golden/README.md.

Usage:  python scripts/golden/robosuite_gripper.py [--out-dir DIR]
"""

import argparse
import os
import sys

import mujoco
import numpy as np

import robosuite
from robosuite.controllers.parts.controller_factory import gripper_controller_factory
from robosuite.models.grippers import GRIPPER_MAPPING, PandaGripper
from robosuite.utils.binding_utils import MjSim

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MODEL_XML = os.path.join(REPO, "assets", "mobile_manipulator_gripper.xml")

SUBSTEPS = 25
POLICY_FREQ = 20
PREFIX = "gripper0_right_"
FINGER_JOINTS = [PREFIX + "finger_joint1", PREFIX + "finger_joint2"]
ARM_ACTUATORS = [f"robot0_torq_j{i}" for i in range(1, 8)]


def load_sim():
    return MjSim(mujoco.MjModel.from_xml_path(MODEL_XML))


def build_controller(sim, gripper, extra):
    """robosuite's Robot._load_arm_controllers for the part "right_gripper", then
    controller_factory -> gripper_controller_factory("GRIP", params).

    Robot copies only "type" and "use_action_scaling" from the arm's "gripper" sub-config;
    `extra` holds further SimpleGripController keyword arguments, given to the class directly
    (robosuite's Robot would drop them)."""
    m = sim.model
    actuators = [m.actuator_name2id(a) for a in gripper.actuators]
    joints = [m.joint_name2id(j) for j in gripper.joints]
    params = {
        "type": "GRIP",
        "use_action_scaling": extra.pop("use_action_scaling", True),
        "robot_name": "golden",
        "sim": sim,
        "eef_name": gripper.important_sites["grip_site"],
        "part_name": "right_gripper",
        "naming_prefix": "robot0_",
        "ndim": gripper.dof,
        "policy_freq": POLICY_FREQ,
        "joint_indexes": {
            "joints": joints,
            "actuators": actuators,
            # robosuite's Robot uses MjModel.get_joint_qpos_addr / get_joint_qvel_addr, whose
            # `jnt_type in (mjJNT_HINGE, mjJNT_SLIDE)` assertion fails on mujoco 4.x (the
            # types no longer compare equal); for 1-dof joints they return jnt_qposadr /
            # jnt_dofadr, read here directly.
            "qpos": [int(m.jnt_qposadr[j]) for j in joints],
            "qvel": [int(m.jnt_dofadr[j]) for j in joints],
        },
        "actuator_range": (
            m.actuator_ctrlrange[actuators, 0].copy(),
            m.actuator_ctrlrange[actuators, 1].copy(),
        ),
    }
    params.update(extra)
    return gripper_controller_factory("GRIP", params), actuators


# Actions per policy step. None: the policy does not act this step (robosuite's
# control(policy_step=False)); "reset": an env reset (see the module docstring) before the step,
# which then runs without a new action.
OPEN_CLOSE = (
    [1.0, 1.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]  # close, a zero in between, saturate at 1
    + [-0.3, -1.0, 0.0, -0.0, -1e-12, -1.0, -1.0]  # open by sign, zeros change nothing
    + [0.5, 2.5, -7.0, 1e-300, -1.0, -1.0, -1.0, -1.0, -1.0, -1.0, -1.0, -1.0]  # saturate open
    + [1.0, 1.0, 1.0, 0.25, 1.0]
)
SCENARIOS = {
    # robosuite's defaults: {"type": "GRIP"} in every shipped config
    "panda_default": dict(extra={}, steps=OPEN_CLOSE, text="{\"type\": \"GRIP\"} (defaults)"),
    # SimpleGripController's own input/output limits (robosuite's Robot does not pass them on)
    "panda_limits": dict(
        extra=dict(input_max=0.5, input_min=-1.5, output_max=[0.8, 1.5], output_min=[-1.0, -0.6]),
        steps=OPEN_CLOSE,
        text="input_max=0.5, input_min=-1.5, output_max=[0.8, 1.5], output_min=[-1.0, -0.6]",
    ),
    # what robosuite's default_panda_dex.json / GR1 configs set
    "panda_no_scaling": dict(
        extra=dict(use_action_scaling=False), steps=OPEN_CLOSE, text="use_action_scaling=false"
    ),
    # no goal at all, then actions, an env reset while the fingers move, actions again
    "panda_reset": dict(
        extra={},
        steps=[None, None, 1.0, 1.0, 1.0, "reset", None, -1.0, -1.0, 1.0, "reset", 1.0, 1.0, -1.0, 0.0],
        text="{\"type\": \"GRIP\"}; no goal for 2 policy steps, env resets at steps 5 and 10",
    ),
}


def fmt(x):
    return repr(float(x))


HEADER = ",".join(
    ["policy_step", "substep", "set_goal", "reset"]
    + ["qpos_0", "qpos_1", "qvel_0", "qvel_1", "reset_qvel_0", "reset_qvel_1", "action_0"]
    + ["formatted_0", "formatted_1", "goal_0", "goal_1", "output_0", "output_1", "ctrl_0", "ctrl_1"]
)


def run_scenario(name, spec):
    sim = load_sim()
    m, d = sim.model._model, sim.data._data
    assert m.opt.timestep == 0.002
    mujoco.mj_resetDataKeyframe(m, d, mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home"))
    mujoco.mj_forward(m, d)
    gripper = PandaGripper(idn="0_right")
    assert list(gripper.joints) == FINGER_JOINTS, gripper.joints
    qpos_idx = [m.jnt_qposadr[sim.model.joint_name2id(j)] for j in FINGER_JOINTS]
    qvel_idx = [m.jnt_dofadr[sim.model.joint_name2id(j)] for j in FINGER_JOINTS]
    arm = [sim.model.actuator_name2id(a) for a in ARM_ACTUATORS]
    arm_dofs = [m.jnt_dofadr[m.actuator_trnid[a, 0]] for a in arm]

    def env_reset(first):
        # Robot.reset: _load_controller (a new controller), current_action = zeros(dof),
        # composite_controller.reset() -> reset_goal().
        ctrl, acts = build_controller(sim, gripper, dict(spec["extra"]))
        gripper.current_action = np.zeros(gripper.dof)
        if not first:
            ctrl.reset_goal()
        return ctrl, acts

    # Scenario panda_reset starts with no goal at all (a controller used before any reset);
    # the others start as an env does: build, reset_goal.
    controller, acts = env_reset(first=True)
    if spec["steps"][0] is not None:
        controller.reset_goal()
    lo, hi = m.actuator_ctrlrange[acts, 0].copy(), m.actuator_ctrlrange[acts, 1].copy()
    rows = []
    formatted = [float("nan")] * 2
    counts = {"clipped_rows": 0}
    for k, step in enumerate(spec["steps"]):
        reset_qvel = [float("nan")] * 2
        reset = step == "reset"
        if reset:
            controller, acts = env_reset(first=False)
            reset_qvel = list(controller.joint_vel)
            assert np.array_equal(controller.goal_qvel, np.array(d.qvel[qvel_idx])), name
        action = step if isinstance(step, float) else None
        for s in range(SUBSTEPS):
            mujoco.mj_step1(m, d)
            set_goal = s == 0 and action is not None
            if set_goal:
                # CompositeController.set_goal
                formatted = list(gripper.format_action(np.array([action])))
                controller.set_goal(np.array(formatted))
            out = np.array(controller.run_controller(), dtype=float)
            # The controller read this substep's state (after mj_step1).
            assert np.array_equal(controller.joint_pos, d.qpos[qpos_idx]), (name, k, s)
            assert np.array_equal(controller.joint_vel, d.qvel[qvel_idx]), (name, k, s)
            ctrl = np.clip(out, lo, hi)
            d.ctrl[acts] = ctrl
            d.ctrl[arm] = np.clip(d.qfrc_bias[arm_dofs], m.actuator_ctrlrange[arm, 0], m.actuator_ctrlrange[arm, 1])
            counts["clipped_rows"] += int(not np.array_equal(ctrl, out))
            goal = np.array(controller.goal_qvel, dtype=float)
            rows.append(
                [k, s, int(set_goal), int(reset and s == 0)]
                + list(d.qpos[qpos_idx]) + list(d.qvel[qvel_idx]) + reset_qvel
                + [action if set_goal else float("nan")]
                + (formatted if set_goal else [float("nan")] * 2)
                + list(goal) + list(out) + list(ctrl)
            )
            reset_qvel = [float("nan")] * 2
            mujoco.mj_step2(m, d)
    return rows, counts


def write_csv(path, header, rows):
    with open(path, "w", newline="\n") as f:
        f.write(header + "\n")
        for r in rows:
            f.write(",".join([str(int(x)) for x in r[:4]] + [fmt(x) for x in r[4:]]) + "\n")


# The formatting table: the same input sequence for every gripper, dimension i of a dof-dim
# action taking FORMAT_INPUTS[(k + 3 i) % len]; current_action is zeroed after RESET_AFTER calls.
FORMAT_INPUTS = [1.0, 1.0, 0.5, 0.0, -0.0, -1e-12, -1.0, -1.0, -0.3, 2.5, -2.5, 1e-300, 0.37,
                 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, -7.0, 0.11, -0.45]
CALLS = 40
RESET_AFTER = 24


def format_table():
    kinds, rows = [], []
    for name, cls in GRIPPER_MAPPING.items():
        cls_name = cls.__name__
        g = cls(idn="0_right")
        kinds.append([cls_name, g.dof, g.speed, len(g.actuators), len(g.joints)])
        for k in range(CALLS):
            if k == RESET_AFTER:
                g.current_action = np.zeros(g.dof)  # Robot.reset
            a = np.array([FORMAT_INPUTS[(k + 3 * i) % len(FORMAT_INPUTS)] for i in range(g.dof)])
            out = np.array(g.format_action(a), dtype=float)
            rows.append([cls_name, k, int(k == RESET_AFTER), a, out])
    return kinds, rows


def write_format(dir_):
    kinds, rows = format_table()
    with open(os.path.join(dir_, "robosuite_grip_kinds.csv"), "w", newline="\n") as f:
        f.write("gripper,dof,speed,actuators,joints\n")
        for c, dof, speed, na, nj in kinds:
            f.write(f"{c},{dof},{fmt(speed)},{na},{nj}\n")
    with open(os.path.join(dir_, "robosuite_grip_format.csv"), "w", newline="\n") as f:
        f.write("gripper,call,reset_before,action,formatted\n")
        for c, k, reset, a, out in rows:
            f.write(f"{c},{k},{reset},{' '.join(fmt(x) for x in a)},{' '.join(fmt(x) for x in out)}\n")
    return kinds


def write_readme(path, infos, kinds):
    lines = [
        "# robosuite gripper control golden data",
        "",
        "Recorded by `scripts/golden/robosuite_gripper.py` (see `scripts/golden/README.md`) from",
        "robosuite's own `SimpleGripController` (type `GRIP`, built by robosuite's",
        "`gripper_controller_factory`) and robosuite's own gripper classes' `format_action`.",
        "",
        f"Versions: robosuite {robosuite.__version__}, mujoco (Python) {mujoco.__version__}, numpy {np.__version__},",
        f"Python {sys.version.split()[0]}.",
        "",
        "## robosuite_grip_<scenario>.csv",
        "",
        "`assets/mobile_manipulator_gripper.xml` from keyframe `home` (fingers open), the gripper",
        "`gripper0_right_` driven as robosuite's PandaGripper on robosuite's lite_physics loop, per",
        "policy step k, 25 substeps s: `mj_step1`; at s=0, if the policy acts,",
        "`formatted = PandaGripper.format_action([a(k)])` and `set_goal(formatted)`;",
        "`out = run_controller()`; `ctrl = clip(out, ctrlrange)`; record; `mj_step2`. policy_freq 20,",
        "timestep 0.002. The arm's motors get clip(qfrc_bias) (not under test), the base's 0.",
        "",
        "Columns: `set_goal` 1 on the row whose substep called set_goal (then `action_0` is the raw",
        "1-dim gripper action and `formatted_*` what format_action returned; `nan` elsewhere);",
        "`reset` 1 on the first row after an env reset (robosuite's Robot.reset: a new controller,",
        "which runs sim.forward() and reads the state, `current_action = zeros(dof)`, then",
        "`reset_goal()`), whose `reset_qvel_*` is the finger velocity the new controller read and",
        "reset_goal made its goal (`nan` elsewhere); `qpos_*`, `qvel_*` the finger joints after",
        "`mj_step1`; `goal_*` the controller's `goal_qvel` after the substep; `output_*` what",
        "`run_controller()` returned; `ctrl_*` what went into `data.ctrl` (clipped to ctrlrange).",
        "Floats are Python `repr`.",
        "",
        "Scenarios:",
        "",
    ]
    for name, spec in SCENARIOS.items():
        steps = ", ".join("-" if s is None else s if isinstance(s, str) else repr(s) for s in spec["steps"])
        lines.append(f"- `{name}`: {spec['text']}; actions per policy step ('-' = the policy does not act):")
        lines.append(f"  {steps}; rows where the clip changed ctrl: {infos[name]['clipped_rows']}.")
    lines += [
        "",
        "## robosuite_grip_kinds.csv, robosuite_grip_format.csv",
        "",
        "Every class of robosuite's `GRIPPER_MAPPING` (the `None` entry is NullGripper), instantiated",
        "with idn `0_right`: its `dof`, `speed`, number of actuators and joints; then",
        f"{CALLS} calls of its `format_action`, dimension i of call k being",
        "`FORMAT_INPUTS[(k + 3 i) % 22]` with",
        f"`FORMAT_INPUTS = {FORMAT_INPUTS!r}`;",
        f"`current_action = zeros(dof)` (Robot.reset) before call {RESET_AFTER} (`reset_before` 1).",
        "`action` and `formatted` are space-separated floats (empty for 0-dof grippers).",
        "",
        "| gripper | dof | speed | actuators | joints |",
        "| --- | --- | --- | --- | --- |",
    ]
    lines += [f"| {c} | {dof} | {speed} | {na} | {nj} |" for c, dof, speed, na, nj in kinds]
    lines += [""]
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
        path = os.path.join(args.out_dir, f"robosuite_grip_{name}.csv")
        write_csv(path, HEADER, rows)
        infos[name] = info
        print(f"{name}: wrote {path}: {len(rows)} rows, {info['clipped_rows']} clipped")
    kinds = write_format(args.out_dir)
    write_readme(os.path.join(args.out_dir, "robosuite_grip_README.md"), infos, kinds)


if __name__ == "__main__":
    main()

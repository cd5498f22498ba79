#!/usr/bin/env python3
"""robosuite's default controller configs, unchanged, on robosuite's own robots through mjcontrol.

For each (robot, config) pair: robosuite 1.5.2 builds its Lift scene (seeded) with that config
(read by robosuite's own load_composite_controller_config) and resets it; its MJCF
(`env.model.get_xml()`, meshes from the installed robosuite, plus a keyframe of the reset state) is
written to a temporary directory; `mjcontrol inspect --config` resolves the config on it (the
default config robosuite itself loads for the robot: robots/default_<robot>.json, or
default/composite/basic.json; or one of robosuite's whole-body configs, WHOLE_BODY_IK), and
`mjcontrol replay` runs 20 policy steps from that keyframe. A scene MuJoCo 2.2.2 refuses (GR1's
`actuatorfrcrange`, Tiago's massless moving body) goes through `mjcontrol adapt` first, and its
summary line is printed. The actions: for a WHOLE_BODY_IK config, each reference site's target is
its start pose moved 3 cm along world x for 10 policy steps and 3 cm back for the next 10 (written
in the config's input frame by robosuite's own IKSolver.transform_pose), every other entry 0; for
the others, the first entry +0.3 then -0.3, every other entry 0. robosuite runs the same actions through
its own loop (mj_step1, Robot.control, mj_step2), and the two runs' data.ctrl are compared substep by
substep: on the first substep (the same state on both sides: what differs is the controllers'
arithmetic and the two MuJoCo builds' mass matrices and bias forces: the scene pins every body's
inertia to what mujoco 4.x compiled, since MuJoCo 2.2.2 computes mesh inertias differently) and
over the whole run (the two builds' physics drifting apart too). Prints per robot: robosuite's action dimension, ours, the
parts skipped, how the replay went, and the largest ctrl gap relative to the ctrl's size.
robosuite's controllers leave a reset with `new_update` false, so that their first substep reads the
state their reset saw; for the comparison they are marked for a fresh read (the gap of the first
substep as robosuite runs it is printed apart).

robosuite 1.5.2 does not build environments on mujoco 4.x as released: two in-memory fixes
(joint addresses, the mj_fullM call: compare_robosuite.patch_robosuite_for_mujoco4). Not run by CI: run it through
bench/robosuite_default_configs.sh, which makes the virtual environment.
"""

import os
import re
import subprocess
import sys
import tempfile

import mujoco
import numpy as np
import robosuite
import robosuite.utils.transform_utils as T
from robosuite.controllers.composite.composite_controller import WholeBodyIK
from robosuite.controllers.composite.composite_controller_factory import load_composite_controller_config

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from compare_robosuite import KEYFRAME, patch_robosuite_for_mujoco4, write_scene  # noqa: E402

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(REPO, "target", "release", "mjcontrol")
# (robot, config file): None is the default robosuite itself loads for the robot.
RUNS = [("Panda", None), ("PandaOmron", None), ("Tiago", None), ("IIWA", None), ("Jaco", None),
        ("Kinova3", None), ("UR5e", None), ("XArm7", None),
        ("GR1", "default_gr1.json"), ("PandaOmron", "default_pandaomron_whole_body_ik.json"),
        ("Tiago", "default_tiago_whole_body_ik.json")]


# mujoco 4.x: robosuite 1.5.2's joint address helpers and mj_fullM call, fixed in memory.
patch_robosuite_for_mujoco4()


def make(robot, config):
    """robosuite's Lift with the robot and the config (a path), seeded and reset: the same start
    every time."""
    controller = load_composite_controller_config(controller=config, robot=robot)
    env = robosuite.make("Lift", robots=robot, controller_configs=controller, has_renderer=False,
                         has_offscreen_renderer=False, use_camera_obs=False, seed=0)
    env.reset()
    return env


def config_path(robot, name):
    base = os.path.join(os.path.dirname(robosuite.__file__), "controllers", "config")
    if name is not None:
        return os.path.join(base, "robots", name)
    own = os.path.join(base, "robots", f"default_{robot.lower()}.json")
    return own if os.path.exists(own) else os.path.join(base, "default", "composite", "basic.json")


def policy_actions(env, dim, steps=20):
    """The run's actions (see the module's docstring)."""
    composite = env.robots[0].composite_controller
    if not isinstance(composite, WholeBodyIK):
        return [[0.3 if k < steps // 2 else -0.3] + [0.0] * (dim - 1) for k in range(steps)]
    solver = composite.joint_action_policy
    data = env.sim.data._data
    rows = []
    for k in range(steps):
        row = []
        for site in solver.site_ids:
            pose = T.make_pose(data.site_xpos[site] + [0.03 if k < steps // 2 else 0.0, 0, 0],
                               data.site_xmat[site].reshape(3, 3))
            pose = solver.transform_pose(pose, src_frame="world", dst_frame=solver.input_ref_frame)
            row += list(pose[:3, 3]) + list(T.quat2axisangle(T.mat2quat(pose[:3, :3])))
        rows.append([float(x) for x in row] + [0.0] * (dim - len(row)))
    return rows


def robosuite_ctrl(env, actions):
    """data.ctrl after each substep's Robot.control, robosuite's own loop on the env as reset."""
    robot = env.robots[0]
    model, data = env.sim.model._model, env.sim.data._data
    substeps = int(round(env.control_timestep / env.model_timestep))
    rows = []
    for row in actions:
        for s in range(substeps):
            mujoco.mj_step1(model, data)
            robot.control(np.array(row), policy_step=(s == 0))
            rows.append(data.ctrl.copy())
            mujoco.mj_step2(model, data)
    return np.array(rows)


def read_trace(path):
    """The trace's columns by name, as float arrays."""
    with open(path) as f:
        header = f.readline().rstrip("\n").split(",")
        values = np.array([[float(x) for x in line.split(",")] for line in f])
    return {name: values[:, i] for i, name in enumerate(header)}


def block(trace, prefix, n):
    return np.stack([trace[f"{prefix}_{i}"] for i in range(n)], axis=1)


def robosuite_ctrl_on_our_states(env, actions, trace, substeps=None):
    """robosuite's Robot.control run on the states our replay's controllers read (the trace's qpos
    and qvel of each substep, set into robosuite's data and mj_forward-ed), in the same sequence
    of policy steps and substeps: data.ctrl after each call."""
    robot = env.robots[0]
    model, data = env.sim.model._model, env.sim.data._data
    qpos, qvel = block(trace, "qpos", model.nq), block(trace, "qvel", model.nv)
    rows = []
    for r in range(len(qpos) if substeps is None else substeps):
        data.qpos[:], data.qvel[:] = qpos[r], qvel[r]
        mujoco.mj_forward(model, data)
        k, s = int(trace["policy_step"][r]), int(trace["substep"][r])
        robot.control(np.array(actions[k]), policy_step=(s == 0))
        rows.append(data.ctrl.copy())
    return np.array(rows)


def gap(ours, theirs):
    """The largest |ours - theirs| relative to the largest |ctrl| of that actuator over the run."""
    scale = np.maximum(np.abs(theirs).max(axis=0), 1e-12)
    return float((np.abs(ours - theirs) / scale).max())


def run(*args):
    out = subprocess.run([BIN, *args], capture_output=True, text=True)
    return out.returncode, out.stdout, out.stderr.strip()


def main():
    tmp = tempfile.mkdtemp(prefix="mjcontrol-robots-")
    print(f"{'robot':<11} {'config':<38} {'robosuite':>9} {'ours':>5}  result")
    for robot, name in RUNS:
        config = config_path(robot, name)
        label = f"{robot:<11} {os.path.basename(config):<38}"
        stem = f"{robot}-{os.path.splitext(os.path.basename(config))[0]}"
        env = make(robot, config)
        model = os.path.join(tmp, f"{stem}.xml")
        write_scene(env, model, pin_inertias=True)
        note = ""
        code, out, err = run("inspect", "--model", model, "--config", config)
        if code != 0:
            # MuJoCo 2.2.2 refuses the scene: through mjcontrol adapt, once.
            adapted = os.path.join(tmp, f"{stem}.adapted.xml")
            code, out, err = run("adapt", model, adapted)
            if code != 0:
                print(f"{label} {env.action_dim:>9} {'-':>5}  adapt: {err}")
                continue
            wrote = next(line for line in out.splitlines() if line.startswith("wrote "))
            note = "adapt: " + wrote[wrote.index("(") + 1:wrote.rindex(")")] + "; "
            model = adapted
            code, out, err = run("inspect", "--model", model, "--config", config)
        if code != 0:
            print(f"{label} {env.action_dim:>9} {'-':>5}  {note}{err}")
            continue
        dim = int(re.search(r"(\d+) action entries", out).group(1))
        skipped = re.findall(r"^  (\S+)\s+skipped", out, re.M)
        actions = os.path.join(tmp, f"{stem}.csv")
        rows = policy_actions(env, dim)
        with open(actions, "w") as f:
            f.writelines(",".join(map(repr, row)) + "\n" for row in rows)
        trace = os.path.join(tmp, f"{stem}.trace.csv")
        code, out, err = run("replay", "--model", model, "--config", config, "--actions", actions,
                             "--trace", trace, "--keyframe", KEYFRAME)
        said = out.strip().splitlines()[-1] if code == 0 else err
        if skipped:
            note += f"skipped {', '.join(skipped)}; "
        if code == 0 and dim == env.action_dim:
            # The trace's rows: each substep's state as the controllers read it (after mj_step1)
            # and the ctrl they wrote, as robosuite's rows.
            ours = read_trace(trace)
            ctrl = block(ours, "ctrl", env.sim.model.nu)
            free = robosuite_ctrl(env, rows)
            # A second env of the same seed: the same start, its controllers reset there.
            twin = make(robot, config)
            assert np.array_equal(twin.sim.data.qpos, block(ours, "qpos", twin.sim.model.nq)[0])
            stale = robosuite_ctrl_on_our_states(make(robot, config), rows, ours, substeps=1)
            # robosuite's controllers leave reset with new_update false: their first substep reads
            # the state their reset saw, not the current one (docs/behaviour.md). Marked for a
            # fresh read, as on every later substep:
            for controller in twin.robots[0].composite_controller.part_controllers.values():
                controller.new_update = True
            synced = robosuite_ctrl_on_our_states(twin, rows, ours)
            twin.close()
            n = min(len(ctrl), len(free))
            said += (f"; ctrl gap to robosuite's Robot.control on the same states "
                     f"{gap(ctrl, synced):.1e} (first substep as robosuite runs it, on its reset's "
                     f"state: {gap(ctrl[:1], stale):.1e}), free runs {gap(ctrl[:n], free[:n]):.1e}")
        print(f"{label} {env.action_dim:>9} {dim:>5}  {note}{said}")
        env.close()


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""Many episodes: robosuite's controller-plus-physics loop, serially, beside `mjcontrol rollout`.

Same model (assets/arm7_tabletop.xml: arm7 beside a table with four resting blocks, contacts on
every step), same config (robosuite's shipped joint_velocity.json), same episodes: EPISODES
actions files of POLICY_STEPS rows, each episode from the "home" keyframe. robosuite runs its own
JointVelocityController (set_goal on the first of 25 substeps, run_controller on each, the clip
into data.ctrl, mj_step1 / mj_step2) one episode after the other, as its environments step, and
writes nothing; `mjcontrol rollout` runs the same episodes with 1 and with 2 threads and writes a
trace of every substep of every episode. Wall time of the whole run, each.

Run it through bench/rollout_vs_robosuite.sh, which makes the virtual environment.
"""

import math
import os
import subprocess
import sys
import tempfile
import time

import mujoco
import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(REPO, "scripts", "golden"))
from robosuite_joint_velocity import SCENARIOS, build_controller  # noqa: E402
from robosuite.utils.binding_utils import MjSim  # noqa: E402

MODEL = os.path.join(REPO, "assets", "arm7_tabletop.xml")
CONFIG = os.path.join(REPO, "assets", "configs", "arm.json")
MJCONTROL = os.path.join(REPO, "target", "release", "mjcontrol")
EPISODES = 8
POLICY_STEPS = 100
SUBSTEPS = 25


def actions(episode):
    return [[0.9 * math.sin(0.3 * k + episode + 0.7 * i) for i in range(7)] for k in range(POLICY_STEPS)]


def time_robosuite():
    sim = MjSim(mujoco.MjModel.from_xml_path(MODEL))
    model, data = sim.model._model, sim.data._data
    home = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home")
    config = SCENARIOS["shipped"]["config"]
    low, high = model.actuator_ctrlrange[:7, 0].copy(), model.actuator_ctrlrange[:7, 1].copy()
    start = time.perf_counter()
    for e in range(EPISODES):
        mujoco.mj_resetDataKeyframe(model, data, home)
        mujoco.mj_forward(model, data)
        controller = build_controller(sim, config)
        for row in actions(e):
            for s in range(SUBSTEPS):
                mujoco.mj_step1(model, data)
                if s == 0:
                    controller.set_goal(np.array(row))
                data.ctrl[:7] = np.clip(controller.run_controller(), low, high)
                mujoco.mj_step2(model, data)
    return time.perf_counter() - start


def time_rollout(directory, out, threads):
    start = time.perf_counter()
    subprocess.run(
        [MJCONTROL, "rollout", "--model", MODEL, "--config", CONFIG, "--actions", directory,
         "--out", out, "--keyframe", "home", "--threads", str(threads), "--force"],
        check=True, capture_output=True,
    )
    return time.perf_counter() - start


def main():
    import robosuite

    with tempfile.TemporaryDirectory() as tmp:
        episodes = os.path.join(tmp, "episodes")
        os.mkdir(episodes)
        for e in range(EPISODES):
            with open(os.path.join(episodes, f"episode{e:03}.csv"), "w") as f:
                f.writelines(",".join(repr(x) for x in row) + "\n" for row in actions(e))
        out = os.path.join(tmp, "traces")
        robosuite_s = time_robosuite()
        one = time_rollout(episodes, out, 1)
        two = time_rollout(episodes, out, 2)
    steps = EPISODES * POLICY_STEPS
    print(f"arm7_tabletop, {EPISODES} episodes x {POLICY_STEPS} policy steps x {SUBSTEPS} substeps")
    print(f"{'':44} {'wall time':>10} {'policy steps/s':>15}")
    rows = [
        (f"robosuite {robosuite.__version__} (mujoco {mujoco.__version__}), serial", robosuite_s),
        ("mjcontrol rollout, 1 thread, traces written", one),
        ("mjcontrol rollout, 2 threads, traces written", two),
    ]
    for name, seconds in rows:
        print(f"{name:44} {seconds:>8.2f} s {steps / seconds:>15.0f}")
    print(f"robosuite / rollout: {robosuite_s / one:.1f}x (1 thread), {robosuite_s / two:.1f}x (2 threads)")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Per-substep controller time: robosuite's JointVelocityController vs mjcontrol's.

Same model (assets/arm7.xml, at its "home" keyframe), same config (robosuite's shipped
joint_velocity.json), same protocol: per policy step, set_goal on the first of 25 substeps,
run_controller on every substep, the physics (mj_step1 / mj_step2) in between and not timed;
the arm restarts at home every 40 policy steps. Reports the median over policy steps of the
controller time per substep, for robosuite (here) and for mjcontrol (the controller_timing
example, run with cargo), and their ratio.

robosuite 1.5.2 crashes when it builds this controller; the minimal fixes are those of
scripts/golden/robosuite_joint_velocity.py (imported from there, see its docstring).

Run it through bench/compare_robosuite.sh, which makes the virtual environment.
"""

import math
import os
import re
import statistics
import subprocess
import sys
import time

import mujoco
import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(REPO, "scripts", "golden"))
from robosuite_joint_velocity import SCENARIOS, build_controller, load_sim  # noqa: E402

POLICY_STEPS = 2000
SUBSTEPS = 25
EPISODE = 40


def time_robosuite():
    sim = load_sim()
    model, data = sim.model._model, sim.data._data
    home = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home")
    config = SCENARIOS["shipped"]["config"]
    low, high = model.actuator_ctrlrange[:, 0].copy(), model.actuator_ctrlrange[:, 1].copy()
    controller_ns, physics_ns = [], []
    clock = time.perf_counter_ns
    controller = None
    for k in range(POLICY_STEPS):
        if k % EPISODE == 0:
            mujoco.mj_resetDataKeyframe(model, data, home)
            mujoco.mj_forward(model, data)
            controller = build_controller(sim, config)  # robosuite's way to reset a controller
        action = np.array([0.9 * math.sin(0.7 * k + i) for i in range(7)])
        controller_t = physics_t = 0
        for s in range(SUBSTEPS):
            t = clock()
            mujoco.mj_step1(model, data)
            physics_t += clock() - t
            t = clock()
            if s == 0:
                controller.set_goal(action)
            torques = controller.run_controller()
            controller_t += clock() - t
            data.ctrl[:7] = np.clip(torques, low, high)
            t = clock()
            mujoco.mj_step2(model, data)
            physics_t += clock() - t
        controller_ns.append(controller_t / SUBSTEPS)
        physics_ns.append(physics_t / SUBSTEPS)
    return statistics.median(controller_ns), statistics.median(physics_ns)


def time_mjcontrol():
    out = subprocess.run(
        ["cargo", "run", "--release", "--quiet", "--example", "controller_timing"],
        cwd=REPO, check=True, capture_output=True, text=True,
    ).stdout
    value = lambda key: float(re.search(rf"^{key} ([0-9.]+)$", out, re.M).group(1))
    return value("controller_ns_per_substep"), value("physics_ns_per_substep")


def main():
    import robosuite

    rs_controller, rs_physics = time_robosuite()
    mj_controller, mj_physics = time_mjcontrol()
    print(f"arm7, robosuite's shipped joint_velocity.json, {POLICY_STEPS} policy steps x {SUBSTEPS} substeps")
    print(f"{'':34} {'controller / substep':>22} {'physics / substep':>20}")
    print(f"{'robosuite ' + robosuite.__version__ + ' (mujoco ' + mujoco.__version__ + ')':34} "
          f"{rs_controller / 1000:>19.2f} us {rs_physics / 1000:>17.2f} us")
    print(f"{'mjcontrol (MuJoCo 2.2.2)':34} {mj_controller / 1000:>19.3f} us {mj_physics / 1000:>17.2f} us")
    print(f"controller time ratio robosuite / mjcontrol: {rs_controller / mj_controller:.0f}x")


if __name__ == "__main__":
    main()

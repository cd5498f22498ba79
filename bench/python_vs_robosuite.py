#!/usr/bin/env python3
"""mjcontrol.VectorEnv beside the Rust Batch and robosuite's own loop, in one run.

The scene is robosuite 1.5.2's Lift with the Panda and its default controller config
(default_panda.json: OSC_POSE arm, GRIP gripper), exported from a live robosuite env by
mjcontrol.robosuite.export (from the state robosuite's reset left; MuJoCo 2.2.2 loads it
unchanged). The action is zero (the hand holds still, the gripper half-closed), as in every one.

- robosuite: `env.step` in one Python process, STEPS policy steps (robosuite computes its
  observables each step).
- Batch: examples/batch_throughput.rs, ENVS environments on THREADS threads writing the
  observations below on the worker threads, then copied out, STEPS batch steps.
- VectorEnv: the same batch from Python, `env.step(actions)` with its defaults (new output
  arrays each step, no reward function), STEPS steps.

Rounds alternate Batch and VectorEnv; each figure is the best round (the machine is shared).
Run it through bench/python_vs_robosuite.sh, which makes the virtual environment.
"""

import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import robosuite

import mjcontrol
import mjcontrol.robosuite

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ENVS, THREADS, STEPS = 16, 2, 100
ROBOSUITE_STEPS = 100
OBSERVATIONS = (
    [f"joint_pos:robot0_joint{i}" for i in range(1, 8)]
    + [f"joint_vel:robot0_joint{i}" for i in range(1, 8)]
    + ["site_pos:gripper0_right_grip_site", "site_quat:gripper0_right_grip_site",
       "joint_pos:gripper0_right_finger_joint1", "joint_pos:gripper0_right_finger_joint2",
       "body_pos:cube_main", "body_quat:cube_main"]
)


def robosuite_steps_per_second(env):
    action = np.zeros(env.action_dim)
    for _ in range(10):
        env.step(action)
    started = time.perf_counter()
    for _ in range(ROBOSUITE_STEPS):
        env.step(action)
    return ROBOSUITE_STEPS / (time.perf_counter() - started)


def batch_seconds_per_step(model, config):
    binary = os.path.join(REPO, "target", "release", "examples", "batch_throughput")
    out = subprocess.run([binary, model, config, str(ENVS), str(THREADS), str(STEPS), "home",
                          *OBSERVATIONS], check=True, capture_output=True, text=True).stdout
    return float(out.strip())


def vector_seconds_per_step(venv):
    actions = np.zeros((ENVS, venv.single_action_space.shape[0]))
    for _ in range(10):
        venv.step(actions)
    started = time.perf_counter()
    for _ in range(STEPS):
        venv.step(actions)
    return (time.perf_counter() - started) / STEPS


def main():
    rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    env = robosuite.make("Lift", robots="Panda", has_renderer=False, has_offscreen_renderer=False,
                         use_camera_obs=False, control_freq=20, seed=0)
    env.reset()
    directory = tempfile.mkdtemp(prefix="mjcontrol-lift-")
    model, config = mjcontrol.robosuite.export(env, directory)
    rs = robosuite_steps_per_second(env)
    venv = mjcontrol.VectorEnv(model, config, ENVS, threads=THREADS, observations=OBSERVATIONS,
                               keyframe="home", seed=0)
    venv.reset(seed=0)
    batch, vector = [], []
    for _ in range(rounds):
        batch.append(batch_seconds_per_step(model, config))
        vector.append(vector_seconds_per_step(venv))
    b, v = min(batch), min(vector)
    print(f"scene: robosuite 1.5.2 Lift, Panda, default_panda.json; {ENVS} environments, "
          f"{THREADS} threads, {len(OBSERVATIONS)} observation terms ({venv.single_observation_space.shape[0]} values)")
    print(f"Rust Batch:        {b * 1e3:8.3f} ms a step, {ENVS / b:8.1f} policy steps/s (rounds: "
          + ", ".join(f"{x * 1e3:.3f}" for x in batch) + ")")
    print(f"Python VectorEnv:  {v * 1e3:8.3f} ms a step, {ENVS / v:8.1f} policy steps/s (rounds: "
          + ", ".join(f"{x * 1e3:.3f}" for x in vector) + ")")
    print(f"  the bindings' cost: {100 * (v - b) / b:+.2f} % of the Batch's time (budget +5 %)")
    print(f"robosuite env.step: {rs:8.1f} policy steps/s (mujoco {__import__('mujoco').__version__})")
    print(f"  VectorEnv / robosuite: {ENVS / v / rs:.1f}x (budget 8x)")


if __name__ == "__main__":
    main()

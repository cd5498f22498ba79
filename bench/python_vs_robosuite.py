#!/usr/bin/env python3
"""mjcontrol.VectorEnv beside the Rust Batch and robosuite's own loop, in one run.

The scene is robosuite 1.5.2's Lift with the Panda and its default controller config
(default_panda.json: OSC_POSE arm, GRIP gripper), exported from a live robosuite env by
mjcontrol.robosuite.export (from the state robosuite's reset left; MuJoCo 2.2.2 loads it
unchanged). The action is zero in every step (the hand holds still).

- robosuite: `env.step` in one Python process (robosuite computes its observables each step),
  CHUNK steps at a time.
- Batch: the VectorEnv's own Rust batch, ENVS environments on THREADS threads writing the
  observations below on the worker threads, CHUNK steps at a time timed in Rust
  (`BatchCore.time_steps`: the batch's step and the observations' copy, nothing from Python).
- VectorEnv: the same batch, CHUNK `env.step(actions)` calls from Python with its defaults
  (new output arrays each step, no reward function).

The three alternate chunk by chunk (Batch and VectorEnv on the one batch), so that the machine's
drift (it is shared) falls on all alike; each figure is the median chunk, each ratio the median
over the rounds.
Run it through bench/python_vs_robosuite.sh, which makes the virtual environment.
"""

import statistics
import sys
import tempfile
import time

import numpy as np
import robosuite

import mjcontrol
import mjcontrol.robosuite

ENVS, THREADS, CHUNK = 16, 2, 10
OBSERVATIONS = (
    [f"joint_pos:robot0_joint{i}" for i in range(1, 8)]
    + [f"joint_vel:robot0_joint{i}" for i in range(1, 8)]
    + ["site_pos:gripper0_right_grip_site", "site_quat:gripper0_right_grip_site",
       "joint_pos:gripper0_right_finger_joint1", "joint_pos:gripper0_right_finger_joint2",
       "body_pos:cube_main", "body_quat:cube_main"]
)


def robosuite_seconds_per_step(env, steps):
    action = np.zeros(env.action_dim)
    started = time.perf_counter()
    for _ in range(steps):
        env.step(action)
    return (time.perf_counter() - started) / steps


def measure(env, model, config, threads, chunks):
    """Batch, VectorEnv and robosuite, chunk by chunk, on `threads` threads."""
    venv = mjcontrol.VectorEnv(model, config, ENVS, threads=threads, observations=OBSERVATIONS,
                               keyframe="home", seed=0)
    venv.reset(seed=0)
    actions = np.zeros((ENVS, venv.single_action_space.shape[0]))
    core = venv._core
    buffer = np.zeros((ENVS, core.obs_dim))
    for _ in range(10):
        venv.step(actions)
    rust, python, reference = [], [], []
    for _ in range(chunks):
        rust.append(core.time_steps(actions, buffer, CHUNK) / CHUNK)
        started = time.perf_counter()
        for _ in range(CHUNK):
            venv.step(actions)
        python.append((time.perf_counter() - started) / CHUNK)
        reference.append(robosuite_seconds_per_step(env, CHUNK))
    venv.close()
    b, v = statistics.median(rust), statistics.median(python)
    overhead = statistics.median((p - r) / r for p, r in zip(python, rust))
    robosuite_rate = 1 / statistics.median(reference)
    speedup = statistics.median(ENVS * r / p for p, r in zip(python, reference))
    print(f"{threads} thread(s), {chunks} rounds of {CHUNK} steps each:")
    print(f"  Rust Batch:         {b * 1e3:8.3f} ms a step, {ENVS / b:8.1f} policy steps/s")
    print(f"  Python VectorEnv:   {v * 1e3:8.3f} ms a step, {ENVS / v:8.1f} policy steps/s")
    print(f"    the bindings' cost: {100 * overhead:+.2f} % of the Batch's time (median over "
          "rounds; budget +5 %)")
    print(f"  robosuite env.step: {robosuite_rate:8.1f} policy steps/s (one process)")
    print(f"    VectorEnv / robosuite: {speedup:.1f}x (median over rounds; budget 8x on 2 threads)")


def main():
    chunks = int(sys.argv[1]) if len(sys.argv) > 1 else 20
    env = robosuite.make("Lift", robots="Panda", has_renderer=False, has_offscreen_renderer=False,
                         use_camera_obs=False, control_freq=20, seed=0)
    env.reset()
    model, config = mjcontrol.robosuite.export(env, tempfile.mkdtemp(prefix="mjcontrol-lift-"))
    robosuite_seconds_per_step(env, 10)
    print(f"scene: robosuite 1.5.2 Lift, Panda, default_panda.json (mujoco "
          f"{__import__('mujoco').__version__} for robosuite); {ENVS} environments, "
          f"{len(OBSERVATIONS)} observation terms")
    for threads in (1, THREADS):
        measure(env, model, config, threads, chunks)


if __name__ == "__main__":
    main()

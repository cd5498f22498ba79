"""Issue 30's replay budget: `mjcontrol replay --demo` against robosuite's own
replay of the same demo file through its `env.step` loop, side by side.

The file is a real robosuite demo file: robosuite 1.5.2's Lift with the Panda
and its default controller config (BASIC: OSC_POSE and GRIP), DEMOS scripted
episodes of STEPS policy steps recorded by robosuite's own
DataCollectionWrapper and gathered by its gather_demonstrations_as_hdf5
(initialization noise off, so that the replays stay on the recorded states;
every scripted episode counts as a success, which gather keeps).
robosuite's replay is what its playback_demonstrations_from_hdf5.py
--use-actions runs for each demo (env.reset, reset_from_xml_string with the
demo's model_file, the first state set, then env.step per action), timed from
the first demo's reset (robosuite.make excluded). mjcontrol's is the whole
command (start, the model adapted and compiled per demo, traces written), on
the file's arena (robosuite's njmax = nconmax = 5000) and with --arena fit
(the first demo on it, the others on the arena fitted to what it used), all
three with the compiled-model cache off (each demo's model_file differs, the
cube's size randomized, so a first replay compiles every one), and again
with a warm cache (a second replay of the file: every model_file loaded
from its entry). Both run on one core; ROUNDS alternating runs, medians.

Run by bench/demo_replay_vs_robosuite.sh; not run by CI.
"""

import json
import math
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import h5py
import numpy as np
import robosuite
from robosuite.controllers import load_composite_controller_config
from robosuite.scripts.collect_human_demonstrations import gather_demonstrations_as_hdf5
from robosuite.wrappers import DataCollectionWrapper

DEMOS = int(sys.argv[1]) if len(sys.argv) > 1 else 4
STEPS = int(sys.argv[2]) if len(sys.argv) > 2 else 200
ROUNDS = int(sys.argv[3]) if len(sys.argv) > 3 else 3
BIN = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "target", "release", "mjcontrol")


def make_env():
    config = load_composite_controller_config(controller="BASIC", robot="Panda")
    env = robosuite.make(
        "Lift", robots="Panda", controller_configs=config, has_renderer=False,
        has_offscreen_renderer=False, use_camera_obs=False, control_freq=20,
        ignore_done=True, initialization_noise=None,
    )
    return env, config


def action(episode, k):
    arm = [0.5 * math.sin(0.15 * k + 1.3 * i + episode) for i in range(6)]
    return np.array(arm + [1.0 if (k // 40) % 2 == 0 else -1.0])


def record(path):
    env, config = make_env()
    tmp = tempfile.mkdtemp(prefix="rs_demo_")
    try:
        # gather_demonstrations_as_hdf5 keeps successful demos only; the
        # scripted episodes are the task here.
        env._check_success = lambda: True
        wrapped = DataCollectionWrapper(env, os.path.join(tmp, "raw"))
        for episode in range(DEMOS):
            wrapped.reset()
            for k in range(STEPS):
                wrapped.step(action(episode, k))
        wrapped.close()
        info = json.dumps({"env_name": "Lift", "robots": ["Panda"], "controller_configs": config})
        os.makedirs(os.path.join(tmp, "out"))
        gather_demonstrations_as_hdf5(os.path.join(tmp, "raw"), os.path.join(tmp, "out"), info)
        shutil.copyfile(os.path.join(tmp, "out", "demo.hdf5"), path)
    finally:
        shutil.rmtree(tmp)


def robosuite_replay(env, path):
    start, cpu = time.perf_counter(), time.process_time()
    steps = 0
    with h5py.File(path, "r") as f:
        for name in f["data"]:
            demo = f["data"][name]
            env.reset()
            env.reset_from_xml_string(env.edit_model_xml(demo.attrs["model_file"]))
            env.sim.reset()
            env.sim.set_state_from_flattened(demo["states"][0])
            env.sim.forward()
            for a in demo["actions"][()]:
                env.step(a)
                steps += 1
    return time.perf_counter() - start, time.process_time() - cpu, steps


def children_cpu():
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def mjcontrol_replay(path, traces, arena="model", cache="off"):
    start, cpu = time.perf_counter(), children_cpu()
    out = subprocess.run(["taskset", "-c", "0", BIN, "replay", "--demo", path, "--trace", traces, "--force",
                          "--arena", arena],
                         capture_output=True, text=True, check=True,
                         env=dict(os.environ, MJCONTROL_MODEL_CACHE=cache))
    return time.perf_counter() - start, children_cpu() - cpu, out.stdout


def main():
    work = tempfile.mkdtemp(prefix="mjcontrol-demo-bench-")
    try:
        path = os.path.join(work, "lift.hdf5")
        record(path)
        env, _ = make_env()
        os.sched_setaffinity(0, {0})
        cache = os.path.join(work, "cache")
        mjcontrol_replay(path, os.path.join(work, "warm"), "fit", cache)
        ours, fitted, warm, theirs = [], [], [], []
        for _ in range(ROUNDS):
            *t, steps = robosuite_replay(env, path)
            theirs.append(t)
            *t, said = mjcontrol_replay(path, os.path.join(work, "traces"))
            ours.append(t)
            *t, _ = mjcontrol_replay(path, os.path.join(work, "fitted"), "fit")
            fitted.append(t)
            *t, _ = mjcontrol_replay(path, os.path.join(work, "warm"), "fit", cache)
            warm.append(t)
        drift = [line for line in said.splitlines() if "drift" in line]
        (o, oc), (f, fc), (w, wc), (r, rc) = (
            [statistics.median(x) for x in zip(*runs)] for runs in (ours, fitted, warm, theirs))
        print(f"robosuite {robosuite.__version__} Lift/Panda, {DEMOS} demos x {STEPS} policy steps "
              f"({steps} in all), one core, median of {ROUNDS}:")
        print(f"  robosuite's replay (env.step loop): {r:.2f} s wall, {rc:.2f} s CPU")
        print(f"  mjcontrol replay --demo (whole command, traces written): {o:.2f} s wall, {oc:.2f} s CPU")
        print(f"  {r / o:.1f}x faster wall, {rc / oc:.1f}x CPU (budget 5x)")
        print(f"  mjcontrol replay --demo --arena fit: {f:.2f} s wall, {fc:.2f} s CPU: "
              f"{r / f:.1f}x faster wall, {rc / fc:.1f}x CPU")
        print(f"  the same, the models from the cache (a second replay of the file): {w:.2f} s wall, "
              f"{wc:.2f} s CPU: {r / w:.1f}x faster wall, {rc / wc:.1f}x CPU")
        print("\n".join("  " + line for line in drift))
    finally:
        shutil.rmtree(work, ignore_errors=True)


main()

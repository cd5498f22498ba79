#!/usr/bin/env python3
"""Many episodes: robosuite's controller-plus-physics loop, serially, beside `mjcontrol rollout`.

Same model (assets/arm7_tabletop.xml: arm7 beside a table with four resting blocks, contacts on
every step), same config (robosuite's shipped joint_velocity.json), same episodes: EPISODES
actions files of POLICY_STEPS rows, each episode from the "home" keyframe. robosuite runs its own
JointVelocityController (set_goal on the first of 25 substeps, run_controller on each, the clip
into data.ctrl, mj_step1 / mj_step2) one episode after the other, as its environments step, and
writes nothing; `mjcontrol rollout` runs the same episodes with 1 and with 2 threads and writes a
trace of every substep of every episode. Wall time of the whole run, each.

Then (same run) the rollout budgets on robosuite's own PandaOmron scene (the Lift scene
bench/compare_robosuite.py writes, robosuite's default_pandaomron.json, from the state robosuite's
reset left), all with `mjcontrol rollout`, one thread unless said:
  A: EPISODES_PO episodes of 100 policy steps;   B: one episode of the same EPISODES_PO x 100 rows;
  S: one episode of one row (the process, MuJoCo compiling the MJCF, the config);
  D: EPISODES_PO episodes of one row each;       C: A on 2 threads.
A policy step's work is (B - S) / (rows of B - 1); the fixed cost of one more episode (the reset,
the loop built, the trace created and put in place, its sha256 and manifest line) is
(D - S) / (EPISODES_PO - 1) less one policy step's work, beside a 100-step episode's work; each in
wall time and in CPU time (user + system, from wait4: less disturbed by other processes on a shared
machine). Kernel and user time of A; 2 threads against one as (A - S) / (C - S) (the episodes'
part) and A / C (whole runs); peak resident (VmHWM) and virtual (VmPeak) memory, polled from
/proc, of A and of C, whose second worker makes a second mjData: the difference is one more
environment.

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


EPISODES_PO = 32


def run_measured(args):
    """Wall time, user and system CPU seconds, peak resident and virtual size (MB, polled)."""
    start = time.perf_counter()
    child = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    vm_peak = hwm = 0
    while True:
        pid, status, usage = os.wait4(child.pid, os.WNOHANG)
        if pid:
            break
        try:
            with open(f"/proc/{child.pid}/status") as f:
                for line in f:
                    if line.startswith("VmPeak:"):
                        vm_peak = max(vm_peak, int(line.split()[1]) // 1024)
                    if line.startswith("VmHWM:"):
                        hwm = max(hwm, int(line.split()[1]) // 1024)
        except OSError:
            pass
        time.sleep(0.02)
    wall = time.perf_counter() - start
    child.returncode = os.waitstatus_to_exitcode(status)
    if child.returncode != 0:
        sys.exit(f"{args}: exit {child.returncode}: {child.stderr.read().decode()}")
    return wall, usage.ru_utime, usage.ru_stime, hwm, vm_peak


def pandaomron_rollout():
    sys.path.insert(0, os.path.join(REPO, "bench"))
    import compare_robosuite as cr

    cr.patch_robosuite_for_mujoco4()
    env = cr.pandaomron_env()
    config = cr.pandaomron_config()
    steps = 100
    with tempfile.TemporaryDirectory() as tmp:
        scene = os.path.join(tmp, "pandaomron_lift.xml")
        cr.write_scene(env, scene)
        rows = [cr.pandaomron_actions(k) for k in range(EPISODES_PO * steps)]
        dirs = {name: os.path.join(tmp, name) for name in ("many", "long", "short", "ones")}
        for d in dirs.values():
            os.mkdir(d)
        for e in range(EPISODES_PO):
            cr.write_actions(os.path.join(dirs["many"], f"ep{e:03}.csv"), rows[e * steps:(e + 1) * steps])
        cr.write_actions(os.path.join(dirs["long"], "long.csv"), rows)
        cr.write_actions(os.path.join(dirs["short"], "short.csv"), rows[:1])
        for e in range(EPISODES_PO):
            cr.write_actions(os.path.join(dirs["ones"], f"ep{e:03}.csv"), rows[:1])

        def rollout(name, threads):
            out = os.path.join(tmp, f"out-{name}-{threads}")
            return run_measured([MJCONTROL, "rollout", "--model", scene, "--config", config, "--actions",
                                 dirs[name], "--out", out, "--keyframe", cr.KEYFRAME, "--threads",
                                 str(threads), "--force"])

        s_run = rollout("short", 1)
        a_run = rollout("many", 1)
        b_run = rollout("long", 1)
        c_run = rollout("many", 2)
        d_run = rollout("ones", 1)
    a, b, s, c = a_run[0], b_run[0], s_run[0], c_run[0]
    cpu = lambda run: run[1] + run[2]

    def fixed_cost(t):
        step = (t(b_run) - t(s_run)) / (len(rows) - 1)
        return (t(d_run) - t(s_run)) / (EPISODES_PO - 1) - step, step * steps
    print()
    print(f"PandaOmron in robosuite's Lift scene, default_pandaomron.json, mjcontrol rollout (traces and "
          f"manifest written), {EPISODES_PO} episodes of {steps} policy steps x {SUBSTEPS} substeps")
    for name, run in (("S: 1 episode of 1 row, 1 thread", s_run), ("A: the episodes, 1 thread", a_run),
                      ("B: one episode of all their rows, 1 thread", b_run), ("C: the episodes, 2 threads", c_run),
                      (f"D: {EPISODES_PO} episodes of 1 row, 1 thread", d_run)):
        wall, user, sys_s, rss, vm = run
        print(f"  {name:44} {wall:7.2f} s wall, user {user:6.2f} s, sys {sys_s:5.2f} s, "
              f"VmHWM {rss:6.0f} MB, VmPeak {vm:6.0f} MB")
    for what, t in (("wall", lambda run: run[0]), ("CPU", cpu)):
        fixed, work = fixed_cost(t)
        print(f"fixed cost of one more episode ({what} time): {fixed * 1e3:.1f} ms = {fixed / work:.1%} of a "
              f"{steps}-step episode's work ({work:.3f} s) (budget 5 %)")
    print(f"kernel time over the {EPISODES_PO} episodes (A): {a_run[2] / a_run[1]:.1%} of user time (budget 15 %)")
    print(f"2 threads / 1: {(a - s) / (c - s):.2f}x (the episodes, start excluded; budget 1.8x), "
          f"{a / c:.2f}x (whole runs)")
    print(f"one more environment (C's second worker, its own mjData): {c_run[3] - a_run[3]:.0f} MB resident, "
          f"{c_run[4] - a_run[4]:.0f} MB virtual")


def main():
    import robosuite

    if "--pandaomron-only" in sys.argv:
        pandaomron_rollout()
        return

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
    pandaomron_rollout()


if __name__ == "__main__":
    main()

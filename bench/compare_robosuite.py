#!/usr/bin/env python3
"""robosuite 1.5.2's controllers against mjcontrol's, side by side in one run.

1. arm7, JointVelocityController. Same model (assets/arm7.xml, at its "home" keyframe), same
   config (robosuite's shipped joint_velocity.json), same protocol: per policy step, set_goal on
   the first of 25 substeps, run_controller on every substep, the physics (mj_step1 / mj_step2) in
   between and not timed; the arm restarts at home every 40 policy steps. Reports the median over
   policy steps of the controller time per substep, for robosuite (here) and for mjcontrol (the
   controller_timing example, run with cargo), and their ratio. robosuite 1.5.2 crashes when it
   builds this controller; the minimal fixes are those of scripts/golden/robosuite_joint_velocity.py
   (imported from there, see its docstring).

2. PandaOmron, robosuite's whole default stack (controllers/config/robots/default_pandaomron.json:
   OSC_POSE arm with its GRIP gripper, JOINT_POSITION torso, JOINT_VELOCITY base, composite
   HYBRID_MOBILE_BASE). robosuite's own scene: `robosuite.make("Lift", robots="PandaOmron")` with
   its default controller, seeded, reset. Its MJCF (`env.model.get_xml()`, meshes and textures by
   absolute paths into the installed robosuite) is written to a temporary directory with one
   keyframe added, the state robosuite's reset left; nothing of robosuite's is kept. One episode of
   --policy-steps policy steps (default 800) (12 action entries, the mode entry last) from that state:
     - robosuite: its own substep loop as MujocoEnv.step runs it with lite_physics (mj_step1,
       Robot.control(action, policy_step), mj_step2; observables not updated), Robot.control and
       the physics timed apart, and the whole loop;
     - mjcontrol: `mjcontrol replay --model SCENE --config <the installed default_pandaomron.json>
       --actions A.csv --trace T.csv --keyframe robosuite_reset` (the whole process, trace written,
       wall time), the same with a one-row actions file, three times (what starting costs: process, MuJoCo
       compiling the MJCF, config; the difference of the two, over the substeps in between, is
       replay's time a substep), and the controller_timing example on the same files (the
       controllers alone, bare MuJoCo, ControlLoop::policy_step whole, heap allocations; see its
       docs). robosuite.make + reset is timed too, for the whole-run comparison.
   REPEATS rounds, each all three in turn; medians over the rounds. robosuite 1.5.2 cannot build an
   environment on the venv's mujoco 4.x; patch_robosuite_for_mujoco4 makes the two minimal fixes,
   in memory.

3. GR1, robosuite's whole-body IK stack (controllers/config/robots/default_gr1.json: WHOLE_BODY_IK
   over JOINT_POSITION arms and torso, the hands' GRIP), with --gr1: robosuite's Lift with
   robots="GR1" and that config, seeded, reset; its MJCF through `mjcontrol adapt` (MuJoCo 2.2.2
   refuses GR1's `actuatorfrcrange`, the adapter rewrites it exactly); the IK's site targets moved
   3 cm along world x and back (bench/robosuite_default_configs.py's actions). robosuite's
   Robot.control timed in its own loop as in 2; mjcontrol's controllers by controller_timing, which
   for a composite that computes its parts' goals takes the loop less the same substeps' bare
   physics. REPEATS rounds, each both in turn.

Run it through bench/compare_robosuite.sh, which makes the virtual environment.
"""

import argparse
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET

import mujoco
import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(REPO, "scripts", "golden"))
from robosuite_joint_velocity import SCENARIOS, build_controller, load_sim  # noqa: E402

MJCONTROL = os.path.join(REPO, "target", "release", "mjcontrol")
POLICY_STEPS = 2000
SUBSTEPS = 25
EPISODE = 40
KEYFRAME = "robosuite_reset"


def example(*args):
    """The controller_timing example's `key value` lines."""
    out = subprocess.run(
        ["cargo", "run", "--release", "--quiet", "--example", "controller_timing", "--", *args],
        cwd=REPO, check=True, capture_output=True, text=True,
    ).stdout
    return {m.group(1): float(m.group(2)) for m in re.finditer(r"^(\w+) (-?[0-9.]+)$", out, re.M)}


# 1. arm7 ----------------------------------------------------------------------------------------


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


def arm7():
    import robosuite

    rs_controller, rs_physics = time_robosuite()
    ours = example()
    mj_controller, mj_physics = ours["controller_ns_per_substep"], ours["physics_ns_per_substep"]
    print(f"arm7, robosuite's shipped joint_velocity.json, {POLICY_STEPS} policy steps x {SUBSTEPS} substeps")
    print(f"{'':34} {'controller / substep':>22} {'physics / substep':>20}")
    print(f"{'robosuite ' + robosuite.__version__ + ' (mujoco ' + mujoco.__version__ + ')':34} "
          f"{rs_controller / 1000:>19.2f} us {rs_physics / 1000:>17.2f} us")
    print(f"{'mjcontrol (MuJoCo 2.2.2)':34} {mj_controller / 1000:>19.3f} us {mj_physics / 1000:>17.2f} us")
    print(f"controller time ratio robosuite / mjcontrol: {rs_controller / mj_controller:.0f}x")


# 2. PandaOmron's default stack ------------------------------------------------------------------


def patch_robosuite_for_mujoco4():
    """robosuite 1.5.2 on mujoco 4.x, in memory (the fixes scripts/golden/*.py make too).

    - MjModel.get_joint_qpos_addr / get_joint_qvel_addr assert `jnt_type in (mjJNT_HINGE,
      mjJNT_SLIDE)`, which mujoco 4.x's enum makes False for every joint: replaced by the same
      computation on int joint types (same return values).
    - Controller.update() calls mujoco.mj_fullM(model, dst, data.qM); mujoco 4.x has no MjData.qM
      and takes mj_fullM(m, d, dst): robosuite's MjData wrapper gets a `qM` that is the raw MjData,
      and mj_fullM accepts the old argument order (one isinstance test a call). Only where MjData
      has no qM: on mujoco 3.x robosuite's call is right as it stands.
    """
    from robosuite.utils import binding_utils as bu

    def addr(model, name, field, free, ball):
        j = model.joint_name2id(name)
        kind = int(model.jnt_type[j])
        start = int(getattr(model, field)[j])
        n = {int(mujoco.mjtJoint.mjJNT_FREE): free, int(mujoco.mjtJoint.mjJNT_BALL): ball}.get(kind, 1)
        return start if n == 1 else (start, start + n)

    bu.MjModel.get_joint_qpos_addr = lambda self, name: addr(self, name, "jnt_qposadr", 7, 4)
    bu.MjModel.get_joint_qvel_addr = lambda self, name: addr(self, name, "jnt_dofadr", 6, 3)
    if hasattr(mujoco.MjData, "qM"):
        return  # mujoco 3.x (MJCONTROL_BENCH_VENV=bench/.venv-mujoco3): robosuite's own call works
    bu.MjData.qM = property(lambda self: self._data)
    full_m = mujoco.mj_fullM

    def mj_full_m(m, a, b):
        return full_m(m, b, a) if isinstance(b, mujoco.MjData) else full_m(m, a, b)

    mujoco.mj_fullM = mj_full_m


def pandaomron_env():
    """robosuite's Lift with PandaOmron and its default controller, seeded and reset."""
    import robosuite

    env = robosuite.make(
        "Lift", robots="PandaOmron", has_renderer=False, has_offscreen_renderer=False,
        use_camera_obs=False, seed=0,
    )
    env.reset()
    return env


def pandaomron_config():
    import robosuite

    return os.path.join(os.path.dirname(robosuite.__file__), "controllers", "config", "robots",
                        "default_pandaomron.json")


def write_scene(env, path, pin_inertias=False):
    """env.model.get_xml() with a keyframe of the current state; the meshes and textures it names
    stay in the installed robosuite (absolute paths). With pin_inertias, every body with mass gets
    an explicit <inertial> of what this mujoco compiled: MuJoCo 2.2.2 computes the inertia of a
    mesh-shaped link differently (robosuite's IIWA: a gripper link 4 % heavier in mujoco 4.1), and
    pinned, both builds simulate the same masses."""
    root = ET.fromstring(env.model.get_xml())
    if pin_inertias:
        model = env.sim.model._model
        for body in root.iter("body"):
            name = body.get("name")
            if name is None:
                continue
            b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
            if b < 0 or model.body_mass[b] == 0:
                continue
            for old in body.findall("inertial"):
                body.remove(old)
            fmt = lambda v: " ".join(repr(float(x)) for x in v)
            body.insert(0, ET.Element("inertial", pos=fmt(model.body_ipos[b]),
                                      quat=fmt(model.body_iquat[b]),
                                      mass=repr(float(model.body_mass[b])),
                                      diaginertia=fmt(model.body_inertia[b])))
    for element in root.iter():
        file = element.get("file")
        if file is not None and not os.path.isabs(file):
            sys.exit(f"{path}: {element.tag} names {file!r}, relative to robosuite's assets")
    data = env.sim.data._data
    keyframes = root.find("keyframe")
    if keyframes is None:
        keyframes = ET.SubElement(root, "keyframe")
    ET.SubElement(keyframes, "key", name=KEYFRAME,
                  qpos=" ".join(repr(float(x)) for x in data.qpos),
                  qvel=" ".join(repr(float(x)) for x in data.qvel),
                  mpos=" ".join(repr(float(x)) for x in data.mocap_pos.flat),
                  mquat=" ".join(repr(float(x)) for x in data.mocap_quat.flat))
    ET.ElementTree(root).write(path)


def pandaomron_actions(k):
    """Policy step k: arm deltas (small enough that the arm stays clear of its joint limits and
    singularities: robosuite's run and ours then follow the same motion, within about 1e-3 rad and
    5 mm over 40 s), torso, base velocities forward and sideways (oscillating, so the base stays
    near the table; no yaw command, so that robosuite's and mjcontrol's base frame rotations, which
    turn opposite ways, stay alike), the gripper closing and opening, the mode flipping every 2 s
    (achieved first)."""
    arm = [0.3 * math.sin(0.3 * k + i) for i in range(3)] + [0.1 * math.sin(0.3 * k + i) for i in range(3, 6)]
    torso = [0.5 * math.sin(0.2 * k)]
    base = [0.4 * math.sin(0.1 * k), 0.4 * math.sin(0.1 * k + 1), 0.0]
    gripper = [1.0 if math.sin(0.15 * k) > 0 else -1.0]
    mode = [1.0 if (k // 40) % 2 else -1.0]
    return arm + torso + base + gripper + mode


def time_robosuite_stack(env, actions):
    """robosuite's substep loop on the env as reset: Robot.control and physics per substep (median
    over policy steps), the whole loop's wall time, the end state."""
    robot = env.robots[0]
    model, data = env.sim.model._model, env.sim.data._data
    substeps = int(round(env.control_timestep / env.model_timestep))
    assert substeps == SUBSTEPS and env.lite_physics
    clock = time.perf_counter_ns
    control_ns, physics_ns = [], []
    start = clock()
    for row in actions:
        action = np.array(row)
        control_t = physics_t = 0
        for s in range(substeps):
            t0 = clock()
            mujoco.mj_step1(model, data)
            t1 = clock()
            robot.control(action, policy_step=(s == 0))
            t2 = clock()
            mujoco.mj_step2(model, data)
            t3 = clock()
            physics_t += (t1 - t0) + (t3 - t2)
            control_t += t2 - t1
        control_ns.append(control_t / substeps)
        physics_ns.append(physics_t / substeps)
    wall = (clock() - start) / 1e9
    return statistics.median(control_ns), statistics.median(physics_ns), wall, data.qpos.copy()


def time_replay(scene, config, actions, trace):
    start = time.perf_counter()
    subprocess.run(
        [MJCONTROL, "replay", "--model", scene, "--config", config, "--actions", actions,
         "--trace", trace, "--keyframe", KEYFRAME, "--force"],
        check=True, capture_output=True,
    )
    return time.perf_counter() - start


def write_actions(path, rows):
    with open(path, "w") as f:
        f.writelines(",".join(repr(x) for x in row) + "\n" for row in rows)


def last_trace_qpos(trace, n):
    with open(trace) as f:
        header = f.readline().rstrip("\n").split(",")
        last = None
        for last in f:
            pass
    row = dict(zip(header, last.rstrip("\n").split(",")))
    return np.array([float(row[f"qpos_{i}"]) for i in range(n)])


def pandaomron(policy_steps, repeats):
    import robosuite

    patch_robosuite_for_mujoco4()
    config = pandaomron_config()
    actions = [pandaomron_actions(k) for k in range(policy_steps)]
    substeps = policy_steps * SUBSTEPS
    rows = {k: [] for k in ("rs_start", "rs_control", "rs_physics", "rs_loop", "cli", "cli_start", "cli_steady",
                            "mj_controller", "mj_physics", "mj_loop", "mj_replay")}
    with tempfile.TemporaryDirectory() as tmp:
        scene = os.path.join(tmp, "pandaomron_lift.xml")
        actions_csv, one_csv = os.path.join(tmp, "actions.csv"), os.path.join(tmp, "one.csv")
        trace, example_trace = os.path.join(tmp, "trace.csv"), os.path.join(tmp, "example_trace.csv")
        start_qpos = None
        ours = {}
        for r in range(repeats):
            started = time.perf_counter()
            env = pandaomron_env()  # seeded: the same start every round
            rows["rs_start"].append(time.perf_counter() - started)
            if start_qpos is None:
                assert env.robots[0].action_dim == len(actions[0])
                write_scene(env, scene)
                start_qpos = env.sim.data.qpos.copy()
                write_actions(actions_csv, actions)
                write_actions(one_csv, actions[:1])
            assert np.array_equal(env.sim.data.qpos, start_qpos)
            control, physics, wall, rs_end = time_robosuite_stack(env, actions)
            rows["rs_control"].append(control)
            rows["rs_physics"].append(physics)
            rows["rs_loop"].append(wall / substeps * 1e9)
            one = statistics.median(time_replay(scene, config, one_csv, trace) for _ in range(3))
            whole = time_replay(scene, config, actions_csv, trace)
            rows["cli_start"].append(one)
            rows["cli"].append(whole)
            # Past the start: the whole run less a one-row run, over the substeps in between.
            rows["cli_steady"].append((whole - one) / (substeps - SUBSTEPS) * 1e9)
            ours = example("--model", scene, "--config", config, "--actions", actions_csv,
                           "--keyframe", KEYFRAME, "--trace", example_trace)
            rows["mj_controller"].append(ours["controller_ns_per_substep"])
            rows["mj_physics"].append(ours["physics_ns_per_substep"])
            rows["mj_loop"].append(ours["loop_ns_per_substep"])
            rows["mj_replay"].append(ours["replay_ns_per_substep"])
        trace_mb = os.path.getsize(trace) / 1e6
        mj_end = last_trace_qpos(trace, len(rs_end))
    med = {k: statistics.median(v) for k, v in rows.items()}
    us = lambda k: f"{med[k] / 1e3:.2f} us ({min(rows[k]) / 1e3:.2f}-{max(rows[k]) / 1e3:.2f})"
    print()
    print(f"PandaOmron in robosuite's Lift scene, robosuite's default_pandaomron.json (HYBRID_MOBILE_BASE: "
          f"OSC_POSE + GRIP, JOINT_POSITION torso, JOINT_VELOCITY base), one episode of {policy_steps} policy "
          f"steps x {SUBSTEPS} substeps; medians of {repeats} rounds (range); times per substep")
    print(f"robosuite {robosuite.__version__} (mujoco {mujoco.__version__}):")
    print(f"  Robot.control                                  {us('rs_control')}")
    print(f"  physics (mj_step1 + mj_step2)                  {us('rs_physics')}")
    print(f"  the loop (mj_step1, Robot.control, mj_step2)   {us('rs_loop')}")
    print("mjcontrol (MuJoCo 2.2.2):")
    print(f"  the controllers (set_goal, compute, clip, ctrl) {us('mj_controller')}")
    print(f"  physics (mj_step1 + mj_step2)                  {us('mj_physics')}")
    print(f"  ControlLoop::policy_step                       {us('mj_loop')}")
    print(f"  trace::run_traced (replay's work, trace written) {us('mj_replay')}")
    print(f"  mjcontrol replay past its start (CLI, whole run less a one-row run) {us('cli_steady')}")
    print(f"  parts alone: " + ", ".join(
        f"{k.removeprefix('part_').removesuffix('_ns_per_substep')} {v / 1e3:.3f} us"
        for k, v in ours.items() if k.startswith("part_"))
          + f"; set_goal {ours['set_goal_ns_per_policy_step'] / 1e3:.2f} us a policy step; heap allocations a "
          f"policy step: {ours['allocations_per_policy_step']:g} (last round)")
    print(f"controller time, robosuite / mjcontrol: {med['rs_control'] / med['mj_controller']:.0f}x "
          f"(budget: at least 100x)")
    print(f"robosuite's loop / mjcontrol replay, per substep: {med['rs_loop'] / med['cli_steady']:.1f}x (CLI), "
          f"{med['rs_loop'] / med['mj_replay']:.1f}x (run_traced) (budget: at least 3x)")
    replay = med["mj_replay"]
    share = lambda ns: f"{ns / 1e3:.2f} us ({ns / replay:.0%})"
    print(f"  of replay's {replay / 1e3:.2f} us: MuJoCo {share(med['mj_physics'])}, controllers "
          f"{share(med['mj_controller'])}, the rest of the loop {share(med['mj_loop'] - med['mj_physics'] - med['mj_controller'])}, "
          f"the trace ({trace_mb:.1f} MB) {share(replay - med['mj_loop'])}")
    whole, start, rs_start = med["cli"], med["cli_start"], med["rs_start"]
    rs_whole = rs_start + med["rs_loop"] * substeps / 1e9
    print(f"whole runs, starts included: mjcontrol replay {whole:.2f} s (of which starting, a one-row replay: "
          f"{start:.2f} s: the process, MuJoCo 2.2.2 compiling the MJCF and its meshes, the config); robosuite "
          f"{rs_whole:.2f} s (robosuite.make + reset {rs_start:.2f} s, the loop "
          f"{med['rs_loop'] * substeps / 1e9:.2f} s): {rs_whole / whole:.1f}x")
    arm = slice(4, 11)
    print(f"end state, robosuite (mujoco {mujoco.__version__}) vs mjcontrol (MuJoCo 2.2.2; the trace's last "
          f"row is one substep short): base x, y, yaw {np.round(rs_end[:3], 3)} vs {np.round(mj_end[:3], 3)}, "
          f"torso {rs_end[3]:.4f} vs {mj_end[3]:.4f}, arm joints at most "
          f"{np.max(np.abs(rs_end[arm] - mj_end[arm])):.3g} rad apart")


def gr1(policy_steps, repeats):
    """Section 3 of the module's docstring."""
    import robosuite_default_configs as rdc

    config = rdc.config_path("GR1", "default_gr1.json")
    rs_control, mj_controller, mj_physics = [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        raw, scene = os.path.join(tmp, "gr1.xml"), os.path.join(tmp, "gr1.adapted.xml")
        actions_csv, trace = os.path.join(tmp, "actions.csv"), os.path.join(tmp, "trace.csv")
        rows = None
        for _ in range(repeats):
            env = rdc.make("GR1", config)  # seeded: the same start every round
            if rows is None:
                write_scene(env, raw)
                subprocess.run([MJCONTROL, "adapt", raw, scene, "--force"], check=True, capture_output=True)
                rows = rdc.policy_actions(env, env.action_dim, steps=policy_steps)
                write_actions(actions_csv, rows)
            control, _, _, _ = time_robosuite_stack(env, rows)
            rs_control.append(control)
            ours = example("--model", scene, "--config", config, "--actions", actions_csv,
                           "--keyframe", KEYFRAME, "--trace", trace)
            mj_controller.append(ours["controller_ns_per_substep"])
            mj_physics.append(ours["physics_ns_per_substep"])
    med = lambda v: statistics.median(v)
    print()
    print(f"GR1 in robosuite's Lift scene, robosuite's default_gr1.json (WHOLE_BODY_IK), {policy_steps} policy "
          f"steps x {SUBSTEPS} substeps; medians of {repeats} rounds (range); times per substep")
    print(f"  robosuite Robot.control: {med(rs_control) / 1e3:.1f} us "
          f"({min(rs_control) / 1e3:.1f}-{max(rs_control) / 1e3:.1f})")
    print(f"  mjcontrol's controllers (loop less bare physics): {med(mj_controller) / 1e3:.2f} us "
          f"({min(mj_controller) / 1e3:.2f}-{max(mj_controller) / 1e3:.2f}); MuJoCo 2.2.2's physics "
          f"{med(mj_physics) / 1e3:.1f} us")
    print(f"controller time, robosuite / mjcontrol: {med(rs_control) / med(mj_controller):.0f}x "
          f"(budget: at least 50x)")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--policy-steps", type=int, default=800,
                        help="PandaOmron episode length (default 800: 40 s, 20,000 substeps)")
    parser.add_argument("--repeats", type=int, default=3, help="PandaOmron rounds (default 3)")
    parser.add_argument("--skip-arm7", action="store_true")
    parser.add_argument("--gr1", action="store_true", help="only GR1's whole-body IK stack (section 3)")
    args = parser.parse_args()
    if args.gr1:
        gr1(min(args.policy_steps, 200), args.repeats)
        return
    if not args.skip_arm7:
        arm7()
    pandaomron(args.policy_steps, args.repeats)


if __name__ == "__main__":
    main()

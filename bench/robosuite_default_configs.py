#!/usr/bin/env python3
"""robosuite's default controller configs, unchanged, on robosuite's own robots through mjcontrol.

For each robot: robosuite 1.5.2 builds its Lift scene; its MJCF (`env.model.get_xml()`, meshes
from the installed robosuite) is written to a temporary directory; `mjcontrol inspect --config`
resolves the default config robosuite itself loads for the robot (robots/default_<robot>.json, or
default/composite/basic.json) on it, and `mjcontrol replay` runs 20 policy steps. Prints one line
per robot: robosuite's action dimension, ours, the parts skipped, and how the replay went.

robosuite 1.5.2 does not build environments on mujoco 4.x as released: two in-memory fixes below
(joint addresses, the mj_fullM call), as in scripts/golden/. Not run by CI: run it through
bench/robosuite_default_configs.sh, which makes the virtual environment.
"""

import os
import re
import subprocess
import sys
import tempfile

import mujoco
import robosuite
from robosuite.utils import binding_utils as bu

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(REPO, "target", "release", "mjcontrol")
ROBOTS = ["Panda", "PandaOmron", "Tiago", "IIWA", "Jaco", "Kinova3", "UR5e", "XArm7"]


def _addr(self, name, field, free_n, ball_n):
    jid = self.joint_name2id(name)
    jt = int(self.jnt_type[jid])
    a = int(getattr(self, field)[jid])
    n = {int(mujoco.mjtJoint.mjJNT_FREE): free_n, int(mujoco.mjtJoint.mjJNT_BALL): ball_n}.get(jt, 1)
    return a if n == 1 else (a, a + n)


# mujoco 4.x: robosuite's joint type check fails for every joint, and mj_fullM changed arguments.
bu.MjModel.get_joint_qpos_addr = lambda self, name: _addr(self, name, "jnt_qposadr", 7, 4)
bu.MjModel.get_joint_qvel_addr = lambda self, name: _addr(self, name, "jnt_dofadr", 6, 3)
bu.MjData.qM = property(lambda self: self._data)
_full_m = mujoco.mj_fullM
mujoco.mj_fullM = lambda m, a, b: _full_m(m, b, a) if isinstance(b, mujoco.MjData) else _full_m(m, a, b)


def default_config(robot):
    base = os.path.join(os.path.dirname(robosuite.__file__), "controllers", "config")
    own = os.path.join(base, "robots", f"default_{robot.lower()}.json")
    return own if os.path.exists(own) else os.path.join(base, "default", "composite", "basic.json")


def run(*args):
    out = subprocess.run([BIN, *args], capture_output=True, text=True)
    return out.returncode, out.stdout, out.stderr.strip()


def main():
    tmp = tempfile.mkdtemp(prefix="mjcontrol-robots-")
    print(f"{'robot':<11} {'robosuite':>9} {'ours':>5}  result")
    for robot in ROBOTS:
        env = robosuite.make("Lift", robots=robot, has_renderer=False,
                             has_offscreen_renderer=False, use_camera_obs=False)
        model = os.path.join(tmp, f"{robot}.xml")
        with open(model, "w") as f:
            f.write(env.model.get_xml())
        config = default_config(robot)
        code, out, err = run("inspect", "--model", model, "--config", config)
        if code != 0:
            print(f"{robot:<11} {env.action_dim:>9} {'-':>5}  {err}")
            continue
        dim = int(re.search(r"(\d+) action entries", out).group(1))
        skipped = re.findall(r"^  (\S+)\s+skipped", out, re.M)
        actions = os.path.join(tmp, f"{robot}.csv")
        with open(actions, "w") as f:
            for k in range(20):
                row = [0.0] * dim
                row[0] = 0.3 if k < 10 else -0.3
                f.write(",".join(map(str, row)) + "\n")
        code, out, err = run("replay", "--model", model, "--config", config, "--actions", actions,
                             "--trace", os.path.join(tmp, f"{robot}.trace.csv"))
        said = out.strip().splitlines()[-1] if code == 0 else err
        note = f"skipped {', '.join(skipped)}; " if skipped else ""
        print(f"{robot:<11} {env.action_dim:>9} {dim:>5}  {note}{said}")
        env.close()


if __name__ == "__main__":
    sys.exit(main())

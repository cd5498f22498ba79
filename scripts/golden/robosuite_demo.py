#!/usr/bin/env python3
"""A small demo file in robosuite's own format, written by robosuite's own code.

robosuite 1.5.2's `DataCollectionWrapper` (robosuite/wrappers/data_collection_wrapper.py) records
two scripted episodes into its temporary directory (model.xml, state_*.npz), and robosuite's own
`gather_demonstrations_as_hdf5` (imported from robosuite/scripts/collect_human_demonstrations.py,
robosuite 1.5.2) gathers them into `demo.hdf5`, with the `env_info` JSON its `__main__` builds
(`{"env_name", "robots", "controller_configs"}`, the last read by robosuite's
`load_composite_controller_config`). The file is copied to tests/data/robosuite_demo.hdf5.

The environment is not one of robosuite's tasks: their scenes need robosuite's 44 MB of meshes
and textures (Lift with Panda alone), which a fresh clone does not have. It is the crate's
mesh-free `assets/mobile_manipulator_gripper.xml` (robosuite's naming: robot0_joint1..7,
gripper0_right_*, mobilebase0_*) as robosuite's `MjSim` loads it, driven the way robosuite's
`MujocoEnv.step` drives a robot with `lite_physics=True` (25 substeps of `step1`, `Robot.control`,
`step2`), reset as robosuite's `Robot.reset` resets with `initialization_noise=None` (the arm at
robosuite's Panda `init_qpos`, the gripper at its `init_qpos`; the controllers reset there), with
robosuite's own BASIC composite controller (OSC_POSE arm, GRIP gripper, from
robosuite's default_panda.json) in `FixedBaseRobot.control` order: the `StackRobot` of
`robosuite_stack.py` (the whole-stack golden data), reused. `DataCollectionWrapper` gets a small
env object with what it calls (sim, reset, step, reset_from_xml_string, `_check_success`, the
episode metadata); `_check_success` is always true (robosuite keeps successful demos only; the
scripted episode is the task). The wrapper's own reset trick runs as in robosuite: the model is
saved with `sim.model.get_xml()` (MuJoCo 3's `mj_saveLastXML`), recompiled from that text, and the
start state set from the flattened state, so `model_file` is exactly the scene the states came
from.

Why no initialization noise: robosuite's controllers skip the `update()` of their first
`set_goal` and `run_controller` after a reset (`Controller.new_update` is cleared by the update in
their constructor), so the first substep of a demo recorded with noise (robosuite's default) is
computed from the state of the deterministic reset (`init_qpos`), not from the first recorded
state; `mjcontrol replay --demo` does not reproduce that (the README says so).

robosuite_stack.py patches robosuite's `Controller.update` for mujoco 4.x on import; here, on
mujoco 3.3.7, robosuite's own `update` is put back after the import.

gather_demonstrations_as_hdf5 numbers the episodes in `os.listdir` order, so demo_1 may be either
episode; in tests/data/robosuite_demo.hdf5 demo_1 is the 30-step one.

Versions used for tests/data/robosuite_demo.hdf5: robosuite 1.5.2, mujoco (Python) 3.3.7,
h5py 3.16.0 (HDF5 2.0.0), numpy 1.26.4, Python 3.11. Not run by CI.

Usage:  python scripts/golden/robosuite_demo.py [--out FILE]
"""

import argparse
import json
import math
import os
import shutil
import sys
import tempfile

import mujoco
import numpy as np

import robosuite
import robosuite.controllers.parts.controller as controller_module
from robosuite.controllers.composite.composite_controller_factory import load_composite_controller_config
from robosuite.models.grippers import PandaGripper
from robosuite.models.robots import Panda
from robosuite.utils.binding_utils import MjSim
from robosuite.wrappers import DataCollectionWrapper

_robosuite_update = controller_module.Controller.update
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import robosuite_stack as stack  # noqa: E402

controller_module.Controller.update = _robosuite_update  # mujoco 3.3: robosuite's own

# collect_human_demonstrations.py calls it as a function of its own module.
from robosuite.scripts.collect_human_demonstrations import gather_demonstrations_as_hdf5  # noqa: E402

REPO = os.path.dirname(os.path.dirname(HERE))
MODEL_XML = os.path.join(REPO, "assets", "mobile_manipulator_gripper.xml")
CONFIG = os.path.join(REPO, "tests", "data", "robosuite_default_panda.json")
OUT = os.path.join(REPO, "tests", "data", "robosuite_demo.hdf5")
SUBSTEPS = 25  # control_freq 20 on a 0.002 s timestep
STEPS = (30, 24)  # policy steps of the two episodes
# robosuite's Panda robot model's init_qpos (robosuite/models/robots/manipulators/panda_robot.py)
PANDA_INIT_QPOS = Panda().init_qpos


class ScriptedScene:
    """What DataCollectionWrapper calls on an env, over robosuite's MjSim and composite."""

    def __init__(self, xml_text):
        self._ep_meta = {}
        self._load(xml_text)

    def _load(self, xml_text):
        self.sim = MjSim.from_xml_string(xml_text)
        self.robot = None

    def _reset_robot(self):
        """Robot.reset with initialization_noise=None: the arm at robosuite's Panda init_qpos,
        the gripper at its init_qpos, the rest (the base) at keyframe "home"; then the
        controllers reset there."""
        m, d = self.sim.model._model, self.sim.data._data
        mujoco.mj_resetDataKeyframe(m, d, mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home"))
        init_qpos = np.array(PANDA_INIT_QPOS)
        arm = stack.qpos_addr(m, [self.sim.model.joint_name2id(j) for j in stack.ARM_JOINTS])
        d.qpos[arm] = init_qpos
        grip = PandaGripper(idn="0_right")
        fingers = stack.qpos_addr(m, [self.sim.model.joint_name2id(j) for j in grip.joints])
        d.qpos[fingers] = grip.init_qpos
        mujoco.mj_forward(m, d)
        self.robot = stack.StackRobot(self.sim, CONFIG, "FixedBaseRobot")
        self.robot.reset()

    def reset(self):
        self._reset_robot()
        return {}

    def reset_from_xml_string(self, xml_text):
        # MujocoEnv.reset_from_xml_string: a deterministic reset on the new model
        self._load(xml_text)
        self._reset_robot()

    def step(self, action):
        # MujocoEnv.step with lite_physics=True
        action = np.array(action, dtype=np.float64)
        for s in range(SUBSTEPS):
            self.sim.step1()
            self.robot.control(action, policy_step=(s == 0))
            self.sim.step2()
        return {}, 0.0, False, {}

    def _check_success(self):
        return True

    def get_ep_meta(self):
        return dict(self._ep_meta)

    def set_ep_meta(self, meta):
        self._ep_meta = dict(meta)

    def unset_ep_meta(self):
        self._ep_meta = {}

    def close(self):
        pass


def action(episode, k):
    """OSC deltas a_i = A sin(w k + 1.3 i); the gripper closes, then opens."""
    scale, w = (0.6, 0.9) if episode == 0 else (0.4, 0.5)
    arm = [scale * math.sin(w * k + 1.3 * i + episode) for i in range(6)]
    grip = 1.0 if (k // 8) % 2 == 0 else -1.0
    return arm + [grip]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=OUT)
    args = parser.parse_args()
    with open(MODEL_XML) as f:
        xml_text = f.read()
    tmp = tempfile.mkdtemp(prefix="robosuite_demo_")
    try:
        env = DataCollectionWrapper(ScriptedScene(xml_text), os.path.join(tmp, "raw"))
        for episode, steps in enumerate(STEPS):
            env.reset()
            for k in range(steps):
                env.step(action(episode, k))
        env.close()  # flushes the last episode
        config = {
            "env_name": "ScriptedScene",
            "robots": ["Panda"],
            "controller_configs": load_composite_controller_config(controller=CONFIG),
        }
        out_dir = os.path.join(tmp, "out")
        os.makedirs(out_dir)
        gather_demonstrations_as_hdf5(os.path.join(tmp, "raw"), out_dir, json.dumps(config))
        shutil.copyfile(os.path.join(out_dir, "demo.hdf5"), args.out)
    finally:
        shutil.rmtree(tmp)
    print(f"wrote {args.out} ({os.path.getsize(args.out)} bytes), robosuite {robosuite.__version__}, "
          f"mujoco {mujoco.__version__}")


if __name__ == "__main__":
    main()

"""mjcontrol.robosuite.export, beside robosuite in one process (skipped
where robosuite is not installed; bench/python_vs_robosuite.sh runs it
with robosuite 1.5.2)."""

import json

import numpy as np
import pytest

robosuite = pytest.importorskip("robosuite")

import mjcontrol  # noqa: E402
import mjcontrol.robosuite  # noqa: E402


@pytest.fixture(scope="module")
def lift():
    env = robosuite.make("Lift", robots="Panda", has_renderer=False, has_offscreen_renderer=False,
                         use_camera_obs=False, control_freq=20)
    env.reset()
    yield env
    env.close()


def test_export_gives_a_scene_and_config_that_run(tmp_path, lift):
    model_path, config_path = mjcontrol.robosuite.export(lift, tmp_path)
    sim = mjcontrol.MjSim(model_path)
    sim.reset_to_keyframe("home")
    # The keyframe is robosuite's state after its reset, to the bit.
    assert sim.qpos.tolist() == [float(v) for v in lift.sim.data.qpos]
    config = json.loads(open(config_path).read())
    assert config["body_parts"]["right"]["type"] == "OSC_POSE"
    env = mjcontrol.VectorEnv(model_path, config_path, 2, keyframe="home", seed=0,
                              observations=["site_pos:gripper0_right_grip_site", "body_pos:cube_main"])
    obs, _ = env.reset(seed=0)
    np.testing.assert_allclose(obs[0, 3:], lift.sim.data.body("cube_main").xpos, atol=1e-12)
    assert env.single_action_space.shape == (7,)  # OSC_POSE 6 + the gripper
    for _ in range(3):
        obs, *_ = env.step(np.zeros((2, 7)))
    assert np.isfinite(obs).all()


def test_both_mujocos_work_in_one_process(lift):
    import mujoco

    assert mujoco.mj_version() != mjcontrol.MUJOCO_VERSION
    lift.step(np.zeros(7))  # robosuite steps on its MuJoCo
    sim = mjcontrol.MjSim(mjcontrol.asset("arm7.xml"))
    sim.step(10)  # and mjcontrol on 2.2.2
    assert sim.time > 0

"""Env: one environment as a gymnasium.Env."""

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import mjcontrol
from conftest import ARM, ARM_OSC


def make(**kw):
    kw.setdefault("observations", ["qpos", "qvel", "site_pos:flange"])
    return mjcontrol.Env(ARM, ARM_OSC, keyframe="home", **kw)


def test_passes_gymnasiums_checker():
    env = make(max_episode_steps=20, init_noise=0.02, render_mode="rgb_array")
    check_env(env, skip_render_check=False)


def test_api():
    env = make(max_episode_steps=3, reward_fn=lambda obs: (-obs[:, -1], obs[:, -1] < 0.0))
    with pytest.raises(mjcontrol.Error, match="reset"):
        env.step(np.zeros(6))
    obs, info = env.reset(seed=3)
    assert obs.shape == (17,) and info == {}
    for k in range(3):
        obs, reward, terminated, truncated, info = env.step(np.zeros(6))
        assert reward == -obs[-1] and terminated is False
    assert truncated is True
    again, _ = env.reset(seed=3)
    assert env.reset(seed=3)[0].tobytes() == again.tobytes()
    with pytest.raises(mjcontrol.ShapeError):
        env.step(np.zeros(5))
    env.step([0, 0, 0, 0, 0, 0])
    image = make(render_mode="rgb_array", render_size=(40, 30))
    image.reset(seed=0)
    assert image.render().shape == (30, 40, 3)
    env.close()
    with pytest.raises(mjcontrol.ClosedError):
        env.reset()


def test_a_failed_step_raises_and_reset_recovers():
    env = make()
    env.reset(seed=0)
    with pytest.raises(mjcontrol.Error, match="not a finite number"):
        env.step([np.nan, 0, 0, 0, 0, 0])
    with pytest.raises(mjcontrol.Error, match="reset"):
        env.step(np.zeros(6))
    env.reset(seed=0)
    env.step(np.zeros(6))

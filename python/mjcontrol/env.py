"""``Env``: one environment as a ``gymnasium.Env``."""

from __future__ import annotations

from typing import Any, Optional, Sequence, Tuple

import gymnasium
import numpy as np
from gymnasium import spaces

from . import _common
from ._core import ClosedError, Error


class Env(_common.BatchViews, gymnasium.Env):
    """One model driven by the control loop of one robosuite config, as a
    ``gymnasium.Env``: ``VectorEnv``'s options (see there) for a single
    environment, stepped on the calling thread, without autoreset (call
    ``reset`` when an episode ends, as Gymnasium's API asks).

    ``reward_fn`` is called with a one-row batch of observations
    (``1 × obs_dim``) and returns one-entry arrays, so one function serves
    ``Env`` and ``VectorEnv``. A failed step (a MuJoCo error, a diverged
    state, a NaN action) raises ``mjcontrol.Error``; ``reset`` recovers.
    """

    metadata = {"render_modes": ["rgb_array"]}

    def __init__(
        self,
        model: Any,
        config: Any,
        *,
        observations: Sequence[str] = _common.DEFAULT_OBSERVATIONS,
        keyframe: Optional[Any] = None,
        max_episode_steps: Optional[int] = None,
        seed: Optional[int] = None,
        reward_fn: Optional[_common.RewardFn] = None,
        init_noise: float = 0.0,
        control_freq: Optional[float] = None,
        render_mode: Optional[str] = None,
        render_size: Tuple[int, int] = (480, 360),
    ) -> None:
        self._core = _common.make_core(
            model,
            config,
            1,
            threads=1,
            observations=observations,
            keyframe=keyframe,
            seed=seed,
            init_noise=init_noise,
            control_freq=control_freq,
            render_mode=render_mode,
            max_episode_steps=max_episode_steps,
        )
        core = self._core
        self.render_mode = render_mode
        self.metadata = {**type(self).metadata, "render_fps": core.control_freq}
        self.render_size = render_size
        self.max_episode_steps = max_episode_steps
        self.reward_fn = reward_fn
        self.action_space = spaces.Box(core.action_low, core.action_high, dtype=np.float64)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(core.obs_dim,), dtype=np.float64)
        self._obs = np.zeros((1, core.obs_dim))
        self._obs_for_reward = self._obs.view()
        self._obs_for_reward.flags.writeable = False
        self._steps = 0
        self._needs_reset = True

    def get_state(self):
        """The simulation ``State``."""
        return self._core.get_state(0)

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        super().reset(seed=seed)
        self._check_open()
        failed = self._core.reset(self._obs, seed=None if seed is None else _common.as_seed(seed))
        if failed:
            raise Error(f"cannot reset: {failed[0][1]}")
        self._steps = 0
        self._needs_reset = False
        return self._obs[0].copy(), {}

    def step(self, action: Any):
        self._check_open()
        if self._needs_reset:
            raise Error("the episode has failed or not started: call reset() first")
        actions = _common.as_actions(_one_row(action), (1, self._core.action_dim))
        failed = self._core.step(actions, self._obs)
        if failed:
            self._needs_reset = True
            raise Error(failed[0][1])
        self._steps += 1
        rewards, terminated = _common.call_reward(self.reward_fn, self._obs_for_reward, 1)
        truncated = self.max_episode_steps is not None and self._steps >= self.max_episode_steps
        return self._obs[0].copy(), float(rewards[0]), bool(terminated[0]), bool(truncated), {}

    def render(self):
        self._check_open()
        if self.render_mode is None:
            return None
        width, height = self.render_size
        return self._core.render(0, width, height)

    def close(self) -> None:
        self._core.close()

    def _check_open(self) -> None:
        if self._core.closed:
            raise ClosedError("the Env is closed")


def _one_row(action: Any):
    """A single environment's action as the one row of a batch."""
    try:
        array = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError):
        return action  # as_actions says what is wrong with it
    return array.reshape(1, -1) if array.ndim == 1 else array

"""``VectorEnv``: a Gymnasium vector environment over the Rust batch."""

from __future__ import annotations

from typing import Any, Optional, Sequence, Tuple

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from gymnasium.vector import VectorEnv as _GymVectorEnv

from . import _common
from ._core import ClosedError, Error


class VectorEnv(_common.BatchViews, _GymVectorEnv):
    """``num_envs`` copies of one model, each driven by the control loop of
    one robosuite config, stepped in parallel on ``threads`` Rust threads
    with the GIL released.

    Args:
        model: an ``MjModel`` or the path of an MJCF file.
        config: a ``ControllerConfig``, the path of a robosuite JSON config
            (robosuite's files unchanged), or a dict of one.
        num_envs: how many environments.
        threads: threads stepping them, the calling one included (default:
            the machine's cores, at most ``num_envs``). Results do not
            depend on it.
        observations: the terms of an observation row, in order (see
            ``mjcontrol.observation_kinds()``): ``"qpos"``, ``"qvel"``,
            ``"ctrl"``, ``"joint_pos:NAME"``, ``"joint_vel:NAME"``,
            ``"site_pos:NAME"``, ``"site_quat:NAME"``, ``"body_pos:NAME"``,
            ``"body_quat:NAME"``, ``"sensor:NAME"``,
            ``"contact_force:BODY_A:BODY_B"``. Computed in Rust on the
            worker threads. Quaternions are ``w x y z``.
        keyframe: every episode starts from this keyframe (name or index);
            the model's defaults when None.
        max_episode_steps: episodes are truncated after this many steps.
        seed: the seed of the episodes' start noise; ``reset(seed=...)``
            replaces it. A random one when None.
        reward_fn: ``reward_fn(obs) -> (rewards, terminated)``, called once
            per step on the calling thread with the whole batch's
            observations (``num_envs × obs_dim``, read-only), returning one
            reward and one termination flag per environment. Rewards are 0
            and nothing terminates without it.
        init_noise: robosuite's uniform ``initialization_noise``: each
            episode adds noise uniform in ``[-init_noise, init_noise]`` to
            every hinge and slide joint of the start state, drawn from the
            episode's seed.
        control_freq: policy steps per second instead of the config's.
        raise_on_error: raise ``mjcontrol.Error`` when an environment fails
            (a MuJoCo error, a diverged or non-finite state, a NaN action)
            instead of reporting it in ``infos["error"]`` and resetting it.
        copy: return new arrays from ``step`` and ``reset`` (default). With
            ``False`` the same observation, reward, termination and
            truncation arrays are returned every call, overwritten by the
            next one; a step then makes only the tuple and the ``infos``
            dict it returns (and what ``reward_fn`` makes).
        render_mode: ``"rgb_array"`` to ``render()`` every environment.
        render_size: ``(width, height)`` of rendered images.

    Autoreset is Gymnasium's ``SAME_STEP``: when an episode ends, the step
    that ended it returns the next episode's first observation, with the
    ended one's last in ``infos["final_obs"]`` (mask ``infos["_final_obs"]``).
    A failed environment is truncated and reset in the same way, its error
    text in ``infos["error"]`` (mask ``infos["_error"]``).
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": ["rgb_array"]}

    def __init__(
        self,
        model: Any,
        config: Any,
        num_envs: int,
        *,
        threads: Optional[int] = None,
        observations: Sequence[str] = _common.DEFAULT_OBSERVATIONS,
        keyframe: Optional[Any] = None,
        max_episode_steps: Optional[int] = None,
        seed: Optional[int] = None,
        reward_fn: Optional[_common.RewardFn] = None,
        init_noise: float = 0.0,
        control_freq: Optional[float] = None,
        raise_on_error: bool = False,
        copy: bool = True,
        render_mode: Optional[str] = None,
        render_size: Tuple[int, int] = (480, 360),
    ) -> None:
        self._core = _common.make_core(
            model,
            config,
            num_envs,
            threads=threads,
            observations=observations,
            keyframe=keyframe,
            seed=seed,
            init_noise=init_noise,
            control_freq=control_freq,
            render_mode=render_mode,
            max_episode_steps=max_episode_steps,
        )
        core = self._core
        self.num_envs = core.num_envs
        self.render_mode = render_mode
        self.metadata = {**type(self).metadata, "render_fps": core.control_freq}
        self.render_size = render_size
        self.max_episode_steps = max_episode_steps
        self.reward_fn = reward_fn
        self.raise_on_error = raise_on_error
        self.copy = copy
        self.single_action_space = spaces.Box(core.action_low, core.action_high, dtype=np.float64)
        self.action_space = spaces.Box(
            np.tile(core.action_low, (self.num_envs, 1)),
            np.tile(core.action_high, (self.num_envs, 1)),
            dtype=np.float64,
        )
        self.single_observation_space = spaces.Box(
            -np.inf, np.inf, shape=(core.obs_dim,), dtype=np.float64
        )
        self.observation_space = spaces.Box(
            -np.inf, np.inf, shape=(self.num_envs, core.obs_dim), dtype=np.float64
        )
        self._obs = np.zeros((self.num_envs, core.obs_dim))
        self._obs_for_reward = self._obs.view()
        self._obs_for_reward.flags.writeable = False
        self._steps = np.zeros(self.num_envs, dtype=np.int64)
        self._rewards = np.zeros(self.num_envs)
        self._terminated = np.zeros(self.num_envs, dtype=bool)
        self._truncated = np.zeros(self.num_envs, dtype=bool)
        self._done = np.zeros(self.num_envs, dtype=bool)
        self._action_shape = (self.num_envs, core.action_dim)

    # --- what the batch is ---------------------------------------------------

    @property
    def threads(self) -> int:
        return self._core.threads

    def get_state(self, i: int):
        """Environment ``i``'s simulation ``State``."""
        return self._core.get_state(i)

    # --- Gymnasium ------------------------------------------------------------

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        """Starts a new episode in every environment; with ``seed``, the
        episodes a batch of that seed starts with, whatever ran before.
        Returns ``(obs, infos)``."""
        self._check_open()
        if seed is not None:
            self._np_random, self._np_random_seed = _seeded(seed)
        failed = self._core.reset(self._obs, seed=None if seed is None else _common.as_seed(seed))
        if failed:
            raise Error("cannot reset: " + "; ".join(f"environment {i}: {e}" for i, e in failed))
        self._steps[:] = 0
        return self._out(self._obs), {}

    def step(self, actions: Any):
        """One policy step of every environment, row ``i`` of ``actions``
        to environment ``i``. Returns ``(obs, rewards, terminations,
        truncations, infos)``."""
        self._check_open()
        actions = _common.as_actions(actions, self._action_shape)
        failed = self._core.step(actions, self._obs)
        self._steps += 1
        if self.reward_fn is None:
            rewards, terminated = self._rewards, self._terminated  # zeros, kept
        else:
            rewards, terminated = _common.call_reward(self.reward_fn, self._obs_for_reward, self.num_envs)
        truncated = self._truncated
        if self.max_episode_steps is None:
            truncated[:] = False
        else:
            np.greater_equal(self._steps, self.max_episode_steps, out=truncated)
        infos: dict = {}
        if failed:
            if self.raise_on_error:
                raise Error("; ".join(f"environment {i}: {e}" for i, e in failed))
            errors = np.full(self.num_envs, None, dtype=object)
            mask = np.zeros(self.num_envs, dtype=bool)
            for i, text in failed:
                errors[i], mask[i] = text, True
            rewards[mask], terminated[mask], truncated[mask] = 0.0, False, True
            infos["error"], infos["_error"] = errors, mask
        done = np.logical_or(terminated, truncated, out=self._done)
        if done.any():
            ended = np.flatnonzero(done)
            final_obs = np.full(self.num_envs, None, dtype=object)
            for i in ended:
                final_obs[i] = self._obs[i].copy()
            infos["final_obs"], infos["_final_obs"] = final_obs, done.copy()
            infos["final_info"], infos["_final_info"] = {}, done.copy()
            not_reset = self._core.reset_envs(ended.tolist(), self._obs)
            if not_reset:
                raise Error(
                    "cannot reset: " + "; ".join(f"environment {i}: {e}" for i, e in not_reset)
                )
            self._steps[ended] = 0
        if self.copy:
            return self._obs.copy(), rewards.copy(), terminated.copy(), truncated.copy(), infos
        if rewards is not self._rewards:
            self._rewards[:], self._terminated[:] = rewards, terminated
        return self._obs, self._rewards, self._terminated, truncated, infos

    def render(self):
        """With ``render_mode="rgb_array"``: one image per environment
        (``height × width × 3`` uint8), in a tuple."""
        self._check_open()
        if self.render_mode is None:
            return None
        width, height = self.render_size
        return tuple(self._core.render(i, width, height) for i in range(self.num_envs))

    def close_extras(self, **kwargs: Any) -> None:
        self._core.close()

    def _check_open(self) -> None:
        if self.closed or self._core.closed:
            raise ClosedError("the VectorEnv is closed")

    def _out(self, array: np.ndarray) -> np.ndarray:
        return array.copy() if self.copy else array

    def __repr__(self) -> str:
        return (
            f"mjcontrol.VectorEnv(num_envs={self.num_envs}, threads={self.threads}, "
            f"obs_dim={self._core.obs_dim}, action_dim={self._core.action_dim})"
        )


def _seeded(seed: int):
    from gymnasium.utils import seeding

    return seeding.np_random(seed)

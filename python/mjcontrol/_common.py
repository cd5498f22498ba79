"""What VectorEnv and Env share: reading their arguments into the core's
types, and checking what a reward function returns."""

from __future__ import annotations

import os
import secrets
from typing import Any, Callable, Optional, Sequence, Tuple

import numpy as np

from ._core import BatchCore, ControllerConfig, MjModel, ShapeError

#: ``reward_fn(obs) -> (rewards, terminated)``: ``obs`` is the whole batch's
#: observations (``num_envs × obs_dim``, read-only), the results one entry
#: per environment.
RewardFn = Callable[[np.ndarray], Tuple[Any, Any]]

DEFAULT_OBSERVATIONS: Tuple[str, ...] = ("qpos", "qvel")


def as_model(model: Any) -> MjModel:
    """An ``MjModel``, or the path of an MJCF file to load."""
    if isinstance(model, MjModel):
        return model
    if isinstance(model, (str, os.PathLike)):
        return MjModel.from_xml_path(os.fspath(model))
    raise TypeError(f"model is an MjModel or the path of an MJCF file, not {type(model).__name__}")


def as_config(config: Any) -> ControllerConfig:
    """A ``ControllerConfig``, the path of a robosuite JSON config, or the
    config as a dict."""
    if isinstance(config, ControllerConfig):
        return config
    if isinstance(config, dict):
        import json

        return ControllerConfig.from_json(json.dumps(config), "the config dict")
    if isinstance(config, (str, os.PathLike)):
        return ControllerConfig.from_path(os.fspath(config))
    raise TypeError(
        "config is a ControllerConfig, the path of a robosuite JSON config or a dict, "
        f"not {type(config).__name__}"
    )


def as_seed(seed: Optional[int]) -> int:
    """A 64-bit seed; a fresh random one for None (as Gymnasium does)."""
    if seed is None:
        return secrets.randbits(64)
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"seed is an int or None, not {type(seed).__name__}")
    if not 0 <= int(seed) < 2**64:
        raise ShapeError(f"seed is {seed}; it is an int in [0, 2**64)")
    return int(seed)


def as_actions(actions: Any, shape: Tuple[int, ...]) -> np.ndarray:
    """The actions as a C-contiguous float64 array of ``shape``."""
    try:
        array = np.ascontiguousarray(actions, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ShapeError(f"the actions are not an array of numbers: {e}") from None
    if array.shape != shape:
        raise ShapeError(f"the actions have shape {array.shape}, expected {shape}")
    return array


def call_reward(
    reward_fn: Optional[RewardFn], obs: np.ndarray, n: int
) -> Tuple[np.ndarray, np.ndarray]:
    """``reward_fn(obs)`` checked: float64 rewards and bool terminations, one
    per environment. Without a function: zeros and False."""
    if reward_fn is None:
        return np.zeros(n), np.zeros(n, dtype=bool)
    result = reward_fn(obs)
    try:
        rewards, terminated = result
    except (TypeError, ValueError):
        raise ShapeError(
            f"reward_fn returned {type(result).__name__}; it returns (rewards, terminated)"
        ) from None
    rewards = np.asarray(rewards, dtype=np.float64)
    terminated = np.asarray(terminated, dtype=bool)
    for name, value in (("rewards", rewards), ("terminated", terminated)):
        if value.shape != (n,):
            raise ShapeError(
                f"reward_fn's {name} have shape {value.shape}, expected ({n},): one per environment"
            )
    return rewards, terminated


def make_core(
    model: Any,
    config: Any,
    num_envs: int,
    *,
    threads: Optional[int],
    observations: Sequence[str],
    keyframe: Any,
    seed: Optional[int],
    init_noise: float,
    control_freq: Optional[float],
    render_mode: Optional[str],
    max_episode_steps: Optional[int],
) -> BatchCore:
    """The Rust batch under an Env or a VectorEnv, their options checked."""
    if render_mode not in (None, "rgb_array"):
        raise ValueError(f"render_mode is None or 'rgb_array', not {render_mode!r}")
    if max_episode_steps is not None and max_episode_steps < 1:
        raise ValueError(f"max_episode_steps is {max_episode_steps}; it is at least 1 (or None)")
    if isinstance(observations, str):
        raise TypeError('observations is a list of terms, e.g. ["qpos", "site_pos:NAME"]')
    for name, value in (("num_envs", num_envs), ("threads", threads)):
        if value is None and name == "threads":
            continue
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
            raise ShapeError(f"{name} is {value!r}; it is a whole number, at least 1")
    return BatchCore(
        as_model(model),
        as_config(config),
        num_envs,
        threads=threads,
        observations=list(observations),
        keyframe=keyframe,
        seed=as_seed(seed),
        init_noise=init_noise,
        control_freq=control_freq,
    )


class BatchViews:
    """What Env and VectorEnv say about their batch (``self._core``)."""

    _core: BatchCore

    @property
    def obs_names(self) -> list:
        """A name per observation column (``site_pos:ee[2]``)."""
        return self._core.obs_names

    @property
    def obs_slices(self) -> dict:
        """Each observation term's columns: ``{term: slice}``."""
        return {term: slice(start, stop) for term, start, stop in self._core.obs_terms}

    @property
    def action_names(self) -> list:
        """What each action entry means, ``"<part>: <label>"``."""
        return self._core.action_names

    @property
    def model(self) -> MjModel:
        """The ``MjModel`` the environments run."""
        return self._core.model

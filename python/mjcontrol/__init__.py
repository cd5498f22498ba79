"""mjcontrol: robosuite's control stack on MuJoCo 2.2.2, in Rust.

robosuite's controllers (joint velocity, position and torque, operational
space, the gripper, the mobile base, the BASIC and HYBRID_MOBILE_BASE
composites), read from robosuite's own JSON configs, driving the real MuJoCo
engine; many environments stepped on threads without the GIL.

The pieces:

- ``MjModel``, ``MjSim``, ``State``, ``Renderer``: a model, a simulator
  (MuJoCo's errors are exceptions, never an exit), snapshots, headless
  images.
- ``ControllerConfig``, ``ControlLoop``: a robosuite config and its policy
  step (``policy_step(sim, action)``).
- ``VectorEnv``, ``Env``: Gymnasium environments over the Rust batch, with
  observations declared by name (``observation_kinds()`` lists the forms).
- ``asset(name)``: the models and configs shipped inside the package.
- ``robosuite.export(env, dir)``: a live robosuite env as files for
  ``VectorEnv``.

Every error is a subclass of ``mjcontrol.Error``.

Arrays read from a sim (``sim.qpos``, a Jacobian) are read-only copies:
``sim.qpos[0] = 1`` raises instead of being lost; write with
``sim.qpos = values``.
"""

from __future__ import annotations

import os
from pathlib import Path

from ._core import (
    MUJOCO_VERSION,
    ClosedError,
    ConfigError,
    ControlLoop,
    ControllerConfig,
    Error,
    MjModel,
    MjSim,
    ModelMismatchError,
    MujocoError,
    NotFoundError,
    Renderer,
    ShapeError,
    State,
    adapt_xml,
    observation_kinds,
    write_png,
)
from .env import Env
from .vector import VectorEnv

__all__ = [
    "MUJOCO_VERSION",
    "ClosedError",
    "ConfigError",
    "ControlLoop",
    "ControllerConfig",
    "Env",
    "Error",
    "MjModel",
    "MjSim",
    "ModelMismatchError",
    "MujocoError",
    "NotFoundError",
    "Renderer",
    "ShapeError",
    "State",
    "VectorEnv",
    "adapt_xml",
    "asset",
    "observation_kinds",
    "write_png",
]

_ASSETS = Path(__file__).resolve().parent / "assets"


def asset(relative: str | os.PathLike[str]) -> str:
    """The path of a model or config shipped in the package.

    ``asset("arm7.xml")``, ``asset("configs/arm_osc.json")``: inside the
    installed package, whatever the current directory. A name that is not
    shipped raises ``NotFoundError`` listing the ones that are.
    """
    path = _ASSETS / relative
    if not path.is_file():
        shipped = sorted(
            str(p.relative_to(_ASSETS)) for p in _ASSETS.rglob("*") if p.is_file()
        )
        raise NotFoundError(
            f"no shipped asset {str(relative)!r}; the shipped ones are: {', '.join(shipped)}"
        )
    return str(path)

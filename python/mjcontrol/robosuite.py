"""From robosuite: a live robosuite environment as the two files
``VectorEnv`` takes.

    import robosuite, mjcontrol.robosuite
    env = robosuite.make("Lift", robots="Panda")
    env.reset()
    model, config = mjcontrol.robosuite.export(env, "lift/")
    venv = mjcontrol.VectorEnv(model, config, 16, keyframe="home")

robosuite runs on MuJoCo 3's own bindings; mjcontrol links MuJoCo 2.2.2.
Both load in one process (their libraries have different names); nothing
of robosuite's is imported until ``export`` is called.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Tuple

import xml.etree.ElementTree as ET

from ._core import ConfigError, MjModel, MjSim, adapt_xml


def export(env: Any, directory: str | os.PathLike[str]) -> Tuple[str, str]:
    """Writes ``directory/model.xml`` and ``directory/config.json`` from a
    robosuite env (after its ``reset()``), and returns their paths.

    ``model.xml`` is the scene of ``env.model.get_xml()`` as MuJoCo 2.2.2
    loads it (rewritten by the crate's adapter when it must be; the changes
    are listed in ``model.xml.changes.txt`` beside it), with a keyframe
    ``"home"`` holding the env's current ``qpos``, ``qvel``, ``act`` and
    mocap poses: robosuite sets its start pose at reset, so the XML alone
    carries none. ``config.json`` is the controller config of the env's
    first robot (``robot.composite_controller_config``).
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    xml = env.model.get_xml()
    data = env.sim.data
    adapted, changes = adapt_xml(xml)
    root = ET.fromstring(adapted)
    keyframes = root.find("keyframe")
    if keyframes is None:
        keyframes = ET.SubElement(root, "keyframe")
    for old in keyframes.findall("key"):
        if old.get("name") == "home":
            keyframes.remove(old)
    key = ET.SubElement(keyframes, "key", name="home", qpos=_numbers(data.qpos), qvel=_numbers(data.qvel))
    if len(data.act):
        key.set("act", _numbers(data.act))
    if len(data.mocap_pos):
        key.set("mpos", _numbers(data.mocap_pos.ravel()))
        key.set("mquat", _numbers(data.mocap_quat.ravel()))
    model_path = directory / "model.xml"
    model_path.write_text(ET.tostring(root, encoding="unicode"))
    (directory / "model.xml.changes.txt").write_text("".join(f"{c}\n" for c in changes))
    # The model must load here, and the keyframe be its state.
    sim = MjSim(MjModel.from_xml_path(str(model_path)))
    sim.reset_to_keyframe("home")
    robots = getattr(env, "robots", None)
    if not robots:
        raise ConfigError("the env has no robots (env.robots) to take a controller config from")
    config = getattr(robots[0], "composite_controller_config", None)
    if config is None:
        raise ConfigError("the env's first robot has no composite_controller_config")
    config_path = directory / "config.json"
    config_path.write_text(json.dumps(config, indent=4, default=_plain))
    return str(model_path), str(config_path)


def _numbers(values: Any) -> str:
    """Numbers as MJCF writes them, each to round-trip exactly."""
    return " ".join(repr(float(v)) for v in values)


def _plain(value: Any) -> Any:
    """numpy numbers and arrays in a robosuite config, as JSON."""
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"cannot write {type(value).__name__} into the config JSON")

"""Shared fixtures: the shipped models and configs, and the command."""

import os
from pathlib import Path

import pytest

import mjcontrol

ARM = mjcontrol.asset("arm7.xml")
TABLETOP = mjcontrol.asset("arm7_tabletop.xml")
ARM_JV = mjcontrol.asset("configs/arm.json")
ARM_OSC = mjcontrol.asset("configs/arm_osc.json")
MOBILE = mjcontrol.asset("mobile_manipulator.xml")
MOBILE_CONFIG = mjcontrol.asset("configs/mobile_manipulator.json")
REPO = Path(__file__).resolve().parents[2]


def mjcontrol_binary():
    """The command: the binary the README's test command builds
    (``cargo test --workspace --release``), or ``$MJCONTROL_BIN``."""
    path = Path(os.environ.get("MJCONTROL_BIN", REPO / "target" / "release" / "mjcontrol"))
    if not path.is_file():
        pytest.fail(f"no mjcontrol binary at {path}: run `cargo build --release` first, or set MJCONTROL_BIN")
    return str(path)


@pytest.fixture
def arm():
    sim = mjcontrol.MjSim(ARM)
    sim.reset_to_keyframe("home")
    sim.forward()
    return sim

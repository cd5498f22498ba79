"""Shared fixtures: the shipped models and configs."""

import pytest

import mjcontrol

ARM = mjcontrol.asset("arm7.xml")
TABLETOP = mjcontrol.asset("arm7_tabletop.xml")
ARM_JV = mjcontrol.asset("configs/arm.json")
ARM_OSC = mjcontrol.asset("configs/arm_osc.json")
MOBILE = mjcontrol.asset("mobile_manipulator.xml")
MOBILE_CONFIG = mjcontrol.asset("configs/mobile_manipulator.json")


@pytest.fixture
def arm():
    sim = mjcontrol.MjSim(ARM)
    sim.reset_to_keyframe("home")
    sim.forward()
    return sim

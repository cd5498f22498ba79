"""ControllerConfig and ControlLoop: robosuite's configs and policy step."""

import json
import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import mjcontrol
from conftest import ARM, ARM_JV, ARM_OSC, MOBILE, MOBILE_CONFIG

REPO = Path(__file__).resolve().parents[2]


def test_mobile_manipulator_stack(arm):
    sim = mjcontrol.MjSim(MOBILE)
    sim.reset_to_keyframe("home")
    sim.forward()
    control = mjcontrol.ControllerConfig.from_path(MOBILE_CONFIG).build_loop(sim)
    assert control.action_dim == 10
    assert control.substeps == 25 and control.control_freq == 20
    action = [0.2, 0, 0, 0, 0, 0, 0, 0.5, 0, 0]
    for _ in range(20):
        control.policy_step(sim, action)
    assert sim.time == pytest.approx(1.0, abs=1e-9)
    assert control.policy_steps == 20


def test_config_from_json_and_errors(arm):
    text = Path(ARM_JV).read_text()
    config = mjcontrol.ControllerConfig.from_json(text)
    assert config.part_names == ["right"]
    assert json.loads(config.to_json())["body_parts"]
    bad = json.loads(text)
    bad["body_parts"]["right"]["kp"] = "stiff"
    with pytest.raises(mjcontrol.ConfigError, match="kp"):
        mjcontrol.ControllerConfig.from_json(json.dumps(bad), "bad.json")
    bad["body_parts"]["right"]["type"] = "NO_SUCH_CONTROLLER"
    with pytest.raises(mjcontrol.ConfigError, match="JOINT_VELOCITY"):
        mjcontrol.ControllerConfig.from_json(json.dumps(bad))
    with pytest.raises(mjcontrol.Error):
        mjcontrol.ControllerConfig.from_path("/no/such/config.json")


def test_elements_a_config_cannot_drive_are_config_errors(arm):
    # Error::UnusableElement: the element and why, as a ConfigError.
    twice = json.dumps({"type": "JOINT_VELOCITY", "joints": ["joint2", "joint2"]})
    with pytest.raises(mjcontrol.ConfigError, match='joint "joint2": listed twice'):
        mjcontrol.ControllerConfig.from_json(twice).build_loop(arm)
    not_a_gripper = json.dumps({"type": "GRIP", "actuators": ["torq_j6", "torq_j7"]})
    with pytest.raises(mjcontrol.ConfigError, match="gripper_type"):
        mjcontrol.ControllerConfig.from_json(not_a_gripper).build_loop(arm)


def test_action_errors(arm):
    control = mjcontrol.ControllerConfig.from_path(ARM_OSC).build_loop(arm)
    assert control.action_low.tolist() == [-1.0] * 6
    with pytest.raises(mjcontrol.ShapeError, match="expected 6"):
        control.policy_step(arm, [0.0] * 5)
    with pytest.raises(mjcontrol.ShapeError):
        control.policy_step(arm, [np.nan] + [0.0] * 5)
    assert arm.time == 0.0  # refused before any substep


def test_a_loop_steps_only_its_own_model(arm):
    control = mjcontrol.ControllerConfig.from_path(ARM_JV).build_loop(arm)
    other = mjcontrol.MjSim(ARM)
    with pytest.raises(mjcontrol.ModelMismatchError):
        control.policy_step(other, [0.0] * 7)


def test_the_same_numbers_as_the_command_line(tmp_path, arm):
    """The Python loop and `mjcontrol replay` run one stack bit for bit."""
    binary = REPO / "target" / "release" / "mjcontrol"
    if not binary.exists():
        pytest.skip("target/release/mjcontrol is not built (cargo build --release)")
    rows = [[0.3 * math.sin(0.2 * k + i) for i in range(7)] for k in range(15)]
    actions = tmp_path / "actions.csv"
    actions.write_text("".join(",".join(repr(v) for v in row) + "\n" for row in rows))
    trace = tmp_path / "trace.csv"
    subprocess.run(
        [binary, "replay", "--model", ARM, "--config", ARM_JV, "--actions", actions,
         "--keyframe", "home", "--trace", trace],
        check=True, capture_output=True,
    )
    header, *lines = trace.read_text().splitlines()
    columns = header.split(",")
    qpos_cols = [i for i, c in enumerate(columns) if c.startswith("qpos_")]
    ctrl_cols = [i for i, c in enumerate(columns) if c.startswith("ctrl_")]
    # Row (k, 0) is policy step k's first substep: the state after k whole
    # policy steps, and the controls computed from it.
    starts = [[float(v) for v in line.split(",")] for line in lines if line.split(",")[1] == "0"]
    assert len(starts) == len(rows)
    control = mjcontrol.ControllerConfig.from_path(ARM_JV).build_loop(arm)
    for k, row in enumerate(rows):
        assert arm.qpos.tolist() == [starts[k][i] for i in qpos_cols]
        control.policy_step(arm, row)
    # data.ctrl keeps the last substep's controls.
    last = lines[-1].split(",")
    assert arm.ctrl.tolist() == [float(last[i]) for i in ctrl_cols]

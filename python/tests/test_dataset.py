"""robomimic datasets written by ``mjcontrol rollout --dataset``, read as
robomimic reads them: with h5py, its keys, shapes, dtypes and attributes,
``env_args`` parsed; and each demo's observations against the same
episode run through ``VectorEnv`` (one observation spec, two front ends).

The command is the binary the README's test command builds
(``cargo test --workspace --release``), or ``$MJCONTROL_BIN``.
"""

import json
import os
import subprocess
from pathlib import Path

import h5py
import numpy as np
import pytest

import mjcontrol
from conftest import ARM, ARM_JV, REPO, mjcontrol_binary

TERMS = ["qpos", "qvel", "robot0_eef_pos=site_pos:flange", "robot0_eef_quat=site_quat:flange"]
STEPS = [9, 14, 11]


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """A dataset of three episodes, and their actions."""
    root = tmp_path_factory.mktemp("dataset")
    (root / "actions").mkdir()
    rng = np.random.default_rng(3)
    actions = []
    for k, steps in enumerate(STEPS):
        a = np.round(rng.uniform(-0.5, 0.5, size=(steps, 7)), 3)
        np.savetxt(root / "actions" / f"ep{k}.csv", a, delimiter=",", fmt="%.3f")
        actions.append(a)
    out = subprocess.run(
        [mjcontrol_binary(), "rollout", "--model", ARM, "--config", ARM_JV, "--keyframe", "home",
         "--actions", str(root / "actions"), "--dataset", str(root / "arm.hdf5"),
         "--threads", "2", "--obs", *TERMS],
        capture_output=True, text=True,
    )
    assert out.returncode == 0, out.stderr
    return root / "arm.hdf5", actions


def test_the_layout_is_robomimics(written):
    path, actions = written
    sim = mjcontrol.MjSim(ARM)
    nq, nv = sim.model.nq, sim.model.nv
    keys = {"qpos", "qvel", "robot0_eef_pos", "robot0_eef_quat"}
    widths = {"qpos": nq, "qvel": nv, "robot0_eef_pos": 3, "robot0_eef_quat": 4}
    with h5py.File(path, "r") as f:
        assert list(f.keys()) == ["data"]
        data = f["data"]
        # robomimic's SequenceDataset: demos sorted by int(name[5:]).
        demos = sorted(data.keys(), key=lambda d: int(d[5:]))
        assert demos == ["demo_0", "demo_1", "demo_2"]
        assert isinstance(data.attrs["total"], np.integer)
        assert data.attrs["total"] == sum(STEPS)
        for k, name in enumerate(demos):
            demo = data[name]
            t = STEPS[k]
            assert demo.attrs["num_samples"] == t
            assert isinstance(demo.attrs["model_file"], str)
            assert demo.attrs["model_file"] == Path(ARM).read_text()
            assert set(demo.keys()) == {"actions", "states", "rewards", "dones", "obs", "next_obs"}
            assert demo["actions"].dtype == np.float64 and demo["actions"].shape == (t, 7)
            np.testing.assert_array_equal(demo["actions"][()], actions[k])
            assert demo["states"].dtype == np.float64 and demo["states"].shape == (t, 1 + nq + nv)
            assert demo["rewards"].dtype == np.float64 and demo["rewards"].shape == (t,)
            assert not demo["rewards"][()].any(), "no reward was given: zeros"
            assert demo["dones"].dtype == np.int64
            np.testing.assert_array_equal(demo["dones"][()], [0] * (t - 1) + [1])
            for group in ("obs", "next_obs"):
                assert set(demo[group].keys()) == keys
                for key in keys:
                    ds = demo[group][key]
                    assert ds.dtype == np.float64 and ds.shape == (t, widths[key]), (group, key)
            states = demo["states"][()]
            # The first state is the home keyframe at time 0; time moves
            # on by one policy step (1/20 s) a sample.
            sim.reset_to_keyframe("home")
            np.testing.assert_array_equal(states[0, 1:1 + nq], sim.qpos)
            np.testing.assert_allclose(np.diff(states[:, 0]), 0.05, atol=1e-12)
            np.testing.assert_array_equal(demo["obs/qpos"][()], states[:, 1:1 + nq])
            np.testing.assert_array_equal(demo["obs/qvel"][()], states[:, 1 + nq:])
            for key in keys:
                np.testing.assert_array_equal(demo["obs"][key][1:], demo["next_obs"][key][:-1])
            quat = demo["obs/robot0_eef_quat"][()]
            np.testing.assert_allclose(np.linalg.norm(quat, axis=1), 1.0, atol=1e-12)


def test_env_args_parse_as_robomimic_reads_them(written):
    path, _ = written
    with h5py.File(path, "r") as f:
        # robomimic's FileUtils.get_env_metadata_from_dataset.
        env_meta = json.loads(f["data"].attrs["env_args"])
    assert env_meta["env_name"] == "arm7"
    assert env_meta["type"] == 1
    kwargs = env_meta["env_kwargs"]
    assert kwargs["control_freq"] == 20.0
    config = kwargs["controller_configs"]
    assert config["type"] == "BASIC"
    assert config["body_parts"]["right"]["type"] == "JOINT_VELOCITY"
    # The config written is the one the rollout ran: it builds the same loop.
    written_config = mjcontrol.ControllerConfig.from_json(json.dumps(config), "env_args")
    assert json.loads(written_config.to_json()) == json.loads(
        mjcontrol.ControllerConfig.from_path(ARM_JV).to_json())
    extra = env_meta["mjcontrol"]
    assert extra["observations"] == [t.split("=")[-1] for t in TERMS]
    assert extra["start"] == 'keyframe "home"'
    assert extra["mujoco_version"] == "2.2.2"
    assert "zeros" in extra["rewards"]


def test_each_demo_is_the_episode_vectorenv_runs(written):
    path, actions = written
    terms = [t.split("=")[-1] for t in TERMS]
    env = mjcontrol.VectorEnv(ARM, ARM_JV, 1, observations=terms, keyframe="home", seed=0, threads=1)
    try:
        with h5py.File(path, "r") as f:
            for k, a in enumerate(actions):
                demo = f[f"data/demo_{k}"]
                rows = lambda group: np.concatenate(
                    [demo[group][t.split("=")[0]][()] for t in TERMS], axis=1)
                obs, _ = env.reset()
                np.testing.assert_array_equal(obs[0], rows("obs")[0])
                next_obs = rows("next_obs")
                for t in range(len(a)):
                    obs, *_ = env.step(a[t:t + 1])
                    np.testing.assert_array_equal(obs[0], next_obs[t], err_msg=f"demo_{k} step {t}")
    finally:
        env.close()

"""VectorEnv: Gymnasium's vector API over the Rust batch."""

import threading
import time

import gymnasium
import numpy as np
import pytest

import mjcontrol
from conftest import ARM, ARM_JV, ARM_OSC, TABLETOP


def make(n=4, **kw):
    kw.setdefault("observations", ["qpos", "qvel", "site_pos:flange"])
    kw.setdefault("keyframe", "home")
    kw.setdefault("seed", 7)
    return mjcontrol.VectorEnv(ARM, ARM_OSC, n, **kw)


def test_spaces_and_names():
    env = make(3)
    assert isinstance(env, gymnasium.vector.VectorEnv)
    assert env.num_envs == 3
    assert env.single_action_space.shape == (6,)
    assert env.action_space.shape == (3, 6)
    assert env.single_observation_space.shape == (17,)
    assert env.observation_space.shape == (3, 17)
    assert env.obs_names[14:] == ["site_pos:flange[0]", "site_pos:flange[1]", "site_pos:flange[2]"]
    assert env.obs_slices["site_pos:flange"] == slice(14, 17)
    assert env.action_names[0] == "right: x"
    assert env.metadata["autoreset_mode"] == gymnasium.vector.AutoresetMode.SAME_STEP
    obs, infos = env.reset()
    assert obs.shape == (3, 17) and obs.dtype == np.float64 and infos == {}
    assert env.observation_space.contains(obs)
    obs, rewards, terminated, truncated, infos = env.step(env.action_space.sample())
    assert rewards.shape == (3,) and terminated.dtype == bool and truncated.dtype == bool
    env.close()


def test_observations_are_the_sims_numbers():
    env = make(2, observations=["joint_pos:joint2", "qpos", "site_pos:flange", "site_quat:flange"])
    obs, _ = env.reset(seed=0)
    sim = mjcontrol.MjSim(ARM)
    sim.reset_to_keyframe("home")
    sim.forward()
    expected = np.r_[sim.qpos[1], sim.qpos, sim.site_pos("flange")]
    assert obs[0, :11].tolist() == expected.tolist()
    q = obs[0, 11:]
    assert np.linalg.norm(q) == pytest.approx(1.0) and q[0] >= 0
    # The quaternion is the site's rotation matrix, w x y z.
    w, x, y, z = q
    m = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    np.testing.assert_allclose(m, sim.site_mat("flange"), atol=1e-12)


def test_each_env_runs_what_a_lone_loop_runs():
    env = make(3, observations=["qpos"])
    env.reset(seed=1)
    actions = np.array([[0.1 * i, 0, -0.5, 0, 0, 0.2] for i in range(3)])
    for _ in range(5):
        obs, *_ = env.step(actions)
    sim = mjcontrol.MjSim(ARM)
    sim.reset_to_keyframe("home")
    sim.forward()
    control = mjcontrol.ControllerConfig.from_path(ARM_OSC).build_loop(sim)
    for _ in range(5):
        control.policy_step(sim, actions[2])
    assert obs[2].tolist() == sim.qpos.tolist()


def test_the_same_seed_gives_the_same_run_whatever_the_threads():
    runs = []
    for threads in (1, 2):
        env = make(5, threads=threads, init_noise=0.1)
        assert env.threads == threads
        obs, _ = env.reset(seed=123)
        trajectory = [obs]
        for k in range(4):
            obs, *_ = env.step(np.full((5, 6), 0.3 * (-1) ** k))
            trajectory.append(obs)
        runs.append(np.array(trajectory))
        env.close()
    assert runs[0].tobytes() == runs[1].tobytes()
    # The noise did act: the environments start apart.
    assert not np.allclose(runs[0][0, 0], runs[0][0, 1])


def test_reset_with_a_seed_repeats_whatever_ran_before():
    env = make(2, init_noise=0.05)
    first, _ = env.reset(seed=5)
    env.step(np.ones((2, 6)))
    env.reset()  # another episode, other noise
    other, _ = env.reset()
    assert not np.allclose(first, other)
    again, _ = env.reset(seed=5)
    assert again.tobytes() == first.tobytes()


def test_same_step_autoreset_at_the_time_limit():
    env = make(2, observations=["qpos"], max_episode_steps=3)
    start, _ = env.reset(seed=0)
    down = np.tile([0, 0, -1.0, 0, 0, 0], (2, 1))
    for _ in range(2):
        obs, _, _, truncated, infos = env.step(down)
        assert not truncated.any() and "final_obs" not in infos
    before = env.get_state(0).qpos  # the state the last step starts from
    obs, _, terminated, truncated, infos = env.step(down)
    assert truncated.all() and not terminated.any()
    assert infos["_final_obs"].all()
    assert not np.allclose(infos["final_obs"][0], before)  # it moved in that step
    assert obs.tobytes() == start.tobytes()  # the next episode's first observation
    obs, _, _, truncated, infos = env.step(down)
    assert not truncated.any()


def test_reward_fn_terminates_and_its_results_are_checked():
    calls = []

    def reward_fn(obs):
        calls.append(obs.shape)
        assert not obs.flags.writeable
        height = obs[:, 2]
        return -height, height < 0.45

    env = make(2, observations=["site_pos:flange"], reward_fn=reward_fn)
    env.reset(seed=0)
    down = np.tile([0, 0, -1.0, 0, 0, 0], (2, 1))
    ended = None
    for k in range(30):
        obs, rewards, terminated, truncated, infos = env.step(down)
        assert calls[-1] == (2, 3)
        if terminated.any():
            ended = infos
            break
        assert rewards.tolist() == (-obs[:, 2]).tolist()
    assert ended is not None and ended["final_obs"][0][2] < 0.45
    assert obs[0, 2] > 0.55  # reset to home

    env.reward_fn = lambda obs: (np.zeros(3), np.zeros(2, dtype=bool))
    with pytest.raises(mjcontrol.ShapeError, match="one per environment"):
        env.step(down)
    env.reward_fn = lambda obs: 1.0
    with pytest.raises(mjcontrol.ShapeError, match="rewards, terminated"):
        env.step(down)


def test_a_failed_env_is_reported_reset_and_the_others_step_on():
    env = make(3, observations=["qpos"])
    start, _ = env.reset(seed=0)
    actions = np.zeros((3, 6))
    actions[1, 0] = np.nan
    obs, rewards, terminated, truncated, infos = env.step(actions)
    assert infos["_error"].tolist() == [False, True, False]
    assert "not a finite number" in infos["error"][1]
    assert truncated.tolist() == [False, True, False]
    assert obs[1].tolist() == start[1].tolist()  # reset
    obs, *_ , infos = env.step(np.zeros((3, 6)))
    assert "error" not in infos

    strict = make(2, raise_on_error=True)
    strict.reset(seed=0)
    bad = np.zeros((2, 6))
    bad[0, 0] = np.inf
    with pytest.raises(mjcontrol.Error, match="environment 0"):
        strict.step(bad)


def test_bad_input_raises():
    env = make(2)
    env.reset(seed=0)
    with pytest.raises(mjcontrol.ShapeError, match=r"\(2, 6\)"):
        env.step(np.zeros((2, 5)))
    with pytest.raises(mjcontrol.ShapeError):
        env.step([["a"] * 6] * 2)
    env.step(np.zeros((2, 6), dtype=np.int32))  # other dtypes are converted
    env.step(np.zeros((6, 2)).T)  # so are non-contiguous arrays
    with pytest.raises(mjcontrol.ConfigError, match="site_pos:NAME"):
        make(2, observations=["site_position:flange"])
    with pytest.raises(mjcontrol.NotFoundError, match='"flange"'):
        make(2, observations=["site_pos:hand"])
    with pytest.raises(mjcontrol.ConfigError, match="twice"):
        make(2, observations=["qpos", "qpos"])
    with pytest.raises(mjcontrol.NotFoundError, match='"home"'):
        make(2, keyframe="away")
    for bad in (0, -3, 2.5, "4"):
        with pytest.raises(mjcontrol.ShapeError, match="num_envs"):
            make(bad)
    with pytest.raises(mjcontrol.ShapeError, match="threads"):
        make(2, threads=-1)
    with pytest.raises(TypeError):
        make(2, seed="seven")
    with pytest.raises(mjcontrol.ShapeError):
        make(2, init_noise=-1.0)


def test_a_closed_env_raises():
    env = make(2)
    env.reset(seed=0)
    env.close()
    with pytest.raises(mjcontrol.ClosedError):
        env.step(np.zeros((2, 6)))
    with pytest.raises(mjcontrol.ClosedError):
        env.reset()
    env.close()  # twice is fine


def test_copy_false_reuses_the_output_arrays_and_copy_true_never_aliases():
    env = make(2, copy=False)
    a, _ = env.reset(seed=0)
    b, r1, te1, tr1, _ = env.step(np.zeros((2, 6)))
    c, r2, te2, tr2, _ = env.step(np.ones((2, 6)))
    assert a is b is c and r1 is r2 and te1 is te2 and tr1 is tr2
    copying = make(2)
    first, _ = copying.reset(seed=0)
    kept = first.copy()
    second, rewards, *_ = copying.step(np.ones((2, 6)))
    assert first.tobytes() == kept.tobytes() and second is not first


def test_contact_force_between_a_block_and_the_table_is_its_weight():
    env = mjcontrol.VectorEnv(TABLETOP, ARM_JV, 2, keyframe="home", seed=0,
                              observations=["contact_force:block1:world", "contact_force:block1:link7"])
    env.reset(seed=0)
    for _ in range(20):  # 1 s: the blocks settle on the table
        obs, *_ = env.step(np.zeros((2, 7)))
    assert obs[0, 0] == pytest.approx(0.2 * 9.81, rel=1e-3)
    assert obs[0, 1] == 0.0


def test_the_gil_is_released_while_the_batch_steps():
    env = mjcontrol.VectorEnv(TABLETOP, ARM_JV, 32, threads=1, keyframe="home", seed=0,
                              observations=["qpos"])
    env.reset(seed=0)
    actions = np.zeros((32, 7))
    counter = [0]
    stop = threading.Event()

    def count():
        while not stop.is_set():
            counter[0] += 1

    worker = threading.Thread(target=count)
    worker.start()
    try:
        time.sleep(0.05)
        progress = []
        for _ in range(5):
            before = counter[0]
            started = time.perf_counter()
            env.step(actions)  # tens of milliseconds in Rust
            progress.append((counter[0] - before, time.perf_counter() - started))
    finally:
        stop.set()
        worker.join()
    # While the step ran, the other thread counted: thousands of
    # increments. A step holding the GIL would let it count at most a
    # handful (one switch interval, 5 ms, is longer than nothing but far
    # shorter than the step).
    assert all(seconds > 0.01 for _, seconds in progress)
    assert min(counts for counts, _ in progress) > 1000

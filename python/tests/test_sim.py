"""MjModel, MjSim, State and rendering against real MuJoCo physics."""

import pickle

import numpy as np
import pytest

import mjcontrol
from conftest import ARM, TABLETOP

BOX_ON_FLOOR = """<mujoco><worldbody>
  <geom name="floor" type="plane" size="1 1 0.1"/>
  <body name="box" pos="0 0 0.1"><freejoint/><geom name="box" type="box" size="0.1 0.1 0.1" mass="2"/></body>
</worldbody></mujoco>"""


def test_model_names_and_sizes():
    model = mjcontrol.MjModel.from_xml_path(ARM)
    assert (model.nq, model.nv, model.nu) == (7, 7, 7)
    assert model.joint_names == [f"joint{i}" for i in range(1, 8)]
    assert model.id("joint", "joint3") == 2
    assert model.name("actuator", 0) == model.actuator_names[0]
    assert model.keyframe_names == ["home"]
    assert len(model.digest) == 64
    assert mjcontrol.MjModel.from_xml_path(ARM).digest == model.digest
    assert mjcontrol.MUJOCO_VERSION == 222


def test_unknown_names_list_the_real_ones(arm):
    with pytest.raises(mjcontrol.NotFoundError, match='"flange"'):
        arm.site_pos("no_such_site")
    with pytest.raises(mjcontrol.NotFoundError, match="the kinds are"):
        arm.model.names("joints")
    with pytest.raises(mjcontrol.NotFoundError, match='"home"'):
        arm.reset_to_keyframe("away")
    assert issubclass(mjcontrol.NotFoundError, mjcontrol.Error)


def test_bad_models_raise_mujoco_errors():
    with pytest.raises(mjcontrol.MujocoError):
        mjcontrol.MjModel.from_xml_string("<mujoco><worldbody><body><geom type='nope'/></body></worldbody></mujoco>")
    with pytest.raises(mjcontrol.Error):
        mjcontrol.MjSim("/no/such/model.xml")
    with pytest.raises(TypeError):
        mjcontrol.MjSim(42)


def test_arrays_are_read_only_copies_and_setters_write(arm):
    qpos = arm.qpos
    with pytest.raises(ValueError):
        qpos[0] = 1.0  # a lost write would be silent; this one raises
    arm.qpos = np.arange(7.0)
    assert arm.qpos.tolist() == list(np.arange(7.0))
    arm.qvel = [1, 2, 3, 4, 5, 6, 7]  # ints and lists are taken
    assert arm.qvel[6] == 7.0
    with pytest.raises(mjcontrol.ShapeError, match="expected 7 values, got 3"):
        arm.qpos = [1.0, 2.0, 3.0]
    assert arm.qpos.tolist() == list(np.arange(7.0))  # nothing half-written
    with pytest.raises(mjcontrol.ShapeError):
        arm.ctrl = [np.nan] * 7
    with pytest.raises(mjcontrol.ShapeError):
        arm.qpos = "not numbers"


def test_time_and_steps(arm):
    dt = arm.model.timestep
    arm.step(10)
    assert arm.time == pytest.approx(10 * dt)
    arm.reset()
    assert arm.time == 0.0 and arm.qpos.tolist() == [0.0] * 7


def test_contact_force_of_a_resting_box_is_its_weight():
    sim = mjcontrol.MjSim.from_xml_string(BOX_ON_FLOOR)
    sim.step(500)
    contacts = sim.contacts()
    assert contacts
    up = sum(c["force"][0] * c["normal"][2] for c in contacts)
    assert up == pytest.approx(2 * 9.81, rel=1e-6)
    box = sim.model.id("body", "box")
    assert {c["body2"] for c in contacts} == {box}


def test_site_jacobian_matches_finite_differences(arm):
    jacp, jacr = arm.site_jacobian("flange")
    assert jacp.shape == (3, 7) and jacr.shape == (3, 7)
    q0, p0 = arm.qpos.copy(), arm.site_pos("flange")
    eps = 1e-6
    for j in range(7):
        q = q0.copy()
        q[j] += eps
        arm.qpos = q
        arm.forward()
        np.testing.assert_allclose((arm.site_pos("flange") - p0) / eps, jacp[:, j], atol=1e-5)
    bp, br = arm.body_jacobian("link7")
    assert bp.shape == (3, 7)


def test_velocities_are_the_jacobian_times_qvel(arm):
    arm.qvel = [0.1, -0.2, 0.3, 0.1, 0.2, -0.1, 0.4]
    arm.forward()
    jacp, jacr = arm.site_jacobian("flange")
    v = arm.site_velocity("flange")
    np.testing.assert_allclose(v[3:], jacp @ arm.qvel, atol=1e-12)
    np.testing.assert_allclose(v[:3], jacr @ arm.qvel, atol=1e-12)
    with pytest.raises(mjcontrol.NotFoundError, match="world"):
        arm.site_velocity("flange", frame="base")


def test_poses(arm):
    m = arm.site_mat("flange")
    np.testing.assert_allclose(m @ m.T, np.eye(3), atol=1e-12)
    q = arm.body_quat("link7")
    assert np.linalg.norm(q) == pytest.approx(1.0)


def test_sensors():
    sim = mjcontrol.MjSim(TABLETOP)
    sim.reset_to_keyframe("home")
    sim.qvel = np.r_[np.zeros(7), [0.5, -0.25, 0.0], np.zeros(3 + 18)]
    sim.forward()
    np.testing.assert_allclose(sim.sensor("block1_linvel"), [0.5, -0.25, 0.0], atol=1e-12)
    assert sim.sensordata.shape == (3,)


def test_state_restores_bit_for_bit_and_pickles(arm):
    arm.qvel = [0.3] * 7
    arm.step(20)
    state = arm.get_state()
    arm.step(50)
    after = arm.qpos
    arm.set_state(state)
    assert arm.time == state.time
    arm.step(50)
    assert arm.qpos.tobytes() == after.tobytes()
    again = pickle.loads(pickle.dumps(state))
    assert again == state
    assert mjcontrol.State.from_json(state.to_json()) == state
    other = mjcontrol.MjSim(TABLETOP)
    with pytest.raises(mjcontrol.ModelMismatchError):
        other.set_state(state)


def test_render_draws_the_arm(arm):
    image = arm.render(64, 48)
    assert image.shape == (48, 64, 3) and image.dtype == np.uint8
    assert image.std() > 5  # not one flat colour
    assert arm.render(64, 48).tobytes() == image.tobytes()  # the same state, the same image
    with pytest.raises(mjcontrol.NotFoundError):
        arm.render(64, 48, camera="no_camera")


def test_write_png(tmp_path, arm):
    path = tmp_path / "frame.png"
    mjcontrol.write_png(str(path), arm.render(32, 24))
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(mjcontrol.Error):
        mjcontrol.write_png(str(path), arm.render(32, 24))  # exists, no overwrite
    with pytest.raises(mjcontrol.ShapeError):
        mjcontrol.write_png(str(path), np.zeros((4, 4), dtype=np.uint8), overwrite=True)


def test_assets_resolve_inside_the_package():
    path = mjcontrol.asset("arm7.xml")
    assert "/mjcontrol/assets/" in path
    with pytest.raises(mjcontrol.NotFoundError, match="arm7.xml"):
        mjcontrol.asset("nope.xml")


def test_an_arena_sized_at_load_runs_the_same_physics():
    own = mjcontrol.MjModel.from_xml_path(TABLETOP)
    sized = mjcontrol.MjModel.from_xml_path(TABLETOP, arena="njmax=200,nconmax=50")
    assert sized.arena["njmax"] == 200 and sized.arena["nconmax"] == 50
    assert sized.arena["nstack"] == own.arena["nstack"]
    assert sized.digest == own.digest
    runs = []
    for model in (own, sized):
        sim = mjcontrol.MjSim(model)
        sim.reset_to_keyframe("home")
        sim.step(200)
        runs.append(sim.qpos.copy())
        used = sim.arena_used
        assert 0 < used["nconmax"] <= 50 and 0 < used["njmax"] <= 200
    assert runs[0].tobytes() == runs[1].tobytes()
    with pytest.raises(mjcontrol.Error, match="give model, fit, or sizes"):
        mjcontrol.MjModel.from_xml_path(TABLETOP, arena="big")
    with pytest.raises(mjcontrol.Error, match="warm-up"):
        mjcontrol.MjModel.from_xml_path(TABLETOP, arena="fit")


def test_a_model_of_newer_mujoco_names_the_package_s_adapter():
    xml = """<mujoco><asset>
        <mesh name="m" inertia="shell" vertex="0 0 0  0.1 0 0  0 0.1 0  0 0 0.1"/>
      </asset><worldbody><geom type="mesh" mesh="m"/></worldbody></mujoco>"""
    with pytest.raises(mjcontrol.MujocoError, match=r"mjcontrol\.adapt_xml rewrites it"):
        mjcontrol.MjModel.from_xml_string(xml)
    adapted, changes = mjcontrol.adapt_xml(xml)
    assert changes
    mjcontrol.MjModel.from_xml_string(adapted)

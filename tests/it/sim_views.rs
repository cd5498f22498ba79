//! MjSim's views for a user's own loop, against real MuJoCo physics: body
//! and site velocities and Jacobians, contacts and their forces, sensors,
//! applied forces, mocap bodies, kinematics refreshes, state snapshots and
//! every error path.

use mjcontrol::nalgebra::{Point3, UnitQuaternion, Vector3};
use mjcontrol::sim::{sys, MjSim, State, VelocityFrame};
use mjcontrol::{ElementKind, Error};

const G: f64 = 9.81;

/// A 1.5 kg ball (COM at its frame's origin, isotropic inertia) free in
/// space, a site 0.2 m off its centre, and a mocap target.
const BALL: &str = r#"<mujoco><option timestep="0.002"/>
  <worldbody>
    <body name="ball" pos="0 0 1"><freejoint name="ball_free"/>
      <geom name="ball_geom" type="sphere" size="0.1" mass="1.5"/>
      <site name="rim" pos="0.2 0 0"/></body>
    <body name="target" mocap="true" pos="1 0 0.5">
      <geom type="sphere" size="0.05" contype="0" conaffinity="0"/></body>
  </worldbody></mujoco>"#;

/// A 2 kg box on a plane with a site on its top face, a framepos and an
/// accelerometer sensor there; a second box falls onto it (rich contact
/// dynamics for the snapshots); a hinge arm with a motor and an actuator
/// of integrator dynamics (`act`); user data.
const SCENE: &str = r#"<mujoco><option timestep="0.002"/><size nuserdata="3"/>
  <worldbody>
    <geom name="floor" type="plane" size="2 2 0.1"/>
    <body name="box" pos="0 0 0.1"><freejoint/>
      <geom name="box_geom" type="box" size="0.1 0.1 0.1" mass="2"/>
      <site name="top" pos="0 0 0.1"/></body>
    <body name="dropped" pos="0.03 0.02 0.5" euler="10 20 30"><freejoint/>
      <geom name="dropped_geom" type="box" size="0.05 0.05 0.05" mass="0.5"/></body>
    <body name="arm" pos="1 0 0.5"><joint name="hinge" type="hinge" axis="0 1 0" damping="0.1"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" mass="1" contype="0" conaffinity="0"/>
      <body name="forearm" pos="0.3 0 0"><joint name="elbow" type="hinge" axis="0 0 1"/>
        <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.02" mass="0.5" contype="0" conaffinity="0"/>
        <site name="hand" pos="0.2 0 0"/></body></body>
  </worldbody>
  <actuator>
    <motor name="shoulder" joint="hinge"/>
    <general name="slow_elbow" joint="elbow" dyntype="integrator" gainprm="1"/>
  </actuator>
  <sensor>
    <framepos name="top_pos" objtype="site" objname="top"/>
    <accelerometer name="top_acc" site="top"/>
  </sensor></mujoco>"#;

use crate::support::TINY_STACK;

fn mat_vec(jac: &[f64], v: &[f64]) -> Vector3<f64> {
    let n = v.len();
    Vector3::from_fn(|r, _| (0..n).map(|c| jac[r * n + c] * v[c]).sum())
}

fn split(v: [f64; 6]) -> (Vector3<f64>, Vector3<f64>) {
    (
        Vector3::new(v[0], v[1], v[2]),
        Vector3::new(v[3], v[4], v[5]),
    )
}

fn close(a: &Vector3<f64>, b: &Vector3<f64>, tol: f64) -> bool {
    (a - b).amax() <= tol
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn a_falling_body_has_velocity_g_t_one_step_behind_until_refreshed() {
    let mut sim = MjSim::from_xml_str(BALL).unwrap();
    let ball = sim.model().body_id("ball").unwrap();
    for _ in 0..250 {
        sim.step().unwrap();
    }
    let t = sim.time();
    assert!((t - 0.5).abs() < 1e-12);
    assert!(
        (sim.qvel()[2] + G * t).abs() < 1e-9,
        "qvel {:?}",
        sim.qvel()
    );
    // qacc is gravity, on the free joint's linear z dof.
    let qacc = sim.qacc();
    assert!(
        (qacc[2] + G).abs() < 1e-9 && qacc[..2].iter().chain(&qacc[3..]).all(|a| a.abs() < 1e-9)
    );

    // After a step the views are of its start: one timestep behind.
    let (_, lin) = split(sim.body_velocity(ball, VelocityFrame::World).unwrap());
    let dt = sim.model().timestep();
    assert!((lin.z + G * (t - dt)).abs() < 1e-9, "{lin}");
    sim.refresh_kinematics().unwrap();
    let (ang, lin) = split(sim.body_velocity(ball, VelocityFrame::World).unwrap());
    assert!(close(&lin, &Vector3::new(0.0, 0.0, -G * t), 1e-9), "{lin}");
    assert_eq!(ang, Vector3::zeros());
}

#[test]
fn jacobians_times_qvel_are_mujocos_object_velocities() {
    // A spinning, falling ball, and a two-hinge arm in motion.
    let mut sim = MjSim::from_xml_str(BALL).unwrap();
    sim.qvel_mut()
        .copy_from_slice(&[0.3, -0.1, 0.5, 1.0, -2.0, 3.0]);
    for _ in 0..100 {
        sim.step().unwrap();
    }
    sim.forward().unwrap();
    let mut arm = MjSim::from_xml_str(SCENE).unwrap();
    let hinge = arm
        .model()
        .joint_dof_addr(arm.model().joint_id("hinge").unwrap())
        .unwrap();
    let elbow = arm
        .model()
        .joint_dof_addr(arm.model().joint_id("elbow").unwrap())
        .unwrap();
    arm.qvel_mut()[hinge] = 1.5;
    arm.qvel_mut()[elbow] = -2.5;
    arm.forward().unwrap();

    for (sim, body, site) in [(&sim, "ball", "rim"), (&arm, "forearm", "hand")] {
        let nv = sim.model().nv();
        let (mut jacp, mut jacr) = (vec![0.0; 3 * nv], vec![0.0; 3 * nv]);
        let b = sim.model().body_id(body).unwrap();
        let s = sim.model().site_id(site).unwrap();

        sim.body_jacobian(b, &mut jacp, &mut jacr).unwrap();
        let (ang, lin) = split(sim.body_velocity(b, VelocityFrame::World).unwrap());
        assert!(close(&mat_vec(&jacr, sim.qvel()), &ang, 1e-12), "{body}");
        assert!(close(&mat_vec(&jacp, sim.qvel()), &lin, 1e-12), "{body}");
        assert!(ang.norm() > 0.5, "{body} turns: {ang}");

        // In body axes: the world velocity rotated by R^T.
        let r = sim.body_xmat(b).unwrap();
        let (ang_local, lin_local) = split(sim.body_velocity(b, VelocityFrame::Local).unwrap());
        assert!(close(&ang_local, &(r.inverse() * ang), 1e-12), "{body}");
        assert!(close(&lin_local, &(r.inverse() * lin), 1e-12), "{body}");

        // A site on the body moves with v + w x r.
        sim.site_jacobian(s, &mut jacp, &mut jacr).unwrap();
        let (site_ang, site_lin) = split(sim.site_velocity(s, VelocityFrame::World).unwrap());
        assert!(
            close(&mat_vec(&jacp, sim.qvel()), &site_lin, 1e-12),
            "{site}"
        );
        assert!(
            close(&mat_vec(&jacr, sim.qvel()), &site_ang, 1e-12),
            "{site}"
        );
        let offset = sim.site_xpos(s).unwrap() - sim.body_xpos(b).unwrap();
        assert!(
            close(&site_lin, &(lin + ang.cross(&offset)), 1e-12),
            "{site}"
        );
        let rs = sim.site_xmat(s).unwrap();
        let (_, site_lin_local) = split(sim.site_velocity(s, VelocityFrame::Local).unwrap());
        assert!(close(&site_lin_local, &(rs.inverse() * site_lin), 1e-12));

        // The COM Jacobian: the velocity of the point at xipos, as MuJoCo
        // itself computes it (mj_objectVelocity of mjOBJ_BODY, through the
        // raw pointers).
        sim.body_com_jacobian(b, &mut jacp, &mut jacr).unwrap();
        let com_offset = sim.body_xipos(b).unwrap() - sim.body_xpos(b).unwrap();
        let com_lin = mat_vec(&jacp, sim.qvel());
        assert!(close(&com_lin, &(lin + ang.cross(&com_offset)), 1e-12));
        assert!(close(&mat_vec(&jacr, sim.qvel()), &ang, 1e-12));
    }
    let b = arm.model().body_id("forearm").unwrap();
    let mut mujoco = [0.0; 6];
    // SAFETY: valid pointers of a live sim; mj_objectVelocity with a
    // valid object type and id only reads the data and writes 6 values.
    unsafe {
        let (m, d) = arm.raw();
        sys::mj_objectVelocity(
            m,
            d,
            sys::mjOBJ_BODY as i32,
            b as i32,
            mujoco.as_mut_ptr(),
            0,
        );
        assert_eq!((*m).nv as usize, arm.model().nv());
    }
    let nv = arm.model().nv();
    let (mut jacp, mut jacr) = (vec![0.0; 3 * nv], vec![0.0; 3 * nv]);
    arm.body_com_jacobian(b, &mut jacp, &mut jacr).unwrap();
    let (_, lin) = split(mujoco);
    assert!(close(&mat_vec(&jacp, arm.qvel()), &lin, 1e-12));
    assert!(arm.body_xipos(b).unwrap() != arm.body_xpos(b).unwrap());
}

/// The box of SCENE after it settled (1 s).
fn settled_scene() -> MjSim {
    let mut sim = MjSim::from_xml_str(SCENE).unwrap();
    // The second box (joint 1) starts aside, out of the first one's way.
    let x = sim.model().joint_qpos_addr(1).unwrap();
    sim.qpos_mut()[x] = -1.0;
    for _ in 0..500 {
        sim.step().unwrap();
    }
    sim.forward().unwrap();
    sim
}

#[test]
fn a_box_at_rest_is_held_by_its_weight_and_its_accelerometer_reads_g() {
    let sim = settled_scene();
    let floor = sim.model().geom_id("floor").unwrap();
    let box_geom = sim.model().geom_id("box_geom").unwrap();
    let box_body = sim.model().body_id("box").unwrap();
    assert_eq!(sim.model().geom_body(box_geom).unwrap(), box_body);
    assert_eq!(sim.model().geom_body(floor).unwrap(), 0, "the world body");

    // What the floor exerts on the box, summed over the contacts, in world
    // coordinates: its weight, straight up.
    let mut total = Vector3::zeros();
    let mut on_the_box = 0;
    for contact in sim.contacts().unwrap() {
        if contact.geom2() != box_geom {
            continue;
        }
        on_the_box += 1;
        assert_eq!(contact.geom1(), floor);
        assert_eq!(
            contact.normal(),
            Vector3::z(),
            "from the floor towards the box"
        );
        assert_eq!(contact.frame().row(0).transpose(), contact.normal());
        assert!(
            contact.dist() < 0.0 && contact.dist() > -1e-3,
            "{contact:?}"
        );
        assert!(contact.pos().z.abs() < 1e-3, "{contact:?}");
        let f = contact.force();
        assert_eq!(contact.dim(), 3);
        assert!(f[0] > 0.0, "a normal force pushes apart: {f:?}");
        assert_eq!(&f[3..], &[0.0; 3]);
        total += contact.frame().transpose() * Vector3::new(f[0], f[1], f[2]);
    }
    assert_eq!(on_the_box, 4, "the box's four bottom corners");
    assert!(
        close(&total, &Vector3::new(0.0, 0.0, 2.0 * G), 1e-6),
        "{total}"
    );
    let n = sim.contacts().unwrap().len();
    assert_eq!(sim.contact(n - 1).unwrap().index(), n - 1);

    // A framepos sensor is the site's position; an accelerometer at rest
    // reads the opposite of gravity, in the site's (unrotated) axes.
    let top = sim.model().site_id("top").unwrap();
    let pos = sim
        .sensor_data(sim.model().sensor_id("top_pos").unwrap())
        .unwrap();
    assert_eq!(pos, sim.site_xpos(top).unwrap().coords.as_slice());
    assert!((pos[2] - 0.2).abs() < 1e-3, "{pos:?}");
    let acc = sim
        .sensor_data(sim.model().sensor_id("top_acc").unwrap())
        .unwrap();
    assert!(
        close(
            &Vector3::from_row_slice(acc),
            &Vector3::new(0.0, 0.0, G),
            1e-6
        ),
        "{acc:?}"
    );
    assert_eq!(sim.sensordata().len(), 6);
    assert_eq!(sim.model().sensor_span(1).unwrap(), 3..6);
}

#[test]
fn an_upward_force_of_m_g_holds_a_free_body_still() {
    // As an xfrc_applied at the COM, and as a qfrc_applied on the free
    // joint's z dof.
    for through_joint in [false, true] {
        let mut sim = MjSim::from_xml_str(BALL).unwrap();
        let ball = sim.model().body_id("ball").unwrap();
        if through_joint {
            sim.qfrc_applied_mut()[2] = 1.5 * G;
        } else {
            sim.set_xfrc_applied(ball, [0.0, 0.0, 1.5 * G, 0.0, 0.0, 0.0])
                .unwrap();
            assert_eq!(sim.xfrc_applied(ball).unwrap()[2], 1.5 * G);
        }
        for _ in 0..500 {
            sim.step().unwrap();
        }
        assert!(
            sim.qvel().iter().all(|v| v.abs() < 1e-12),
            "{:?}",
            sim.qvel()
        );
        assert!((sim.qpos()[2] - 1.0).abs() < 1e-12);
        assert!(sim.qacc().iter().all(|a| a.abs() < 1e-12));
    }
}

#[test]
fn a_mocap_body_moves_when_its_pose_is_written_and_forward_runs() {
    let mut sim = MjSim::from_xml_str(BALL).unwrap();
    let target = sim.model().body_id("target").unwrap();
    sim.forward().unwrap();
    assert_eq!(sim.mocap_pos(target).unwrap(), Point3::new(1.0, 0.0, 0.5));
    let pos = Point3::new(0.3, -0.2, 0.7);
    let quat = UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3);
    sim.set_mocap_pos(target, pos).unwrap();
    sim.set_mocap_quat(target, quat).unwrap();
    assert_eq!(sim.mocap_pos(target).unwrap(), pos);
    assert_eq!(sim.mocap_quat(target).unwrap(), quat);
    // Not yet moved: poses are computed by forward.
    assert_eq!(sim.body_xpos(target).unwrap(), Point3::new(1.0, 0.0, 0.5));
    sim.forward().unwrap();
    assert_eq!(sim.body_xpos(target).unwrap(), pos);
    assert!(sim.body_xquat(target).unwrap().angle_to(&quat) < 1e-12);
    let pose = sim.body_pose(target).unwrap();
    assert_eq!(pose.translation.vector, pos.coords);
}

#[test]
fn refresh_kinematics_gives_forwards_poses_and_velocities_bit_for_bit() {
    let mut sim = settled_scene();
    sim.qvel_mut()[0] = 0.5; // the box slides
    let arm_dof = sim
        .model()
        .joint_dof_addr(sim.model().joint_id("hinge").unwrap())
        .unwrap();
    sim.qvel_mut()[arm_dof] = 2.0;
    for _ in 0..20 {
        sim.step().unwrap();
    }
    let views = |sim: &MjSim| -> Vec<u64> {
        let mut out = Vec::new();
        let nv = sim.model().nv();
        let (mut jacp, mut jacr) = (vec![0.0; 3 * nv], vec![0.0; 3 * nv]);
        for b in 0..sim.model().nbody() {
            out.extend(bits(sim.body_xpos(b).unwrap().coords.as_slice()));
            out.extend(bits(sim.body_xquat(b).unwrap().coords.as_slice()));
            out.extend(bits(sim.body_xipos(b).unwrap().coords.as_slice()));
            out.extend(bits(&sim.body_velocity(b, VelocityFrame::Local).unwrap()));
            sim.body_com_jacobian(b, &mut jacp, &mut jacr).unwrap();
            out.extend(bits(&jacp));
            out.extend(bits(&jacr));
        }
        for s in 0..sim.model().nsite() {
            out.extend(bits(sim.site_xpos(s).unwrap().coords.as_slice()));
            out.extend(bits(&sim.site_velocity(s, VelocityFrame::World).unwrap()));
        }
        out
    };
    let stale = views(&sim);
    let state = sim.state();
    sim.refresh_kinematics().unwrap();
    let refreshed = views(&sim);
    sim.restore_state(&state).unwrap();
    assert_eq!(views(&sim), refreshed, "restoring leaves derived values");
    sim.forward().unwrap();
    assert_eq!(views(&sim), refreshed);
    assert_ne!(stale, refreshed, "the step's views were of its start");
}

#[test]
fn act_and_time_are_settable() {
    let mut sim = MjSim::from_xml_str(SCENE).unwrap();
    assert_eq!(sim.model().na(), 1);
    // An integrator actuator of gain 1: its force is its activation.
    sim.act_mut()[0] = 0.7;
    sim.forward().unwrap();
    let slow = sim.model().actuator_id("slow_elbow").unwrap();
    assert_eq!(sim.actuator_force()[slow], 0.7);
    sim.set_time(5.0).unwrap();
    sim.step().unwrap();
    assert_eq!(sim.time(), 5.0 + sim.model().timestep());
    for bad in [f64::NAN, f64::INFINITY] {
        assert!(matches!(
            sim.set_time(bad),
            Err(Error::NonFinite { ref what, .. }) if what == "time"
        ));
    }
    assert_eq!(sim.time(), 5.0 + sim.model().timestep());
}

/// Runs `steps` steps of SCENE with controls, forces and user data that
/// change every step; returns the qpos, qvel and act bits of each.
fn run_scene(sim: &mut MjSim, steps: usize) -> Vec<Vec<u64>> {
    let mut record = Vec::new();
    for _ in 0..steps {
        let k = (sim.time() / sim.model().timestep()).round();
        sim.set_ctrl(&[(k * 0.1).sin(), (k * 0.07).cos()]).unwrap();
        sim.step().unwrap();
        let mut row = bits(sim.qpos());
        row.extend(bits(sim.qvel()));
        row.extend(bits(sim.act()));
        record.push(row);
    }
    record
}

#[test]
fn a_restored_snapshot_replays_bit_for_bit() {
    let mut sim = MjSim::from_xml_str(SCENE).unwrap();
    let target = sim.model().body_id("box").unwrap();
    sim.set_xfrc_applied(target, [0.0, 3.0, 0.0, 0.0, 0.0, 0.1])
        .unwrap();
    let hinge = sim
        .model()
        .joint_dof_addr(sim.model().joint_id("hinge").unwrap())
        .unwrap();
    sim.qfrc_applied_mut()[hinge] = 0.2;
    run_scene(&mut sim, 150); // the dropped box lands on the other
    let ncon = sim.contacts().unwrap().len();
    assert!(ncon > 4, "boxes in contact: {ncon}");
    let saved = sim.state();
    assert_eq!(saved.qpos(), sim.qpos());
    assert_eq!(saved.time(), sim.time());
    assert_eq!(saved.model_digest(), sim.model().digest());
    let first = run_scene(&mut sim, 200);
    assert_ne!(bits(sim.qpos()), bits(saved.qpos()), "the sim moved on");

    // save_state into a snapshot (no allocation), then restore it.
    let mut reused = saved.clone();
    sim.save_state(&mut reused).unwrap();
    assert_eq!(reused, sim.state());
    sim.restore_state(&saved).unwrap();
    assert_eq!(sim.time(), saved.time());
    assert_eq!(sim.ctrl(), saved.ctrl());
    assert_eq!(sim.act(), saved.act());
    let second = run_scene(&mut sim, 200);
    assert!(first == second, "the replayed qpos, qvel, act differ");

    // A sim sharing the model takes the snapshot too, and replays the same.
    let mut other = MjSim::new(sim.model().clone()).unwrap();
    other.restore_state(&saved).unwrap();
    assert!(run_scene(&mut other, 200) == first);
}

#[test]
fn restoring_a_snapshot_makes_a_poisoned_sim_usable_again() {
    let mut sim = MjSim::from_xml_str(TINY_STACK).unwrap();
    let start = sim.state();
    let mut first = Vec::new();
    let failure = loop {
        match sim.step() {
            Ok(()) => first.push(bits(sim.qpos())),
            Err(e) => break e,
        }
    };
    assert!(matches!(failure, Error::Mujoco { .. }), "{failure:?}");
    assert!(sim.poisoned().is_some());
    assert!(matches!(sim.contacts(), Err(Error::Poisoned { .. })));
    sim.restore_state(&start).unwrap();
    assert_eq!(sim.poisoned(), None);
    // The same steps, the same failure at the same step.
    let mut second = Vec::new();
    while sim.step().is_ok() {
        second.push(bits(sim.qpos()));
    }
    assert!(
        first.len() > 100,
        "{} steps before the overflow",
        first.len()
    );
    assert_eq!(second.len(), first.len(), "steps before the overflow");
    assert!(first == second, "the replayed qpos differ");
}

#[test]
fn a_snapshot_of_another_model_is_refused_and_nothing_is_written() {
    let mut ball = MjSim::from_xml_str(BALL).unwrap();
    let mut scene = settled_scene();
    let ball_state = ball.state();
    let (qpos, time) = (scene.qpos().to_vec(), scene.time());
    let err = scene.restore_state(&ball_state).unwrap_err();
    assert!(
        matches!(&err, Error::SnapshotModel { snapshot, model, .. }
            if *snapshot == ball.model().digest().short() && *model == scene.model().digest().short()),
        "{err:?}"
    );
    assert_eq!((scene.qpos(), scene.time()), (&qpos[..], time));
    // The same text loaded twice is the same model (by content).
    let mut twin = MjSim::from_xml_str(BALL).unwrap();
    twin.restore_state(&ball_state).unwrap();
    let mut into: State = ball_state.clone();
    assert!(matches!(
        scene.save_state(&mut into),
        Err(Error::SnapshotModel { .. })
    ));
    assert_eq!(into, ball_state);
    ball.step().unwrap();
    ball.save_state(&mut into).unwrap();
    assert_eq!(into.time(), ball.model().timestep());
}

#[test]
fn bad_names_indexes_buffers_and_values_are_errors_that_change_nothing() {
    let mut sim = MjSim::from_xml_str(SCENE).unwrap();
    let err = sim.model().sensor_id("force").unwrap_err();
    assert!(matches!(
        &err,
        Error::NotFound { kind: ElementKind::Sensor, name, available }
            if name == "force" && available == &["top_pos", "top_acc"]
    ));
    assert_eq!(
        err.to_string(),
        "the model has no sensor named \"force\"; its sensors are: \"top_pos\", \"top_acc\""
    );
    let err = sim.model().geom_id("table").unwrap_err().to_string();
    assert_eq!(
        err,
        "the model has no geom named \"table\"; its geoms are: \"floor\", \"box_geom\", \"dropped_geom\""
    );
    assert_eq!(
        sim.sensor_data(2).unwrap_err().to_string(),
        "sensor index 2 is out of range: the model has 2 sensors"
    );
    assert!(matches!(
        sim.model().geom_body(7),
        Err(Error::IndexOutOfRange {
            kind: ElementKind::Geom,
            index: 7,
            count: 5
        })
    ));
    let nbody = sim.model().nbody();
    for result in [
        sim.body_velocity(nbody, VelocityFrame::World),
        sim.xfrc_applied(nbody),
    ] {
        assert!(matches!(
            result,
            Err(Error::IndexOutOfRange {
                kind: ElementKind::Body,
                ..
            })
        ));
    }
    assert!(matches!(
        sim.site_velocity(9, VelocityFrame::Local),
        Err(Error::IndexOutOfRange {
            kind: ElementKind::Site,
            index: 9,
            count: 2
        })
    ));

    // Jacobian buffers of the wrong length.
    let nv = sim.model().nv();
    let (mut good, mut short) = (vec![0.0; 3 * nv], vec![0.0; 3 * nv - 1]);
    let err = sim.body_com_jacobian(1, &mut short, &mut good).unwrap_err();
    assert_eq!(
        err.to_string(),
        format!(
            "jacp buffer: expected {} values, got {}",
            3 * nv,
            3 * nv - 1
        )
    );
    assert!(matches!(
        sim.body_com_jacobian(1, &mut good.clone(), &mut short),
        Err(Error::WrongLength { ref what, .. }) if what == "jacr buffer"
    ));

    // Not a mocap body: named, with the ones that are (none here).
    let box_body = sim.model().body_id("box").unwrap();
    let err = sim.set_mocap_pos(box_body, Point3::origin()).unwrap_err();
    assert_eq!(
        err.to_string(),
        "body \"box\": not a mocap body (<body mocap=\"true\">); the model's mocap bodies are: (none)"
    );
    let mut ball = MjSim::from_xml_str(BALL).unwrap();
    let err = ball.mocap_quat(1).unwrap_err().to_string();
    assert!(err.ends_with("mocap bodies are: \"target\""), "{err}");

    // Non-finite values write nothing.
    let target = ball.model().body_id("target").unwrap();
    let before = ball.mocap_pos(target).unwrap();
    let err = ball
        .set_mocap_pos(target, Point3::new(0.0, f64::NAN, 0.0))
        .unwrap_err();
    assert!(matches!(err, Error::NonFinite { index: 1, .. }), "{err:?}");
    assert_eq!(ball.mocap_pos(target).unwrap(), before);
    let err = ball
        .set_xfrc_applied(1, [1.0, 2.0, 3.0, f64::INFINITY, 0.0, 0.0])
        .unwrap_err();
    assert!(matches!(err, Error::NonFinite { index: 3, .. }), "{err:?}");
    assert_eq!(ball.xfrc_applied(1).unwrap(), [0.0; 6]);

    // A contact index at or beyond ncon.
    sim.forward().unwrap();
    let ncon = sim.contacts().unwrap().len();
    assert_eq!(
        sim.contact(ncon).unwrap_err().to_string(),
        format!("contact {ncon}: the last collision detection found {ncon} contacts (ncon)")
    );
}

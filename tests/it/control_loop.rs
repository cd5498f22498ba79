//! The policy-step loop of docs/behaviour.md section 6.

use crate::support::{arm_at_home, one_part, ARM_JOINTS};
use mjcontrol::controllers::{Controller, JointSet, JointVelocityConfig, JointVelocityController};
use mjcontrol::sim::MjSim;
use mjcontrol::{ControlLoop, Error, Result};

const PENDULUM: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/pendulum.xml");

/// A controller that records its calls and returns a fixed output.
struct Recorder {
    joints: JointSet,
    output: Vec<f64>,
    goals: Vec<(f64, Vec<f64>)>,
    runs: Vec<f64>,
    /// Fail (with an error) or panic on this run, counting from 0.
    fail_on_run: Option<usize>,
    panic_on_run: Option<usize>,
    /// The mass matrix (a guarded MuJoCo call) read on every run.
    mass: Option<Vec<f64>>,
}

impl Recorder {
    fn new(sim: &MjSim, joint: &str, output: f64) -> Self {
        Recorder {
            joints: JointSet::from_joint_names(sim, &[joint]).unwrap(),
            output: vec![output],
            goals: Vec::new(),
            runs: Vec::new(),
            fail_on_run: None,
            panic_on_run: None,
            mass: None,
        }
    }

    fn pendulum(sim: &MjSim, output: f64) -> Self {
        Self::new(sim, "hinge", output)
    }
}

impl Controller for Recorder {
    fn actuators(&self) -> &[usize] {
        self.joints.actuators()
    }
    fn control_dim(&self) -> usize {
        2
    }
    fn set_goal(&mut self, sim: &MjSim, action: &[f64]) -> Result<()> {
        self.goals.push((sim.time(), action.to_vec()));
        Ok(())
    }
    fn compute(&mut self, sim: &MjSim, ctrl: &mut [f64]) -> Result<()> {
        let run = self.runs.len();
        self.runs.push(sim.time());
        if self.fail_on_run == Some(run) {
            return Err(Error::Config {
                field: "recorder".to_owned(),
                reason: format!("told to fail on run {run}"),
            });
        }
        if self.panic_on_run == Some(run) {
            panic!("told to panic on run {run}");
        }
        if let Some(mass) = &mut self.mass {
            sim.full_mass_matrix(mass)?;
        }
        ctrl.copy_from_slice(&self.output);
        Ok(())
    }
    fn reset(&mut self, _: &MjSim) -> Result<()> {
        Ok(())
    }
    fn name(&self) -> &str {
        "RECORDER"
    }
    fn policy_freq(&self) -> Option<f64> {
        Some(20.0)
    }
}

/// A loop of the given parts.
fn build(sim: &MjSim, parts: Vec<(&str, Box<dyn Controller>)>) -> Result<ControlLoop> {
    let mut builder = ControlLoop::builder();
    for (name, c) in parts {
        builder = builder.boxed_part(name, c);
    }
    builder.build(sim)
}

#[test]
fn goals_once_per_policy_step_controls_every_substep_clipped() {
    let mut sim = MjSim::from_xml_path(PENDULUM).unwrap();
    let mut control = one_part(&sim, "p", Recorder::pendulum(&sim, 100.0));
    // floor((1 / 20) / 0.001) = 50
    assert_eq!(control.substeps(), 50);
    assert_eq!(control.action_dim(), 2);
    let mut seen = Vec::new();
    control
        .policy_step_observed(&mut sim, &[0.25, -0.5], |at, sim, _| {
            seen.push((at.substep, sim.ctrl()[0], sim.time()))
        })
        .unwrap();
    control.policy_step(&mut sim, &[1.0, 2.0]).unwrap();
    assert_eq!(control.policy_steps(), 2);
    // Observed after ctrl was written (clipped from 100 to the range's 20)
    // and before mj_step2 (time not yet advanced).
    assert_eq!(seen.len(), 50);
    for (i, &(substep, ctrl, time)) in seen.iter().enumerate() {
        assert_eq!(substep, i);
        assert_eq!(ctrl, 20.0);
        assert!((time - i as f64 * 0.001).abs() < 1e-12);
    }
    assert!((sim.time() - 0.1).abs() < 1e-12);
    let part = control.part("p").unwrap();
    assert_eq!(part.controller().name(), "RECORDER");
    assert!(control
        .part("arm")
        .unwrap_err()
        .to_string()
        .contains("\"arm\"; its parts are: \"p\""));
    // The concrete controller, back from the loop.
    let recorder = part.controller_as::<Recorder>().unwrap();
    assert_eq!(recorder.goals.len(), 2);
    assert_eq!(recorder.goals[1].1, vec![1.0, 2.0]);
    assert!((recorder.goals[1].0 - 0.05).abs() < 1e-12);
    assert_eq!(recorder.runs.len(), 100);
    assert!(part.controller_as::<JointVelocityController>().is_none());
}

#[test]
fn rates_that_are_not_a_whole_number_of_substeps_are_errors_naming_valid_ones() {
    let sim = arm_at_home();
    let arm = || JointVelocityController::new(&sim, &ARM_JOINTS, JointVelocityConfig::default());
    let at = |hz: f64| {
        ControlLoop::builder()
            .part("right", arm().unwrap())
            .control_freq(hz)
            .build(&sim)
    };
    // (1/30) / 0.002 = 16.67: robosuite floors it to 16 silently.
    let msg = at(30.0).unwrap_err().to_string();
    assert!(
        msg.contains("31.25 Hz (16 steps)") && msg.contains("29.41176470588235 Hz (17 steps)"),
        "{msg}"
    );
    // 25 and 50 substeps, exactly as robosuite computes them in f64.
    assert_eq!(at(20.0).unwrap().substeps(), 25);
    assert_eq!(at(10.0).unwrap().substeps(), 50);
    // Too slow to count (an earlier version overflowed): an error, at once.
    let msg = at(1e-9).unwrap_err().to_string();
    assert!(msg.contains("more than 1000000"), "{msg}");
    // Huge and tiny rates print as numbers a reader can take in.
    let msg = at(1e-300).unwrap_err().to_string();
    assert!(
        msg.starts_with("cannot build the control loop: 1e-300 Hz makes"),
        "{msg}"
    );
    let msg = at(1e300).unwrap_err().to_string();
    assert!(
        msg.contains("1e300 Hz is faster than the physics (500 Hz)"),
        "{msg}"
    );
    assert!(msg.len() < 150, "{msg}");
    for bad in [0.0, -20.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(at(bad), Err(Error::InvalidLoop { .. })), "{bad}");
    }
}

#[test]
fn a_model_without_a_positive_timestep_is_refused_when_the_loop_is_built() {
    let xml = std::fs::read_to_string(PENDULUM)
        .unwrap()
        .replace("timestep=\"0.001\"", "timestep=\"0\"");
    assert!(xml.contains("timestep=\"0\""));
    let sim = MjSim::from_xml_str(&xml).unwrap();
    let msg = ControlLoop::builder()
        .part("p", Recorder::pendulum(&sim, 0.0))
        .build(&sim)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("timestep is 0"), "{msg}");
}

#[test]
fn bad_actions_run_nothing() {
    let mut sim = arm_at_home();
    let arm =
        JointVelocityController::new(&sim, &ARM_JOINTS, JointVelocityConfig::default()).unwrap();
    let mut control = ControlLoop::builder()
        .part("right", arm)
        .build(&sim)
        .unwrap();
    let qpos = sim.qpos().to_vec();
    assert!(matches!(
        control.policy_step(&mut sim, &[0.0; 6]),
        Err(Error::WrongLength {
            expected: 7,
            got: 6,
            ..
        })
    ));
    let mut action = [0.0; 7];
    action[6] = f64::NAN;
    assert!(matches!(
        control.policy_step(&mut sim, &action),
        Err(Error::NonFinite { index: 6, .. })
    ));
    assert_eq!(sim.time(), 0.0);
    assert_eq!(sim.qpos(), &qpos[..]);
    assert_eq!(control.policy_steps(), 0);
}

#[test]
fn actuators_of_no_part_keep_their_ctrl() {
    let mut sim = arm_at_home();
    let arm = JointVelocityController::new(&sim, &ARM_JOINTS[..6], JointVelocityConfig::default())
        .unwrap();
    let mut control = ControlLoop::builder()
        .part("right", arm)
        .build(&sim)
        .unwrap();
    sim.ctrl_mut()[6] = 1.25;
    for _ in 0..3 {
        control.policy_step(&mut sim, &[0.1; 6]).unwrap();
    }
    assert_eq!(sim.ctrl()[6], 1.25);
    assert!(sim.ctrl()[..6].iter().all(|c| *c != 0.0));
}

#[test]
fn rk4_models_are_rejected() {
    // The robot file itself (arm7.xml includes it, which a model read from
    // a string cannot).
    let robot = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/arm7_robot.xml");
    let xml = std::fs::read_to_string(robot)
        .unwrap()
        .replace("integrator=\"Euler\"", "integrator=\"RK4\"");
    assert!(xml.contains("RK4"));
    let sim = MjSim::from_xml_str(&xml).unwrap();
    let arm =
        JointVelocityController::new(&sim, &ARM_JOINTS, JointVelocityConfig::default()).unwrap();
    let err = ControlLoop::builder()
        .part("right", arm)
        .build(&sim)
        .unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("RK4") && msg.contains("mj_step1"), "{msg}");
}

#[test]
fn invalid_loops_are_errors() {
    let sim = arm_at_home();
    let arm = || {
        Box::new(
            JointVelocityController::new(&sim, &ARM_JOINTS, JointVelocityConfig::default())
                .unwrap(),
        ) as Box<dyn Controller>
    };
    let msg = build(&sim, vec![("a", arm()), ("b", arm())])
        .unwrap_err()
        .to_string();
    assert!(msg.contains("both drive actuator \"torq_j1\""), "{msg}");
    let msg = build(&sim, vec![("a", arm()), ("a", arm())])
        .unwrap_err()
        .to_string();
    assert!(msg.contains("\"a\" is listed twice"), "{msg}");
    let msg = ControlLoop::builder()
        .boxed_part("a", arm())
        .control_freq(1000.0)
        .build(&sim)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("faster than the physics"), "{msg}");
    assert!(matches!(
        build(&sim, vec![]),
        Err(Error::InvalidLoop { .. })
    ));
    let slow = JointVelocityController::new(
        &sim,
        &ARM_JOINTS[..3],
        JointVelocityConfig {
            policy_freq: 10.0,
            ..Default::default()
        },
    )
    .unwrap();
    let fast = JointVelocityController::new(&sim, &ARM_JOINTS[3..], JointVelocityConfig::default())
        .unwrap();
    let msg = build(&sim, vec![("a", Box::new(slow)), ("b", Box::new(fast))])
        .unwrap_err()
        .to_string();
    assert!(msg.contains("policy_freq"), "{msg}");
}

#[test]
fn a_mujoco_error_mid_step_comes_back_as_an_error() {
    // Too small a stack: MuJoCo fails inside mj_step1/mj_step2 once the
    // contact between the boxes is found; the loop returns it.
    let xml = r#"<mujoco><size nstack="200"/><option timestep="0.002"/>
      <worldbody><geom type="plane" size="5 5 0.1"/>
        <body pos="0 0 0.5"><joint name="drop" type="slide" axis="0 0 1"/><geom type="box" size="0.1 0.1 0.1"/></body>
        <body pos="0.05 0 1.0"><freejoint/><geom type="box" size="0.1 0.1 0.1"/></body>
      </worldbody>
      <actuator><motor name="lift" joint="drop" ctrllimited="true" ctrlrange="-1 1"/></actuator></mujoco>"#;
    let mut sim = MjSim::from_xml_str(xml).unwrap();
    let c = JointVelocityController::new(&sim, &["drop"], JointVelocityConfig::default()).unwrap();
    let mut control = ControlLoop::builder().part("lift", c).build(&sim).unwrap();
    let err = (0..100).find_map(|_| control.policy_step(&mut sim, &[0.0]).err());
    assert!(
        matches!(&err, Some(Error::Mujoco { message, .. }) if message.contains("Stack overflow")),
        "{err:?}"
    );
    assert!(matches!(
        control.policy_step(&mut sim, &[0.0]),
        Err(Error::Poisoned { .. })
    ));
}

#[test]
fn a_controller_error_stops_the_step_before_that_substeps_physics() {
    let mut sim = MjSim::from_xml_path(PENDULUM).unwrap();
    let mut recorder = Recorder::pendulum(&sim, 1.0);
    recorder.fail_on_run = Some(7);
    let mut control = ControlLoop::builder()
        .part("p", recorder)
        .build(&sim)
        .unwrap();
    let err = control.policy_step(&mut sim, &[0.0, 0.0]).unwrap_err();
    assert!(
        matches!(&err, Error::InPart { part, .. } if part == "p"),
        "{err:?}"
    );
    assert!(err.chain().contains("told to fail on run 7"), "{err}");
    // Substeps 0..6 ran whole (mj_step2 advances time); substep 7 stopped
    // between mj_step1 and mj_step2.
    assert!((sim.time() - 7.0 * 0.001).abs() < 1e-12, "{}", sim.time());
    assert_eq!(sim.poisoned(), None, "a controller's error does not poison");
    control.policy_step(&mut sim, &[0.0, 0.0]).unwrap();
}

#[test]
fn a_panicking_controller_panics_the_caller_and_leaves_the_sim_usable() {
    let mut sim = MjSim::from_xml_path(PENDULUM).unwrap();
    let mut recorder = Recorder::pendulum(&sim, 1.0);
    recorder.panic_on_run = Some(3);
    let mut control = ControlLoop::builder()
        .part("p", recorder)
        .build(&sim)
        .unwrap();
    // The panic unwinds through the loop (no C frame is in between).
    let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        control.policy_step(&mut sim, &[0.0, 0.0])
    }));
    let payload = caught.unwrap_err();
    let message = payload
        .downcast_ref::<String>()
        .cloned()
        .unwrap_or_default();
    assert_eq!(message, "told to panic on run 3");
    assert!((sim.time() - 3.0 * 0.001).abs() < 1e-12, "{}", sim.time());
    sim.step().unwrap();
}

/// A box sunk 1 cm into the floor touches it at 4 points; `size` is the
/// model's `<size>` element.
fn sunk_box(size: &str) -> String {
    format!(
        r#"<mujoco>{size}<option timestep="0.002"/>
      <worldbody><geom type="plane" size="5 5 0.1"/>
        <body pos="0 0 0.09"><joint name="slide" type="slide" axis="1 0 0"/>
          <geom type="box" size="0.1 0.1 0.1"/></body>
      </worldbody>
      <actuator><motor name="push" joint="slide" ctrllimited="true" ctrlrange="-1 1"/></actuator>
    </mujoco>"#
    )
}

#[test]
fn dropped_contacts_or_constraints_stop_the_policy_step() {
    // 4 contacts, room for 1; then 4 contacts of 4 pyramid rows each (the
    // floor's condim 3), room for 2 rows.
    for (size, attribute) in [
        (r#"<size nconmax="1"/>"#, "nconmax"),
        (r#"<size nconmax="10" njmax="2"/>"#, "njmax"),
    ] {
        let mut sim = MjSim::from_xml_str(&sunk_box(size)).unwrap();
        let recorder = Recorder::new(&sim, "slide", 0.5);
        let mut control = ControlLoop::builder()
            .part("box", recorder)
            .build(&sim)
            .unwrap();
        let mut runs = 0;
        let error = control
            .policy_step_observed(&mut sim, &[0.0, 0.0], |_, _, _| runs += 1)
            .unwrap_err();
        match &error {
            Error::DroppedPhysics {
                attribute: a,
                time,
                warning,
            } => {
                assert_eq!(*a, attribute);
                assert_eq!(*time, 0.0, "the first mj_step1 drops");
                assert!(warning.contains(attribute), "{warning}");
            }
            other => panic!("expected DroppedPhysics, got {other:?}"),
        }
        assert!(error.to_string().contains("allow"), "{error}");
        assert_eq!(runs, 0, "no substep ran on dropped physics");
    }
}

#[test]
fn warnings_mid_step_are_tallied_and_the_step_goes_on() {
    // Room for 1 of the box's 4 contacts, and dropped contacts allowed:
    // every mj_step1 warns (contact buffer full) and goes on.
    let mut sim = MjSim::from_xml_str(&sunk_box(r#"<size nconmax="1"/>"#)).unwrap();
    assert!(!sim.allow_dropped_contacts());
    sim.set_allow_dropped_contacts(true);
    let recorder = Recorder::new(&sim, "slide", 0.5);
    let mut control = ControlLoop::builder()
        .part("box", recorder)
        .build(&sim)
        .unwrap();
    assert_eq!(control.substeps(), 25);
    let mut runs = 0;
    for _ in 0..2 {
        control
            .policy_step_observed(&mut sim, &[0.0, 0.0], |_, _, _| runs += 1)
            .unwrap();
    }
    assert_eq!(runs, 50, "every substep ran");
    assert!((sim.time() - 0.1).abs() < 1e-12, "{}", sim.time());
    let warnings = sim.warnings();
    let full = warnings
        .iter()
        .find(|w| w.kind == mjcontrol::sim::WarningKind::ContactFull)
        .unwrap_or_else(|| panic!("no contact-full warning in {warnings:?}"));
    assert_eq!(full.count, 50, "one per mj_step1");
    assert_eq!(full.first_time, 0.0);
}

#[test]
fn a_guarded_mujoco_call_inside_a_controller_runs_between_the_loops_calls() {
    let mut sim = MjSim::from_xml_path(PENDULUM).unwrap();
    let mut recorder = Recorder::pendulum(&sim, 1.0);
    recorder.mass = Some(vec![0.0; 1]);
    let mut control = ControlLoop::builder()
        .part("p", recorder)
        .build(&sim)
        .unwrap();
    control.policy_step(&mut sim, &[0.0, 0.0]).unwrap();
    control.policy_step(&mut sim, &[0.0, 0.0]).unwrap();
    assert!((sim.time() - 0.1).abs() < 1e-12);
}

/// An arm loop over `joints`, robosuite's shipped settings.
fn arm_loop(sim: &MjSim, joints: &[&str]) -> ControlLoop {
    let config = JointVelocityConfig::robosuite_default_json();
    let arm = JointVelocityController::new(sim, joints, config).unwrap();
    one_part(sim, "right", arm)
}

#[test]
fn joint_order_changes_only_the_order() {
    // In model order the arm's state is read and its ctrl written a block
    // at a time; reversed, one joint at a time. The physics must not tell.
    let mut reversed_joints = ARM_JOINTS;
    reversed_joints.reverse();
    let (mut in_order, mut reversed) = (arm_at_home(), arm_at_home());
    let mut a = arm_loop(&in_order, &ARM_JOINTS);
    let mut b = arm_loop(&reversed, &reversed_joints);
    // Substeps with a clipped torque (the integrators hold) and without.
    let (mut clipped, mut unclipped) = (0, 0);
    for step in 0..20 {
        let action = if step % 10 < 2 {
            [1.0, -1.0, 1.0, 1.0, -1.0, 1.0, -1.0]
        } else {
            [0.1, -0.1, 0.05, 0.1, -0.1, 0.1, 0.05]
        };
        let mut action_reversed = action;
        action_reversed.reverse();
        a.policy_step_observed(&mut in_order, &action, |_, sim, _| {
            let at_limit = (sim.ctrl().iter()).any(|c| c.abs() == 87.0 || c.abs() == 12.0);
            *(if at_limit {
                &mut clipped
            } else {
                &mut unclipped
            }) += 1;
        })
        .unwrap();
        b.policy_step(&mut reversed, &action_reversed).unwrap();
        assert_eq!(in_order.qpos(), reversed.qpos());
        assert_eq!(in_order.ctrl(), reversed.ctrl());
    }
    assert!(
        clipped > 0 && unclipped > 0,
        "{clipped} clipped, {unclipped} not"
    );
}

#[test]
fn the_tabletop_scene_has_the_arm_of_arm7_and_blocks_at_rest_on_the_table() {
    // The benchmark scene: arm7's arm (it collides with nothing) beside
    // four free blocks resting on a table. The arm moves as on arm7.xml;
    // the blocks stay where the keyframe put them, held by their contacts.
    let load = |model: &str| {
        let mut sim =
            MjSim::from_xml_path(format!("{}/assets/{model}", env!("CARGO_MANIFEST_DIR"))).unwrap();
        sim.reset_to_keyframe("home").unwrap();
        sim.forward().unwrap();
        sim
    };
    let (mut arm, mut scene) = (load("arm7.xml"), load("arm7_tabletop.xml"));
    let blocks_at_start = scene.qpos()[7..].to_vec();
    let (mut a, mut b) = (arm_loop(&arm, &ARM_JOINTS), arm_loop(&scene, &ARM_JOINTS));
    let action = [0.3, -0.2, 0.1, 0.4, -0.5, 0.2, 0.1];
    for _ in 0..40 {
        a.policy_step(&mut arm, &action).unwrap();
        b.policy_step(&mut scene, &action).unwrap();
    }
    for (x, y) in arm.qpos().iter().zip(&scene.qpos()[..7]) {
        assert!(
            (x - y).abs() < 1e-9,
            "arm {:?} vs {:?}",
            arm.qpos(),
            &scene.qpos()[..7]
        );
    }
    assert!((arm.qpos()[0] - 0.0).abs() > 0.1, "the arm moved");
    // 4 blocks x (position, quaternion): within 1 mm and 1e-3 of the start.
    for (x, y) in scene.qpos()[7..].iter().zip(&blocks_at_start) {
        assert!((x - y).abs() < 1e-3, "blocks {:?}", &scene.qpos()[7..]);
    }
    assert_eq!(scene.qpos().len(), 7 + 4 * 7);
}

#[test]
fn outputs_are_clipped_as_numpy_does_and_a_nan_writes_no_ctrl() {
    // Two parts on the mobile manipulator's arm: the first sends +inf
    // (clipped to the bound, as robosuite's np.clip), the second NaN.
    let mut sim = arm_at_home();
    let mut control = ControlLoop::builder()
        .part("inf", Recorder::new(&sim, "joint1", f64::INFINITY))
        .part(
            "minus_inf",
            Recorder::new(&sim, "joint2", f64::NEG_INFINITY),
        )
        .build(&sim)
        .unwrap();
    control.policy_step(&mut sim, &[0.0; 4]).unwrap();
    assert_eq!(&sim.ctrl()[..2], &[87.0, -87.0]);
    assert_eq!(control.part("inf").unwrap().ctrl(), &[87.0]);

    let mut sim = arm_at_home();
    sim.ctrl_mut().fill(0.5);
    let mut control = ControlLoop::builder()
        .part("good", Recorder::new(&sim, "joint1", 3.0))
        .part("bad", Recorder::new(&sim, "joint2", f64::NAN))
        .build(&sim)
        .unwrap();
    let err = control.policy_step(&mut sim, &[0.0; 4]).unwrap_err();
    assert!(
        matches!(err.root(), Error::NonFinite { index: 0, .. }),
        "{err:?}"
    );
    assert!(err.chain().starts_with("part \"bad\": "), "{}", err.chain());
    assert_eq!(
        sim.ctrl(),
        &[0.5; 7],
        "the good part's ctrl was not written either"
    );
}

#[test]
fn a_sim_of_another_model_is_refused_by_the_loop() {
    let mut sim = arm_at_home();
    let mut other = arm_at_home();
    let mut control = arm_loop(&sim, &ARM_JOINTS);
    let err = control.policy_step(&mut other, &[0.0; 7]).unwrap_err();
    assert!(matches!(err, Error::ModelMismatch { .. }), "{err:?}");
    assert_eq!(other.time(), 0.0);
    control.policy_step(&mut sim, &[0.0; 7]).unwrap();
    // A sim sharing the model is fine.
    let mut shared = MjSim::new(sim.model().clone()).unwrap();
    control.policy_step(&mut shared, &[0.0; 7]).unwrap();
}

//! The `mjcontrol` binary end to end.

use crate::support;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use mjcontrol::config::ControllerConfig;
use mjcontrol::controllers::Targets;
use mjcontrol::sim::MjSim;
use mjcontrol::trace::Trace;

use crate::support::{trace_header, ASSETS, DATA};

pub(crate) fn mjcontrol(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mjcontrol"))
        // The compiled-model cache of this test run, not the user's.
        .env("MJCONTROL_MODEL_CACHE", cli_cache())
        .args(args)
        .output()
        .expect("the binary runs")
}

/// The model cache the command line tests use: one per test run.
fn cli_cache() -> PathBuf {
    std::env::temp_dir().join(format!("mjcontrol-cli-cache-{}", std::process::id()))
}

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    support::scratch_dir("cli", name)
}

pub(crate) fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

pub(crate) fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The dof of the joint that actuator `a` drives.
fn dof_of(sim: &MjSim, a: usize) -> usize {
    sim.model()
        .joint_dof_addr(sim.model().actuator_joint(a).unwrap().unwrap())
        .unwrap()
}

/// Replays and checks the trace: size, header, the first policy step's
/// ctrl and cmd_qvel columns against the controllers rerun on the trace's
/// own states. Returns the trace.
fn replay_and_check(model: &str, config: &str, keyframe: &str, actions: &[Vec<f64>]) -> Trace {
    let dir = scratch(config);
    let actions_path = dir.join("actions.csv");
    let width = actions[0].len();
    let header: Vec<String> = (0..width).map(|i| format!("a{i}")).collect();
    let mut text = header.join(",") + "\n";
    for row in actions {
        text += &row.iter().map(f64::to_string).collect::<Vec<_>>().join(",");
        text += "\n";
    }
    std::fs::write(&actions_path, text).unwrap();
    let trace_path = dir.join("trace.csv");
    let (model, config) = (
        format!("{ASSETS}/{model}"),
        format!("{ASSETS}/configs/{config}"),
    );
    let out = mjcontrol(&[
        "replay",
        "--model",
        &model,
        "--config",
        &config,
        "--actions",
        s(&actions_path),
        "--trace",
        s(&trace_path),
        "--keyframe",
        keyframe,
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(!dir.join("trace.csv.partial").exists());

    let mut sim = MjSim::from_xml_path(&model).unwrap();
    let mut parts = ControllerConfig::from_path(&config)
        .unwrap()
        .build(&sim)
        .unwrap();
    // One cmd_qvel column per controlled dof, in part order, after the
    // columns traces always had.
    let cmd_dofs: Vec<usize> = parts
        .iter()
        .flat_map(|(_, c)| c.actuators().iter().map(|&a| dof_of(&sim, a)))
        .collect();
    let text = std::fs::read_to_string(&trace_path).unwrap();
    let header = text.lines().next().unwrap();
    let old = trace_header::<&str>(sim.model().nq(), sim.model().nv(), sim.model().nu(), &[]);
    assert!(header.starts_with(&format!("{old},cmd_qvel_")), "{header}");
    let columns: Vec<String> = cmd_dofs.iter().map(|d| format!("cmd_qvel_{d}")).collect();
    assert_eq!(
        header,
        trace_header(
            sim.model().nq(),
            sim.model().nv(),
            sim.model().nu(),
            &columns
        )
    );
    let trace = Trace::read(&trace_path).unwrap();
    assert_eq!(trace.cmd_dofs(), cmd_dofs);
    assert_eq!(
        trace.rows.len(),
        actions.len() * 25,
        "rows = actions x substeps"
    );

    for row in trace.rows.iter().take_while(|r| r.policy_step == 0) {
        sim.qpos_mut().copy_from_slice(&row.qpos);
        sim.qvel_mut().copy_from_slice(&row.qvel);
        sim.forward().unwrap();
        let mut offset = 0;
        for (_, c) in parts.iter_mut() {
            let dim = c.control_dim();
            if row.substep == 0 {
                c.set_goal(&sim, &actions[0][offset..offset + dim]).unwrap();
            }
            offset += dim;
            let mut out = vec![0.0; c.actuators().len()];
            c.compute(&sim, &mut out).unwrap();
            let commanded = c.targets().unwrap();
            let Targets::JointVelocity(commanded) = commanded else {
                panic!("{commanded:?}")
            };
            for (i, &a) in c.actuators().iter().enumerate() {
                let (lo, hi) = sim.model().actuator_ctrlrange(a).unwrap().unwrap();
                assert_eq!(
                    row.ctrl[a],
                    out[i].clamp(lo, hi),
                    "substep {} actuator {a}",
                    row.substep
                );
                let k = trace.cmd_column(dof_of(&sim, a)).unwrap();
                assert_eq!(row.cmd[k], commanded[i], "substep {}", row.substep);
            }
        }
    }
    // The arm has no interpolator: it commands its scaled goal, the
    // action x 0.5 (output +-0.5 over input +-1), every substep.
    for row in &trace.rows {
        for (i, &a) in actions[row.policy_step][..7].iter().enumerate() {
            assert_eq!(row.cmd[i], 0.5 * a, "arm joint {i}, row {row:?}");
        }
    }
    trace
}

#[test]
fn replay_on_the_arm() {
    let actions: Vec<Vec<f64>> = (0..6)
        .map(|k| (0..7).map(|i| 0.3 * ((k + i) as f64).sin()).collect())
        .collect();
    replay_and_check("arm7.xml", "arm.json", "home", &actions);
}

#[test]
fn replay_on_the_mobile_manipulator() {
    let actions: Vec<Vec<f64>> = (0..4)
        .map(|k| {
            let mut a: Vec<f64> = (0..7).map(|i| 0.2 * ((k * 2 + i) as f64).cos()).collect();
            a.extend([0.4, -0.1, 0.3]);
            a
        })
        .collect();
    let trace = replay_and_check(
        "mobile_manipulator.xml",
        "mobile_manipulator.json",
        "home",
        &actions,
    );
    // The base commands the velocities its velocity actuators are given:
    // its cmd_qvel columns equal its ctrl columns.
    let sim = MjSim::from_xml_path(format!("{ASSETS}/mobile_manipulator.xml")).unwrap();
    for name in [
        "mobilebase0_actuator_mobile_forward",
        "mobilebase0_actuator_mobile_side",
        "mobilebase0_actuator_mobile_yaw",
    ] {
        let a = sim.model().actuator_id(name).unwrap();
        let k = trace.cmd_column(dof_of(&sim, a)).unwrap();
        for row in &trace.rows {
            assert_eq!(row.cmd[k], row.ctrl[a], "{name}");
        }
    }
}

#[test]
fn a_mujoco_fatal_error_keeps_the_partial_trace() {
    let dir = scratch("fatal");
    let model = dir.join("tiny_stack.xml");
    std::fs::write(&model, support::TINY_STACK_DROP).unwrap();
    let config = dir.join("c.json");
    std::fs::write(
        &config,
        r#"{"type": "JOINT_VELOCITY", "actuators": ["lift"]}"#,
    )
    .unwrap();
    let actions = dir.join("a.csv");
    std::fs::write(&actions, "0\n".repeat(200)).unwrap();
    let trace = dir.join("t.csv");
    let out = mjcontrol(&[
        "replay",
        "--model",
        s(&model),
        "--config",
        s(&config),
        "--actions",
        s(&actions),
        "--trace",
        s(&trace),
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert!(
        err.starts_with("error: ") && err.contains("Stack overflow") && err.contains("policy step"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");
    assert_eq!(
        err.matches("Stack overflow").count(),
        1,
        "the cause once: {err}"
    );
    assert_eq!(
        err.matches("policy step").count(),
        1,
        "the step once: {err}"
    );
    assert!(err.contains("t.csv.partial"), "names the kept rows: {err}");
    assert!(!trace.exists());
    let partial = std::fs::read_to_string(dir.join("t.csv.partial")).unwrap();
    assert!(
        partial.lines().count() > 1,
        "rows before the failure are kept"
    );
    assert!(partial.ends_with('\n'), "ends at a row boundary");
    let header = partial.lines().next().unwrap();
    assert!(header.ends_with(",ctrl_0,cmd_qvel_0"), "{header}");
    let width = header.split(',').count();
    for line in partial.lines() {
        assert_eq!(line.split(',').count(), width, "a whole row: {line}");
    }
    let kept = Trace::read(&dir.join("t.csv.partial")).unwrap();
    assert_eq!(kept.rows.len() + 1, partial.lines().count());
}

#[test]
fn dropped_contacts_stop_a_replay_unless_allowed() {
    // Two boxes fall onto the floor; each needs 4 contacts, the model has
    // room for 2.
    let dir = scratch("dropped");
    let model = dir.join("small_buffers.xml");
    std::fs::write(
        &model,
        r#"<mujoco><size nconmax="2"/>
          <worldbody><geom type="plane" size="5 5 0.1"/>
            <body pos="0 0 0.5"><joint name="drop" type="slide" axis="0 0 1"/><geom type="box" size="0.1 0.1 0.1"/></body>
            <body pos="0.5 0 1.0"><freejoint/><geom type="box" size="0.1 0.1 0.1"/></body>
          </worldbody>
          <actuator><motor name="lift" joint="drop" ctrllimited="true" ctrlrange="-1 1"/></actuator></mujoco>"#,
    )
    .unwrap();
    let config = dir.join("c.json");
    std::fs::write(
        &config,
        r#"{"type": "JOINT_VELOCITY", "actuators": ["lift"]}"#,
    )
    .unwrap();
    let actions = dir.join("a.csv");
    std::fs::write(&actions, "0\n".repeat(40)).unwrap();
    let replay = |trace: &Path, extra: &[&str]| {
        let mut args = vec![
            "replay",
            "--model",
            s(&model),
            "--config",
            s(&config),
            "--actions",
            s(&actions),
            "--trace",
            s(trace),
        ];
        args.extend_from_slice(extra);
        mjcontrol(&args)
    };

    let trace = dir.join("t.csv");
    let out = replay(&trace, &[]);
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("contacts were dropped")
            && err.contains("nconmax")
            && err.contains("policy step")
            && err.contains("--allow-dropped-contacts"),
        "{err}"
    );
    assert!(!trace.exists());
    let kept = Trace::read(&partial_of(&trace)).unwrap();
    // The first box lands after about 0.3 s: the rows before are kept.
    assert!(kept.rows.len() > 100, "{} rows", kept.rows.len());
    assert!(kept.rows.len() < 40 * 25, "{} rows", kept.rows.len());

    let allowed = dir.join("allowed.csv");
    let out = replay(&allowed, &["--allow-dropped-contacts"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(Trace::read(&allowed).unwrap().rows.len(), 40 * 25);
}

#[test]
fn bad_inputs_give_one_line_and_no_trace() {
    let dir = scratch("bad");
    let model = format!("{ASSETS}/arm7.xml");
    let config = format!("{ASSETS}/configs/arm.json");
    let cases = [
        ("width", "0,0,0,0,0,0,0\n0,0,0\n", "line 2", &config),
        ("nan", "0,0,0,NaN,0,0,0\n", "column 4", &config),
        (
            "word",
            "0,0,0,0,0,zero,0\n",
            "\"zero\" is not a number",
            &config,
        ),
    ];
    for (name, actions, expected, config) in cases {
        let actions_path = dir.join(format!("{name}.csv"));
        std::fs::write(&actions_path, actions).unwrap();
        let trace = dir.join(format!("{name}-trace.csv"));
        let out = mjcontrol(&[
            "replay",
            "--model",
            &model,
            "--config",
            config,
            "--actions",
            s(&actions_path),
            "--trace",
            s(&trace),
        ]);
        assert_eq!(out.status.code(), Some(1), "{name}");
        let err = stderr(&out);
        assert!(
            err.starts_with("error: ") && err.contains(expected),
            "{name}: {err}"
        );
        assert_eq!(err.lines().count(), 1, "{name}: {err}");
        assert!(
            !trace.exists() && !dir.join(format!("{name}-trace.csv.partial")).exists(),
            "{name}"
        );
    }
    let bad_config = dir.join("bad.json");
    std::fs::write(
        &bad_config,
        r#"{"type": "JOINT_VELOCITY", "actuators": ["torq_j1", "torq_x"]}"#,
    )
    .unwrap();
    let actions_path = dir.join("ok.csv");
    std::fs::write(&actions_path, "0,0\n").unwrap();
    let trace = dir.join("unknown-trace.csv");
    let out = mjcontrol(&[
        "replay",
        "--model",
        &model,
        "--config",
        s(&bad_config),
        "--actions",
        s(&actions_path),
        "--trace",
        s(&trace),
    ]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        err.contains("\"torq_x\"") && err.contains("\"torq_j1\""),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(!trace.exists() && !dir.join("unknown-trace.csv.partial").exists());
}

#[test]
fn inspect_lists_the_names_a_config_needs() {
    let out = mjcontrol(&[
        "inspect",
        "--model",
        &format!("{ASSETS}/mobile_manipulator.xml"),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    for name in [
        "robot0_joint7",
        "mobilebase0_joint_mobile_yaw",
        "robot0_torq_j1",
        "mobilebase0_center",
        "velocity",
        "motor",
        "[-87, 87]",
        "slide",
    ] {
        assert!(text.contains(name), "{name} missing from:\n{text}");
    }
    // What --keyframe and --camera take, and the sensors.
    assert!(
        text.contains("\nkeyframes (--keyframe NAME)\n  home\n"),
        "{text}"
    );
    assert!(
        text.contains("\ncameras (--camera NAME)\n  (none)\n"),
        "{text}"
    );
    assert!(text.contains("\nsensors\n  (none)\n"), "{text}");
}

#[test]
fn inspect_shows_the_whole_body_iks_action_layout() {
    let out = mjcontrol(&[
        "inspect",
        "--model",
        &format!("{ASSETS}/whole_body.xml"),
        "--config",
        &format!("{DATA}/robosuite_default_gr1.json"),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    for line in [
        "WHOLE_BODY_IK, 14 action entries, 20 Hz, 25 substeps a policy step",
        "goals of torso, right, left, base computed by WHOLE_BODY_IK from the targets",
        "  0    right          gripper0_right_grip_site target x (base frame)",
        "  11   left           gripper0_left_grip_site target az (base frame)",
        "  13   left_gripper   grip",
    ] {
        assert!(text.contains(line), "{line:?} missing from:\n{text}");
    }
}

/// A model in MuJoCo 3's MJCF: a visual mesh with `inertia="shell"` in a
/// body with an explicit inertial, a joint clamp `actuatorfrcrange` with
/// its one motor, a position servo with `kv`.
fn newer_mjcf(second_motor: &str) -> String {
    format!(
        r#"<mujoco>
  <asset>
    <mesh name="head" inertia="shell" vertex="0 0 0  0.1 0 0  0 0.1 0  0 0 0.1"/>
  </asset>
  <worldbody>
    <body name="link" pos="0 0 1">
      <joint name="shoulder" axis="0 1 0" actuatorfrcrange="-2 2"/>
      <geom type="capsule" size="0.05" fromto="0 0 0 0.3 0 0" mass="1"/>
      <body name="head" pos="0.3 0 0">
        <joint name="tilt" axis="1 0 0" range="-1 1"/>
        <inertial pos="0 0 0" mass="0.5" diaginertia="0.01 0.01 0.01"/>
        <geom type="mesh" mesh="head" contype="0" conaffinity="0"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="shoulder_motor" joint="shoulder" ctrlrange="-5 5"/>{second_motor}
    <position name="tilt_servo" joint="tilt" kp="20" kv="2" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
"#
    )
}

#[test]
fn adapt_rewrites_newer_mjcf_and_the_raw_file_gets_a_hint() {
    let dir = scratch("adapt");
    let raw = dir.join("robot.xml");
    std::fs::write(&raw, newer_mjcf("")).unwrap();
    // MuJoCo's own message, then what to do.
    let out = mjcontrol(&["inspect", "--model", s(&raw)]);
    assert_one_error(
        &out,
        &[
            "<mesh inertia>, which MuJoCo 3.x introduced",
            "mjcontrol adapt",
            "unrecognized attribute: 'inertia'",
            "line 3",
        ],
    );
    let adapted = dir.join("robot_222.xml");
    let out = mjcontrol(&["adapt", s(&raw), s(&adapted)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    for line in [
        "robot.xml:3: mesh \"head\": removed inertia=\"shell\" (exact: ",
        "robot.xml:7: joint \"shoulder\": removed actuatorfrcrange=\"-2 2\"; motor \"shoulder_motor\" gets forcerange=\"-2 2\"",
        "robot.xml:18: position \"tilt_servo\": <position kp=\"20\" kv=\"2\"> became <general",
        "changes, all exact)",
        "MuJoCo 2.2.2 loads it: nq 2, nv 2, nu 2",
    ] {
        assert!(text.contains(line), "{line} missing from:\n{text}");
    }
    // The clamp and the servo, by MuJoCo's definitions.
    let mut sim = MjSim::from_xml_path(&adapted).unwrap();
    sim.qpos_mut()[1] = 0.5;
    sim.qvel_mut()[1] = 0.25;
    sim.set_ctrl(&[5.0, -0.5]).unwrap();
    sim.forward().unwrap();
    assert_eq!(
        sim.actuator_force(),
        &[2.0, 20.0 * (-0.5 - 0.5) - 2.0 * 0.25]
    );
    // An existing output only with --force.
    let again = mjcontrol(&["adapt", s(&raw), s(&adapted)]);
    assert_one_error(&again, &["exists; pass --force"]);
    let forced = mjcontrol(&["adapt", s(&raw), s(&adapted), "--force"]);
    assert!(forced.status.success(), "{}", stderr(&forced));
    let onto_input = mjcontrol(&["adapt", s(&raw), s(&raw), "--force"]);
    assert_one_error(&onto_input, &["is the input"]);
    // What cannot be adapted: element, line, reason; nothing written.
    let two = dir.join("two.xml");
    std::fs::write(
        &two,
        newer_mjcf("\n    <motor name=\"helper\" joint=\"shoulder\"/>"),
    )
    .unwrap();
    let refused = dir.join("two_222.xml");
    let out = mjcontrol(&["adapt", s(&two), s(&refused)]);
    assert_one_error(
        &out,
        &[
            "two.xml: line 7: joint \"shoulder\"",
            "motor \"shoulder_motor\", motor \"helper\"",
        ],
    );
    assert!(!refused.exists());
    assert!(!mjcontrol::files::partial_path(&refused).exists());
}

#[test]
fn demo_then_plot() {
    let dir = scratch("demo");
    let out = mjcontrol(&["demo", "--out-dir", s(&dir)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("robot0_joint1") && text.contains("base pose"),
        "{text}"
    );
    // The tracking table has a row per commanded joint.
    for joint in ["robot0_joint7", "mobilebase0_joint_mobile_yaw"] {
        assert_eq!(
            text.lines().filter(|l| l.starts_with(joint)).count(),
            1,
            "{text}"
        );
    }
    let trace = dir.join("mjcontrol-demo.csv");
    let data = Trace::read(&trace).unwrap();
    assert_eq!(data.rows.len(), 160 * 25);
    assert_eq!(
        data.cmd_dofs().len(),
        10,
        "every dof of the demo is commanded"
    );
    let svg = std::fs::read_to_string(dir.join("mjcontrol-demo.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("base path"));
    // The animation: 10 frames a second over the 8 s run.
    assert!(
        text.contains("mjcontrol-demo.gif (animation, 80 frames of 480x360"),
        "{text}"
    );
    let gif = std::fs::read(dir.join("mjcontrol-demo.gif")).unwrap();
    assert!(gif.starts_with(b"GIF89a"));
    assert!(svg.contains("robot0_joint4 velocity") && svg.contains("commanded"));

    // From the trace alone: measured and commanded velocities by dof.
    let plain = dir.join("plain.svg");
    let out = mjcontrol(&["plot", "--trace", s(&trace), "--out", s(&plain)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let svg = std::fs::read_to_string(&plain).unwrap();
    assert!(
        svg.contains("dof 3 velocity") && svg.contains("commanded") && svg.contains("controls"),
        "a chart per commanded dof"
    );
    assert!(!svg.contains("base path"));

    let (model, config) = (
        format!("{ASSETS}/mobile_manipulator.xml"),
        format!("{ASSETS}/configs/mobile_manipulator.json"),
    );
    let named = dir.join("named.svg");
    let out = mjcontrol(&[
        "plot",
        "--trace",
        s(&trace),
        "--out",
        s(&named),
        "--model",
        &model,
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let svg = std::fs::read_to_string(&named).unwrap();
    assert!(svg.contains("robot0_joint4 velocity") && svg.contains("robot0_torq_j4"));
    assert!(!svg.contains("base path"), "the base needs the config");

    let full = dir.join("full.svg");
    let out = mjcontrol(&[
        "plot",
        "--trace",
        s(&trace),
        "--out",
        s(&full),
        "--model",
        &model,
        "--config",
        &config,
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let svg = std::fs::read_to_string(&full).unwrap();
    assert!(svg.contains("robot0_joint4 velocity") && svg.contains("commanded"));
    assert!(svg.contains("base: controls") && svg.contains("base path"));

    // Plotting takes no actions: it never reruns the controllers.
    let out = mjcontrol(&[
        "plot",
        "--trace",
        s(&trace),
        "--out",
        s(&full),
        "--model",
        &model,
        "--config",
        &config,
        "--actions",
        s(&trace),
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));

    // A model of another shape is refused.
    let out = mjcontrol(&[
        "plot",
        "--trace",
        s(&trace),
        "--out",
        s(&dir.join("wrong.svg")),
        "--model",
        &format!("{ASSETS}/arm7.xml"),
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert!(
        err.contains("nq, nv, nu") && err.contains("mjcontrol-demo.csv"),
        "{err}"
    );
}

#[test]
fn plot_reads_a_trace_without_commanded_columns() {
    let dir = scratch("old-trace");
    let trace = dir.join("old.csv");
    std::fs::write(
        &trace,
        "policy_step,substep,time,qpos_0,qvel_0,ctrl_0\n0,0,0,0.1,0.2,0.3\n0,1,0.002,0.1,0.25,0.3\n",
    )
    .unwrap();
    let data = Trace::read(&trace).unwrap();
    assert!(data.cmd_dofs().is_empty() && data.rows[1].cmd.is_empty());
    assert_eq!(data.rows[1].qvel, [0.25]);
    let svg = dir.join("old.svg");
    let out = mjcontrol(&["plot", "--trace", s(&trace), "--out", s(&svg)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let svg = std::fs::read_to_string(&svg).unwrap();
    assert!(svg.contains("joint velocities") && svg.contains("controls"));

    // The output never overwrites the input.
    let before = std::fs::read(&trace).unwrap();
    let out = mjcontrol(&["plot", "--trace", s(&trace), "--out", s(&trace)]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("is the input"), "{}", stderr(&out));
    assert_eq!(std::fs::read(&trace).unwrap(), before);
}

#[test]
fn plot_finds_a_base_named_by_robosuites_naming() {
    // The shipped config names no base site: the base is found by
    // robosuite's naming, with its `mobilebase0_` prefix, as replay finds it.
    let dir = scratch("plot-named-base");
    let (model, config) = (
        format!("{ASSETS}/mobile_manipulator_gripper.xml"),
        format!("{ASSETS}/configs/mobile_manipulator_gripper.json"),
    );
    let actions = dir.join("actions.csv");
    std::fs::write(&actions, "0.1,0,0,0,0,0,0.5,0.2,0,1\n".repeat(4)).unwrap();
    let trace = dir.join("trace.csv");
    let out = mjcontrol(&[
        "replay",
        "--model",
        &model,
        "--config",
        &config,
        "--actions",
        s(&actions),
        "--keyframe",
        "home",
        "--trace",
        s(&trace),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let svg = dir.join("plot.svg");
    let out = mjcontrol(&[
        "plot",
        "--trace",
        s(&trace),
        "--out",
        s(&svg),
        "--model",
        &model,
        "--config",
        &config,
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(std::fs::read_to_string(&svg)
        .unwrap()
        .contains("centre site"));
}

#[test]
fn a_failed_write_to_stdout_is_an_error_not_a_panic() {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_mjcontrol"))
        .args(["inspect", "--model", &format!("{ASSETS}/arm7.xml")])
        .stdout(full)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert!(
        err.starts_with("error: cannot write to standard output: "),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");
}

#[test]
fn every_subcommand_has_help() {
    for sub in [
        "demo", "replay", "rollout", "render", "inspect", "plot", "adapt",
    ] {
        let out = mjcontrol(&[sub, "--help"]);
        assert!(out.status.success(), "{sub}");
        assert!(
            String::from_utf8_lossy(&out.stdout).contains("Usage"),
            "{sub}"
        );
    }
}

/// Runs the binary, failing the test if it has not ended after `seconds`.
fn mjcontrol_within(seconds: u64, args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_mjcontrol"))
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(seconds);
    while child.try_wait().unwrap().is_none() {
        if std::time::Instant::now() > deadline {
            let _ = child.kill();
            panic!("mjcontrol {args:?} did not end within {seconds} s");
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    child.wait_with_output().unwrap()
}

/// `replay` on the arm with these actions into `trace`, plus `extra`.
fn replay_arm(actions: &Path, trace: &Path, extra: &[&str]) -> Output {
    let (model, config) = (
        format!("{ASSETS}/arm7.xml"),
        format!("{ASSETS}/configs/arm.json"),
    );
    let mut args = vec![
        "replay",
        "--model",
        &model,
        "--config",
        &config,
        "--actions",
        s(actions),
        "--trace",
        s(trace),
    ];
    args.extend_from_slice(extra);
    mjcontrol(&args)
}

/// One `error:` line, exit status 1, saying all of `expected`.
pub(crate) fn assert_one_error(out: &Output, expected: &[&str]) {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.starts_with("error: "), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    for e in expected {
        assert!(err.contains(e), "{e:?} missing from: {err}");
    }
}

#[test]
fn plot_draws_non_finite_and_huge_values_quickly() {
    // Before: plot never ended on these (plotters' tick computation).
    let dir = scratch("plot-inf");
    let header = "policy_step,substep,time,qpos_0,qvel_0,ctrl_0,cmd_qvel_0";
    for (name, cells) in [
        ("inf", ["0.5", "inf", "NaN"]),
        ("-inf", ["-inf", "-inf", "0"]),
        (
            "max",
            ["1.7976931348623157e308", "-1.7976931348623157e308", "0"],
        ),
        ("e300", ["1e300", "-1e300", "1e-310"]),
    ] {
        let trace = dir.join(format!("{name}.csv"));
        let mut text = format!("{header}\n");
        for (i, cell) in cells.iter().enumerate() {
            text += &format!("0,{i},{},0.1,{cell},{cell},0.5\n", i as f64 * 0.002);
        }
        std::fs::write(&trace, text).unwrap();
        let svg = dir.join(format!("{name}.svg"));
        let out = mjcontrol_within(10, &["plot", "--trace", s(&trace), "--out", s(&svg)]);
        assert!(out.status.success(), "{name}: {}", stderr(&out));
        let svg = std::fs::read_to_string(&svg).unwrap();
        if name != "e300" {
            assert!(svg.contains("not drawn: NaN, inf or beyond"), "{name}");
        }
    }
}

#[test]
fn replay_refuses_a_keyframe_with_an_infinite_ctrl() {
    // Before: MuJoCo clamped the undriven actuator's inf ctrl, and the
    // trace held `inf` in its column, with exit status 0.
    let dir = scratch("key-inf");
    let model = dir.join("m.xml");
    std::fs::write(
        &model,
        r#"<mujoco><worldbody>
            <body><joint name="a" type="slide" axis="1 0 0"/><geom type="box" size="0.1 0.1 0.1"/></body>
            <body pos="1 0 0"><joint name="b" type="slide" axis="1 0 0"/><geom type="box" size="0.1 0.1 0.1"/></body>
          </worldbody>
          <actuator><motor name="ma" joint="a" ctrllimited="true" ctrlrange="-1 1"/>
                    <motor name="mb" joint="b" ctrllimited="true" ctrlrange="-1 1"/></actuator>
          <keyframe><key name="k" ctrl="0 inf"/></keyframe></mujoco>"#,
    )
    .unwrap();
    let config = dir.join("c.json");
    std::fs::write(
        &config,
        r#"{"type": "JOINT_VELOCITY", "actuators": ["ma"]}"#,
    )
    .unwrap();
    let actions = dir.join("a.csv");
    std::fs::write(&actions, "0\n0.5\n").unwrap();
    let trace = dir.join("t.csv");
    let out = mjcontrol(&[
        "replay",
        "--model",
        s(&model),
        "--config",
        s(&config),
        "--actions",
        s(&actions),
        "--trace",
        s(&trace),
        "--keyframe",
        "k",
    ]);
    assert_one_error(&out, &["keyframe \"k\"", "ctrl[1]", "\"mb\"", "inf"]);
    assert!(!trace.exists() && !dir.join("t.csv.partial").exists());
}

#[test]
fn outputs_never_replace_what_the_user_did_not_ask_to_replace() {
    let dir = scratch("outputs");
    let actions = dir.join("a.csv");
    std::fs::write(&actions, "0,0,0,0,0,0,0\n").unwrap();

    // An existing trace needs --force.
    let trace = dir.join("t.csv");
    std::fs::write(&trace, "precious\n").unwrap();
    let out = replay_arm(&actions, &trace, &[]);
    assert_one_error(&out, &["t.csv exists", "--force"]);
    assert_eq!(std::fs::read_to_string(&trace).unwrap(), "precious\n");
    assert!(!dir.join("t.csv.partial").exists());
    let out = replay_arm(&actions, &trace, &["--force"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(Trace::read(&trace).unwrap().rows.len(), 25);

    // Special files are never replaced, not even with --force.
    let target = dir.join("target.csv");
    std::fs::write(&target, "target\n").unwrap();
    let link = dir.join("link.csv");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let fifo = dir.join("fifo.csv");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let sub = dir.join("sub");
    std::fs::create_dir(&sub).unwrap();
    let null = PathBuf::from("/dev/null");
    for (path, what) in [
        (&link, "symbolic link"),
        (&fifo, "FIFO"),
        (&sub, "directory"),
        (&null, "character device"),
    ] {
        let out = replay_arm(&actions, path, &["--force"]);
        assert_one_error(&out, &[what, "never replaced"]);
        assert!(!partial_of(path).exists(), "{what}");
    }
    assert!(std::fs::symlink_metadata(&link).unwrap().is_symlink());
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "target\n");

    // An input is never the output, nor its .partial.
    let before = std::fs::read(&actions).unwrap();
    let out = replay_arm(&actions, &actions, &["--force"]);
    assert_one_error(&out, &["is the input"]);
    let hard = dir.join("hard.csv");
    std::fs::hard_link(&actions, &hard).unwrap();
    let out = replay_arm(&actions, &hard, &["--force"]);
    assert_one_error(&out, &["is the input"]);
    let out = replay_arm(&actions, &dir.join("a"), &["--force"]);
    assert_eq!(out.status.code(), Some(0), "a.partial is not a.csv");
    let partial_input = dir.join("b.csv.partial");
    std::fs::copy(&actions, &partial_input).unwrap();
    let out = replay_arm(&partial_input, &dir.join("b.csv"), &["--force"]);
    assert_one_error(&out, &["b.csv.partial is the input"]);
    assert_eq!(std::fs::read(&partial_input).unwrap(), before);
    assert_eq!(std::fs::read(&actions).unwrap(), before);

    // The same for plots.
    let svg = dir.join("p.svg");
    std::fs::write(&svg, "old").unwrap();
    let out = mjcontrol(&["plot", "--trace", s(&trace), "--out", s(&svg)]);
    assert_one_error(&out, &["p.svg exists", "--force"]);
    assert_eq!(std::fs::read_to_string(&svg).unwrap(), "old");
    let out = mjcontrol(&["plot", "--trace", s(&trace), "--out", s(&svg), "--force"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let out = mjcontrol(&["plot", "--trace", s(&trace), "--out", s(&fifo), "--force"]);
    assert_one_error(&out, &["FIFO"]);
}

fn partial_of(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(".partial");
    PathBuf::from(name)
}

#[test]
fn the_demo_replaces_its_own_files_but_no_special_file() {
    let dir = scratch("demo-outputs");
    let svg = dir.join("mjcontrol-demo.svg");
    assert!(Command::new("mkfifo").arg(&svg).status().unwrap().success());
    let out = mjcontrol_within(20, &["demo", "--out-dir", s(&dir)]);
    assert_one_error(&out, &["mjcontrol-demo.svg", "FIFO"]);
    assert!(
        !dir.join("mjcontrol-demo.csv").exists(),
        "checked before the run"
    );
    std::fs::remove_file(&svg).unwrap();
    std::fs::write(&svg, "an earlier demo's plot").unwrap();
    std::fs::write(dir.join("mjcontrol-demo.csv"), "an earlier demo's trace").unwrap();
    let out = mjcontrol(&["demo", "--out-dir", s(&dir)]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
}

#[test]
fn actions_rows_are_read_or_refused_never_dropped() {
    let dir = scratch("actions");
    let row = "0.1,0,0,0,0,0,0\n";
    // A byte-order mark before a first row of numbers: before, that row
    // was taken for a header and dropped.
    let bom = dir.join("bom.csv");
    std::fs::write(&bom, format!("\u{feff}{row}{row}")).unwrap();
    let trace = dir.join("bom-trace.csv");
    let out = replay_arm(&bom, &trace, &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(Trace::read(&trace).unwrap().rows.len(), 2 * 25);

    for (name, text, expected) in [
        (
            "typo",
            format!("0.1,0,0,O,0,0,0\n{row}"),
            "line 1, column 4",
        ),
        ("quoted", format!("\"0.1\",0,0,0,0,0,0\n{row}"), "quoted"),
        ("empty", String::new(), "no action rows"),
        (
            "header-only",
            "a0,a1,a2,a3,a4,a5,a6\n".into(),
            "no action rows",
        ),
    ] {
        let actions = dir.join(format!("{name}.csv"));
        std::fs::write(&actions, text).unwrap();
        let trace = dir.join(format!("{name}-trace.csv"));
        let out = replay_arm(&actions, &trace, &[]);
        assert_one_error(&out, &[expected]);
        assert!(!trace.exists() && !partial_of(&trace).exists(), "{name}");
    }
}

#[test]
fn invalid_rates_fail_before_a_trace_is_created() {
    let dir = scratch("rates");
    let actions = dir.join("a.csv");
    std::fs::write(&actions, "0,0,0,0,0,0,0\n").unwrap();
    for freq in ["7", "1e-9"] {
        let trace = dir.join("t.csv");
        let out = replay_arm(&actions, &trace, &["--control-freq", freq]);
        assert_one_error(&out, &[]);
        assert!(!trace.exists() && !partial_of(&trace).exists(), "{freq}");
    }
}

#[test]
fn messages_say_what_really_happened() {
    let dir = scratch("messages");
    let actions = dir.join("a.csv");
    std::fs::write(&actions, "0,0,0,0,0,0,0\n").unwrap();
    // A trace that cannot be created claims no rows anywhere.
    let out = replay_arm(&actions, &dir.join("missing-dir/t.csv"), &[]);
    assert_one_error(&out, &["cannot create", "t.csv.partial"]);
    assert!(!stderr(&out).contains("rows"), "{}", stderr(&out));

    // A model that is a directory, or a dangling link, says so.
    let dangling = dir.join("dangling.xml");
    std::os::unix::fs::symlink(dir.join("nowhere.xml"), &dangling).unwrap();
    let config = format!("{ASSETS}/configs/arm.json");
    for (model, expected) in [(&dir, "is a directory"), (&dangling, "No such file")] {
        let trace = dir.join("t.csv");
        let out = mjcontrol(&[
            "replay",
            "--model",
            s(model),
            "--config",
            &config,
            "--actions",
            s(&actions),
            "--trace",
            s(&trace),
        ]);
        assert_one_error(&out, &["cannot read the model file", expected]);
        assert!(!partial_of(&trace).exists());
        let out = mjcontrol(&["inspect", "--model", s(model)]);
        assert_one_error(&out, &["cannot read the model file", expected]);
    }
}

#[test]
fn plot_reads_a_trace_ending_in_a_blank_line() {
    // Before: "expected 6 columns, got 1" for the last line.
    let dir = scratch("blank-line");
    let trace = dir.join("t.csv");
    std::fs::write(
        &trace,
        "policy_step,substep,time,qpos_0,qvel_0,ctrl_0\n0,0,0,0.1,0.2,0.3\n\n",
    )
    .unwrap();
    let out = mjcontrol(&["plot", "--trace", s(&trace), "--out", s(&dir.join("t.svg"))]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("plot of 1 rows"));
}

/// Starts a long replay, sends `signal` once its trace has rows, and
/// checks the stop: the exit status, one line saying so, and a `.partial`
/// of whole policy steps.
fn interrupt_a_long_replay(signal: &str, code: i32) {
    let dir = scratch(&format!("signal-{signal}"));
    let actions = dir.join("a.csv");
    std::fs::write(&actions, "0.3,0,0,-0.2,0,0,0.1\n".repeat(200_000)).unwrap();
    let trace = dir.join("t.csv");
    let partial = partial_of(&trace);
    let child = Command::new(env!("CARGO_BIN_EXE_mjcontrol"))
        .args(["replay", "--model", &format!("{ASSETS}/arm7.xml")])
        .args(["--config", &format!("{ASSETS}/configs/arm.json")])
        .args(["--actions", s(&actions), "--trace", s(&trace)])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(30);
    while std::fs::metadata(&partial).map_or(0, |m| m.len()) < 100_000 {
        assert!(std::time::Instant::now() < deadline, "no rows written");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let pid = child.id().to_string();
    let sent = Command::new("kill")
        .args([&format!("-{signal}"), &pid])
        .status();
    assert!(sent.unwrap().success());
    let out = child.wait_with_output().unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(code), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains(&format!("interrupted by SIG{signal}")) && err.contains("t.csv.partial"),
        "{err}"
    );
    assert!(!trace.exists(), "an interrupted trace is not put in place");
    let text = std::fs::read_to_string(&partial).unwrap();
    assert!(text.ends_with('\n'), "ends at a row boundary");
    let width = text.lines().next().unwrap().split(',').count();
    assert!(text.lines().all(|l| l.split(',').count() == width));
    let kept = Trace::read(&partial).unwrap();
    assert!(!kept.rows.is_empty());
    assert_eq!(kept.rows.len() % 25, 0, "whole policy steps");
    assert!(
        err.contains(&format!("the {} rows so far", kept.rows.len())),
        "{err}"
    );
}

#[test]
fn a_second_run_on_the_same_output_stops_and_the_first_finishes_whole() {
    let dir = scratch("two-writers");
    let actions = dir.join("a.csv");
    let steps = 2000;
    std::fs::write(&actions, "0.3,0,0,-0.2,0,0,0.1\n".repeat(steps)).unwrap();
    let trace = dir.join("t.csv");
    let partial = partial_of(&trace);
    let first = Command::new(env!("CARGO_BIN_EXE_mjcontrol"))
        .args(["replay", "--model", &format!("{ASSETS}/arm7.xml")])
        .args(["--config", &format!("{ASSETS}/configs/arm.json")])
        .args(["--actions", s(&actions), "--trace", s(&trace)])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let pid = first.id().to_string();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(30);
    while std::fs::metadata(&partial).map_or(0, |m| m.len()) < 10_000 {
        assert!(std::time::Instant::now() < deadline, "no rows written");
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    // The first run holds still while the second tries (with and without
    // --force) and while a plot of the same name is tried.
    assert!(Command::new("kill")
        .args(["-STOP", &pid])
        .status()
        .unwrap()
        .success());
    // SIGSTOP is delivered asynchronously: wait until the process is
    // stopped ("T" in /proc) before measuring what it wrote.
    let stopped = || {
        let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
        stat.rsplit(')')
            .next()
            .is_some_and(|rest| rest.trim_start().starts_with('T'))
    };
    while !stopped() {
        assert!(
            std::time::Instant::now() < deadline,
            "the first run did not stop"
        );
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    let before = std::fs::metadata(&partial).unwrap().len();
    for extra in [&[][..], &["--force"][..]] {
        let out = replay_arm(&actions, &trace, extra);
        assert_eq!(out.status.code(), Some(1));
        let err = stderr(&out);
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.contains("another run is writing") && err.contains("t.csv"),
            "{err}"
        );
    }
    assert_eq!(std::fs::metadata(&partial).unwrap().len(), before);
    assert!(!trace.exists());
    assert!(Command::new("kill")
        .args(["-CONT", &pid])
        .status()
        .unwrap()
        .success());
    let out = first.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(Trace::read(&trace).unwrap().rows.len(), steps * 25);
    assert!(!partial.exists());
    // A killed run's .partial holds no lock: the next run takes it over.
    std::fs::write(&partial, "left by a killed run\n").unwrap();
    let again = dir.join("again.csv");
    std::fs::copy(&partial, partial_of(&again)).unwrap();
    let out = replay_arm(&actions, &again, &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(Trace::read(&again).unwrap().rows.len(), steps * 25);
}

#[test]
fn sigint_stops_a_replay_at_a_policy_step() {
    interrupt_a_long_replay("INT", 130);
}

#[test]
fn sighup_stops_a_replay_at_a_policy_step() {
    interrupt_a_long_replay("HUP", 129);
}

/// Starts `args` of the binary (through `sh -c` with `shell` before it),
/// waits until `path` exists, sends `signal` and returns the output.
fn signal_when_written(shell: &str, args: &[&str], path: &Path, signal: &str) -> Output {
    let quoted: Vec<String> = args.iter().map(|a| format!("'{a}'")).collect();
    let script = format!(
        "{shell} exec '{}' {}",
        env!("CARGO_BIN_EXE_mjcontrol"),
        quoted.join(" ")
    );
    let child = Command::new("sh")
        .args(["-c", &script])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while std::fs::metadata(path).map_or(0, |m| m.len()) == 0 {
        assert!(
            std::time::Instant::now() < deadline,
            "{} never appeared",
            path.display()
        );
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    let sent = Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status();
    assert!(sent.unwrap().success());
    child.wait_with_output().unwrap()
}

#[test]
fn a_signal_the_run_was_started_with_ignored_stays_ignored() {
    // A background job of a shell starts with SIGINT ignored: Ctrl-C of its
    // terminal is not for it.
    let dir = scratch("ignored-int");
    let actions = dir.join("a.csv");
    std::fs::write(&actions, "0.3,0,0,-0.2,0,0,0.1\n".repeat(400)).unwrap();
    let trace = dir.join("t.csv");
    let (model, config) = (
        format!("{ASSETS}/arm7.xml"),
        format!("{ASSETS}/configs/arm.json"),
    );
    let args = [
        "replay",
        "--model",
        &model,
        "--config",
        &config,
        "--actions",
        s(&actions),
        "--trace",
        s(&trace),
    ];
    let out = signal_when_written("trap '' INT;", &args, &partial_of(&trace), "INT");
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(Trace::read(&trace).unwrap().rows.len(), 400 * 25);
}

#[test]
fn a_file_size_limit_is_a_write_error_and_the_rows_stay_whole() {
    let dir = scratch("fsize");
    let actions = dir.join("a.csv");
    std::fs::write(&actions, "0.3,0,0,-0.2,0,0,0.1\n".repeat(400)).unwrap();
    let trace = dir.join("t.csv");
    let script = format!(
        "ulimit -f 64; exec '{}' replay --model '{ASSETS}/arm7.xml' --config '{ASSETS}/configs/arm.json' --actions '{}' --trace '{}'",
        env!("CARGO_BIN_EXE_mjcontrol"),
        s(&actions),
        s(&trace)
    );
    let out = Command::new("sh").args(["-c", &script]).output().unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("too large") && err.contains("t.csv.partial"),
        "{err}"
    );
    let text = std::fs::read_to_string(partial_of(&trace)).unwrap();
    assert!(text.len() <= 64 * 1024 && text.ends_with('\n'));
    let kept = Trace::read(&partial_of(&trace)).unwrap();
    assert!(!kept.rows.is_empty());
}

#[test]
fn adapt_under_a_file_size_limit_is_a_write_error_and_leaves_nothing() {
    let dir = scratch("fsize-adapt");
    // 200 KB of comments: past a 64 KiB limit.
    let model = dir.join("m.xml");
    let comments = "<!-- padding padding padding padding padding padding -->\n".repeat(4000);
    std::fs::write(&model, format!("<mujoco>{comments}<worldbody/></mujoco>")).unwrap();
    let out_path = dir.join("o.xml");
    let script = format!(
        "ulimit -f 64; exec '{}' adapt '{}' '{}'",
        env!("CARGO_BIN_EXE_mjcontrol"),
        s(&model),
        s(&out_path)
    );
    // Before, SIGXFSZ killed adapt and left a 64 KiB o.xml.partial.
    let out = Command::new("sh").args(["-c", &script]).output().unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("too large") && err.contains("o.xml.partial"),
        "{err}"
    );
    assert!(!out_path.exists() && !partial_of(&out_path).exists());
}

#[test]
fn signals_stop_a_render_and_leave_no_file() {
    let dir = scratch("render-signal");
    let actions = dir.join("actions.csv");
    arm_actions(&actions, 400, 0);
    let trace = dir.join("trace.csv");
    assert!(replay_arm(&actions, &trace, &[]).status.success());
    let model = format!("{ASSETS}/arm7.xml");
    for (signal, code) in [("INT", 130), ("TERM", 143), ("HUP", 129)] {
        let gif = dir.join(format!("{signal}.gif"));
        let args = [
            "render",
            "--model",
            &model,
            "--trace",
            s(&trace),
            "--out",
            s(&gif),
            "--fps",
            "50",
        ];
        let out = signal_when_written("", &args, &partial_of(&gif), signal);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(code), "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.contains(&format!("interrupted by SIG{signal}"))
                && err.contains("no file was written"),
            "{err}"
        );
        assert!(!gif.exists() && !partial_of(&gif).exists());
    }
}

#[test]
fn ctrl_c_during_the_demos_animation_stops_the_demo() {
    let dir = scratch("demo-signal");
    let gif = dir.join("mjcontrol-demo.gif");
    let out = signal_when_written(
        "",
        &["demo", "--out-dir", s(&dir)],
        &partial_of(&gif),
        "INT",
    );
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(
        err.contains("interrupted by SIGINT") && err.contains("no file was written"),
        "{err}"
    );
    assert!(!gif.exists() && !partial_of(&gif).exists());
    assert!(dir.join("mjcontrol-demo.csv").exists());
}

#[test]
fn sigterm_stops_a_replay_at_a_policy_step() {
    interrupt_a_long_replay("TERM", 143);
}

/// An actions file of `steps` rows for the 7-joint arm, different for
/// each `seed`.
fn arm_actions(path: &Path, steps: usize, seed: usize) {
    let mut text = String::new();
    for k in 0..steps {
        let row: Vec<String> = (0..7)
            .map(|i| format!("{:.4}", 0.8 * (0.7 * (k + 3 * seed + i) as f64).sin()))
            .collect();
        text += &row.join(",");
        text += "\n";
    }
    std::fs::write(path, text).unwrap();
}

/// `mjcontrol rollout` on `model` and `config` (under assets/) with
/// `args` after them.
fn rollout(model: &str, config: &str, args: &[&str]) -> Output {
    let (model, config) = (
        format!("{ASSETS}/{model}"),
        format!("{ASSETS}/configs/{config}"),
    );
    let mut all = vec!["rollout", "--model", &model, "--config", &config];
    all.extend_from_slice(args);
    mjcontrol(&all)
}

fn rollout_arm(args: &[&str]) -> Output {
    rollout("arm7.xml", "arm.json", args)
}

/// The files in `dir` but the rollout's manifests, sorted.
fn traces_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|name| !(name.starts_with("manifest") && name.ends_with(".jsonl")))
        .collect();
    names.sort();
    names
}

#[test]
fn rollout_traces_are_the_bytes_replay_writes() {
    let dir = scratch("rollout-bytes");
    let actions = dir.join("actions");
    std::fs::create_dir(&actions).unwrap();
    let steps = [3, 7, 2, 5];
    for (seed, n) in steps.iter().enumerate() {
        arm_actions(&actions.join(format!("ep{seed}.csv")), *n, seed);
    }
    std::fs::write(actions.join("notes.txt"), "not an episode\n").unwrap();
    // Each file alone through `replay`, with the same options.
    let mut expected = Vec::new();
    for seed in 0..steps.len() {
        let trace = dir.join(format!("replay-ep{seed}.csv"));
        let file = actions.join(format!("ep{seed}.csv"));
        let out = replay_arm(&file, &trace, &["--keyframe", "home"]);
        assert!(out.status.success(), "{}", stderr(&out));
        expected.push(std::fs::read(&trace).unwrap());
    }
    for threads in ["1", "2"] {
        let out_dir = dir.join(format!("out-{threads}/nested"));
        let out = rollout_arm(&[
            "--actions",
            s(&actions),
            "--out",
            s(&out_dir),
            "--keyframe",
            "home",
            "--threads",
            threads,
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        let said = String::from_utf8_lossy(&out.stdout);
        let total: usize = steps.iter().sum::<usize>() * 25;
        assert!(
            said.starts_with(&format!(
                "rollout: 4 episodes, 0 failed, {total} substeps in"
            )),
            "{said}"
        );
        assert_eq!(
            traces_in(&out_dir),
            ["ep0.csv", "ep1.csv", "ep2.csv", "ep3.csv"]
        );
        for (seed, bytes) in expected.iter().enumerate() {
            let got = std::fs::read(out_dir.join(format!("ep{seed}.csv"))).unwrap();
            assert!(got == *bytes, "ep{seed} with {threads} threads");
        }
        // Again without --force: refused before anything runs.
        let out = rollout_arm(&["--actions", s(&actions), "--out", s(&out_dir)]);
        assert_one_error(&out, &["ep0.csv exists", "--force"]);
    }
}

#[test]
fn rollout_on_the_mobile_manipulator_matches_replay() {
    let dir = scratch("rollout-mm");
    let mut files = Vec::new();
    for seed in 0..3 {
        let file = dir.join(format!("mm{seed}.csv"));
        let mut text = String::new();
        for k in 0..(2 + seed) {
            let row: Vec<String> = (0..10)
                .map(|i| format!("{:.3}", 0.5 * ((k * 5 + i + seed) as f64).cos()))
                .collect();
            text += &(row.join(",") + "\n");
        }
        std::fs::write(&file, text).unwrap();
        files.push(file);
    }
    let (model, config) = (
        format!("{ASSETS}/mobile_manipulator.xml"),
        format!("{ASSETS}/configs/mobile_manipulator.json"),
    );
    let out_dir = dir.join("out");
    let mut args = vec!["--actions"];
    args.extend(files.iter().map(|f| s(f)));
    args.extend(["--out", s(&out_dir), "--keyframe", "home", "--threads", "2"]);
    let out = rollout("mobile_manipulator.xml", "mobile_manipulator.json", &args);
    assert!(out.status.success(), "{}", stderr(&out));
    for (seed, file) in files.iter().enumerate() {
        let trace = dir.join(format!("replay{seed}.csv"));
        let out = mjcontrol(&[
            "replay",
            "--model",
            &model,
            "--config",
            &config,
            "--actions",
            s(file),
            "--trace",
            s(&trace),
            "--keyframe",
            "home",
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        let got = std::fs::read(out_dir.join(format!("mm{seed}.csv"))).unwrap();
        assert!(got == std::fs::read(&trace).unwrap(), "mm{seed}");
    }
}

#[test]
fn rollout_shards_split_the_sorted_episodes() {
    let dir = scratch("rollout-shards");
    let (one, two) = (dir.join("d1"), dir.join("d2"));
    std::fs::create_dir(&one).unwrap();
    std::fs::create_dir(&two).unwrap();
    // Sorted by path: d1/a, d1/b, d1/c, d2/d, d2/e; given out of order,
    // a directory mixed with files.
    for (seed, name) in ["c", "a", "b"].iter().enumerate() {
        arm_actions(&one.join(format!("{name}.csv")), 2 + seed, seed);
    }
    arm_actions(&two.join("e.csv"), 3, 7);
    arm_actions(&two.join("d.csv"), 1, 8);
    let (e, d) = (two.join("e.csv"), two.join("d.csv"));
    let inputs = [s(&e), s(&one), s(&d)];
    let whole = dir.join("whole");
    let mut args = vec!["--actions"];
    args.extend(inputs);
    args.extend(["--out", s(&whole)]);
    let out = rollout_arm(&args);
    assert!(out.status.success(), "{}", stderr(&out));
    let all = ["a.csv", "b.csv", "c.csv", "d.csv", "e.csv"];
    assert_eq!(traces_in(&whole), all);

    let expected: [&[&str]; 3] = [&["a.csv", "d.csv"], &["b.csv", "e.csv"], &["c.csv"]];
    let shared = dir.join("shared");
    for (i, names) in expected.iter().enumerate() {
        let shard = format!("{i}/3");
        let own = dir.join(format!("shard{i}"));
        for out_dir in [&own, &shared] {
            let mut args = vec!["--actions"];
            args.extend(inputs);
            args.extend(["--out", s(out_dir), "--shard", &shard]);
            let out = rollout_arm(&args);
            assert!(out.status.success(), "{shard}: {}", stderr(&out));
            let said = String::from_utf8_lossy(&out.stdout);
            assert!(said.contains(&format!("(shard {shard} of 5)")), "{said}");
        }
        assert_eq!(traces_in(&own), *names, "shard {shard}");
    }
    // The shards together are the whole rollout, byte for byte.
    assert_eq!(traces_in(&shared), all);
    for name in all {
        let (a, b) = (whole.join(name), shared.join(name));
        assert!(
            std::fs::read(a).unwrap() == std::fs::read(b).unwrap(),
            "{name}"
        );
    }
    // More shards than episodes: the last ones run none.
    let out_dir = dir.join("none");
    let out = rollout_arm(&["--actions", s(&one), "--out", s(&out_dir), "--shard", "5/6"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("rollout: 0 episodes"));
}

/// The manifest's lines, each a JSON object.
fn manifest_lines(path: &Path) -> Vec<serde_json::Value> {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.is_empty() || text.ends_with('\n'), "whole lines");
    text.lines()
        .map(|line| serde_json::from_str(line).unwrap())
        .collect()
}

/// The SHA-256 of a file by coreutils' `sha256sum`.
fn sha256sum(path: &Path) -> String {
    let out = Command::new("sha256sum").arg(path).output().unwrap();
    assert!(out.status.success());
    String::from_utf8(out.stdout).unwrap()[..64].to_owned()
}

#[test]
fn rollout_resume_keeps_finished_episodes_and_reruns_the_rest() {
    let dir = scratch("rollout-resume");
    let actions = dir.join("actions");
    std::fs::create_dir(&actions).unwrap();
    for (seed, name) in ["a", "b", "c", "d"].iter().enumerate() {
        arm_actions(&actions.join(format!("{name}.csv")), 3, seed);
    }
    let (first, out_dir) = (dir.join("first"), dir.join("out"));
    for target in [&first, &out_dir] {
        let out = rollout_arm(&[
            "--actions",
            s(&actions),
            "--out",
            s(target),
            "--threads",
            "2",
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
    }
    let sorted = |path: &Path| {
        let mut lines: Vec<String> = std::fs::read_to_string(path)
            .unwrap()
            .lines()
            .map(str::to_owned)
            .collect();
        lines.sort();
        lines
    };
    let same_as_first = || {
        for name in ["a", "b", "c", "d"] {
            let file = format!("{name}.csv");
            assert_eq!(
                std::fs::read(out_dir.join(&file)).unwrap(),
                std::fs::read(first.join(&file)).unwrap(),
                "{file}"
            );
        }
        assert_eq!(
            sorted(&out_dir.join("manifest.jsonl")),
            sorted(&first.join("manifest.jsonl"))
        );
    };
    // b's trace changed since, c's is gone: they run again, a and d do not.
    std::fs::write(out_dir.join("b.csv"), "changed\n").unwrap();
    std::fs::remove_file(out_dir.join("c.csv")).unwrap();
    let out = rollout_arm(&["--actions", s(&actions), "--out", s(&out_dir), "--resume"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(
        said.contains("resuming: 2 episodes kept from") && said.contains("2 episodes to run"),
        "{said}"
    );
    same_as_first();
    // A killed run leaves the manifest's .partial, its last line maybe cut.
    let manifest = out_dir.join("manifest.jsonl");
    let text = std::fs::read_to_string(&manifest).unwrap();
    std::fs::remove_file(&manifest).unwrap();
    std::fs::write(
        out_dir.join("manifest.jsonl.partial"),
        &text[..text.len() - 10],
    )
    .unwrap();
    let out = rollout_arm(&["--actions", s(&actions), "--out", s(&out_dir), "--resume"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(
        said.contains("3 episodes kept from")
            && said.contains("manifest.jsonl.partial (1 of its lines not), 1 episode to run"),
        "{said}"
    );
    same_as_first();
    assert!(!out_dir.join("manifest.jsonl.partial").exists());
}

#[test]
fn rollout_writes_a_manifest_and_each_shard_its_own() {
    let dir = scratch("rollout-manifest");
    let actions = dir.join("actions");
    std::fs::create_dir(&actions).unwrap();
    for (seed, name) in ["a", "b", "d"].iter().enumerate() {
        arm_actions(&actions.join(format!("{name}.csv")), 2 + seed, seed);
    }
    // c has rows of 3 values, not 7: it fails.
    std::fs::write(actions.join("c.csv"), "0,0,0\n").unwrap();
    let out_dir = dir.join("out");
    let out = rollout_arm(&["--actions", s(&actions), "--out", s(&out_dir)]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let manifest = out_dir.join("manifest.jsonl");
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(
        said.contains(&format!("manifest {}", s(&manifest))),
        "{said}"
    );
    let lines = manifest_lines(&manifest);
    assert_eq!(lines.len(), 4);
    let mut episodes: Vec<&str> = lines
        .iter()
        .map(|l| l["episode"].as_str().unwrap())
        .collect();
    episodes.sort();
    assert_eq!(episodes, ["a", "b", "c", "d"]);
    for line in &lines {
        let episode = line["episode"].as_str().unwrap();
        let given = actions.join(format!("{episode}.csv"));
        assert_eq!(line["actions"], s(&given));
        if episode == "c" {
            assert_eq!(line["status"], "failed");
            assert_eq!(line["trace"], serde_json::Value::Null);
            assert_eq!(line["policy_steps"], 0);
            let error = line["error"].as_str().unwrap();
            assert!(
                error.contains("line 1") && error.contains("7 values"),
                "{error}"
            );
            continue;
        }
        let steps = line["policy_steps"].as_u64().unwrap() as usize;
        let trace = out_dir.join(line["trace"].as_str().unwrap());
        assert_eq!(line["status"], "ok");
        assert_eq!(trace, out_dir.join(format!("{episode}.csv")));
        assert_eq!(line["sha256"].as_str().unwrap(), sha256sum(&trace));
        assert_eq!(Trace::read(&trace).unwrap().rows.len(), steps * 25);
        assert_eq!(line["substeps"], steps * 25);
        assert_eq!(
            steps,
            std::fs::read_to_string(&given).unwrap().lines().count()
        );
        assert!(line.get("error").is_none(), "{line}");
    }
    // Again, without --force: refused, the manifest kept.
    std::fs::remove_file(out_dir.join("a.csv")).unwrap();
    std::fs::remove_file(out_dir.join("b.csv")).unwrap();
    std::fs::remove_file(out_dir.join("d.csv")).unwrap();
    let before = std::fs::read(&manifest).unwrap();
    let out = rollout_arm(&["--actions", s(&actions), "--out", s(&out_dir)]);
    assert_one_error(&out, &["manifest.jsonl exists", "--force"]);
    assert!(std::fs::read(&manifest).unwrap() == before);

    // Two shards into one directory: a manifest each, together every
    // episode once, the same traces.
    std::fs::remove_file(actions.join("c.csv")).unwrap();
    let shared = dir.join("shared");
    let mut seen = Vec::new();
    for i in 0..2 {
        let shard = format!("{i}/2");
        let args = [
            "--actions",
            s(&actions),
            "--out",
            s(&shared),
            "--shard",
            &shard,
        ];
        let out = rollout_arm(&args);
        assert!(out.status.success(), "{}", stderr(&out));
        let own = shared.join(format!("manifest-{i}-of-2.jsonl"));
        for line in manifest_lines(&own) {
            assert_eq!(line["status"], "ok");
            let trace = shared.join(line["trace"].as_str().unwrap());
            assert_eq!(line["sha256"].as_str().unwrap(), sha256sum(&trace));
            seen.push(line["episode"].as_str().unwrap().to_owned());
        }
    }
    assert!(!shared.join("manifest.jsonl").exists());
    seen.sort();
    assert_eq!(seen, ["a", "b", "d"]);
    // A shard with no episode writes an empty manifest: the gather sees it ran.
    let out = rollout_arm(&[
        "--actions",
        s(&actions),
        "--out",
        s(&shared),
        "--shard",
        "4/5",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(manifest_lines(&shared.join("manifest-4-of-5.jsonl")).is_empty());
}

#[test]
fn a_failed_episode_is_reported_and_the_others_finish() {
    // The tiny stack overflows once the falling box lands (after about
    // 0.28 s): a 2-step episode ends before, a 200-step one fails there.
    let dir = scratch("rollout-fail");
    let model = dir.join("tiny_stack.xml");
    std::fs::write(&model, support::TINY_STACK_DROP).unwrap();
    let config = dir.join("c.json");
    std::fs::write(
        &config,
        r#"{"type": "JOINT_VELOCITY", "actuators": ["lift"]}"#,
    )
    .unwrap();
    let actions = dir.join("actions");
    std::fs::create_dir(&actions).unwrap();
    std::fs::write(actions.join("a_short.csv"), "0.5\n-0.5\n").unwrap();
    std::fs::write(actions.join("b_long.csv"), "0\n".repeat(200)).unwrap();
    std::fs::write(actions.join("c_wide.csv"), "0,0\n").unwrap();
    std::fs::write(actions.join("d_short.csv"), "0.2\n").unwrap();
    let out_dir = dir.join("out");
    for threads in ["1", "2"] {
        let _ = std::fs::remove_dir_all(&out_dir);
        let out = mjcontrol(&[
            "rollout",
            "--model",
            s(&model),
            "--config",
            s(&config),
            "--actions",
            s(&actions),
            "--out",
            s(&out_dir),
            "--threads",
            threads,
        ]);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(1), "{err}");
        let lines: Vec<&str> = err.lines().collect();
        assert_eq!(lines.len(), 2, "{err}");
        let long = format!("error: {}: ", s(&actions.join("b_long.csv")));
        assert!(lines[0].starts_with(&long), "{err}");
        assert!(
            lines[0].contains("Stack overflow") && lines[0].contains("b_long.csv.partial"),
            "{err}"
        );
        let wide = format!("error: {}: ", s(&actions.join("c_wide.csv")));
        assert!(lines[1].starts_with(&wide), "{err}");
        assert!(lines[1].contains("expected 1 values per row"), "{err}");
        let said = String::from_utf8_lossy(&out.stdout);
        assert!(said.starts_with("rollout: 4 episodes, 2 failed"), "{said}");
        // The others' traces are complete; the failed run keeps whole rows.
        assert_eq!(
            traces_in(&out_dir),
            ["a_short.csv", "b_long.csv.partial", "d_short.csv"]
        );
        assert_eq!(
            Trace::read(&out_dir.join("a_short.csv"))
                .unwrap()
                .rows
                .len(),
            2 * 25
        );
        assert_eq!(
            Trace::read(&out_dir.join("d_short.csv"))
                .unwrap()
                .rows
                .len(),
            25
        );
        let kept = Trace::read(&out_dir.join("b_long.csv.partial")).unwrap();
        assert!(!kept.rows.is_empty());
        let text = std::fs::read_to_string(out_dir.join("b_long.csv.partial")).unwrap();
        assert_eq!(text.lines().count(), kept.rows.len() + 1, "whole rows");
        assert!(
            lines[0].contains(&format!("the {} rows so far", kept.rows.len())),
            "{err}"
        );
    }
    // The same episode alone through `replay`: the same bytes.
    let trace = dir.join("alone.csv");
    let out = mjcontrol(&[
        "replay",
        "--model",
        s(&model),
        "--config",
        s(&config),
        "--actions",
        s(&actions.join("a_short.csv")),
        "--trace",
        s(&trace),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let rolled = std::fs::read(out_dir.join("a_short.csv")).unwrap();
    assert!(rolled == std::fs::read(&trace).unwrap());
}

#[test]
fn a_worker_thread_that_cannot_start_is_an_error_not_a_panic() {
    let dir = scratch("no-threads");
    let episodes = dir.join("episodes");
    std::fs::create_dir_all(&episodes).unwrap();
    arm_actions(&episodes.join("a.csv"), 3, 1);
    arm_actions(&episodes.join("b.csv"), 3, 2);
    let out_dir = dir.join("traces");
    // A thread stack no machine can map: every spawn fails, as under a
    // process or memory limit.
    let out = Command::new(env!("CARGO_BIN_EXE_mjcontrol"))
        .args(["rollout", "--model", &format!("{ASSETS}/arm7.xml")])
        .args(["--config", &format!("{ASSETS}/configs/arm.json")])
        .args([
            "--actions",
            s(&episodes),
            "--out",
            s(&out_dir),
            "--threads",
            "2",
        ])
        .env("RUST_MIN_STACK", "100000000000000")
        .output()
        .unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with("error: cannot start worker thread 1 of 2")
            && err.contains("no episode ran"),
        "{err}"
    );
    assert!(traces_in(&out_dir).is_empty());
}

#[test]
fn bad_rollout_inputs_give_one_line_and_write_nothing() {
    let dir = scratch("rollout-bad");
    let (one, two) = (dir.join("d1"), dir.join("d2"));
    std::fs::create_dir(&one).unwrap();
    std::fs::create_dir(&two).unwrap();
    arm_actions(&one.join("a.csv"), 2, 0);
    arm_actions(&one.join("b.csv"), 2, 1);
    arm_actions(&two.join("a.csv"), 2, 2);
    let empty = dir.join("empty");
    std::fs::create_dir(&empty).unwrap();
    std::fs::write(empty.join("a.txt"), "0,0,0,0,0,0,0\n").unwrap();
    let file = dir.join("file");
    std::fs::write(&file, "a file\n").unwrap();
    let out_dir = dir.join("out");
    let (a1, a2, ones) = (one.join("a.csv"), two.join("a.csv"), s(&one));
    let missing = dir.join("missing.csv");
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (
            vec!["--actions", ones, "--shard", "2/2"],
            vec!["--shard", "I/N", "0 <= I < N"],
        ),
        (vec!["--actions", ones, "--shard", "0/0"], vec!["I/N"]),
        (vec!["--actions", ones, "--shard", "-1/2"], vec!["I/N"]),
        (vec!["--actions", ones, "--shard", "1"], vec!["I/N"]),
        (vec!["--actions", ones, "--shard", "a/b"], vec!["I/N"]),
        (vec!["--actions", ones, "--shard", "0/2/3"], vec!["I/N"]),
        (
            vec!["--actions", ones, "--threads", "0"],
            vec!["--threads 0"],
        ),
        (vec!["--actions", ones, "--control-freq", "7"], vec![]),
        (vec!["--actions", ones, "--keyframe", "nope"], vec!["nope"]),
        (
            vec!["--actions", ones, s(&two)],
            vec![s(&a1), s(&a2), "same stem", "a.csv"],
        ),
        (vec!["--actions", s(&a1), s(&a1)], vec!["given twice"]),
        (vec!["--actions", s(&empty)], vec!["holds no *.csv file"]),
        (
            vec!["--actions", s(&missing)],
            vec!["cannot read the actions", "missing.csv"],
        ),
        // The input is never the output.
        (
            vec!["--actions", ones, "--out", ones, "--force"],
            vec!["is the input"],
        ),
        (
            vec!["--actions", ones, "--out", s(&file)],
            vec!["not a directory"],
        ),
    ];
    for (args, expected) in cases {
        let mut all = args.clone();
        if !all.contains(&"--out") {
            all.extend(["--out", s(&out_dir)]);
        }
        let out = rollout_arm(&all);
        assert_one_error(&out, &expected);
        assert!(!out_dir.exists(), "{args:?}");
    }
    let out = rollout(
        "nowhere.xml",
        "arm.json",
        &["--actions", ones, "--out", s(&out_dir)],
    );
    assert_one_error(&out, &["cannot read the model file"]);
    assert!(!out_dir.exists());
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "a file\n");
    assert_eq!(traces_in(&one), ["a.csv", "b.csv"]);
}

/// Starts a rollout of three long episodes on two threads, sends
/// `signal` once two traces have rows, and checks the stop: the exit
/// status, one line saying so, the running episodes' `.partial` files of
/// whole policy steps, the third not started.
fn interrupt_a_long_rollout(signal: &str, code: i32) {
    let dir = scratch(&format!("rollout-signal-{signal}"));
    let actions = dir.join("actions");
    std::fs::create_dir(&actions).unwrap();
    let rows = "0.3,0,0,-0.2,0,0,0.1\n".repeat(200_000);
    for name in ["a", "b", "c"] {
        std::fs::write(actions.join(format!("{name}.csv")), &rows).unwrap();
    }
    let out_dir = dir.join("out");
    let partials = [out_dir.join("a.csv.partial"), out_dir.join("b.csv.partial")];
    let child = Command::new(env!("CARGO_BIN_EXE_mjcontrol"))
        .args(["rollout", "--model", &format!("{ASSETS}/arm7.xml")])
        .args(["--config", &format!("{ASSETS}/configs/arm.json")])
        .args(["--actions", s(&actions), "--out", s(&out_dir)])
        .args(["--threads", "2"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(30);
    while partials
        .iter()
        .any(|p| std::fs::metadata(p).map_or(0, |m| m.len()) < 100_000)
    {
        assert!(std::time::Instant::now() < deadline, "no rows written");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let sent = Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status();
    assert!(sent.unwrap().success());
    let out = child.wait_with_output().unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(code), "{err}");
    // Progress lines aside, one line.
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| !l.starts_with("rollout: "))
        .collect();
    assert_eq!(lines.len(), 1, "{err}");
    assert!(
        lines[0].starts_with(&format!("error: interrupted by SIG{signal}")),
        "{err}"
    );
    assert!(
        lines[0].contains("0 of 3 episodes complete")
            && lines[0].contains("2 stopped at a policy step")
            && lines[0].contains("1 not started"),
        "{err}"
    );
    for partial in &partials {
        assert!(lines[0].contains(s(partial)), "{err}");
        let text = std::fs::read_to_string(partial).unwrap();
        assert!(text.ends_with('\n'), "ends at a row boundary");
        let kept = Trace::read(partial).unwrap();
        assert!(!kept.rows.is_empty());
        assert_eq!(kept.rows.len() % 25, 0, "whole policy steps");
    }
    assert_eq!(traces_in(&out_dir), ["a.csv.partial", "b.csv.partial"]);
}

#[test]
fn sigint_stops_a_rollout_at_a_policy_step() {
    interrupt_a_long_rollout("INT", 130);
}

#[test]
fn sigterm_stops_a_rollout_at_a_policy_step() {
    interrupt_a_long_rollout("TERM", 143);
}

/// A 1 s trace of the arm (20 policy steps at 20 Hz, 25 substeps each:
/// rows at 0 to 0.998 s) in `dir`.
fn arm_trace(dir: &Path) -> PathBuf {
    let (actions, trace) = (dir.join("actions.csv"), dir.join("trace.csv"));
    arm_actions(&actions, 20, 0);
    let out = replay_arm(&actions, &trace, &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    trace
}

/// `render` of an arm trace, 96x72 unless `extra` sets a size.
fn render_arm(trace: &Path, out: &Path, extra: &[&str]) -> Output {
    let model = format!("{ASSETS}/arm7.xml");
    let mut args = vec![
        "render",
        "--model",
        &model,
        "--trace",
        s(trace),
        "--out",
        s(out),
    ];
    for (option, default) in [("--width", "96"), ("--height", "72")] {
        if !extra.contains(&option) {
            args.extend([option, default]);
        }
    }
    args.extend_from_slice(extra);
    mjcontrol(&args)
}

#[test]
fn render_writes_a_gif_of_the_trace_and_a_png_of_one_moment() {
    let dir = scratch("render");
    let trace = arm_trace(&dir);

    // 10 frames a second over rows 0 to 0.998 s: frames at 0, 0.1, ... 0.9.
    let gif = dir.join("arm.gif");
    let out = render_arm(&trace, &gif, &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("rendered 10 frames") && text.contains("96x72"),
        "{text}"
    );
    let mut decoder = gif::DecodeOptions::new()
        .read_info(std::fs::File::open(&gif).unwrap())
        .unwrap();
    assert_eq!((decoder.width(), decoder.height()), (96, 72));
    let mut frames = 0;
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        assert_eq!(frame.delay, 10, "hundredths of a second at 10 fps");
        frames += 1;
    }
    assert_eq!(frames, 10);
    assert!(!partial_of(&gif).exists());

    // The arm moves: PNGs of the first and the last row differ; --time
    // picks the last row at or before it.
    let (first, last) = (dir.join("first.png"), dir.join("last.png"));
    let out = render_arm(&trace, &first, &["--time", "0"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("t = 0.000 to 0.000 s"));
    let out = render_arm(&trace, &last, &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("t = 0.998 to 0.998 s"));
    let (a, b) = (
        std::fs::read(&first).unwrap(),
        std::fs::read(&last).unwrap(),
    );
    assert!(a.starts_with(b"\x89PNG") && b.starts_with(b"\x89PNG"));
    assert_ne!(a, b);

    // Each camera option is taken: a model camera that does not exist is
    // named with the model's cameras, a free camera's angle changes the
    // picture.
    let out = render_arm(&trace, &dir.join("side.png"), &["--azimuth", "90"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_ne!(std::fs::read(dir.join("side.png")).unwrap(), b);
    let out = render_arm(&trace, &dir.join("tracked.png"), &["--track", "link7"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let out = render_arm(&trace, &dir.join("hand.png"), &["--track", "hand"]);
    assert_one_error(&out, &["no body named \"hand\"", "\"link7\""]);
}

#[test]
fn bad_render_inputs_give_one_line_and_write_nothing() {
    let dir = scratch("render-bad");
    let trace = arm_trace(&dir);
    let png = dir.join("out.png");
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (
            vec!["--camera", "front"],
            vec!["no camera named \"front\"", "(none)"],
        ),
        (vec!["--width", "0"], vec!["frame size 0x72", "1 to 4096"]),
        (
            vec!["--height", "5000"],
            vec!["frame size 96x5000", "1 to 4096"],
        ),
        (vec!["--distance", "-1"], vec!["distance -1", "positive"]),
        (
            vec!["--time", "3"],
            vec!["time 3", "covers times 0 to 0.998"],
        ),
        (vec!["--elevation", "NaN"], vec!["elevation NaN", "finite"]),
        // Negative numbers reach the checks without the `=` form.
        (
            vec!["--time", "-1"],
            vec!["time -1", "covers times 0 to 0.998"],
        ),
        (
            vec!["--geom-groups", "1,7"],
            vec!["--geom-groups", "group \"7\"", "0 to 5", "all or none"],
        ),
        (
            vec!["--site-groups", "x"],
            vec!["--site-groups", "group \"x\"", "0 to 5"],
        ),
    ];
    for (extra, expected) in cases {
        let out = render_arm(&trace, &png, &extra);
        assert_one_error(&out, &expected);
        assert!(!png.exists() && !partial_of(&png).exists(), "{extra:?}");
    }
    let out = render_arm(&trace, &dir.join("out.gif"), &["--fps", "100"]);
    assert_one_error(&out, &["frame rate 100", "1 to 50"]);
    let out = render_arm(&trace, &dir.join("out.gif"), &["--fps", "-5"]);
    assert_one_error(&out, &["frame rate -5", "1 to 50"]);
    let out = render_arm(&trace, &dir.join("out.gif"), &["--time", "0.5"]);
    assert_one_error(&out, &["--time", ".png"]);
    let out = render_arm(&trace, &dir.join("out.jpg"), &[]);
    assert_one_error(&out, &["out.jpg", ".gif", ".png"]);
    assert!(!dir.join("out.gif").exists() && !dir.join("out.jpg").exists());

    // A trace of another model (its column count).
    let model = format!("{ASSETS}/mobile_manipulator.xml");
    let out = mjcontrol(&[
        "render",
        "--model",
        &model,
        "--trace",
        s(&trace),
        "--out",
        s(&png),
    ]);
    assert_one_error(&out, &["nq, nv, nu = (7, 7, 7)", "(10, 10, 10)"]);
    assert!(!png.exists());

    // A row whose positions are not numbers is refused, not drawn.
    let nan = dir.join("nan.csv");
    let mut values = vec!["0".to_string(); 3 + 21];
    values[3 + 2] = "NaN".into();
    std::fs::write(
        &nan,
        format!(
            "{}\n{}\n",
            trace_header::<&str>(7, 7, 7, &[]),
            values.join(",")
        ),
    )
    .unwrap();
    let out = render_arm(&nan, &png, &[]);
    assert_one_error(
        &out,
        &["nan.csv: the qpos of the row at time 0", "entry 2 is NaN"],
    );
    assert!(!png.exists() && !partial_of(&png).exists());
    // So is one beyond MuJoCo's bound on a state (it drew an empty floor).
    let huge = dir.join("huge.csv");
    values[3 + 2] = "1e300".into();
    std::fs::write(
        &huge,
        format!(
            "{}\n{}\n",
            trace_header::<&str>(7, 7, 7, &[]),
            values.join(",")
        ),
    )
    .unwrap();
    let out = render_arm(&huge, &png, &[]);
    assert_one_error(
        &out,
        &[
            "huge.csv: the qpos of the row at time 0",
            "entry 2 is 1e300",
            "1e10",
        ],
    );
    assert!(!png.exists() && !partial_of(&png).exists());

    // An existing output is kept without --force, replaced with it.
    std::fs::write(&png, "an earlier picture").unwrap();
    let out = render_arm(&trace, &png, &[]);
    assert_one_error(&out, &["out.png", "--force"]);
    assert_eq!(std::fs::read_to_string(&png).unwrap(), "an earlier picture");
    let out = render_arm(&trace, &png, &["--force"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
}

#[test]
fn without_egl_render_fails_clearly_and_the_demo_still_succeeds() {
    // libglvnd's libEGL with no vendor library: EGL loads but has no
    // display, as on a machine without Mesa's EGL.
    let no_vendor = (
        "__EGL_VENDOR_LIBRARY_FILENAMES",
        "/nonexistent/egl_vendor.json",
    );
    let dir = scratch("render-no-egl");
    let trace = arm_trace(&dir);
    let png = dir.join("out.png");
    let model = format!("{ASSETS}/arm7.xml");
    let out = Command::new(env!("CARGO_BIN_EXE_mjcontrol"))
        .args([
            "render",
            "--model",
            &model,
            "--trace",
            s(&trace),
            "--out",
            s(&png),
        ])
        .env(no_vendor.0, no_vendor.1)
        .output()
        .unwrap();
    assert_one_error(
        &out,
        &[
            "cannot render offscreen",
            "libegl-mesa0",
            "scripts/setup.sh",
        ],
    );
    assert!(!png.exists() && !partial_of(&png).exists());

    let out = Command::new(env!("CARGO_BIN_EXE_mjcontrol"))
        .args(["demo", "--out-dir", s(&dir)])
        .env(no_vendor.0, no_vendor.1)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    let said: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with("no animation: "))
        .collect();
    assert_eq!(said.len(), 1, "{text}");
    assert!(said[0].contains("libegl-mesa0"), "{text}");
    assert!(dir.join("mjcontrol-demo.svg").exists());
    assert!(!dir.join("mjcontrol-demo.gif").exists());
}

#[test]
fn robosuites_default_config_replays_and_inspects_on_a_robosuite_named_model() {
    let dir = scratch("robosuite-default");
    let model = format!("{ASSETS}/mobile_manipulator_gripper.xml");
    let config = &format!("{DATA}/robosuite_default_pandaomron.json");
    let out = mjcontrol(&["inspect", "--model", &model, "--config", config]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    for expected in [
        "HYBRID_MOBILE_BASE, 11 action entries",
        "right          OSC_POSE",
        "torso          skipped",
        "9    right_gripper  grip",
        "10   mode",
    ] {
        assert!(text.contains(expected), "{expected:?} in {text}");
    }
    // 11 entries a row: arm 6, base 3, gripper 1, mode 1.
    let actions = dir.join("a.csv");
    let row = "0.2,0,0,0,0,0.1,0.3,0,0,1,-1\n";
    std::fs::write(&actions, row.repeat(4)).unwrap();
    let trace = dir.join("t.csv");
    let out = mjcontrol(&[
        "replay",
        "--model",
        &model,
        "--config",
        config,
        "--actions",
        s(&actions),
        "--trace",
        s(&trace),
        "--keyframe",
        "home",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(said.contains("skipped part \"torso\""), "{said}");
    let data = Trace::read(&trace).unwrap();
    assert_eq!(data.rows.len(), 4 * 25);
    // The targets: the arm's end-effector goal, the base's velocities; the
    // gripper has none.
    let eef: Vec<String> = ["x", "y", "z", "qw", "qx", "qy", "qz"]
        .iter()
        .map(|f| format!("cmd_right_eef_{f}"))
        .collect();
    assert_eq!(data.cmd_columns[..7], eef[..]);
    assert_eq!(
        data.cmd_columns[7..],
        ["cmd_qvel_0", "cmd_qvel_1", "cmd_qvel_2"]
    );
    // The first goal: the grip site moved 0.2 x 0.05 m along the arm base's
    // x axis (a delta in robosuite's "base" frame), from where it was.
    let mut sim = MjSim::from_xml_path(&model).unwrap();
    sim.qpos_mut().copy_from_slice(&data.rows[0].qpos);
    sim.forward().unwrap();
    let grip = sim
        .site_xpos(sim.model().site_id("gripper0_right_grip_site").unwrap())
        .unwrap();
    let base = sim
        .site_xmat(sim.model().site_id("robot0_right_center").unwrap())
        .unwrap();
    let expected = grip.coords + base * mjcontrol::nalgebra::Vector3::new(0.2 * 0.05, 0.0, 0.0);
    for i in 0..3 {
        assert!(
            (data.rows[0].cmd[i] - expected[i]).abs() < 1e-12,
            "{i}: {:?}",
            data.rows[0].cmd
        );
    }
    let q = &data.rows[0].cmd[3..7];
    let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    // A unit quaternion, of a goal orientation robosuite builds in single
    // precision (quat2mat in f32): unit to about 1e-7.
    assert!((norm - 1.0).abs() < 1e-6, "{q:?}");
    // The plot shows the goal.
    let svg = dir.join("t.svg");
    let out = mjcontrol(&[
        "plot",
        "--trace",
        s(&trace),
        "--out",
        s(&svg),
        "--model",
        &model,
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("right: end-effector goal"), "no goal panel");
    // A row of 10 is refused, naming the width.
    std::fs::write(&actions, "0,0,0,0,0,0,0,0,0,0\n").unwrap();
    let out = mjcontrol(&[
        "replay",
        "--model",
        &model,
        "--config",
        config,
        "--actions",
        s(&actions),
        "--trace",
        s(&dir.join("u.csv")),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("11"), "{}", stderr(&out));
}

#[test]
fn render_says_when_mujoco_drew_fewer_geoms_than_the_model_has() {
    // 10001 geoms: one more than the renderer's scene holds.
    let dir = scratch("many-geoms");
    let geoms: String = (0..10_001)
        .map(|i| {
            format!(
                r#"<geom type="box" size="0.01 0.01 0.01" pos="{} 0 0"/>"#,
                0.03 * (i % 100) as f64
            )
        })
        .collect();
    let model = dir.join("many.xml");
    std::fs::write(
        &model,
        format!(r#"<mujoco><worldbody>{geoms}<body><joint name="s" type="slide"/><geom size="0.1"/></body></worldbody></mujoco>"#),
    )
    .unwrap();
    let trace = dir.join("t.csv");
    std::fs::write(
        &trace,
        "policy_step,substep,time,qpos_0,qvel_0\n0,0,0,0,0\n",
    )
    .unwrap();
    let png = dir.join("t.png");
    let out = mjcontrol(&[
        "render",
        "--model",
        s(&model),
        "--trace",
        s(&trace),
        "--out",
        s(&png),
        "--width",
        "64",
        "--height",
        "48",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(
        said.contains("note: MuJoCo warned while rendering"),
        "{said}"
    );
    assert!(png.exists());
}

#[test]
fn a_rollout_of_one_episode_says_one_episode() {
    let dir = scratch("one-episode");
    let episodes = dir.join("episodes");
    std::fs::create_dir_all(&episodes).unwrap();
    arm_actions(&episodes.join("a.csv"), 2, 0);
    let out = rollout_arm(&["--actions", s(&episodes), "--out", s(&dir.join("traces"))]);
    assert!(out.status.success(), "{}", stderr(&out));
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(said.starts_with("rollout: 1 episode, 0 failed"), "{said}");
}

#[test]
fn fifos_are_refused_not_waited_on_included_or_read() {
    let dir = scratch("fifos");
    let fifo = dir.join("part.xml");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let model = dir.join("m.xml");
    std::fs::write(
        &model,
        r#"<mujoco><include file="part.xml"/><worldbody/></mujoco>"#,
    )
    .unwrap();
    // Before, MuJoCo's open() of the included FIFO waited for ever.
    let out = mjcontrol_within(20, &["inspect", "--model", s(&model)]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("part.xml") && err.contains("a FIFO"), "{err}");
    // The library's readers open without blocking too.
    let error = mjcontrol::files::read_actions(&fifo, 7).unwrap_err();
    assert!(error.chain().contains("a FIFO"), "{}", error.chain());
    let error = mjcontrol::trace::Trace::read(&fifo).unwrap_err();
    assert!(error.chain().contains("a FIFO"), "{}", error.chain());
}

#[test]
fn fifo_asset_files_are_refused_not_waited_on() {
    let dir = scratch("fifo-assets");
    for sub in ["meshes", "textures"] {
        std::fs::create_dir(dir.join(sub)).unwrap();
        assert!(Command::new("mkfifo")
            .arg(dir.join(sub).join("fifo"))
            .status()
            .unwrap()
            .success());
    }
    let png = format!("{}/docs/render.png", env!("CARGO_MANIFEST_DIR"));
    // Each file MuJoCo opens, found as MuJoCo finds it: meshdir for meshes,
    // skins and height fields, texturedir for textures and cube faces.
    let assets = [
        ("meshes", r#"<mesh name="m" file="fifo"/>"#.to_owned()),
        ("meshes", r#"<hfield name="h" file="fifo"/>"#.to_owned()),
        ("meshes", r#"<skin file="fifo"/>"#.to_owned()),
        (
            "textures",
            r#"<texture name="t" type="2d" file="fifo"/>"#.to_owned(),
        ),
        (
            "textures",
            format!(
                r#"<texture name="c" type="cube" fileleft="{png}" fileright="fifo" fileup="{png}" filedown="{png}" filefront="{png}" fileback="{png}"/>"#
            ),
        ),
    ];
    for (k, (sub, asset)) in assets.iter().enumerate() {
        let model = dir.join(format!("m{k}.xml"));
        let text = format!(
            r#"<mujoco><compiler meshdir="meshes" texturedir="textures/"/><asset>{asset}</asset><worldbody/></mujoco>"#
        );
        std::fs::write(&model, &text).unwrap();
        // Before, MuJoCo's fopen of the FIFO waited for ever.
        for args in [
            vec!["inspect", "--model", s(&model)],
            vec!["adapt", s(&model), s(&dir.join("out.xml")), "--force"],
        ] {
            let out = mjcontrol_within(20, &args);
            let err = stderr(&out);
            assert_eq!(out.status.code(), Some(1), "{asset}: {err}");
            let fifo = format!("{sub}/fifo");
            assert!(
                err.contains(&fifo) && err.contains("a FIFO"),
                "{asset}: {err}"
            );
        }
        // From a string too, files resolving against the current
        // directory: give the directory absolutely.
        let absolute = text.replace(
            r#"meshdir="meshes" texturedir="textures/""#,
            &format!(
                r#"meshdir="{0}/meshes" texturedir="{0}/textures""#,
                dir.display()
            ),
        );
        let (done, wait) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let _ = done.send(mjcontrol::MjModel::from_xml_str(&absolute).map(|_| ()));
        });
        let result = wait
            .recv_timeout(std::time::Duration::from_secs(20))
            .expect("from_xml_str returns, not waiting on the FIFO");
        let err = result.unwrap_err().chain();
        assert!(err.contains("a FIFO"), "{asset}: {err}");
    }
}

#[test]
fn a_plot_stops_when_asked_and_writes_nothing() {
    let dir = scratch("plot-stop");
    let (actions, trace) = (dir.join("a.csv"), dir.join("t.csv"));
    arm_actions(&actions, 200, 0);
    assert!(replay_arm(&actions, &trace, &[]).status.success());
    let err = mjcontrol::plot::trace_file_panels_until(&trace, None, || true).unwrap_err();
    assert!(matches!(err, mjcontrol::Error::Stopped { .. }), "{err:?}");
    assert!(err.to_string().contains("after 4096 rows"), "{err}");
    let read = mjcontrol::plot::trace_file_panels_until(&trace, None, || false).unwrap();
    assert_eq!(read.rows, 200 * 25);
}

#[test]
fn rollout_progress_counts_failed_episodes_apart_from_done_ones() {
    // One episode fails at once (a row of the wrong width), the other runs
    // for more than the 2 s between two plain progress lines.
    let dir = scratch("progress");
    let episodes = dir.join("episodes");
    std::fs::create_dir_all(&episodes).unwrap();
    std::fs::write(episodes.join("a_bad.csv"), "0,0\n").unwrap();
    std::fs::write(
        episodes.join("b_long.csv"),
        "0.3,0,0,-0.2,0,0,0.1\n".repeat(8000),
    )
    .unwrap();
    let out = rollout_arm(&[
        "--actions",
        s(&episodes),
        "--out",
        s(&dir.join("traces")),
        "--threads",
        "2",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    let progress: Vec<&str> = err.lines().filter(|l| l.starts_with("rollout: ")).collect();
    assert!(!progress.is_empty(), "no progress line: {err}");
    for line in progress {
        assert!(
            line.starts_with("rollout: 0/2 episodes done, 1 failed or stopped"),
            "{line}"
        );
    }
    // The long trace is large: not left behind.
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn inspect_with_a_config_that_does_not_resolve_prints_only_the_error() {
    let config = &format!("{DATA}/robosuite_default_panda.json");
    // arm7 has no robosuite names: the arm's grip site is not there.
    let out = mjcontrol(&[
        "inspect",
        "--model",
        &format!("{ASSETS}/arm7.xml"),
        "--config",
        config,
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        out.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let err = stderr(&out);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("part \"right\""), "{err}");
}

/// A file name holding a newline and an escape sequence reaches the
/// terminal escaped: it cannot forge an `error:` line of its own, nor
/// colour the terminal, on stderr or stdout.
#[test]
fn file_names_reach_the_terminal_with_control_characters_escaped() {
    let dir = scratch("escaped-names");
    let config = dir.join("c.json");
    std::fs::write(
        &config,
        r#"{"type": "JOINT_VELOCITY", "actuators": ["lift"]}"#,
    )
    .unwrap();
    let model = dir.join("m.xml");
    std::fs::write(&model, support::TINY_STACK_DROP).unwrap();
    let actions = dir.join("actions");
    std::fs::create_dir(&actions).unwrap();
    let name = "ok\nerror: forged\x1b[31m.csv";
    std::fs::write(actions.join(name), "0,0\n").unwrap();
    std::fs::write(actions.join("fine.csv"), "0.1\n").unwrap();
    let out_dir = dir.join("out\x1b[0m");
    let out = mjcontrol(&[
        "rollout",
        "--model",
        s(&model),
        "--config",
        s(&config),
        "--actions",
        s(&actions),
        "--out",
        s(&out_dir),
    ]);
    let (err, stdout) = (
        stderr(&out),
        String::from_utf8_lossy(&out.stdout).into_owned(),
    );
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        !err.contains('\x1b') && !stdout.contains('\x1b'),
        "{err}{stdout}"
    );
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "{err}");
    assert!(
        lines[0].contains("ok\\nerror: forged\\u{1b}[31m.csv"),
        "{err}"
    );
    assert!(stdout.contains("out\\u{1b}[0m"), "{stdout}");
}

/// Under a memory limit that leaves room for one sim of an 800 MB arena
/// but not two, the second worker cannot make its sim: it fails the one
/// episode it took and stops, and the first worker runs all the others
/// (before, it failed every episode it took, about half of them).
#[test]
fn a_worker_that_cannot_make_its_sim_takes_no_more_episodes() {
    let dir = scratch("worker-no-sim");
    let model = dir.join("m.xml");
    std::fs::write(
        &model,
        r#"<mujoco>
  <size nstack="100000000"/>
  <worldbody>
    <body><joint name="j" type="slide" axis="0 0 1"/><geom size="0.1"/></body>
  </worldbody>
  <actuator><velocity name="lift" joint="j" kv="10" ctrllimited="true" ctrlrange="-1 1"/></actuator>
</mujoco>"#,
    )
    .unwrap();
    let config = dir.join("c.json");
    std::fs::write(
        &config,
        r#"{"type": "JOINT_VELOCITY", "actuators": ["lift"]}"#,
    )
    .unwrap();
    let actions = dir.join("actions");
    std::fs::create_dir(&actions).unwrap();
    // Enough that the first worker cannot end them all before the second
    // has tried to make its sim.
    for k in 0..32 {
        std::fs::write(actions.join(format!("ep{k:02}.csv")), "0.1\n0.1\n").unwrap();
    }
    let script = format!(
        "ulimit -v 1150000 && exec '{}' rollout --model '{}' --config '{}' --actions '{}' \
         --out '{}' --threads 2 --control-freq 20",
        env!("CARGO_BIN_EXE_mjcontrol"),
        s(&model),
        s(&config),
        s(&actions),
        s(&dir.join("out"))
    );
    let out = Command::new("sh").args(["-c", &script]).output().unwrap();
    let (err, stdout) = (
        stderr(&out),
        String::from_utf8_lossy(&out.stdout).into_owned(),
    );
    assert_eq!(out.status.code(), Some(1), "{err}{stdout}");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "{err}");
    assert!(lines[0].contains("Could not allocate memory"), "{err}");
    assert!(stdout.contains("32 episodes, 1 failed"), "{stdout}");
}

#[test]
fn one_sigint_stops_a_render_whose_ffmpeg_hangs_and_leaves_it_not_running() {
    use std::time::{Duration, Instant};
    let dir = scratch("render-hung-ffmpeg");
    let trace = arm_trace(&dir);
    // An "ffmpeg" found on PATH that ignores SIGINT and SIGTERM and reads
    // nothing.
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let pid_file = dir.join("ffmpeg.pid");
    let ffmpeg = bin.join("ffmpeg");
    std::fs::write(
        &ffmpeg,
        format!(
            "#!/bin/sh\ntrap '' INT TERM\necho $$ > '{}'\nexec sleep 1000\n",
            pid_file.display()
        ),
    )
    .unwrap();
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&ffmpeg, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    let video = dir.join("run.mp4");
    let model = format!("{ASSETS}/arm7.xml");
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let mut child = Command::new(env!("CARGO_BIN_EXE_mjcontrol"))
        .args(["render", "--model", &model, "--trace", s(&trace)])
        .args(["--out", s(&video), "--width", "96", "--height", "72"])
        .env("PATH", path)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(30);
    let pid = loop {
        match std::fs::read_to_string(&pid_file) {
            Ok(pid) if pid.ends_with('\n') => break pid.trim().to_owned(),
            _ => {
                assert!(Instant::now() < deadline, "ffmpeg never started");
                std::thread::sleep(Duration::from_millis(10));
            }
        }
    };
    // Ten frames of 96x72 (20 KB each) are more than the pipe holds: the
    // render waits on ffmpeg when the signal comes.
    std::thread::sleep(Duration::from_millis(500));
    let sent = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    assert!(sent.unwrap().success());
    let deadline = Instant::now() + Duration::from_secs(20);
    while child.try_wait().unwrap().is_none() {
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = Command::new("kill").args(["-KILL", &pid]).status();
            panic!("one SIGINT did not stop render");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let out = child.wait_with_output().unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with("error: interrupted by SIGINT") && err.contains("no file was written"),
        "{err}"
    );
    assert!(
        !Path::new(&format!("/proc/{pid}")).exists(),
        "ffmpeg {pid} is still running"
    );
    assert!(!video.exists() && !partial_of(&video).exists());
}

/// A user's binary (`examples/my_mjcontrol.rs`, which `cargo test` builds
/// beside this binary) is the command line with the user's controller
/// type: its `replay` runs a config of type `JOINT_IMPEDANCE`, which the
/// stock binary refuses, and the joints settle where that PD with gravity
/// compensation puts them (home plus 0.2 rad per unit of action).
#[test]
fn a_users_binary_replays_their_controller_type() {
    let exe = Path::new(env!("CARGO_BIN_EXE_mjcontrol"));
    let users = exe.with_file_name("examples").join("my_mjcontrol");
    assert!(users.is_file(), "{} not built", users.display());
    let dir = scratch("users_binary");
    let config = dir.join("impedance.json");
    std::fs::write(
        &config,
        r#"{"type": "BASIC", "body_parts": {"right": {"type": "JOINT_IMPEDANCE",
            "actuators": ["torq_j1", "torq_j2", "torq_j3", "torq_j4", "torq_j5", "torq_j6", "torq_j7"],
            "kp": 200, "kd": 20, "action_scale": 0.2}}}"#,
    )
    .unwrap();
    let action = [0.5, -0.5, 0.25, 0.5, -0.25, 0.5, 1.0];
    let row: Vec<String> = action.iter().map(f64::to_string).collect();
    let actions = dir.join("actions.csv");
    std::fs::write(&actions, format!("{}\n", row.join(",")).repeat(60)).unwrap();
    let trace = dir.join("trace.csv");
    let model = format!("{ASSETS}/arm7.xml");
    let args = [
        "replay",
        "--model",
        &model,
        "--config",
        s(&config),
        "--keyframe",
        "home",
        "--control-freq",
        "20",
        "--actions",
        s(&actions),
        "--trace",
        s(&trace),
    ];
    let stock = mjcontrol(&args);
    assert_eq!(stock.status.code(), Some(1));
    let refused = stderr(&stock);
    assert!(refused.contains("JOINT_IMPEDANCE"), "{refused}");
    assert!(!trace.exists());

    let out = Command::new(&users)
        .env("MJCONTROL_MODEL_CACHE", cli_cache())
        .args(args)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(said.contains("replayed 60 policy steps"), "{said}");
    let rows = Trace::read(&trace).unwrap().rows;
    let mut sim = MjSim::from_xml_path(&model).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    let home = sim.qpos().to_vec();
    let last = rows.last().unwrap();
    for ((q, q0), a) in last.qpos.iter().zip(home).zip(action) {
        assert!((q - (q0 + 0.2 * a)).abs() < 2e-3, "{q} vs {}", q0 + 0.2 * a);
    }
    // The first substep, the arm at rest: joint 1's axis is vertical, so
    // it carries no gravity and its torque is the stiffness term alone.
    assert!(
        (rows[0].ctrl[0] - 200.0 * 0.2 * 0.5).abs() < 1e-9,
        "{:?}",
        rows[0].ctrl
    );
}

//! The `mjcontrol` binary end to end.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use mjcontrol::config::ControllerConfig;
use mjcontrol::sim::MjSim;
use mjcontrol::trace::{trace_header, Trace};

const ASSETS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets");

fn mjcontrol(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mjcontrol"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mjcontrol-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The dof of the joint that actuator `a` drives.
fn dof_of(sim: &MjSim, a: usize) -> usize {
    sim.joint_dof_addr(sim.actuator_joint(a).unwrap().unwrap())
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
    let old = trace_header(sim.nq(), sim.nv(), sim.nu(), &[]);
    assert!(header.starts_with(&format!("{old},cmd_qvel_")), "{header}");
    assert_eq!(
        header,
        trace_header(sim.nq(), sim.nv(), sim.nu(), &cmd_dofs)
    );
    let trace = Trace::read(&trace_path).unwrap();
    assert_eq!(trace.cmd_dofs, cmd_dofs);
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
            let commanded = c.commanded_velocity().unwrap();
            for (i, &a) in c.actuators().iter().enumerate() {
                let (lo, hi) = sim.actuator_ctrlrange(a).unwrap().unwrap();
                assert_eq!(
                    row.ctrl[a],
                    out[i].clamp(lo, hi),
                    "substep {} actuator {a}",
                    row.substep
                );
                let k = trace.cmd_column(dof_of(&sim, a)).unwrap();
                assert_eq!(row.cmd_qvel[k], commanded[i], "substep {}", row.substep);
            }
        }
    }
    // The arm has no interpolator: it commands its scaled goal, the
    // action x 0.5 (output +-0.5 over input +-1), every substep.
    for row in &trace.rows {
        for (i, &a) in actions[row.policy_step][..7].iter().enumerate() {
            assert_eq!(row.cmd_qvel[i], 0.5 * a, "arm joint {i}, row {row:?}");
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
        let a = sim.actuator_id(name).unwrap();
        let k = trace.cmd_column(dof_of(&sim, a)).unwrap();
        for row in &trace.rows {
            assert_eq!(row.cmd_qvel[k], row.ctrl[a], "{name}");
        }
    }
}

#[test]
fn a_mujoco_fatal_error_keeps_the_partial_trace() {
    let dir = scratch("fatal");
    let model = dir.join("tiny_stack.xml");
    std::fs::write(
        &model,
        r#"<mujoco><size nstack="200"/>
          <worldbody><geom type="plane" size="5 5 0.1"/>
            <body pos="0 0 0.5"><joint name="drop" type="slide" axis="0 0 1"/><geom type="box" size="0.1 0.1 0.1"/></body>
            <body pos="0.05 0 1.0"><freejoint/><geom type="box" size="0.1 0.1 0.1"/></body>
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
        data.cmd_dofs.len(),
        10,
        "every dof of the demo is commanded"
    );
    let svg = std::fs::read_to_string(dir.join("mjcontrol-demo.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("base path"));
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
    assert!(data.cmd_dofs.is_empty() && data.rows[1].cmd_qvel.is_empty());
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
    for sub in ["demo", "replay", "inspect", "plot"] {
        let out = mjcontrol(&[sub, "--help"]);
        assert!(out.status.success(), "{sub}");
        assert!(
            String::from_utf8_lossy(&out.stdout).contains("Usage"),
            "{sub}"
        );
    }
}

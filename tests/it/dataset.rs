//! robosuite's demo files: tests/data/robosuite_demo.hdf5, written by
//! robosuite 1.5.2's own DataCollectionWrapper and
//! gather_demonstrations_as_hdf5 on MuJoCo 3.3.7
//! (scripts/golden/robosuite_demo.py), read and replayed on MuJoCo 2.2.2.

use std::path::{Path, PathBuf};

use mjcontrol::dataset::{
    replay_demo, ControllerReset, DemoFile, DemoReplayOptions, DriftCheck, DEFAULT_TOLERANCE,
};
use mjcontrol::files::Existing;
use mjcontrol::replay::Replay;
use mjcontrol::sink::TraceFile;
use mjcontrol::trace::Trace;
use mjcontrol::Error;

use crate::support::{scratch_dir, DATA};

fn demo_file() -> PathBuf {
    Path::new(DATA).join("robosuite_demo.hdf5")
}

fn scratch(name: &str) -> PathBuf {
    scratch_dir("dataset", name)
}

/// The largest qpos drift of each demo's replay on MuJoCo 2.2.2 from the
/// states MuJoCo 3.3.7 recorded, as measured (demo_1: 1.07e-4 at state
/// 17, demo_2: 1.40e-5 at state 21; about 1e-6 in the first steps), with a
/// margin: another build's physics, not zero, and small.
const DRIFT: [(&str, f64, f64); 2] = [("demo_1", 5e-5, 2e-4), ("demo_2", 5e-6, 3e-5)];

#[test]
fn the_reader_sees_robosuites_layout() {
    let file = DemoFile::open(demo_file()).unwrap();
    assert_eq!(file.env(), "ScriptedScene");
    assert_eq!(file.repository_version(), Some("1.5.2"));
    assert!(file.date().is_some() && file.time().is_some());
    assert_eq!(file.demo_names(), ["demo_1", "demo_2"]);
    assert_eq!(file.robots().unwrap(), ["Panda"]);
    let info: serde_json::Value = serde_json::from_str(file.env_info().unwrap()).unwrap();
    assert_eq!(info["env_name"], "ScriptedScene");
    assert_eq!(info["controller_configs"]["type"], "BASIC");
    for (name, steps) in [("demo_1", 30), ("demo_2", 24)] {
        let demo = file.demo(name).unwrap();
        assert_eq!(demo.name(), name);
        assert_eq!(demo.len(), steps);
        assert_eq!(demo.action_dim(), 7, "OSC_POSE's 6 and the gripper's 1");
        assert_eq!(demo.state_width(), 1 + 12 + 12, "time, qpos, qvel");
        assert_eq!(demo.actions().count(), steps);
        assert!(demo.model_file().starts_with("<mujoco"));
        let model = demo.load_model(mjcontrol::sim::Arena::Model, None).unwrap();
        let state = demo.state(0, &model.model).unwrap();
        assert_eq!(state.time, 0.0);
        assert_eq!(
            state.qpos[3..5],
            [0.0, std::f64::consts::PI / 16.0],
            "Panda's init_qpos"
        );
        assert!(state.act.is_empty());
        // States are a policy step (0.05 s) apart.
        let last = demo.state(steps - 1, &model.model).unwrap();
        assert!((last.time - 0.05 * (steps - 1) as f64).abs() < 1e-9);
        assert!(demo.state(steps, &model.model).is_err());
    }
}

#[test]
fn replaying_each_demo_stays_within_the_measured_drift() {
    let dir = scratch("replay");
    let file = DemoFile::open(demo_file()).unwrap();
    let config = file.controller_config().unwrap();
    for (name, low, high) in DRIFT {
        let demo = file.demo(name).unwrap();
        let trace = dir.join(format!("{name}.csv"));
        let output = TraceFile::new(&trace, Existing::Refuse);
        let options = DemoReplayOptions::default();
        let run = replay_demo(&demo, Some("Panda"), &config, output, options).unwrap();
        assert_eq!(
            run.reset,
            "at Panda's init_qpos on robot0_joint1..robot0_joint7"
        );
        assert_eq!(run.run.summary.policy_steps, demo.len());
        assert_eq!(run.substeps, 25, "robosuite's 20 Hz on a 0.002 s step");
        assert_eq!(run.skipped_parts, Vec::<String>::new());
        let d = &run.drift;
        eprintln!("{name}: {d:?}");
        // Every recorded state but the first is compared (the state after
        // the last action is not recorded).
        assert_eq!(d.states(), demo.len());
        assert_eq!(d.qpos_by_state[0], 0.0, "the start is the recorded state");
        assert!(low < d.max_qpos && d.max_qpos < high, "{name}: {d:?}");
        assert!(d.qpos_by_state[1] < 1e-5, "{name}: {d:?}");
        assert!(d.max_qvel < 1e-2, "{name}: {d:?}");
        assert!(d.max_time < 1e-12, "{name}: {d:?}");
        assert_eq!(d.first_over, None);
        assert_eq!(d.tolerance, DEFAULT_TOLERANCE);
        let max = d.qpos_by_state.iter().cloned().fold(0.0, f64::max);
        assert_eq!(max, d.max_qpos);
        assert_eq!(d.qpos_by_state[d.max_qpos_at.0], d.max_qpos);
        let rows = Trace::read(&trace).unwrap().rows.len();
        assert_eq!(rows, demo.len() * 25);
    }
}

#[test]
fn a_tolerance_below_the_drift_names_the_first_state_past_it() {
    let file = DemoFile::open(demo_file()).unwrap();
    let config = file.controller_config().unwrap();
    let demo = file.demo("demo_1").unwrap();
    let model = demo.load_model(mjcontrol::sim::Arena::Model, None).unwrap();
    // The controllers reset where robosuite reset them, then the first state.
    let reset_at_init_qpos = |sim: &mut mjcontrol::MjSim| {
        let start = sim.state();
        let init = mjcontrol::dataset::robosuite_init_qpos("Panda").unwrap();
        sim.qpos_mut()[3..10].copy_from_slice(init);
        sim.forward().unwrap();
        let control = config.build_loop(sim, None).unwrap();
        sim.restore_state(&start).unwrap();
        sim.forward().unwrap();
        control
    };
    let mut sim = demo.sim_at(&model.model, 0).unwrap();
    let mut control = reset_at_init_qpos(&mut sim);
    let exact = {
        let mut check = DriftCheck::new(&demo, sim.model(), 0.0).unwrap();
        let mut replay = Replay::new(&sim, &mut control).unwrap();
        replay.run(&mut sim, demo.actions(), &mut check).unwrap();
        check.into_drift()
    };
    // Tolerance 0: the first state that differs at all.
    let first = exact.qpos_by_state.iter().position(|&d| d > 0.0);
    assert_eq!(exact.first_over, first);
    assert!(first.is_some_and(|s| s >= 1));
    // Actions that are not the recorded ones drift far past the default.
    let mut sim = demo.sim_at(&model.model, 0).unwrap();
    let mut control = reset_at_init_qpos(&mut sim);
    let mut check = DriftCheck::new(&demo, sim.model(), DEFAULT_TOLERANCE).unwrap();
    // The recorded actions but for the arm's x from action 5 on.
    let other: Vec<Vec<f64>> = demo
        .actions()
        .enumerate()
        .map(|(k, a)| {
            let mut a = a.to_vec();
            if k >= 5 {
                a[0] = -a[0];
            }
            a
        })
        .collect();
    Replay::new(&sim, &mut control)
        .unwrap()
        .run(&mut sim, &other, &mut check)
        .unwrap();
    let drift = check.into_drift();
    assert!(drift.max_qpos > 1e-3, "{drift:?}");
    // Action 5 changed: state 6 is the first it reaches.
    assert_eq!(drift.first_over, Some(6), "{drift:?}");
}

#[test]
fn controllers_are_reset_where_robosuite_reset_them() {
    // The file's demos start at Panda's init_qpos, where robosuite reset
    // the controllers: resetting them at the first state is the same here.
    let dir = scratch("reset");
    let file = DemoFile::open(demo_file()).unwrap();
    let config = file.controller_config().unwrap();
    let demo = file.demo("demo_2").unwrap();
    let run = |robot: Option<&str>, reset: ControllerReset, trace: &str| {
        let options = DemoReplayOptions {
            reset,
            ..DemoReplayOptions::default()
        };
        let trace = TraceFile::new(dir.join(trace), Existing::Refuse);
        replay_demo(&demo, robot, &config, trace, options).unwrap()
    };
    let robosuite = run(Some("Panda"), ControllerReset::RobotInitQpos, "a.csv");
    let first = run(Some("Panda"), ControllerReset::FirstState, "b.csv");
    assert_eq!(first.reset, "at the first recorded state");
    assert_eq!(first.drift, robosuite.drift);
    // Elsewhere the controllers start from another posture (the OSC's
    // nullspace target) and the replay drifts.
    let bent = [0.0, 0.5, 0.0, -2.0, 0.0, 2.5, 0.5];
    let other = run(Some("Panda"), ControllerReset::Qpos(&bent), "c.csv");
    assert_eq!(
        other.reset,
        "at the given joint positions on robot0_joint1..robot0_joint7"
    );
    assert!(
        other.drift.max_qpos > 10.0 * robosuite.drift.max_qpos,
        "{:?}",
        other.drift
    );
    // A robot the table does not know, or none: the first state, said.
    let unknown = run(Some("GR1"), ControllerReset::RobotInitQpos, "d.csv");
    assert!(
        unknown.reset.starts_with("at the first recorded state"),
        "{}",
        unknown.reset
    );
    assert!(unknown.reset.contains("\"GR1\""), "{}", unknown.reset);
    let none = run(None, ControllerReset::RobotInitQpos, "e.csv");
    assert!(none.reset.contains("names no robot"), "{}", none.reset);
}

#[test]
fn errors_name_the_file_and_what_is_wrong() {
    let dir = scratch("errors");
    // Missing.
    let missing = dir.join("nope.hdf5");
    let e = DemoFile::open(&missing).unwrap_err();
    assert!(matches!(e, Error::Io { .. }), "{e}");
    assert!(e.to_string().contains("nope.hdf5"), "{e}");
    // Not HDF5.
    let csv = Path::new(DATA).join("robosuite_jv_linear.csv");
    let e = DemoFile::open(&csv).unwrap_err().to_string();
    assert!(
        e.contains("robosuite_jv_linear.csv") && e.contains("not an HDF5 file"),
        "{e}"
    );
    // A directory.
    let e = DemoFile::open(&dir).unwrap_err().to_string();
    assert!(e.contains("not a regular file"), "{e}");
    // HDF5 without a data group.
    let other = dir.join("other.hdf5");
    {
        let f = hdf5::File::create(&other).unwrap();
        f.create_group("observations").unwrap();
    }
    let e = DemoFile::open(&other).unwrap_err().to_string();
    assert!(e.contains("not a robosuite demo file"), "{e}");
    assert!(
        e.contains("no group \"data\"") && e.contains("\"observations\""),
        "{e}"
    );
    // A robomimic dataset: data has env_args, no env.
    let robomimic = dir.join("robomimic.hdf5");
    {
        let f = hdf5::File::create(&robomimic).unwrap();
        let data = f.create_group("data").unwrap();
        let text: hdf5::types::VarLenUnicode = "{}".parse().unwrap();
        data.new_attr::<hdf5::types::VarLenUnicode>()
            .create("env_args")
            .unwrap()
            .write_scalar(&text)
            .unwrap();
    }
    let e = DemoFile::open(&robomimic).unwrap_err().to_string();
    assert!(
        e.contains("no attribute \"env\"") && e.contains("robomimic dataset"),
        "{e}"
    );
    // An unknown demo lists those there are.
    let file = DemoFile::open(demo_file()).unwrap();
    let e = file.demo("demo_7").unwrap_err();
    assert!(matches!(e, Error::UnknownDemo { .. }), "{e}");
    let e = e.to_string();
    assert!(
        e.contains("\"demo_7\"") && e.contains("\"demo_1\", \"demo_2\""),
        "{e}"
    );
}

/// Why `demo_1` of the file at `path` cannot be read.
fn demo_1_error(path: &Path) -> String {
    let file = DemoFile::open(path).unwrap();
    file.demo("demo_1").unwrap_err().to_string()
}

/// A copy of the demo file with one demo changed by `edit`.
fn edited(dir: &Path, name: &str, edit: impl FnOnce(&hdf5::Group)) -> PathBuf {
    let path = dir.join(name);
    std::fs::copy(demo_file(), &path).unwrap();
    let f = hdf5::File::open_rw(&path).unwrap();
    edit(&f.group("data/demo_1").unwrap());
    path
}

#[test]
fn wrong_shapes_are_refused_with_the_dataset_named() {
    let dir = scratch("shapes");
    // Actions as a 1-D array.
    let path = edited(&dir, "flat.hdf5", |g| {
        g.unlink("actions").unwrap();
        let actions = vec![0.0f64; 7 * 30];
        g.new_dataset_builder()
            .with_data(&actions)
            .create("actions")
            .unwrap();
    });
    let e = demo_1_error(&path);
    assert!(
        e.contains("dataset data/demo_1/actions") && e.contains("2-D"),
        "{e}"
    );
    // Fewer actions than states.
    let path = edited(&dir, "short.hdf5", |g| {
        g.unlink("actions").unwrap();
        let actions = g
            .new_dataset::<f64>()
            .shape((29, 7))
            .create("actions")
            .unwrap();
        actions.write_raw(&vec![0.0f64; 7 * 29]).unwrap();
    });
    let e = demo_1_error(&path);
    assert!(
        e.contains("data/demo_1 has 30 states and 29 actions"),
        "{e}"
    );
    // No states.
    let path = edited(&dir, "no_states.hdf5", |g| g.unlink("states").unwrap());
    let e = demo_1_error(&path);
    assert!(
        e.contains("no dataset \"states\"") && e.contains("\"actions\""),
        "{e}"
    );
    // demo_2 is still readable.
    assert_eq!(
        DemoFile::open(&path).unwrap().demo("demo_2").unwrap().len(),
        24
    );
    // States that are not this model's: the replay says so, nothing written.
    let file = DemoFile::open(demo_file()).unwrap();
    let demo = file.demo("demo_1").unwrap();
    let other = mjcontrol::MjModel::from_xml_path(crate::support::ARM7).unwrap();
    let e = demo.state(0, &other).unwrap_err();
    let chain = e.chain();
    assert!(
        chain.contains("demo \"demo_1\"") && chain.contains("1 + nq + nv"),
        "{chain}"
    );
}

/// A demo replayed on a small arena (written into its model_file before
/// it compiles) gives the bytes of the replay on the file's own (500
/// rows and contacts), and says what it had and used.
#[test]
fn a_demo_on_a_smaller_arena_replays_byte_for_byte() {
    use mjcontrol::sim::{Arena, ArenaSize};
    let dir = scratch("arena");
    let file = DemoFile::open(demo_file()).unwrap();
    let config = file.controller_config().unwrap();
    let demo = file.demo("demo_1").unwrap();
    let run = |arena, trace: &str| {
        let options = DemoReplayOptions {
            arena,
            ..DemoReplayOptions::default()
        };
        let output = TraceFile::new(dir.join(trace), Existing::Refuse);
        replay_demo(&demo, Some("Panda"), &config, output, options).unwrap()
    };
    let own = run(Arena::Model, "own.csv");
    let small = Arena::Size {
        njmax: Some(64),
        nconmax: Some(16),
        nstack: None,
    };
    let sized = run(small, "small.csv");
    eprintln!(
        "own {} used {} sized {}",
        own.arena, own.arena_used, sized.arena
    );
    assert_eq!(own.arena.njmax, 500, "the file's <size>");
    assert_eq!((sized.arena.njmax, sized.arena.nconmax), (64, 16));
    assert!(sized.arena.nstack < own.arena.nstack, "{}", sized.arena);
    assert_eq!(sized.arena_used, own.arena_used);
    assert!(own.arena_used.njmax <= 64 && own.arena_used.nstack > 0);
    let bytes = |name: &str| std::fs::read(dir.join(name)).unwrap();
    assert_eq!(bytes("own.csv"), bytes("small.csv"));
    assert_eq!(sized.drift, own.drift);
    // Fitted to what the first used, as the command line's `fit` does.
    let fitted = ArenaSize::fitted(own.arena_used, own.arena);
    assert!(fitted.njmax < own.arena.njmax);
    // Fit itself needs that first replay.
    let options = DemoReplayOptions {
        arena: Arena::Fit,
        ..DemoReplayOptions::default()
    };
    let output = TraceFile::new(dir.join("fit.csv"), Existing::Refuse);
    let error = replay_demo(&demo, Some("Panda"), &config, output, options).unwrap_err();
    let chain = mjcontrol::error::chain(&error);
    assert!(chain.contains("fit needs a demo replayed first"), "{chain}");
}

/// `mjcontrol replay --demo`.
#[cfg(feature = "cli")]
mod cli {
    use super::*;
    use crate::cli::{assert_one_error, mjcontrol, s, stderr};

    #[test]
    fn replay_demo_writes_a_trace_per_demo_and_reports_the_drift() {
        let dir = scratch("cli");
        let file = demo_file();
        let traces = dir.join("traces");
        let out = mjcontrol(&["replay", "--demo", s(&file), "--trace", s(&traces)]);
        assert!(out.status.success(), "{}", stderr(&out));
        let text = String::from_utf8(out.stdout).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert!(
            lines[0].contains("2 demos of ScriptedScene recorded by robosuite 1.5.2"),
            "{text}"
        );
        assert!(
            lines[0].contains("replayed on MuJoCo 2.2.2") && lines[0].contains("drift"),
            "{text}"
        );
        for ((name, low, high), steps) in DRIFT.into_iter().zip([30, 24]) {
            let said = |what: &str| {
                lines
                    .iter()
                    .any(|l| l.starts_with(name) && l.contains(what))
            };
            assert!(
                said("model_file adapted for MuJoCo 2.2.2 in memory: 1 changes (all exact)"),
                "{text}"
            );
            assert!(
                said(&format!("replayed {steps} policy steps of 25 substeps")),
                "{text}"
            );
            assert!(said("within 1e-3 throughout"), "{text}");
            assert!(
                said("controllers reset at Panda's init_qpos on robot0_joint1..robot0_joint7"),
                "{text}"
            );
            let drift = lines
                .iter()
                .find(|l| l.starts_with(&format!("{name}: drift over {steps} recorded states")))
                .unwrap_or_else(|| panic!("{text}"));
            let max: f64 = drift
                .split("max |qpos - recorded| ")
                .nth(1)
                .and_then(|rest| rest.split(' ').next())
                .unwrap()
                .parse()
                .unwrap();
            assert!(low < max && max < high, "{drift}");
            let rows = Trace::read(&traces.join(format!("{name}.csv")))
                .unwrap()
                .rows
                .len();
            assert_eq!(rows, steps * 25);
        }
        // One demo: the trace is that file; a tolerance below the drift is
        // reported, and is not an error.
        let one = dir.join("one.csv");
        let demo_2 = ["replay", "--demo", s(&file), "--episode", "demo_2"];
        let out = mjcontrol(&[&demo_2[..], &["--trace", s(&one), "--tolerance", "1e-5"]].concat());
        assert!(out.status.success(), "{}", stderr(&out));
        let text = String::from_utf8(out.stdout).unwrap();
        assert!(
            text.contains("demo_2: drift over 24") && text.contains("past 1e-5 from state 17 on"),
            "{text}"
        );
        assert!(!text.contains("demo_1"), "{text}");
        assert_eq!(Trace::read(&one).unwrap().rows.len(), 24 * 25);
        // No clobbering without --force.
        let out = mjcontrol(&[&demo_2[..], &["--trace", s(&one)]].concat());
        assert_one_error(&out, &["exists", "--force"]);
        // `--arena fit`: the first demo on the file's arena, the next on
        // one fitted to it, the traces the same bytes.
        let fitted = dir.join("fitted");
        let out = mjcontrol(&[
            "replay",
            "--demo",
            s(&file),
            "--trace",
            s(&fitted),
            "--arena",
            "fit",
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        let text = String::from_utf8(out.stdout).unwrap();
        assert!(
            text.contains("demo_1: arena for the next demos fitted to what it used"),
            "{text}"
        );
        for name in ["demo_1.csv", "demo_2.csv"] {
            let read = |dir: &Path| std::fs::read(dir.join(name)).unwrap();
            assert_eq!(read(&fitted), read(&traces), "{name}");
        }
    }

    #[test]
    fn replay_demo_errors_are_one_line_naming_the_choices() {
        let dir = scratch("cli_errors");
        let trace = dir.join("t.csv");
        let missing = dir.join("missing.hdf5");
        let out = mjcontrol(&["replay", "--demo", s(&missing), "--trace", s(&trace)]);
        assert_one_error(&out, &["demo file", "missing.hdf5"]);
        let csv = Path::new(DATA).join("robosuite_jv_linear.csv");
        let out = mjcontrol(&["replay", "--demo", s(&csv), "--trace", s(&trace)]);
        assert_one_error(&out, &["robosuite_jv_linear.csv", "not an HDF5 file"]);
        let out = mjcontrol(&[
            "replay",
            "--demo",
            s(&demo_file()),
            "--episode",
            "demo_9",
            "--trace",
            s(&trace),
        ]);
        assert_one_error(
            &out,
            &[
                "no demo named \"demo_9\"",
                "its demos are: \"demo_1\", \"demo_2\"",
            ],
        );
        let out = mjcontrol(&[
            "replay",
            "--demo",
            s(&demo_file()),
            "--episode",
            "demo_1",
            "--episode",
            "demo_1",
            "--trace",
            s(&trace),
        ]);
        assert_one_error(&out, &["--episode demo_1 is given twice"]);
        // --demo is instead of --model, --config and --actions.
        let out = mjcontrol(&[
            "replay",
            "--demo",
            s(&demo_file()),
            "--actions",
            s(&csv),
            "--trace",
            s(&trace),
        ]);
        assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
        assert!(stderr(&out).contains("--demo"), "{}", stderr(&out));
        let out = mjcontrol(&["replay", "--trace", s(&trace)]);
        assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
        assert!(!trace.exists());
    }
}

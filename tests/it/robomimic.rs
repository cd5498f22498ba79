//! robomimic datasets written by `mjcontrol rollout --dataset` and by the
//! library's `DatasetWriter`: each demo checked against the same episode's
//! CSV trace (another writer, another format), the physics (forward
//! kinematics of the recorded states) and robomimic's layout; failed,
//! interrupted and clobbering runs. The Python tests read the same files
//! with h5py (python/tests/test_dataset.py).

use std::path::{Path, PathBuf};
use std::process::Output;

use mjcontrol::batch::Batch;
use mjcontrol::dataset::{env_args, DatasetContent, DatasetWriter};
use mjcontrol::files::{partial_path, Existing};
use mjcontrol::observation::ObservationSpec;
use mjcontrol::trace::Trace;
use mjcontrol::MjSim;

use crate::cli::{mjcontrol, s, stderr};
use crate::support::{scratch_dir, ASSETS};

/// `n` actions files of `steps` rows for the arm (7 values), each its own.
fn actions_dir(dir: &Path, n: usize, steps: usize) -> PathBuf {
    let actions = dir.join("actions");
    std::fs::create_dir_all(&actions).unwrap();
    for k in 0..n {
        let rows: String = (0..steps)
            .map(|t| {
                let row: Vec<String> = (0..7)
                    .map(|i| format!("{:.3}", 0.4 * ((t * 7 + i + 13 * k) as f64 * 0.37).sin()))
                    .collect();
                row.join(",") + "\n"
            })
            .collect();
        std::fs::write(actions.join(format!("ep{k}.csv")), rows).unwrap();
    }
    actions
}

fn rollout(args: &[&str]) -> Output {
    let model = format!("{ASSETS}/arm7.xml");
    let config = format!("{ASSETS}/configs/arm.json");
    let mut all = vec!["rollout", "--model", &model, "--config", &config];
    all.extend(["--keyframe", "home"]);
    all.extend(args);
    mjcontrol(&all)
}

/// The file, read. Without HDF5's lock: the other tests of this process
/// start children, and a child between its fork and its exec holds copies
/// of this process's descriptors, the writer's lock among them.
fn open(path: impl AsRef<Path>) -> hdf5::Result<hdf5::File> {
    hdf5::File::with_options()
        .with_fapl(|fapl| fapl.file_locking(false))
        .open(path)
}

/// A float64 dataset of the file, flat.
fn read(file: &hdf5::File, name: &str) -> (Vec<f64>, Vec<usize>) {
    let ds = file.dataset(name).unwrap_or_else(|e| panic!("{name}: {e}"));
    (ds.read_raw::<f64>().unwrap(), ds.shape())
}

fn int_attr(group: &hdf5::Group, name: &str) -> i64 {
    group.attr(name).unwrap().read_scalar::<i64>().unwrap()
}

fn string_attr(group: &hdf5::Group, name: &str) -> String {
    let value: hdf5::types::VarLenUnicode = group.attr(name).unwrap().read_scalar().unwrap();
    value.as_str().to_owned()
}

#[test]
fn each_demo_holds_its_episode_as_the_trace_does() {
    let dir = scratch_dir("robomimic", "as-traces");
    let actions = actions_dir(&dir, 3, 12);
    let dataset = dir.join("arm.hdf5");
    let out = rollout(
        &["--actions", s(&actions), "--threads", "2"]
            .into_iter()
            .chain(["--dataset", s(&dataset)])
            .chain([
                "--obs",
                "qpos",
                "eef_pos=site_pos:flange",
                "joint_vel:joint2",
            ])
            .collect::<Vec<_>>(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(
        said.contains("dataset ") && said.contains("(3 demos)"),
        "{said}"
    );
    assert!(!partial_path(&dataset).exists());
    let traces = dir.join("traces");
    let out = rollout(&["--actions", s(&actions), "--out", s(&traces)]);
    assert!(out.status.success(), "{}", stderr(&out));

    let file = open(&dataset).unwrap();
    let data = file.group("data").unwrap();
    assert_eq!(data.member_names().unwrap(), ["demo_0", "demo_1", "demo_2"]);
    assert_eq!(int_attr(&data, "total"), 36);
    let env_args: serde_json::Value =
        serde_json::from_str(&string_attr(&data, "env_args")).unwrap();
    assert_eq!(env_args["env_name"], "arm7");
    assert_eq!(env_args["type"], 1);
    // The config with robosuite's defaults written out: read again, it is
    // the config the rollout ran.
    let ran = mjcontrol::config::ControllerConfig::from_path(format!("{ASSETS}/configs/arm.json"))
        .unwrap();
    let written = env_args["env_kwargs"]["controller_configs"].to_string();
    let reread = mjcontrol::config::ControllerConfig::from_json_str(&written, "env_args").unwrap();
    assert_eq!(reread.to_json(), ran.to_json());
    assert_eq!(env_args["env_kwargs"]["control_freq"], 20.0);
    assert_eq!(env_args["mjcontrol"]["start"], "keyframe \"home\"");

    let mut sim = MjSim::from_xml_path(format!("{ASSETS}/arm7.xml")).unwrap();
    let flange = sim.model().site_id("flange").unwrap();
    let (nq, nv) = (sim.model().nq(), sim.model().nv());
    for k in 0..3 {
        let demo = format!("data/demo_{k}");
        let group = file.group(&demo).unwrap();
        assert_eq!(int_attr(&group, "num_samples"), 12);
        let model_file = std::fs::read_to_string(format!("{ASSETS}/arm7.xml")).unwrap();
        assert_eq!(string_attr(&group, "model_file"), model_file);
        let trace = Trace::read(&traces.join(format!("ep{k}.csv"))).unwrap();
        let substeps = trace.rows.len() / 12;
        // The actions, as the file gives them.
        let (acts, shape) = read(&file, &format!("{demo}/actions"));
        assert_eq!(shape, [12, 7]);
        let text = std::fs::read_to_string(actions.join(format!("ep{k}.csv"))).unwrap();
        let given: Vec<f64> = (text.lines().flat_map(|l| l.split(',')))
            .map(|v| v.parse().unwrap())
            .collect();
        assert_eq!(acts, given);
        // Each state is the trace's row at the start of its policy step.
        let (states, shape) = read(&file, &format!("{demo}/states"));
        assert_eq!(shape, [12, 1 + nq + nv]);
        let (obs_qpos, _) = read(&file, &format!("{demo}/obs/qpos"));
        let (next_qpos, _) = read(&file, &format!("{demo}/next_obs/qpos"));
        for t in 0..12 {
            let row = &trace.rows[t * substeps];
            assert_eq!((row.policy_step, row.substep), (t, 0));
            let state = &states[t * (1 + nq + nv)..(t + 1) * (1 + nq + nv)];
            assert_eq!(state[0], row.time);
            assert_eq!(&state[1..1 + nq], &row.qpos[..]);
            assert_eq!(&state[1 + nq..], &row.qvel[..]);
            assert_eq!(&obs_qpos[t * nq..(t + 1) * nq], &row.qpos[..]);
            if t > 0 {
                // next_obs is obs one step on.
                assert_eq!(&next_qpos[(t - 1) * nq..t * nq], &row.qpos[..]);
            }
        }
        // The flange: where MuJoCo's kinematics put it, at the start of
        // the episode and, after each step, at the start of its last
        // substep (the sim's poses when the step ended, as robosuite's
        // observations read them).
        let (eef, shape) = read(&file, &format!("{demo}/obs/eef_pos"));
        assert_eq!(shape, [12, 3]);
        let (next_eef, _) = read(&file, &format!("{demo}/next_obs/eef_pos"));
        let at = |sim: &mut MjSim, row: &mjcontrol::trace::TraceRow| {
            sim.qpos_mut().copy_from_slice(&row.qpos);
            sim.qvel_mut().copy_from_slice(&row.qvel);
            sim.forward().unwrap();
            let p = sim.site_xpos(flange).unwrap();
            vec![p.x, p.y, p.z]
        };
        assert_eq!(&eef[..3], &at(&mut sim, &trace.rows[0])[..]);
        for t in 0..12 {
            let last = &trace.rows[(t + 1) * substeps - 1];
            let expected = at(&mut sim, last);
            for i in 0..3 {
                let got = next_eef[t * 3 + i];
                assert!(
                    (got - expected[i]).abs() < 1e-12,
                    "step {t}: {got} vs {}",
                    expected[i]
                );
            }
        }
        let (vel, shape) = read(&file, &format!("{demo}/obs/joint_vel:joint2"));
        assert_eq!(shape, [12, 1]);
        assert_eq!(vel[5], states[5 * (1 + nq + nv) + 1 + nq + 1]);
        // No reward was given: zeros; done at the last step.
        let (rewards, shape) = read(&file, &format!("{demo}/rewards"));
        assert_eq!((rewards, shape), (vec![0.0; 12], vec![12]));
        let dones = file.dataset(&format!("{demo}/dones")).unwrap();
        let mut expected = vec![0_i64; 12];
        expected[11] = 1;
        assert_eq!(dones.read_raw::<i64>().unwrap(), expected);
    }

    // The manifest names each episode's demo.
    let manifest = std::fs::read_to_string(dir.join("arm.manifest.jsonl")).unwrap();
    let mut lines: Vec<serde_json::Value> = manifest
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    lines.sort_by_key(|l| l["episode"].as_str().unwrap().to_owned());
    for (k, line) in lines.iter().enumerate() {
        assert_eq!(line["episode"], format!("ep{k}"));
        assert_eq!(line["status"], "ok");
        assert_eq!(line["dataset"], "arm.hdf5");
        assert_eq!(line["demo"], format!("demo_{k}"));
        assert_eq!(line["trace"], serde_json::Value::Null);
        assert_eq!(line["policy_steps"], 12);
    }
}

#[test]
fn one_thread_or_two_write_the_same_demos() {
    let dir = scratch_dir("robomimic", "threads");
    let actions = actions_dir(&dir, 5, 6);
    let demos = |threads: &str| {
        let dataset = dir.join(format!("t{threads}.hdf5"));
        let out = rollout(&[
            "--actions",
            s(&actions),
            "--threads",
            threads,
            "--dataset",
            s(&dataset),
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        let file = open(&dataset).unwrap();
        (0..5)
            .flat_map(|k| {
                ["actions", "states", "obs/qpos", "obs/qvel", "next_obs/qvel"]
                    .map(|d| read(&file, &format!("data/demo_{k}/{d}")).0)
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(demos("1"), demos("2"));
}

#[test]
fn a_failed_episode_is_no_demo_and_the_dataset_is_not_put_in_place() {
    let dir = scratch_dir("robomimic", "failed");
    let actions = actions_dir(&dir, 3, 5);
    // ep1 has 6 values a row: its episode fails as it is read.
    std::fs::write(actions.join("ep1.csv"), "0,0,0,0,0,0\n".repeat(5)).unwrap();
    let dataset = dir.join("arm.hdf5");
    let out = rollout(&["--actions", s(&actions), "--dataset", s(&dataset)]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(
        said.contains("1 failed")
            && said.contains("2 demos are in")
            && said.contains("arm.hdf5.partial, not put in place: not every episode is in it"),
        "{said}"
    );
    assert!(stderr(&out).contains("ep1.csv"), "{}", stderr(&out));
    assert!(
        !dataset.exists(),
        "a dataset without every episode does not look complete"
    );
    let file = open(partial_path(&dataset)).unwrap();
    let data = file.group("data").unwrap();
    assert_eq!(data.member_names().unwrap(), ["demo_0", "demo_2"]);
    assert_eq!(int_attr(&data, "total"), 10);
    let manifest = std::fs::read_to_string(dir.join("arm.manifest.jsonl")).unwrap();
    let failed: Vec<&str> = manifest
        .lines()
        .filter(|l| l.contains("\"failed\""))
        .collect();
    assert_eq!(failed.len(), 1, "{manifest}");
    assert!(
        failed[0].contains("ep1.csv") && !failed[0].contains("\"demo\""),
        "{}",
        failed[0]
    );
}

#[test]
fn a_dataset_is_refused_where_a_file_is_and_its_flags_are_checked() {
    let dir = scratch_dir("robomimic", "refusals");
    let actions = actions_dir(&dir, 1, 3);
    let dataset = dir.join("arm.hdf5");
    std::fs::write(&dataset, "mine").unwrap();
    let out = rollout(&["--actions", s(&actions), "--dataset", s(&dataset)]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr(&out).contains("exists; pass --force"),
        "{}",
        stderr(&out)
    );
    assert_eq!(std::fs::read_to_string(&dataset).unwrap(), "mine");
    let out = rollout(&[
        "--actions",
        s(&actions),
        "--dataset",
        s(&dataset),
        "--force",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(open(&dataset).is_ok());

    let fails = |args: &[&str], expected: &str| {
        let mut all = vec![
            "--actions",
            s(&actions),
            "--dataset",
            s(&dataset),
            "--force",
        ];
        all.extend(args);
        let out = rollout(&all);
        assert!(!out.status.success());
        assert!(
            stderr(&out).contains(expected),
            "{expected}: {}",
            stderr(&out)
        );
    };
    fails(
        &["--resume"],
        "--resume works on traces, not yet on --dataset",
    );
    fails(&["--obs", "eef_pos"], "qpos, qvel, ctrl, joint_pos:NAME");
    fails(&["--obs", "site_pos:nowhere"], "flange");
    fails(&["--obs", "a/b=qpos"], "cannot be empty or hold '/'");
    fails(&["--obs", "x=qpos", "x=qvel"], "given twice");
    fails(&["--out", s(&dir)], "cannot be used with");
    // What was refused left the dataset as it was.
    assert!(open(&dataset).is_ok());
}

#[test]
fn a_batch_environment_recorded_by_hand_is_a_demo() {
    let dir = scratch_dir("robomimic", "batch");
    let model = mjcontrol::MjModel::from_xml_path(format!("{ASSETS}/arm7.xml")).unwrap();
    let config =
        mjcontrol::config::ControllerConfig::from_path(format!("{ASSETS}/configs/arm.json"))
            .unwrap();
    let mut batch = Batch::builder(model, config)
        .envs(2)
        .keyframe("home")
        .build()
        .unwrap();
    let model = batch.model().clone();
    let observations = ObservationSpec::new(&model, &["qpos", "site_pos:flange"]).unwrap();
    let env_args = env_args(
        Path::new("arm7.xml"),
        serde_json::json!({}),
        20.0,
        &observations,
        "keyframe \"home\"",
        true,
    );
    let content = DatasetContent {
        observations,
        keys: None,
        // The reward of the state reached: the flange's height.
        reward: Some(Box::new(move |sim: &MjSim| {
            sim.site_xpos(sim.model().site_id("flange").unwrap())
                .unwrap()
                .z
        })),
        env_args,
        model_file: "<mujoco/>".to_owned(),
    };
    let path = dir.join("batch.hdf5");
    let writer =
        DatasetWriter::create(&path, Existing::Refuse, &model, batch.action_dim(), content)
            .unwrap();
    let mut recorders = [writer.recorder(), writer.recorder()];
    for (i, recorder) in recorders.iter_mut().enumerate() {
        recorder.start(batch.env(i).unwrap().sim()).unwrap();
    }
    let mut heights = [Vec::new(), Vec::new()];
    for t in 0..4 {
        let actions: Vec<f64> = (0..14).map(|k| 0.1 * ((t * 14 + k) as f64).cos()).collect();
        batch.step(&actions).unwrap();
        for (i, recorder) in recorders.iter_mut().enumerate() {
            let sim = batch.env(i).unwrap().sim();
            recorder.step(&actions[i * 7..(i + 1) * 7], sim).unwrap();
            heights[i].push(
                sim.site_xpos(sim.model().site_id("flange").unwrap())
                    .unwrap()
                    .z,
            );
        }
    }
    for (i, recorder) in recorders.iter().enumerate() {
        writer.write_demo(&format!("demo_{i}"), recorder).unwrap();
    }
    let error = writer.write_demo("demo_0", &recorders[0]).unwrap_err();
    assert!(
        error.to_string().contains("already holds demo \"demo_0\""),
        "{error}"
    );
    let error = writer.write_demo("episode_2", &recorders[0]).unwrap_err();
    assert!(error.to_string().contains("give demo_N"), "{error}");
    assert!(!path.exists(), "not before it is finished");
    assert_eq!(writer.finish().unwrap(), path);

    let file = open(&path).unwrap();
    assert_eq!(int_attr(&file.group("data").unwrap(), "total"), 8);
    for (i, heights) in heights.iter().enumerate() {
        let (rewards, _) = read(&file, &format!("data/demo_{i}/rewards"));
        assert_eq!(&rewards, heights);
        let (next, _) = read(&file, &format!("data/demo_{i}/next_obs/site_pos:flange"));
        let last: Vec<f64> = next[9..12].to_vec();
        let sim = batch.env(i).unwrap().sim();
        let p = sim
            .site_xpos(sim.model().site_id("flange").unwrap())
            .unwrap();
        assert_eq!(last, [p.x, p.y, p.z]);
    }
    // Two environments, two different demos.
    assert_ne!(
        read(&file, "data/demo_0/actions").0,
        read(&file, "data/demo_1/actions").0
    );
}

#[test]
fn an_interrupted_dataset_rollout_leaves_only_its_partial_with_whole_demos() {
    let dir = scratch_dir("robomimic", "interrupted");
    let actions = dir.join("actions");
    std::fs::create_dir_all(&actions).unwrap();
    std::fs::write(actions.join("ep0.csv"), "0.3,0,0,-0.2,0,0,0.1\n".repeat(10)).unwrap();
    std::fs::write(
        actions.join("ep1.csv"),
        "0.3,0,0,-0.2,0,0,0.1\n".repeat(400_000),
    )
    .unwrap();
    let dataset = dir.join("arm.hdf5");
    let manifest = partial_path(&dir.join("arm.manifest.jsonl"));
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_mjcontrol"))
        .args(["rollout", "--model", &format!("{ASSETS}/arm7.xml")])
        .args([
            "--config",
            &format!("{ASSETS}/configs/arm.json"),
            "--keyframe",
            "home",
        ])
        .args([
            "--actions",
            s(&actions),
            "--dataset",
            s(&dataset),
            "--threads",
            "1",
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // ep0's line is in the manifest once its demo is in the dataset.
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while std::fs::read_to_string(&manifest).map_or(0, |m| m.lines().count()) < 1 {
        assert!(std::time::Instant::now() < deadline, "ep0 never ended");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let sent = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    assert!(sent.unwrap().success());
    let out = child.wait_with_output().unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(
        err.contains("interrupted by SIGINT")
            && err.contains("1 demo is in")
            && err.contains("arm.hdf5.partial"),
        "{err}"
    );
    assert!(
        !dataset.exists(),
        "an interrupted dataset is not put in place"
    );
    let file = open(partial_path(&dataset)).unwrap();
    let data = file.group("data").unwrap();
    assert_eq!(data.member_names().unwrap(), ["demo_0"]);
    assert_eq!(int_attr(&data, "total"), 10);
    assert_eq!(read(&file, "data/demo_0/actions").1, [10, 7]);
}

//! The episode engine: sims reused between episodes write the bytes of
//! fresh ones, and the pool's stop, progress, failures and manifest.

use crate::support;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use mjcontrol::config::ControllerConfig;
use mjcontrol::episodes::{
    check_start_state, run_pool, EpisodeSetup, EpisodeStart, Job, PoolError, PoolOptions,
    PoolProgress, PoolRun, StartState,
};
use mjcontrol::files::{partial_path, Existing};
use mjcontrol::replay::{TraceOptions, TraceRunError};
use mjcontrol::rollout::{run_rollout, sha256_file, ManifestEntry, ManifestStatus, RolloutOptions};
use mjcontrol::sink::TraceFile;
use mjcontrol::{Error, MjModel, MjSim};

use crate::support::{Panicky, ASSETS};

fn scratch(name: &str) -> PathBuf {
    support::scratch_dir("episodes", name)
}

/// `steps` rows of 7 joint velocities, different for each `seed`.
fn arm_actions(path: &Path, steps: usize, seed: usize) {
    let mut text = String::new();
    for k in 0..steps {
        let row: Vec<String> = (0..7)
            .map(|i| (0.9 * (0.3 * k as f64 + seed as f64 + 0.7 * i as f64).sin()).to_string())
            .collect();
        text += &row.join(",");
        text += "\n";
    }
    std::fs::write(path, text).unwrap();
}

/// arm7 beside a table with four resting blocks (contacts every step, so
/// the solver's warm start matters), from `home`.
fn tabletop() -> EpisodeSetup {
    let model = MjModel::from_xml_path(format!("{ASSETS}/arm7_tabletop.xml")).unwrap();
    let config = ControllerConfig::from_path(format!("{ASSETS}/configs/arm.json")).unwrap();
    let start = EpisodeStart {
        state: StartState::Keyframe("home".into()),
        ..EpisodeStart::default()
    };
    EpisodeSetup::new(model, config, start).unwrap()
}

/// Each job run alone on a fresh sim (`mj_makeData`), into `dir`: the
/// bytes of each trace (or of its `.partial`, for one that failed).
fn fresh_bytes(setup: &EpisodeSetup, jobs: &[Job], dir: &Path) -> Vec<Vec<u8>> {
    jobs.iter()
        .map(|job| {
            let mut sim = MjSim::new(Arc::clone(setup.model())).unwrap();
            let actions = mjcontrol::files::read_actions(&job.actions, setup.action_dim()).unwrap();
            let trace = dir.join(job.trace.file_name().unwrap());
            let options = TraceOptions {
                existing: Existing::ReplaceFile,
                stop: None,
            };
            match setup.run(&mut sim, &actions, &trace, options) {
                Ok(run) => std::fs::read(run.path).unwrap(),
                Err(e) => std::fs::read(&e.kept().unwrap().path).unwrap(),
            }
        })
        .collect()
}

/// The bytes a job of a pool left: its trace, or its `.partial`.
fn left(job: &Job) -> Vec<u8> {
    std::fs::read(&job.trace)
        .or_else(|_| std::fs::read(partial_path(&job.trace)))
        .unwrap()
}

/// The pool of episodes, each into its trace file.
fn pool(setup: &EpisodeSetup, jobs: &[Job], threads: usize) -> PoolRun {
    let options = PoolOptions {
        threads,
        ..PoolOptions::default()
    };
    let traces = |job: &Job| Ok(TraceFile::new(&job.trace, Existing::ReplaceFile));
    run_pool(setup, jobs, &options, &traces, |_, ()| {}, |_| {}).unwrap()
}

/// The manifest's entries, in the order they were written.
fn manifest_entries(path: &Path) -> Vec<ManifestEntry> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// A rollout's options: `threads`, the manifest at `manifest`, nothing
/// replaced.
fn options<'a>(threads: usize, manifest: Option<&Path>) -> RolloutOptions<'a> {
    RolloutOptions {
        pool: PoolOptions {
            threads,
            ..PoolOptions::default()
        },
        existing: Existing::Refuse,
        manifest: manifest.map(Path::to_owned),
        keep: Vec::new(),
    }
}

#[test]
fn reused_sims_write_the_bytes_of_fresh_ones_in_any_order() {
    let dir = scratch("reuse");
    let setup = tabletop();
    let steps = [6, 11, 3, 8, 5];
    let jobs: Vec<Job> = steps
        .iter()
        .enumerate()
        .map(|(seed, &n)| {
            let actions = dir.join(format!("ep{seed}.csv"));
            arm_actions(&actions, n, seed);
            Job {
                actions,
                trace: dir.join(format!("out/ep{seed}.csv")),
            }
        })
        .collect();
    std::fs::create_dir_all(dir.join("out")).unwrap();
    std::fs::create_dir_all(dir.join("fresh")).unwrap();
    let fresh = fresh_bytes(&setup, &jobs, &dir.join("fresh"));
    // The episodes differ (so that equal bytes mean something).
    assert!(fresh.windows(2).all(|w| w[0] != w[1]));
    let orders: [&[usize]; 3] = [&[0, 1, 2, 3, 4], &[4, 3, 2, 1, 0], &[2, 0, 4, 1, 3]];
    for order in orders {
        for threads in [1, 2] {
            let ordered: Vec<Job> = order.iter().map(|&i| jobs[i].clone()).collect();
            let run = pool(&setup, &ordered, threads);
            assert_eq!(run.threads, threads);
            assert_eq!(run.progress.done, 5);
            for (&i, job) in order.iter().zip(&ordered) {
                assert!(
                    left(job) == fresh[i],
                    "ep{i}, order {order:?}, {threads} threads: not the fresh sim's bytes"
                );
            }
        }
    }
    // One sim for all the episodes, one after the other, by hand.
    let mut sim = setup.sim().unwrap();
    for &i in orders[2] {
        let actions = mjcontrol::files::read_actions(&jobs[i].actions, 7).unwrap();
        let options = TraceOptions {
            existing: Existing::ReplaceFile,
            stop: None,
        };
        let run = setup
            .run(&mut sim, &actions, &jobs[i].trace, options)
            .unwrap();
        assert!(
            std::fs::read(run.path).unwrap() == fresh[i],
            "ep{i} by hand"
        );
    }
}

#[test]
fn a_sim_that_failed_writes_the_bytes_of_a_fresh_one_after_its_reset() {
    // The tiny stack overflows once the falling box lands (after about
    // 0.28 s): MuJoCo's error poisons the sim mid-episode.
    let dir = scratch("poisoned");
    let model = MjModel::from_xml_str(support::TINY_STACK_DROP).unwrap();
    let config = ControllerConfig::from_json_str(
        r#"{"type": "JOINT_VELOCITY", "actuators": ["lift"]}"#,
        "c",
    )
    .unwrap();
    let setup = EpisodeSetup::new(model, config, EpisodeStart::default()).unwrap();
    let files = [
        ("a_long", "0.3\n".repeat(200)),
        ("b_short", "0.5\n-0.5\n0.2\n".into()),
    ];
    let jobs: Vec<Job> = files
        .iter()
        .map(|(name, text)| {
            let actions = dir.join(format!("{name}.csv"));
            std::fs::write(&actions, text).unwrap();
            Job {
                actions,
                trace: dir.join(format!("{name}.trace.csv")),
            }
        })
        .collect();
    std::fs::create_dir_all(dir.join("fresh")).unwrap();
    let fresh = fresh_bytes(&setup, &jobs, &dir.join("fresh"));
    let run = pool(&setup, &jobs, 1);
    let failed = run.results[0].as_ref().unwrap().as_ref().unwrap_err();
    assert!(failed.to_string().contains("policy step"), "{failed}");
    assert!(run.results[1].as_ref().unwrap().is_ok());
    assert!(left(&jobs[0]) == fresh[0], "the failed episode's rows");
    assert!(left(&jobs[1]) == fresh[1], "the episode after it");
}

#[test]
fn the_pool_counts_reports_fails_and_stops() {
    let dir = scratch("pool");
    let setup = tabletop();
    let mut jobs = Vec::new();
    for (k, steps) in [4, 4, 4, 4, 4, 4].into_iter().enumerate() {
        let actions = dir.join(format!("ep{k}.csv"));
        arm_actions(&actions, steps, k);
        jobs.push(Job {
            actions,
            trace: dir.join(format!("ep{k}.trace.csv")),
        });
    }
    // Episode 2 has rows of 6 values, not 7: it fails before it runs.
    std::fs::write(&jobs[2].actions, "0,0,0,0,0,0\n").unwrap();
    let manifest = dir.join("manifest.jsonl");
    let mut seen = Vec::new();
    let two = options(2, Some(&manifest));
    let run = run_rollout(&setup, &jobs, &two, |p| seen.push(*p)).unwrap();
    let last = *seen.last().unwrap();
    assert_eq!(last, run.pool.progress);
    assert_eq!(
        (last.total, last.done, last.failed, last.stopped),
        (6, 5, 1, 0)
    );
    assert_eq!(last.read, 5);
    assert_eq!(last.substeps, 5 * 4 * 25);
    assert_eq!(last.planned_substeps, 5 * 4 * 25);
    // Called as each episode ended, the counts never going back.
    assert!(seen.len() >= 6);
    assert!(seen
        .windows(2)
        .all(|w| w[0].done <= w[1].done && w[0].failed <= w[1].failed));
    let error = run.pool.results[2].as_ref().unwrap().as_ref().unwrap_err();
    assert!(
        matches!(error, TraceRunError::Trace(Error::BadInput { .. })),
        "{error}"
    );

    // The manifest: one whole line per episode.
    assert_eq!(run.manifest.unwrap().unwrap(), manifest);
    assert!(!partial_path(&manifest).exists());
    let entries = manifest_entries(&manifest);
    assert_eq!(entries.len(), 6);
    for entry in &entries {
        let k: usize = entry.episode.strip_prefix("ep").unwrap().parse().unwrap();
        assert_eq!(entry.actions, jobs[k].actions.display().to_string());
        if k == 2 {
            assert_eq!(entry.status, ManifestStatus::Failed);
            assert_eq!(
                (entry.trace.as_deref(), entry.sha256.as_deref()),
                (None, None)
            );
            assert!(
                entry.error.as_ref().unwrap().contains("line 1"),
                "{entry:?}"
            );
            continue;
        }
        assert_eq!(entry.status, ManifestStatus::Ok);
        assert_eq!(
            entry.trace.as_deref(),
            Some(format!("ep{k}.trace.csv").as_str())
        );
        assert_eq!((entry.policy_steps, entry.substeps), (4, 100));
        let sum = sha256_file(&jobs[k].trace).unwrap();
        assert_eq!(entry.sha256.as_deref(), Some(sum.as_str()));
        assert_eq!(entry.error, None);
    }

    // A stop after 6 policy steps in all: 1 episode done (4 steps), the
    // one running stopped after its 2nd, none other started.
    let asked = AtomicUsize::new(0);
    let stop = || asked.fetch_add(1, Ordering::SeqCst) >= 8;
    let mut seen = PoolProgress::default();
    let mut stopping = options(1, Some(&manifest));
    stopping.pool.stop = Some(&stop);
    stopping.existing = Existing::ReplaceFile;
    let run = run_rollout(&setup, &jobs, &stopping, |p| seen = *p).unwrap();
    assert_eq!((seen.done, seen.failed, seen.stopped), (1, 0, 1));
    let results = &run.pool.results;
    assert!(results[2..].iter().all(Option::is_none));
    let Some(Err(TraceRunError::Interrupted {
        policy_steps, kept, ..
    })) = &results[1]
    else {
        panic!("{:?}", results[1]);
    };
    assert_eq!((*policy_steps, kept.rows), (2, 2 * 25));
    let entries = manifest_entries(&manifest);
    assert_eq!(entries.len(), 2);
    let stopped = entries.iter().find(|e| e.episode == "ep1").unwrap();
    assert_eq!(stopped.status, ManifestStatus::Failed);
    assert_eq!(stopped.trace.as_deref(), Some("ep1.trace.csv.partial"));
    assert_eq!(
        stopped.sha256.as_deref(),
        Some(sha256_file(&partial_path(&jobs[1].trace)).unwrap().as_str())
    );
    assert!(stopped
        .error
        .as_ref()
        .unwrap()
        .starts_with("stopped after 2 policy steps"));

    // An existing manifest is not replaced under Existing::Refuse: nothing runs.
    let refused = run_rollout(&setup, &jobs[..1], &options(1, Some(&manifest)), |_| {});
    let error = refused.unwrap_err();
    assert!(error.to_string().contains("manifest.jsonl"), "{error}");
    let zero = run_rollout(&setup, &jobs, &options(0, None), |_| {});
    assert!(matches!(zero, Err(PoolError::Options(_))));
    let zero = PoolOptions {
        threads: 0,
        ..PoolOptions::default()
    };
    let traces = |job: &Job| Ok(TraceFile::new(&job.trace, Existing::Refuse));
    assert!(run_pool(&setup, &jobs, &zero, &traces, |_, ()| {}, |_| {}).is_err());
}

/// Two actions files whose names differ only in bytes that are not UTF-8
/// (`bad\xff.csv`, `bad\xfe.csv`) would be named alike in a manifest:
/// with a manifest, the pool refuses them before anything runs (without
/// one they run, their traces named by their own bytes).
#[test]
fn a_manifest_refuses_names_that_are_not_utf8() {
    use std::ffi::OsStr;
    use std::os::unix::ffi::OsStrExt;
    let dir = scratch("not-utf8");
    let setup = tabletop();
    let jobs: Vec<Job> = [&b"bad\xff"[..], &b"bad\xfe"[..]]
        .iter()
        .map(|stem| {
            let mut name = stem.to_vec();
            name.extend_from_slice(b".csv");
            let actions = dir.join(OsStr::from_bytes(&name));
            arm_actions(&actions, 2, 0);
            Job::in_dir(&actions, &dir.join("out"))
        })
        .collect();
    std::fs::create_dir_all(dir.join("out")).unwrap();
    let manifest = dir.join("out/manifest.jsonl");
    let run = run_rollout(&setup, &jobs, &options(1, Some(&manifest)), |_| {});
    let error = run.unwrap_err();
    assert!(matches!(&error, PoolError::NotUtf8 { path } if *path == jobs[0].actions));
    assert!(error.to_string().contains("not UTF-8"), "{error}");
    assert!(!manifest.exists() && !partial_path(&manifest).exists());
    assert!(!jobs[0].trace.exists() && !jobs[1].trace.exists());
    // Without a manifest the names are only paths: both run.
    let run = run_rollout(&setup, &jobs, &options(1, None), |_| {}).unwrap();
    assert!(run.pool.results.iter().all(|r| matches!(r, Some(Ok(_)))));
    assert!(jobs[0].trace.is_file() && jobs[1].trace.is_file());
}

#[test]
fn sha256_is_fips_180_2s() {
    let dir = scratch("sha");
    let path = dir.join("abc");
    std::fs::write(&path, "abc").unwrap();
    // FIPS 180-2, appendix B.1.
    assert_eq!(
        sha256_file(&path).unwrap(),
        "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
    );
    assert!(sha256_file(&dir.join("none")).is_err());
}

#[test]
fn a_start_state_with_an_infinite_ctrl_is_refused() {
    let model = MjModel::from_xml_str(
        r#"<mujoco><worldbody><body><joint name="a" type="hinge"/><geom size="0.1"/></body>
             <body pos="1 0 0"><joint name="b" type="hinge"/><geom size="0.1"/></body></worldbody>
           <actuator><velocity name="ma" joint="a"/>
             <motor name="mb" joint="b" ctrllimited="true" ctrlrange="-2 2"/></actuator>
           <keyframe><key name="k" ctrl="0 inf"/></keyframe></mujoco>"#,
    )
    .unwrap();
    let mut sim = MjSim::new(Arc::new(model)).unwrap();
    let start = StartState::Keyframe("k".into());
    let error = start.apply(&mut sim, None).unwrap_err();
    let Error::NonFiniteStart {
        field,
        index,
        value,
        ..
    } = &error
    else {
        panic!("{error}");
    };
    assert_eq!((*field, *index, *value), ("ctrl", 1, f64::INFINITY));
    assert_eq!(
        error.to_string(),
        "keyframe \"k\" sets ctrl[1] (actuator \"mb\", ctrlrange [-2, 2]) to inf, \
         not a finite number; give it a finite value"
    );
    StartState::ModelDefaults.apply(&mut sim, None).unwrap();
    check_start_state(&sim, &StartState::ModelDefaults).unwrap();
    let unknown = StartState::Keyframe("nope".into())
        .apply(&mut sim, None)
        .unwrap_err();
    assert!(unknown.to_string().contains("\"k\""), "{unknown}");
}

/// arm7 from `home` at 20 Hz, its joint1 driven by [`Panicky`].
fn panicky_setup() -> EpisodeSetup {
    let model = MjModel::from_xml_path(format!("{ASSETS}/arm7.xml")).unwrap();
    let config = support::joint1_config("PANICKY", Panicky::default());
    let start = EpisodeStart {
        state: StartState::Keyframe("home".into()),
        control_freq: Some(20.0),
        ..EpisodeStart::default()
    };
    EpisodeSetup::new(model, config, start).unwrap()
}

/// One job per actions text, `dir/epK.csv`, its trace in `dir/out`.
fn panicky_jobs(dir: &Path, texts: &[&str]) -> Vec<Job> {
    std::fs::create_dir_all(dir.join("out")).unwrap();
    texts
        .iter()
        .enumerate()
        .map(|(k, text)| {
            let actions = dir.join(format!("ep{k}.csv"));
            std::fs::write(&actions, text).unwrap();
            Job::in_dir(&actions, &dir.join("out"))
        })
        .collect()
}

/// A controller that panics fails its own episode, its rows so far kept,
/// and the worker runs the next episode (as a batch fails only the
/// environment whose controller panicked).
#[test]
fn a_panicking_controller_fails_its_episode_and_the_pool_runs_on() {
    let dir = scratch("panic");
    let setup = panicky_setup();
    let jobs = panicky_jobs(
        &dir,
        &["0.1\n0.1\n0.1\n", "0.1\n0.1\n-1\n0.1\n", "0.2\n0.2\n"],
    );
    let run = pool(&setup, &jobs, 1);
    let failed = run.results[1].as_ref().unwrap().as_ref().unwrap_err();
    let TraceRunError::Replay {
        policy_step, kept, ..
    } = failed
    else {
        panic!("{failed}")
    };
    assert_eq!(*policy_step, 2);
    assert!(
        matches!(failed.error().map(Error::root), Some(Error::Panicked { message, .. }) if message == "a negative action"),
        "{failed:?}"
    );
    assert_eq!(kept.rows, 2 * setup.substeps(), "the two steps before it");
    for k in [0, 2] {
        let ok = run.results[k].as_ref().unwrap().as_ref().unwrap();
        assert_eq!(ok.summary.policy_steps, [3, 4, 2][k]);
    }
}

/// In a rollout on two threads, with a manifest: the episode whose
/// controller panics fails (its line says so, its rows kept in its
/// `.partial`), and every other episode finishes, its line in the
/// manifest.
#[test]
fn a_panicking_controller_fails_only_its_episode_of_a_rollout() {
    let dir = scratch("panic-rollout");
    let setup = panicky_setup();
    let texts = [
        "0.1\n0.1\n0.1\n",
        "0.1\n-1\n0.1\n",
        "0.2\n0.2\n",
        "0.3\n0.3\n0.3\n0.3\n",
        "-0.5\n",
        "0.1\n",
    ];
    let jobs = panicky_jobs(&dir, &texts);
    let manifest = dir.join("out/manifest.jsonl");
    let run = run_rollout(&setup, &jobs, &options(2, Some(&manifest)), |_| {}).unwrap();
    assert_eq!(run.pool.threads, 2);
    let progress = run.pool.progress;
    assert_eq!((progress.done, progress.failed), (4, 2));
    for (k, result) in run.pool.results.iter().enumerate() {
        let result = result.as_ref().unwrap();
        match k {
            1 | 4 => {
                let error = result.as_ref().unwrap_err();
                assert!(
                    matches!(error.error().map(Error::root), Some(Error::Panicked { message, .. }) if message == "a negative action"),
                    "{error:?}"
                );
            }
            _ => assert!(result.is_ok(), "ep{k}: {result:?}"),
        }
    }
    assert_eq!(run.manifest.unwrap().unwrap(), manifest);
    let mut entries = manifest_entries(&manifest);
    entries.sort_by(|a, b| a.episode.cmp(&b.episode));
    assert_eq!(entries.len(), 6, "{entries:?}");
    for (k, entry) in entries.iter().enumerate() {
        assert_eq!(entry.episode, format!("ep{k}"));
        let steps = texts[k].lines().count();
        match k {
            1 => {
                assert_eq!(entry.status, ManifestStatus::Failed);
                assert_eq!(entry.trace.as_deref(), Some("ep1.csv.partial"));
                assert_eq!((entry.policy_steps, entry.substeps), (1, setup.substeps()));
                assert!(
                    entry.error.as_ref().unwrap().contains("a negative action"),
                    "{entry:?}"
                );
            }
            4 => {
                assert_eq!(entry.status, ManifestStatus::Failed);
                assert_eq!(entry.policy_steps, 0);
            }
            _ => {
                assert_eq!(entry.status, ManifestStatus::Ok, "{entry:?}");
                assert_eq!(entry.trace.as_deref(), Some(format!("ep{k}.csv").as_str()));
                assert_eq!(entry.policy_steps, steps);
                let sum = sha256_file(&jobs[k].trace).unwrap();
                assert_eq!(entry.sha256.as_deref(), Some(sum.as_str()));
            }
        }
    }
}

/// A saved state as the start: every episode starts at its time and
/// positions, on a fresh sim or one that ran another episode before.
#[test]
fn episodes_start_from_a_saved_state() {
    let dir = scratch("state-start");
    let reference = tabletop();
    let mut sim = reference.sim().unwrap();
    let mut control = reference.prepare(&mut sim).unwrap();
    for _ in 0..3 {
        control.policy_step(&mut sim, &[0.3; 7]).unwrap();
    }
    let saved = sim.state();
    let model = Arc::clone(reference.model());
    let config = ControllerConfig::from_path(format!("{ASSETS}/configs/arm.json")).unwrap();
    let start = EpisodeStart {
        state: StartState::State(saved.clone()),
        ..EpisodeStart::default()
    };
    let setup = EpisodeSetup::new(model, config, start).unwrap();
    let jobs: Vec<Job> = (0..3)
        .map(|k| {
            let actions = dir.join(format!("ep{k}.csv"));
            arm_actions(&actions, 4, k % 2);
            Job::in_dir(&actions, &dir.join("out"))
        })
        .collect();
    std::fs::create_dir_all(dir.join("out")).unwrap();
    let run = pool(&setup, &jobs, 1);
    assert_eq!(run.progress.done, 3);
    // ep0 and ep2 run the same actions: one on the fresh sim, one after
    // another episode.
    assert!(left(&jobs[0]) == left(&jobs[2]));
    let trace = mjcontrol::trace::Trace::read(&jobs[0].trace).unwrap();
    assert_eq!(trace.rows.len(), 4 * setup.substeps());
    let mut fresh = MjSim::new(Arc::clone(setup.model())).unwrap();
    setup.prepare(&mut fresh).unwrap();
    assert_eq!(fresh.time(), saved.time());
    assert_eq!(fresh.qpos(), sim.qpos());
}

/// A replay reads its actions file as it runs: rewritten shorter after it
/// was checked, the replay stops with an error naming the file where the
/// rows run out, having run the rows it had; changed before the stream is
/// opened, the stream is refused.
#[test]
fn an_actions_file_changed_under_a_replay_stops_it_with_an_error() {
    use mjcontrol::files::ActionsFile;
    use mjcontrol::replay::Replay;
    let dir = scratch("changed_actions");
    let path = dir.join("ep.csv");
    arm_actions(&path, 30, 0);
    let file = ActionsFile::open(&path, 7).unwrap();
    assert_eq!(file.rows(), 30);
    let stream = file.stream().unwrap();
    arm_actions(&path, 10, 0);
    let mut sim = MjSim::from_xml_path(format!("{ASSETS}/arm7_tabletop.xml")).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    sim.forward().unwrap();
    let config = ControllerConfig::from_path(format!("{ASSETS}/configs/arm.json")).unwrap();
    let mut control = config.build_loop(&sim, None).unwrap();
    let mut replay = Replay::new(&sim, &mut control).unwrap();
    let failure = replay.run(&mut sim, stream, ()).unwrap_err();
    assert_eq!(failure.policy_step, 10);
    let message = failure.error.to_string();
    assert!(message.contains("ep.csv"), "{message}");
    assert!(
        message.contains("changed while it was replayed"),
        "{message}"
    );
    assert!(message.contains("30 rows"), "{message}");
    // Changed again (longer) before a stream is opened: refused at once.
    arm_actions(&path, 40, 0);
    let message = file.stream().unwrap_err().to_string();
    assert!(
        message.contains("changed while it was replayed"),
        "{message}"
    );
}

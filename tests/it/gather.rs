//! The gather check of a sharded rollout: whole shards pass; a missing
//! shard, a missing, failed, duplicated or altered episode, and one that
//! no manifest lists are each found and named.

use std::path::{Path, PathBuf};

use mjcontrol::config::ControllerConfig;
use mjcontrol::episodes::{EpisodeSetup, EpisodeStart, Job, PoolOptions, StartState};
use mjcontrol::files::Existing;
use mjcontrol::gather::gather;
use mjcontrol::rollout::{manifest_path, run_rollout, RolloutOptions, Shard};
use mjcontrol::MjModel;

use crate::support::{self, ASSETS};

/// Six episodes of arm7 in `dir/actions`, the fourth of which fails (a
/// NaN action), rolled out in 3 shards into `dir/out`: the jobs.
fn sharded(dir: &Path) -> Vec<Job> {
    let model = MjModel::from_xml_path(format!("{ASSETS}/arm7.xml")).unwrap();
    let config = ControllerConfig::from_path(format!("{ASSETS}/configs/arm.json")).unwrap();
    let start = EpisodeStart {
        state: StartState::Keyframe("home".into()),
        ..EpisodeStart::default()
    };
    let setup = EpisodeSetup::new(model, config, start).unwrap();
    std::fs::create_dir_all(dir.join("actions")).unwrap();
    std::fs::create_dir_all(dir.join("out")).unwrap();
    let jobs: Vec<Job> = (0..6)
        .map(|k| {
            let actions = dir.join(format!("actions/ep{k}.csv"));
            let value = if k == 3 {
                "NaN".to_owned()
            } else {
                format!("0.{k}")
            };
            std::fs::write(&actions, format!("{value},0,0,0,0,0,0.1\n").repeat(3)).unwrap();
            Job::in_dir(&actions, &dir.join("out"))
        })
        .collect();
    for i in 0..3 {
        let shard = Shard::new(i, 3).unwrap();
        let mine: Vec<Job> = shard.select(&jobs).cloned().collect();
        let options = RolloutOptions {
            pool: PoolOptions {
                threads: 1,
                ..PoolOptions::default()
            },
            existing: Existing::Refuse,
            manifest: Some(manifest_path(&dir.join("out"), Some(shard))),
            keep: Vec::new(),
        };
        run_rollout(&setup, &mine, &options, |_| {}).unwrap();
    }
    jobs
}

fn problems(dirs: &[PathBuf], jobs: Option<&[Job]>) -> Vec<String> {
    gather(dirs, jobs).unwrap().problems
}

#[test]
fn gather_finds_failed_missing_duplicated_and_altered_episodes() {
    let dir = support::scratch_dir("gather", "all");
    let jobs = sharded(&dir);
    let out = vec![dir.join("out")];
    // ep3 failed, and is the only problem.
    let found = gather(&out, Some(&jobs)).unwrap();
    assert_eq!(
        (found.shards, found.whole, found.manifests.len()),
        (Some(3), 5, 3)
    );
    assert_eq!(found.problems.len(), 1, "{:?}", found.problems);
    assert!(
        found.problems[0].starts_with("ep3: failed: "),
        "{:?}",
        found.problems
    );
    assert!(
        found.problems[0].contains("manifest-0-of-3.jsonl line 2"),
        "{:?}",
        found.problems
    );

    // Without ep3: whole. The same directory twice is read once.
    let whole: Vec<Job> = jobs
        .iter()
        .filter(|j| !j.trace.ends_with("ep3.csv"))
        .cloned()
        .collect();
    let manifest = dir.join("out/manifest-0-of-3.jsonl");
    let text = std::fs::read_to_string(&manifest).unwrap();
    let kept: Vec<&str> = text.lines().filter(|l| !l.contains("\"ep3\"")).collect();
    std::fs::write(&manifest, kept.join("\n") + "\n").unwrap();
    let twice = vec![dir.join("out"), dir.join("out/../out")];
    let found = gather(&twice, Some(&whole)).unwrap();
    assert!(found.is_complete(), "{:?}", found.problems);
    assert_eq!(found.whole, 5);
    // ... but against all six actions files ep3 is in no manifest.
    assert_eq!(problems(&out, Some(&jobs)), ["ep3: in no manifest"]);

    // An altered trace, a deleted one.
    let mut altered = std::fs::read(dir.join("out/ep1.csv")).unwrap();
    *altered.last_mut().unwrap() ^= 1;
    std::fs::write(dir.join("out/ep1.csv"), altered).unwrap();
    std::fs::remove_file(dir.join("out/ep2.csv")).unwrap();
    let found = problems(&out, Some(&whole));
    assert_eq!(found.len(), 2, "{found:?}");
    assert!(found
        .iter()
        .any(|p| p.starts_with("ep1: ep1.csv does not have the recorded sha256")));
    assert!(found
        .iter()
        .any(|p| p.starts_with("ep2: ep2.csv is missing")));

    // A line twice (a shard's manifest copied into another directory).
    let other = dir.join("copy");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::copy(
        dir.join("out/manifest-1-of-3.jsonl"),
        other.join("manifest-1-of-3.jsonl"),
    )
    .unwrap();
    let found = problems(&[dir.join("out"), other], None);
    assert!(
        found.iter().any(|p| p.starts_with("shard 1: 2 manifests")),
        "{found:?}"
    );
    assert!(
        found
            .iter()
            .any(|p| p.starts_with("ep1: twice, in manifest-1-of-3.jsonl line 1")),
        "{found:?}"
    );

    // A missing shard manifest, and one left as a .partial by a kill.
    std::fs::rename(&manifest, dir.join("out/manifest-0-of-3.jsonl.partial")).unwrap();
    std::fs::remove_file(dir.join("out/manifest-2-of-3.jsonl")).unwrap();
    let found = problems(&out, None);
    assert!(
        found
            .iter()
            .any(|p| p.starts_with("manifest-0-of-3.jsonl: missing, only")),
        "{found:?}"
    );
    assert!(
        found
            .iter()
            .any(|p| p.starts_with("manifest-2-of-3.jsonl: missing (shard 2 has not run)")),
        "{found:?}"
    );
    // No manifest at all.
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    assert!(problems(&[empty], None)[0].ends_with("no manifest in it"));
}

#[cfg(feature = "cli")]
#[test]
fn the_gather_command_exits_1_listing_the_problems() {
    let dir = support::scratch_dir("gather", "cli");
    sharded(&dir);
    let (out, actions) = (dir.join("out"), dir.join("actions"));
    let run = crate::cli::mjcontrol(&[
        "gather",
        out.to_str().unwrap(),
        "--actions",
        actions.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{stderr}");
    assert!(stderr.starts_with("error: ep3: failed: "), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        stdout.contains("gather: 1 problem (5 episodes of 3 shards whole)"),
        "{stdout}"
    );
}

//! The compiled-model cache: a model loaded from its entry runs the same
//! physics, byte for byte, as the compiled one; a changed mesh makes
//! another entry, even one rewritten in place after its digest was
//! remembered; writers at once leave one whole entry; a damaged entry
//! is compiled again; the size limit holds.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use mjcontrol::config::ControllerConfig;
use mjcontrol::episodes::{EpisodeSetup, EpisodeStart, StartState};
use mjcontrol::files::Existing;
use mjcontrol::replay::TraceOptions;
use mjcontrol::sim::{CacheUse, ModelCache};
use mjcontrol::{MjModel, MjSim};

use crate::support::{self, ASSETS};

fn scratch(name: &str) -> PathBuf {
    support::scratch_dir("cache", name)
}

/// A cube mesh (OBJ) of half-size `half`.
fn cube_obj(half: f64) -> String {
    let mut text = String::new();
    for i in 0..8 {
        let c = |bit: usize| if i >> bit & 1 == 1 { half } else { -half };
        text += &format!("v {} {} {}\n", c(0), c(1), c(2));
    }
    for f in [
        [1, 3, 4, 2],
        [5, 6, 8, 7],
        [1, 2, 6, 5],
        [3, 7, 8, 4],
        [1, 5, 7, 3],
        [2, 4, 8, 6],
    ] {
        text += &format!(
            "f {} {} {}\nf {} {} {}\n",
            f[0], f[1], f[2], f[0], f[2], f[3]
        );
    }
    text
}

/// A model in `dir` whose block is the mesh `block.obj`, dropped on a
/// floor: `dir/scene.xml`.
fn mesh_scene(dir: &Path, half: f64) -> PathBuf {
    std::fs::write(dir.join("block.obj"), cube_obj(half)).unwrap();
    let xml = r#"<mujoco>
  <asset><mesh name="block" file="block.obj"/></asset>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body pos="0 0 0.2" euler="10 20 30"><freejoint/><geom type="mesh" mesh="block" mass="0.3"/></body>
  </worldbody>
</mujoco>"#;
    let path = dir.join("scene.xml");
    std::fs::write(&path, xml).unwrap();
    path
}

/// The bytes of qpos after 300 steps of a fresh sim of `model`.
fn dropped(model: MjModel) -> Vec<u8> {
    let mut sim = MjSim::new(Arc::new(model)).unwrap();
    for _ in 0..300 {
        sim.step().unwrap();
    }
    sim.qpos().iter().flat_map(|q| q.to_le_bytes()).collect()
}

fn entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    names
}

#[test]
fn a_cached_model_runs_the_bytes_of_the_compiled_one() {
    let dir = scratch("identical");
    let cache = ModelCache::new(dir.join("cache"), 1 << 30);
    let scene = mesh_scene(&dir, 0.03);
    let compiled = MjModel::from_xml_path(&scene).unwrap();
    let (first, used) = cache.load(&scene).unwrap();
    assert!(matches!(used, CacheUse::Stored(_)), "{used:?}");
    let (hit, used) = cache.load(&scene).unwrap();
    assert!(matches!(used, CacheUse::Hit(_)), "{used:?}");
    assert_eq!(hit.digest(), compiled.digest());
    assert_eq!(hit.arena(), compiled.arena());
    let reference = dropped(compiled);
    assert_eq!(dropped(first), reference);
    assert_eq!(dropped(hit), reference);

    // A controlled episode's trace, byte for byte.
    let tabletop = Path::new(ASSETS).join("arm7_tabletop.xml");
    let config = ControllerConfig::from_path(format!("{ASSETS}/configs/arm.json")).unwrap();
    let start = EpisodeStart {
        state: StartState::Keyframe("home".into()),
        ..EpisodeStart::default()
    };
    let actions: Vec<Vec<f64>> = (0..40)
        .map(|k| {
            (0..7)
                .map(|i| (0.3 * k as f64 + 0.7 * i as f64).sin())
                .collect()
        })
        .collect();
    let trace = |model: MjModel, name: &str| {
        let setup = EpisodeSetup::new(model, config.clone(), start.clone()).unwrap();
        let mut sim = setup.sim().unwrap();
        let options = TraceOptions {
            existing: Existing::ReplaceFile,
            stop: None,
        };
        let run = setup
            .run(&mut sim, &actions, &dir.join(name), options)
            .unwrap();
        std::fs::read(run.path).unwrap()
    };
    let reference = trace(MjModel::from_xml_path(&tabletop).unwrap(), "compiled.csv");
    cache.load(&tabletop).unwrap();
    let (cached, used) = cache.load(&tabletop).unwrap();
    assert!(matches!(used, CacheUse::Hit(_)), "{used:?}");
    assert_eq!(trace(cached, "cached.csv"), reference);
}

#[test]
fn a_changed_mesh_file_is_another_entry() {
    let dir = scratch("mesh");
    let cache = ModelCache::new(dir.join("cache"), 1 << 30);
    let scene = mesh_scene(&dir, 0.03);
    let (small, _) = cache.load(&scene).unwrap();
    // Only the mesh file changes, not the XML.
    std::fs::write(dir.join("block.obj"), cube_obj(0.05)).unwrap();
    let (big, used) = cache.load(&scene).unwrap();
    assert!(
        matches!(used, CacheUse::Stored(_)),
        "a changed mesh hit: {used:?}"
    );
    assert_ne!(big.digest(), small.digest());
    assert_eq!(
        big.digest(),
        MjModel::from_xml_path(&scene).unwrap().digest()
    );
    assert_eq!(entries(cache.dir()).len(), 2);
    // Changed back: the first entry again.
    std::fs::write(dir.join("block.obj"), cube_obj(0.03)).unwrap();
    let (again, used) = cache.load(&scene).unwrap();
    assert!(matches!(used, CacheUse::Hit(_)), "{used:?}");
    assert_eq!(again.digest(), small.digest());
}

#[test]
fn writers_at_once_leave_one_whole_entry() {
    let dir = scratch("concurrent");
    let scene = mesh_scene(&dir, 0.03);
    let digest = MjModel::from_xml_path(&scene).unwrap().digest();
    let cache = ModelCache::new(dir.join("cache"), 1 << 30);
    let barrier = std::sync::Barrier::new(6);
    std::thread::scope(|scope| {
        let loads: Vec<_> = (0..6)
            .map(|_| {
                scope.spawn(|| {
                    barrier.wait();
                    cache.load(&scene).unwrap()
                })
            })
            .collect();
        for load in loads {
            let (model, used) = load.join().unwrap();
            assert_eq!(model.digest(), digest);
            assert!(!matches!(used, CacheUse::Compiled(_)), "{used:?}");
        }
    });
    let names = entries(cache.dir());
    assert_eq!(names.len(), 1, "{names:?}");
    assert!(names[0].ends_with(".mjb"), "{names:?}");
    let (_, used) = cache.load(&scene).unwrap();
    assert!(matches!(used, CacheUse::Hit(_)), "{used:?}");
}

#[test]
fn a_damaged_entry_is_compiled_again_and_replaced() {
    let dir = scratch("damaged");
    let scene = mesh_scene(&dir, 0.03);
    let cache = ModelCache::new(dir.join("cache"), 1 << 30);
    let (model, used) = cache.load(&scene).unwrap();
    let CacheUse::Stored(entry) = used else {
        panic!("{used:?}")
    };
    let whole = std::fs::read(&entry).unwrap();
    let mut flipped = whole.clone();
    flipped[whole.len() / 2] ^= 1;
    let grown = [&whole[..], b"x"].concat();
    for damaged in [
        &whole[..whole.len() - 1],
        &whole[..10],
        &flipped[..],
        &grown[..],
    ] {
        std::fs::write(&entry, damaged).unwrap();
        let (again, used) = cache.load(&scene).unwrap();
        assert!(matches!(used, CacheUse::Stored(_)), "{used:?}");
        assert_eq!(again.digest(), model.digest());
        assert_eq!(std::fs::read(&entry).unwrap(), whole);
    }
}

#[test]
fn the_limit_removes_the_least_recently_used_entries() {
    let dir = scratch("limit");
    let one = {
        let probe = ModelCache::new(dir.join("probe"), 1 << 30);
        let (_, used) = probe.load(&mesh_scene(&dir, 0.03)).unwrap();
        let CacheUse::Stored(entry) = used else {
            panic!("{used:?}")
        };
        std::fs::metadata(entry).unwrap().len()
    };
    // Room for two entries, not three.
    let cache = ModelCache::new(dir.join("cache"), 2 * one + one / 2);
    let mut stored = Vec::new();
    for half in [0.03, 0.04, 0.05] {
        let (_, used) = cache.load(&mesh_scene(&dir, half)).unwrap();
        let CacheUse::Stored(entry) = used else {
            panic!("{used:?}")
        };
        stored.push(entry);
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert!(!stored[0].exists() && stored[1].exists() && stored[2].exists());
    // Too small for even one: compiled, not stored, and says why.
    let tiny = ModelCache::new(dir.join("tiny"), 100);
    let (_, used) = tiny.load(&mesh_scene(&dir, 0.03)).unwrap();
    match used {
        CacheUse::Compiled(why) => assert!(why.contains("limit"), "{why}"),
        other => panic!("{other:?}"),
    }
}

/// MJCF text (a demo's `model_file`) is cached by its bytes and those of
/// the files it opens: the hit runs the compiled model's bytes; other
/// text, or a changed mesh under the same text, is another entry.
#[test]
fn model_text_is_cached_by_its_bytes_and_its_files() {
    let dir = scratch("text");
    let cache = ModelCache::new(dir.join("cache"), 1 << 30);
    let scene = mesh_scene(&dir, 0.03);
    // The text names its mesh by absolute path, as robosuite's saved
    // model_files do.
    let mesh = dir.join("block.obj");
    let xml = std::fs::read_to_string(&scene).unwrap().replace(
        "file=\"block.obj\"",
        &format!("file=\"{}\"", mesh.display()),
    );
    let compiled = MjModel::from_xml_str(&xml).unwrap();
    let (_, used) = cache.load_str(&xml).unwrap();
    assert!(matches!(used, CacheUse::Stored(_)), "{used:?}");
    let (hit, used) = cache.load_str(&xml).unwrap();
    assert!(matches!(used, CacheUse::Hit(_)), "{used:?}");
    assert_eq!(hit.digest(), compiled.digest());
    assert_eq!(dropped(hit), dropped(compiled));
    // Other text: another entry.
    let other = xml.replace("mass=\"0.3\"", "mass=\"0.4\"");
    let (heavier, used) = cache.load_str(&other).unwrap();
    assert!(matches!(used, CacheUse::Stored(_)), "{used:?}");
    assert_eq!(
        heavier.digest(),
        MjModel::from_xml_str(&other).unwrap().digest()
    );
    // The same text, its mesh changed: another entry, never the stale one.
    std::fs::write(&mesh, cube_obj(0.05)).unwrap();
    let (big, used) = cache.load_str(&xml).unwrap();
    assert!(
        matches!(used, CacheUse::Stored(_)),
        "a changed mesh hit: {used:?}"
    );
    assert_eq!(big.digest(), MjModel::from_xml_str(&xml).unwrap().digest());
    assert_eq!(entries(cache.dir()).len(), 3);
}

/// A mesh file's digest is remembered for the process once the file has
/// settled (meshes shared by many models are hashed once), but a file
/// rewritten in place afterwards, to the same length and with its
/// modification time set back, is still another entry: the write moved
/// its change time.
#[test]
fn a_settled_mesh_rewritten_in_place_is_another_entry() {
    let dir = scratch("settled");
    let cache = ModelCache::new(dir.join("cache"), 1 << 30);
    let scene = mesh_scene(&dir, 0.03);
    let mesh = dir.join("block.obj");
    let written = std::fs::metadata(&mesh).unwrap().modified().unwrap();
    // Older than the 3 s a file must have settled for, whole seconds
    // rounded against it.
    std::thread::sleep(std::time::Duration::from_millis(5200));
    let (small, used) = cache.load(&scene).unwrap();
    assert!(matches!(used, CacheUse::Stored(_)), "{used:?}");
    let (_, used) = cache.load(&scene).unwrap();
    assert!(matches!(used, CacheUse::Hit(_)), "{used:?}");
    let bigger = cube_obj(0.04);
    assert_eq!(bigger.len(), cube_obj(0.03).len());
    let file = std::fs::OpenOptions::new().write(true).open(&mesh).unwrap();
    std::io::Write::write_all(&mut &file, bigger.as_bytes()).unwrap();
    file.set_modified(written).unwrap();
    drop(file);
    assert_eq!(
        std::fs::metadata(&mesh).unwrap().modified().unwrap(),
        written
    );
    let (big, used) = cache.load(&scene).unwrap();
    assert!(
        matches!(used, CacheUse::Stored(_)),
        "a mesh rewritten in place hit its old entry: {used:?}"
    );
    assert_ne!(big.digest(), small.digest());
    assert_eq!(
        big.digest(),
        MjModel::from_xml_path(&scene).unwrap().digest()
    );
}

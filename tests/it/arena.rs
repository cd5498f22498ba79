//! The arena (`<size njmax nconmax nstack>`): a sized or fitted one runs
//! the same physics, byte for byte, as the model's own, and one too small
//! for the scene is an error at the step that overflowed, never a
//! silent change.

use std::path::{Path, PathBuf};

use mjcontrol::config::ControllerConfig;
use mjcontrol::episodes::{EpisodeSetup, EpisodeStart, StartState};
use mjcontrol::files::{read_actions, Existing};
use mjcontrol::replay::{TraceOptions, TraceRunError};
use mjcontrol::sim::{Arena, ArenaSize};
use mjcontrol::{Error, MjModel};

use crate::support::{self, ASSETS};

fn scratch(name: &str) -> PathBuf {
    support::scratch_dir("arena", name)
}

/// arm7 beside a table with four resting blocks (contacts every step),
/// from `home`, its arena sized as `arena` says before the data is made.
fn tabletop(arena: Option<ArenaSize>) -> EpisodeSetup {
    let mut model = MjModel::from_xml_path(format!("{ASSETS}/arm7_tabletop.xml")).unwrap();
    if let Some(size) = arena {
        model.set_arena(size).unwrap();
    }
    let config = ControllerConfig::from_path(format!("{ASSETS}/configs/arm.json")).unwrap();
    let start = EpisodeStart {
        state: StartState::Keyframe("home".into()),
        ..EpisodeStart::default()
    };
    EpisodeSetup::new(model, config, start).unwrap()
}

/// 60 policy steps of joint velocities that swing the arm into the blocks.
fn actions(dir: &Path) -> Vec<Vec<f64>> {
    let path = dir.join("actions.csv");
    let mut text = String::new();
    for k in 0..60 {
        let row: Vec<String> = (0..7)
            .map(|i| (0.9 * (0.3 * k as f64 + 0.7 * i as f64).sin()).to_string())
            .collect();
        text += &(row.join(",") + "\n");
    }
    std::fs::write(&path, text).unwrap();
    read_actions(&path, 7).unwrap()
}

/// The trace of one episode of `actions` on `setup`, as bytes.
#[allow(clippy::result_large_err)]
fn trace(
    setup: &EpisodeSetup,
    actions: &[Vec<f64>],
    path: &Path,
) -> Result<Vec<u8>, TraceRunError> {
    let mut sim = setup.sim().unwrap();
    let options = TraceOptions {
        existing: Existing::ReplaceFile,
        stop: None,
    };
    let run = setup.run(&mut sim, actions, path, options)?;
    Ok(std::fs::read(run.path).unwrap())
}

#[test]
fn a_sized_or_fitted_arena_writes_the_bytes_of_the_models_own() {
    let dir = scratch("identical");
    let actions = actions(&dir);
    let own = tabletop(None);
    let own_size = own.model().arena();
    let reference = trace(&own, &actions, &dir.join("own.csv")).unwrap();

    // What the episode used is far below the file's sizes, and not nothing.
    let used = own.warm_up(&actions).unwrap();
    assert!(
        used.nconmax > 0 && used.njmax > 0 && used.nstack > 0,
        "{used:?}"
    );
    assert!(used.njmax < own_size.njmax && used.nconmax < own_size.nconmax);

    // Exactly what it used: the smallest arena that drops nothing.
    let tight = tabletop(Some(used));
    assert_eq!(tight.model().arena(), used);
    assert_eq!(tight.model().digest(), own.model().digest());
    assert_eq!(
        trace(&tight, &actions, &dir.join("tight.csv")).unwrap(),
        reference
    );

    // Fitted from a warm-up: resized in place, then the same bytes.
    let fitted = tabletop(None).with_arena(Arena::Fit, &actions).unwrap();
    assert_eq!(fitted.model().arena(), ArenaSize::fitted(used, own_size));
    assert_eq!(
        trace(&fitted, &actions, &dir.join("fit.csv")).unwrap(),
        reference
    );

    // A copy for a model that is shared: the same bytes too.
    let shared =
        std::sync::Arc::new(MjModel::from_xml_path(format!("{ASSETS}/arm7_tabletop.xml")).unwrap());
    let copy = shared.with_arena(used).unwrap();
    assert_eq!((copy.arena(), copy.digest()), (used, shared.digest()));
    assert_ne!(copy.id(), shared.id());
}

#[test]
fn an_arena_too_small_for_the_contacts_is_an_error_naming_what_to_raise() {
    let dir = scratch("too_small");
    let actions = actions(&dir);
    let used = tabletop(None).warm_up(&actions).unwrap();
    let small = ArenaSize {
        nconmax: used.nconmax - 1,
        ..used
    };
    let setup = tabletop(Some(small));
    let error = trace(&setup, &actions, &dir.join("small.csv")).unwrap_err();
    let text = format!("{:#}", anyhow::Error::new(error));
    assert!(text.contains("raise nconmax"), "{text}");
    assert!(text.contains("MjModel::set_arena"), "{text}");
    assert!(!text.contains("--"), "the library names no flag: {text}");

    let small = ArenaSize {
        njmax: used.njmax - 1,
        ..used
    };
    let error = trace(&tabletop(Some(small)), &actions, &dir.join("small_efc.csv")).unwrap_err();
    let text = format!("{:#}", anyhow::Error::new(error));
    assert!(text.contains("raise njmax"), "{text}");

    // A stack too small is MuJoCo's error, loud as well.
    let small = ArenaSize {
        nstack: used.nstack / 2,
        ..used
    };
    let error = trace(
        &tabletop(Some(small)),
        &actions,
        &dir.join("small_stack.csv"),
    )
    .unwrap_err();
    let text = format!("{:#}", anyhow::Error::new(error));
    assert!(text.contains("MuJoCo error"), "{text}");
}

#[test]
fn an_arena_of_nothing_is_refused_and_changes_nothing() {
    let mut model = MjModel::from_xml_path(format!("{ASSETS}/arm7_tabletop.xml")).unwrap();
    let own = model.arena();
    let zero = ArenaSize { njmax: 0, ..own };
    match model.set_arena(zero) {
        Err(Error::Arena { reason }) => assert!(reason.contains("njmax = 0"), "{reason}"),
        other => panic!("{other:?}"),
    }
    assert_eq!(model.arena(), own);
}

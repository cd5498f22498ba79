//! Observation specs against the sims they read, and the Batch's rewards
//! and reseeding that the Python VectorEnv relies on.

use std::sync::Arc;

use mjcontrol::batch::Batch;
use mjcontrol::config::ControllerConfig;
use mjcontrol::observation::ObservationSpec;
use mjcontrol::{Error, MjModel, MjSim};

use crate::support::arm_at_home;

#[test]
fn terms_read_what_the_sim_holds() {
    let mut sim = MjSim::from_xml_path(mjcontrol::asset("arm7_tabletop.xml")).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    sim.forward().unwrap();
    let named = [
        "joint_vel:joint4",
        "body_pos:block3",
        "body_quat:block3",
        "site_pos:flange",
        "site_quat:flange",
        "sensor:block1_linvel",
        "ctrl",
    ];
    let spec = ObservationSpec::new(sim.model(), &named).unwrap();
    assert_eq!(spec.dim(), 1 + 3 + 4 + 3 + 4 + 3 + 7);
    let mut row = vec![f64::NAN; spec.dim()];
    spec.fill(&sim, &mut row).unwrap();
    let model = sim.model();
    assert_eq!(row[0], sim.qvel()[3]);
    let block3 = model.body_id("block3").unwrap();
    assert_eq!(&row[1..4], sim.body_xpos(block3).unwrap().coords.as_slice());
    let q = sim.body_xquat(block3).unwrap();
    assert_eq!(&row[4..8], &[q.w, q.i, q.j, q.k]);
    let flange = model.site_id("flange").unwrap();
    assert_eq!(
        &row[8..11],
        sim.site_xpos(flange).unwrap().coords.as_slice()
    );
    // The site's quaternion is its rotation matrix, w >= 0.
    let (w, x, y, z) = (row[11], row[12], row[13], row[14]);
    assert!(w >= 0.0);
    let m = sim.site_xmat(flange).unwrap();
    assert!((m[(0, 1)] - 2.0 * (x * y - z * w)).abs() < 1e-12);
    assert!((m[(2, 2)] - (1.0 - 2.0 * (x * x + y * y))).abs() < 1e-12);
    assert_eq!(spec.names()[0], "joint_vel:joint4");
    assert_eq!(spec.terms()[2].columns(), 4..8);
    assert_eq!(spec.names()[4], "body_quat:block3[0]");
}

#[test]
fn the_table_holds_a_resting_block_up_with_its_weight() {
    let mut sim = MjSim::from_xml_path(mjcontrol::asset("arm7_tabletop.xml")).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    for _ in 0..1000 {
        sim.step().unwrap();
    }
    let spec = ObservationSpec::new(
        sim.model(),
        &[
            "contact_force:block1:world",
            "contact_force:world:block1",
            "contact_force:block1:block2",
        ],
    )
    .unwrap();
    let mut row = [0.0; 3];
    spec.fill(&sim, &mut row).unwrap();
    // 0.2 kg at rest on the table (the world body's geom): its weight.
    assert!((row[0] - 0.2 * 9.81).abs() < 1e-3 * 0.2 * 9.81, "{row:?}");
    assert_eq!(row[0], row[1]);
    assert_eq!(row[2], 0.0);
}

#[test]
fn bad_terms_are_errors_that_say_what_would_do() {
    let sim = arm_at_home();
    let model = sim.model();
    let message = |terms: &[&str]| ObservationSpec::new(model, terms).unwrap_err().to_string();
    assert!(message(&["site_position:flange"]).contains("site_pos:NAME"));
    assert!(message(&["site_pos"]).contains("site_pos:NAME"));
    assert!(message(&["qpos:joint1"]).contains("takes no name"));
    assert!(message(&["qpos", "qpos"]).contains("twice"));
    assert!(message(&["contact_force:link1"]).contains("BODY_A:BODY_B"));
    match ObservationSpec::new(model, &["site_pos:hand"]) {
        Err(Error::NotFound { available, .. }) => assert!(available.contains(&"flange".to_owned())),
        other => panic!("{other:?}"),
    }
    let spec = ObservationSpec::new(model, &["qpos"]).unwrap();
    assert!(matches!(
        spec.fill(&sim, &mut [0.0; 3]),
        Err(Error::WrongLength {
            expected: 7,
            got: 3,
            ..
        })
    ));
    let other = arm_at_home();
    assert!(matches!(
        spec.fill(&other, &mut [0.0; 7]),
        Err(Error::ModelMismatch { .. })
    ));
}

/// A batch whose hook rewards the flange's height and writes `qpos`.
fn rewarded_batch(threads: usize) -> Batch {
    let model = Arc::new(MjModel::from_xml_path(mjcontrol::asset("arm7.xml")).unwrap());
    let config = ControllerConfig::from_path(mjcontrol::asset("configs/arm.json")).unwrap();
    let spec = Arc::new(ObservationSpec::new(&model, &["qpos"]).unwrap());
    let flange = model.site_id("flange").unwrap();
    let hook_spec = Arc::clone(&spec);
    Batch::builder(model, config)
        .envs(3)
        .threads(threads)
        .keyframe("home")
        .seed(11)
        .init(|episode, sim| {
            // A start that depends on the episode's seed.
            sim.qpos_mut()[0] = (episode.seed % 1000) as f64 * 1e-4;
            Ok(())
        })
        .after_step(spec.dim(), move |step| {
            step.reward = step.sim.site_xpos(flange)?.z;
            hook_spec.fill(step.sim, step.observation)
        })
        .build()
        .unwrap()
}

#[test]
fn a_hook_gives_each_environment_a_reward() {
    let mut batch = rewarded_batch(2);
    let mut rewards = [f64::NAN; 3];
    batch.fill_rewards(&mut rewards).unwrap();
    assert_eq!(rewards, [0.0; 3]); // no step yet
    batch.step(&[0.2; 21]).unwrap();
    batch.fill_rewards(&mut rewards).unwrap();
    for (i, reward) in rewards.iter().enumerate() {
        let env = batch.env(i).unwrap();
        let flange = env.sim().model().site_id("flange").unwrap();
        assert_eq!(*reward, env.sim().site_xpos(flange).unwrap().z);
        assert_eq!(*reward, env.reward());
    }
    batch.reset_env(1).unwrap();
    assert_eq!(batch.env(1).unwrap().reward(), 0.0);
    assert!(batch.fill_rewards(&mut [0.0; 2]).is_err());
}

#[test]
fn reset_with_a_seed_repeats_the_episodes_whatever_ran_before() {
    let observe = |batch: &Batch| {
        let mut out = vec![0.0; 3 * 7];
        batch.fill_observations(&mut out).unwrap();
        out
    };
    let mut batch = rewarded_batch(2);
    let built = observe(&batch);
    batch.step(&[0.3; 21]).unwrap();
    batch.reset().unwrap();
    let next = observe(&batch);
    assert_ne!(next, built); // episode 1: other seeds
    batch.reset_with_seed(11).unwrap();
    assert_eq!(observe(&batch), built); // as built with seed 11
    assert!(batch.envs().all(|env| env.episode() == 0));
    batch.reset_with_seed(12).unwrap();
    assert_ne!(observe(&batch), built);
    // The same on one thread.
    let mut alone = rewarded_batch(1);
    alone.reset_with_seed(12).unwrap();
    assert_eq!(observe(&alone), observe(&batch));
}

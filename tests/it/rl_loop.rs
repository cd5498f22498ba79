//! examples/rl_loop.rs: 8 environments with the user's own controller,
//! observations read on the worker threads, episodes cut short and
//! restarted by the batch.

#[path = "../../examples/rl_loop.rs"]
mod example;

#[test]
fn eight_environments_observe_on_the_workers_and_restart_their_episodes() {
    let outcome = example::run().unwrap();
    assert_eq!(outcome.observation_dim, 7);
    assert_eq!(outcome.action_names[0], "arm: joint1 target (rad)");
    // 120 policy steps of 40-step episodes: 3 ends in each of 8 envs.
    assert_eq!(outcome.episodes_ended, 3 * 8);
    // The table carries block 1's weight (0.2 kg) in every environment.
    for (i, force) in outcome.block_support.iter().enumerate() {
        assert!((force - 0.2 * 9.81).abs() < 0.02, "env {i}: {force} N");
    }
    // Late in an episode the flange is near where its posture puts it,
    // early it is not.
    for (i, (early, late)) in outcome
        .early_reward
        .iter()
        .zip(&outcome.late_reward)
        .enumerate()
    {
        assert!(*late > -0.01, "env {i}: {late} m late");
        assert!(early < late, "env {i}: {early} vs {late}");
    }
}

/// The user's controller saves its targets (the default would save
/// nothing), and a loop of it restored reruns bit for bit.
#[test]
fn the_users_controller_is_in_the_loop_snapshot() {
    let mut sim = mjcontrol::MjSim::from_xml_path(mjcontrol::asset("arm7_tabletop.xml")).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    let mut control = example::build_loop(0, &sim).unwrap();
    let home: Vec<f64> = sim.qpos()[..7].to_vec();
    let targets = |k: usize| -> Vec<f64> {
        home.iter()
            .enumerate()
            .map(|(j, q)| q + 0.2 * ((k + j) as f64).sin())
            .collect()
    };
    control.policy_step(&mut sim, &targets(0)).unwrap();
    let snapshot = control.snapshot(&sim).unwrap();
    let (_, saved) = snapshot.parts().next().unwrap();
    assert_eq!(saved.get("targets", 7).unwrap(), &targets(0)[..]);
    let run = |sim: &mut mjcontrol::MjSim, control: &mut mjcontrol::ControlLoop| {
        let mut bits = Vec::new();
        for k in 1..6 {
            control
                .policy_step_observed(sim, &targets(k), |_, sim, _| {
                    bits.extend(sim.ctrl().iter().map(|c| c.to_bits()))
                })
                .unwrap();
        }
        bits
    };
    let first = run(&mut sim, &mut control);
    control.restore(&mut sim, &snapshot).unwrap();
    assert!(run(&mut sim, &mut control) == first);
}

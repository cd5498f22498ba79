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

"""A small learning loop in numpy alone: the cross-entropy method over a
linear policy, reaching a point with the shipped arm under robosuite's
OSC_POSE controller, 32 environments stepped in parallel by VectorEnv.

The policy maps the hand-to-target offset to an OSC position delta,
``action[:3] = clip(W @ (target - hand) + b)``; the reward is minus the
distance left. Each iteration samples a population of policies, runs each
for one episode in its own environment, and refits the sampling
distribution to the best. The return improves visibly within a few
iterations.

    python python/examples/train_reach.py [ITERATIONS]
"""

import sys
import time

import numpy as np

import mjcontrol

TARGET = np.array([0.45, 0.15, 0.45])  # a point in front of the arm, in metres
POPULATION, ELITE, STEPS = 32, 6, 30


def reward_fn(obs):
    """Minus the hand's distance to the target; an episode never terminates
    early (max_episode_steps truncates it)."""
    hand = obs[:, 0:3]
    distance = np.linalg.norm(TARGET - hand, axis=1)
    return -distance, np.zeros(len(obs), dtype=bool)


def main(iterations):
    env = mjcontrol.VectorEnv(
        mjcontrol.asset("arm7.xml"),
        mjcontrol.asset("configs/arm_osc.json"),
        POPULATION,
        observations=["site_pos:flange"],
        keyframe="home",
        max_episode_steps=STEPS,
        reward_fn=reward_fn,
        init_noise=0.05,
        seed=0,
    )
    rng = np.random.default_rng(0)
    # The policy's 12 parameters: W (3 x 3) and b (3), sampled around mean.
    mean, std = np.zeros(12), np.full(12, 4.0)
    curve = []
    started = time.time()
    obs, _ = env.reset(seed=0)
    for it in range(iterations):
        params = mean + std * rng.standard_normal((POPULATION, 12))
        W, b = params[:, :9].reshape(-1, 3, 3), params[:, 9:]
        returns = np.zeros(POPULATION)
        for _ in range(STEPS):
            offset = TARGET - obs[:, 0:3]
            actions = np.zeros((POPULATION, 6))
            actions[:, :3] = np.clip(np.einsum("nij,nj->ni", W, offset) + b, -1, 1)
            obs, rewards, _, _, _ = env.step(actions)
            returns += rewards
        elite = params[np.argsort(returns)[-ELITE:]]
        mean, std = elite.mean(axis=0), elite.std(axis=0) + 0.05
        curve.append(returns.mean())
        print(f"iteration {it:2d}: mean return {returns.mean():8.3f}, best {returns.max():8.3f}")
    env.close()
    print(f"{iterations} iterations, {iterations * POPULATION * STEPS} policy steps in {time.time() - started:.1f} s")
    return curve


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 10)

"""Two independent Stable-Baselines3 DQN agents on ``rl_driving/intersection-multi-agent-v1``.

SB3 trains one learner on one env, so each agent learns through a single-agent view of
the multi-agent env (:class:`OneAgent`): its own observation, reward and end, while the
other vehicle plays the other agent's current policy (uniform random actions until it
has one). The two take turns: agent 0 learns for a round against agent 1's latest
policy, then agent 1 against agent 0's, and so on. At the end, each agent's arrival
rate (the share of episodes in which its vehicle reached its exit without a crash) is
measured with both trained policies driving, beside two random drivers'.

Needs ``stable-baselines3`` (and so torch), which the package's tests do not install::

    pip install ./python stable-baselines3
    python python/examples/two_agents_dqn.py --rounds 4 --steps 4000 --episodes 200
"""

from __future__ import annotations

import argparse
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3 import DQN

import rl_driving  # noqa: F401  (registers the envs)

ENV_ID = "rl_driving/intersection-multi-agent-v1"


class OneAgent(gym.Env):
    """Agent ``me``'s view of the two-agent intersection; ``partner`` drives the other."""

    def __init__(self, me: int, seed: int = 0) -> None:
        self.env = gym.make(ENV_ID)
        self.me, self.other = me, 1 - me
        self.observation_space = self.env.observation_space[me]
        self.action_space = self.env.action_space[me]
        self.partner: DQN | None = None
        self._obs: tuple[Any, ...] = ()
        self._rng = np.random.default_rng(seed)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """A new two-agent episode; this agent's part of its observation."""
        obs, info = self.env.reset(seed=seed, options=options)
        self._obs = obs
        return obs[self.me], info

    def step(self, action: Any):
        """One step: the action with the partner's; the agent's share of the outcome."""
        actions = [0, 0]
        actions[self.me] = int(action)
        actions[self.other] = partner_action(self.partner, self._obs[self.other], self._rng)
        obs, rewards, terminated, truncated, info = self.env.step(tuple(actions))
        self._obs = obs
        # This agent's episode ends with its vehicle's (a crash or its exit), or when
        # the env's does (a crash of the other, or the time limit).
        done = terminated[self.me] or info["crashed"] or all(terminated)
        return obs[self.me], float(rewards[self.me]), bool(done), bool(truncated), info


def partner_action(model: DQN | None, obs: Any, rng: np.random.Generator) -> int:
    """The greedy action of a trained model, or a uniform random one without a model."""
    if model is None:
        return int(rng.integers(3))
    action, _ = model.predict(obs, deterministic=True)
    return int(action)


def arrival_rates(models: list[DQN | None], episodes: int) -> list[float]:
    """Each agent's share of episodes in which its vehicle arrived without a crash."""
    env = gym.make(ENV_ID)
    rng = np.random.default_rng(1)
    arrived = np.zeros(2)
    for episode in range(episodes):
        obs, _ = env.reset(seed=100_000 + episode)
        done = [False, False]
        reached = [False, False]
        while not all(done):
            actions = tuple(partner_action(models[k], obs[k], rng) for k in range(2))
            obs, _, terminated, truncated, _ = env.step(actions)
            for k, vehicle in enumerate(env.unwrapped.controlled_vehicles):
                if terminated[k] and not done[k]:
                    reached[k] = not vehicle.crashed
                done[k] = done[k] or terminated[k]
            if truncated or any(v.crashed for v in env.unwrapped.controlled_vehicles):
                break
        arrived += reached
    return list(arrived / episodes)


def main() -> None:
    """Train the two agents in turns, then measure their arrival rates."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=4)
    parser.add_argument("--steps", type=int, default=4000, help="env steps per round")
    parser.add_argument("--episodes", type=int, default=200, help="evaluation episodes")
    args = parser.parse_args()
    views = [OneAgent(0, seed=10), OneAgent(1, seed=11)]
    models = [
        DQN("MlpPolicy", view, learning_starts=200, exploration_fraction=0.3, seed=k, verbose=0)
        for k, view in enumerate(views)
    ]
    for r in range(args.rounds):
        for k in (0, 1):
            views[k].partner = models[1 - k] if r > 0 or k == 1 else None
            models[k].learn(args.steps, reset_num_timesteps=False)
        print(f"round {r + 1}: trained both agents for {args.steps} steps each")
    trained = arrival_rates(models, args.episodes)
    random = arrival_rates([None, None], args.episodes)
    for k in (0, 1):
        print(f"agent {k}: arrival rate {trained[k]:.3f} trained, {random[k]:.3f} random")


if __name__ == "__main__":
    main()

"""Shared helpers for the simulator tests."""

import numpy as np

from data.sim import ScriptedExpert, TabletopEnv


def run_expert(env: TabletopEnv, seed: int, expert_seed: int, noise: float = 1.0, max_steps: int | None = None):
    """Resets ``env`` with ``seed`` and runs the expert until done/terminated/truncated.
    Returns (success, n_steps, actions (T, 4), states (T + 1, 4), object_positions (T + 1, N, 3))."""
    obs, info = env.reset(seed=seed)
    expert = ScriptedExpert(env, rng=np.random.default_rng(expert_seed), noise=noise)
    expert.reset()
    actions, states, positions = [], [obs["observation.state"]], [info["object_positions"]]
    while True:
        action, _, done = expert.act()
        obs, _, terminated, truncated, info = env.step(action)
        actions.append(action)
        states.append(obs["observation.state"])
        positions.append(info["object_positions"])
        if done or terminated or truncated or (max_steps and len(actions) >= max_steps):
            break
    return info["success"], len(actions), np.array(actions), np.array(states), np.array(positions)

"""The scripted expert solves every family (>= 95 %) with the default 3 distractors and noise 1."""

import numpy as np
import pytest

from data.sim import TASK_FAMILIES, ScriptedExpert, TabletopEnv

from .helpers import run_expert

SEEDS = range(20)


@pytest.mark.slow
@pytest.mark.parametrize("task", TASK_FAMILIES)
def test_expert_solves_family(task):
    # Small single-camera images: the success rate does not depend on rendering.
    env = TabletopEnv(task=task, n_distractors=3, height=32, width=32, cameras=("top",), render_masks=False)
    try:
        results = [run_expert(env, seed, expert_seed=1000 + seed) for seed in SEEDS]
    finally:
        env.close()
    failed = [seed for seed, result in zip(SEEDS, results, strict=True) if not result[0]]
    assert len(failed) <= 0.05 * len(SEEDS), f"{task}: expert failed on seeds {failed}"
    lengths = [result[1] for result in results]
    assert max(lengths) <= env.max_steps


def test_expert_labels_follow_subtasks_in_order():
    env = TabletopEnv(task="two_pick_place", height=32, width=32, cameras=("top",), render_masks=False)
    try:
        env.reset(seed=5)
        expert = ScriptedExpert(env, rng=np.random.default_rng(0))
        expert.reset()
        labels, done = [], False
        while not done:
            action, index, done = expert.act()
            assert action.shape == (4,) and action.dtype == np.float32
            labels.append(index)
            env.step(action)
    finally:
        env.close()
    assert labels[0] == 0 and labels[-1] == 3
    assert all(b - a in (0, 1) for a, b in zip(labels, labels[1:], strict=False)), "labels skip or go back"

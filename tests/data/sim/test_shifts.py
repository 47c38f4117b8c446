"""A visual shift changes the pictures, never the physics."""

from dataclasses import asdict

import numpy as np
import pytest

from data.sim import SHIFT_PRESETS, ScriptedExpert, TabletopEnv

SEED = 11
N_STEPS = 30


def _rollout(shift: str, actions=None):
    """Replays ``actions`` (or the expert's, recorded) from reset(SEED). Returns
    (first top image, first wrist image, states (T+1, 4), positions (T+1, N, 3), actions, objects)."""
    env = TabletopEnv(task="pick_place", n_distractors=3, shift=shift)
    try:
        obs, info = env.reset(seed=SEED)
        images = obs["observation.images.top"], obs["observation.images.wrist"]
        expert = ScriptedExpert(env, rng=np.random.default_rng(0))
        expert.reset()
        states, positions, taken = [obs["observation.state"]], [info["object_positions"]], []
        for t in range(N_STEPS):
            action = expert.act()[0] if actions is None else actions[t]
            obs, _, _, _, info = env.step(action)
            taken.append(action)
            states.append(obs["observation.state"])
            positions.append(info["object_positions"])
        objects = [asdict(o) for o in env.objects]
        return (*images, np.array(states), np.array(positions), np.array(taken), objects, env.task_spec.instruction)
    finally:
        env.close()


@pytest.fixture(scope="module")
def clean():
    return _rollout("clean")


@pytest.mark.parametrize("shift", [s for s in SHIFT_PRESETS if s != "clean"])
def test_shift_changes_image_not_physics(clean, shift):
    top, wrist, states, positions, _, objects, instruction = _rollout(shift, actions=clean[4])
    np.testing.assert_array_equal(states, clean[2])
    np.testing.assert_array_equal(positions, clean[3])
    assert objects == clean[5] and instruction == clean[6]
    changed = np.any(top != clean[0], axis=-1)
    assert changed.sum() >= 20, f"shift={shift} left the top image (nearly) unchanged"


def test_same_expert_actions_under_every_shift(clean):
    # The expert reads only physics, so with the same rng it acts identically under a shift.
    _, _, _, _, actions, _, _ = _rollout("all")
    np.testing.assert_array_equal(actions, clean[4])

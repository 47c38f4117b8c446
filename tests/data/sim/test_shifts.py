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


def test_randomised_training_looks_stay_apart_from_every_preset():
    """collect.shift=randomised (domain randomisation for training data) never draws an evaluation preset's look."""
    from data.sim.shifts import _UNSEEN_TABLES, RANDOM_CAMERA, RANDOM_TABLE_GAP, sample_appearance
    from data.sim.tasks import sample_task

    unseen = np.array(list(_UNSEEN_TABLES.values()))
    tables = []
    for seed in range(300):
        rng = np.random.default_rng(seed)
        _, objects = sample_task("pick_place", 3, np.random.default_rng(seed + 1))
        look = sample_appearance("randomised", rng, objects)
        rgb = np.array(look.table_rgb)
        tables.append(rgb)
        assert np.linalg.norm(unseen - rgb, axis=1).min() >= RANDOM_TABLE_GAP  # not a `table` colour
        assert look.table_texture is None and not look.decoys
        tilt = np.arccos(-look.light_dir[2])
        assert 0.25 - 1e-6 <= tilt <= 0.55 + 1e-6  # between training's 0-0.25 and `lighting`'s 0.6-1.1
        assert 0.2 <= look.ambient <= 0.3  # between `lighting`'s 0.08-0.2 and training's 0.3-0.4
        light = np.array(look.light_rgb)
        assert light.max() / light.min() < 1.2  # near white: not the preset's warm or cool tint
        for cam, (dpos, drot) in RANDOM_CAMERA.items():
            pos, rot = look.camera_offsets[cam]
            assert np.abs(pos).max() <= dpos and np.abs(rot).max() <= drot
    assert np.ptp(np.array(tables), axis=0).min() > 0.5  # the colours do vary

"""Same seed, same episode: layouts, observations and expert actions are reproducible."""

from dataclasses import asdict

import numpy as np

from data.sim import ScriptedExpert, TabletopEnv


def _episode(env, seed, n_steps=25):
    obs, info = env.reset(seed=seed)
    expert = ScriptedExpert(env, rng=np.random.default_rng(seed), noise=1.0)
    expert.reset()
    frames = [obs]
    masks = [info["masks"]]
    actions = []
    for _ in range(n_steps):
        action, _, _ = expert.act()
        obs, _, _, _, info = env.step(action)
        actions.append(action)
        frames.append(obs)
        masks.append(info["masks"])
    return frames, masks, np.array(actions), [asdict(o) for o in env.objects]


def test_same_seed_same_episode():
    env = TabletopEnv(task="stack", n_distractors=3)
    try:
        first = _episode(env, seed=4)
        _episode(env, seed=9)  # something else in between
        second = _episode(env, seed=4)
    finally:
        env.close()
    np.testing.assert_array_equal(first[2], second[2])
    assert first[3] == second[3]
    for a, b in zip(first[0], second[0], strict=True):
        assert a.keys() == b.keys()
        for key in a:
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    for a, b in zip(first[1], second[1], strict=True):
        for cam in a:
            np.testing.assert_array_equal(a[cam], b[cam], err_msg=cam)


def test_different_seeds_differ():
    env = TabletopEnv(task="pick_place", height=32, width=32, cameras=("top",), render_masks=False)
    try:
        layouts = []
        for seed in range(4):
            env.reset(seed=seed)
            layouts.append((env.task_spec.instruction, tuple(o.position for o in env.objects)))
    finally:
        env.close()
    assert len(set(layouts)) == 4

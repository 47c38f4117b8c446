"""reset(options={"lookalike": True}) (collect.lookalikes, issue 25): one distractor recoloured in the colour of the
named object of its kind, another shape; the rest of the layout, its looks and the instruction as without it."""

import numpy as np
import pytest

from data.sim import TabletopEnv

SEEDS = range(12)


@pytest.fixture(scope="module")
def env():
    env = TabletopEnv(task="pick_place", n_distractors=3, height=48, width=64, render_masks=True)
    yield env
    env.close()


def _layout(env, seed, lookalike):
    obs, info = env.reset(seed=seed, options={"lookalike": True} if lookalike else None)
    return obs, info, [(o.instance_id, o.name, o.colour, o.shape, o.kind, o.role, o.position) for o in env.objects]


def test_a_lookalike_takes_the_named_object_s_colour_and_keeps_the_rest(env):
    kinds, skipped = set(), 0
    for seed in SEEDS:
        plain_obs, _, plain = _layout(env, seed, False)
        instruction = env.task_spec.instruction
        named_of = {o.kind: o for o in env.objects if o.role in ("target", "receptacle")}
        names = {o[1] for o in plain}
        could = [o for o in env.objects if o.role == "distractor" and o.shape != named_of[o.kind].shape
                 and f"{named_of[o.kind].colour} {o.shape}" not in names]  # fmt: skip
        obs, info, objects = _layout(env, seed, True)
        alike = env.lookalike
        assert env.task_spec.instruction == instruction
        skipped += not could
        if not could:  # every distractor has the named object's shape, or its look-alike is there already
            assert alike is None and objects == plain
            continue
        named = named_of[alike.kind]
        assert alike.role == "distractor" and alike.colour == named.colour and alike.shape != named.shape
        names = [o[1] for o in objects]
        assert len(set(names)) == len(names), "the instruction still names exactly one object"
        changed = [i for i, (a, b) in enumerate(zip(plain, objects, strict=True)) if a != b]
        assert changed == [alike.instance_id - 1]
        assert plain[changed[0]][3:] == objects[changed[0]][3:]  # shape, kind, role, position: only the colour
        # The pixels that change are the recoloured object's (its mask, a pixel of edge around it) and no other.
        mask = np.zeros_like(info["masks"]["top"], bool)
        for dy in (-1, 0, 1):
            for dx in (-1, 0, 1):
                mask |= np.roll(info["masks"]["top"] == alike.instance_id, (dy, dx), axis=(0, 1))
        diff = np.any(obs["observation.images.top"] != plain_obs["observation.images.top"], axis=-1)
        assert diff[mask].any() and not diff[~mask].any()
        kinds.add(alike.kind)
    assert kinds == {"object", "receptacle"}, "both kinds are drawn over these seeds"
    assert skipped < len(SEEDS) / 3


def test_without_the_option_the_layout_is_the_seed_s_own(env):
    _, _, before = _layout(env, 3, False)
    _layout(env, 3, True)
    _, _, after = _layout(env, 3, False)
    assert before == after and env.lookalike is None


def test_an_unknown_option_is_refused(env):
    with pytest.raises(ValueError, match=r"options=\{'shift': 'all'\} is not supported; allowed: None, \{\}"):
        env.reset(seed=0, options={"shift": "all"})

"""Bad settings fail at construction with a ValueError naming the setting and what is allowed."""

import pytest

from data.sim import TabletopEnv


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"task": "juggle"}, r"task='juggle'.*pick_place, stack, two_pick_place"),
        ({"shift": "fog"}, r"shift='fog'.*clean, distractors, table, lighting, camera, all"),
        ({"n_distractors": 9}, r"n_distractors=9.*0\.\.8"),
        ({"n_distractors": -1}, r"n_distractors=-1"),
        ({"height": 16}, r"height=16.*32\.\.1024"),
        ({"width": 2048}, r"width=2048.*32\.\.1024"),
        ({"cameras": ("side",)}, r"cameras=.*top"),
        ({"control_hz": 7}, r"control_hz=7"),
        ({"max_steps": 0}, r"max_steps=0"),
    ],
)
def test_bad_setting_raises(kwargs, match):
    with pytest.raises(ValueError, match=match):
        TabletopEnv(**kwargs)


def test_bad_action_raises():
    env = TabletopEnv(height=32, width=32, cameras=("top",), render_masks=False)
    try:
        env.reset(seed=0)
        with pytest.raises(ValueError, match="action="):
            env.step([0.0, 0.0, 0.1])
    finally:
        env.close()

"""Look-alike layouts in collect (collect.lookalikes, issue 25): drawn per attempt, recorded per episode, named by
segment; without them the dataset and its settings are what they were."""

import json

import numpy as np
import pytest
from helpers.config import compose_config

from data.collect.demonstrations import (
    SIDECAR,
    CollectConfig,
    collect_demonstrations,
    validate_collect,
    wants_lookalike,
)
from data.errors import ConfigError
from data.segment import SegmentConfig, segment_dataset
from data.segment.layout import read_segments
from data.sim.config import EnvConfig
from train.stages import collect_settings

ENV = EnvConfig(height=48, width=64)


def test_every_look_alike_layout_is_recorded_and_named_by_segment(tmp_path):
    cfg = CollectConfig(episodes=2, workers=0, contact_sheet=False, lookalikes=1.0)
    collect_demonstrations(tmp_path / "collect", cfg, ENV, seed=4)
    segment_dataset(tmp_path / "segment", SegmentConfig(), tmp_path / "collect")
    lines = (tmp_path / "collect" / SIDECAR / "episodes.jsonl").read_text().splitlines()
    episodes = [json.loads(line) for line in lines]
    scenes = {s.episode_index: s for s in read_segments(tmp_path / "segment")}
    recoloured = 0
    for episode in episodes:
        if "lookalike" not in episode:  # a layout none of whose distractors could take the colour
            continue
        recoloured += 1
        objects = {int(o["instance_id"]): o for o in scenes[episode["episode_index"]].objects}
        alike = objects[episode["lookalike"]]
        named = next(
            o for o in objects.values() if o["role"] in ("target", "receptacle") and o["kind"] == alike["kind"]
        )
        assert alike["role"] == "distractor" and alike["colour"] == named["colour"] and alike["shape"] != named["shape"]
        assert alike["name"] == f"{named['colour']} {alike['shape']}"  # segment reads the name the scene rendered
    assert recoloured >= 1
    info = json.loads((tmp_path / "collect" / SIDECAR / "info.json").read_text())
    assert info["lookalikes"] == 1.0


def test_the_share_is_drawn_per_attempt_on_a_stream_of_its_own():
    drawn = [wants_lookalike(3, attempt, 0.3) for attempt in range(2000)]
    assert 0.27 < np.mean(drawn) < 0.33
    assert drawn == [wants_lookalike(3, attempt, 0.3) for attempt in range(2000)]
    assert not any(wants_lookalike(3, attempt, 0.0) for attempt in range(100))


def test_without_look_alikes_the_settings_are_what_they_were():
    # Outputs collected before the setting existed are reused: 0 is not recorded, any other value is.
    assert "lookalikes" not in collect_settings(compose_config())["collect"]
    assert collect_settings(compose_config("collect.lookalikes=0.3"))["collect"]["lookalikes"] == 0.3


@pytest.mark.parametrize(
    ("overrides", "match"),
    [
        ({"lookalikes": 1.5}, r"collect.lookalikes=1.5 is out of range; allowed: a number in \[0, 1\]"),
        ({"lookalikes": True}, r"collect.lookalikes=True is out of range"),
        ({"world": "aloha", "task": "transfer_cube", "lookalikes": 0.3}, r"collect.lookalikes=0.3 recolours"),
    ],
)
def test_bad_look_alike_settings_are_named(overrides, match):
    with pytest.raises(ConfigError, match=match) as err:
        validate_collect(CollectConfig(**overrides))
    assert "\n" not in str(err.value)

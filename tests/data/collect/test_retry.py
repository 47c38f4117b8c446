"""Recorded misses in collect (collect.retry, issue 25): marked per frame, carried through triplets, and never inside a
training chunk; without them the dataset and its settings are what they were."""

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
from helpers.config import compose_config

from data import keys
from data.collect.demonstrations import SIDECAR, CollectConfig, collect_demonstrations, miss_offset, validate_collect
from data.errors import ConfigError
from data.segment import SegmentConfig, segment_dataset
from data.segment.source import SourceDataset
from data.sim.config import EnvConfig
from data.training.config import TrainingSetConfig
from data.training.dataset import ChunkDataset
from data.triplets.build import TripletsConfig, build_triplets
from train.stages import collect_settings

ENV = EnvConfig(height=48, width=64)
K = 8


@pytest.fixture(scope="module")
def roots(tmp_path_factory) -> dict[str, Path]:
    base = tmp_path_factory.mktemp("retry")
    collect_demonstrations(base / "collect", CollectConfig(episodes=3, workers=0, retry=0.5), ENV, seed=3)
    segment_dataset(base / "segment", SegmentConfig(), base / "collect")
    return {"collect": base / "collect", "segment": base / "segment", "base": base}


def _episodes(root: Path) -> list[dict]:
    return [json.loads(line) for line in (root / SIDECAR / "episodes.jsonl").read_text().splitlines()]


def _miss_column(root: Path) -> tuple[np.ndarray, np.ndarray]:
    src = SourceDataset.open(root, "local/tabletop")
    table = src.all_columns([keys.EXPERT_MISS, "episode_index"])
    return table[keys.EXPERT_MISS].reshape(-1), table["episode_index"].reshape(-1)


def test_misses_are_drawn_per_attempt_and_marked_per_frame(roots):
    episodes = _episodes(roots["collect"])
    miss, episode_of = _miss_column(roots["collect"])
    drawn = [miss_offset(3, e["attempt"], 0.5, CollectConfig().miss_cm) for e in episodes]
    assert any(d is not None for d in drawn) and any(d is None for d in drawn), "seed 3 draws both kinds at 0.5"
    for episode, offset in zip(episodes, drawn, strict=True):
        marked = miss[episode_of == episode["episode_index"]]
        assert (episode.get("miss_offset") is None) == (offset is None) == (marked.sum() == 0)
        if offset is not None:
            assert episode["miss_offset"] == pytest.approx(list(offset))
            assert 0.04 <= np.hypot(*offset) <= 0.055
            first, last = np.flatnonzero(marked)[[0, -1]]
            assert marked[first : last + 1].all(), "one run of miss frames"
    info = json.loads((roots["collect"] / SIDECAR / "info.json").read_text())
    assert info["retry"] == 0.5 and keys.EXPERT_MISS in info["features"]
    sheet = cv2.imread(str(roots["collect"] / "contact_sheet_miss.png"))
    assert sheet is not None and sheet.shape[1] == 5 * 2 * ENV.width, "five frames of the first episode's miss"


def test_no_training_chunk_holds_a_miss_frame(roots):
    miss, episode_of = _miss_column(roots["collect"])
    cfg = TrainingSetConfig(chunk_size=K, views="full", shift_pad=0)
    ds = ChunkDataset(roots["collect"], "local/tabletop", cfg, [0, 1, 2], segments=roots["segment"])
    starts = {(int(s["episode_index"]), int(s["frame_index"])) for s in (ds[i] for i in range(len(ds)))}
    assert len(ds) == len(starts) < ds.num_frames
    for episode in range(3):
        marked = miss[episode_of == episode]
        for t in range(len(marked)):
            holds_miss = bool(marked[t : t + K].any())
            assert ((episode, t) in starts) != holds_miss, (episode, t)


def test_triplets_carry_the_miss_frames(roots):
    out = roots["base"] / "triplets"
    build_triplets(out, TripletsConfig(views_as_episodes=False, preview=False), roots["segment"])
    miss, episode_of = _miss_column(roots["collect"])
    carried, carried_of = _miss_column(out)
    assert np.array_equal(carried, miss) and np.array_equal(carried_of, episode_of)


def test_without_misses_nothing_changes(tmp_path):
    collect_demonstrations(tmp_path / "plain", CollectConfig(episodes=1, workers=0, contact_sheet=False), ENV, seed=3)
    src = SourceDataset.open(tmp_path / "plain", "local/tabletop")
    assert not src.has(keys.EXPERT_MISS) and "miss_offset" not in _episodes(tmp_path / "plain")[0]
    # Outputs collected before the setting existed are reused: retry 0 is not recorded, any other value is.
    assert "retry" not in collect_settings(compose_config())["collect"]
    assert collect_settings(compose_config("collect.retry=0.3"))["collect"]["retry"] == 0.3


@pytest.mark.parametrize(
    ("overrides", "match"),
    [
        ({"retry": 1.5}, r"collect.retry=1.5 is out of range; allowed: a number in \[0, 1\]"),
        ({"retry": True}, r"collect.retry=True is out of range"),
        ({"miss_cm": [5.0, 4.0]}, r"collect.miss_cm=\[5.0, 4.0\] is invalid; allowed: \[min, max\] cm"),
        ({"miss_cm": [0.0, 4.0]}, r"collect.miss_cm=\[0.0, 4.0\] is invalid"),
        ({"world": "aloha", "task": "transfer_cube", "retry": 0.3}, r"collect.retry=0.3 records the tabletop"),
    ],
)
def test_bad_retry_settings_are_named(overrides, match):
    with pytest.raises(ConfigError, match=match):
        validate_collect(CollectConfig(**overrides))

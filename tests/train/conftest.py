"""Shared fixtures of the training tests."""

from pathlib import Path

import pytest

from data.collect import collect_demonstrations
from data.segment import SegmentConfig, segment_dataset
from data.triplets import TripletsConfig, build_triplets
from train.config import CollectConfig, EnvConfig


@pytest.fixture(scope="session")
def triplets(tmp_path_factory) -> Path:
    base = tmp_path_factory.mktemp("fit")
    collect_demonstrations(base / "collect", CollectConfig(episodes=3, workers=0), EnvConfig(), seed=1)
    segment_dataset(base / "segment", SegmentConfig(), base / "collect")
    build_triplets(base / "triplets", TripletsConfig(views_as_episodes=False, preview=False), base / "segment")
    return base / "triplets"

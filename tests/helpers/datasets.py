"""Small real datasets built by the pipeline's own stages (collect -> segment -> triplets), for tests that need one."""

from __future__ import annotations

from pathlib import Path

from data.collect import CollectConfig, collect_demonstrations
from data.segment import SegmentConfig, segment_dataset
from data.sim.config import EnvConfig
from data.triplets import TripletsConfig, build_triplets


def small_triplets(base: Path, episodes: int = 3, seed: int = 1) -> Path:
    """base/collect, base/segment and base/triplets (views kept as columns, no preview) -> base/triplets."""
    collect_demonstrations(base / "collect", CollectConfig(episodes=episodes, workers=0), EnvConfig(), seed=seed)
    segment_dataset(base / "segment", SegmentConfig(), base / "collect")
    build_triplets(base / "triplets", TripletsConfig(views_as_episodes=False, preview=False), base / "segment")
    return base / "triplets"

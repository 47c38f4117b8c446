"""Helpers shared by the benchmarks (scripts/bench_*.py): timing and a small collected + segmented dataset."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np


def median_seconds(fn: Callable[[], object], reps: int) -> float:
    """Median wall seconds of `fn()` over `reps` calls, after two warm-up calls (allocator, thread pool)."""
    for _ in range(2):
        fn()
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def small_segmented_dataset(folder: Path, repo_id: str, episodes: int = 6) -> tuple[Path, Path]:
    """Collect `episodes` pick_place demonstrations into folder/collect and segment them into folder/segment."""
    from data.collect.demonstrations import CollectConfig, collect_demonstrations
    from data.segment import SegmentConfig, segment_dataset
    from data.sim.config import EnvConfig

    root, segments = Path(folder) / "collect", Path(folder) / "segment"
    collect_demonstrations(root, CollectConfig(episodes=episodes, contact_sheet=False), EnvConfig(), seed=0)
    segment_dataset(segments, SegmentConfig(), root, repo_id=repo_id)
    return root, segments

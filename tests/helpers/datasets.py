"""Small real datasets built by the pipeline's own stages (collect -> segment -> triplets), for tests that need one."""

from __future__ import annotations

from pathlib import Path

from data.collect.demonstrations import CollectConfig, collect_demonstrations
from data.segment import SegmentConfig, segment_dataset
from data.sim.config import EnvConfig
from data.triplets.build import TripletsConfig, build_triplets


def small_triplets(base: Path, episodes: int = 3, seed: int = 1) -> Path:
    """base/collect, base/segment and base/triplets (views kept as columns, no preview) -> base/triplets."""
    collect_demonstrations(base / "collect", CollectConfig(episodes=episodes, workers=0), EnvConfig(), seed=seed)
    segment_dataset(base / "segment", SegmentConfig(), base / "collect")
    build_triplets(base / "triplets", TripletsConfig(views_as_episodes=False, preview=False), base / "segment")
    return base / "triplets"


def small_segmented(base: Path, episodes: int = 2, seed: int = 3, height: int = 48, width: int = 64) -> dict[str, Path]:
    """pick_place demonstrations at a small image size and their segment output -> {"collect": ..., "segment": ...}."""
    env = EnvConfig(height=height, width=width)
    collect_demonstrations(base / "collect", CollectConfig(task="pick_place", episodes=episodes, workers=0), env, seed)
    segment_dataset(base / "segment", SegmentConfig(), base / "collect")
    return {"collect": base / "collect", "segment": base / "segment"}


def put_nan_in_action(root: Path, episode: int, frame: int, dim: int = 2) -> None:
    """Overwrite one action value of a LeRobotDataset's parquet with NaN (a malformed dataset, as users meet them)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from data.keys import ACTION

    for path in sorted((root / "data").rglob("*.parquet")):
        table = pq.read_table(path)
        episodes = table.column("episode_index").to_pylist()
        if episode not in episodes:
            continue
        rows = table.column(ACTION).to_pylist()
        rows[episodes.index(episode) + frame][dim] = float("nan")
        column = pa.array(rows, type=table.schema.field(ACTION).type)
        pq.write_table(table.set_column(table.schema.get_field_index(ACTION), ACTION, column), path)
        return
    raise ValueError(f"{root} has no episode {episode}")

"""Sub-task language in lerobot's own column: `language_persistent` rows of style `subtask`.

lerobot's writer drops language values at record time (they come from its annotation pipeline), so we
add the column after `finalize()`: each data shard is rewritten with, on every frame of an episode, the
episode's list of sub-task rows (each row carries the timestamp from which it is active), the same
layout lerobot's annotation writer produces; `meta/info.json` then advertises the column.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq
from lerobot.datasets.io_utils import load_info, write_info, write_table_one_row_group_per_episode
from lerobot.datasets.language import LANGUAGE_PERSISTENT

_FEATURE = {"dtype": "language", "shape": (1,), "names": None}


def _row(content: str, timestamp: float) -> dict[str, Any]:
    return {
        "role": "assistant",
        "content": content,
        "style": "subtask",
        "timestamp": float(timestamp),
        "camera": None,
        "tool_calls": None,
    }


def write_subtask_language(root: Path, rows_by_episode: dict[int, list[dict[str, Any]]]) -> None:
    """Add `language_persistent` to every data shard of the dataset at `root`.

    rows_by_episode: episode_index -> [{"content": instruction, "timestamp": seconds}, ...]
    """
    root = Path(root)
    for shard in sorted((root / "data").glob("chunk-*/file-*.parquet")):
        table = pq.read_table(shard)
        episodes = table.column("episode_index").to_pylist()
        by_episode = {
            ep: sorted((_row(r["content"], r["timestamp"]) for r in rows), key=lambda r: r["timestamp"])
            for ep, rows in rows_by_episode.items()
        }
        # Inferred, not lerobot's canonical arrow type: that one holds a JSON extension type that pyarrow
        # cannot build from Python lists (lerobot's own annotation writer infers for the same reason).
        column = pa.array([by_episode.get(ep, []) for ep in episodes])
        if LANGUAGE_PERSISTENT in table.column_names:
            table = table.drop_columns([LANGUAGE_PERSISTENT])
        table = table.append_column(LANGUAGE_PERSISTENT, column)
        tmp = shard.with_suffix(".parquet.tmp")
        write_table_one_row_group_per_episode(table, tmp)
        tmp.replace(shard)
    info = load_info(root)
    info.features = {**info.features, LANGUAGE_PERSISTENT: dict(_FEATURE)}
    write_info(info, root)

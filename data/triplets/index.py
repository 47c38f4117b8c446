"""Which stage=segment episode each episode of a written triplets dataset was made from (issue 25).

stage=triplets adds augmented copies between the originals, so its episode indices are not the segment output's.
It records, beside the lerobot files (which lerobot's reader ignores):

    meta/triplets/info.json       {"segment": the segment output it was built from}
    meta/triplets/episodes.jsonl  per episode: {"episode_index", "source_episode", "augmented"}

so that stage=fit on DIR/triplets finds every frame's sub-task objects, masks and localisation targets there, as it
does on the segment output itself (an augmented copy keeps its original's masks: its objects did not move).
"""

from __future__ import annotations

import json
from pathlib import Path

SIDECAR = Path("meta") / "triplets"


def write_index(out: Path, segment_root: Path, sources: list[tuple[int, bool]]) -> None:
    """sources: per output episode, in order, (source episode, augmented)."""
    folder = Path(out) / SIDECAR
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "info.json").write_text(json.dumps({"segment": str(Path(segment_root).resolve())}, indent=1) + "\n")
    with open(folder / "episodes.jsonl", "w") as handle:
        for index, (source, augmented) in enumerate(sources):
            row = {"episode_index": index, "source_episode": int(source), "augmented": bool(augmented)}
            handle.write(json.dumps(row) + "\n")


def read_index(root: Path) -> tuple[Path, dict[int, int]] | None:
    """(the segment output, {episode: source episode}) of a triplets dataset at `root`; None for any other dataset."""
    folder = Path(root) / SIDECAR
    if not (folder / "info.json").is_file() or not (folder / "episodes.jsonl").is_file():
        return None
    segment = Path(json.loads((folder / "info.json").read_text())["segment"])
    rows = [json.loads(line) for line in (folder / "episodes.jsonl").read_text().splitlines() if line.strip()]
    return segment, {int(r["episode_index"]): int(r["source_episode"]) for r in rows}


__all__ = ["SIDECAR", "read_index", "write_index"]

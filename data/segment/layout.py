"""The on-disk layout of `DIR/segment/`, written by `stage=segment` and read by `stage=triplets`.

    source.json          {"root": <source dataset root>, "repo_id": ..., "cameras": [...], "fps": ...}
    segments.jsonl       one EpisodeSegments per line (sub-tasks with frame ranges and object ids)
    masks/episode_<i>.npz  per camera `<cam>`: (T, H, W) uint8 instance ids (0 = none), the ids those
                         of the episode's `objects`
    flags.jsonl          one QualityFlag per line: a frame the quality checks did not trust
    summary.json         counts: episodes, frames, flagged frames by reason, mask backend, encoder calls

Segment does not copy images, state or action: triplets reads them from the source dataset, so a
derived dataset always points back at the frames it came from.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

SOURCE = "source.json"
SEGMENTS = "segments.jsonl"
MASKS = "masks"
FLAGS = "flags.jsonl"
SUMMARY = "summary.json"


@dataclass
class Subtask:
    """One object-anchored sub-task of an episode; frames `start..end` inclusive."""

    index: int
    kind: str  # "grasp" | "place" | "move" (a segment the heuristic could not type)
    instruction: str  # object-aware, e.g. "place the red cube in the blue bowl"
    start: int
    end: int
    target_id: int  # instance id of the manipulated object (0 = unknown)
    related_id: int = 0  # receptacle / base of a place (0 = none)
    # The task-relevant set kept by the masked view: target ∪ what the sub-task is about.
    relevant_ids: list[int] = field(default_factory=list)
    local_goal: str = ""  # e.g. "red cube inside blue bowl" (paper 002, Table 1)


@dataclass
class EpisodeSegments:
    episode_index: int
    length: int
    instruction: str
    subtasks: list[Subtask]
    # Object metadata by instance id: {"instance_id", "name", and whatever else is known
    # (colour, shape, size, role)}; external data without names gets "object 1", ...
    objects: list[dict[str, Any]]
    temporal_source: str  # "labels" | "heuristic" | "callable"

    def subtask_at(self, frame: int) -> Subtask:
        for sub in self.subtasks:
            if sub.start <= frame <= sub.end:
                return sub
        raise IndexError(f"episode {self.episode_index}: frame {frame} is in no sub-task")

    @classmethod
    def from_dict(cls, raw: dict[str, Any]) -> EpisodeSegments:
        raw = dict(raw)
        raw["subtasks"] = [Subtask(**s) for s in raw["subtasks"]]
        return cls(**raw)


@dataclass
class QualityFlag:
    episode_index: int
    frame: int
    camera: str
    instance_id: int
    reason: str  # "empty_mask" | "area_jump" | "left_frame" | ...
    detail: str = ""


def write_source(root: Path, info: dict[str, Any]) -> None:
    (Path(root) / SOURCE).write_text(json.dumps(info, indent=2))


def read_source(root: Path) -> dict[str, Any]:
    return json.loads((Path(root) / SOURCE).read_text())


def write_segments(root: Path, episodes: list[EpisodeSegments]) -> None:
    with open(Path(root) / SEGMENTS, "w") as f:
        for ep in episodes:
            f.write(json.dumps(asdict(ep)) + "\n")


def read_segments(root: Path) -> list[EpisodeSegments]:
    lines = (Path(root) / SEGMENTS).read_text().splitlines()
    return [EpisodeSegments.from_dict(json.loads(line)) for line in lines if line.strip()]


def masks_path(root: Path, episode_index: int) -> Path:
    return Path(root) / MASKS / f"episode_{episode_index:06d}.npz"


def write_episode_masks(root: Path, episode_index: int, masks: dict[str, np.ndarray]) -> None:
    """masks: camera -> (T, H, W) uint8 instance ids."""
    path = masks_path(root, episode_index)
    path.parent.mkdir(parents=True, exist_ok=True)
    for cam, m in masks.items():
        if m.dtype != np.uint8 or m.ndim != 3:
            raise ValueError(
                f"episode {episode_index}: masks for '{cam}' must be (T, H, W) uint8, got {m.dtype} {m.shape}"
            )
    np.savez_compressed(path, **masks)


def read_episode_masks(root: Path, episode_index: int) -> dict[str, np.ndarray]:
    with np.load(masks_path(root, episode_index)) as data:
        return {cam: data[cam] for cam in data.files}


def write_flags(root: Path, flags: list[QualityFlag]) -> None:
    with open(Path(root) / FLAGS, "w") as f:
        for flag in flags:
            f.write(json.dumps(asdict(flag)) + "\n")


def read_flags(root: Path) -> list[QualityFlag]:
    path = Path(root) / FLAGS
    if not path.exists():
        return []
    return [QualityFlag(**json.loads(line)) for line in path.read_text().splitlines() if line.strip()]


def write_summary(root: Path, summary: dict[str, Any]) -> None:
    (Path(root) / SUMMARY).write_text(json.dumps(summary, indent=2, default=str))


def read_summary(root: Path) -> dict[str, Any]:
    return json.loads((Path(root) / SUMMARY).read_text())

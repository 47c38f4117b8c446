"""What each frame's sub-task is about, from stage=segment's output: the training set's localisation targets.

Per segment sub-task (numbered across the set): its target and related object (the focus slots), the relevant
ids the masked / crop views keep, and the target's name; per frame: the instance masks of each camera (held in
RAM, from which views and focus masks are drawn per sample) and the focus slots' 3-D positions where the
dataset has `ground_truth.object_positions`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from data import keys
from data.errors import DatasetError
from data.segment.layout import EpisodeSegments, masks_path, read_episode_masks
from data.segment.source import SourceDataset, is_unnamed


class Referral(NamedTuple):
    """One referral a training sample may carry (fit.data.referral): the instance ids its two focus slots' masks
    come from, the instruction that names them, and whether the object it names instead looks alike (its colour and
    another shape: fit.data.referral_lookalikes draws those first)."""

    slots: tuple[int, int]
    instruction: str
    lookalike: bool


@dataclass
class SubtaskTargets:
    """Sub-task j of the set (its episodes' sub-tasks in order) and frame g's sub-task `sub_of[g]`."""

    sub_of: np.ndarray  # (N,) int64: index of frame g's sub-task in the lists below
    objects: list[tuple[int, int]]  # (target id, related id) per sub-task: the focus slots
    relevant: list[list[int]]  # instance ids the masked / crop views keep
    target_name: list[int]  # index into object_names, -1 where the target is unnamed
    object_names: list[str]
    positions: np.ndarray | None  # (N, 2, 3) float32 of the focus slots, or None
    # Per sub-task, the other movable objects that `lookalikes` augmentation may paint in the target's colour: of
    # another shape and another colour than the target (so the instruction still names exactly one object); empty
    # where segment's objects carry no colour and shape.
    lookalikes: list[list[int]]
    # Per sub-task, what `fit.data.referral` may name instead of its objects (Referral): every other movable object
    # with a name of its own in the scene in place of the target, and (`related`) every other object of the related
    # one's kind in place of it; the instruction is the sub-task's with that one name replaced; empty where the
    # instruction does not contain the name.
    referrals: list[list[Referral]]


def subtask_targets(
    source: SourceDataset,
    segments: dict[int, EpisodeSegments],
    episode_of: np.ndarray,
    subtask: np.ndarray,
    with_positions: bool,
    related_referrals: bool = False,
) -> SubtaskTargets:
    """episode_of, subtask: (N,) per frame of the set, its episode and its sub-task's index in that episode's
    segments (ChunkColumns). with_positions: read the focus slots' positions from ground_truth.object_positions.
    related_referrals: referrals also name other objects in place of the related one (fit.data.referral_related)."""
    objects: list[tuple[int, int]] = []
    relevant: list[list[int]] = []
    target_name: list[int] = []
    lookalikes: list[list[int]] = []
    referrals: list[list[Referral]] = []
    object_names: dict[str, int] = {}
    sub_of = np.empty(len(episode_of), np.int64)
    starts = np.flatnonzero(np.r_[True, episode_of[1:] != episode_of[:-1], True])
    for lo, hi in zip(starts[:-1], starts[1:], strict=True):
        seg = segments[int(episode_of[lo])]
        sub_of[lo:hi] = len(objects) + subtask[lo:hi]
        named = {int(o["instance_id"]): str(o.get("name", "")) for o in seg.objects}
        for sub in seg.subtasks:
            name = named.get(int(sub.target_id), "")
            informative = bool(name) and not is_unnamed({"name": name})
            target_name.append(object_names.setdefault(name, len(object_names)) if informative else -1)
            objects.append((int(sub.target_id), int(sub.related_id)))
            relevant.append([int(i) for i in sub.relevant_ids] or [int(sub.target_id)])
            lookalikes.append(_lookalikes(seg.objects, int(sub.target_id), relevant[-1]))
            referrals.append(
                _referrals(seg.objects, int(sub.target_id), int(sub.related_id), sub.instruction, related_referrals)
            )
    positions = _slot_positions(source, episode_of, sub_of, objects) if with_positions else None
    return SubtaskTargets(
        sub_of, objects, relevant, target_name, list(object_names), positions, lookalikes, referrals
    )


def _referrals(
    scene: list[dict], target_id: int, related_id: int, instruction: str, related: bool
) -> list[Referral]:
    """The referrals of one sub-task: each other movable object in place of the target, and with `related` each
    other object of the related one's kind in place of it (a place's other receptacles). A name that two objects
    share would make the referral ambiguous, and an unnamed object ("object 3") says nothing, so neither is named."""
    by_id = {int(o["instance_id"]): o for o in scene}
    names = [str(o.get("name", "")) for o in scene]

    def named_instead(slot: int, kind: str | None) -> list[Referral]:
        own = by_id.get((target_id, related_id)[slot])
        name = str(own.get("name", "")) if own is not None else ""
        if not name or is_unnamed({"name": name}) or name not in instruction:
            return []
        out = []
        for o in scene:
            oid = int(o["instance_id"])
            if (o.get("kind", "object") != (kind or own.get("kind", "object")) or oid in (target_id, related_id)
                    or not o.get("name") or is_unnamed(o) or names.count(str(o["name"])) != 1
                    or str(o["name"]) == name):
                continue
            slots = (oid, related_id) if slot == 0 else (target_id, oid)
            out.append(Referral(slots, instruction.replace(name, str(o["name"])), _looks_alike(own, o)))
        return out

    # The target's stand-ins are movable objects whatever the target is (its referral asks to move one); the
    # related one's share its kind (a receptacle for a receptacle).
    return named_instead(0, "object") + (named_instead(1, None) if related and related_id > 0 else [])


def _looks_alike(own: dict, other: dict) -> bool:
    """Same colour, another shape: the pair that only the shape word tells apart (issue 25's failures)."""
    same_colour = bool(own.get("colour")) and own.get("colour") == other.get("colour")
    return same_colour and own.get("shape") != other.get("shape")


def _lookalikes(scene: list[dict], target_id: int, relevant: list[int]) -> list[int]:
    """The movable objects besides `relevant` whose shape and colour both differ from the target's."""
    target = next((o for o in scene if int(o["instance_id"]) == target_id), None)
    if target is None or not target.get("colour") or not target.get("shape"):
        return []
    return [
        int(o["instance_id"])
        for o in scene
        if o.get("kind", "object") == "object"
        and int(o["instance_id"]) not in relevant
        and o.get("shape") and o.get("colour")
        and o["shape"] != target["shape"]
        and o["colour"] != target["colour"]
    ]  # fmt: skip


def _slot_positions(
    source: SourceDataset, episode_of: np.ndarray, sub_of: np.ndarray, objects: list[tuple[int, int]]
) -> np.ndarray:
    """(N, 2, 3) positions of each frame's focus slots; an empty slot (id 0) gets instance 1's, never read."""
    key = keys.GT_OBJECT_POSITIONS
    column = source.all_columns([key])[key]
    out = []
    starts = np.flatnonzero(np.r_[True, episode_of[1:] != episode_of[:-1], True])
    for lo, hi in zip(starts[:-1], starts[1:], strict=True):
        ep, n = int(episode_of[lo]), int(hi - lo)
        start, stop = source.episode_range(ep)
        rows = column[start:stop]
        if rows.size % (n * 3):
            raise DatasetError(
                f"{source.root}: episode {ep}: '{key}' has {rows.size} values for {n} frames, not (N, 3) per frame"
            )
        rows = rows.reshape(n, -1, 3)
        ids = np.asarray([objects[j] for j in sub_of[lo:hi]]).reshape(n, 2)
        if ids.max() > rows.shape[1]:
            raise DatasetError(
                f"{source.root}: episode {ep}: '{key}' holds {rows.shape[1]} objects, its sub-tasks name instance "
                f"{int(ids.max())}"
            )
        out.append(rows[np.arange(n)[:, None], np.maximum(ids - 1, 0)].astype(np.float32))
    return np.concatenate(out)


def mask_cameras(segment_root: Path, episodes: list[int], cameras: list[str], dataset_root: Path) -> list[str]:
    """Cameras whose masked / crop views (and focus masks) come from the segment masks: those of `cameras` the
    first episode's masks hold. Raises DatasetError where an episode's masks file is missing."""
    for ep in episodes:
        if not masks_path(segment_root, ep).is_file():
            raise DatasetError(
                f"{masks_path(segment_root, ep)}: no masks for episode {ep} of {dataset_root} (stage=segment's output "
                "is incomplete; run it again)"
            )
    with np.load(masks_path(segment_root, episodes[0])) as first:
        return [c for c in cameras if c in first.files]


def load_instances(
    segment_root: Path,
    episodes: list[int],
    starts: list[int],
    n_frames: int,
    cameras: list[str],
    image_hw: dict[str, tuple[int, int]],
) -> dict[str, np.ndarray]:
    """camera -> (N, H, W) uint8 instance ids of every frame of the set (small: no colour). starts: each episode's
    first row; image_hw: camera -> the (H, W) its masks must have (its images')."""
    out: dict[str, np.ndarray] = {}
    ends = [*starts[1:], n_frames]
    for ep, start, end in zip(episodes, starts, ends, strict=True):
        path = masks_path(segment_root, ep)
        masks = read_episode_masks(segment_root, ep)
        length = end - start
        for cam in cameras:
            if cam not in masks:
                raise DatasetError(f"{path}: episode {ep} has no masks for camera '{cam}'; it has: {', '.join(masks)}")
            m = masks[cam]
            if m.ndim != 3 or m.shape[0] != length or m.shape[1:] != image_hw[cam]:
                raise DatasetError(
                    f"{path}: episode {ep}: masks for '{cam}' have shape {m.shape}, expected ({length}, "
                    f"{image_hw[cam][0]}, {image_hw[cam][1]}) (its frames and key {keys.image_key(cam)})"
                )
            if cam not in out:
                out[cam] = np.empty((n_frames, *m.shape[1:]), dtype=np.uint8)
            out[cam][start : start + length] = m
    return out

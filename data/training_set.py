"""The training set of `stage=fit`: action chunks with full / masked / crop views (paper 002 §3.1).

One sample is one frame t of one episode:

    observation.images.<cam>   (3, H, W) uint8   the drawn view under the PLAIN camera key
    view_index                 () int64          0 full, 1 masked, 2 crop (shared by every camera of the sample)
    observation.state          (S,) float32      state at t
    action                     (k, D) float32    actions t .. t+k-1; past the episode end the last action repeats
    action_is_pad              (k,) bool         True on those repeated steps (the mask head's "invalid" labels,
                                                 paper 003 A.4)
    task                       str               the frame's task: the sub-task instruction on triplet data, the
                                                 episode's task on plain LeRobot data
    episode_index, frame_index () int64

A camera with `_masked` / `_crop` keys (written by `stage=triplets`) gets one view per sample, drawn with
`view_probs` (`views=sample`), or every view as its own sample (`views=all`); a camera without them, and
every camera of a validation set, uses the full view. Any LeRobotDataset v3 works: without triplet keys
every sample is a full view.

Every episode's frames are decoded once (through `SourceDataset.frames`) into a uint8 cache in RAM, so
`__getitem__` is array indexing. With DataLoader workers started by fork the cache is shared copy-on-write.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from data import keys
from data.keys import ACTION_IS_PAD, VIEWS
from data.sample_views import OBJECT_CROP_SIDE, check_shift_pad, focus_masks, object_crop, random_shift, view_of_frame
from data.segment.layout import EpisodeSegments, masks_path, read_episode_masks, read_segments
from data.segment.source import SourceDataset, camera_name, is_unnamed

VIEW_MODES = ("full", "sample", "all")
PAD_AT = ("subtask", "episode")
VIEW_INDEX = "view_index"
EPISODE_INDEX = "episode_index"
FRAME_INDEX = "frame_index"
AUGMENTED = "augmented"  # per-frame flag written by stage=triplets (data.triplets.AUGMENTED)
# Config errors name settings under this prefix, as a user overrides them.
KEY = "fit.data"
# lerobot's stats also carry these quantiles (LeRobot's QUANTILES normalisation reads q01 / q99).
QUANTILES = (0.01, 0.10, 0.50, 0.90, 0.99)


@dataclass
class TrainingSetConfig:
    # Camera names; empty = every camera of the dataset that is not the _masked/_crop view of another one.
    cameras: list[str] = field(default_factory=list)
    # full: full views only | sample: one view per sample drawn with view_probs | all: every view is a sample.
    views: str = "sample"
    # full, masked, crop. Views no camera of the dataset has are dropped and the rest renormalised.
    view_probs: list[float] = field(default_factory=lambda: [0.5, 0.25, 0.25])
    chunk_size: int = 20  # k actions per sample
    val_fraction: float = 0.1  # of the episodes, held out whole
    # Decode every episode's frames once into RAM (uint8). False decodes one frame per sample and camera
    # (for datasets larger than RAM; far slower).
    cache: bool = True
    # Where an action chunk ends, i.e. what the mask head's "invalid" steps mean. "subtask": past the end of the
    # frame's sub-task (paper 003 samples windows from each sub-task's demonstration, so "invalid" = "this sub-task
    # is done" and the completion checker can switch to the next instruction); "episode": past the episode end (a
    # multi-sub-task episode then never teaches the head when a grasp is over). Data without sub-task labels (no
    # segment output, no `subtask_index`) has one sub-task per episode, so both agree there.
    pad_at: str = "subtask"
    # Random shift (DrQ): every camera image of a training sample, and its focus masks, moved by up to `shift_pad`
    # pixels along each axis (edges replicated), drawn per camera and sample; 0 = off. Never on validation samples,
    # never at inference.
    shift_pad: int = 4
    # With segment output: localisation targets per sample (focus masks per camera, object positions when the
    # dataset has ground_truth.object_positions) for policies that learn where the sub-task's objects are.
    focus: bool = True


def validate_training_set(cfg: TrainingSetConfig) -> None:
    if cfg.views not in VIEW_MODES:
        raise ValueError(f"{KEY}.views='{cfg.views}' is not a view mode; allowed: {', '.join(VIEW_MODES)}")
    probs = list(cfg.view_probs)
    if (
        len(probs) != 3
        or not all(isinstance(p, int | float) and math.isfinite(p) and p >= 0 for p in probs)
        or sum(probs) <= 0
    ):
        raise ValueError(f"{KEY}.view_probs={probs} must be 3 non-negative numbers (full, masked, crop) with a sum > 0")
    if not isinstance(cfg.chunk_size, int) or cfg.chunk_size < 1:
        raise ValueError(f"{KEY}.chunk_size={cfg.chunk_size} must be an integer >= 1")
    if not 0 <= cfg.val_fraction < 1:
        raise ValueError(f"{KEY}.val_fraction={cfg.val_fraction} must be in [0, 1)")
    if cfg.pad_at not in PAD_AT:
        raise ValueError(f"{KEY}.pad_at='{cfg.pad_at}' is not valid; allowed: {', '.join(PAD_AT)}")
    check_shift_pad(cfg.shift_pad, name=f"{KEY}.shift_pad")


def split_episodes(
    n_episodes: int, val_fraction: float, seed: int, groups: list[int] | None = None
) -> tuple[list[int], list[int]]:
    """Episode-level split -> (train, val), each sorted; deterministic in (n_episodes, val_fraction, seed).

    round(val_fraction * n) episodes go to validation, but at least 1 when val_fraction > 0 and at least
    1 always stays in training; so val is empty only for n_episodes == 1 or val_fraction == 0.
    `groups[e]` (optional) keeps episodes of one group on the same side: augmented copies of an episode
    (same actions, new backgrounds) would otherwise leak its labels into validation. Counts are then in
    groups.
    """
    if n_episodes < 1:
        raise ValueError(f"n_episodes={n_episodes}: need at least 1 episode")
    if not 0 <= val_fraction < 1:
        raise ValueError(f"{KEY}.val_fraction={val_fraction} must be in [0, 1)")
    groups = list(range(n_episodes)) if groups is None else [int(g) for g in groups]
    if len(groups) != n_episodes:
        raise ValueError(f"groups has {len(groups)} entries for {n_episodes} episodes")
    names = sorted(set(groups))
    n_val = min(max(round(val_fraction * len(names)), 1 if val_fraction > 0 else 0), len(names) - 1)
    order = np.random.default_rng(seed).permutation(len(names))
    val_groups = {names[i] for i in order[:n_val]}
    train = [e for e in range(n_episodes) if groups[e] not in val_groups]
    val = [e for e in range(n_episodes) if groups[e] in val_groups]
    return train, val


def episode_groups(source: SourceDataset) -> list[int]:
    """Group id per episode: an augmented episode (triplets' `augmented` flag) joins the original before it."""
    n = source.num_episodes
    if not source.has(AUGMENTED):
        return list(range(n))
    table = source.dataset.hf_dataset.select_columns([AUGMENTED]).with_format("numpy")
    groups, current = [], 0
    for ep in range(n):
        start, _ = source.episode_range(ep)
        if not int(np.asarray(table[start][AUGMENTED]).reshape(-1)[0]):
            current = ep
        groups.append(current)
    return groups


_M64 = (1 << 64) - 1


def _mix(x: int) -> int:
    """splitmix64: a stateless 64-bit hash, so a view depends on (seed, epoch, index) only."""
    x = (x + 0x9E3779B97F4A7C15) & _M64
    x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & _M64
    x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & _M64
    return x ^ (x >> 31)


def _uniform(seed: int, epoch: int, index: int) -> float:
    """A number in [0, 1) from (seed, epoch, index)."""
    return (_mix(_mix(_mix(seed & _M64) ^ (epoch & _M64)) ^ index) >> 11) / float(1 << 53)


def _chw_uint8(image: Any) -> np.ndarray:
    """One stored image (PIL, HWC / CHW array, uint8 or float in [0, 1]) -> (3, H, W) uint8."""
    out = np.asarray(image)
    if out.ndim == 2:
        out = out[..., None]
    if out.shape[-1] not in (1, 3, 4) and out.shape[0] in (1, 3, 4):  # channel-first storage
        out = out.transpose(1, 2, 0)
    if out.dtype != np.uint8:
        out = np.clip(np.round(out * 255.0 if out.max() <= 1.0 else out), 0, 255).astype(np.uint8)
    return np.ascontiguousarray(out.transpose(2, 0, 1))


def _lerobot_stats(values: np.ndarray) -> dict[str, np.ndarray]:
    """values: (N, D) -> lerobot's per-feature stats: mean / std / min / max (D,), count (1,), q01..q99 (D,)."""
    values = values.astype(np.float64)
    stats = {
        "mean": values.mean(0),
        "std": values.std(0),
        "min": values.min(0),
        "max": values.max(0),
        "count": np.array([len(values)], dtype=np.int64),
    }
    for q in QUANTILES:
        stats[f"q{int(round(q * 100)):02d}"] = np.quantile(values, q, axis=0)
    return {k: v.astype(np.float32) if k != "count" else v for k, v in stats.items()}


def _mem_available() -> int | None:
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return None


class ChunkDataset(torch.utils.data.Dataset):
    """Samples of `episodes` of the LeRobotDataset v3 at `root` (see the module docstring for the keys).

    len = frames of `episodes` x views per frame (views=all on triplet data: 3, else 1). `train=False`
    gives the full view of every frame (evaluation and inference never see masked or crop views).
    Normalise with the TRAIN set's `stats` (a validation set's own stats describe its own episodes).
    """

    def __init__(
        self,
        root: Path,
        repo_id: str,
        cfg: TrainingSetConfig,
        episodes: list[int],
        seed: int = 0,
        train: bool = True,
        *,
        source: SourceDataset | None = None,
        segments: Path | None = None,
    ):
        validate_training_set(cfg)
        self.cfg = cfg
        self.seed = int(seed)
        self.train = train
        self.source = source if source is not None else SourceDataset.open(Path(root), repo_id)
        # stage=segment's output for this dataset: sub-tasks (instructions, frame ranges, objects) and instance
        # masks, from which masked / crop views and focus targets are derived per sample.
        self.segment_root = Path(segments) if segments is not None else None
        self._segments: dict[int, EpisodeSegments] = (
            {s.episode_index: s for s in read_segments(self.segment_root)} if self.segment_root else {}
        )
        src = self.source
        for key in (keys.OBS_STATE, keys.ACTION):
            src.require(key, "the training set")
        n_total = src.num_episodes
        episodes = [int(e) for e in episodes]
        if not episodes:
            raise ValueError(f"episodes=[]: a training set needs at least one episode of {src.root}")
        bad = [e for e in episodes if not 0 <= e < n_total]
        if bad:
            raise ValueError(
                f"episodes: index {bad[0]} is out of range; {src.root} has {n_total} episodes (0..{n_total - 1})"
            )
        if len(set(episodes)) != len(episodes):
            raise ValueError(f"episodes={episodes} lists an episode twice")
        self.episodes = episodes

        lengths = np.asarray(src.dataset.meta.episodes["length"], dtype=np.int64)
        k = cfg.chunk_size
        # Against every episode of the dataset, not only these: a short validation split must not fail
        # where its training split works.
        if k > int(lengths.max()):
            raise ValueError(
                f"{KEY}.chunk_size={k} is larger than every episode of {src.root} "
                f"(longest: {int(lengths.max())} frames); every chunk would be padded"
            )
        self._cameras = self._resolve_cameras(cfg.cameras)
        for cam in self._cameras:
            check_shift_pad(cfg.shift_pad, self.source.image_shape(keys.image_key(cam)), f"{KEY}.shift_pad")
        self._view_keys = self._resolve_view_keys()
        missing = [e for e in episodes if self.segment_root is not None and e not in self._segments]
        if missing:
            raise ValueError(f"{self.segment_root} has no sub-tasks for episode {missing[0]} of {src.root}")
        # Cameras whose masked / crop views (and focus masks) come from the segment masks, in memory.
        self._mask_cameras: list[str] = []

        # Views this set draws from: full always, masked / crop where some camera has them.
        have = [v == 0 or any(self._view_keys[c][v] is not None for c in self._cameras) for v in range(3)]
        if self.segment_root is not None:
            with np.load(masks_path(self.segment_root, episodes[0])) as first:
                self._mask_cameras = [c for c in self._cameras if c in first.files]
            if self._mask_cameras:
                have = [True, True, True]
        mode = cfg.views if train else "full"
        self._views = [0] if mode == "full" else [v for v in range(3) if have[v]]
        probs = np.asarray([cfg.view_probs[v] for v in self._views], dtype=np.float64)
        if probs.sum() <= 0:  # e.g. view_probs=[0, 1, 1] on a dataset without triplet keys
            probs = np.ones(len(self._views))
        self._cum_probs = np.cumsum(probs / probs.sum()).tolist()
        self._cum_probs[-1] = 1.0  # a u just under 1 must never fall past the last view
        self._mode = "full" if len(self._views) == 1 else mode
        # Shared memory, so set_epoch reaches DataLoader workers that already exist (persistent_workers).
        self._epoch = torch.zeros((), dtype=torch.int64).share_memory_()

        self._load_columns(lengths)
        self._cache: dict[str, np.ndarray] | None = None
        if cfg.cache:
            self._build_cache()
        # camera -> (N, H, W) uint8 instance ids of every frame, from the segment masks (small: no colour).
        self._instances: dict[str, np.ndarray] = self._load_instances() if self._mask_cameras else {}

    # ------------------------------------------------------------------ construction
    def _resolve_cameras(self, wanted: list[str]) -> list[str]:
        names = [camera_name(k) for k in self.source.visual_keys()]
        if wanted:
            missing = [c for c in wanted if c not in names]
            if missing:
                raise ValueError(
                    f"{KEY}.cameras: camera '{missing[0]}' (key {keys.image_key(missing[0])}) is not in "
                    f"{self.source.root}; it has cameras: {', '.join(names)}"
                )
            return list(wanted)
        views = {f"{c}_{v}" for c in names for v in VIEWS[1:]}
        cams = [c for c in names if c not in views]
        if not cams:
            raise ValueError(f"{self.source.root} has no camera (no observation.images.* key)")
        return cams

    def _resolve_view_keys(self) -> dict[str, list[str | None]]:
        """camera -> [full key, masked key or None, crop key or None]. With segment output the views come from its
        masks instead (a views dataset's own _masked / _crop keys are not read then)."""
        out = {}
        for cam in self._cameras:
            full = keys.image_key(cam)
            row: list[str | None] = [full]
            if self.segment_root is not None:
                out[cam] = [full, None, None]
                continue
            for view in VIEWS[1:]:
                key = keys.image_key(f"{cam}_{view}")
                if self.source.has(key):
                    if self.source.image_shape(key) != self.source.image_shape(full):
                        raise ValueError(
                            f"{key} is {self.source.image_shape(key)} but {full} is {self.source.image_shape(full)}; "
                            "views of one camera must share a size"
                        )
                    row.append(key)
                else:
                    row.append(None)
            out[cam] = row
        return out

    def _load_columns(self, lengths: np.ndarray) -> None:
        src, k = self.source, self.cfg.chunk_size
        names = [keys.OBS_STATE, keys.ACTION, FRAME_INDEX, "task_index", "timestamp", keys.SUBTASK_INDEX]
        with_positions = self.cfg.focus and bool(self._segments) and src.has(keys.GT_OBJECT_POSITIONS)
        if with_positions:
            names.append(keys.GT_OBJECT_POSITIONS)
        states, actions, pads, frame_idx, tasks, times = [], [], [], [], [], []
        ep_of, start_of, chunk_at, sub_of, positions = [], [], [], [], []
        # Per segment sub-task (numbered across the set): (target id, related id) and its relevant ids.
        self._subtask_objects: list[tuple[int, int]] = []
        self._subtask_relevant: list[list[int]] = []
        self._subtask_target_name: list[int] = []  # index into self._object_names, -1 where unnamed
        object_names: dict[str, int] = {}
        task_names: dict[str, int] = {}
        offset = padded = 0
        table = src.all_columns(names)
        for ep in self.episodes:
            start, stop = src.episode_range(ep)
            cols = {name: values[start:stop] for name, values in table.items()}
            n = int(lengths[ep])
            for key in (keys.OBS_STATE, keys.ACTION):
                values = cols[key].reshape(n, -1)
                bad = np.argwhere(~np.isfinite(values.astype(np.float64)))
                if bad.size:
                    frame = int(cols[FRAME_INDEX][bad[0, 0]]) if FRAME_INDEX in cols else int(bad[0, 0])
                    raise ValueError(
                        f"episode {ep}, frame {frame}: non-finite value in '{key}' (dimension {int(bad[0, 1])})"
                    )
            state = cols[keys.OBS_STATE].reshape(n, -1).astype(np.float32)
            action = cols[keys.ACTION].reshape(n, -1).astype(np.float32)
            spans, frame_sub = self._spans(ep, n, cols)
            # Each span (a sub-task, or the episode) gets k-1 copies of its last action after it, flagged as
            # padding: the chunk of any frame is then one contiguous slice that never crosses into the next span.
            for lo, hi in spans:
                chunk_at.append(padded + np.arange(hi - lo))
                actions.append(np.concatenate([action[lo:hi], np.repeat(action[hi - 1 : hi], k - 1, axis=0)]))
                pads.append(np.concatenate([np.zeros(hi - lo, bool), np.ones(k - 1, bool)]))
                padded += hi - lo + k - 1
            states.append(state)
            frame_idx.append(cols[FRAME_INDEX].reshape(n) if FRAME_INDEX in cols else np.arange(n))
            if self._segments:
                # The frame's task is its sub-task's object-aware instruction (what the inference plan sends).
                seg = self._segments[ep]
                ids = [task_names.setdefault(seg.subtasks[j].instruction, len(task_names)) for j in frame_sub]
                tasks.append(np.asarray(ids, dtype=np.int64))
                base = len(self._subtask_objects)
                named = {int(o["instance_id"]): str(o.get("name", "")) for o in seg.objects}
                for sub in seg.subtasks:
                    name = named.get(int(sub.target_id), "")
                    informative = bool(name) and not is_unnamed({"name": name})
                    self._subtask_target_name.append(
                        object_names.setdefault(name, len(object_names)) if informative else -1
                    )
                    self._subtask_objects.append((int(sub.target_id), int(sub.related_id)))
                    self._subtask_relevant.append([int(i) for i in sub.relevant_ids] or [int(sub.target_id)])
                sub_of.append(base + frame_sub)
                if with_positions:
                    rows = cols[keys.GT_OBJECT_POSITIONS].reshape(n, -1, 3)
                    ids_k = np.asarray([self._subtask_objects[base + j] for j in frame_sub]).reshape(n, 2)
                    positions.append(rows[np.arange(n)[:, None], np.maximum(ids_k - 1, 0)].astype(np.float32))
            else:
                tasks.append(cols["task_index"].reshape(n) if "task_index" in cols else np.full(n, -1))
            times.append(cols["timestamp"].reshape(n) if "timestamp" in cols else np.zeros(n))
            ep_of.append(np.full(n, ep, np.int64))
            start_of.append(np.full(n, offset, np.int64))
            offset += n
        self._state = np.concatenate(states)  # (N, S)
        self._action = np.concatenate(actions)  # (N + spans*(k-1), D)
        self._pad = np.concatenate(pads)  # (N + spans*(k-1),)
        self._chunk_at = np.concatenate(chunk_at)  # (N,): row of frame g's chunk in _action / _pad
        self._frame_index = np.concatenate(frame_idx).astype(np.int64)
        self._episode_of = np.concatenate(ep_of)
        self._episode_start = np.concatenate(start_of)  # (N,): first row of frame g's episode
        self._timestamp = np.concatenate(times).astype(np.float64)
        self._task_index = np.concatenate(tasks).astype(np.int64)
        # (N,): segment sub-task of each frame (index into _subtask_objects), or None without segment output.
        self._sub_of = np.concatenate(sub_of).astype(np.int64) if sub_of else None
        self._positions = np.concatenate(positions) if positions else None  # (N, 2, 3) of the focus slots
        self._object_names = list(object_names)
        if self._segments:
            self._task_names = list(task_names)
        else:
            meta_tasks = src.dataset.meta.tasks
            table = {} if meta_tasks is None else {int(r.task_index): str(t) for t, r in meta_tasks.iterrows()}
            self._task_names = [table.get(int(i), "") for i in range(max(table, default=-1) + 1)]
        self._n_frames = offset
        # Real (unpadded) rows, for the stats.
        self._action_rows = np.flatnonzero(~self._pad)

    def _spans(self, ep: int, n: int, cols: dict[str, np.ndarray]) -> tuple[list[tuple[int, int]], np.ndarray]:
        """[(first, end)) frame ranges an action chunk may not cross, and per frame its sub-task's index in the
        episode's segments (zeros without segment output). See `TrainingSetConfig.pad_at`."""
        frame_sub = np.zeros(n, dtype=np.int64)
        if self._segments:
            for j, sub in enumerate(self._segments[ep].subtasks):
                frame_sub[max(sub.start, 0) : min(sub.end, n - 1) + 1] = j
            labels = frame_sub
        elif keys.SUBTASK_INDEX in cols:
            labels = cols[keys.SUBTASK_INDEX].reshape(n)
        else:
            labels = np.zeros(n, dtype=np.int64)
        if self.cfg.pad_at == "episode":
            return [(0, n)], frame_sub
        cuts = [0, *(np.flatnonzero(labels[1:] != labels[:-1]) + 1).tolist(), n]
        return list(zip(cuts[:-1], cuts[1:], strict=True)), frame_sub

    def _cache_keys(self) -> list[str]:
        return [self._view_keys[c][v] for c in self._cameras for v in self._views if self._view_keys[c][v]]

    def _build_cache(self) -> None:
        src, n = self.source, self._n_frames
        shapes = {key: src.image_shape(key) for key in self._cache_keys()}
        need = sum(n * 3 * h * w for h, w in shapes.values())
        available = _mem_available()
        if available is not None and need > available:
            raise ValueError(
                f"{KEY}.cache=true needs {need / 2**30:.1f} GiB for {n} frames x {len(shapes)} image keys, "
                f"more than the {available / 2**30:.1f} GiB available; set {KEY}.cache=false or use fewer cameras"
            )
        self._cache = {}
        for key, (h, w) in shapes.items():
            # Stored channel-first, transposed once here, so a sample is one contiguous (3, H, W) copy.
            out = np.empty((n, 3, h, w), dtype=np.uint8)
            starts = dict(zip(self.episodes, self._episode_starts(), strict=True))
            for ep, frames in src.frames_of_episodes(key, self.episodes):  # (T, H, W, C) each
                start = starts[ep]
                length = int((self._episode_of == ep).sum())
                if frames.shape[0] != length or frames.shape[1:3] != (h, w):
                    raise ValueError(
                        f"episode {ep}: {key} decoded to {frames.shape[:3]}, expected ({length}, {h}, {w})"
                    )
                if frames.shape[-1] == 1:
                    frames = np.repeat(frames, 3, axis=-1)
                out[start : start + length] = frames[..., :3].transpose(0, 3, 1, 2)
            self._cache[key] = out

    def _load_instances(self) -> dict[str, np.ndarray]:
        out = {}
        for ep, start in zip(self.episodes, self._episode_starts(), strict=True):
            masks = read_episode_masks(self.segment_root, ep)
            length = int((self._episode_of == ep).sum())
            for cam in self._mask_cameras:
                m = masks[cam]
                if m.shape[0] != length:
                    raise ValueError(
                        f"{masks_path(self.segment_root, ep)}: '{cam}' has {m.shape[0]} masks for "
                        f"{length} frames of episode {ep}"
                    )
                if cam not in out:
                    out[cam] = np.empty((self._n_frames, *m.shape[1:]), dtype=np.uint8)
                out[cam][start : start + length] = m
        return out

    def _episode_starts(self) -> list[int]:
        firsts = np.flatnonzero(np.r_[True, self._episode_of[1:] != self._episode_of[:-1]])
        return [int(i) for i in firsts]

    def _decode(self, key: str, g: int) -> np.ndarray:
        """Frame g of `key` without the cache -> (3, H, W) uint8."""
        src, ep = self.source, int(self._episode_of[g])
        if src.features[key]["dtype"] == "video":
            from lerobot.datasets.video_utils import decode_video_frames

            meta = src.dataset.meta
            ts = float(meta.episodes[ep][f"videos/{key}/from_timestamp"]) + float(self._timestamp[g])
            frames = decode_video_frames(
                src.root / meta.get_video_file_path(ep, key),
                [ts],
                src.dataset.tolerance_s,
                backend="pyav",
                return_uint8=True,
            )
            out = frames[0].numpy()
            return np.ascontiguousarray(np.repeat(out, 3, axis=0) if out.shape[0] == 1 else out[:3])
        start, _ = src.episode_range(ep)
        row = start + g - int(self._episode_start[g])
        return _chw_uint8(src.dataset.hf_dataset[row][key])[:3]

    # ------------------------------------------------------------------ what it holds
    @property
    def camera_names(self) -> list[str]:
        return list(self._cameras)

    @property
    def state_dim(self) -> int:
        return int(self._state.shape[1])

    @property
    def action_dim(self) -> int:
        return int(self._action.shape[1])

    @property
    def image_shapes(self) -> dict[str, tuple[int, int, int]]:
        """camera -> (3, H, W) of its samples."""
        return {c: (3, *self.source.image_shape(keys.image_key(c))) for c in self._cameras}

    @property
    def image_shape(self) -> tuple[int, int, int]:
        """(3, H, W) shared by every camera; see `image_shapes` where cameras differ."""
        shapes = set(self.image_shapes.values())
        if len(shapes) != 1:
            raise ValueError(f"cameras have different image shapes {self.image_shapes}; use image_shapes")
        return shapes.pop()

    @property
    def views(self) -> list[int]:
        """View indices this set draws from (0 full, 1 masked, 2 crop)."""
        return list(self._views)

    @property
    def num_frames(self) -> int:
        return self._n_frames

    @property
    def cache_bytes(self) -> int:
        """RAM held by the frame cache (0 with cache=false)."""
        return sum(a.nbytes for a in self._cache.values()) if self._cache else 0

    @property
    def stats(self) -> dict[str, dict[str, np.ndarray]]:
        """lerobot-format stats of observation.state and action over this set's episodes (the TRAIN set's
        are the ones to normalise with).

        Computed here rather than read from meta/stats.json: those cover every episode, validation ones
        included, and (for triplets) augmented copies weigh in however the split falls. Padded steps are
        not counted. Keys: mean, std, min, max (D,) float32, count (1,) int64, q01 q10 q50 q90 q99.
        """
        if not hasattr(self, "_stats"):
            self._stats = {
                keys.OBS_STATE: _lerobot_stats(self._state),
                keys.ACTION: _lerobot_stats(self._action[self._action_rows]),
            }
        return self._stats

    def set_epoch(self, epoch: int) -> None:
        """Views of epoch `epoch`: a function of (seed, epoch, index) alone, so every DataLoader worker and
        DDP rank draws the same view for the same index. Call before iterating the epoch's DataLoader."""
        self._epoch.fill_(int(epoch))

    def view_of(self, i: int) -> tuple[int, int]:
        """Sample i -> (frame row g, view index)."""
        if self._mode == "all":
            nv = len(self._views)
            return i // nv, self._views[i % nv]
        if self._mode == "full":
            return i, 0
        u = _uniform(self.seed, int(self._epoch), i)
        for view, edge in zip(self._views, self._cum_probs, strict=True):
            if u < edge:
                return i, view
        return i, self._views[-1]

    # ------------------------------------------------------------------ samples
    def __len__(self) -> int:
        return self._n_frames * (len(self._views) if self._mode == "all" else 1)

    def __getitem__(self, i: int) -> dict[str, Any]:
        n = len(self)
        if not -n <= i < n:
            raise IndexError(f"sample {i} out of range for {n} samples")
        i = int(i) % n
        g, view = self.view_of(i)
        sample: dict[str, Any] = {}
        # Shifts depend on (seed, epoch, sample) alone, like the view draw: resumable and the same in every worker.
        shift = self.cfg.shift_pad if self.train else 0
        rng = np.random.default_rng([self.seed, int(self._epoch), i]) if shift else None
        sub = int(self._sub_of[g]) if self._sub_of is not None else -1
        crop = None  # the target alone, from the first camera that shows it (the object embedding's input)
        for cam in self._cameras:
            key = self._view_keys[cam][view] or self._view_keys[cam][0]
            # Copies: a caller normalising in place must not write into the cache.
            pixels = self._cache[key][g].copy() if self._cache is not None else self._decode(key, g)
            focus = None
            if cam in self._instances:
                instances = self._instances[cam][g]
                focus = focus_masks(instances, self._subtask_objects[sub]) if self.cfg.focus else None
                if focus is not None and crop is None:
                    crop = object_crop(pixels, focus[0])
                pixels, focus = view_of_frame(pixels, instances, self._subtask_relevant[sub], VIEWS[view], focus)
            arrays = random_shift([pixels] if focus is None else [pixels, focus], shift, rng)
            sample[keys.image_key(cam)] = torch.from_numpy(arrays[0])
            if focus is not None:
                sample[keys.focus_mask_key(cam)] = torch.from_numpy(arrays[1])
        if self._positions is not None:
            sample[keys.FOCUS_POSITIONS] = torch.from_numpy(self._positions[g].copy())
        if self._sub_of is not None and self.cfg.focus:
            sample[keys.FOCUS_PRESENT] = torch.tensor([oid > 0 for oid in self._subtask_objects[sub]])
            if self._instances:
                blank = np.zeros((3, OBJECT_CROP_SIDE, OBJECT_CROP_SIDE), np.uint8)
                sample[keys.FOCUS_OBJECT_CROP] = torch.from_numpy(crop if crop is not None else blank)
                sample[keys.FOCUS_OBJECT_CROP_VALID] = torch.tensor(crop is not None)
                sample[keys.FOCUS_OBJECT_NAME] = torch.tensor(self._subtask_target_name[sub], dtype=torch.int64)
        c, k = int(self._chunk_at[g]), self.cfg.chunk_size
        task = int(self._task_index[g])
        sample[VIEW_INDEX] = torch.tensor(view, dtype=torch.int64)
        sample[keys.OBS_STATE] = torch.from_numpy(self._state[g].copy())
        sample[keys.ACTION] = torch.from_numpy(self._action[c : c + k].copy())
        sample[ACTION_IS_PAD] = torch.from_numpy(self._pad[c : c + k].copy())
        sample[keys.TASK] = self._task_names[task] if 0 <= task < len(self._task_names) else ""
        sample[EPISODE_INDEX] = torch.tensor(int(self._episode_of[g]), dtype=torch.int64)
        sample[FRAME_INDEX] = torch.tensor(int(self._frame_index[g]), dtype=torch.int64)
        return sample


def collate(samples: list[dict[str, Any]]) -> dict[str, Any]:
    """default_collate's output for these samples (tensors stacked to (B, ...), strings listed), stacked with
    numpy: torch.stack runs on the intra-op thread pool, which on a busy 2-core machine spin-waits (measured
    there: 44 samples/s with 2 torch threads against ~20,000 for this single-threaded copy)."""
    out: dict[str, Any] = {}
    for key, first in samples[0].items():
        if isinstance(first, torch.Tensor):
            out[key] = torch.from_numpy(np.stack([s[key].numpy() for s in samples]))
        else:
            out[key] = [s[key] for s in samples]
    return out


def train_val_datasets(
    root: Path, repo_id: str, cfg: TrainingSetConfig, seed: int = 0, segments: Path | None = None
) -> tuple[ChunkDataset, ChunkDataset | None]:
    """Split `root` episode-wise (augmented copies stay with their original) and build both sets over one
    opened dataset. Val is None where the split leaves it empty (1 episode, or val_fraction=0).
    segments: stage=segment's output for `root` (its sub-tasks, views and focus targets; see ChunkDataset)."""
    validate_training_set(cfg)
    source = SourceDataset.open(Path(root), repo_id)
    if segments is None:
        train_eps, val_eps = split_episodes(source.num_episodes, cfg.val_fraction, seed, episode_groups(source))
    else:
        # The episodes segment wrote (all of them, unless it ran with debug=true).
        have = sorted({s.episode_index for s in read_segments(Path(segments))})
        train_i, val_i = split_episodes(len(have), cfg.val_fraction, seed)
        train_eps, val_eps = [have[i] for i in train_i], [have[i] for i in val_i]
    opts = {"source": source, "segments": segments}
    train = ChunkDataset(root, repo_id, cfg, train_eps, seed=seed, train=True, **opts)
    val = ChunkDataset(root, repo_id, cfg, val_eps, seed=seed, train=False, **opts) if val_eps else None
    return train, val

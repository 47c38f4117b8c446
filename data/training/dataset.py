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

The parts, each in its own module: the settings (`training_set_config`), the episode split (`episode_split`), the
state / action / task columns (`chunk_columns`), the pixels (`frame_cache`), the sub-tasks' localisation targets
(`focus_targets`) and the stats (`training_stats`). Their public names are importable from here too.

Bad data (a NaN action, a missing key, masks missing for an episode, a wrong shape) raises `DatasetError`, a bad
`fit.data.*` setting `ConfigError` (data.errors), each one line naming the dataset, episode, frame and key or the
setting and what is allowed.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import torch

from data import keys
from data.errors import ConfigError, DatasetError
from data.keys import ACTION_IS_PAD, VIEWS
from data.segment.layout import EpisodeSegments, read_segments, read_source
from data.segment.source import SourceDataset
from data.training.chunk_columns import FRAME_INDEX, ChunkColumns, load_chunk_columns
from data.training.config import (
    KEY,
    TrainingSetConfig,
    check_shift_pad_setting,
    validate_training_set,
)
from data.training.episode_split import episode_groups, split_episodes
from data.training.focus_targets import Referral, SubtaskTargets, load_instances, mask_cameras, subtask_targets
from data.training.frame_cache import FrameStore
from data.training.sample_views import OBJECT_CROP_SIDE, focus_masks, object_crop, random_shift, view_of_frame
from data.training.stats import action_space, lerobot_stats
from data.training.views import resolve_cameras, resolve_view_keys, uniform
from data.triplets.index import read_index
from data.triplets.sample_augment import OBJECT_OPS, SampleAugmenter

VIEW_INDEX = "view_index"
AUGMENT_STREAM = 1  # the augmentation's random stream of a sample, apart from the random shift's
REFERRAL_STREAM = 2  # the referral's draw (fit.data.referral)
EPISODE_INDEX = "episode_index"



def _source_episodes(root: Path) -> dict[int, int]:
    """{episode: segment episode} of a written triplets dataset (data/triplets/index.py); {} for any other."""
    index = read_index(root)
    return index[1] if index else {}


def _read_segment_output(segments: Path, dataset_root: Path) -> dict[int, EpisodeSegments]:
    """stage=segment's sub-tasks by episode; DatasetError where `segments` holds none."""
    try:
        return {s.episode_index: s for s in read_segments(segments)}
    except FileNotFoundError as err:
        raise DatasetError(
            f"{segments} is not stage=segment's output for {dataset_root} (no {Path(err.filename).name})"
        ) from None


class ChunkDataset(torch.utils.data.Dataset):
    """Samples of `episodes` of the LeRobotDataset v3 at `root` (see the module docstring for the keys).

    len = frames of `episodes` x views per frame (views=all on triplet data: 3, else 1). `train=False`
    gives the full view of every frame (evaluation and inference never see masked or crop views).
    Normalise with the TRAIN set's `stats` (a validation set's own stats describe its own episodes).
    dataset_setting: the setting `root` came from, as errors name it (e.g. `fit.dataset`; see SourceDataset.open).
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
        dataset_setting: str = "source",
    ):
        validate_training_set(cfg)
        self.cfg = cfg
        self.seed = int(seed)
        self.train = train
        self.source = source if source is not None else SourceDataset.open(Path(root), repo_id, dataset_setting)
        src = self.source
        # stage=segment's output for this dataset: sub-tasks (instructions, frame ranges, objects) and instance
        # masks, from which masked / crop views and focus targets are derived per sample.
        self.segment_root = Path(segments) if segments is not None else None
        self._segments: dict[int, EpisodeSegments] = (
            _read_segment_output(self.segment_root, src.root) if self.segment_root else {}
        )
        # A written triplets dataset: its episode e was made from segment episode source_of[e] (augmented copies
        # share their original's); any other dataset's episodes are the segment output's own.
        self._source_of = _source_episodes(src.root) if self.segment_root else {}
        if self._source_of:
            self._segments = {e: self._segments[s] for e, s in self._source_of.items() if s in self._segments}
        for key in (keys.OBS_STATE, keys.ACTION):
            src.require(key, "the training set", DatasetError)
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
            raise ConfigError(
                f"{KEY}.chunk_size={k} is larger than every episode of {src.root} "
                f"(longest: {int(lengths.max())} frames); every chunk would be padded"
            )
        segment_masks = read_source(self.segment_root).get("mask_keys", []) if self.segment_root is not None else []
        self._cameras = resolve_cameras(src, cfg.cameras, src.mask_image_keys(segment_masks))
        for cam in self._cameras:
            check_shift_pad_setting(cfg.shift_pad, src.image_shape(keys.image_key(cam)))
        self._view_keys = resolve_view_keys(src, self._cameras, self.segment_root is not None)
        missing = [e for e in episodes if self.segment_root is not None and e not in self._segments]
        if missing:
            raise DatasetError(
                f"{self.segment_root}: no sub-tasks for episode {missing[0]} of {src.root} (stage=segment ran on "
                "fewer episodes: segment.max_episodes or debug=true)"
            )
        # Cameras whose masked / crop views (and focus masks) come from the segment masks, in memory.
        self._mask_cameras: list[str] = []

        # Views this set draws from: full always, masked / crop where some camera has them.
        have = [v == 0 or any(self._view_keys[c][v] is not None for c in self._cameras) for v in range(3)]
        if self.segment_root is not None:
            self._mask_cameras = mask_cameras(self.segment_root, self._mask_episodes(episodes), self._cameras, src.root)
            if self._mask_cameras:
                have = [True, True, True]
        if train and cfg.augment.needs_masks and not self._mask_cameras:
            asked = [op for op in cfg.augment.ops if op in OBJECT_OPS]
            raise ConfigError(
                f"{KEY}.augment.ops={list(cfg.augment.ops)}: {', '.join(asked)} need instance masks (stage=segment's "
                f"output), and the training set of {src.root} has none; allowed without masks: photometric, geometric"
            )
        # Training samples only: validation samples (and evaluation, inference) are never augmented.
        self._augmenter = SampleAugmenter(cfg.augment) if train and cfg.augment.enabled else None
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

        # Per frame: state, action chunk, padding, task (and its sub-task's index in the episode's segments).
        self.columns: ChunkColumns = load_chunk_columns(src, episodes, cfg, self._segments)
        cols = self.columns
        self._sample_rows = cols.sample_rows
        if not len(self._sample_rows):
            raise DatasetError(f"{src.root}: every action chunk of episodes {episodes} holds a recorded miss frame "
                               f"({keys.EXPERT_MISS}); no sample is left")
        self._targets: SubtaskTargets | None = None
        if self._segments:
            with_positions = cfg.focus and src.has(keys.GT_OBJECT_POSITIONS)
            self._targets = subtask_targets(
                src, self._segments, cols.episode_of, cols.subtask, with_positions, cfg.referral_related
            )
        if train and "lookalikes" in cfg.augment.ops and not (self._targets and any(self._targets.lookalikes)):
            raise ConfigError(
                f"{KEY}.augment.ops: lookalikes paints other objects in the target's colour and needs the objects' "
                f"colour and shape in stage=segment's output; {src.root}'s sub-tasks have no object of another colour "
                "and shape than their target"
            )
        self._referral = float(cfg.referral) if train and cfg.focus else 0.0
        self._referral_lookalikes = float(cfg.referral_lookalikes)
        if self._referral > 0 and not (self._mask_cameras and self._targets and any(self._targets.referrals)):
            raise ConfigError(
                f"{KEY}.referral={cfg.referral}: a referral names another movable object of the scene and needs "
                f"stage=segment's masks and named objects in the instructions; {src.root}'s sub-tasks have none"
            )
        if train and cfg.lookalike_repeat > 1:
            self._sample_rows = self._repeat_lookalikes(cfg.lookalike_repeat, src.root)
        self._frames = FrameStore(src, self._cache_keys(), episodes, cols, cfg.cache)
        # camera -> (N, H, W) uint8 instance ids of every frame, from the segment masks (small: no colour).
        self._instances: dict[str, np.ndarray] = {}
        if self._mask_cameras:
            hw = {c: src.image_shape(keys.image_key(c)) for c in self._mask_cameras}
            starts = cols.episode_starts()
            self._instances = load_instances(
                self.segment_root, self._mask_episodes(episodes), starts, cols.n_frames, self._mask_cameras, hw
            )

    # ------------------------------------------------------------------ construction
    def _mask_episodes(self, episodes: list[int]) -> list[int]:
        """The segment output's episode (its masks file) of each of `episodes`."""
        return [self._source_of.get(e, e) for e in episodes]

    def _cache_keys(self) -> list[str]:
        return [self._view_keys[c][v] for c in self._cameras for v in self._views if self._view_keys[c][v]]

    # ------------------------------------------------------------------ what it holds
    @property
    def camera_names(self) -> list[str]:
        return list(self._cameras)

    @property
    def state_dim(self) -> int:
        return int(self.columns.state.shape[1])

    @property
    def action_dim(self) -> int:
        return int(self.columns.action.shape[1])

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
        return self.columns.n_frames

    @property
    def cache_bytes(self) -> int:
        """RAM held by the frame cache (0 with cache=false)."""
        return self._frames.nbytes

    @property
    def action_space(self) -> str:
        """"absolute" | "delta" (data/training/stats.py: action_space): what the actions' first three dims are, which
        the export records so that execution modes that compare them with the state refuse delta actions."""
        cols = self.columns
        return action_space(cols.state, cols.action[cols.chunk_at])

    @property
    def stats(self) -> dict[str, dict[str, np.ndarray]]:
        """lerobot-format stats of observation.state and action over this set's episodes (the TRAIN set's
        are the ones to normalise with).

        Computed here rather than read from meta/stats.json: those cover every episode, validation ones
        included, and (for triplets) augmented copies weigh in however the split falls. Padded steps are
        not counted. Keys: mean, std, min, max (D,) float32, count (1,) int64, q01 q10 q50 q90 q99.
        """
        if not hasattr(self, "_stats"):
            cols = self.columns
            self._stats = {
                keys.OBS_STATE: lerobot_stats(cols.state),
                keys.ACTION: lerobot_stats(cols.action[cols.action_rows]),
            }
        return self._stats

    def set_epoch(self, epoch: int) -> None:
        """Views of epoch `epoch`: a function of (seed, epoch, index) alone, so every DataLoader worker and
        DDP rank draws the same view for the same index. Call before iterating the epoch's DataLoader."""
        self._epoch.fill_(int(epoch))

    def view_of(self, i: int) -> tuple[int, int]:
        """Sample i -> (frame row g, view index). The samples are the frames of `columns.sample_rows` (every frame
        but those whose chunk holds a recorded miss)."""
        rows = self._sample_rows
        if self._mode == "all":
            nv = len(self._views)
            return int(rows[i // nv]), self._views[i % nv]
        if self._mode == "full":
            return int(rows[i]), 0
        u = uniform(self.seed, int(self._epoch), i)
        for view, edge in zip(self._views, self._cum_probs, strict=True):
            if u < edge:
                return int(rows[i]), view
        return int(rows[i]), self._views[-1]

    # ------------------------------------------------------------------ samples
    def _draw_referral(self, sub: int, i: int) -> Referral | None:
        """Sample i's referral, or None: with probability fit.data.referral one of the sub-task's referrals, drawn
        among the look-alikes with probability fit.data.referral_lookalikes where it has any, else uniformly; a
        function of (seed, epoch, i) like every other draw."""
        choices = self._targets.referrals[sub] if self._targets is not None and sub >= 0 else []
        if not choices:
            return None
        rng = np.random.default_rng([self.seed, int(self._epoch), i, REFERRAL_STREAM])
        if rng.random() >= self._referral:
            return None
        if self._referral_lookalikes > 0:  # a draw of its own, so a share of 0 leaves the earlier draws as they were
            alike = [c for c in choices if c.lookalike]
            if alike and rng.random() < self._referral_lookalikes:
                choices = alike
        return choices[int(rng.integers(len(choices)))]

    def _repeat_lookalikes(self, times: int, root: Path) -> np.ndarray:
        """The sample rows with those of sub-tasks whose scene holds a look-alike (a referral stand-in of the named
        object's colour and another shape) repeated `times` times in all (fit.data.lookalike_repeat)."""
        targets, rows = self._targets, self._sample_rows
        hard = np.array([any(r.lookalike for r in refs) for refs in targets.referrals] if targets else [], bool)
        if not hard.any():
            raise ConfigError(
                f"{KEY}.lookalike_repeat={times} repeats the sub-tasks with a look-alike of a named object, and "
                f"{root}'s have none (stage=segment's objects need names, colours and shapes); allowed: 1"
            )
        extra = rows[hard[targets.sub_of[rows]]]
        return np.concatenate([rows, *([extra] * (times - 1))])

    def __len__(self) -> int:
        return len(self._sample_rows) * (len(self._views) if self._mode == "all" else 1)

    def __getitem__(self, i: int) -> dict[str, Any]:
        n = len(self)
        if not -n <= i < n:
            raise IndexError(f"sample {i} out of range for {n} samples")
        i = int(i) % n
        g, view = self.view_of(i)
        sample: dict[str, Any] = {}
        cols, targets = self.columns, self._targets
        # Shifts depend on (seed, epoch, sample) alone, like the view draw: resumable and the same in every worker.
        shift = self.cfg.shift_pad if self.train else 0
        rng = np.random.default_rng([self.seed, int(self._epoch), i]) if shift else None
        sub = int(targets.sub_of[g]) if targets is not None else -1
        augmenter = self._augmenter
        # A referral (fit.data.referral): on full views only, as the masked and crop views keep the target's objects.
        referral = self._draw_referral(sub, i) if self._referral > 0 and view == 0 else None
        # The objects the referral names that the sub-task does not: kept through the object augmentation as it is.
        kept = [] if referral is None else [o for o in referral.slots if o > 0 and o not in targets.objects[sub]]
        if augmenter is not None:
            target = targets.objects[sub][0] if targets is not None else 0
            seen = [(self._frames.frame(self._view_keys[c][0], g), self._instances[c][g] == target)
                    for c in self._instances] if target > 0 and augmenter.cfg.needs_masks else []
            augmenter.begin(np.random.default_rng([self.seed, int(self._epoch), i, AUGMENT_STREAM]), seen)
        crop = None  # the target alone, from the first camera that shows it (the object embedding's input)
        for cam in self._cameras:
            key = self._view_keys[cam][view] or self._view_keys[cam][0]
            pixels = self._frames.frame(key, g)
            # An augmented sample works on (H, W, 3) (OpenCV's layout) and converts back once at the end.
            hwc = augmenter is not None and bool(augmenter.active)
            if hwc:
                pixels = np.ascontiguousarray(pixels.transpose(1, 2, 0))
            focus = None
            if cam in self._instances:
                instances = self._instances[cam][g]
                if hwc:  # on the full frame, before a masked / crop view is cut from it; a referral's object is kept
                    lookalikes = [o for o in targets.lookalikes[sub] if o not in kept]
                    pixels = augmenter.objects(pixels, instances, [*targets.relevant[sub], *kept], lookalikes)
                if self.cfg.focus:
                    # The slots' masks, the referral's (when the set draws them) and, last, the robot's: every view and
                    # augmentation moves them alike.
                    # Without a referral drawn its slots are empty (id 0: no pixel), so the key's shape never varies.
                    referred = (referral.slots if referral is not None else (0, 0)) if self._referral else ()
                    focus = focus_masks(instances, (*targets.objects[sub], *referred, keys.ROBOT_INSTANCE))
                if focus is not None and crop is None:
                    crop = object_crop(pixels if not hwc else pixels.transpose(2, 0, 1), focus[0])
                pixels, focus = view_of_frame(pixels, instances, targets.relevant[sub], VIEWS[view], focus, hwc)
            if hwc:
                pixels, focus = augmenter.camera(pixels, focus)
                pixels = np.ascontiguousarray(pixels.transpose(2, 0, 1))
            arrays = random_shift([pixels] if focus is None else [pixels, focus], shift, rng)
            sample[keys.image_key(cam)] = torch.from_numpy(arrays[0])
            if focus is not None:
                k = len(targets.objects[sub])
                sample[keys.focus_mask_key(cam)] = torch.from_numpy(np.ascontiguousarray(arrays[1][:k]))
                if self._referral:
                    sample[keys.focus_referral_key(cam)] = torch.from_numpy(np.ascontiguousarray(arrays[1][k : 2 * k]))
                sample[keys.focus_robot_key(cam)] = torch.from_numpy(np.ascontiguousarray(arrays[1][-1:]))
        if targets is not None and targets.positions is not None:
            sample[keys.FOCUS_POSITIONS] = torch.from_numpy(targets.positions[g].copy())
        if targets is not None and self.cfg.focus:
            sample[keys.FOCUS_PRESENT] = torch.tensor([oid > 0 for oid in targets.objects[sub]])
            if self._instances:
                blank = np.zeros((3, OBJECT_CROP_SIDE, OBJECT_CROP_SIDE), np.uint8)
                sample[keys.FOCUS_OBJECT_CROP] = torch.from_numpy(crop if crop is not None else blank)
                sample[keys.FOCUS_OBJECT_CROP_VALID] = torch.tensor(crop is not None)
                sample[keys.FOCUS_OBJECT_NAME] = torch.tensor(targets.target_name[sub], dtype=torch.int64)
        if self._referral:
            sample[keys.FOCUS_REFERRAL_TASK] = referral.instruction if referral is not None else ""
        if self.train:  # where a warp, a shift or a cut view moved no frame (training only, like the augmentation)
            warped = augmenter is not None and "geometric" in augmenter.active
            sample[keys.FRAME_AS_RENDERED] = torch.tensor(view == 0 and not shift and not warped)
        c, k = int(cols.chunk_at[g]), self.cfg.chunk_size
        task = int(cols.task_index[g])
        sample[VIEW_INDEX] = torch.tensor(view, dtype=torch.int64)
        sample[keys.OBS_STATE] = torch.from_numpy(cols.state[g].copy())
        sample[keys.ACTION] = torch.from_numpy(cols.action[c : c + k].copy())
        sample[ACTION_IS_PAD] = torch.from_numpy(cols.pad[c : c + k].copy())
        sample[keys.TASK] = cols.task_names[task] if 0 <= task < len(cols.task_names) else ""
        sample[EPISODE_INDEX] = torch.tensor(int(cols.episode_of[g]), dtype=torch.int64)
        sample[FRAME_INDEX] = torch.tensor(int(cols.frame_index[g]), dtype=torch.int64)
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
    root: Path,
    repo_id: str,
    cfg: TrainingSetConfig,
    seed: int = 0,
    segments: Path | None = None,
    dataset_setting: str = "source",
) -> tuple[ChunkDataset, ChunkDataset | None]:
    """Split `root` episode-wise (augmented copies stay with their original) and build both sets over one
    opened dataset. Val is None where the split leaves it empty (1 episode, or val_fraction=0).
    segments: stage=segment's output for `root` (its sub-tasks, views and focus targets; see ChunkDataset).
    dataset_setting: the setting `root` came from, as errors name it (e.g. `fit.dataset`)."""
    validate_training_set(cfg)
    source = SourceDataset.open(Path(root), repo_id, dataset_setting)
    if segments is None:
        if source.num_episodes < 1:
            raise DatasetError(f"{dataset_setting}={source.root} has no episodes")
        train_eps, val_eps = split_episodes(source.num_episodes, cfg.val_fraction, seed, episode_groups(source))
    else:
        # The episodes segment wrote (all of them, unless it ran with debug=true); on a written triplets dataset,
        # its episodes made from those (augmented copies on their original's side of the split).
        have = sorted(_read_segment_output(Path(segments), source.root))
        if not have:
            raise DatasetError(f"{segments}: stage=segment's output for {source.root} has no episodes")
        source_of = _source_episodes(source.root)
        groups = None
        if source_of:
            have = sorted(e for e, s in source_of.items() if s in set(have))
            groups = [source_of[e] for e in have]
        train_i, val_i = split_episodes(len(have), cfg.val_fraction, seed, groups)
        train_eps, val_eps = [have[i] for i in train_i], [have[i] for i in val_i]
    opts = {"source": source, "segments": segments}
    train = ChunkDataset(root, repo_id, cfg, train_eps, seed=seed, train=True, **opts)
    val = ChunkDataset(root, repo_id, cfg, val_eps, seed=seed, train=False, **opts) if val_eps else None
    return train, val

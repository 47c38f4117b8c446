"""`stage=triplets`: full / masked / crop views per frame, object-aware instructions, seed captions.

Reads `DIR/segment` (sub-tasks, masks) and the frames of the dataset it points at, and writes a
LeRobotDataset v3 in which, for each configured camera `<cam>`,

    observation.images.<cam>          the full view (untouched)
    observation.images.<cam>_masked   only the sub-task's relevant objects kept, the rest `fill`
    observation.images.<cam>_crop     a square crop around the relevant objects, at the camera's size

sit beside the other cameras, state and action, which are copied unchanged. Every frame's `task` is
its sub-task's object-aware instruction; `instruction` keeps the episode's full instruction,
`subtask_index` the sub-task, `caption` the seed caption.

With `views_as_episodes`, `views_as_episodes/` inside the output holds a second dataset (and
`DIR/triplets_views_as_episodes` links to it) where each view is its own episode under the plain
camera key, so any LeRobot trainer (e.g. `lerobot-train`) gets triplet supervision without our code;
`view_index` says which view (0 full, 1 masked, 2 crop).

Appearance augmentation (`augment.ratio > 0`) adds episodes: copies of sampled episodes whose camera
frames had the relevant objects composited onto new backgrounds (or recoloured), with the same
instructions and action labels; `augmented` marks them.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from data import keys
from data.collect.writer import finalize, save_episode
from data.keys import VIEWS, view_key
from data.segment.layout import EpisodeSegments, read_episode_masks, read_segments, read_source
from data.triplets.augment import AugmentConfig, validate_augment_config
from data.triplets.captions import CaptionConfig, validate_caption_config
from data.triplets.index import write_index
from data.triplets.views import check_fill, crop_box, crop_view, masked_view

VIEWS_AS_EPISODES = "views_as_episodes"
INSTRUCTION = "instruction"
CAPTION = "caption"
VIEW_INDEX = "view_index"
AUGMENTED = "augmented"
# Per-frame columns of the source carried into the triplets dataset unchanged: training targets (the true positions,
# stage=fit's localisation supervision) and the expert's recorded miss frames (no chunk that holds one is sampled);
# never policy inputs.
CARRIED = {keys.GT_OBJECT_POSITIONS: np.float32, keys.EXPERT_MISS: np.int64}


@dataclass
class TripletsConfig:
    # Cameras that get _masked/_crop views; empty = every camera segment wrote masks for.
    cameras: list[str] = field(default_factory=list)
    fill: str = "black"  # black | mean | blur | noise
    crop_margin: float = 0.25  # fraction of the relevant set's box added on each side
    crop_min_side: int = 16  # pixels; a tiny or distant object still gets some context
    views_as_episodes: bool = True
    preview: bool = True
    # Whether `stage=all` writes this views dataset. Off by default: `stage=fit` derives the same masked / crop
    # views in memory from DIR/segment (data/training/sample_views.py), and writing them cost minutes of the main job's
    # budget; turn it on to train a stock LeRobot trainer on the triplets (`stage=triplets` always writes).
    write: bool = False
    repo_id: str = "local/tabletop_triplets"
    captions: CaptionConfig = field(default_factory=CaptionConfig)
    augment: AugmentConfig = field(default_factory=AugmentConfig)


def validate_triplets(cfg: TripletsConfig) -> None:
    check_fill(cfg.fill)
    validate_caption_config(cfg.captions)
    validate_augment_config(cfg.augment)
    if cfg.crop_margin < 0:
        raise ValueError(f"triplets.crop_margin={cfg.crop_margin} must be >= 0")
    if cfg.crop_min_side < 1:
        raise ValueError(f"triplets.crop_min_side={cfg.crop_min_side} must be >= 1")


@dataclass
class EpisodeViews:
    """All views of one episode: `images[key]` (T, H, W, 3) uint8 for every camera key of the output."""

    source_episode: int
    images: dict[str, np.ndarray]
    columns: dict[str, np.ndarray]  # state, action: (T, D)
    tasks: list[str]
    captions: list[str]
    subtask_index: np.ndarray  # (T,)
    instruction: str
    augmented: bool
    empty_crops: int  # frames whose relevant set was invisible: crop fell back to the last (or full) box


def _relevant(masks: np.ndarray, seg: EpisodeSegments) -> np.ndarray:
    """(T, H, W) bool: pixels of each frame's sub-task relevant set."""
    keep = np.zeros(masks.shape, dtype=bool)
    for sub in seg.subtasks:
        span = slice(sub.start, sub.end + 1)
        keep[span] = np.isin(masks[span], sub.relevant_ids)
    return keep


def _views_of_camera(frames: np.ndarray, keep: np.ndarray, cfg: TripletsConfig, rng) -> tuple[dict, int]:
    """frames (T, H, W, 3), keep (T, H, W) -> {"masked": (T,H,W,3), "crop": (T,H,W,3)}, empty-crop count."""
    h, w = frames.shape[1:3]
    masked = np.stack([masked_view(f, k, cfg.fill, rng) for f, k in zip(frames, keep, strict=True)])
    crops, last, empty = [], None, 0
    for frame, k in zip(frames, keep, strict=True):
        box = crop_box(k, cfg.crop_margin, cfg.crop_min_side)
        if box is None:
            # The relevant objects are out of view (occluded by the gripper, outside the wrist camera):
            # keep the last window, which is where they were; with none yet, the whole frame.
            empty += 1
            box = last if last is not None else (-(w - h) // 2, 0, w) if w >= h else (0, -(h - w) // 2, h)
        last = box
        crops.append(crop_view(frame, box, (h, w)))
    return {"masked": masked, "crop": np.stack(crops)}, empty


def episode_views(
    seg: EpisodeSegments,
    images: dict[str, np.ndarray],
    masks: dict[str, np.ndarray],
    columns: dict[str, np.ndarray],
    cameras: list[str],
    cfg: TripletsConfig,
    captions: list[str],
    rng: np.random.Generator,
    augmented: bool = False,
) -> EpisodeViews:
    """images: camera key -> (T, H, W, 3) full frames (every camera of the source); masks: camera -> (T, H, W)."""
    out = dict(images)
    empty = 0
    for cam in cameras:
        full = images[keys.image_key(cam)]
        if masks[cam].shape != full.shape[:3]:
            raise ValueError(
                f"episode {seg.episode_index}: masks for '{cam}' are {masks[cam].shape}, frames {full.shape[:3]}"
            )
        views, n_empty = _views_of_camera(full, _relevant(masks[cam], seg), cfg, rng)
        empty += n_empty
        out[view_key(cam, "masked")] = views["masked"]
        out[view_key(cam, "crop")] = views["crop"]
    labels = np.zeros(seg.length, dtype=np.int64)
    tasks = [""] * seg.length
    for sub in seg.subtasks:
        labels[sub.start : sub.end + 1] = sub.index
        tasks[sub.start : sub.end + 1] = [sub.instruction] * (sub.end - sub.start + 1)
    return EpisodeViews(seg.episode_index, out, columns, tasks, captions, labels, seg.instruction, augmented, empty)


def _features(source_features: dict, camera_keys: list[str], cameras: list[str], as_episodes: bool) -> dict:
    features = {}
    for key in CARRIED:
        if key in source_features:
            features[key] = {k: v for k, v in source_features[key].items() if k != "info"}
    for key in camera_keys:
        features[key] = {k: v for k, v in source_features[key].items() if k != "info"}
        features[key]["dtype"] = "video"
        if not as_episodes and key in {keys.image_key(c) for c in cameras}:
            cam = key.removeprefix(keys.OBS_IMAGES + ".")
            for view in ("masked", "crop"):
                features[view_key(cam, view)] = dict(features[key])
    for key in (keys.OBS_STATE, keys.ACTION):
        features[key] = {k: v for k, v in source_features[key].items() if k != "info"}
    features[keys.SUBTASK_INDEX] = {"dtype": "int64", "shape": (1,), "names": None}
    features[INSTRUCTION] = {"dtype": "string", "shape": (1,), "names": None}
    features[CAPTION] = {"dtype": "string", "shape": (1,), "names": None}
    features[AUGMENTED] = {"dtype": "int64", "shape": (1,), "names": None}
    if as_episodes:
        features[VIEW_INDEX] = {"dtype": "int64", "shape": (1,), "names": None}
    return features


def _write(dataset, ep: EpisodeViews, image_keys: dict[str, str], view_index: int | None) -> int:
    """Add one episode; image_keys maps output key -> key in ep.images. Returns frames written."""
    n = len(ep.tasks)
    for t in range(n):
        frame: dict[str, Any] = {out: ep.images[src][t] for out, src in image_keys.items()}
        frame[keys.OBS_STATE] = ep.columns[keys.OBS_STATE][t].astype(np.float32)
        frame[keys.ACTION] = ep.columns[keys.ACTION][t].astype(np.float32)
        for key, dtype in CARRIED.items():
            if key in ep.columns:  # a (1,) column reads back as a scalar per frame
                frame[key] = np.atleast_1d(np.asarray(ep.columns[key][t], dtype=dtype))
        frame[keys.SUBTASK_INDEX] = np.array([ep.subtask_index[t]], dtype=np.int64)
        frame[INSTRUCTION] = ep.instruction
        frame[CAPTION] = ep.captions[t]
        frame[AUGMENTED] = np.array([int(ep.augmented)], dtype=np.int64)
        if view_index is not None:
            frame[VIEW_INDEX] = np.array([view_index], dtype=np.int64)
        frame[keys.TASK] = ep.tasks[t]
        dataset.add_frame(frame)
    save_episode(dataset)
    return n


def build_triplets(out: Path, cfg: TripletsConfig, segment_root: Path, seed: int = 0, debug: bool = False) -> dict:
    """Write the triplet dataset at `out` (must not exist) from a completed `segment` output."""

    from data.collect.writer import create_dataset, quiet_encoders, remove_staging_images
    from data.segment.source import SourceDataset
    from data.triplets.augment import augment_episode_images, extra_frames, load_exemplars
    from data.triplets.captions import caption_episode

    validate_triplets(cfg)
    quiet_encoders()
    started = time.perf_counter()
    source = read_source(segment_root)
    segments = read_segments(segment_root)
    if debug:
        segments = segments[:2]
    source_ds = SourceDataset.open(Path(source["root"]), source["repo_id"])
    src = source_ds.dataset
    # Every camera of the source is carried over, except images that hold masks (dataset_key sources).
    camera_keys = [k for k in src.meta.camera_keys if k not in source.get("mask_keys", [])]
    masked_cams = list(cfg.cameras) or list(source["cameras"])
    unknown = [c for c in masked_cams if c not in source["cameras"]]
    if unknown:
        raise ValueError(f"triplets.cameras={masked_cams}: no segment masks for {unknown}; have {source['cameras']}")
    for key in (keys.OBS_STATE, keys.ACTION):
        if key not in src.meta.features:
            raise ValueError(f"source dataset {source['root']} has no '{key}'")

    ee_dims = list(source.get("ee_dims", [0, 1, 2]))
    rng = np.random.default_rng(seed)
    exemplars = (
        load_exemplars(cfg.augment.exemplar_dir, src.meta.shapes[camera_keys[0]][:2])
        if (cfg.augment.ratio > 0 and cfg.augment.exemplar_dir)
        else None
    )
    # ratio = augmented frames per original frame, realised as whole augmented episodes (a policy's action
    # chunks need temporally coherent episodes): each episode gets floor(ratio) copies, plus one more
    # with probability frac(ratio).
    copies = [extra_frames(cfg.augment.ratio, rng) for _ in segments]

    main = create_dataset(
        repo_id=cfg.repo_id,
        fps=src.fps,
        root=out,
        robot_type=src.meta.robot_type,
        features=_features(src.meta.features, camera_keys, masked_cams, as_episodes=False),
    )
    per_view = None
    if cfg.views_as_episodes:
        per_view = create_dataset(
            repo_id=f"{cfg.repo_id}_{VIEWS_AS_EPISODES}",
            fps=src.fps,
            root=out / VIEWS_AS_EPISODES,
            robot_type=src.meta.robot_type,
            features=_features(src.meta.features, camera_keys, masked_cams, as_episodes=True),
        )
    frames = episodes = empty_crops = 0
    previews: list[EpisodeViews] = []
    sources: list[tuple[int, bool]] = []  # per written episode: its segment episode, augmented
    for i, seg in enumerate(tqdm(segments, desc="triplets", unit="ep", dynamic_ncols=True)):
        if seg.length == 0:
            raise ValueError(f"episode {seg.episode_index}: length 0")
        images = {k: source_ds.frames(seg.episode_index, k) for k in camera_keys}
        columns = source_ds.columns(
            seg.episode_index, [keys.OBS_STATE, keys.ACTION, *(k for k in CARRIED if k in src.meta.features)]
        )
        positions = columns.get(keys.GT_OBJECT_POSITIONS)
        for key, values in columns.items():
            bad = np.flatnonzero(~np.isfinite(values.astype(np.float64)).reshape(len(values), -1).all(axis=1))
            if bad.size:
                raise ValueError(f"episode {seg.episode_index}, frame {int(bad[0])}: non-finite values in '{key}'")
        masks = read_episode_masks(segment_root, seg.episode_index)
        gripper = columns[keys.OBS_STATE][:, ee_dims].astype(np.float64)
        captions = caption_episode(seg, positions, gripper, masks, cfg.captions)
        variants = [(images, False)]
        for _ in range(copies[i]):
            variants.append(
                (augment_episode_images(images, masks, seg, masked_cams, rng, cfg.augment, exemplars), True)
            )
        for imgs, augmented in variants:
            ep = episode_views(seg, imgs, masks, columns, masked_cams, cfg, captions, rng, augmented)
            empty_crops += ep.empty_crops
            frames += _write(main, ep, {k: k for k in ep.images}, None)
            sources.append((seg.episode_index, augmented))
            episodes += 1
            if per_view is not None:
                for v, view in enumerate(VIEWS):
                    mapping = {k: k for k in camera_keys}
                    mapping.update({keys.image_key(c): view_key(c, view) for c in masked_cams})
                    _write(per_view, ep, mapping, v)
            if len(previews) < 2 and not augmented:
                previews.append(ep)
    finalize(main)
    remove_staging_images(out)
    write_index(out, segment_root, sources)
    if per_view is not None:
        finalize(per_view)
        remove_staging_images(out / VIEWS_AS_EPISODES)
    if cfg.preview and previews:
        from data.triplets.preview import save_triplet_preview

        save_triplet_preview(previews, masked_cams, out / "preview.png")
    seconds = time.perf_counter() - started
    summary = {
        "episodes": episodes,
        "frames": frames,
        "augmented_episodes": sum(copies),
        "empty_crop_frames": empty_crops,
        "cameras": masked_cams,
        "fill": cfg.fill,
        "seconds": seconds,
        "frames_per_second": frames / max(seconds, 1e-9),
    }
    print(
        f"[triplets] {episodes} episodes ({sum(copies)} augmented), {frames} frames x 3 views, "
        f"{empty_crops} frames with the relevant objects out of view, {summary['frames_per_second']:.1f} frames/s"
    )
    return summary

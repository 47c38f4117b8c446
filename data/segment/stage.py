"""`stage=segment`: sub-tasks, their objects and per-frame instance masks of a LeRobotDataset v3.

`segment_dataset(out, cfg, source_root)` reads the source (our collect output or any LeRobotDataset v3),
and writes the layout of data/segment/layout.py to `out`. Settings and the source's keys are checked before
any episode is processed; bad data inside an episode stops the stage with the episode, frame and key, or —
where the stage can go on (NaN in a column it does not use, a mask it does not trust) — is flagged in
flags.jsonl and counted in summary.json.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from data import keys
from data.segment import layout, quality, temporal
from data.segment.config import SegmentConfig, SegmentConfigError, validate_segment
from data.segment.masks_dataset_key import dataset_key_masks
from data.segment.masks_sam import PromptBook, SamSegmenter, load_prompts, prompts_from_masks
from data.segment.masks_sim import check_mask_shape, sim_masks
from data.segment.source import SourceDataset, camera_name, default_mask_key, object_names_from_ids

DEBUG_EPISODES = 2
_TABULAR = [keys.OBS_STATE, keys.ACTION, keys.SUBTASK_INDEX, keys.SUBTASK_OBJECTS, keys.GT_OBJECT_POSITIONS]


@dataclass
class Plan:
    """What the settings resolve to on this source."""

    temporal: str
    masks: str
    cameras: list[str]
    mask_keys: dict[str, str] = field(default_factory=dict)
    prompts: PromptBook | None = None
    segmenter: Any = None


def resolve_plan(cfg: SegmentConfig, source: SourceDataset) -> Plan:
    """Settings x source keys -> Plan, or a SegmentConfigError naming the setting or key."""
    visual = source.visual_keys()
    masks = source.mask_image_keys(list(cfg.mask_keys.values()))
    all_cameras = [camera_name(k) for k in visual if k not in masks]

    # temporal
    if cfg.temporal == "auto":
        temporal_source = "labels" if source.has(keys.SUBTASK_INDEX) else "heuristic"
    else:
        temporal_source = cfg.temporal
    if temporal_source == "labels":
        source.require(keys.SUBTASK_INDEX, "segment.temporal=labels (use heuristic or callable on data without labels)")
    if temporal_source == "heuristic":
        source.require(keys.OBS_STATE, "segment.temporal=heuristic (gripper and end-effector state)")
    segmenter = temporal.load_segmenter(cfg.segmenter) if temporal_source == "callable" else None

    # masks and cameras
    def mask_key_of(cam: str) -> str:
        return cfg.mask_keys.get(cam, default_mask_key(cam))

    for cam, key in cfg.mask_keys.items():
        if cam not in all_cameras:
            raise SegmentConfigError(f"segment.mask_keys.{cam}: '{cam}' is not a camera of the source; "
                                     f"cameras: {', '.join(all_cameras)}")
        source.require(key, f"segment.mask_keys.{cam}")
    backend = cfg.masks
    if backend == "auto":
        cams = list(cfg.cameras) or all_cameras
        if cams and all(source.has(keys.mask_key(c)) for c in cams):
            backend = "sim"
        elif any(source.has(mask_key_of(c)) for c in cams):
            backend = "dataset_key"
        else:
            backend = "sam"
    if cfg.cameras:
        cameras = list(cfg.cameras)
    elif backend == "dataset_key":
        cameras = [c for c in all_cameras if source.has(mask_key_of(c))]
    else:
        cameras = all_cameras
    if not cameras:
        raise SegmentConfigError(f"source {source.root} has no camera to segment (no observation.images.* key"
                                 + (" with a mask key; set segment.mask_keys" if backend == "dataset_key" else "")
                                 + ")")
    for cam in cameras:
        if cam not in all_cameras:
            raise SegmentConfigError(f"segment.cameras: '{cam}' has no key '{keys.image_key(cam)}' in the source; "
                                     f"cameras: {', '.join(all_cameras)}")
    mask_keys: dict[str, str] = {}
    prompts = None
    if backend == "sim":
        for cam in cameras:
            source.require(keys.mask_key(cam), "segment.masks=sim (ground truth from stage=collect)")
    elif backend == "dataset_key":
        for cam in cameras:
            key = mask_key_of(cam)
            if not source.has(key):
                raise SegmentConfigError(f"segment.mask_keys.{cam}: the source has no mask key '{key}' for camera "
                                         f"'{cam}'; image keys: {', '.join(visual)}")
            mask_keys[cam] = key
    elif backend == "sam":
        if cfg.sam.prompts:
            prompts = load_prompts(cfg.sam.prompts)
        else:
            for cam in cameras:
                if not (source.has(keys.mask_key(cam)) or source.has(mask_key_of(cam))):
                    raise SegmentConfigError(
                        f"segment.sam.prompts is required: camera '{cam}' has neither ground-truth masks "
                        f"'{keys.mask_key(cam)}' nor a mask key '{mask_key_of(cam)}' to take frame-0 boxes from")
    return Plan(temporal_source, backend, cameras, mask_keys, prompts, segmenter)


def _objects(source: SourceDataset, episode: int, frames: dict[str, np.ndarray], plan: Plan,
             cfg: SegmentConfig) -> list[dict[str, Any]]:
    """Object metadata: our sidecar's; else "object <id>" for ids known from positions, prompts or masks."""
    if episode in source.sidecar and source.sidecar[episode].get("objects"):
        return [dict(o) for o in source.sidecar[episode]["objects"]]
    ids: list[int] = []
    if keys.GT_OBJECT_POSITIONS in frames:
        pos = np.asarray(frames[keys.GT_OBJECT_POSITIONS])
        ids += [int(i) + 1 for i in np.flatnonzero(np.abs(pos).sum(axis=(0, 2)) > 0)]
    if plan.masks == "dataset_key":
        ids.append(cfg.mask_instance_id or 1)
    if plan.prompts is not None:
        ids += [p.instance_id for _, _, p in plan.prompts.entries]
    objects = object_names_from_ids(ids)
    names = plan.prompts.names() if plan.prompts is not None else {}
    for obj in objects:
        obj["name"] = names.get(obj["instance_id"], obj["name"])
    return objects


def _check_frames(episode: int, frames: dict[str, np.ndarray], plan: Plan) -> list[layout.QualityFlag]:
    flags: list[layout.QualityFlag] = []
    for key, reason in ((keys.OBS_STATE, "nan_state"), (keys.ACTION, "nan_action")):
        if key not in frames:
            continue
        values = np.asarray(frames[key], dtype=np.float64)
        bad = np.flatnonzero(np.isnan(values.reshape(len(values), -1)).any(axis=1))
        if len(bad) and key == keys.OBS_STATE and plan.temporal == "heuristic":
            raise ValueError(f"episode {episode}, frame {int(bad[0])}: NaN in '{key}' ({len(bad)} frames); the "
                             "gripper-event heuristic (segment.temporal=heuristic) needs it")
        flags += quality.nan_flags(episode, values, key, reason)
    return flags


def segment_dataset(out: Path, cfg: SegmentConfig, source_root: Path, repo_id: str = "local/tabletop",
                    seed: int = 0, debug: bool = False) -> dict[str, Any]:
    """Write DIR/segment to `out` (must not exist); returns the summary (also in summary.json)."""
    started = time.perf_counter()
    validate_segment(cfg)
    out = Path(out)
    if out.exists():
        raise FileExistsError(f"{out} exists; segment writes a new folder")
    source = SourceDataset.open(Path(source_root), repo_id)
    plan = resolve_plan(cfg, source)
    n_episodes = source.num_episodes
    if cfg.max_episodes is not None:
        n_episodes = min(n_episodes, cfg.max_episodes)
    if debug:
        n_episodes = min(n_episodes, DEBUG_EPISODES)
    sam = SamSegmenter(cfg.sam, seed) if plan.masks == "sam" else None
    gripper_line, rules = None, None
    if plan.temporal == "heuristic":
        # Which way each gripper closes and where, from every episode at once (one episode alone may never close).
        states = [source.columns(ep, [keys.OBS_STATE])[keys.OBS_STATE] for ep in range(n_episodes)]
        temporal.check_state_dims(cfg, states[0].shape[1] if states else 0)
        rules, gripper_line = temporal.resolve_grippers(cfg, states)
        print(f"[segment] {gripper_line}", flush=True)

    out.mkdir(parents=True)
    layout.write_source(out, {
        "root": str(Path(source_root).resolve()),
        "repo_id": repo_id,
        "cameras": plan.cameras,
        "image_keys": {cam: keys.image_key(cam) for cam in plan.cameras},
        "fps": source.fps,
        "episodes": list(range(n_episodes)),
        # Image keys of the source that hold masks, not camera frames (triplets does not carry them over).
        "mask_keys": sorted(source.mask_image_keys(list(cfg.mask_keys.values())) & set(source.visual_keys())),
        "ee_dims": list(cfg.ee_dims),
    })
    episodes: list[layout.EpisodeSegments] = []
    flags: list[layout.QualityFlag] = []
    frames_total = 0
    without_events = 0
    bar = tqdm(range(n_episodes), desc=f"segment ({plan.temporal}, {plan.masks})", unit="ep", dynamic_ncols=True)
    for ep in bar:
        start, stop = source.episode_range(ep)
        length = stop - start
        if length <= 0:
            raise ValueError(f"episode {ep} of source {source.root} has length 0; remove it from the dataset")
        frames = source.columns(ep, _TABULAR)
        flags += _check_frames(ep, frames, plan)
        objects = _objects(source, ep, frames, plan, cfg)
        subtasks = _temporal(source, ep, frames, objects, plan, cfg, rules)
        without_events += plan.temporal == "heuristic" and len(subtasks) == 1 and subtasks[0].kind == "move"
        masks, mask_flags = _masks(source, ep, length, subtasks, plan, cfg, sam)
        if plan.temporal == "heuristic" and any(s.target_id == 0 for s in subtasks):
            temporal.refine_targets_from_masks(subtasks, masks, objects)
        record = layout.EpisodeSegments(ep, length, source.episode_instruction(ep), subtasks, objects, plan.temporal)
        flags += mask_flags + quality.check_masks(record, masks, cfg.max_area_jump, cfg.min_area_for_jump)
        layout.write_episode_masks(out, ep, masks)
        episodes.append(record)
        frames_total += length
        bar.set_postfix(frames=frames_total, flagged=len({(f.episode_index, f.frame) for f in flags}), refresh=False)
    bar.close()
    flags.sort(key=lambda f: (f.episode_index, f.frame, f.camera, f.instance_id, f.reason))
    layout.write_segments(out, episodes)
    layout.write_flags(out, flags)
    seconds = time.perf_counter() - started
    summary = {
        "episodes": len(episodes),
        "frames": frames_total,
        "subtasks": sum(len(e.subtasks) for e in episodes),
        "temporal_source": plan.temporal,
        "gripper": gripper_line,
        # heuristic: episodes in which no gripper event was found (each is one sub-task with its own instruction)
        "episodes_without_gripper_events": int(without_events),
        "mask_backend": plan.masks,
        "cameras": plan.cameras,
        **quality.summarise(flags),
        "sam_encoder_calls": sam.encoder_calls if sam else 0,
        "sam": ({**dataclasses.asdict(cfg.sam), "encoder_calls_per_frame":
                 sam.encoder_calls / max(frames_total * len(plan.cameras), 1)} if sam else None),
        "seconds": seconds,
        "frames_per_second": frames_total / max(seconds, 1e-9),
        "source": str(Path(source_root).resolve()),
        "debug": debug,
    }
    layout.write_summary(out, summary)
    print(f"[segment] {summary['episodes']} episodes, {frames_total} frames, {summary['subtasks']} sub-tasks "
          f"({plan.temporal}), masks {plan.masks}; {summary['flagged_frames']} flagged frames "
          f"{summary['flagged_frames_by_reason']}; {summary['frames_per_second']:.1f} frames/s"
          + (f"; {summary['sam_encoder_calls']} SAM encoder calls" if sam else ""))
    if without_events:
        print(f"[segment] {without_events} of {len(episodes)} episodes have no gripper event ({gripper_line}; "
              "set segment.gripper_dim(s) / gripper_closed / gripper_threshold if that is wrong): each is one sub-task "
              "with the episode's own instruction", flush=True)
    return summary


def _temporal(source: SourceDataset, ep: int, frames: dict[str, np.ndarray], objects: list[dict[str, Any]],
              plan: Plan, cfg: SegmentConfig, rules: list | None = None) -> list[layout.Subtask]:
    if plan.temporal == "labels":
        return temporal.from_labels(ep, frames, objects, source.sidecar.get(ep))
    if plan.temporal == "heuristic":
        return temporal.from_heuristic(ep, frames, objects, cfg, instruction=source.episode_instruction(ep),
                                       rules=rules)
    with_images = dict(frames)
    for cam in plan.cameras:
        with_images[keys.image_key(cam)] = source.frames(ep, keys.image_key(cam))
    return temporal.from_callable(ep, with_images, objects, plan.segmenter, cfg.segmenter)


def _masks(source: SourceDataset, ep: int, length: int, subtasks: list[layout.Subtask], plan: Plan,
           cfg: SegmentConfig, sam: SamSegmenter | None) -> tuple[dict[str, np.ndarray], list[layout.QualityFlag]]:
    flags: list[layout.QualityFlag] = []
    if plan.masks == "sim":
        masks = sim_masks(source, ep, plan.cameras)
    elif plan.masks == "dataset_key":
        masks = dataset_key_masks(source, ep, plan.cameras, plan.mask_keys, cfg.mask_threshold,
                                  cfg.mask_instance_id, subtasks)
    else:
        assert sam is not None
        masks = {}
        for cam in plan.cameras:
            images = source.frames(ep, keys.image_key(cam))
            prompts = plan.prompts.get(ep, cam) if plan.prompts is not None else _frame0_prompts(source, ep, cam, cfg)
            run = sam.segment(images, prompts, ep, cam)
            masks[cam] = run.masks
            flags += run.flags
    for cam, m in masks.items():
        if len(m) != length:
            raise ValueError(f"episode {ep}, frame {min(len(m), length)}: {plan.masks} masks for camera '{cam}' "
                             f"have {len(m)} frames, the episode {length}")
    return masks, flags


def _frame0_prompts(source: SourceDataset, ep: int, cam: str, cfg: SegmentConfig):
    shape = source.image_shape(keys.image_key(cam))
    if source.has(keys.mask_key(cam)):
        key = keys.mask_key(cam)
        masks = check_mask_shape(source.columns(ep, [key])[key], shape, ep, key)
    else:
        from data.segment.masks_dataset_key import binary_to_ids

        key = cfg.mask_keys.get(cam, default_mask_key(cam))
        masks = check_mask_shape(binary_to_ids(source.frames(ep, key)[:1], cfg.mask_threshold,
                                               cfg.mask_instance_id or 1), shape, ep, key)
    return prompts_from_masks(masks)

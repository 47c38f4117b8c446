"""Settings of `stage=segment` (registered under `segment:` in the pipeline's Config).

`validate_segment(cfg)` checks what a type cannot (allowed names, ranges) before any work starts; checks
that need the source dataset (keys present, shapes) run in `data/segment/source.py`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from data.errors import ConfigError

TEMPORAL_SOURCES: tuple[str, ...] = ("auto", "labels", "heuristic", "callable")
MASK_BACKENDS: tuple[str, ...] = ("auto", "sim", "dataset_key", "sam")
SAM_MODEL_TYPES: tuple[str, ...] = ("vit_b", "vit_l", "vit_h", "tiny")
PROPAGATION_MODES: tuple[str, ...] = ("track", "flow", "translate")
GRIPPER_CLOSED: tuple[str, ...] = ("auto", "high", "low")


# A segment setting (or a source dataset that lacks what a setting needs) cannot be used; the message names it.
# The pipeline's one ConfigError under its old name, kept for the imports that predate data/errors.py.
SegmentConfigError = ConfigError


@dataclass
class SamConfig:
    # segment-anything model type: vit_b | vit_l | vit_h, or `tiny` (randomly initialised, small; for
    # tests and debug runs only: its masks are meaningless).
    model_type: str = "vit_b"
    # A segment-anything checkpoint file (the official .pth files load with torch.load(weights_only=True)).
    # Required for vit_*; optional for `tiny` (a state dict saved from a tiny model loads the same way).
    checkpoint: str | None = None
    # The image encoder (~14 s per 96x128 frame on our CPU with vit_b) runs on every `keyframe_stride`-th
    # frame (and on prompt frames); masks in between are propagated with OpenCV and re-prompted from the
    # propagated box at the next keyframe.
    keyframe_stride: int = 10
    # JSON prompt file: box/point prompts per episode, camera and object (schema in masks_sam.py). Without
    # one, boxes of the source's own masks (sim ground truth or a dataset_key mask) at frame 0 are used.
    prompts: str | None = None
    device: str = "cpu"
    # Between keyframes (data/segment/propagate.py): `track` shifts each mask rigidly by template matching
    # of its box (exact on plain-coloured rigid objects), `flow` warps it with dense Farneback flow (follows
    # deformation, smears untextured objects), `translate` shifts it by the median Farneback flow inside it.
    propagation: str = "track"
    # At a keyframe SAM's mask (best of its three by IoU with the propagated one) is kept only if that IoU
    # reaches this; otherwise the propagated mask is kept and the frame is flagged `sam_rejected`.
    min_iou: float = 0.1


@dataclass
class SegmentConfig:
    # Temporal segmentation: auto (labels if the dataset has them, else heuristic) | labels | heuristic
    # | callable (`segmenter` names a "module:function" taking frames and returning segments).
    temporal: str = "auto"
    segmenter: str | None = None
    # Instance masks: auto (sim ground truth if present, else dataset_key if mask keys exist, else sam)
    # | sim | dataset_key | sam.
    masks: str = "auto"
    # dataset_key: camera -> image key holding binary masks; default `observation.images.<cam>_mask`.
    mask_keys: dict[str, str] = field(default_factory=dict)
    # dataset_key: a pixel is foreground where its value (max over channels, 0..255) exceeds this; lossy
    # video codecs blur the 0/255 edges, hence the middle.
    mask_threshold: int = 127
    # dataset_key: instance id written for foreground pixels. 0 = the target of the sub-task running at
    # that frame (useful when the binary mask follows whatever object is being manipulated).
    mask_instance_id: int = 1
    # Cameras to segment; empty = every `observation.images.*` key of the source that is not a mask key
    # (a value of mask_keys, or a name ending in `_mask`); for dataset_key, those of them with a mask key.
    cameras: list[str] = field(default_factory=list)
    # Gripper-event heuristic: which `observation.state` dimension is the gripper, which way it closes and the value
    # between open and closed. `gripper_closed`: "high" (the value rises as it closes: our tabletop's closure, 0 open
    # .. 1 shut), "low" (it falls: a finger opening, or grippers where 1 means open), or "auto": from the data, on the
    # rule that a demonstration starts with its gripper open (the episodes' median first value is the open side).
    # `gripper_threshold`: None = from the data, halfway between the dimension's 5th and 95th percentiles over the
    # dataset (our tabletop: open it jitters up to ~0.08, holding a 4-5 cm object ~0.36-0.41, so ~0.2).
    gripper_dim: int = 3
    gripper_closed: str = "auto"
    gripper_threshold: float | None = None
    # Several arms: one gripper dimension per arm (empty: `gripper_dim` alone), e.g. [13, 6] for gym-aloha's right
    # and left grippers. Each arm's polarity and threshold are decided from its own values (where gripper_closed /
    # gripper_threshold are auto / null; set, they apply to every arm); the events of all arms cut the episode in
    # time order, and each sub-task's instruction names its arm: `arm_names` (one per dimension, "right arm"), else
    # "arm 1", "arm 2", ...
    gripper_dims: list[int] = field(default_factory=list)
    arm_names: list[str] = field(default_factory=list)
    # A close/open state must hold this many frames to count as an event (debounces sensor noise).
    min_event_frames: int = 2
    ee_dims: list[int] = field(default_factory=lambda: [0, 1, 2])
    # A sub-task boundary is the first end-effector speed minimum after the event (lift / retreat done):
    # the speed must first exceed `speed_high` x the episode's 90th-percentile speed, then drop below
    # `speed_low` x that; the boundary is the local minimum there. On our expert the lift->carry turn dips
    # to ~0.4-0.45 of cruise speed and noise within a motion to ~0.7, hence 0.55.
    speed_high: float = 0.7
    speed_low: float = 0.55
    # Quality checks: a relative mask-area change between consecutive frames above this is flagged.
    max_area_jump: float = 0.6
    # Masks smaller than this many pixels are too small for an area-jump ratio to mean anything.
    min_area_for_jump: int = 20
    # Only the first `max_episodes` episodes (None = all); `debug=True` caps it at 2.
    max_episodes: int | None = None
    sam: SamConfig = field(default_factory=SamConfig)


def validate_segment(cfg: SegmentConfig) -> None:
    """Raise SegmentConfigError naming the first setting that has a value segment cannot use."""

    def bad(name: str, value, allowed: str) -> SegmentConfigError:
        return SegmentConfigError(f"segment.{name}={value!r} is invalid; allowed: {allowed}")

    if cfg.temporal not in TEMPORAL_SOURCES:
        raise bad("temporal", cfg.temporal, ", ".join(TEMPORAL_SOURCES))
    if cfg.masks not in MASK_BACKENDS:
        raise bad("masks", cfg.masks, ", ".join(MASK_BACKENDS))
    if cfg.temporal == "callable" and (not cfg.segmenter or cfg.segmenter.count(":") != 1):
        raise bad("segmenter", cfg.segmenter, "'module:function' (needed by segment.temporal=callable)")
    if cfg.sam.model_type not in SAM_MODEL_TYPES:
        raise bad("sam.model_type", cfg.sam.model_type, ", ".join(SAM_MODEL_TYPES))
    if cfg.sam.propagation not in PROPAGATION_MODES:
        raise bad("sam.propagation", cfg.sam.propagation, ", ".join(PROPAGATION_MODES))
    if not (isinstance(cfg.sam.keyframe_stride, int) and cfg.sam.keyframe_stride >= 1):
        raise bad("sam.keyframe_stride", cfg.sam.keyframe_stride, "an integer >= 1")
    if not 0.0 <= cfg.sam.min_iou <= 1.0:
        raise bad("sam.min_iou", cfg.sam.min_iou, "a float in [0, 1]")
    if not (isinstance(cfg.max_area_jump, (int, float)) and math.isfinite(cfg.max_area_jump) and cfg.max_area_jump > 0):
        raise bad("max_area_jump", cfg.max_area_jump, "a float > 0")
    if cfg.gripper_closed not in GRIPPER_CLOSED:
        raise bad("gripper_closed", cfg.gripper_closed, ", ".join(GRIPPER_CLOSED))
    if cfg.gripper_threshold is not None and not math.isfinite(cfg.gripper_threshold):
        raise bad("gripper_threshold", cfg.gripper_threshold, "a finite float, or null (from the data)")
    if len(set(cfg.gripper_dims)) < len(cfg.gripper_dims) or any(d < 0 for d in cfg.gripper_dims):
        raise bad("gripper_dims", list(cfg.gripper_dims), "distinct observation.state dimensions, one per arm")
    if cfg.arm_names and len(cfg.arm_names) != len(cfg.gripper_dims):
        raise bad("arm_names", list(cfg.arm_names), f"one name per segment.gripper_dims entry "
                  f"({len(cfg.gripper_dims)}), or none")
    if cfg.min_event_frames < 1:
        raise bad("min_event_frames", cfg.min_event_frames, "an integer >= 1")
    if not 0 < cfg.speed_low < cfg.speed_high:
        raise bad("speed_low", cfg.speed_low, f"a float in (0, speed_high={cfg.speed_high})")
    if not 0 <= cfg.mask_threshold < 255:
        raise bad("mask_threshold", cfg.mask_threshold, "an integer in 0..254")
    if not 0 <= cfg.mask_instance_id <= 255:
        raise bad("mask_instance_id", cfg.mask_instance_id, "an integer in 0..255 (0 = the sub-task's target)")
    if len(cfg.ee_dims) == 0:
        raise bad("ee_dims", list(cfg.ee_dims), "a non-empty list of observation.state dimensions")
    if cfg.max_episodes is not None and cfg.max_episodes < 1:
        raise bad("max_episodes", cfg.max_episodes, "an integer >= 1 or None")

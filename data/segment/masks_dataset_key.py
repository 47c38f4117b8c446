"""`masks=dataset_key`: binary masks stored under an image key of the source dataset (video or image).

Mapping: a pixel is foreground where its value (max over channels) exceeds `segment.mask_threshold`
(lossy video blurs 0/255 edges); foreground becomes instance id `segment.mask_instance_id` (default 1, the
object named "object 1" on data without names), or with `mask_instance_id=0` the target id of the sub-task
running at that frame. One key per camera, so one object per camera; more objects need the `sam` backend.
"""

from __future__ import annotations

import numpy as np

from data import keys
from data.segment.layout import Subtask
from data.segment.masks_sim import check_mask_shape
from data.segment.source import SourceDataset


def binary_to_ids(frames: np.ndarray, threshold: int, instance_id: int | np.ndarray) -> np.ndarray:
    """frames: (T, H, W, C) or (T, H, W) uint8; instance_id: an int or (T,) ids -> (T, H, W) uint8."""
    values = frames.max(axis=-1) if frames.ndim == 4 else frames
    ids = np.broadcast_to(np.asarray(instance_id, dtype=np.uint8).reshape(-1, 1, 1), values.shape)
    return np.where(values > threshold, ids, 0).astype(np.uint8)


def dataset_key_masks(source: SourceDataset, episode: int, cameras: list[str], mask_keys: dict[str, str],
                      threshold: int, instance_id: int, subtasks: list[Subtask]) -> dict[str, np.ndarray]:
    """camera -> (T, H, W) uint8 instance ids."""
    out = {}
    for cam in cameras:
        key = mask_keys[cam]
        frames = source.frames(episode, key)
        if instance_id == 0:
            ids = np.zeros(len(frames), dtype=np.int64)
            for sub in subtasks:
                ids[sub.start:sub.end + 1] = sub.target_id or 1
        else:
            ids = np.int64(instance_id)
        masks = binary_to_ids(frames, threshold, ids)
        out[cam] = check_mask_shape(masks, source.image_shape(keys.image_key(cam)), episode, key)
    return out

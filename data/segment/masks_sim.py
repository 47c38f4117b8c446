"""`masks=sim`: the simulator's ground-truth instance masks (`ground_truth.masks.<cam>`, written by collect).

Instance ids are those of the episode's objects (id i is objects[i-1]); 0 is table and sky, ROBOT_INSTANCE (255) the
gripper (0 in datasets collected before it was marked).
Every instance is kept, distractors included: which ids a frame needs is the sub-task's `relevant_ids`.
"""

from __future__ import annotations

import numpy as np

from data import keys
from data.segment.source import SourceDataset


def check_mask_shape(masks: np.ndarray, shape: tuple[int, int], episode: int, key: str) -> np.ndarray:
    """(T, H, W) uint8 or a ValueError naming episode, frame and key."""
    if masks.ndim != 3 or tuple(masks.shape[1:]) != tuple(shape):
        raise ValueError(f"episode {episode}, frame 0: masks under key '{key}' have shape {tuple(masks.shape[1:])} "
                         f"per frame, expected {tuple(shape)} (the camera's H, W)")
    if masks.size and (masks.min() < 0 or masks.max() > 255):
        frame = int(np.flatnonzero(((masks < 0) | (masks > 255)).reshape(len(masks), -1).any(axis=1))[0])
        raise ValueError(f"episode {episode}, frame {frame}: masks under key '{key}' hold ids outside 0..255")
    return masks.astype(np.uint8, copy=False)


def sim_masks(source: SourceDataset, episode: int, cameras: list[str]) -> dict[str, np.ndarray]:
    """camera -> (T, H, W) uint8 instance ids."""
    out = {}
    for cam in cameras:
        key = keys.mask_key(cam)
        masks = source.columns(episode, [key])[key]
        out[cam] = check_mask_shape(masks, source.image_shape(keys.image_key(cam)), episode, key)
    return out

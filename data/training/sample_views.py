"""Per-sample image work of the training set: triplet views from instance masks, focus masks, random shift.

The training set keeps one decoded full frame and one instance-id mask per camera and frame in RAM and derives the
rest per sample, so no views dataset has to be written to train on triplets (issue 17: the `triplets` stage wrote
42-81 frames/s; these functions run at thousands of frames/s):

    masked   pixels outside the sub-task's relevant set replaced by the fill (data.triplets.views.masked_view)
    crop     a square window around the relevant set, at the camera's size (data.triplets.views.crop_box /
             crop_view); its focus masks are cut and resized the same way, so they stay registered with the pixels
    focus    (K, H, W) {0, 1}: slot k's object (target, related) in this frame, the localisation targets
    shift    DrQ's random shift (Yarats et al. 2021): pad by `pad` pixels (edges replicated), crop back at a random
             offset; the same offset for a camera's image and its focus masks, drawn per camera and sample
"""

from __future__ import annotations

import cv2
import numpy as np

from data.triplets.views import crop_box, crop_view, masked_view

# Fraction of the relevant set's box added on each side of a crop, and its smallest side (triplets' defaults).
CROP_MARGIN = 0.25
CROP_MIN_SIDE = 16
MAX_SHIFT_FRACTION = 0.25  # a shift larger than a quarter of the image would move objects out of it


def check_shift_pad(pad: int, image_hw: tuple[int, int] | None = None, name: str = "shift_pad") -> None:
    """A shift pad is an integer in 0..min(H, W)/4 (0 = no shift)."""
    limit = None if image_hw is None else int(min(image_hw) * MAX_SHIFT_FRACTION)
    if not isinstance(pad, int) or isinstance(pad, bool) or pad < 0 or (limit is not None and pad > limit):
        allowed = "an integer >= 0" if limit is None else f"an integer in 0..{limit} (a quarter of the image side)"
        raise ValueError(f"{name}={pad!r} is out of range; allowed: {allowed}")


def focus_masks(instances: np.ndarray, ids: tuple[int, ...]) -> np.ndarray:
    """instances (H, W) uint8 ids, ids: one instance id per slot (0 = empty slot) -> (K, H, W) uint8 {0, 1}."""
    return np.stack([(instances == i) & (i > 0) for i in ids]).astype(np.uint8)


def view_of_frame(
    frame: np.ndarray,
    instances: np.ndarray,
    relevant_ids: list[int],
    view: str,
    focus: np.ndarray | None,
    channels_last: bool = False,
) -> tuple[np.ndarray, np.ndarray | None]:
    """One camera's (3, H, W) uint8 frame ((H, W, 3) with `channels_last`, returned so too) as `view` ("full" |
    "masked" | "crop"), and its focus masks to match.

    A crop whose relevant set is not in view (occluded, outside the wrist camera) falls back to the full frame: a
    sample knows no neighbouring frames to borrow a window from, as stage=triplets does.
    """
    if view == "full":
        return frame, focus
    keep = np.isin(instances, relevant_ids)
    hwc = frame if channels_last else frame.transpose(1, 2, 0)

    def out_layout(image: np.ndarray) -> np.ndarray:
        return image if channels_last else np.ascontiguousarray(image.transpose(2, 0, 1))

    if view == "masked":
        return out_layout(masked_view(hwc, keep)), focus
    if view != "crop":
        raise ValueError(f"view={view!r} is unknown; allowed: full, masked, crop")
    box = crop_box(keep, CROP_MARGIN, CROP_MIN_SIDE)
    if box is None:
        return frame, focus
    h, w = hwc.shape[:2]
    out = out_layout(crop_view(hwc, box, (h, w)))
    if focus is not None:
        focus = np.stack([_crop_mask(m, box, (h, w)) for m in focus])
    return out, focus


def _crop_mask(mask: np.ndarray, box: tuple[int, int, int], out_hw: tuple[int, int]) -> np.ndarray:
    top, left, side = box
    h, w = mask.shape
    window = np.zeros((side, side), dtype=np.uint8)
    src_t, src_l, src_b, src_r = max(top, 0), max(left, 0), min(top + side, h), min(left + side, w)
    if src_b > src_t and src_r > src_l:
        window[src_t - top : src_b - top, src_l - left : src_r - left] = mask[src_t:src_b, src_l:src_r]
    return cv2.resize(window, (out_hw[1], out_hw[0]), interpolation=cv2.INTER_NEAREST)


OBJECT_CROP_SIDE = 32  # pixels of the object crop the object embedding sees
OBJECT_CROP_MIN_SIDE = 8


def object_crop(frame: np.ndarray, mask: np.ndarray, side: int = OBJECT_CROP_SIDE) -> np.ndarray | None:
    """(3, H, W) frame, (H, W) mask of one object -> (3, side, side) uint8 crop around it, or None if not in view."""
    box = crop_box(mask.astype(bool), CROP_MARGIN, OBJECT_CROP_MIN_SIDE)
    if box is None:
        return None
    return np.ascontiguousarray(crop_view(frame.transpose(1, 2, 0), box, (side, side)).transpose(2, 0, 1))


def random_shift(arrays: list[np.ndarray], pad: int, rng: np.random.Generator) -> list[np.ndarray]:
    """Shift every (C, H, W) array by one random offset in [-pad, pad]^2 (edge pixels replicated into the gap).

    Content moves by at most `pad` pixels along each axis; pad=0 returns the arrays unchanged.
    """
    if pad == 0:
        return arrays
    dy, dx = (int(v) for v in rng.integers(0, 2 * pad + 1, size=2))
    out = []
    for a in arrays:
        h, w = a.shape[-2:]
        padded = np.pad(a, ((0, 0), (pad, pad), (pad, pad)), mode="edge")
        out.append(np.ascontiguousarray(padded[:, dy : dy + h, dx : dx + w]))
    return out


__all__ = ["check_shift_pad", "focus_masks", "object_crop", "random_shift", "view_of_frame"]

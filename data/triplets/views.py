"""The masked and crop views of a frame (paper 002 §3.1): same pixels, less background.

masked: pixels outside the task-relevant set replaced by a fill, the rest untouched.
crop:   a square window around the relevant set (plus a margin), resized to the camera's resolution.
"""

from __future__ import annotations

import cv2
import numpy as np

FILLS = ("black", "mean", "blur", "noise")


def check_fill(fill: str) -> None:
    if fill not in FILLS:
        raise ValueError(f"triplets.fill='{fill}' is not a fill; allowed: {', '.join(FILLS)}")


def masked_view(image: np.ndarray, keep: np.ndarray, fill: str = "black", rng: np.random.Generator | None = None):
    """image: (H, W, 3) uint8, keep: (H, W) bool -> (H, W, 3) uint8 with `~keep` replaced by `fill`.

    black: zeros. mean: the frame's mean colour (keeps global brightness statistics close to the full
    view). blur: a heavy Gaussian blur of the frame (context survives as colour blobs, no object edges).
    noise: uniform RGB noise from `rng`.
    """
    check_fill(fill)
    if keep.shape != image.shape[:2]:
        raise ValueError(f"mask shape {keep.shape} does not match image shape {image.shape[:2]}")
    if fill == "black":
        background = np.zeros_like(image)
    elif fill == "mean":
        background = np.broadcast_to(image.reshape(-1, 3).mean(0).round().astype(np.uint8), image.shape)
    elif fill == "blur":
        sigma = max(image.shape[:2]) / 16
        background = cv2.GaussianBlur(image, (0, 0), sigmaX=sigma, sigmaY=sigma)
    else:
        rng = rng if rng is not None else np.random.default_rng(0)
        background = rng.integers(0, 256, image.shape, dtype=np.uint8)
    return np.where(keep[..., None], image, background)


def crop_box(keep: np.ndarray, margin: float = 0.25, min_side: int = 16) -> tuple[int, int, int] | None:
    """Square window (top, left, side) in pixels around `keep`'s bounding box, or None if `keep` is empty.

    The side is the box's longer edge times (1 + 2·margin), at least `min_side`. The window may extend
    past the image (e.g. an object filling the wrist camera); `crop_view` pads there, so the object's
    bounding box always lies inside the window.
    """
    rows = np.flatnonzero(keep.any(axis=1))
    if rows.size == 0:
        return None
    cols = np.flatnonzero(keep.any(axis=0))
    top, bottom, left, right = rows[0], rows[-1] + 1, cols[0], cols[-1] + 1
    side = int(np.ceil(max(bottom - top, right - left) * (1 + 2 * margin)))
    side = max(side, min_side)
    centre_r, centre_c = (top + bottom) / 2, (left + right) / 2
    return int(np.floor(centre_r - side / 2)), int(np.floor(centre_c - side / 2)), side


def crop_view(image: np.ndarray, box: tuple[int, int, int], out_hw: tuple[int, int]) -> np.ndarray:
    """Cut the square `box` (top, left, side) out of `image` (zero padding outside it), resize to out_hw."""
    top, left, side = box
    h, w = image.shape[:2]
    window = np.zeros((side, side, 3), dtype=image.dtype)
    src_t, src_l = max(top, 0), max(left, 0)
    src_b, src_r = min(top + side, h), min(left + side, w)
    if src_b > src_t and src_r > src_l:
        window[src_t - top : src_b - top, src_l - left : src_r - left] = image[src_t:src_b, src_l:src_r]
    # INTER_AREA when shrinking avoids aliasing; linear when enlarging a small object.
    interp = cv2.INTER_AREA if side > max(out_hw) else cv2.INTER_LINEAR
    # Square window stretched to the camera's aspect ratio, as the issue specifies: every view of a
    # camera then has the camera's resolution and goes through the same backbone unchanged.
    return cv2.resize(window, (out_hw[1], out_hw[0]), interpolation=interp)

"""Carry instance masks from one frame to the next with OpenCV optical flow (between SAM keyframes).

`track` (default): box tracking. The mask's bounding box plus a margin is a template, matched
(normalised cross-correlation) within `search` pixels in the next frame; the mask moves rigidly by the best
offset. Exact for rigid motion of the plain-coloured objects of our tabletop, whose interiors give optical
flow nothing to hold on to. `flow`: dense Farneback flow computed backwards (next -> previous frame), so
every pixel of the next frame looks up where it came from and the warped mask has no holes; follows
deformation and scale on textured objects, smears plain ones. `translate`: rigid shift by the median forward
Farneback flow over the mask (lags on plain objects, whose interior flow is ~0).
"""

from __future__ import annotations

import cv2
import numpy as np

# Farneback: pyramid scale, levels, window, iterations, poly_n, poly_sigma, flags. A 15 px window and
# 3 levels follow ~10 px of motion per frame at our 96x128 resolution.
_FARNEBACK = (0.5, 3, 15, 3, 5, 1.2, 0)


def to_gray(image: np.ndarray) -> np.ndarray:
    """(H, W, 3) or (H, W) uint8 -> (H, W) uint8."""
    return cv2.cvtColor(image, cv2.COLOR_RGB2GRAY) if image.ndim == 3 else image


def propagate(prev_image: np.ndarray, next_image: np.ndarray, masks: dict[int, np.ndarray],
              mode: str = "flow") -> dict[int, np.ndarray]:
    """masks: instance id -> (H, W) bool in `prev_image`; returns the same ids in `next_image`."""
    if not masks:
        return {}
    prev_gray, next_gray = to_gray(prev_image), to_gray(next_image)
    h, w = prev_gray.shape
    if mode == "flow":
        back = cv2.calcOpticalFlowFarneback(next_gray, prev_gray, None, *_FARNEBACK)
        grid_x, grid_y = np.meshgrid(np.arange(w, dtype=np.float32), np.arange(h, dtype=np.float32))
        map_x, map_y = grid_x + back[..., 0], grid_y + back[..., 1]
        return {i: cv2.remap(m.astype(np.uint8), map_x, map_y, cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT,
                             borderValue=0).astype(bool) for i, m in masks.items()}
    if mode == "translate":
        forward = cv2.calcOpticalFlowFarneback(prev_gray, next_gray, None, *_FARNEBACK)
        out = {}
        for i, m in masks.items():
            if not m.any():
                out[i] = m.copy()
                continue
            dx, dy = np.median(forward[m], axis=0)
            shift = np.float32([[1, 0, dx], [0, 1, dy]])
            out[i] = cv2.warpAffine(m.astype(np.uint8), shift, (w, h), flags=cv2.INTER_NEAREST,
                                    borderMode=cv2.BORDER_CONSTANT, borderValue=0).astype(bool)
        return out
    if mode == "track":
        return {i: _track(prev_gray, next_gray, m) for i, m in masks.items()}
    raise ValueError(f"propagation mode {mode!r} is unknown; allowed: track, flow, translate")


def _track(prev_gray: np.ndarray, next_gray: np.ndarray, mask: np.ndarray, margin: int = 4,
           search: int = 12) -> np.ndarray:
    box = box_of(mask)
    if box is None:
        return mask.copy()
    h, w = mask.shape
    x0, y0, x1, y1 = (int(v) for v in box)
    tx0, ty0, tx1, ty1 = max(x0 - margin, 0), max(y0 - margin, 0), min(x1 + margin, w), min(y1 + margin, h)
    sx0, sy0 = max(tx0 - search, 0), max(ty0 - search, 0)
    sx1, sy1 = min(tx1 + search, w), min(ty1 + search, h)
    template = prev_gray[ty0:ty1, tx0:tx1]
    region = next_gray[sy0:sy1, sx0:sx1]
    if template.size == 0 or template.std() < 1e-3:  # nothing to match against: keep the mask in place
        return mask.copy()
    score = cv2.matchTemplate(region, template, cv2.TM_CCOEFF_NORMED)
    _, _, _, (bx, by) = cv2.minMaxLoc(score)
    dx, dy = sx0 + bx - tx0, sy0 + by - ty0
    shift = np.float32([[1, 0, dx], [0, 1, dy]])
    return cv2.warpAffine(mask.astype(np.uint8), shift, (w, h), flags=cv2.INTER_NEAREST,
                          borderMode=cv2.BORDER_CONSTANT, borderValue=0).astype(bool)


def box_of(mask: np.ndarray) -> np.ndarray | None:
    """(4,) float [x0, y0, x1, y1] (pixel edges, SAM's box convention) of a (H, W) bool mask; None if empty."""
    ys, xs = np.nonzero(mask)
    if len(xs) == 0:
        return None
    return np.array([xs.min(), ys.min(), xs.max() + 1, ys.max() + 1], dtype=np.float32)


def box_mask(box, shape: tuple[int, int]) -> np.ndarray:
    """(H, W) bool filled rectangle of a box [x0, y0, x1, y1]."""
    out = np.zeros(shape, dtype=bool)
    x0, y0, x1, y1 = (int(round(v)) for v in box)
    out[max(y0, 0):max(y1, 0), max(x0, 0):max(x1, 0)] = True
    return out


def iou(a: np.ndarray, b: np.ndarray) -> float:
    union = np.logical_or(a, b).sum()
    return float(np.logical_and(a, b).sum() / union) if union else 0.0

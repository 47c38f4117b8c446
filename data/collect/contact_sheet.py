"""A PNG contact sheet of an episode: per camera a row of frames and a row with instance masks overlaid."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from data import keys

# Distinct overlay colours (RGB) for instance ids 1, 2, ...; id 0 (no object) stays untinted.
_PALETTE = np.array(
    [
        [230, 25, 75],
        [60, 180, 75],
        [255, 225, 25],
        [0, 130, 200],
        [245, 130, 48],
        [145, 30, 180],
        [70, 240, 240],
        [240, 50, 230],
        [210, 245, 60],
        [250, 190, 212],
        [0, 128, 128],
        [220, 190, 255],
        [170, 110, 40],
        [255, 250, 200],
        [128, 0, 0],
        [170, 255, 195],
    ],
    dtype=np.uint8,
)


def overlay_mask(image: np.ndarray, mask: np.ndarray, alpha: float = 0.55) -> np.ndarray:
    """image: (H, W, 3) uint8, mask: (H, W) instance ids -> tinted copy with instance outlines."""
    out = image.astype(np.float32)
    for instance in np.unique(mask):
        if instance == 0:
            continue
        if instance == keys.ROBOT_INSTANCE:  # the gripper: outlined, not tinted
            continue
        colour = _PALETTE[(int(instance) - 1) % len(_PALETTE)].astype(np.float32)
        where = mask == instance
        out[where] = (1 - alpha) * out[where] + alpha * colour
    out = out.astype(np.uint8)
    edges = cv2.morphologyEx(mask, cv2.MORPH_GRADIENT, np.ones((3, 3), np.uint8)) > 0
    out[edges] = 255
    return out


def label_tile(tile: np.ndarray, text: str) -> np.ndarray:
    bar = np.full((14, tile.shape[1], 3), 32, dtype=np.uint8)
    cv2.putText(bar, text, (3, 10), cv2.FONT_HERSHEY_SIMPLEX, 0.33, (255, 255, 255), 1, cv2.LINE_AA)
    return np.concatenate([bar, tile], axis=0)


def miss_times(record) -> list[int]:
    """The frames that tell a recorded miss (collect.retry): the descent beside the object, the close on nothing, the
    reopened jaws, the second close and the last frame; [] for an episode without one."""
    miss = record.frames.get(keys.EXPERT_MISS)
    if miss is None or not miss.any():
        return []
    first, last = (int(t) for t in np.flatnonzero(miss[:, 0])[[0, -1]])
    shut = record.frames[keys.ACTION][:, 3] > 0.5
    reopened = last + 1 + int(np.argmax(~shut[last + 1 :]))
    closed = reopened + int(np.argmax(shut[reopened:]))
    return sorted({first, last, reopened, closed, record.length - 1})


def save_contact_sheet(record, path: Path, cameras: list[str], n_frames: int = 5, scale: int = 2,
                       times: list[int] | None = None) -> Path:
    """Write `path` (PNG) for an `EpisodeRecord`: for each camera, `n_frames` evenly spaced frames (or `times`)."""
    length = record.length
    if times is None:
        times = np.linspace(0, length - 1, num=min(n_frames, length)).round().astype(int)
    subtasks = record.frames[keys.SUBTASK_INDEX][:, 0]
    rows = []
    for cam in cameras:
        plain, tinted = [], []
        for t in times:
            image = record.frames[keys.image_key(cam)][t]
            mask = record.frames[keys.mask_key(cam)][t]
            big = cv2.resize(image, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
            big_mask = cv2.resize(mask, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
            plain.append(label_tile(big, f"{cam} t={t} sub-task {subtasks[t]}"))
            tinted.append(label_tile(overlay_mask(big, big_mask), f"{cam} masks"))
        rows += [np.concatenate(plain, axis=1), np.concatenate(tinted, axis=1)]
    sheet = np.concatenate(rows, axis=0)
    title = np.full((18, sheet.shape[1], 3), 0, dtype=np.uint8)
    cv2.putText(
        title, record.instruction, (4, 13), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (255, 255, 255), 1, cv2.LINE_AA
    )
    sheet = np.concatenate([title, sheet], axis=0)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(path), cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR)):
        raise OSError(f"could not write the contact sheet to {path}")
    return path

"""Quality checks of instance masks: frames the next stage should not trust are flagged, never hidden.

Checked per frame, camera and object of the running sub-task's `relevant_ids` (distractors do not matter):
- `empty_mask`: the object has no pixel in this camera (and did not just leave through the border);
- `area_jump`: |area_t - area_{t-1}| / area_{t-1} > max_area_jump, both non-empty and the previous at least
  `min_area_for_jump` pixels (tiny masks jump by a pixel or two);
- `left_frame`: the mask touched the image border in the previous frame and now shrank by more than 10 %
  or vanished (the object is leaving the view, so what is left of it is partial).
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from data.segment.layout import EpisodeSegments, QualityFlag

REASONS: tuple[str, ...] = ("empty_mask", "area_jump", "left_frame", "sam_rejected", "nan_state", "nan_action")
LEAVING_SHRINK = 0.9


def _touches_border(mask: np.ndarray) -> bool:
    return bool(mask[0].any() or mask[-1].any() or mask[:, 0].any() or mask[:, -1].any())


def check_masks(episode: EpisodeSegments, masks: dict[str, np.ndarray], max_area_jump: float,
                min_area_for_jump: int = 20) -> list[QualityFlag]:
    """masks: camera -> (T, H, W) uint8 instance ids."""
    flags: list[QualityFlag] = []
    ep = episode.episode_index
    for sub in episode.subtasks:
        for cam, cam_masks in masks.items():
            for inst in sub.relevant_ids:
                prev_area, prev_border = None, False
                if sub.start > 0:  # continuity across a sub-task boundary
                    prev = cam_masks[sub.start - 1] == inst
                    prev_area, prev_border = int(prev.sum()), _touches_border(prev)
                for t in range(sub.start, sub.end + 1):
                    mask = cam_masks[t] == inst
                    area = int(mask.sum())
                    leaving = prev_border and prev_area and area < LEAVING_SHRINK * prev_area
                    if leaving:
                        flags.append(QualityFlag(ep, t, cam, inst, "left_frame",
                                                 f"touched the border at frame {t - 1}; area {prev_area} -> {area}"))
                    elif area == 0:
                        flags.append(QualityFlag(ep, t, cam, inst, "empty_mask",
                                                 f"no pixel of instance {inst} for sub-task {sub.index} "
                                                 f"'{sub.instruction}'"))
                    if area and prev_area and prev_area >= min_area_for_jump:
                        change = abs(area - prev_area) / prev_area
                        if change > max_area_jump:
                            detail = f"area {prev_area} -> {area} ({change:.0%} > {max_area_jump:.0%})"
                            flags.append(QualityFlag(ep, t, cam, inst, "area_jump", detail))
                    prev_area, prev_border = area, _touches_border(mask)
    return flags


def nan_flags(episode: int, values: np.ndarray, key: str, reason: str) -> list[QualityFlag]:
    """One flag per frame with a NaN in `values` (T, D)."""
    bad = np.flatnonzero(np.isnan(values.reshape(len(values), -1)).any(axis=1))
    return [QualityFlag(episode, int(t), "", 0, reason, f"NaN in '{key}'") for t in bad]


def summarise(flags: list[QualityFlag]) -> dict[str, object]:
    """Flagged frames overall and by reason; a frame counts once per reason however many cameras/objects."""
    frames = {(f.episode_index, f.frame) for f in flags}
    by_reason: Counter[str] = Counter()
    for reason in sorted({f.reason for f in flags}):
        by_reason[reason] = len({(f.episode_index, f.frame) for f in flags if f.reason == reason})
    return {
        "flagged_frames": len(frames),
        "flagged_frames_by_reason": dict(by_reason),
        "flags": len(flags),
        "flags_by_reason": dict(Counter(f.reason for f in flags)),
    }

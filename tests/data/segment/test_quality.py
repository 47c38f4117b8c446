"""Quality flags fire on constructed bad masks, and summary.json counts them."""

import numpy as np

from data.segment.layout import EpisodeSegments, Subtask
from data.segment.quality import check_masks, summarise


def _episode(length=10):
    sub = Subtask(
        index=0, kind="grasp", instruction="grasp object 1", start=0, end=length - 1, target_id=1, relevant_ids=[1]
    )
    return EpisodeSegments(0, length, "grasp object 1", [sub], [{"instance_id": 1, "name": "object 1"}], "callable")


def test_flags_fire_and_are_counted():
    masks = np.zeros((10, 32, 32), np.uint8)
    for t in range(10):
        masks[t, 10:20, 10:20] = 1  # 100 px, steady
    masks[3] = 0  # empty
    masks[5, 10:20, 10:30] = 1  # 200 px: +100 % area jump
    masks[6:, :] = 0  # leaving through the right border: touches at 6, then shrinks at 7, gone at 8
    masks[6, 10:20, 22:32] = 1
    masks[7, 10:20, 28:32] = 1
    masks[9, 5:6, 5:6] = 2  # another object: irrelevant to the sub-task, never flagged
    flags = check_masks(_episode(), {"top": masks}, max_area_jump=0.6)
    by = {(f.frame, f.reason) for f in flags}
    assert (3, "empty_mask") in by
    assert (5, "area_jump") in by
    assert (7, "left_frame") in by and (8, "left_frame") in by
    assert (8, "empty_mask") not in by and (9, "empty_mask") in by
    assert all(f.instance_id == 1 and f.camera == "top" for f in flags)
    summary = summarise(flags)
    assert summary["flagged_frames_by_reason"]["left_frame"] == 2
    assert summary["flagged_frames"] == len({f.frame for f in flags})
    assert sum(summary["flags_by_reason"].values()) == len(flags)


def test_clean_masks_pass():
    masks = np.zeros((10, 32, 32), np.uint8)
    masks[:, 10:20, 10:20] = 1
    assert check_masks(_episode(), {"top": masks}, max_area_jump=0.6) == []

"""Mask backends sim and dataset_key, and the layout they write."""

import numpy as np

from data import keys
from data.segment import SegmentConfig, segment_dataset
from data.segment.layout import read_episode_masks, read_source
from data.segment.source import SourceDataset


def test_sim_masks_equal_ground_truth(tabletop, tmp_path):
    root = tabletop("pick_place")
    summary = segment_dataset(tmp_path / "seg", SegmentConfig(masks="sim"), root)
    source = SourceDataset.open(root, "local/tabletop")
    assert read_source(tmp_path / "seg")["cameras"] == ["top", "wrist"]
    assert summary["frames"] == source.dataset.meta.total_frames
    print(f"sim masks: {summary['frames_per_second']:.1f} frames/s")
    for ep in range(source.num_episodes):
        masks = read_episode_masks(tmp_path / "seg", ep)
        for cam in ("top", "wrist"):
            truth = source.columns(ep, [keys.mask_key(cam)])[keys.mask_key(cam)]
            assert masks[cam].dtype == np.uint8
            np.testing.assert_array_equal(masks[cam], truth)


def test_dataset_key_masks_without_labels(external, tmp_path):
    root, truth = external
    cfg = SegmentConfig(masks="dataset_key")  # cameras: those with an `<image key>_mask`
    summary = segment_dataset(tmp_path / "seg", cfg, root, repo_id="local/external")
    assert summary["mask_backend"] == "dataset_key" and summary["temporal_source"] == "heuristic"
    assert read_source(tmp_path / "seg")["cameras"] == ["top", "wrist"]
    for ep, cams in truth.items():
        masks = read_episode_masks(tmp_path / "seg", ep)
        # image dtype: lossless, exact; video dtype: lossy codec, so overlap rather than equality
        np.testing.assert_array_equal(masks["top"], truth[ep]["top"].astype(np.uint8))
        got, want = masks["wrist"] == 1, cams["wrist"]
        assert set(np.unique(masks["wrist"])) <= {0, 1}
        assert (got & want).sum() / max((got | want).sum(), 1) > 0.9


def test_dataset_key_target_mapping(external, tmp_path):
    """mask_instance_id=0: foreground takes the id of the running sub-task's target."""
    root, truth = external
    cfg = SegmentConfig(
        masks="dataset_key", mask_keys={"top": "observation.images.top_mask"}, cameras=["top"], mask_instance_id=0
    )
    segment_dataset(tmp_path / "seg", cfg, root, repo_id="local/external", debug=True)
    masks = read_episode_masks(tmp_path / "seg", 0)
    assert list(masks) == ["top"] and set(np.unique(masks["top"])) == {0, 1}

"""Bad settings and bad data: errors that name the setting or key (and episode / frame), or counted flags."""

import dataclasses
import json

import numpy as np
import pytest

from data import keys
from data.segment import SamConfig, SegmentConfig, SegmentConfigError, segment_dataset, validate_segment
from data.segment.layout import read_flags
from data.segment.temporal import from_heuristic


@pytest.mark.parametrize(
    "change, match",
    [
        ({"temporal": "vlm"}, r"segment.temporal='vlm' is invalid; allowed: auto, labels, heuristic, callable"),
        ({"masks": "magic"}, r"segment.masks='magic' is invalid; allowed: auto, sim, dataset_key, sam"),
        ({"temporal": "callable"}, r"segment.segmenter=None is invalid; allowed: 'module:function'"),
        ({"sam": SamConfig(model_type="vit_x")}, r"segment.sam.model_type='vit_x' is invalid; allowed: vit_b, vit_l"),
        ({"sam": SamConfig(keyframe_stride=0)}, r"segment.sam.keyframe_stride=0 is invalid; allowed: an integer >= 1"),
        ({"max_area_jump": float("nan")}, r"segment.max_area_jump=nan is invalid"),
        ({"gripper_closed": "up"}, r"segment.gripper_closed='up' is invalid; allowed: auto, high, low"),
        ({"gripper_threshold": float("inf")}, r"segment.gripper_threshold=inf is invalid"),
    ],
)
def test_bad_settings(change, match):
    with pytest.raises(SegmentConfigError, match=match):
        validate_segment(dataclasses.replace(SegmentConfig(), **change))


def test_source_without_needed_keys(external, tabletop, tmp_path):
    root, _ = external
    with pytest.raises(SegmentConfigError, match=r"no key 'subtask_index', needed by segment.temporal=labels"):
        segment_dataset(tmp_path / "a", SegmentConfig(temporal="labels"), root, repo_id="local/external")
    with pytest.raises(SegmentConfigError, match=r"no key 'ground_truth.masks.top', needed by segment.masks=sim"):
        segment_dataset(tmp_path / "b", SegmentConfig(masks="sim"), root, repo_id="local/external")
    with pytest.raises(SegmentConfigError, match=r"'observation.images.top_seg', needed by segment.mask_keys.top"):
        segment_dataset(
            tmp_path / "c",
            SegmentConfig(masks="dataset_key", cameras=["top"], mask_keys={"top": "observation.images.top_seg"}),
            root,
            repo_id="local/external",
        )
    with pytest.raises(SegmentConfigError, match=r"segment.cameras: 'side' has no key 'observation.images.side'"):
        segment_dataset(tmp_path / "d", SegmentConfig(cameras=["side"]), root, repo_id="local/external")
    with pytest.raises(SegmentConfigError, match=r"segment.mask_keys.top: .* mask key 'observation.images.top_mask'"):
        segment_dataset(tmp_path / "e", SegmentConfig(masks="dataset_key", cameras=["top"]), tabletop("pick_place"))
    with pytest.raises(SegmentConfigError, match=r"segment.segmenter='no_such_module:f' cannot be imported"):
        segment_dataset(
            tmp_path / "f",
            SegmentConfig(temporal="callable", segmenter="no_such_module:f"),
            root,
            repo_id="local/external",
        )
    assert not any((tmp_path / n).exists() for n in "abcdef")  # nothing written before the checks pass


def test_nan_state_names_episode_frame_and_key():
    state = np.zeros((20, 4), np.float32)
    state[7, 2] = np.nan
    frames = {keys.OBS_STATE: state}
    with pytest.raises(ValueError, match=r"episode 4, frame 7: NaN in 'observation.state'"):
        from data.segment.stage import Plan, _check_frames

        _check_frames(4, frames, Plan("heuristic", "sim", ["top"]))
    # where the stage can go on (labels do not read the state) the frames are flagged instead
    flags = _check_frames(4, {**frames, keys.ACTION: state}, Plan("labels", "sim", ["top"]))
    assert [(f.frame, f.reason) for f in flags] == [(7, "nan_state"), (7, "nan_action")]


def test_heuristic_state_too_small():
    with pytest.raises(SegmentConfigError, match=r"segment.gripper_dim=3 .* index past 'observation.state' of size 2"):
        from_heuristic(0, {keys.OBS_STATE: np.zeros((5, 2))}, [], SegmentConfig())


def test_wrong_mask_shape_names_episode_frame_and_key():
    from data.segment.masks_sim import check_mask_shape

    with pytest.raises(
        ValueError,
        match=r"episode 2, frame 0: masks under key 'ground_truth.masks.top' have shape "
        r"\(48, 64\) per frame, expected \(96, 128\)",
    ):
        check_mask_shape(np.zeros((3, 48, 64), np.uint8), (96, 128), 2, "ground_truth.masks.top")


def test_out_must_not_exist(tabletop, tmp_path):
    with pytest.raises(FileExistsError):
        segment_dataset(tmp_path, SegmentConfig(), tabletop("pick_place"))


def test_flags_written_and_counted(tabletop, tmp_path):
    """Our own data: the wrist camera loses the receptacle while carrying; that is flagged, not hidden."""
    summary = segment_dataset(tmp_path / "seg", SegmentConfig(), tabletop("pick_place"))
    flags = read_flags(tmp_path / "seg")
    assert summary["flags"] == len(flags)
    assert summary["flagged_frames"] == len({(f.episode_index, f.frame) for f in flags})
    assert json.loads((tmp_path / "seg" / "summary.json").read_text())["flags_by_reason"] == summary["flags_by_reason"]


def test_a_missing_video_file_is_named_not_blamed_on_the_network(tabletop, tmp_path):
    import shutil

    from data.errors import DatasetError

    root = tmp_path / "ds"
    shutil.copytree(tabletop("pick_place"), root)
    video = sorted((root / "videos").rglob("*.mp4"))[0]
    camera = video.relative_to(root / "videos").parts[0]
    video.unlink()
    with pytest.raises(DatasetError) as caught:
        segment_dataset(tmp_path / "out", SegmentConfig(), root, repo_id="local/ds")
    message = str(caught.value)
    assert f"the video file {video} of camera '{camera}' is missing (episodes 0-1" in message, message
    assert "offline" not in message and "\n" not in message
    assert not (tmp_path / "out").exists()

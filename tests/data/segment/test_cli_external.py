"""`stage=segment source=<external LeRobotDataset> segment.masks=dataset_key`, then `stage=triplets` or `fit`, via the
CLI."""

import json

import pytest
from lerobot.datasets.lerobot_dataset import LeRobotDataset

from data import keys
from data.segment.layout import read_segments, read_summary
from data.triplets.build import view_key

# The README's override form for masks under the user's own key names.
TARGET_MASK_KEYS = [f"segment.mask_keys.{cam}={keys.image_key(cam)}_target_mask" for cam in ("top", "wrist")]


def _stages_in(workdir, train_cli):
    """A runner of `python -m train ... workdir=WORKDIR` that fails the test on a non-zero exit."""

    def run(*args):
        proc = train_cli(*args, f"workdir={workdir}")
        assert proc.returncode == 0, proc.stderr[-3000:]
        return proc

    return run


@pytest.mark.slow
def test_external_dataset_through_segment_and_triplets(external, tmp_path, train_cli):
    source, _ = external
    run = _stages_in(tmp_path, train_cli)
    run("stage=segment", f"source={source}", "segment.masks=dataset_key")
    summary = read_summary(tmp_path / "segment")
    assert summary["temporal_source"] == "heuristic" and summary["mask_backend"] == "dataset_key"
    segments = read_segments(tmp_path / "segment")
    assert all([s.kind for s in ep.subtasks] == ["grasp", "place"] for ep in segments)
    run("stage=triplets")
    ds = LeRobotDataset("local/x", root=tmp_path / "triplets")
    # The mask images are not carried over as cameras; both real cameras get their three views.
    assert not any(k.endswith("_mask") for k in ds.meta.camera_keys)
    for cam in ("top", "wrist"):
        assert view_key(cam, "crop") in ds.meta.camera_keys
    assert ds[0][keys.TASK] == "grasp object 1"  # external data has no object names


@pytest.mark.slow
def test_a_dataset_recorded_elsewhere_fits_with_the_defaults_and_its_masks_never_become_cameras(
    external_target_masks, tmp_path, train_cli
):
    """Masks under the user's own key names, no true object positions: segment -> fit -> export with the defaults and
    the mask keys as the only override (in the README's form); the export's cameras are the real cameras only."""
    run = _stages_in(tmp_path, train_cli)
    run("stage=segment", f"source={external_target_masks}", *TARGET_MASK_KEYS)
    assert read_summary(tmp_path / "segment")["mask_backend"] == "dataset_key"
    fit = run("stage=fit", "debug=true")
    assert "has no ground_truth.object_positions: localisation from the masks alone" in fit.stdout
    # the main job's object-centric levers read the tabletop's own segmentation: off here, in one line
    assert "(masks from dataset_key, no ground_truth.object_positions): the object-centric levers" in fit.stdout
    run("stage=export", "debug=true", f"export.checkpoints_dir={tmp_path / 'checkpoints'}")
    config = json.loads((tmp_path / "export" / "config.json").read_text())
    cameras = config.get("config", config).get("cameras")
    assert cameras == ["top", "wrist"], cameras


@pytest.mark.slow
def test_every_foreign_convention_at_once_fits_with_the_defaults(external_foreign, tmp_path, train_cli):
    """Issue 27's dataset recorded elsewhere: masks under the user's key, a gripper where high means open, xyz-delta
    actions, one instruction per episode, no positions. segment -> fit -> export with the defaults and the mask keys
    as the only override: the gripper's polarity is found from the data, the episodes still split into grasp then
    place, the fit needs no positions, and the export says its actions are deltas and reads the real cameras only."""
    run = _stages_in(tmp_path, train_cli)
    run("stage=segment", f"source={external_foreign}", *TARGET_MASK_KEYS)
    summary = read_summary(tmp_path / "segment")
    assert "is closed below" in summary["gripper"], summary["gripper"]  # high = open: closed is the low side
    assert summary["episodes_without_gripper_events"] == 0
    assert all([s.kind for s in ep.subtasks] == ["grasp", "place"] for ep in read_segments(tmp_path / "segment"))
    fit = run("stage=fit", "debug=true")
    assert "has no ground_truth.object_positions: localisation from the masks alone" in fit.stdout
    # the main job's object-centric levers read the tabletop's own segmentation: off here, in one line
    assert "(masks from dataset_key, no ground_truth.object_positions): the object-centric levers" in fit.stdout
    run("stage=export", "debug=true", f"export.checkpoints_dir={tmp_path / 'checkpoints'}")
    exported = json.loads((tmp_path / "export" / "config.json").read_text())
    assert exported["data"]["action_space"] == "delta", exported.get("data")
    assert exported.get("config", exported)["cameras"] == ["top", "wrist"]

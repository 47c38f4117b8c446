"""`stage=segment source=<external LeRobotDataset> segment.masks=dataset_key`, then `stage=triplets`, via the CLI."""

import os
import subprocess
import sys
from pathlib import Path

from lerobot.datasets.lerobot_dataset import LeRobotDataset

from data import keys
from data.segment.layout import read_segments, read_summary
from data.triplets import view_key

ROOT = Path(__file__).resolve().parents[3]


def test_external_dataset_through_segment_and_triplets(external, tmp_path):
    source, _ = external
    env = {**os.environ, "PYTHONPATH": str(ROOT)}

    def run(*args):
        proc = subprocess.run(
            [sys.executable, "-m", "train", *args, f"workdir={tmp_path}"],
            env=env,
            capture_output=True,
            text=True,
            timeout=600,
        )
        assert proc.returncode == 0, proc.stderr[-3000:]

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

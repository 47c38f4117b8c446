"""`stage=triplets` on tabletop data: views are exact before encoding and consistent after it."""

import json
from pathlib import Path

import numpy as np
import pytest
from lerobot.datasets.lerobot_dataset import LeRobotDataset

from data import keys
from data.collect.demonstrations import CollectConfig, collect_demonstrations
from data.segment import SegmentConfig, segment_dataset
from data.segment.layout import read_episode_masks, read_segments, read_source
from data.segment.source import SourceDataset
from data.sim.config import EnvConfig
from data.triplets.augment import AugmentConfig
from data.triplets.build import (
    AUGMENTED,
    CAPTION,
    INSTRUCTION,
    VIEW_INDEX,
    VIEWS_AS_EPISODES,
    TripletsConfig,
    build_triplets,
    episode_views,
    view_key,
)
from data.triplets.views import crop_box

CAMERAS = ["top", "wrist"]


@pytest.fixture(scope="module")
def segment_root(tmp_path_factory) -> Path:
    base = tmp_path_factory.mktemp("triplets")
    collect_demonstrations(
        base / "collect", CollectConfig(task="pick_place", episodes=2, workers=0), EnvConfig(), seed=3
    )
    segment_dataset(base / "segment", SegmentConfig(), base / "collect")
    return base / "segment"


@pytest.fixture(scope="module")
def triplets_root(segment_root) -> Path:
    out = segment_root.parent / "triplets"
    build_triplets(out, TripletsConfig(), segment_root, seed=0)
    return out


def _episode_inputs(segment_root: Path, index: int):
    source = read_source(segment_root)
    src = SourceDataset.open(Path(source["root"]), source["repo_id"])
    seg = read_segments(segment_root)[index]
    images = {keys.image_key(c): src.frames(index, keys.image_key(c)) for c in CAMERAS}
    columns = src.columns(index, [keys.OBS_STATE, keys.ACTION])
    return seg, images, read_episode_masks(segment_root, index), columns


def test_masked_and_crop_views_are_exact(segment_root):
    seg, images, masks, columns = _episode_inputs(segment_root, 0)
    captions = [""] * seg.length
    ep = episode_views(seg, images, masks, columns, CAMERAS, TripletsConfig(), captions, np.random.default_rng(0))
    checked_crops = 0
    for cam in CAMERAS:
        full, masked = ep.images[view_key(cam, "full")], ep.images[view_key(cam, "masked")]
        for t in range(seg.length):
            keep = np.isin(masks[cam][t], seg.subtask_at(t).relevant_ids)
            assert (masked[t][~keep] == 0).all(), f"{cam} frame {t}: a pixel outside the relevant set is not black"
            np.testing.assert_array_equal(masked[t][keep], full[t][keep])
            box = crop_box(keep, TripletsConfig().crop_margin, TripletsConfig().crop_min_side)
            if box is not None:
                top, left, side = box
                rows, cols = np.flatnonzero(keep.any(1)), np.flatnonzero(keep.any(0))
                assert top <= rows[0] and rows[-1] < top + side and left <= cols[0] and cols[-1] < left + side
                checked_crops += 1
        assert ep.images[view_key(cam, "crop")].shape == full.shape
    assert checked_crops > seg.length  # most frames of both cameras see their relevant set


def test_dataset_layout_tasks_and_captions(triplets_root, segment_root):
    ds = LeRobotDataset("local/tabletop_triplets", root=triplets_root)
    segs = read_segments(segment_root)
    assert ds.num_episodes == 2 and ds.num_frames == sum(s.length for s in segs)
    for cam in CAMERAS:
        for view in ("full", "masked", "crop"):
            assert view_key(cam, view) in ds.meta.video_keys
    sub = segs[0].subtasks[1]
    frame = ds[sub.start]
    assert frame[keys.TASK] == sub.instruction and frame[keys.TASK].startswith("place the ")
    assert frame[INSTRUCTION] == segs[0].instruction and int(frame[keys.SUBTASK_INDEX]) == 1
    objects = {o["instance_id"]: o["name"] for o in segs[0].objects}
    assert (
        frame[CAPTION].startswith(f"place the {objects[sub.target_id]}") and objects[sub.related_id] in frame[CAPTION]
    )
    # After lossy video coding the black fill stays (near) black outside the relevant set.
    masks = read_episode_masks(segment_root, 0)
    masked = frame[view_key("top", "masked")].permute(1, 2, 0).numpy()
    outside = ~np.isin(masks["top"][sub.start], sub.relevant_ids)
    assert masked[outside].mean() < 0.03


def test_views_as_episodes_share_state_and_action(triplets_root):
    ds = LeRobotDataset("local/x", root=triplets_root / VIEWS_AS_EPISODES)
    assert ds.num_episodes == 6
    table = ds.hf_dataset.with_format("numpy")
    episode = np.asarray(table["episode_index"])
    views = np.asarray(table[VIEW_INDEX]).reshape(-1)
    for source in range(2):
        spans = [episode == 3 * source + v for v in range(3)]
        assert [set(views[s]) for s in spans] == [{0}, {1}, {2}]
        for key in (keys.OBS_STATE, keys.ACTION):
            column = np.asarray(table[key])
            np.testing.assert_array_equal(column[spans[0]], column[spans[1]])
            np.testing.assert_array_equal(column[spans[0]], column[spans[2]])
    # Every view sits under the plain camera key, so a stock LeRobot policy reads it unchanged.
    assert set(ds.meta.camera_keys) == {keys.image_key(c) for c in CAMERAS}


def test_augmentation_adds_labelled_episodes(segment_root, tmp_path):
    cfg = TripletsConfig(views_as_episodes=False, preview=False, augment=AugmentConfig(ratio=1.0))
    summary = build_triplets(tmp_path / "aug", cfg, segment_root, seed=0)
    assert summary["episodes"] == 4 and summary["augmented_episodes"] == 2
    ds = LeRobotDataset("local/aug", root=tmp_path / "aug")
    table = ds.hf_dataset.with_format("numpy")
    flags = np.asarray(table[AUGMENTED]).reshape(-1)
    episode = np.asarray(table["episode_index"])
    assert set(flags[episode == 0]) == {0} and set(flags[episode == 1]) == {1}
    np.testing.assert_array_equal(
        np.asarray(table[keys.ACTION])[episode == 0], np.asarray(table[keys.ACTION])[episode == 1]
    )
    assert ds[0][keys.TASK] == ds[int(ds.meta.episodes["dataset_from_index"][1])][keys.TASK]


def test_bad_fill_is_named(segment_root, tmp_path):
    with pytest.raises(ValueError, match="triplets.fill='grey'"):
        build_triplets(tmp_path / "bad", TripletsConfig(fill="grey"), segment_root)
    assert not (tmp_path / "bad").exists()


@pytest.mark.slow
def test_cli_collect_segment_triplets(tmp_path, train_cli):
    def run(*args):
        # In tmp_path, as the other CLI tests: stage=export publishes to ./checkpoints/<name>, never the repo's.
        proc = train_cli(*args, f"workdir={tmp_path}", cwd=tmp_path)
        assert proc.returncode == 0, proc.stderr[-3000:]
        return proc

    run("stage=collect", "collect.episodes=2", "collect.task=stack", "seed=0")
    assert "[segment]" in run("stage=segment").stdout
    assert "[triplets]" in run("stage=triplets").stdout
    assert (tmp_path / "triplets" / "preview.png").is_file()
    linked = LeRobotDataset("local/x", root=tmp_path / "triplets_views_as_episodes")
    assert linked.num_episodes == 6
    # The README's stage-by-stage path goes on with the default policy: fit on the written triplets finds its
    # localisation targets in the segment output they were built from (issue 25), then export and evaluate.
    run("stage=fit", "debug=true")
    settings = json.loads((tmp_path / "fit" / "settings.json").read_text())
    assert settings["dataset"] == str((tmp_path / "triplets").resolve())
    assert settings["segments"] == str((tmp_path / "segment").resolve())
    logged = [json.loads(line) for line in (tmp_path / "fit" / "metrics.jsonl").read_text().splitlines()]
    assert any("loc_px" in row and "loc_pos" in row for row in logged), logged[-1]
    run("stage=export", "debug=true")
    assert run("stage=evaluate", "debug=true").stdout.strip().splitlines()[-1].endswith("metrics.json")

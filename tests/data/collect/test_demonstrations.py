"""`stage=collect`: the dataset lerobot's reader opens, lines up with the simulator, and is reproducible."""

import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
import torch
from lerobot.datasets.lerobot_dataset import LeRobotDataset

from data import keys
from data.collect.demonstrations import SIDECAR, CollectConfig, collect_demonstrations, make_env
from data.sim.config import EnvConfig

ENV = EnvConfig()


def _collect(root: Path, workers: int, task: str = "pick_place", episodes: int = 3) -> Path:
    cfg = CollectConfig(task=task, episodes=episodes, workers=workers, contact_sheet=True)
    collect_demonstrations(root, cfg, ENV, seed=7)
    return root


@pytest.fixture(scope="module")
def dataset_root(tmp_path_factory) -> Path:
    return _collect(tmp_path_factory.mktemp("collect") / "ds", workers=0)


def _episodes(root: Path) -> list[dict]:
    return [json.loads(line) for line in (root / SIDECAR / "episodes.jsonl").read_text().splitlines()]


def test_lerobot_reader_opens_every_feature(dataset_root):
    ds = LeRobotDataset("local/tabletop", root=dataset_root)
    episodes = _episodes(dataset_root)
    assert ds.num_episodes == 3 and ds.num_frames == sum(e["length"] for e in episodes)
    frame = ds[ds.num_frames // 2]
    for cam in ENV.cameras:
        assert frame[keys.image_key(cam)].shape == (3, ENV.height, ENV.width)
        assert frame[keys.mask_key(cam)].shape == (ENV.height, ENV.width)
    assert frame[keys.OBS_STATE].shape == (4,) and frame[keys.ACTION].shape == (4,)
    assert frame[keys.TASK] == episodes[int(frame["episode_index"])]["instruction"]
    assert frame[keys.TASK].startswith("put the ")
    rows = frame["language_persistent"]
    assert [r["style"] for r in rows] == ["subtask", "subtask"]
    assert rows[0]["content"].startswith("grasp the ") and rows[1]["content"].startswith("place the ")


def test_subtask_labels_match_sidecar(dataset_root):
    ds = LeRobotDataset("local/tabletop", root=dataset_root)
    table = ds.hf_dataset.with_format("numpy")
    labels = np.asarray(table[keys.SUBTASK_INDEX]).reshape(-1)
    episode_of = np.asarray(table["episode_index"]).reshape(-1)
    objects = np.asarray(table[keys.SUBTASK_OBJECTS])
    for ep in _episodes(dataset_root):
        mine = labels[episode_of == ep["episode_index"]]
        # Sub-tasks come in order and each covers the frame range the sidecar gives.
        assert np.all(np.diff(mine) >= 0) and mine[0] == 0 and mine[-1] == len(ep["subtasks"]) - 1
        for sub in ep["subtasks"]:
            assert np.all(mine[sub["start"] : sub["end"] + 1] == sub["index"])
            rows = objects[episode_of == ep["episode_index"]][sub["start"] : sub["end"] + 1]
            assert np.all(rows == sub["objects"])
        target = ep["subtasks"][0]["objects"][0]
        assert ep["objects"][target - 1]["role"] == "target"


def test_dataset_lines_up_with_the_renderer(dataset_root):
    """Replaying an episode's seed and actions reproduces its stored masks, state and (decoded) frames."""
    ds = LeRobotDataset("local/tabletop", root=dataset_root)
    episode = _episodes(dataset_root)[1]
    start = int(ds.meta.episodes["dataset_from_index"][1])
    env = make_env(ENV, "pick_place", "clean")
    try:
        obs, info = env.reset(seed=episode["seed"])
        target = episode["subtasks"][0]["objects"][0]
        for t in range(0, episode["length"]):
            frame = ds[start + t]
            np.testing.assert_array_equal(frame[keys.OBS_STATE].numpy(), obs[keys.OBS_STATE])
            for cam in ENV.cameras:
                stored = frame[keys.mask_key(cam)].numpy()
                np.testing.assert_array_equal(stored, info["masks"][cam])
                if t % 10 == 0:
                    decoded = (frame[keys.image_key(cam)].permute(1, 2, 0).numpy() * 255).astype(np.float32)
                    err = np.abs(decoded - obs[keys.image_key(cam)]).mean()
                    assert err < 6.0, f"{cam} frame {t}: video differs from the render by {err:.1f}"
            obs, _, _, _, info = env.step(frame[keys.ACTION].numpy())
        # The target object's mask is non-empty on the top camera at the start of the episode.
        assert (ds[start][keys.mask_key("top")] == target).sum() > 0
    finally:
        env.close()


def test_collect_is_deterministic_whatever_the_workers(dataset_root, tmp_path):
    again = _collect(tmp_path / "ds2", workers=2)
    for shard in sorted((dataset_root / "data").rglob("*.parquet")):
        a = pq.read_table(shard)
        b = pq.read_table(again / shard.relative_to(dataset_root))
        assert a.equals(b), shard
    assert (dataset_root / SIDECAR / "episodes.jsonl").read_text() == (again / SIDECAR / "episodes.jsonl").read_text()
    first = LeRobotDataset("local/tabletop", root=dataset_root)
    second = LeRobotDataset("local/tabletop", root=again)
    for index in (0, first.num_frames - 1):
        for cam in ENV.cameras:
            assert torch.equal(first[index][keys.image_key(cam)], second[index][keys.image_key(cam)])


def test_contact_sheet_written(dataset_root):
    import cv2

    sheet = cv2.imread(str(dataset_root / "contact_sheet.png"))
    # Two rows (frames, masks) per camera, each 2x the camera height plus a label bar.
    assert sheet is not None and sheet.shape[0] > 4 * 2 * ENV.height


@pytest.mark.slow
def test_cli_collect_then_reuse(tmp_path, train_cli):
    args = ["stage=collect", f"workdir={tmp_path}", "collect.task=stack", "collect.episodes=4"]
    first = train_cli(*args, "seed=0")
    assert first.returncode == 0, first.stderr[-2000:]
    assert "[collect] 4 episodes" in first.stdout
    ds = LeRobotDataset("local/tabletop", root=tmp_path / "collect")
    assert ds.num_episodes == 4 and ds[0][keys.TASK].startswith("stack the ")
    second = train_cli(*args, "seed=0")
    assert second.returncode == 0 and "reusing the completed output" in second.stdout
    changed = train_cli(*args, "seed=1")
    assert changed.returncode == 2 and "seed: 0 -> 1" in changed.stderr

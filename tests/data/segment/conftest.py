"""Shared fixtures of the segment tests: tiny collect runs (once per session) and an external dataset."""

from pathlib import Path

import numpy as np
import pytest

from data import keys
from data.collect.demonstrations import collect_demonstrations
from train.config import CollectConfig, EnvConfig

ENV = EnvConfig()
EPISODES = {"pick_place": 2, "stack": 2, "two_pick_place": 2}


def collect(root: Path, task: str, episodes: int, seed: int = 3) -> Path:
    cfg = CollectConfig(task=task, episodes=episodes, workers=0, contact_sheet=False)
    collect_demonstrations(root, cfg, ENV, seed=seed)
    return root


@pytest.fixture(scope="session")
def tabletop(tmp_path_factory):
    """task family -> root of a tiny collect run (lazily, so a test file that needs one family makes one)."""
    roots: dict[str, Path] = {}

    def get(task: str = "pick_place") -> Path:
        if task not in roots:
            roots[task] = collect(tmp_path_factory.mktemp(f"collect_{task}") / "ds", task, EPISODES[task])
        return roots[task]

    return get


def write_external(
    root: Path,
    source: Path,
    mask_dtypes: dict[str, str],
    mask_suffix: str = "_mask",
    *,
    open_gripper_high: bool = False,
    delta_actions: bool = False,
) -> dict:
    """Re-write a tabletop dataset as 'any LeRobotDataset': cameras, state, action and task only, plus the
    sub-task target's binary mask (0/255 RGB) under `observation.images.<cam><mask_suffix>` for each camera of
    `mask_dtypes` (camera -> "image" | "video"). No sub-task labels, no ground truth, no sidecar.
    open_gripper_high: the gripper dimension (state and action) becomes a finger opening, 1 - closure (high = open,
    the other polarity of ours). delta_actions: the xyz actions become changes from the state's end effector.
    Returns {episode: {cam: (T, H, W) bool target mask}}."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from data.segment.source import SourceDataset

    src = SourceDataset.open(source, "local/tabletop")
    h, w = ENV.height, ENV.width
    cams = list(mask_dtypes)
    image = {"shape": (h, w, 3), "names": ["height", "width", "channels"]}
    features = {keys.image_key(c): {"dtype": "video", **image} for c in ENV.cameras}
    for cam in cams:
        features[f"{keys.image_key(cam)}{mask_suffix}"] = {"dtype": mask_dtypes[cam], **image}
    features[keys.OBS_STATE] = {"dtype": "float32", "shape": (4,), "names": ["x", "y", "z", "gripper"]}
    features[keys.ACTION] = {"dtype": "float32", "shape": (4,), "names": ["x", "y", "z", "gripper"]}
    ds = LeRobotDataset.create(
        repo_id="local/external", fps=ENV.control_hz, features=features, root=root, use_videos=True
    )
    truth = {}
    for ep in range(src.num_episodes):
        cols = src.columns(ep, [keys.OBS_STATE, keys.ACTION, keys.SUBTASK_OBJECTS] + [keys.mask_key(c) for c in cams])
        images = {c: src.frames(ep, keys.image_key(c)) for c in ENV.cameras}
        target = cols[keys.SUBTASK_OBJECTS][:, 0]
        truth[ep] = {c: cols[keys.mask_key(c)] == target[:, None, None] for c in cams}
        for t in range(len(target)):
            frame = {keys.image_key(c): images[c][t] for c in ENV.cameras}
            for c in cams:
                binary = truth[ep][c][t][..., None] * np.uint8(255)
                frame[f"{keys.image_key(c)}{mask_suffix}"] = np.repeat(binary, 3, axis=2)
            state, action = cols[keys.OBS_STATE][t].copy(), cols[keys.ACTION][t].copy()
            if open_gripper_high:
                state[3], action[3] = 1.0 - state[3], 1.0 - action[3]
            if delta_actions:
                action[:3] = action[:3] - cols[keys.OBS_STATE][t][:3]
            frame[keys.OBS_STATE], frame[keys.ACTION] = state, action
            frame[keys.TASK] = src.episode_instruction(ep)
            ds.add_frame(frame)
        ds.save_episode(parallel_encoding=False)
    ds.finalize()
    return truth


@pytest.fixture(scope="session")
def external(tabletop, tmp_path_factory):
    """(root, truth) of an external dataset built from the pick_place run (image-dtype top mask,
    video-dtype wrist mask)."""
    root = tmp_path_factory.mktemp("external") / "ds"
    truth = write_external(root, tabletop("pick_place"), {"top": "image", "wrist": "video"})
    return root, truth


@pytest.fixture(scope="session")
def external_target_masks(tabletop, tmp_path_factory):
    """Root of an external dataset whose masks sit under the user's own key name,
    `observation.images.<cam>_target_mask` (video), and no true object positions."""
    root = tmp_path_factory.mktemp("external_target") / "ds"
    write_external(root, tabletop("pick_place"), {"top": "video", "wrist": "video"}, mask_suffix="_target_mask")
    return root


@pytest.fixture(scope="session")
def external_foreign(tabletop, tmp_path_factory):
    """Root of an external dataset with every foreign convention at once: one camera's masks under the user's own
    key (`<cam>_target_mask`), a gripper whose high value means open, xyz-delta actions, one instruction per episode,
    no sub-task labels and no true object positions."""
    root = tmp_path_factory.mktemp("external_foreign") / "ds"
    write_external(
        root, tabletop("pick_place"), {"top": "video", "wrist": "video"}, mask_suffix="_target_mask",
        open_gripper_high=True, delta_actions=True,
    )  # fmt: skip
    return root

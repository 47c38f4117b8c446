"""Temporal segmentation: labels reproduce the sidecar, the gripper heuristic recovers the expert, the hook."""

import json
import re

import numpy as np
import pytest

from data import keys
from data.segment import SegmentConfig, segment_dataset
from data.segment.config import SegmentConfigError
from data.segment.layout import read_segments, read_summary
from data.segment.source import SIDECAR, SourceDataset
from data.segment.temporal import from_heuristic, gripper_events, resolve_gripper

# The heuristic must land within this many frames of the expert's own phase boundaries.
MAX_BOUNDARY_ERROR = 3


def _sidecar(root):
    return [json.loads(line) for line in (root / SIDECAR / "episodes.jsonl").read_text().splitlines()]


def test_labels_reproduce_sidecar(tabletop, tmp_path):
    root = tabletop("two_pick_place")
    summary = segment_dataset(tmp_path / "seg", SegmentConfig(), root)
    assert summary["temporal_source"] == "labels" and summary["mask_backend"] == "sim"
    episodes = read_segments(tmp_path / "seg")
    assert read_summary(tmp_path / "seg") == summary
    for ep, meta in zip(episodes, _sidecar(root), strict=True):
        assert ep.temporal_source == "labels" and ep.instruction == meta["instruction"]
        got = [(s.index, s.kind, s.instruction, s.start, s.end, [s.target_id, s.related_id]) for s in ep.subtasks]
        assert got == [
            (m["index"], m["kind"], m["instruction"], m["start"], m["end"], m["objects"]) for m in meta["subtasks"]
        ]
        assert ep.objects == meta["objects"]
        for sub in ep.subtasks:
            names = {o["instance_id"]: o["name"] for o in ep.objects}
            if sub.kind == "grasp":
                assert sub.relevant_ids == [sub.target_id] and sub.local_goal == f"{names[sub.target_id]} lifted"
            else:
                assert sub.relevant_ids == sorted([sub.target_id, sub.related_id])
                goal = sub.local_goal
                assert goal.startswith(names[sub.target_id]) and goal.endswith(names[sub.related_id])


@pytest.mark.parametrize("task", ["pick_place", "stack", "two_pick_place"])
def test_heuristic_recovers_expert_boundaries(tabletop, task):
    root = tabletop(task)
    source = SourceDataset.open(root, "local/tabletop")
    worst = 0
    for ep, meta in enumerate(_sidecar(root)):
        frames = source.columns(ep, [keys.OBS_STATE, keys.GT_OBJECT_POSITIONS])
        found = from_heuristic(ep, frames, meta["objects"], SegmentConfig())
        assert [s.kind for s in found] == [m["kind"] for m in meta["subtasks"]]
        for sub, m in zip(found, meta["subtasks"], strict=True):
            worst = max(worst, abs(sub.start - m["start"]), abs(sub.end - m["end"]))
            # target: nearest object at the close event; related: nearest to it at the open event
            assert [sub.target_id, sub.related_id] == m["objects"]
            assert sub.instruction == m["instruction"]
    print(f"{task}: worst boundary error {worst} frames")
    assert worst <= MAX_BOUNDARY_ERROR


def test_heuristic_through_the_stage_without_positions(external, tmp_path):
    """External data (no labels, no positions): the heuristic still cuts grasp/place; the single object
    of a dataset_key mask is the target."""
    root, _ = external
    summary = segment_dataset(tmp_path / "seg", SegmentConfig(), root, repo_id="local/external")
    assert summary["temporal_source"] == "heuristic" and summary["mask_backend"] == "dataset_key"
    for ep in read_segments(tmp_path / "seg"):
        assert [s.kind for s in ep.subtasks] == ["grasp", "place"]
        assert ep.subtasks[0].instruction == "grasp object 1" and ep.subtasks[0].local_goal == "object 1 lifted"
        assert ep.subtasks[1].relevant_ids == [1]


@pytest.mark.parametrize(
    ("convention", "to_theirs", "closed"),
    [
        ("ours: closure 0 open .. 1 shut", lambda g: g, "high"),
        ("1 means open", lambda g: 1.0 - g, "low"),
        ("finger opening in metres", lambda g: 0.08 * (1.0 - g), "low"),
    ],
)
def test_the_gripper_s_polarity_and_threshold_come_from_the_data(tabletop, convention, to_theirs, closed):
    """Another robot's gripper convention: the heuristic finds the same sub-tasks as on ours, with no setting."""
    root = tabletop("pick_place")
    source = SourceDataset.open(root, "local/tabletop")
    episodes = []
    for ep, meta in enumerate(_sidecar(root)):
        frames = source.columns(ep, [keys.OBS_STATE, keys.GT_OBJECT_POSITIONS])
        frames[keys.OBS_STATE][:, 3] = to_theirs(frames[keys.OBS_STATE][:, 3])
        episodes.append((ep, frames, meta))
    cfg, line = resolve_gripper(SegmentConfig(), [f[keys.OBS_STATE][:, 3] for _, f, _ in episodes])
    assert cfg.gripper_closed == closed, (convention, line)
    assert f"is closed {'above' if closed == 'high' else 'below'}" in line and "auto" in line
    for ep, frames, meta in episodes:
        found = from_heuristic(ep, frames, meta["objects"], cfg)
        assert [s.kind for s in found] == [m["kind"] for m in meta["subtasks"]], convention


def test_an_episode_without_gripper_events_keeps_its_own_instruction_and_is_counted(external, tmp_path):
    root, _ = external
    cfg = SegmentConfig(gripper_closed="high", gripper_threshold=10.0)  # a threshold the gripper never reaches
    summary = segment_dataset(tmp_path / "seg", cfg, root, repo_id="local/external")
    episodes = read_segments(tmp_path / "seg")
    assert summary["episodes_without_gripper_events"] == len(episodes) > 0
    for ep in episodes:
        assert [s.kind for s in ep.subtasks] == ["move"]
        assert ep.subtasks[0].instruction == ep.instruction != ""


def test_gripper_events_debounce():
    g = np.array([0, 0.3, 0, 0, 0.4, 0.4, 0.4, 0.1, 0.4, 0.4, 0, 0, 0])
    assert gripper_events(g, 0.2, 2) == [(4, "close"), (10, "open")]
    assert gripper_events(g, 0.2, 1) == [
        (1, "close"),
        (2, "open"),
        (4, "close"),
        (7, "open"),
        (8, "close"),
        (10, "open"),
    ]


def halves(frames):
    """A test segmenter: two halves, the second a place of object 1 on object 2."""
    n = len(frames[keys.OBS_STATE])
    assert frames[keys.image_key("top")].shape[1:] == (96, 128, 3)
    return [
        {"start": 0, "end": n // 2 - 1, "kind": "grasp", "target_id": 1},
        {"start": n // 2, "end": n - 1, "target_id": 1, "related_id": 2, "instruction": "put it down"},
    ]


def overlapping(frames):
    return [{"start": 0, "end": 5}, {"start": 3, "end": len(frames[keys.OBS_STATE]) - 1}]


def test_callable_segmenter(tabletop, tmp_path):
    root = tabletop("pick_place")
    cfg = SegmentConfig(temporal="callable", segmenter=f"{__name__}:halves", cameras=["top"])
    summary = segment_dataset(tmp_path / "seg", cfg, root)
    assert summary["temporal_source"] == "callable"
    for ep, meta in zip(read_segments(tmp_path / "seg"), _sidecar(root), strict=True):
        names = {o["instance_id"]: o["name"] for o in meta["objects"]}
        grasp, place = ep.subtasks
        assert (grasp.start, grasp.end, place.end) == (0, ep.length // 2 - 1, ep.length - 1)
        assert grasp.instruction == f"grasp the {names[1]}" and place.kind == "place"
        assert place.instruction == "put it down" and place.relevant_ids == [1, 2]


def test_callable_segmenter_must_tile_the_episode(tabletop, tmp_path):
    cfg = SegmentConfig(temporal="callable", segmenter=f"{__name__}:overlapping", cameras=["top"])
    with pytest.raises(ValueError, match=r"episode 0: segmenter .*overlapping.* sub-task 1 spans frames 3\.\."):
        segment_dataset(tmp_path / "seg", cfg, tabletop("pick_place"))


def _two_arm_handover(length: int = 120) -> np.ndarray:
    """(T, 14) gym-aloha-like state: grippers at dims 6 (left) and 13 (right), 1 open .. 0 closed; the right arm
    closes at 30, the left at 70, the right opens at 85 (a hand-over); the joints move smoothly."""
    t = np.arange(length)
    state = np.zeros((length, 14))
    state[:, :6] = np.sin(t[:, None] / 20.0 + np.arange(6))
    state[:, 7:13] = np.cos(t[:, None] / 25.0 + np.arange(6))
    state[:, 13] = np.where((t >= 30) & (t < 85), 0.1, 0.95)
    state[:, 6] = np.where(t >= 70, 0.1, 0.95)
    return state


def test_several_arms_cut_the_episode_at_every_arm_s_events():
    """A hand-over: each arm's gripper (its polarity and threshold found from its own values) closes or opens in
    turn; the sub-tasks follow the events in time order and name their arm."""
    from data.segment.temporal import resolve_grippers

    state = _two_arm_handover()
    cfg = SegmentConfig(gripper_dims=[13, 6], arm_names=["right arm", "left arm"], ee_dims=[0, 1, 2])
    rules, line = resolve_grippers(cfg, [state])
    assert [(r.dim, r.closed, r.arm) for r in rules] == [(13, "low", "right arm"), (6, "low", "left arm")]
    assert line.startswith("right arm: gripper: observation.state[13] is closed below")
    objects = [{"instance_id": 1, "name": "red cube"}]
    found = from_heuristic(0, {keys.OBS_STATE: state}, objects, cfg, rules=rules)
    assert [s.kind for s in found] == ["grasp", "grasp", "place"]
    assert [s.instruction for s in found] == ["grasp the red cube with the right arm",
                                              "grasp the red cube with the left arm",
                                              "place the red cube with the right arm"]
    assert found[1].start <= 70 <= found[1].end and found[2].start <= 85 and found[-1].end == len(state) - 1
    # One arm's dimension alone sees only its own events, and names no arm.
    alone = from_heuristic(0, {keys.OBS_STATE: state}, objects, SegmentConfig(gripper_dim=13))
    assert [s.instruction for s in alone] == ["grasp the red cube", "place the red cube"]


@pytest.mark.parametrize(("settings", "message"), [
    ({"gripper_dims": [6, 6]}, "segment.gripper_dims=[6, 6] is invalid; allowed: distinct"),
    ({"gripper_dims": [6, 13], "arm_names": ["left"]}, "segment.arm_names=['left'] is invalid; allowed: one name"),
])
def test_bad_arm_settings_are_one_line(settings, message):
    from data.segment.config import validate_segment

    with pytest.raises(SegmentConfigError, match=re.escape(message)):
        validate_segment(SegmentConfig(**settings))


def test_an_arm_past_the_state_is_named():
    with pytest.raises(SegmentConfigError, match=re.escape("segment.gripper_dims=[6, 20] / segment.ee_dims")):
        from_heuristic(0, {keys.OBS_STATE: np.zeros((5, 14))}, [], SegmentConfig(gripper_dims=[6, 20]))

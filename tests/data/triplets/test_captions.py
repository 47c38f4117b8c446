"""Seed captions: relations are geometrically right, captions name the right objects, bad settings fail."""

import re
import sys
import types

import numpy as np
import pytest

from data.errors import ConfigError
from data.segment.layout import EpisodeSegments, Subtask
from data.triplets.captions import (
    CaptionConfig,
    caption_episode,
    choose_landmarks,
    seed_caption,
    validate_caption_config,
)
from data.triplets.scene_graph import GRIPPER, scene_graph, scene_graph_from_masks

CUBE = (0.045, 0.045, 0.045)
BOWL = (0.15, 0.15, 0.03)
PLATE = (0.14, 0.14, 0.008)


def _obj(iid, name, kind="object", shape=None, size=CUBE):
    return {
        "instance_id": iid,
        "name": name,
        "colour": name.split()[0],
        "shape": shape or name.split()[1],
        "kind": kind,
        "role": "distractor",
        "size": list(size),
    }


# World frame as the top camera sees it: +x right, +y behind (away from the robot).
OBJECTS = [
    _obj(1, "red cube"),
    _obj(2, "blue bowl", "receptacle", "bowl", BOWL),
    _obj(3, "green cylinder", shape="cylinder", size=(0.042, 0.042, 0.05)),
    _obj(4, "yellow cube"),
    _obj(5, "purple sphere", shape="sphere", size=(0.044, 0.044, 0.044)),
]
POSITIONS = np.array(
    [
        [0.10, 0.00, 0.0225],  # red cube
        [-0.10, 0.00, 0.0],  # blue bowl (base on the table)
        [0.10, 0.06, 0.025],  # green cylinder: just behind the red cube
        [-0.10, 0.15, 0.0225],  # yellow cube: behind the bowl
        [0.22, -0.18, 0.022],  # purple sphere: far, front right
    ]
)
GRIPPER_POS = np.array([0.0, -0.10, 0.15])
NAMES = {o["name"] for o in OBJECTS}

GRASP = Subtask(0, "grasp", "grasp the red cube", 0, 4, target_id=1, related_id=0, relevant_ids=[1])
PLACE = Subtask(1, "place", "place the red cube in the blue bowl", 5, 9, target_id=1, related_id=2, relevant_ids=[1, 2])


def _graph(positions=POSITIONS, gripper=GRIPPER_POS, objects=OBJECTS, **kw):
    return scene_graph(objects, positions, gripper, **kw)


def _named(caption: str) -> list[str]:
    """Every "the <colour> <shape>" a caption mentions, in order."""
    return re.findall(r"the ([a-z]+ [a-z]+)", caption)


# --- relations --------------------------------------------------------------------------------------


def test_directions_follow_world_axes():
    g = _graph()
    assert "right" in g.predicates(1, 2) and "left" in g.predicates(2, 1)  # larger x is right of
    assert "behind" in g.predicates(4, 2) and "front" in g.predicates(2, 4)  # larger y is behind
    assert not g.predicates(1, 2) & {"front", "behind"}  # same y: level
    assert "front" in g.predicates(5, 1) and "right" in g.predicates(5, 1)


def test_near_uses_footprint_gap():
    g = _graph()
    assert "near" in g.predicates(1, 3) and "near" in g.predicates(3, 1)  # 6 cm apart, ~1.6 cm gap
    assert "near" not in g.predicates(1, 5)
    far = scene_graph(OBJECTS, POSITIONS, None, near_m=0.0)
    assert "near" not in far.predicates(1, 3)


def test_in_and_on_from_footprint_and_height():
    positions = POSITIONS.copy()
    positions[0] = [-0.11, 0.01, 0.0225]  # red cube resting inside the bowl
    g = _graph(positions)
    assert g.predicates(1, 2) == {"in"}
    assert not g.predicates(2, 1)  # a resting pair has no other relation
    positions[0, 2] = 0.20  # held high above the bowl: over it, not in it
    assert "in" not in _graph(positions).predicates(1, 2)
    # On a plate, and stacked on another cube.
    objects = [_obj(1, "red cube"), _obj(2, "green plate", "receptacle", "plate", PLATE), _obj(3, "blue cube")]
    positions = np.array([[0.0, 0.0, 0.008 + 0.0225], [0.0, 0.0, 0.0], [0.2, 0.0, 0.0225]])
    assert scene_graph(objects, positions, None).predicates(1, 2) == {"on"}
    positions[0] = [0.2, 0.0, 0.045 + 0.0225]
    assert scene_graph(objects, positions, None).predicates(1, 3) == {"on"}
    assert "under" in seed_caption(Subtask(0, "grasp", "", 0, 0, 3), scene_graph(objects, positions, None))


def test_relations_to_gripper():
    g = _graph()
    assert {"right", "behind"} <= g.predicates(1, GRIPPER)  # red cube (0.1, 0) vs gripper (0, -0.1)
    assert "left" in g.predicates(2, GRIPPER)
    above = _graph(gripper=np.array([0.10, 0.0, 0.12]))
    assert above.predicates(1, GRIPPER) == {"under"}
    assert "under the gripper" in seed_caption(GRASP, above)


def test_visible_ids_limit_the_graph():
    g = _graph(visible_ids={1, 2})
    assert g.objects() == [1, 2]


# --- captions ---------------------------------------------------------------------------------------


def test_grasp_caption_golden():
    caption = seed_caption(GRASP, _graph(), max_landmarks=2, mention_gripper=False)
    assert caption == "grasp the red cube, in front of the green cylinder and right of the blue bowl"
    with_gripper = seed_caption(GRASP, _graph(), max_landmarks=2)
    assert with_gripper.startswith("grasp the red cube behind and right of the gripper, ")


def test_place_caption_names_receptacle_first():
    caption = seed_caption(PLACE, _graph(), max_landmarks=3, mention_gripper=False)
    assert caption.startswith("place the red cube in the blue bowl")
    assert "in front of the yellow cube" in caption  # the bowl is in front of the yellow cube
    assert choose_landmarks(PLACE, _graph(), 3)[0] == 2
    assert seed_caption(PLACE, _graph(), max_landmarks=0) == (
        "place the red cube in the blue bowl behind and left of the gripper"
    )  # exact diagonal: two words


@pytest.mark.parametrize("max_landmarks", [0, 1, 2, 3, 4])
@pytest.mark.parametrize("subtask", [GRASP, PLACE])
def test_landmarks_are_real_bounded_and_never_the_target(subtask, max_landmarks):
    g = _graph()
    caption = seed_caption(subtask, g, max_landmarks, mention_gripper=False)
    names = _named(caption)
    assert names[0] == "red cube"
    assert set(names) <= NAMES
    landmarks = choose_landmarks(subtask, g, max_landmarks)
    assert len(landmarks) <= max_landmarks and subtask.target_id not in landmarks
    assert len(set(landmarks)) == len(landmarks)
    landmark_names = [g.name(i) for i in landmarks]
    if subtask.kind == "place":
        # The verb phrase names the receptacle; it is the first landmark whenever there is one.
        assert names[1] == "blue bowl"
        assert names[2:] == landmark_names[1:]
        assert len(names) - 1 <= max(max_landmarks, 1)
    else:
        assert names[1:] == landmark_names  # the caption names exactly its landmarks
        assert len(names) - 1 <= max_landmarks


def test_ambiguous_names_are_not_landmarks():
    objects = OBJECTS + [_obj(6, "green cylinder", shape="cylinder")]
    positions = np.vstack([POSITIONS, [[0.0, 0.19, 0.025]]])
    g = scene_graph(objects, positions, None)
    assert 3 not in choose_landmarks(GRASP, g, 3) and 6 not in choose_landmarks(GRASP, g, 3)


def test_caption_is_deterministic_and_independent_of_metadata_order():
    a = seed_caption(GRASP, _graph())
    assert a == seed_caption(GRASP, _graph())
    assert a == seed_caption(GRASP, _graph(objects=list(reversed(OBJECTS))))


def test_unknown_target_keeps_the_instruction():
    sub = Subtask(0, "move", "move object 9", 0, 0, target_id=9)
    assert seed_caption(sub, _graph()) == "move object 9"


# --- episodes ---------------------------------------------------------------------------------------


def _episode(T=10):
    # The red cube slides right over time, so per-frame captions may change while per-sub-task ones do not.
    positions = np.repeat(POSITIONS[None], T, axis=0)
    positions[:, 0, 0] = np.linspace(-0.05, 0.2, T)
    gripper = np.repeat(GRIPPER_POS[None], T, axis=0)
    ep = EpisodeSegments(3, T, "put the red cube in the blue bowl", [GRASP, PLACE], OBJECTS, "labels")
    return ep, positions, gripper


def test_caption_episode_per_subtask_repeats_first_frame_caption():
    ep, positions, gripper = _episode()
    caps = caption_episode(ep, positions, gripper, None, CaptionConfig(per="subtask"))
    per_frame = caption_episode(ep, positions, gripper, None, CaptionConfig(per="frame"))
    assert len(caps) == len(per_frame) == ep.length
    for sub in ep.subtasks:
        assert set(caps[sub.start : sub.end + 1]) == {per_frame[sub.start]}
    assert len(set(per_frame[GRASP.start : GRASP.end + 1])) > 1
    assert caps[0].startswith("grasp the red cube") and caps[5].startswith("place the red cube in the blue bowl")


def test_caption_episode_masks_decide_visibility():
    ep, positions, gripper = _episode()
    masks = {"top": np.zeros((ep.length, 8, 8), np.uint8)}
    masks["top"][:, 0, :5] = [1, 2, 3, 4, 5]  # one pixel each: below visible_min_px=4
    masks["top"][:, 1:3, 1:3] = 3  # only the green cylinder clears the threshold
    caps = caption_episode(ep, positions, gripper, masks, CaptionConfig(mention_gripper=False))
    assert caps[0] == "grasp the red cube, left of the green cylinder"  # the target is kept though invisible
    assert caps[5] == "place the red cube in the blue bowl, left of the green cylinder"  # related kept


def test_caption_disabled_and_uncovered_frames():
    ep, positions, gripper = _episode(12)  # frames 10, 11 are in no sub-task
    caps = caption_episode(ep, positions, gripper, None, CaptionConfig())
    assert caps[10:] == [ep.instruction] * 2
    assert caption_episode(ep, positions, gripper, None, CaptionConfig(enabled=False)) == [""] * 12


def test_refiner_hook_is_called(monkeypatch):
    calls = []

    def refine(caption, graph):
        calls.append((caption, sorted(graph.objects())))
        return caption.upper()

    module = types.ModuleType("fake_refiner_mod")
    module.refine = refine
    monkeypatch.setitem(sys.modules, "fake_refiner_mod", module)
    ep, positions, gripper = _episode()
    plain = caption_episode(ep, positions, gripper, None, CaptionConfig())
    refined = caption_episode(ep, positions, gripper, None, CaptionConfig(refiner="fake_refiner_mod:refine"))
    assert refined == [c.upper() for c in plain]
    assert [c for c, _ in calls] == [plain[0], plain[5]]  # once per sub-task, with its graph
    assert calls[0][1] == [1, 2, 3, 4, 5]
    module.refine = lambda caption, graph: ""
    with pytest.raises(
        ConfigError, match=r"^triplets.captions.refiner='fake_refiner_mod:refine' returned '' at episode"
    ):
        caption_episode(ep, positions, gripper, None, CaptionConfig(refiner="fake_refiner_mod:refine"))
    with pytest.raises(ConfigError, match=r"^triplets.captions.refiner='no_such_module_xyz:f' cannot be imported"):
        caption_episode(ep, positions, gripper, None, CaptionConfig(refiner="no_such_module_xyz:f"))


# --- 2-D variant ------------------------------------------------------------------------------------


def _mask():
    m = np.zeros((48, 64), np.uint8)
    m[20:28, 10:18] = 1  # red cube, left
    m[18:34, 36:52] = 2  # blue bowl, right
    m[24:28, 40:44] = 4  # yellow cube, drawn inside the bowl's box
    m[2:6, 12:16] = 3  # green cylinder, above the red cube (smaller row)
    return m


def test_scene_graph_from_masks_relations():
    names = {1: "red cube", 2: "blue bowl", 3: "green cylinder", 4: "yellow cube", 5: "absent ball"}
    g = scene_graph_from_masks(_mask(), names, near_px=6.0)
    assert g.frame == "image" and g.objects() == [1, 2, 3, 4]  # no pixels, no node
    assert g.nodes[1].info["area"] == 64 and g.nodes[1].info["bbox"] == (10, 20, 17, 27)
    assert "left" in g.predicates(1, 2) and "right" in g.predicates(2, 1)
    assert "above" in g.predicates(3, 1) and "below" in g.predicates(1, 3)
    assert "overlapping" in g.predicates(4, 2)
    assert "near" not in g.predicates(1, 2)  # 18 empty columns between them
    assert "near" in scene_graph_from_masks(_mask(), names, near_px=20.0).predicates(1, 2)
    caption = seed_caption(Subtask(0, "place", "", 0, 0, 1, 2), g, 3)
    assert caption.startswith("place the red cube on the blue bowl")  # no "kind" metadata: "on"
    assert set(_named(caption)) <= set(names.values())


def test_caption_episode_from_masks_only():
    T = 4
    masks = {"top": np.repeat(_mask()[None], T, axis=0)}
    objects = [
        _obj(1, "red cube"),
        _obj(2, "blue bowl", "receptacle", "bowl", BOWL),
        _obj(3, "green cylinder"),
        _obj(4, "yellow cube"),
    ]
    ep = EpisodeSegments(0, T, "x", [Subtask(0, "grasp", "grasp the red cube", 0, T - 1, 1)], objects, "heuristic")
    caps = caption_episode(ep, None, None, masks, CaptionConfig(max_landmarks=2))
    assert caps == ["grasp the red cube, below the green cylinder and left of the blue bowl"] * T


# --- bad input --------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, setting",
    [
        ({"per": "episode"}, r"triplets.captions.per='episode' is unknown; allowed values: frame, subtask"),
        ({"max_landmarks": -1}, r"triplets.captions.max_landmarks=-1 must be an integer >= 0"),
        ({"near_m": float("nan")}, r"triplets.captions.near_m=nan must be a finite number >= 0"),
        ({"visible_min_px": 0}, r"triplets.captions.visible_min_px=0 must be an integer >= 1"),
        ({"refiner": "no_colon"}, r"triplets.captions.refiner='no_colon' must be 'module:function' or null"),
    ],
)
def test_bad_settings_name_the_setting(kwargs, setting):
    with pytest.raises(ConfigError, match=f"^{setting}$"):
        validate_caption_config(CaptionConfig(**kwargs))
    ep, positions, gripper = _episode()
    with pytest.raises(ConfigError, match=f"^{setting}$"):
        caption_episode(ep, positions, gripper, None, CaptionConfig(**kwargs))


def test_bad_shapes_raise():
    ep, positions, gripper = _episode()
    with pytest.raises(ValueError, match="positions"):
        caption_episode(ep, positions[:-1], gripper, None, CaptionConfig())
    with pytest.raises(ValueError, match="positions"):
        scene_graph(OBJECTS, POSITIONS[:3], None)  # instance 5 has no row
    with pytest.raises(ValueError, match="gripper"):
        caption_episode(ep, positions, gripper[:, :2], None, CaptionConfig())
    with pytest.raises(ValueError, match="masks"):
        caption_episode(ep, positions, gripper, {"top": np.zeros((3, 8, 8), np.uint8)}, CaptionConfig())
    with pytest.raises(ConfigError, match=r"^triplets.captions.camera='wrist' has no masks; cameras: top$"):
        caption_episode(ep, None, None, {"top": np.zeros((10, 8, 8), np.uint8)}, CaptionConfig(camera="wrist"))
    with pytest.raises(ValueError, match="neither"):
        caption_episode(ep, None, gripper, None, CaptionConfig())
    with pytest.raises(ValueError, match="max_landmarks"):
        seed_caption(GRASP, _graph(), max_landmarks=-2)
    bad = POSITIONS.copy()
    bad[0, 0] = np.nan
    with pytest.raises(ValueError, match="instance 1"):
        scene_graph(OBJECTS, bad, None)

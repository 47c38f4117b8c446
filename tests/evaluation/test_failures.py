"""evaluation.failures: a failed episode's cause from its sub-tasks and policy calls, and a layout's look-alike kind.

The records are localisation.jsonl's (tests/evaluation/test_localisation.py writes real ones and reads them back);
here each cause is built from the few fields it is decided on, so every branch is pinned."""

import pytest

from evaluation.failures import CAUSES, LAYOUTS, episode_cause, layout_kind


def _call(kind: str, t: int, cm: list, other: list, ee: list) -> dict:
    return {"kind": kind, "t": t, "cm": cm, "other_cm": other, "ee_cm": ee}


def _episode(success: bool, subtasks: list[bool]) -> dict:
    return {"success": success, "subtask_success": subtasks}


GRASP_ON = [_call("grasp", t, [1.0, None], [12.0, None], [20.0 - 5 * t, None]) for t in range(4)]
GRASP_OFF = [_call("grasp", t, [14.0, None], [1.5, None], [20.0, None]) for t in range(4)]


def _place(cm_bin: float, other_bin: float, ee_object: list[float], ee_bin: list[float]) -> list[dict]:
    return [
        _call("place", 10 + t, [0.3, cm_bin], [12.0, other_bin], [ee_o, ee_b])
        for t, (ee_o, ee_b) in enumerate(zip(ee_object, ee_bin, strict=True))
    ]


@pytest.mark.parametrize(
    ("episode", "calls", "cause"),
    [
        (_episode(True, [True, True]), GRASP_ON, None),
        (_episode(False, [False, False]), GRASP_OFF, "wrong object"),
        (_episode(False, [False, False]), GRASP_ON, "missed grasp"),
        # one glance at another object in four calls is not a wrong object
        (_episode(False, [False, False]), GRASP_ON[:3] + GRASP_OFF[:1], "missed grasp"),
        (_episode(False, [True, False]), GRASP_ON, "never placed"),
        (_episode(False, [True, False]), GRASP_ON + _place(17.0, 0.5, [0.4, 0.4, 6.0], [15, 3, 3]), "wrong receptacle"),
        # the object leaves the gripper 12 cm from the receptacle whose estimate is right
        (_episode(False, [True, False]), GRASP_ON + _place(0.6, 14.0, [0.4, 7.0, 7.0], [20, 12, 12]), "dropped"),
        # released over the receptacle, and still not on it at the end
        (_episode(False, [True, False]), GRASP_ON + _place(0.6, 14.0, [0.4, 0.4, 6.0], [20, 8, 2]), "missed place"),
    ],
)
def test_each_failure_has_one_cause(episode, calls, cause):
    assert episode_cause(episode, calls) == cause
    assert cause is None or cause in CAUSES


def test_a_same_colour_receptacle_is_its_own_layout_kind():
    assert [layout_kind(look) for look in [(0, 2, 0), (1, 0, 0), (0, 0, 1), (2, 1, 1)]] == [
        LAYOUTS[0], LAYOUTS[1], LAYOUTS[2], LAYOUTS[2]
    ]

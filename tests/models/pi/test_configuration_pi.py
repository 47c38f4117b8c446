"""PiConfig: JSON round trip and validation errors that name the offending field and value."""

from __future__ import annotations

import dataclasses
import json

import pytest

from models.pi import ExpertConfig, PiConfig


def test_round_trips_through_asdict_and_json(make_config):
    config = make_config(language={"target_modules": ("q_proj", "v_proj")}, image_size=(64, 64))
    assert isinstance(config.expert, ExpertConfig) and config.flow.num_steps == 4
    assert PiConfig(**dataclasses.asdict(config)) == config
    as_json = json.loads(json.dumps(dataclasses.asdict(config)))
    again = PiConfig(**as_json)
    assert again == config
    # What a resumed run compares: the JSON read back equals asdict() of the rebuilt config (no tuple/list drift).
    assert dataclasses.asdict(again) == as_json
    assert config.action_delta_indices == list(range(8)) and config.use_text


def test_defaults_need_both_backbones_named():
    with pytest.raises(ValueError) as err:
        PiConfig()
    assert "vision.name_or_path must name a model" in str(err.value)
    assert "language.name_or_path must name a model" in str(err.value)


@pytest.mark.parametrize(
    "overrides, message",
    [
        ({"action_dim": 9}, "action_dim=9 must be in [1, max_action_dim=8]"),
        ({"state_dim": 9}, "state_dim=9 must be in [1, max_state_dim=8]"),
        ({"flow": {"num_steps": 0}}, "flow.num_steps must be >= 1"),
        ({"expert": {"width": 64}}, "PiConfig.expert: unknown keys ['width']"),
        ({"language": {"hidden": -1}}, "PiConfig.language: unknown keys ['hidden']"),
        ({"vision": {"mode": "lora"}}, "vision.mode must be one of ('dora', 'frozen', 'full'), got 'lora'"),
        ({"language": {"name_or_path": None}}, "language.name_or_path must name a model or a local folder"),
        ({"n_action_steps": 9}, "n_action_steps must be in [1, chunk_size=8], got 9"),
        ({"expert": {"dim": 30, "n_heads": 4}}, "expert.dim=30 must be divisible by n_heads=4"),
        ({"flow": {"time_min": 1.0}}, "flow.time_min must be in [0, 1), got 1.0"),
        ({"flow": {"draws_per_sample": 0}}, "flow.draws_per_sample must be an integer >= 1"),
        ({"language": {"max_length": 1}}, "language.max_length must be >= 2, got 1"),
        ({"language": {"num_layers": 0}}, "language.num_layers must be None (all) or an integer >= 1, got 0"),
        ({"language": {"fusion": "early"}}, "language.fusion must be one of ['joint', 'late'], got 'early'"),
        ({"vision": {"position_state": True}}, "vision.position_state is the focus backbone's"),
        (
            {"vision": {"backbone": "focus", "position_swap": [0.3, 0.3, 0.3]}, "cameras": ["top", "wrist"]},
            "vision.position_swap must be a share in [0, 1] or a list of one per camera (2), got [0.3, 0.3, 0.3]",
        ),
        (
            {"vision": {"position_swap": 0.3}},
            "vision.position_swap is the focus backbone's (its position tokens and head), got backbone='siglip'",
        ),
        (
            {"vision": {"backbone": "focus", "position_teacher": 1.5}},
            "vision.position_teacher must be in [0, 1], got 1.5",
        ),
        (
            {"vision": {"backbone": "focus", "position_teacher": 0.5, "position_tokens": False}},
            "vision.position_teacher makes position tokens; it needs vision.position_tokens=true",
        ),
        (
            {"vision": {"backbone": "focus", "wrist_ray": "wrist"}, "cameras": ["top", "wrist"]},
            "vision.wrist_ray is the focus backbone's position head reading the state; it needs "
            "vision.backbone=focus and vision.position_state=true, got backbone='focus', position_state=False",
        ),
        (
            {"vision": {"backbone": "focus", "position_state": True, "wrist_ray": "wrist", "table_lift": "top",
                        "table_lift_relative": True}, "cameras": ["top", "wrist"]},
            "vision.table_lift_relative=true reads the gripper's keypoint in the lift's camera: it needs "
            "vision.table_lift set and vision.robot_slot=true, got table_lift='top', robot_slot=False",
        ),
        (
            {"vision": {"backbone": "focus", "position_state": True, "wrist_ray": "wrist", "table_lift": "top",
                        "table_lift_both": True}, "cameras": ["top", "wrist"]},
            "vision.table_lift_both=true keeps the plain lift beside the relative one: it needs "
            "vision.table_lift_relative=true, got table_lift_relative=False",
        ),
        ({"vision": {"gripper_jitter": -0.1}}, "vision.gripper_jitter must be a share in [0, 1], got -0.1"),
        ({"vision": {"gripper_swap": True}}, "vision.gripper_swap must be a share in [0, 1], got True"),
        (
            {"vision": {"backbone": "focus", "robot_window": 0}},
            "vision.robot_window is the gripper slot's soft-argmax window: it needs vision.robot_slot=true, "
            "got robot_slot=False",
        ),
        ({"expert": 3}, "PiConfig.expert must be a ExpertConfig or a mapping, got int"),
    ],
)
def test_invalid_values_raise_naming_them(make_config, overrides, message):
    with pytest.raises(ValueError) as err:
        make_config(**overrides)
    assert message in str(err.value)


def test_every_offending_field_is_reported_at_once(make_config):
    with pytest.raises(ValueError) as err:
        make_config(action_dim=9, flow={"num_steps": 0})
    assert "action_dim=9" in str(err.value) and "flow.num_steps" in str(err.value)


def test_make_policy_rejects_unknown_top_level_keys(make_config):
    from models.policy import make_policy

    config = dataclasses.asdict(make_config())
    with pytest.raises(ValueError, match=r"policy 'pi': unknown config keys \['chunk'\]"):
        make_policy("pi", {**config, "chunk": 5}, None)

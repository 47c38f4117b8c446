"""ActConfig: validation names the offending values; JSON round trip; the annealed mask-loss weight."""

from __future__ import annotations

import dataclasses
import json

import pytest

from models.act import ActConfig, MaskHeadConfig

RAY = {"backbone": "focus", "position_state": True}  # what vision.wrist_ray needs besides a camera


def test_defaults_are_the_paper_setting_and_round_trip_through_json():
    config = ActConfig()
    assert (config.dim_model, config.chunk_size, config.text.mode) == (512, 100, "none")
    assert config.action_delta_indices == list(range(100))
    as_json = json.loads(json.dumps(dataclasses.asdict(config)))
    again = ActConfig(**as_json)
    assert again == config
    # What the loop compares on resume: the JSON read back equals asdict() of the rebuilt config (no tuple/list drift).
    assert dataclasses.asdict(again) == as_json


@pytest.mark.parametrize(
    "overrides, message",
    [
        ({"chunk_size": 0}, "chunk_size must be >= 1, got 0"),
        ({"chunk_size": 10, "n_action_steps": 11}, "n_action_steps must be in [1, chunk_size=10], got 11"),
        ({"dim_model": 30, "n_heads": 4}, "dim_model=30 must be divisible by n_heads=4"),
        ({"cameras": []}, "cameras must name at least one camera"),
        ({"cameras": ["top", "top"]}, "cameras has duplicates"),
        ({"use_bca": True}, "use_bca=True needs text"),
        ({"text": {"mode": "dora"}}, "text.name_or_path must name a model"),
        ({"text": {"mode": "lora"}}, "mode='lora' is unknown"),
        ({"mask": {"schedule": "step"}}, "mask.schedule must be one of"),
        ({"mask": {"warmup": 3}}, "ActConfig.mask: unknown keys ['warmup']"),
        ({"vision": {"tsa_temperature": 0.0}}, "vision.tsa_temperature must be > 0, got 0.0"),
        ({"vision": {"feature_layer": 2}}, "vision.feature_layer must be 3 or 4, got 2"),
        ({"vision": {"norm": "batch"}}, "vision.norm must be one of ['frozen_bn', 'group'], got 'batch'"),
        ({"dropout": 1.0}, "dropout must be in [0, 1), got 1.0"),
        ({"vision": {"tokens": "maps"}}, "vision.tokens must be one of ['all', 'positions'], got 'maps'"),
        ({"vision": {"tokens": "positions"}}, "vision.tokens='positions' reads the focus backbone's position tokens"),
        ({"vision": {"position_from": "pixels"}}, "vision.position_from must be one of ['slots', 'keypoints']"),
        (
            {"cameras": ["top", "wrist"], "vision": {"peak_window": [5]}},
            "vision.peak_window must be an integer >= 0 or a list of one per camera (2), got [5]",
        ),
        ({"vision": {"peak_window": -1}}, "vision.peak_window must be an integer >= 0"),
        (
            {"cameras": ["top", "wrist"], "vision": {"backbone": "focus", "position_swap": [0.3]}},
            "vision.position_swap must be a share in [0, 1] or a list of one per camera (2), got [0.3]",
        ),
        ({"vision": {"backbone": "focus", "position_swap": 1.5}}, "vision.position_swap must be a share in [0, 1]"),
        (
            {"vision": {"position_swap": 0.3}},
            "vision.position_swap is the focus backbone's position head, not 'resnet18'",
        ),
        ({"vision": {"wrist_ray": "wrist"}}, "vision.wrist_ray is the focus backbone's position head reading the"),
        (
            {"cameras": ["top", "wrist"], "vision": {**RAY, "wrist_ray": "w"}},
            "vision.wrist_ray='w' must name one of the cameras ['top', 'wrist']",
        ),
        (
            {"state_dim": 4, "vision": {**RAY, "wrist_ray": "top", "end_effector_dims": [0, 1, 4]}},
            "vision.end_effector_dims must be 3 distinct dims of the state (state_dim 4), got [0, 1, 4]",
        ),
        (
            {"cameras": ["top", "wrist"], "vision": {**RAY, "wrist_ray": "wrist", "wrist_mix": "average"}},
            "vision.wrist_mix must be one of ['gate', 'precision'], got 'average'",
        ),
        (
            {"cameras": ["top", "wrist"], "vision": {**RAY, "table_lift": "top"}},
            "vision.table_lift is a third estimate of the wrist ray's gate: it needs vision.wrist_ray set to another "
            "camera and vision.wrist_mix=gate, got table_lift='top', wrist_ray=None, wrist_mix='gate'",
        ),
        (
            {"cameras": ["top", "wrist"], "vision": {**RAY, "wrist_ray": "wrist", "table_lift": "wrist"}},
            "it needs vision.wrist_ray set to another camera",
        ),
        (
            {"cameras": ["top", "wrist"], "vision": {**RAY, "wrist_ray": "wrist", "wrist_mix": "precision",
                                                     "table_lift": "top"}},
            "and vision.wrist_mix=gate, got table_lift='top', wrist_ray='wrist', wrist_mix='precision'",
        ),
        (
            {"cameras": ["top", "wrist"], "vision": {**RAY, "wrist_ray": "wrist", "table_lift": "side"}},
            "vision.table_lift='side' must name one of the cameras ['top', 'wrist']",
        ),
        (
            {"cameras": ["top", "wrist"], "vision": {**RAY, "wrist_ray": "wrist", "table_lift": "top",
                                                     "table_lift_relative": True}},
            "vision.table_lift_relative=true reads the gripper's keypoint in the lift's camera: it needs "
            "vision.table_lift set and vision.robot_slot=true, got table_lift='top', robot_slot=False",
        ),
        (
            {"cameras": ["top", "wrist"], "vision": {**RAY, "wrist_ray": "wrist", "table_lift": "top",
                                                     "table_lift_both": True}},
            "vision.table_lift_both=true keeps the plain lift beside the relative one: it needs "
            "vision.table_lift_relative=true, got table_lift_relative=False",
        ),
        (
            {"cameras": ["top", "wrist"], "vision": {**RAY, "wrist_ray": "wrist", "table_lift": "top",
                                                     "gripper_jitter": 0.3}},
            "vision.gripper_jitter moves the gripper's keypoint that the relative lift reads: it needs "
            "vision.table_lift_relative=true, got table_lift_relative=False",
        ),
        ({"vision": {"gripper_jitter": 1.5}}, "vision.gripper_jitter must be a share in [0, 1], got 1.5"),
        ({"vision": {"gripper_swap": 2}}, "vision.gripper_swap must be a share in [0, 1], got 2"),
        (
            {"cameras": ["top", "wrist"], "vision": {**RAY, "wrist_ray": "wrist", "table_lift": "top",
                                                     "gripper_swap": 0.5}},
            "vision.gripper_swap gives the relative lift another sample's gripper: it needs "
            "vision.table_lift_relative=true, got table_lift_relative=False",
        ),
        (
            {"vision": {"robot_window": 0}},
            "vision.robot_window is the gripper slot's soft-argmax window: it needs vision.robot_slot=true, "
            "got robot_slot=False",
        ),
        (
            {"vision": {"robot_slot": True, "robot_window": -1}},
            "vision.robot_window must be null (the camera's peak_window) or an integer >= 0 (0 = the whole map), "
            "got -1",
        ),
    ],
)
def test_invalid_values_raise_naming_them(overrides, message):
    with pytest.raises(ValueError) as err:
        ActConfig(**{"chunk_size": 10, "n_action_steps": 10, **overrides})
    assert message in str(err.value)


def test_make_policy_rejects_unknown_names_and_keys():
    from models.policy import make_policy

    with pytest.raises(ValueError, match=r"unknown policy 'diffusion'; known policies: \['act'"):
        make_policy("diffusion", {}, None)
    with pytest.raises(ValueError, match=r"unknown config keys \['chunk'\]"):
        make_policy("act", {"chunk": 5}, None)


@pytest.mark.parametrize("schedule", ["cosine", "linear"])
def test_mask_weight_starts_large_and_decays(schedule):
    m = MaskHeadConfig(lambda_start=2.0, lambda_end=0.2, decay_steps=100, schedule=schedule)
    values = [m.weight(s) for s in range(0, 151, 10)]
    assert values[0] == pytest.approx(2.0) and values[-1] == pytest.approx(0.2)
    assert m.weight(100) == pytest.approx(0.2)
    assert all(a >= b for a, b in zip(values, values[1:], strict=False))
    assert MaskHeadConfig(lambda_start=0.7, schedule="constant").weight(10**6) == 0.7

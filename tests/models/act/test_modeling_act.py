"""ActPolicy: the output contract, the loss on padded chunks, bad input, parameter groups and state-dict round trips."""

from __future__ import annotations

import dataclasses

import pytest
import torch
from safetensors.torch import load_file, save_file

from data.keys import ACTION, OBS_STATE, TASK, image_key
from models.act import ActConfig, ActPolicy
from models.policy import POLICIES, Policy, make_policy

FRAMES = [(0, 0), (1, 6), (2, 10), (0, 11)]  # episodes of length 12, k = 8: 8, 6, 2 and 1 valid steps


def _policy(make_config, episodes, **kw) -> ActPolicy:
    torch.manual_seed(0)
    return ActPolicy(make_config(**kw), episodes.stats())


def test_predict_action_chunk_contract_two_cameras_with_text(make_config, make_episodes):
    episodes = make_episodes(cameras=("top", "wrist"))
    policy = _policy(make_config, episodes, text=True, cameras=["top", "wrist"]).eval()
    batch = episodes.batch(FRAMES, seed=0)
    out = policy.predict_action_chunk(batch)
    assert set(out) == {"action", "valid_prob"}
    assert out["action"].shape == (4, 8, 3) and out["valid_prob"].shape == (4, 8)
    assert ((out["valid_prob"] > 0) & (out["valid_prob"] < 1)).all()
    # Actions come back in the dataset's units: the network's normalised output, unnormalised.
    images, state, texts, _ = policy._inputs(batch)
    raw, _, _ = policy.model(images, state, texts)
    torch.testing.assert_close(out["action"], raw * policy.processor.action_std + policy.processor.action_mean)
    assert isinstance(policy, Policy) and POLICIES["act"] is ActPolicy and policy.name == "act"


def test_loss_ignores_padded_action_values_and_labels_tail_invalid(make_config, episodes):
    policy = _policy(make_config, episodes).train()
    batch = episodes.batch(FRAMES, seed=0)
    garbage = {**batch, ACTION: batch[ACTION].clone()}
    garbage[ACTION][batch["action_is_pad"]] = 1e6  # padded targets must reach neither L1 nor the CVAE encoder
    torch.manual_seed(1)
    loss, metrics = policy(batch, step=0)
    torch.manual_seed(1)
    loss2, metrics2 = policy(garbage, step=0)
    assert metrics == metrics2 and torch.equal(loss, loss2)
    assert set(metrics) >= {"l1", "bce", "kl", "lambda", "loss"} and all(isinstance(v, float) for v in metrics.values())
    assert metrics["lambda"] == policy.config.mask.weight(0)
    expected = metrics["l1"] + metrics["lambda"] * metrics["bce"] + policy.config.kl_weight * metrics["kl"]
    assert metrics["loss"] == pytest.approx(expected, rel=1e-5)


def test_bce_target_is_one_for_real_steps_zero_for_padding(make_config, episodes):
    policy = _policy(make_config, episodes).eval()
    batch = episodes.batch(FRAMES, seed=0)
    images, state, _, _ = policy._inputs(batch)
    _, logits, _ = policy.model(images, state)
    target = (~batch["action_is_pad"]).float()
    bce = torch.nn.functional.binary_cross_entropy_with_logits(logits, target).item()
    with torch.no_grad():
        _, metrics = policy(batch, step=0)
    assert metrics["bce"] == pytest.approx(bce, rel=1e-5)


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda b: b.update({OBS_STATE: b[OBS_STATE][:, :3]}), "'observation.state': expected (B, state_dim=4)"),
        (lambda b: b.pop(image_key("top")), "missing key 'observation.images.top'"),
        (lambda b: b.update({image_key("top"): b[image_key("top")][..., :32]}), "'observation.images.top': expected"),
        (lambda b: b.update({ACTION: b[ACTION][:, :5]}), "'action': expected shape (4, 8, 3), got (4, 5, 3)"),
        (lambda b: b.pop("action_is_pad"), "missing key 'action_is_pad'"),
        (lambda b: b.pop(TASK), "missing key 'task'"),
        (lambda b: b.update({TASK: "pick"}), "'task': expected a list of 4 strings"),
    ],
)
def test_bad_input_raises_naming_the_key(make_config, episodes, mutate, message):
    policy = _policy(make_config, episodes, text=True)
    batch = episodes.batch(FRAMES, seed=0)
    mutate(batch)
    with pytest.raises(ValueError) as err:
        policy(batch, step=0)
    assert message in str(err.value)


def test_bad_stats_raise_naming_the_key(make_config, episodes):
    stats = episodes.stats()
    stats[ACTION]["std"] = [1.0, 1.0]
    with pytest.raises(ValueError, match=r"stats\['action'\]\['std'\] has 2 values, expected action dim 3"):
        ActPolicy(make_config(), stats)
    with pytest.raises(ValueError, match="stats lack 'observation.state'"):
        ActPolicy(make_config(), {ACTION: episodes.stats()[ACTION]})


def test_parameter_groups_split_trainable_parameters(make_config, episodes):
    policy = _policy(make_config, episodes, text=True)
    groups = policy.parameter_groups()
    backbone, other = {id(p) for p in groups["backbone"]}, {id(p) for p in groups["other"]}
    assert backbone and other and not backbone & other
    assert backbone | other == {id(p) for p in policy.parameters() if p.requires_grad}
    assert backbone == {id(p) for p in policy.model.vision.trunk.parameters() if p.requires_grad}
    # DoRA: the text model's base weights are frozen, only adapters (and the projection) train.
    text_trainable = [n for n, p in policy.model.text.named_parameters() if p.requires_grad]
    assert text_trainable and all("lora_" in n or n.startswith("proj.") for n in text_trainable), text_trainable

    loss, _ = policy(episodes.batch(FRAMES, seed=0), step=0)
    loss.backward()
    for name in ("model.vision.trunk.conv1.weight", "model.mask_head.weight", "model.vision.tsa.alpha"):
        grad = policy.get_parameter(name).grad
        assert grad is not None and grad.abs().sum() > 0, name
    assert any(p.grad is not None and p.grad.abs().sum() > 0 for n, p in policy.named_parameters() if "lora_B" in n)


@pytest.mark.parametrize(("feature_layer", "norm"), [(4, "frozen_bn"), (3, "group")])
def test_state_dict_round_trip_through_safetensors(make_config, episodes, tmp_path, feature_layer, norm):
    policy = _policy(make_config, episodes, text=True, vision={"feature_layer": feature_layer, "norm": norm})
    # One optimiser step so that no parameter still sits at its initial value (e.g. DoRA's lora_B = 0).
    loss, _ = policy(episodes.batch(FRAMES, seed=0), step=0)
    loss.backward()
    torch.optim.SGD(policy.parameters(), lr=0.1).step()
    save_file(policy.state_dict(), tmp_path / "model.safetensors")
    assert {"processor.action_mean", "processor.state_std"} <= set(policy.state_dict())

    config_dict = dataclasses.asdict(policy.config)
    assert ActConfig(**config_dict) == policy.config
    torch.manual_seed(123)  # a different init: everything must come from the file
    fresh = make_policy("act", config_dict, stats=None)
    missing, unexpected = fresh.load_state_dict(load_file(tmp_path / "model.safetensors"))
    assert not missing and not unexpected
    assert any(k.startswith("model.vision.trunk.layer4.") for k in policy.state_dict()) == (feature_layer == 4)

    batch = episodes.batch(FRAMES, seed=1)
    a, b = policy.eval().predict_action_chunk(batch), fresh.eval().predict_action_chunk(batch)
    assert torch.equal(a["action"], b["action"]) and torch.equal(a["valid_prob"], b["valid_prob"])


def test_select_action_serves_n_action_steps_then_replans(make_config, episodes, monkeypatch):
    policy = _policy(make_config, episodes, n_action_steps=3).eval()
    calls = []
    original = policy.predict_action_chunk
    monkeypatch.setattr(policy, "predict_action_chunk", lambda b: calls.append(1) or original(b))
    batch = episodes.batch(FRAMES, seed=0)
    chunk = original(batch)
    for i in range(3):
        step = policy.select_action(batch)
        assert step["action"].shape == (4, 3) and step["valid_prob"].shape == (4,)
        torch.testing.assert_close(step["action"], chunk["action"][:, i])
    assert len(calls) == 1
    policy.select_action(batch)
    assert len(calls) == 2
    policy.reset()
    policy.select_action(batch)
    assert len(calls) == 3


def test_without_mask_head_every_step_is_valid(make_config, episodes):
    policy = _policy(make_config, episodes, mask={"enabled": False}).eval()
    out = policy.predict_action_chunk(episodes.batch(FRAMES, seed=0))
    assert torch.equal(out["valid_prob"], torch.ones(4, 8))


def test_focus_act_trains_its_localisation_and_the_position_teacher_needs_positions(make_config, episodes):
    from data.keys import FOCUS_POSITIONS

    focus = {"backbone": "focus", "channels": 16, "map_pool": 4, "position_teacher": 0.5}
    policy = _policy(make_config, episodes, vision=focus, localization={"enabled": True}).train()
    batch = episodes.focus_batch(FRAMES, seed=0)
    loss, metrics = policy(batch, step=0)
    assert torch.isfinite(loss) and {"loc_ce", "loc_px", "loc_pos"} <= set(metrics)
    loss.backward()
    assert policy.model.vision.position_head[0].weight.grad.abs().sum() > 0  # the head learns from the positions
    without = {k: v for k, v in batch.items() if k != FOCUS_POSITIONS}
    with pytest.raises(ValueError, match="vision.position_teacher=0.5 needs the true object positions"):
        policy(without, step=0)
    # At run time nothing privileged is read: the chunk comes from pixels, state and text alone.
    policy.eval()
    out = policy.predict_action_chunk(episodes.batch(FRAMES, seed=0))
    assert out["action"].shape == (4, 8, 3)


@pytest.mark.parametrize(
    ("mix", "lift", "relative", "both"),
    [
        ("gate", None, False, False), ("precision", None, False, False), ("gate", "top", False, False),
        ("gate", "top", True, False), ("gate", "top", True, True),
    ],
)  # fmt: skip
def test_a_wrist_ray_focus_act_trains_both_estimates_and_predicts_from_pixels(
    make_config, make_episodes, mix, lift, relative, both
):
    episodes = make_episodes(cameras=("top", "wrist"))
    focus = {"backbone": "focus", "channels": 16, "map_pool": 4, "position_state": True, "wrist_ray": "wrist"}
    # relative: the lift read against the gripper's slot, which robot_slot adds; both: the plain lift beside it, and
    # the gripper keypoint it reads jittered in training; relative alone: another as-rendered sample's gripper in it
    jitter = 0.3 if both else 0.0
    swap = 0.5 if relative and not both else 0.0
    lifted = {"table_lift": lift, "table_lift_relative": relative, "robot_slot": relative, "table_lift_both": both,
              "gripper_jitter": jitter, "gripper_swap": swap}  # fmt: skip
    policy = _policy(
        make_config, episodes, cameras=["top", "wrist"], localization={"enabled": True},
        vision={**focus, "wrist_mix": mix, **lifted},
    ).train()  # fmt: skip
    assert policy.model.vision.wrist.camera == 1 and policy.model.vision.wrist.mix == mix
    batch = episodes.focus_batch(FRAMES, seed=0)
    if swap:  # the training set says which samples are as rendered; a batch without that is refused by name
        from data.keys import FRAME_AS_RENDERED

        with pytest.raises(ValueError, match="vision.gripper_swap=0.5 pairs samples whose frames are as rendered"):
            policy(batch, step=0)
        with torch.no_grad():
            policy.eval()(batch, step=0)  # validation batches carry no such key, and need none
        policy.train()
        batch[FRAME_AS_RENDERED] = torch.ones(len(FRAMES), dtype=torch.bool)
    loss, metrics = policy(batch, step=0)
    assert {"loc_pos", "loc_pos_head", "loc_pos_wrist", "wrist_gate"} <= set(metrics)
    assert ("loc_pos_nll" in metrics) == (mix == "precision")
    assert ("loc_pos_lift" in metrics) == ("lift_gate" in metrics) == (lift is not None)
    loss.backward()
    wrist = policy.model.vision.wrist
    assert wrist.ray[0].weight.grad.abs().sum() > 0 and wrist.gate[0].weight.grad.abs().sum() > 0
    assert wrist.ee_scale.grad.abs().sum() > 0
    if lift is not None:  # the top camera (cameras[0]) feeds the lift
        assert wrist.lift.camera == 0 and wrist.lift.mlp[0].weight.grad.abs().sum() > 0
        assert wrist.lift.relative == relative and (not relative or wrist.lift.ee_scale.grad.abs().sum() > 0)
        assert wrist.gripper_swap == swap
    assert ("loc_pos_lift_plain" in metrics) == ("lift_plain_gate" in metrics) == (wrist.plain_lift is not None) == both
    if both:
        assert wrist.plain_lift.mlp[0].weight.grad.abs().sum() > 0 and wrist.gripper_jitter == jitter
    policy.eval()
    out = policy.predict_action_chunk(episodes.batch(FRAMES, seed=0))
    assert out["action"].shape == (4, 8, 3)


def test_referrals_train_the_heat_maps_on_the_named_object_under_its_own_instruction(make_config, episodes):
    from data.keys import FOCUS_REFERRAL_TASK, focus_referral_key

    focus = {"backbone": "focus", "channels": 16, "map_pool": 4, "position_teacher": 0.0}
    policy = _policy(make_config, episodes, text=True, vision=focus, localization={"enabled": True}).train()
    batch = episodes.focus_batch(FRAMES, seed=0)
    b = batch[ACTION].shape[0]
    referral = torch.zeros(b, 2, 64, 64, dtype=torch.uint8)
    referral[:, 0, 40:50, 40:50] = 1
    with_referral = {**batch, FOCUS_REFERRAL_TASK: ["grasp the green cube", "", "grasp the red sphere", ""],
                     focus_referral_key("top"): referral}  # fmt: skip
    torch.manual_seed(0)
    plain_loss, plain = policy(batch, step=0)
    torch.manual_seed(0)
    loss, metrics = policy(with_referral, step=0)
    assert {"loc_ref_ce", "loc_ref_px"} <= set(metrics) and "loc_ref_ce" not in plain
    assert loss > plain_loss  # the referral's term is added to the rest, which it leaves as it was
    assert metrics["loc_ce"] == pytest.approx(plain["loc_ce"])
    # Only the rows that carry a referral count: a mask under an empty referral changes nothing.
    moved = referral.clone()
    moved[1, 0, 0:10, 0:10] = 1
    torch.manual_seed(0)
    again, _ = policy({**with_referral, focus_referral_key("top"): moved}, step=0)
    assert again.item() == pytest.approx(loss.item())
    (loss - plain_loss).backward()  # the referral's term alone reaches the FiLM layers, through its own instruction
    assert policy.model.vision.backbone.film2.proj.weight.grad.abs().sum() > 0
    # No referral in the batch: nothing added.
    torch.manual_seed(0)
    none, none_metrics = policy({**with_referral, FOCUS_REFERRAL_TASK: [""] * b}, step=0)
    assert none.item() == pytest.approx(plain_loss.item()) and "loc_ref_ce" not in none_metrics

"""PiPolicy: the output contract, one prefix per chunk, the loss on padded chunks, the prefix's attention, adapter
modes, state-dict round trips and clear errors for bad input and bad backbones."""

from __future__ import annotations

import dataclasses

import pytest
import torch
import torch.nn.functional as F
from safetensors.torch import load_file, save_file

from data.keys import ACTION, OBS_STATE, TASK
from models.pi import PiPolicy
from models.pi.prefix import resize_with_pad
from models.policy import POLICIES, Policy, make_policy

FRAMES = [(0, 0), (1, 6), (2, 10), (0, 11)]  # episodes of length 12, k = 8: 8, 6, 2 and 1 valid steps
IMAGE_TOKENS = 16  # the tiny tower: 32 x 32 input, 8-pixel patches


def _noise(batch_size: int = 4, seed: int = 7) -> torch.Tensor:
    """A fixed (B, k, max_action_dim) starting noise for the sampler."""
    return torch.randn(batch_size, 8, 8, generator=torch.Generator().manual_seed(seed))


def _steps(policy, batch, n: int = 3, lr: float = 1e-2) -> None:
    groups = policy.parameter_groups()
    opt = torch.optim.AdamW(groups["backbone"] + groups["other"], lr=lr, weight_decay=0.0)
    policy.train()
    for step in range(n):
        loss, _ = policy(batch, step)
        opt.zero_grad()
        loss.backward()
        opt.step()


def _one_observation_twice(episodes) -> tuple[list[torch.Tensor], torch.Tensor]:
    """The same image and state twice, for prefixes that differ only in their instruction."""
    batch = episodes.batch([(0, 0)], seed=0)
    return [batch["observation.images.top"].repeat(2, 1, 1, 1)], batch["observation.state"].repeat(2, 1)


def _counting_hooks(policy) -> dict[str, int]:
    counts = {"prefix": 0, "expert": 0}
    for name in counts:
        getattr(policy.model, name).register_forward_hook(
            lambda m, a, o, name=name: counts.__setitem__(name, counts[name] + 1)
        )
    return counts


def test_predict_action_chunk_contract(make_config, make_policy_for, episodes):
    policy = make_policy_for(make_config()).eval()
    batch = episodes.batch(FRAMES, seed=0)
    out = policy.predict_action_chunk(batch, noise=_noise())
    assert set(out) == {"action", "valid_prob"}
    assert out["action"].shape == (4, 8, 3) and out["valid_prob"].shape == (4, 8)
    assert ((out["valid_prob"] > 0) & (out["valid_prob"] < 1)).all()
    # Actions come back in the dataset's units: the sampler's normalised output (first action_dim dims), unnormalised.
    images, state, texts, _ = policy._inputs(batch)
    with torch.no_grad():
        raw, logits = policy.model.sample(images, state, texts, _noise())
    assert raw.shape == (4, 8, 8)
    p = policy.processor
    torch.testing.assert_close(out["action"], raw[..., :3] * p.action_std + p.action_mean)
    torch.testing.assert_close(out["valid_prob"], torch.sigmoid(logits))
    assert not torch.allclose(p.action_std, torch.ones(3))  # the check above would not see a missing unnormalise
    assert isinstance(policy, Policy) and POLICIES["pi"] is PiPolicy and policy.name == "pi"


def test_same_noise_same_chunk_other_noise_other_chunk(make_config, make_policy_for, episodes):
    policy = make_policy_for(make_config()).eval()
    batch = episodes.batch(FRAMES, seed=0)
    a = policy.predict_action_chunk(batch, noise=_noise(seed=1))
    b = policy.predict_action_chunk(batch, noise=_noise(seed=1))
    c = policy.predict_action_chunk(batch, noise=_noise(seed=2))
    assert torch.equal(a["action"], b["action"]) and torch.equal(a["valid_prob"], b["valid_prob"])
    assert not torch.allclose(a["action"], c["action"])


def test_prefix_runs_once_per_chunk(make_config, make_policy_for, episodes):
    """flow.num_steps = 5: one prefix pass, 5 Euler steps + 1 mask-head read of the expert."""
    policy = make_policy_for(make_config(flow={"num_steps": 5})).eval()
    counts = _counting_hooks(policy)
    policy.predict_action_chunk(episodes.batch(FRAMES, seed=0))
    assert counts == {"prefix": 1, "expert": 6}


def test_select_action_serves_the_chunk_and_replans_every_n_action_steps(make_config, make_policy_for, episodes):
    policy = make_policy_for(make_config(n_action_steps=3)).eval()
    batch = episodes.batch(FRAMES, seed=0)
    torch.manual_seed(5)
    chunk = policy.predict_action_chunk(batch)
    counts = _counting_hooks(policy)
    policy.reset()
    torch.manual_seed(5)
    for i in range(2 * 3):
        step = policy.select_action(batch)
        assert step["action"].shape == (4, 3) and step["valid_prob"].shape == (4,)
        if i < 3:
            torch.testing.assert_close(step["action"], chunk["action"][:, i])
            torch.testing.assert_close(step["valid_prob"], chunk["valid_prob"][:, i])
    assert counts["prefix"] == 2 and counts["expert"] == 2 * (4 + 1)


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda b: b.pop(TASK), "missing key 'task' (the policy reads the instruction)"),
        (lambda b: b.update({OBS_STATE: b[OBS_STATE][:, :3]}), "'observation.state': expected (B, state_dim=4)"),
        (lambda b: b.update({ACTION: b[ACTION][:, :5]}), "'action': expected shape (4, 8, 3), got (4, 5, 3)"),
    ],
)
def test_bad_input_raises_naming_the_key(make_config, make_policy_for, episodes, mutate, message):
    policy = make_policy_for(make_config())
    batch = episodes.batch(FRAMES, seed=0)
    mutate(batch)
    with pytest.raises(ValueError) as err:
        policy(batch, step=0)
    assert message in str(err.value)


def test_parameter_groups_split_trainable_parameters(make_config, make_policy_for):
    policy = make_policy_for(make_config())
    groups = policy.parameter_groups()
    backbone, other = {id(p) for p in groups["backbone"]}, {id(p) for p in groups["other"]}
    assert backbone and other and not backbone & other
    assert len(backbone) == len(groups["backbone"]) and len(other) == len(groups["other"])
    assert backbone | other == {id(p) for p in policy.parameters() if p.requires_grad}
    # vision mode "full": the whole tower is the backbone; the DoRA adapters of the LM train at the head's rate.
    assert backbone == {id(p) for p in policy.model.prefix.vision.parameters()}
    lora = {id(p) for n, p in policy.model.prefix.language.named_parameters() if "lora_" in n}
    assert lora and lora <= other
    assert {id(p) for p in policy.model.expert.parameters()} <= other


def test_parameter_groups_with_both_backbones_full_and_frozen(make_config, make_policy_for):
    policy = make_policy_for(make_config(language={"mode": "full"}))
    prefix = policy.model.prefix
    backbone = {id(p) for p in policy.parameter_groups()["backbone"]}
    assert backbone == {id(p) for p in [*prefix.vision.parameters(), *prefix.language.parameters()]}

    frozen = make_policy_for(make_config(vision={"mode": "frozen"}, language={"mode": "frozen"}))
    groups = frozen.parameter_groups()
    assert groups["backbone"] == []
    assert {id(p) for p in groups["other"]} == {id(p) for p in frozen.parameters() if p.requires_grad}
    assert not any(p.requires_grad for p in frozen.model.prefix.language.parameters())


def test_loss_ignores_padded_action_values(make_config, make_policy_for, episodes):
    """Targets at padded steps set to 1e6 change neither the loss nor any metric (same seed for t and noise)."""
    policy = make_policy_for(make_config()).train()
    batch = episodes.batch(FRAMES, seed=0)
    garbage = {**batch, ACTION: batch[ACTION].clone()}
    garbage[ACTION][batch["action_is_pad"]] = 1e6
    torch.manual_seed(1)
    loss, metrics = policy(batch, step=0)
    torch.manual_seed(1)
    loss2, metrics2 = policy(garbage, step=0)
    assert set(metrics) == {"flow", "bce", "mask_acc", "loss", "lambda"}
    assert all(isinstance(v, float) for v in metrics.values())
    assert metrics == metrics2 and torch.equal(loss, loss2)


def test_several_flow_draws_share_one_prefix_and_give_the_repeated_batch_s_loss(make_config, make_policy_for, episodes):
    """flow.draws_per_sample=3: the prefix runs once on the 4 samples, and the loss and its metrics are those of the
    batch holding every sample 3 times in a row (same weights, same RNG for the times and the noise)."""
    n = 3
    batch = episodes.batch(FRAMES, seed=0)
    repeated = {
        key: value.repeat_interleave(n, dim=0) if torch.is_tensor(value) else [v for v in value for _ in range(n)]
        for key, value in batch.items()
    }
    shared = make_policy_for(make_config(flow={"draws_per_sample": n})).train()
    single = make_policy_for(make_config()).train()
    prefix_batch: list[int] = []
    shared.model.prefix.register_forward_hook(lambda m, args, out: prefix_batch.append(out[0].shape[0]))
    torch.manual_seed(1)
    loss, metrics = shared(batch, step=0)
    torch.manual_seed(1)
    loss_repeated, metrics_repeated = single(repeated, step=0)
    assert prefix_batch == [len(FRAMES)]
    assert loss.item() == pytest.approx(loss_repeated.item(), rel=1e-5)
    assert metrics == pytest.approx(metrics_repeated, rel=1e-5)
    # Not one draw counted three times: the three draws differ, so one draw per sample gives another loss.
    torch.manual_seed(1)
    assert abs(single(batch, step=0)[0].item() - loss.item()) > 1e-4


def test_no_gradient_reaches_padded_action_values(make_config, make_policy_for, episodes):
    policy = make_policy_for(make_config()).train()
    batch = episodes.batch(FRAMES, seed=0)
    action = batch[ACTION].clone().requires_grad_(True)
    torch.manual_seed(1)
    loss, _ = policy({**batch, ACTION: action}, step=0)
    loss.backward()
    is_pad = batch["action_is_pad"]
    assert action.grad[~is_pad].abs().sum() > 0  # the real steps are targets
    assert torch.equal(action.grad[is_pad], torch.zeros_like(action.grad[is_pad]))


def test_bce_and_mask_accuracy_use_real_steps_as_positives(make_config, make_policy_for, episodes):
    policy = make_policy_for(make_config()).train()
    batch = episodes.batch(FRAMES, seed=0)
    seen = []
    policy.model.expert.register_forward_hook(lambda m, a, out: seen.append(out[1].detach()))
    loss, metrics = policy(batch, step=50)
    assert len(seen) == 1
    logits, valid = seen[0], (~batch["action_is_pad"]).float()
    assert metrics["bce"] == pytest.approx(F.binary_cross_entropy_with_logits(logits, valid).item(), rel=1e-5)
    assert metrics["mask_acc"] == pytest.approx(((logits > 0).float() == valid).float().mean().item())
    # Not the reversed labels: the two BCEs differ on this batch (8 + 6 + 2 + 1 of 32 steps are real).
    assert abs(F.binary_cross_entropy_with_logits(logits, 1 - valid).item() - metrics["bce"]) > 1e-3
    lam = policy.config.mask.weight(50)
    assert metrics["lambda"] == lam and 0.5 < lam < 1.0
    assert metrics["loss"] == pytest.approx(metrics["flow"] + lam * metrics["bce"], rel=1e-5)
    assert loss.item() == pytest.approx(metrics["loss"], rel=1e-6)


def test_without_mask_head_every_step_is_valid(make_config, make_policy_for, episodes):
    policy = make_policy_for(make_config(mask={"enabled": False}))
    batch = episodes.batch(FRAMES, seed=0)
    assert policy.model.expert.mask_head is None
    _, metrics = policy(batch, step=0)
    assert metrics["bce"] == 0.0 and metrics["loss"] == pytest.approx(metrics["flow"])
    out = policy.eval().predict_action_chunk(batch)
    assert torch.equal(out["valid_prob"], torch.ones(4, 8))


def test_dora_trains_only_the_language_adapters(make_config, make_policy_for, episodes):
    policy = make_policy_for(make_config())
    language = policy.model.prefix.language
    named = dict(language.named_parameters())
    assert any("lora_magnitude_vector" in n for n in named)  # DoRA, not plain LoRA
    assert all(("lora_" in n) == p.requires_grad for n, p in named.items()), "only adapters may train"
    before = {n: p.detach().clone() for n, p in named.items()}
    vision_before = {n: p.detach().clone() for n, p in policy.model.prefix.vision.named_parameters()}
    _steps(policy, episodes.batch(FRAMES, seed=0))
    base = [n for n in named if "lora_" not in n]
    assert base and all(torch.equal(named[n], before[n]) for n in base), "an LM base weight changed"
    assert any(not torch.equal(named[n], before[n]) for n in named if "lora_B" in n)
    assert any(not torch.equal(named[n], before[n]) for n in named if "lora_magnitude_vector" in n)
    vision = dict(policy.model.prefix.vision.named_parameters())
    assert any(not torch.equal(vision[n], p) for n, p in vision_before.items())  # mode "full" trains the tower


def test_frozen_language_model_does_not_change_but_the_expert_does(make_config, make_policy_for, episodes):
    policy = make_policy_for(make_config(language={"mode": "frozen"}))
    language, expert = policy.model.prefix.language, policy.model.expert
    policy.train()
    assert not language.training and expert.training
    lm_before = {n: p.detach().clone() for n, p in language.named_parameters()}
    expert_before = {n: p.detach().clone() for n, p in expert.named_parameters()}
    _steps(policy, episodes.batch(FRAMES, seed=0))
    assert all(torch.equal(p, lm_before[n]) for n, p in language.named_parameters())
    assert all(p.grad is None for p in language.parameters())
    changed = [n for n, p in expert.named_parameters() if not torch.equal(p, expert_before[n])]
    assert "velocity_head.weight" in changed and "mask_head.weight" in changed


def test_state_dict_round_trip_through_safetensors(make_config, make_policy_for, episodes, tmp_path):
    policy = make_policy_for(make_config())
    _steps(policy, episodes.batch(FRAMES, seed=0), n=2)  # so that DoRA's lora_B is no longer at its zero init
    save_file(policy.state_dict(), tmp_path / "model.safetensors")
    assert {"processor.action_mean", "processor.state_std"} <= set(policy.state_dict())

    config_dict = dataclasses.asdict(policy.config)
    torch.manual_seed(123)  # a different init: everything must come from the file (and the backbone folders)
    fresh = make_policy("pi", config_dict, None)
    missing, unexpected = fresh.load_state_dict(load_file(tmp_path / "model.safetensors"))
    assert not missing and not unexpected

    batch = episodes.batch(FRAMES, seed=1)
    a = policy.eval().predict_action_chunk(batch, noise=_noise())
    b = fresh.eval().predict_action_chunk(batch, noise=_noise())
    assert torch.equal(a["action"], b["action"]) and torch.equal(a["valid_prob"], b["valid_prob"])


def test_causal_prefix_puts_text_last_and_ignores_padding(make_config, make_policy_for, episodes):
    """Llama is causal: the image and state tokens do not see the text; padding changes no real token."""
    prefix = make_policy_for(make_config()).eval().model.prefix
    images, state = _one_observation_twice(episodes)
    with torch.no_grad():
        memory, pad = prefix(images, state, ["pick the red cube", "open the box"])
        alone, alone_pad = prefix([images[0][1:]], state[1:], ["open the box"])
    n = IMAGE_TOKENS + 1
    assert memory.shape == (2, n + 4, 32) and pad.dtype == torch.bool
    assert pad.tolist() == [[False] * (n + 4), [False] * (n + 3) + [True]]
    assert alone.shape == (1, n + 3, 32) and not alone_pad.any()
    torch.testing.assert_close(memory[0, :n], memory[1, :n])  # same images and state, different text
    torch.testing.assert_close(memory[1, : n + 3], alone[0], atol=1e-5, rtol=1e-5)


def test_bidirectional_language_model_lets_images_see_the_text(make_config, make_policy_for, episodes, tiny_bert_path):
    """A BERT prefix: image tokens depend on the instruction; the full policy runs on it."""
    policy = make_policy_for(make_config(language={"name_or_path": tiny_bert_path})).eval()
    images, state = _one_observation_twice(episodes)
    with torch.no_grad():
        memory, pad = policy.model.prefix(images, state, ["pick the red cube", "open the box"])
    n = IMAGE_TOKENS + 1
    assert pad[1].tolist() == [False] * (n + 3) + [True]
    assert not torch.allclose(memory[0, :n], memory[1, :n], atol=1e-4)
    out = policy.predict_action_chunk(episodes.batch(FRAMES, seed=0), noise=_noise())
    assert out["action"].shape == (4, 8, 3) and torch.isfinite(out["action"]).all()


def _language_batches(policy) -> list[int]:
    """The batch size of every language-model call from now on."""
    sizes: list[int] = []
    policy.model.prefix.language.register_forward_hook(
        lambda m, args, kwargs, out: sizes.append(kwargs["input_ids"].shape[0]), with_kwargs=True
    )
    return sizes


@pytest.mark.parametrize("model_path", ["tiny_llama_path", "tiny_bert_path"])
def test_late_fusion_puts_the_instruction_s_own_states_beside_the_image_tokens(
    make_config, make_policy_for, episodes, request, model_path
):
    """language.fusion=late: the memory is [image tokens, state, the language model's hidden states of the
    instruction alone], the image tokens no longer depend on the text (SigLIP path), and the model runs once per
    distinct instruction of a batch."""
    path = request.getfixturevalue(model_path)
    policy = make_policy_for(make_config(language={"name_or_path": path, "fusion": "late"})).eval()
    prefix = policy.model.prefix
    sizes = _language_batches(policy)
    images, state = _one_observation_twice(episodes)
    texts = ["pick the red cube", "open the box", "pick the red cube"]
    images, state = [torch.cat([images[0], images[0][:1]])], torch.cat([state, state[:1]])
    with torch.no_grad():
        memory, pad = prefix(images, state, texts)
        assert sizes == [2]  # two distinct instructions
        ids = prefix.tokenize(["open the box"])[0]
        alone = prefix.language(input_ids=ids, output_hidden_states=True).hidden_states[-1]
    n = IMAGE_TOKENS + 1
    assert memory.shape == (3, n + 4, 32)
    assert pad.tolist()[1] == [False] * (n + 3) + [True]
    torch.testing.assert_close(memory[0, :n], memory[1, :n])  # same images and state, different text
    torch.testing.assert_close(memory[0], memory[2])
    torch.testing.assert_close(memory[1, n : n + 3], alone[0], atol=1e-5, rtol=1e-5)
    out = policy.predict_action_chunk(episodes.batch(FRAMES, seed=0), noise=_noise())
    assert out["action"].shape == (4, 8, 3) and torch.isfinite(out["action"]).all()


def test_late_fusion_with_a_frozen_language_model_caches_each_instruction_and_gives_the_uncached_loss(
    make_config, make_policy_for, episodes
):
    """A frozen language model under late fusion runs once per instruction for the run (training included): the
    second batch's loss, from the cached states, is the loss computed afresh, and loading weights forgets them."""
    policy = make_policy_for(make_config(language={"mode": "frozen", "fusion": "late"}, vision={"backbone": "focus"}))
    policy.train()
    sizes = _language_batches(policy)
    batch = episodes.batch(FRAMES, seed=0)
    distinct = len(set(batch["task"]))
    torch.manual_seed(1)
    first, _ = policy(batch, step=0)
    torch.manual_seed(1)
    cached, _ = policy(batch, step=0)
    assert sizes == [distinct]  # the second call read the cache
    policy.load_state_dict(policy.state_dict())
    torch.manual_seed(1)
    fresh, _ = policy(batch, step=0)
    assert sizes == [distinct, distinct]
    assert torch.equal(first, cached) and torch.equal(first, fresh)
    fresh.backward()
    assert all(p.grad is None for p in policy.model.prefix.language.parameters())


def test_focus_pi_takes_act_s_position_teacher_and_state_and_reads_nothing_privileged_at_run_time(
    make_config, make_policy_for, episodes
):
    """vision.position_teacher / position_state as ACT's: a taught sample's position tokens are the true positions
    (moving them moves the flow loss, which they cannot move untaught), the position head reads the state, and at
    run time the chunk comes from pixels, state and text alone."""
    from data.keys import FOCUS_POSITIONS

    def policy_with(teacher: float):
        vision = {
            "backbone": "focus",
            "channels": 16,
            "map_pool": 4,
            "position_teacher": teacher,
            "position_state": True,
        }
        return make_policy_for(make_config(vision=vision, localization={"enabled": True})).train()

    batch = episodes.focus_batch(FRAMES, seed=0)
    moved = {**batch, FOCUS_POSITIONS: batch[FOCUS_POSITIONS] + 0.05}

    def flows(policy) -> tuple[float, float]:
        out = []
        for b in (batch, moved):
            torch.manual_seed(0)
            out.append(policy(b, step=0)[1]["flow"])
        return out[0], out[1]

    taught, untaught = policy_with(1.0), policy_with(0.0)
    assert flows(untaught)[0] == flows(untaught)[1]
    assert flows(taught)[0] != flows(taught)[1]
    torch.manual_seed(0)
    loss, metrics = taught(batch, step=0)
    assert {"loc_ce", "loc_px", "loc_pos"} <= set(metrics)
    loss.backward()
    head = taught.model.prefix.vision.position_head[0].weight
    assert head.shape[1] > 4 and head.grad[:, -4:].abs().sum() > 0  # its last 4 inputs: the state
    without = {k: v for k, v in batch.items() if k != FOCUS_POSITIONS}
    with pytest.raises(ValueError, match="vision.position_teacher=1.0 needs the true object positions"):
        taught(without, step=0)
    taught.eval()
    out = taught.predict_action_chunk(episodes.batch(FRAMES, seed=0), noise=_noise())
    assert out["action"].shape == (4, 8, 3) and torch.isfinite(out["action"]).all()


def test_focus_pi_takes_act_s_wrist_ray_and_relative_table_lift_and_trains_each_estimate(make_config, make_episodes):
    """vision.wrist_ray / table_lift / table_lift_relative as ACT's (issue 25's 3-D estimates, for π's shift rows):
    the prefix's focus encoder mixes the three estimates, each trains on its own loss, and at run time the chunk
    comes from pixels, state and text alone."""
    from models.pi import PiPolicy

    episodes = make_episodes(cameras=("top", "wrist"))
    vision = {
        "backbone": "focus", "channels": 16, "map_pool": 4, "position_state": True, "robot_slot": True,
        "wrist_ray": "wrist", "table_lift": "top", "table_lift_relative": True,
    }  # fmt: skip
    config = make_config(cameras=["top", "wrist"], vision=vision, localization={"enabled": True})
    torch.manual_seed(0)
    policy = PiPolicy(config, episodes.stats()).train()
    wrist = policy.model.prefix.vision.wrist
    assert wrist.camera == 1 and wrist.lift.camera == 0 and wrist.lift.relative
    loss, metrics = policy(episodes.focus_batch(FRAMES, seed=0), step=0)
    assert {"loc_pos_head", "loc_pos_wrist", "loc_pos_lift", "wrist_gate", "lift_gate"} <= set(metrics)
    loss.backward()
    assert wrist.lift.mlp[0].weight.grad.abs().sum() > 0 and wrist.lift.ee_scale.grad.abs().sum() > 0
    policy.eval()
    out = policy.predict_action_chunk(episodes.batch(FRAMES, seed=0), noise=_noise())
    assert out["action"].shape == (4, 8, 3) and torch.isfinite(out["action"]).all()


@pytest.mark.parametrize("fusion", ["joint", "late"])
def test_oracle_pi_reads_the_true_positions_and_no_pixels(make_config, make_policy_for, episodes, fusion):
    """The ladder's first rung for π (issue 28): one prefix token per object slot from its true position, as ACT's
    oracle; the images change nothing, the positions change the chunk, and a batch without them names the key."""
    from data.keys import FOCUS_POSITIONS, FOCUS_PRESENT

    config = make_config(vision={"backbone": "oracle"}, language={"mode": "frozen", "fusion": fusion})
    assert config.privileged
    policy = make_policy_for(config).train()
    assert policy.model.prefix.vision is None
    batch = episodes.focus_batch(FRAMES, seed=0)
    torch.manual_seed(0)
    loss, _ = policy(batch, step=0)
    loss.backward()
    assert policy.model.prefix.position_tokens.proj[0].weight.grad.abs().sum() > 0
    other_images = {**batch, "observation.images.top": torch.zeros_like(batch["observation.images.top"])}
    torch.manual_seed(0)
    assert policy(other_images, step=0)[0].item() == loss.item()
    policy.eval()
    no_pixels = {k: v for k, v in batch.items() if not k.startswith("observation.images.")}
    chunk = policy.predict_action_chunk(no_pixels, noise=_noise())["action"]
    moved = {**no_pixels, FOCUS_POSITIONS: no_pixels[FOCUS_POSITIONS] + 0.1}
    assert not torch.allclose(chunk, policy.predict_action_chunk(moved, noise=_noise())["action"])
    with pytest.raises(ValueError, match=f"batch is missing key '{FOCUS_PRESENT}'"):
        policy.predict_action_chunk({k: v for k, v in no_pixels.items() if k != FOCUS_PRESENT})


def test_hidden_layer_selects_the_hidden_state(make_config, make_policy_for, episodes):
    """hidden_layer = 0 is the embedding layer: the text part of the memory is the token embeddings."""
    policy = make_policy_for(make_config(language={"hidden_layer": 0, "mode": "frozen"})).eval()
    prefix = policy.model.prefix
    batch = episodes.batch([(0, 0)], seed=0)
    with torch.no_grad():
        memory, _ = prefix([batch["observation.images.top"]], batch["observation.state"], ["open the box"])
        ids, _ = prefix.tokenize(["open the box"])
        embeds = prefix.language.get_input_embeddings()(ids)
        last, _ = (
            make_policy_for(make_config(language={"mode": "frozen"}))
            .eval()
            .model.prefix([batch["observation.images.top"]], batch["observation.state"], ["open the box"])
        )
    torch.testing.assert_close(memory[:, IMAGE_TOKENS + 1 :], embeds)
    assert not torch.allclose(last[:, IMAGE_TOKENS + 1 :], embeds, atol=1e-3)


@pytest.mark.parametrize("model_path, final_norm", [("tiny_llama_path", True), ("tiny_bert_path", False)])
def test_num_layers_cuts_the_language_model_and_keeps_the_kept_layers_output(
    make_config, make_policy_for, episodes, request, model_path, final_norm
):
    """language.num_layers=1 loads a 1-layer model from the 2-layer checkpoint: its memory is the full model's
    hidden_states[1], after the model's final norm where it has one (Llama's last hidden state is normed, its inner
    ones are not; BERT has none), and only the cut layer's weights are missing from it."""
    language = {"name_or_path": request.getfixturevalue(model_path), "mode": "frozen"}
    full = make_policy_for(make_config(language={**language, "hidden_layer": 1})).eval()
    cut = make_policy_for(make_config(language={**language, "num_layers": 1})).eval()
    assert full.model.prefix.language.config.num_hidden_layers == 2
    assert cut.model.prefix.language.config.num_hidden_layers == 1
    result = cut.load_state_dict(full.state_dict(), strict=False)
    assert result.missing_keys == []
    assert result.unexpected_keys and all(".1." in key for key in result.unexpected_keys)  # layer index 1 only
    images, state, texts, _ = full._inputs(episodes.batch(FRAMES, seed=0))
    with torch.no_grad():
        memory, pad = full.model.prefix(images, state, texts)
        cut_memory, cut_pad = cut.model.prefix(images, state, texts)
        if final_norm:
            memory = full.model.prefix.language.norm(memory)
    torch.testing.assert_close(cut_memory, memory)
    assert torch.equal(cut_pad, pad)


def test_num_layers_beyond_the_model_is_a_clear_error(make_config, episodes):
    with pytest.raises(ValueError, match=r"language.num_layers=3 is more than the 2 layers of"):
        PiPolicy(make_config(language={"num_layers": 3}), episodes.stats())


def test_resize_with_pad_keeps_aspect_and_centres():
    images = torch.ones(2, 3, 48, 64)
    out = resize_with_pad(images, 32)
    assert out.shape == (2, 3, 32, 32)
    assert torch.equal(out[:, :, :4], torch.zeros(2, 3, 4, 32)) and torch.equal(
        out[:, :, 28:], torch.zeros(2, 3, 4, 32)
    )
    torch.testing.assert_close(out[:, :, 4:28], torch.ones(2, 3, 24, 32))
    same = torch.rand(1, 3, 32, 32)
    assert torch.equal(resize_with_pad(same, 32), same)


def test_language_folder_without_tokenizer_is_a_clear_error(make_config, llama_without_tokenizer_path, episodes):
    config = make_config(language={"name_or_path": llama_without_tokenizer_path})
    with pytest.raises(ValueError, match="has no tokenizer"):
        PiPolicy(config, episodes.stats())


def test_text_only_model_as_vision_tower_is_a_clear_error(make_config, tiny_llama_path):
    config = dataclasses.asdict(make_config(vision={"name_or_path": tiny_llama_path}))
    with pytest.raises(ValueError, match=r"is a 'llama' checkpoint without a vision tower"):
        make_policy("pi", config, None)


def test_vision_tower_as_language_model_is_a_clear_error(make_config, tiny_vision_path, tiny_llama_path, episodes):
    """Swapped backbones: a SiglipVisionModel has no token embeddings (its input embedding is the patch conv)."""
    config = make_config(language={"name_or_path": tiny_vision_path, "tokenizer_name_or_path": tiny_llama_path})
    with pytest.raises(ValueError, match=r"language"):
        PiPolicy(config, episodes.stats())


def test_prefix_longer_than_the_context_is_a_clear_error(make_config, short_context_llama_path, episodes):
    """16 image tokens + 1 state + max_length 16 = 33 tokens > max_position_embeddings = 20."""
    config = make_config(language={"name_or_path": short_context_llama_path})
    with pytest.raises(ValueError, match=r"prefix can be 33 tokens.*context of 20 \(max_position_embeddings\)"):
        PiPolicy(config, episodes.stats())
    # Three text tokens fit: 16 + 1 + 3 = 20.
    PiPolicy(make_config(language={"name_or_path": short_context_llama_path, "max_length": 3}), episodes.stats())


@pytest.mark.parametrize("hidden_layer", [3, -4])
def test_hidden_layer_out_of_range_is_a_clear_error(make_config, episodes, hidden_layer):
    """The tiny Llama has 2 layers: hidden_states has 3 entries, indices -3 .. 2."""
    with pytest.raises(ValueError, match=rf"language.hidden_layer={hidden_layer} is outside the 3 hidden states"):
        PiPolicy(make_config(language={"hidden_layer": hidden_layer}), episodes.stats())


@pytest.mark.parametrize(
    "vision_mode, language_mode, fusion",
    [("full", "full", "joint"), ("dora", "dora", "joint"), ("dora", "dora", "late")],
)
def test_every_trainable_parameter_gets_a_gradient(
    make_config, make_policy_for, episodes, vision_mode, language_mode, fusion
):
    """No trainable parameter is dead weight (hidden_layer = -1): each gets a non-zero gradient from one loss."""
    policy = make_policy_for(
        make_config(vision={"mode": vision_mode}, language={"mode": language_mode, "fusion": fusion})
    )
    _steps(policy, episodes.batch(FRAMES, seed=0), n=1)  # DoRA's lora_B starts at 0, which zeroes lora_A's gradient
    policy.zero_grad()
    loss, _ = policy(episodes.batch(FRAMES, seed=0), step=0)
    loss.backward()
    dead = [n for n, p in policy.named_parameters() if p.requires_grad and (p.grad is None or not p.grad.any())]
    assert not dead, dead

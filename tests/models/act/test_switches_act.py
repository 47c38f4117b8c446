"""ACT's ablation switches, checked without training: each one changes which modules and weights exist, which
inputs reach the output and where the gradient of the first step goes.

These replace six 120-step convergence runs (one per switch), whose loss ratios sat close to their bounds on some
CPUs while the structural assertions they carried needed no training; that ACT learns with every part on is
test_training_act.py's one convergence test.
"""

from __future__ import annotations

import pytest
import torch

from data.keys import TASK

FRAMES = [(0, 0), (1, 6), (2, 10), (0, 11)]  # episodes of length 12, k = 8: 8, 6, 2 and 1 valid steps
OTHER_TASKS = ["open the box", "pick the red cube", "open the box", "push the blue block"]  # each differs from FRAMES'


def _policy(make_config, episodes, **kw):
    from models.act import ActPolicy

    torch.manual_seed(0)
    return ActPolicy(make_config(**kw), episodes.stats())


def _first_step_grads(policy, batch) -> dict[str, torch.Tensor]:
    """Gradients of one training loss, by parameter name (parameters the loss does not reach are left out)."""
    policy.train().zero_grad(set_to_none=True)
    loss, _ = policy(batch, step=0)
    loss.backward()
    return {name: p.grad for name, p in policy.named_parameters() if p.grad is not None}


def _reached(grads: dict[str, torch.Tensor], prefix: str) -> bool:
    """Some parameter under `prefix` got a non-zero gradient."""
    return any(name.startswith(prefix) and g.abs().sum() > 0 for name, g in grads.items())


def _keys(policy, part: str) -> list[str]:
    return [k for k in policy.state_dict() if k.startswith(f"model.{part}")]


@pytest.mark.parametrize("use_tsa", [True, False], ids=["tsa", "no-tsa"])
def test_tsa_switch_builds_the_attention_and_puts_it_on_the_image_path(make_config, episodes, use_tsa):
    policy = _policy(make_config, episodes, vision={"use_tsa": use_tsa})
    tsa = policy.model.vision.tsa
    assert (tsa is None) == (not use_tsa)
    assert bool(_keys(policy, "vision.tsa.")) == use_tsa
    if not use_tsa:
        return
    batch = episodes.batch(FRAMES, seed=0)
    # alpha starts at 0 (the identity), yet the first step moves it; once alpha != 0 the map changes the actions.
    assert tsa.alpha.item() == 0.0
    assert _first_step_grads(policy, batch)["model.vision.tsa.alpha"].abs() > 0
    policy.eval()
    before = policy.predict_action_chunk(batch)["action"]
    with torch.no_grad():
        tsa.alpha.fill_(1.0)
    assert not torch.equal(before, policy.predict_action_chunk(batch)["action"])


@pytest.mark.parametrize(
    "text, use_bca",
    [
        pytest.param(False, False, id="no-text"),
        pytest.param(True, False, id="text-without-bca"),
        pytest.param(True, True, id="text-with-bca"),
        pytest.param("frozen", True, id="frozen-text"),
    ],
)
def test_text_switches_decide_whether_the_instruction_reaches_the_actions(make_config, episodes, text, use_bca):
    policy = _policy(make_config, episodes, text=text, use_bca=use_bca).eval()
    model = policy.model
    assert (model.text is None) == (not text) and (model.bca is None) == (not use_bca)
    assert bool(_keys(policy, "text.")) == bool(text) and bool(_keys(policy, "bca.")) == use_bca

    batch = episodes.batch(FRAMES, seed=0)
    action = policy.predict_action_chunk(batch)["action"]
    other = policy.predict_action_chunk({**batch, TASK: OTHER_TASKS})["action"]
    if not text:
        assert torch.equal(action, other)
        without_task = {k: v for k, v in batch.items() if k != TASK}
        assert torch.equal(policy.predict_action_chunk(without_task)["action"], action)  # nor needs one
        return
    assert not torch.equal(action, other)

    grads = _first_step_grads(policy, batch)
    assert _reached(grads, "model.text.proj.")  # the projection into the policy always learns
    adapters = {id(p) for p in model.text.adapter_parameters()}
    encoder = [(n, p) for n, p in model.text.encoder.named_parameters()]
    if text == "frozen":
        assert not adapters and not any(p.requires_grad for _, p in encoder)
    else:
        # DoRA: the adapters train and get a gradient; the pretrained base weights stay fixed.
        assert adapters and _reached(grads, "model.text.encoder.")
        assert all(p.requires_grad == (id(p) in adapters) for _, p in encoder)
        assert any(".lora_" in n for n, p in encoder if p.requires_grad)
    assert _reached(grads, "model.bca.") == use_bca


@pytest.mark.parametrize("use_vae", [True, False], ids=["vae", "no-vae"])
def test_vae_switch_decides_whether_the_target_chunk_reaches_training_predictions(make_config, episodes, use_vae):
    policy = _policy(make_config, episodes, use_vae=use_vae)
    model = policy.model
    assert hasattr(model, "vae_encoder") == use_vae and bool(_keys(policy, "vae_")) == use_vae

    batch = episodes.batch(FRAMES, seed=0)
    images, state, texts, _ = policy._inputs(batch)
    target, is_pad = policy.action_targets(batch)

    def predict(actions):
        torch.manual_seed(0)  # the same posterior noise for both calls
        with torch.no_grad():
            return model(images, state, texts, actions, is_pad)

    model.train()  # dropout is 0: the only difference between two calls can be the target chunk
    (pred, _, posterior), (moved, _, _) = predict(target), predict(target + 1.0)
    assert (posterior is not None) == use_vae
    assert torch.equal(pred, moved) == (not use_vae)
    model.eval()  # z = 0 at inference: the target never matters
    assert torch.equal(predict(target)[0], predict(target + 1.0)[0])

    grads = _first_step_grads(policy, batch)
    _, metrics = policy(batch, step=0)
    assert (metrics["kl"] > 0) == use_vae
    assert _reached(grads, "model.vae_encoder.") == use_vae


@pytest.mark.parametrize("enabled", [True, False], ids=["mask-head", "no-mask-head"])
def test_mask_head_switch_decides_the_bce_term_and_the_valid_probabilities(make_config, episodes, enabled):
    policy = _policy(make_config, episodes, mask={"enabled": enabled})
    assert (policy.model.mask_head is None) == (not enabled)
    assert ("model.mask_head.weight" in policy.state_dict()) == enabled

    batch = episodes.batch(FRAMES, seed=0)
    grads = _first_step_grads(policy, batch)
    assert _reached(grads, "model.mask_head.") == enabled
    policy.eval()
    with torch.no_grad():
        _, metrics = policy(batch, step=0)
    prob = policy.predict_action_chunk(batch)["valid_prob"]
    assert prob.shape == (len(FRAMES), policy.config.chunk_size)
    if enabled:
        assert metrics["lambda"] == policy.config.mask.weight(0) and metrics["bce"] > 0 and "mask_acc" in metrics
        assert ((prob > 0) & (prob < 1)).all()
    else:
        assert metrics["bce"] == 0.0 and metrics["lambda"] == 0.0 and "mask_acc" not in metrics
        assert metrics["loss"] == pytest.approx(metrics["l1"] + policy.config.kl_weight * metrics["kl"], rel=1e-6)
        assert torch.equal(prob, torch.ones_like(prob))

"""ACT learns: it overfits a tiny synthetic set (L1 and mask BCE) and learns termination, with every part on.

This is ACT's one convergence test; what each ablation switch changes is checked without training in
test_switches_act.py. Sizes are tiny (dim 64, 1+1 layers, 48x48 images -> 2x2 tokens, k = 8) so it runs in seconds
on 2 cores. Measurements are in eval mode (z = 0, no dropout) on fresh noise, not the training-step metrics.
"""

from __future__ import annotations

import pytest
import torch

# Bounds. Measured on the dev machine (2 CPU cores, seed 0, 300 steps, DoRA text + BCA + TSA + CVAE): L1 0.94 -> 0.064
# (14.8x), BCE 0.80 -> 0.0043 (185x), held-out mask accuracy 0.979 (padded tail 0.94, valid steps 1.00).
L1_FACTOR = 5.0
BCE_FACTOR = 5.0
HELD_OUT_MASK_ACCURACY = 0.9

TRAIN_FRAMES = [(e, t) for e in range(3) for t in range(0, 12, 2)]  # even frames of 3 episodes of length 12
HELD_OUT_FRAMES = [(e, t) for e in range(3) for t in range(1, 12, 2)]  # the odd frames, never trained on


def _fit(make_config, helpers, episodes, steps: int, text: bool | str = False, **overrides):
    from models.act import ActPolicy

    torch.manual_seed(0)
    config = make_config(text=text, **{"dim_model": 64, "dim_feedforward": 128, "image_size": (48, 48), **overrides})
    policy = ActPolicy(config, episodes.stats())
    before = helpers.evaluate(policy, episodes.batch(TRAIN_FRAMES, seed=10_000))
    helpers.train(policy, lambda step: episodes.batch(TRAIN_FRAMES, seed=step), steps)
    after = helpers.evaluate(policy, episodes.batch(TRAIN_FRAMES, seed=10_001))
    return policy, before, after


@pytest.mark.slow
def test_overfits_tiny_dataset_and_learns_termination(make_config, helpers, make_episodes):
    """18 samples with padded tails: L1 and BCE fall >= 5x in 300 steps; the mask generalises to unseen frames."""
    episodes = make_episodes(size=48)
    policy, before, after = _fit(make_config, helpers, episodes, steps=300, text=True)
    l1_factor, bce_factor = before["l1"] / after["l1"], before["bce"] / after["bce"]
    print(
        f"L1 {before['l1']:.3f} -> {after['l1']:.3f} ({l1_factor:.1f}x), BCE {before['bce']:.3f} -> "
        f"{after['bce']:.4f} ({bce_factor:.1f}x)"
    )
    assert l1_factor >= L1_FACTOR, (before, after)
    assert bce_factor >= BCE_FACTOR, (before, after)

    # Termination on held-out frames: invalid (p < 0.5) exactly on the padded tail, valid before it.
    policy.eval()
    batch = episodes.batch(HELD_OUT_FRAMES, seed=20_000)
    prob = policy.predict_action_chunk(batch)["valid_prob"]
    is_pad = batch["action_is_pad"]
    accuracy = ((prob < 0.5) == is_pad).float().mean().item()
    tail_accuracy = (prob[is_pad] < 0.5).float().mean().item()
    head_accuracy = (prob[~is_pad] >= 0.5).float().mean().item()
    print(f"held-out mask accuracy {accuracy:.3f} (tail {tail_accuracy:.3f}, valid steps {head_accuracy:.3f})")
    assert is_pad.any() and (~is_pad).any()
    assert accuracy >= HELD_OUT_MASK_ACCURACY, prob
    assert tail_accuracy >= 0.8 and head_accuracy >= 0.8, prob

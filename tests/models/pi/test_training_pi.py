"""PiPolicy learns: it overfits a tiny synthetic set (flow loss, mask BCE) and its sampled chunks reach the targets.

Sizes are tiny (expert dim 32, 1 layer; 32 x 32 images, the vision tower's own size, so no resize; k = 8; 4 Euler
steps), the vision tower trained fully, all 36 frames of 3 episodes of length 12 as one batch (with padded tails).
Sampled chunks are scored in eval mode from fixed noise on fresh image / state noise, on real steps only.
"""

from __future__ import annotations

import pytest
import torch

# Bounds. Measured on the dev machine (2 CPU cores, ~17 ms a step, seeds 0-5, each also with padded targets zeroed
# in the loss): in 300 steps with the LM trained fully, the flow loss (mean of the first 5 steps / of the last 20)
# fell 9.5x - 18.7x, mask BCE 21x - 42x; the sampled chunks' mean abs error was 0.12x - 0.22x that of predicting the
# dataset's mean action; valid_prob > 0.5 on >= 98% of real steps, < 0.5 on 82% - 100% of padded ones.
STEPS = 300
FLOW_FACTOR = 5.0
BCE_FACTOR = 10.0
ERROR_VS_MEAN = 0.4
VALID_ACCURACY = 0.9
PADDED_ACCURACY = 0.75
# 100 steps with the LM in DoRA / frozen mode (seeds 0-2): flow 3.3x - 4.7x, BCE 5.8x - 8.2x, error 0.36x - 0.45x.
SHORT_STEPS = 100
SHORT_FLOW_FACTOR = 2.0
SHORT_BCE_FACTOR = 3.0
SHORT_ERROR_VS_MEAN = 0.6

FRAMES = [(e, t) for e in range(3) for t in range(12)]  # every frame: 3 x 12 samples, 13 of 36 with padded tails


def _fit(make_config, make_policy_for, make_episodes, helpers, steps: int, language_mode: str):
    """Train on the fixed batch; returns (flow factor, BCE factor, sample scores) as in the module docstring."""
    episodes = make_episodes(size=32)
    policy = make_policy_for(make_config(image_size=[32, 32], language={"mode": language_mode}))
    batch = episodes.batch(FRAMES, seed=0)
    torch.manual_seed(0)
    history = helpers.train(policy, lambda step: batch, steps, lr=3e-3)

    def mean(key, part):
        return sum(h[key] for h in part) / len(part)

    flow_factor = mean("flow", history[:5]) / mean("flow", history[-20:])
    bce_factor = mean("bce", history[:5]) / mean("bce", history[-20:])

    policy.eval()
    held = episodes.batch(FRAMES, seed=1)
    noise = torch.randn(len(FRAMES), 8, 8, generator=torch.Generator().manual_seed(99))
    out = policy.predict_action_chunk(held, noise=noise)
    valid = ~held["action_is_pad"]
    assert valid.any() and (~valid).any()
    error = (out["action"] - held["action"]).abs()[valid].mean().item()
    dataset_mean = torch.tensor(episodes.stats()["action"]["mean"])
    baseline = (dataset_mean - held["action"]).abs()[valid].mean().item()
    prob = out["valid_prob"]
    scores = {
        "error_vs_mean": error / baseline,
        "valid_accuracy": (prob[valid] > 0.5).float().mean().item(),
        "padded_accuracy": (prob[~valid] < 0.5).float().mean().item(),
    }
    print(f"flow {flow_factor:.1f}x, BCE {bce_factor:.1f}x, " + ", ".join(f"{k} {v:.3f}" for k, v in scores.items()))
    return flow_factor, bce_factor, scores


def test_overfits_tiny_dataset_and_samples_the_targets(make_config, make_policy_for, make_episodes, helpers):
    """Flow loss falls >= 5x and BCE >= 10x in 300 steps; sampled chunks beat the mean action by >= 2.5x and the
    mask head marks real steps valid (>= 90%) and padded steps invalid (>= 75%)."""
    flow_factor, bce_factor, scores = _fit(make_config, make_policy_for, make_episodes, helpers, STEPS, "full")
    assert flow_factor >= FLOW_FACTOR
    assert bce_factor >= BCE_FACTOR
    assert scores["error_vs_mean"] < ERROR_VS_MEAN, scores
    assert scores["valid_accuracy"] >= VALID_ACCURACY, scores
    assert scores["padded_accuracy"] >= PADDED_ACCURACY, scores


@pytest.mark.parametrize("language_mode", ["dora", "frozen"])
def test_learns_with_adapted_or_frozen_language_model(
    make_config, make_policy_for, make_episodes, helpers, language_mode
):
    """100 steps: flow loss falls >= 2x, BCE >= 3x, sampled chunks' error < 0.6x that of the mean action."""
    flow_factor, bce_factor, scores = _fit(
        make_config, make_policy_for, make_episodes, helpers, SHORT_STEPS, language_mode
    )
    assert flow_factor >= SHORT_FLOW_FACTOR
    assert bce_factor >= SHORT_BCE_FACTOR
    assert scores["error_vs_mean"] < SHORT_ERROR_VS_MEAN, scores

"""Learning-rate schedule (linear warm-up, then cosine) and the EMA of the weights."""

from __future__ import annotations

import math

import torch


def lr_factor(step: int, warmup: int, total: int, min_ratio: float) -> float:
    """Linear warm-up to 1, then cosine to `min_ratio` at `total`."""
    if step < warmup:
        return (step + 1) / warmup
    progress = min(1.0, (step - warmup) / max(1, total - warmup))
    return min_ratio + (1 - min_ratio) * 0.5 * (1 + math.cos(math.pi * progress))


class Ema:
    """Exponential moving average of the trained weights; the rest of the state (frozen weights, buffers) is the
    model's own, copied.

    Only trained parameters are averaged: lerp of a tensor with itself is not bit-exact (-0.0 becomes +0.0), and an
    export keeps a frozen pretrained model's weights in its folder only when they equal the pretrained ones byte
    for byte (models/export.py: weights_in_folders), so averaged frozen weights made EMA exports unloadable.

    The decay warms up as min(decay, (1 + step) / (10 + step)) (TensorFlow's ExponentialMovingAverage with
    num_updates): a fixed 0.999 from step 0 still held 0.999^2000 = 13 % of the random initial weights at step
    2000 (measured: the 2000-demonstration recipe's EMA weights made 1/20 clean successes there)."""

    def __init__(self, model: torch.nn.Module, decay: float):
        self.decay = decay
        self.averaged = {name for name, p in model.named_parameters() if p.requires_grad and p.is_floating_point()}
        self.state = {k: v.detach().clone() for k, v in model.state_dict().items()}

    def decay_at(self, step: int) -> float:
        return min(self.decay, (1 + step) / (10 + step))

    @torch.no_grad()
    def update(self, model: torch.nn.Module, step: int) -> None:
        weight = 1 - self.decay_at(step)
        for k, v in model.state_dict().items():
            if k in self.averaged:
                self.state[k].lerp_(v.detach(), weight)
            elif k in self.state:
                self.state[k].copy_(v.detach())

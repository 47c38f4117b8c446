"""The action-validity mask head's settings and loss, shared by every policy (paper 003 §4.3, eq. 4, A.4).

A policy predicts, next to its chunk of k actions, one logit per step: is step i still a real action of this
sub-task, or already past its end? Targets come from the dataset's padding: 1 = a real step, 0 = padded past the
episode end. The BCE covers all k steps, and its weight λ follows a schedule that starts large and decays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch.nn.functional as F
from torch import Tensor

LAMBDA_SCHEDULES = ("cosine", "linear", "constant")


@dataclass
class MaskHeadConfig:
    """The action-validity head and the annealed weight λ(step) of its BCE term (paper 003 eq. 4).

    The paper only says λ "starts with a larger λ and decays it during training"; the numbers are ours:
    λ goes from `lambda_start` to `lambda_end` over `decay_steps` (100k = the paper's training length, A.6)
    and stays at `lambda_end` afterwards.
    """

    enabled: bool = True
    lambda_start: float = 1.0
    lambda_end: float = 0.1
    decay_steps: int = 100_000
    schedule: str = "cosine"  # cosine | linear | constant (constant = lambda_start throughout)

    def weight(self, step: int) -> float:
        """λ at optimizer step `step` (0-based)."""
        if self.schedule == "constant" or self.decay_steps <= 0:
            return float(self.lambda_start)
        frac = min(max(step, 0) / self.decay_steps, 1.0)
        if self.schedule == "linear":
            shape = 1.0 - frac
        else:  # cosine
            shape = 0.5 * (1.0 + math.cos(math.pi * frac))
        return float(self.lambda_end + (self.lambda_start - self.lambda_end) * shape)

    def errors(self) -> list[str]:
        """What is wrong with these settings, one message per field (empty when valid)."""
        out = []
        if self.schedule not in LAMBDA_SCHEDULES:
            out.append(f"mask.schedule must be one of {LAMBDA_SCHEDULES}, got {self.schedule!r}")
        if not (self.lambda_start >= 0 and self.lambda_end >= 0):
            out.append(f"mask.lambda_start/lambda_end must be >= 0, got {self.lambda_start}, {self.lambda_end}")
        if self.decay_steps < 0:
            out.append(f"mask.decay_steps must be >= 0, got {self.decay_steps}")
        return out


def mask_loss(logits: Tensor, is_pad: Tensor) -> tuple[Tensor, Tensor]:
    """(BCE-with-logits over all k steps, accuracy of logit > 0). logits: (B, k); is_pad: (B, k) bool."""
    valid = (~is_pad).float()
    bce = F.binary_cross_entropy_with_logits(logits.float(), valid)
    acc = ((logits > 0).float() == valid).float().mean()
    return bce, acc


__all__ = ["LAMBDA_SCHEDULES", "MaskHeadConfig", "mask_loss"]

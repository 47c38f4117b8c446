"""`Normalizer`: every policy's state/action normalisation, as an nn.Module so the dataset statistics travel in the
policy's state dict (under `processor.`: the attribute name a policy gives it, unchanged since the first checkpoints).

Saving the policy's `state_dict()` as safetensors therefore stores weights and statistics together; a
policy rebuilt from its config (stats=None) gets the statistics back from `load_state_dict`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import torch
from torch import Tensor, nn

from data.keys import ACTION, OBS_STATE

# ImageNet statistics: ACT's ResNet-18 trunk is ImageNet-pretrained in the paper (§4.2.1), so images are
# normalised the way it was trained, whatever the dataset's own image statistics say.
IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)

# A dimension that never moves in the data (std ~ 0) is only centred, not divided: dividing by a tiny std
# would turn sensor noise at inference into huge normalised values.
MIN_STD = 1e-4


def _stat(stats: Mapping[str, Any] | None, key: str, name: str, dim: int) -> tuple[Tensor, Tensor]:
    """(mean, std) for `key` as float32 (dim,) tensors; identity (0, 1) when stats is None."""
    if stats is None:
        return torch.zeros(dim), torch.ones(dim)
    if key not in stats or "mean" not in stats[key] or "std" not in stats[key]:
        raise ValueError(f"stats lack '{key}' mean/std (needed to normalise {name}); got keys {sorted(stats)}")
    out = []
    for which in ("mean", "std"):
        v = torch.as_tensor(np.asarray(stats[key][which], dtype=np.float32)).reshape(-1)
        if v.numel() != dim:
            raise ValueError(f"stats['{key}']['{which}'] has {v.numel()} values, expected {name} dim {dim}")
        if not torch.isfinite(v).all():
            raise ValueError(f"stats['{key}']['{which}'] is not finite: {v.tolist()}")
        out.append(v)
    mean, std = out
    std = torch.where(std < MIN_STD, torch.ones_like(std), std)
    return mean, std


class Normalizer(nn.Module):
    """State/action mean-std normalisation and ImageNet image normalisation (ACT's ResNet reads the latter; the π
    prefix normalises images its own way).

    stats: lerobot's meta/stats.json layout, {"observation.state": {"mean", "std"}, "action": {...}};
    None builds identity statistics that a checkpoint's state dict then overwrites.
    """

    def __init__(self, state_dim: int, action_dim: int, stats: Mapping[str, Any] | None = None):
        super().__init__()
        state_mean, state_std = _stat(stats, OBS_STATE, "state", state_dim)
        action_mean, action_std = _stat(stats, ACTION, "action", action_dim)
        self.register_buffer("state_mean", state_mean)
        self.register_buffer("state_std", state_std)
        self.register_buffer("action_mean", action_mean)
        self.register_buffer("action_std", action_std)
        # Constants, not data statistics: kept out of the state dict.
        self.register_buffer("image_mean", torch.tensor(IMAGENET_MEAN).view(1, 3, 1, 1), persistent=False)
        self.register_buffer("image_std", torch.tensor(IMAGENET_STD).view(1, 3, 1, 1), persistent=False)

    def normalize_state(self, state: Tensor) -> Tensor:
        """state: (B, S) -> (B, S)."""
        return (state.to(self.state_mean.dtype) - self.state_mean) / self.state_std

    def normalize_action(self, action: Tensor) -> Tensor:
        """action: (..., D) -> (..., D)."""
        return (action.to(self.action_mean.dtype) - self.action_mean) / self.action_std

    def unnormalize_action(self, action: Tensor) -> Tensor:
        """action: (..., D) normalised -> (..., D) in the dataset's units."""
        return action * self.action_std + self.action_mean

    def normalize_image(self, image: Tensor) -> Tensor:
        """image: (B, 3, H, W) uint8 in [0, 255] (or float already in [0, 1]) -> float ImageNet-normalised."""
        if image.dtype == torch.uint8:
            image = image.to(self.image_mean.dtype) / 255.0
        else:
            image = image.to(self.image_mean.dtype)
        return (image - self.image_mean) / self.image_std


__all__ = ["IMAGENET_MEAN", "IMAGENET_STD", "MIN_STD", "Normalizer"]

"""The π-style policy behind the `Policy` contract: prefix once, action expert by flow matching, mask head.

Training (one flow time and one noise draw per sample, as π0, or `flow.draws_per_sample` of them on one prefix):
    memory = prefix(images, state, task);  x_t, u = interpolate(a, ε, t);  v, logits = expert(x_t, t, memory)
    loss = masked MSE(v, u) over real steps and real action dims + λ(step)·BCE(logits, step is real)
With n draws per sample the targets and the prefix's keys / values are repeated n times in a row, which gives the
loss of a batch holding every sample n times for one prefix pass per sample.
Inference: the prefix and its per-layer keys / values once, `flow.num_steps` Euler steps from noise, then the mask
head read once on the final actions (t = time_min, the cleanest input it was trained on).

Where LeRobot's π0 averages the flow loss over every step, padded ones included, ours counts real steps only: a
padded step's target is a made-up action past the episode's end.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from models.base import Policy
from models.common.focus import gripper_swap_frames, oracle_slots, position_teacher_slots
from models.pi.configuration_pi import PiConfig
from models.pi.expert import ActionExpert
from models.pi.flow import euler, interpolate, sample_time
from models.pi.prefix import PrefixEncoder


class PiModel(nn.Module):
    """Prefix encoder + action expert on normalised state / actions (zero-padded to max_action_dim)."""

    def __init__(self, config: PiConfig):
        super().__init__()
        self.config = c = config
        self.prefix = PrefixEncoder(c)
        self.expert = ActionExpert(c.expert, self.prefix.width, c.chunk_size, c.max_action_dim, c.mask.enabled)

    def sample(
        self,
        images: list[Tensor],
        state: Tensor,
        texts: list[str],
        noise: Tensor | None = None,
        privileged: Tensor | None = None,
    ):
        """(actions (B, k, max_action_dim) normalised, mask logits (B, k) or None), integrating from `noise`.
        privileged: the oracle's true slots (B, K, 4)."""
        c = self.config
        cache = self.expert.cache(*self.prefix(images, state, texts, privileged=privileged))
        if noise is None:
            noise = torch.randn(state.shape[0], c.chunk_size, c.max_action_dim, device=state.device)
        actions = euler(lambda x, t: self.expert(x, t, cache)[0], noise, c.flow.num_steps)
        logits = None
        if self.expert.mask_head is not None:
            t = torch.full((state.shape[0],), c.flow.time_min, device=state.device)
            logits = self.expert(actions, t, cache)[1]
        return actions, logits


class PiPolicy(Policy):
    """π-style flow-matching policy + action-validity mask head (see models/pi/configuration_pi.py, models/base.py)."""

    name = "pi"
    config_class = PiConfig
    config: PiConfig

    def __init__(self, config: PiConfig, stats: Mapping[str, Any] | None = None):
        super().__init__(config, stats)
        self.model = PiModel(config)

    def _inputs(self, batch: Mapping[str, Any]) -> tuple[list[Tensor], Tensor, list[str], Tensor | None]:
        """(images, normalised state, texts, the oracle's true slots (B, K, 4) else None)."""
        state, texts = self.state_input(batch), self.texts_input(batch)
        if self.config.privileged:
            return [], state, texts, oracle_slots(batch, self.device)
        # Images stay uint8: the prefix normalises them with its vision tower's own statistics.
        return self.camera_images(batch, normalize=False), state, texts, None

    def forward(self, batch: dict, step: int) -> tuple[Tensor, dict[str, float]]:
        """Loss = flow MSE over real steps and action dims + λ(step)·BCE over all k steps; metrics as floats."""
        c = self.config
        b = self.check_batch(batch, training=True)
        images, state, texts, privileged = self._inputs(batch)
        target, is_pad = self.action_targets(batch)
        target = F.pad(target, (0, c.max_action_dim - c.action_dim))
        # Padded steps carry no flow loss, and their made-up targets must not reach the real steps either: the
        # expert's self-attention would carry them over. Zero (the mean action) is a neutral stand-in.
        target = target.masked_fill(is_pad[..., None], 0.0)
        n = c.flow.draws_per_sample
        target, is_pad = target.repeat_interleave(n, dim=0), is_pad.repeat_interleave(n, dim=0)
        noise = torch.randn_like(target)
        t = sample_time(b * n, c.flow.time_beta_alpha, c.flow.time_beta_beta, c.flow.time_min, self.device)
        x_t, u = interpolate(target, noise, t)
        m = self.model
        aux: dict = {}
        # None unless vision.position_teacher > 0, which the config allows only with the focus backbone.
        teacher = position_teacher_slots(batch, c.vision.position_teacher, self.device)
        # None unless vision.gripper_swap > 0 (in training)
        rendered = gripper_swap_frames(batch, c.vision.gripper_swap, self.training, self.device)
        memory = m.prefix(images, state, texts, aux=aux, teacher=teacher, privileged=privileged, as_rendered=rendered)
        cache = m.expert.cache(*memory).repeat_interleave(n)
        velocity, logits = m.expert(x_t, t, cache)

        valid = (~is_pad).to(velocity.dtype)
        err = (velocity - u)[..., : c.action_dim].pow(2) * valid[..., None]
        flow = err.sum() / (valid.sum() * c.action_dim).clamp_min(1.0)
        metrics = {"flow": flow.item()}
        loss = self.add_mask_loss(flow, logits, is_pad, step, metrics)
        prefix = m.prefix
        normalize = lambda x: (prefix._unit(x) - prefix.image_mean) / prefix.image_std  # noqa: E731
        loss = self.add_localization_loss(loss, batch, aux, prefix.vision, normalize, metrics)
        metrics["loss"] = loss.item()
        return loss, metrics

    @torch.no_grad()
    def predict_action_chunk(self, batch: dict, noise: Tensor | None = None) -> dict[str, Tensor]:
        """{"action": (B, k, D) unnormalised, "valid_prob": (B, k)}. noise: (B, k, max_action_dim) to fix the draw."""
        self.check_batch(batch, training=False)
        images, state, texts, privileged = self._inputs(batch)
        actions, logits = self.model.sample(images, state, texts, noise, privileged)
        return self.chunk_output(self.processor.unnormalize_action(actions[..., : self.config.action_dim]), logits)

    def backbone_parameters(self) -> list[nn.Parameter]:
        """Fully fine-tuned pretrained weights (backbone_lr); DoRA adapters train with the rest ("other")."""
        return self.model.prefix.pretrained_parameters("full")


__all__ = ["PiModel", "PiPolicy"]

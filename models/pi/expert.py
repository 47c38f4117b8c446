"""The action expert: k noisy action tokens + the flow time, cross-attending to the cached prefix memory.

    x_t (B, k, max_action_dim) ─ Linear ─┐
    t ─ sinusoidal ──────────────────────┴─ MLP (π0's action-time MLP) + step positions
        ─ n × [self-attention over the k tokens, cross-attention into the prefix, MLP] (pre-norm)
        ─ LayerNorm ─┬─ velocity head → (B, k, max_action_dim)
                     └─ mask head     → (B, k) validity logits

Choice: cross-attention into the prefix's hidden states, not π0's joint attention with a prefix-causal mask. Joint
attention ties the expert to the backbone's layer count, head layout and KV-cache format, layer by layer; with
cross-attention any transformers language model plugs in, and SmolVLA reports cross-attention experts as good. The
prefix memory is projected, and every layer's keys and values of it are computed, once per chunk
(`ActionExpert.cache`) and reused by every Euler step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from models.pi.configuration_pi import ExpertConfig


def time_embedding(t: Tensor, dim: int, min_period: float = 4e-3, max_period: float = 4.0) -> Tensor:
    """π0's sine-cosine embedding of the flow time: t (B,) in [0, 1] -> (B, dim), periods from min to max."""
    fraction = torch.linspace(0.0, 1.0, dim // 2, dtype=torch.float64, device=t.device)
    period = min_period * (max_period / min_period) ** fraction
    angle = t.to(torch.float64)[:, None] * (2 * math.pi / period)[None]
    return torch.cat([angle.sin(), angle.cos()], dim=1).to(torch.float32)


@dataclass
class PrefixCache:
    """What one chunk's prefix gives every Euler step: per-layer keys / values (B, heads, P, head_dim) and padding."""

    keys_values: list[tuple[Tensor, Tensor]]
    pad: Tensor  # (B, P) bool, True = padding

    def repeat_interleave(self, n: int) -> PrefixCache:
        """Each sample's keys / values n times in a row (B -> B·n), for n flow draws on one prefix in training."""
        if n == 1:
            return self
        kv = [(k.repeat_interleave(n, dim=0), v.repeat_interleave(n, dim=0)) for k, v in self.keys_values]
        return PrefixCache(kv, self.pad.repeat_interleave(n, dim=0))


class ExpertLayer(nn.Module):
    def __init__(self, cfg: ExpertConfig):
        super().__init__()
        d, self.heads = cfg.dim, cfg.n_heads
        self.norm1, self.norm2, self.norm3 = nn.LayerNorm(d), nn.LayerNorm(d), nn.LayerNorm(d)
        self.self_attn = nn.MultiheadAttention(d, cfg.n_heads, dropout=cfg.dropout, batch_first=True)
        self.q = nn.Linear(d, d)
        self.kv = nn.Linear(d, 2 * d)
        self.out = nn.Linear(d, d)
        self.ff = nn.Sequential(nn.Linear(d, cfg.dim_feedforward), nn.GELU(), nn.Linear(cfg.dim_feedforward, d))
        self.dropout = cfg.dropout

    def _split(self, x: Tensor) -> Tensor:
        b, n, d = x.shape
        return x.view(b, n, self.heads, d // self.heads).transpose(1, 2)

    def memory_kv(self, memory: Tensor) -> tuple[Tensor, Tensor]:
        """memory: (B, P, d) -> keys, values: (B, heads, P, head_dim)."""
        k, v = self.kv(memory).chunk(2, dim=-1)
        return self._split(k), self._split(v)

    def forward(self, x: Tensor, kv: tuple[Tensor, Tensor], pad: Tensor) -> Tensor:
        """x: (B, k, d); kv from `memory_kv`; pad: (B, P) True = padding. Returns (B, k, d)."""
        h = self.norm1(x)
        x = x + self.self_attn(h, h, h, need_weights=False)[0]
        q = self._split(self.q(self.norm2(x)))
        mask = ~pad[:, None, None, :]  # SDPA: True = attend
        p = self.dropout if self.training else 0.0
        attn = F.scaled_dot_product_attention(q, kv[0], kv[1], attn_mask=mask, dropout_p=p)
        x = x + self.out(attn.transpose(1, 2).reshape(x.shape))
        return x + self.ff(self.norm3(x))


class ActionExpert(nn.Module):
    """forward(x_t, t, cache) -> (velocity (B, k, A), mask logits (B, k) or None); `cache(memory, pad)` per chunk."""

    def __init__(self, cfg: ExpertConfig, memory_width: int, chunk_size: int, action_width: int, mask_head: bool):
        super().__init__()
        d = cfg.dim
        self.memory_proj = nn.Sequential(nn.Linear(memory_width, d), nn.LayerNorm(d))
        self.action_in = nn.Linear(action_width, d)
        self.time_mlp = nn.Sequential(nn.Linear(2 * d, d), nn.SiLU(), nn.Linear(d, d))
        self.step_pos = nn.Parameter(torch.zeros(1, chunk_size, d))
        nn.init.normal_(self.step_pos, std=0.02)
        self.layers = nn.ModuleList(ExpertLayer(cfg) for _ in range(cfg.n_layers))
        self.norm = nn.LayerNorm(d)
        self.velocity_head = nn.Linear(d, action_width)
        self.mask_head = nn.Linear(d, 1) if mask_head else None
        self.dim = d

    def cache(self, memory: Tensor, pad: Tensor) -> PrefixCache:
        """memory: (B, P, memory_width) prefix hidden states; pad: (B, P). Computed once per chunk."""
        projected = self.memory_proj(memory)
        return PrefixCache([layer.memory_kv(projected) for layer in self.layers], pad)

    def forward(self, x_t: Tensor, t: Tensor, cache: PrefixCache) -> tuple[Tensor, Tensor | None]:
        """x_t: (B, k, A) noisy actions; t: (B,) flow time. Returns velocity (B, k, A), mask logits (B, k) or None."""
        a = self.action_in(x_t)
        time = time_embedding(t, self.dim).to(a.dtype)[:, None].expand_as(a)
        x = self.time_mlp(torch.cat([a, time], dim=-1)) + self.step_pos
        for layer, kv in zip(self.layers, cache.keys_values, strict=True):
            x = layer(x, kv, cache.pad)
        h = self.norm(x)
        logits = self.mask_head(h).squeeze(-1) if self.mask_head is not None else None
        return self.velocity_head(h), logits


__all__ = ["ActionExpert", "PrefixCache", "time_embedding"]

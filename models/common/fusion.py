"""Bidirectional Cross-Attention (paper 003 §4.2.2): visual tokens attend to text tokens and text tokens attend to
visual tokens, in two parallel branches.

Paper 003's code is not public; the choices made where its text is silent are marked "Choice:" below.
"""

from __future__ import annotations

import torch
from torch import Tensor, nn


class _CrossAttentionBranch(nn.Module):
    """queries attend to a context: post-norm Transformer cross-attention block (+ FFN)."""

    def __init__(self, dim_model: int, n_heads: int, dropout: float, dim_feedforward: int):
        super().__init__()
        self.attn = nn.MultiheadAttention(dim_model, n_heads, dropout=dropout, batch_first=True)
        self.drop = nn.Dropout(dropout)
        self.norm = nn.LayerNorm(dim_model)
        self.ffn = None
        if dim_feedforward > 0:
            self.ffn = nn.Sequential(
                nn.Linear(dim_model, dim_feedforward),
                nn.GELU(),
                nn.Dropout(dropout),
                nn.Linear(dim_feedforward, dim_model),
                nn.Dropout(dropout),
            )
            self.ffn_norm = nn.LayerNorm(dim_model)

    def forward(
        self,
        x: Tensor,
        context: Tensor,
        context_pad_mask: Tensor | None,
        x_pos: Tensor | None,
        context_pos: Tensor | None,
    ) -> Tensor:
        """x: (B, Nq, D), context: (B, Nk, D), context_pad_mask: (B, Nk) bool True = ignore -> (B, Nq, D)."""
        q = x if x_pos is None else x + x_pos
        k = context if context_pos is None else context + context_pos
        empty = None
        if context_pad_mask is not None:
            # A row whose context is all padding would give softmax over nothing (NaN): let it attend to its pads and
            # zero the result, so such a row passes through unchanged.
            empty = context_pad_mask.all(dim=1)
            if bool(empty.any()):
                context_pad_mask = context_pad_mask & ~empty[:, None]
            else:
                empty = None
        attended, _ = self.attn(q, k, context, key_padding_mask=context_pad_mask, need_weights=False)
        if empty is not None:
            attended = attended.masked_fill(empty[:, None, None], 0.0)
        x = self.norm(x + self.drop(attended))
        if self.ffn is not None:
            x = self.ffn_norm(x + self.ffn(x))
        return x


class BidirectionalCrossAttention(nn.Module):
    """visual (B, Nv, D), text (B, Nt, D), text_pad_mask (B, Nt) bool True = padding -> (visual' (B, Nv, D),
    text' (B, Nt, D)).

    Both branches read the other branch's INPUT (parallel, as in the paper's figure 4c), not its output.

    Choices: each branch is a post-norm Transformer block, residual + LayerNorm after the cross-attention and after a
    small FFN (dim_feedforward, default 2*D; 0 disables it). The paper cites Vaswani et al. and ViLBERT's
    co-attention layer, both of which have the FFN; post-norm matches ACT's default encoder. Optional `visual_pos`
    (1 or B, Nv, D) is added to visual queries / keys, never to values, as DETR / ACT do with positions.
    Text positions are already inside the encoder's features. Padded text tokens are excluded as keys, so they cannot
    change visual'; text' at padded positions is computed but meaningless (masked downstream).
    """

    def __init__(self, dim_model: int, n_heads: int = 8, dropout: float = 0.1, dim_feedforward: int | None = None):
        super().__init__()
        if dim_model % n_heads != 0:
            raise ValueError(f"BCA dim_model={dim_model} must be divisible by n_heads={n_heads}")
        dim_feedforward = 2 * dim_model if dim_feedforward is None else dim_feedforward
        self.visual_to_text = _CrossAttentionBranch(dim_model, n_heads, dropout, dim_feedforward)
        self.text_to_visual = _CrossAttentionBranch(dim_model, n_heads, dropout, dim_feedforward)

    def forward(
        self,
        visual: Tensor,
        text: Tensor,
        text_pad_mask: Tensor | None,
        visual_pos: Tensor | None = None,
    ) -> tuple[Tensor, Tensor]:
        """visual: (B, Nv, D), text: (B, Nt, D), text_pad_mask: (B, Nt) bool or None -> ((B, Nv, D), (B, Nt, D))."""
        if visual.shape[0] != text.shape[0] or visual.shape[-1] != text.shape[-1]:
            raise ValueError(f"BCA: visual {tuple(visual.shape)} and text {tuple(text.shape)} differ in batch or dim")
        if text_pad_mask is not None:
            if text_pad_mask.shape != text.shape[:2]:
                raise ValueError(f"BCA: text_pad_mask {tuple(text_pad_mask.shape)} != text {tuple(text.shape[:2])}")
            text_pad_mask = text_pad_mask.to(torch.bool)
        new_visual = self.visual_to_text(visual, text, text_pad_mask, visual_pos, None)
        new_text = self.text_to_visual(text, visual, None, None, visual_pos)
        return new_visual, new_text


__all__ = ["BidirectionalCrossAttention"]

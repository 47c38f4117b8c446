"""ACT with an action-validity mask head, text conditioning, TSA and BCA (paper 003 §4.2–4.3, A.4).

`ActPolicy` is the thin `Policy` wrapper (ACT's inputs and loss; the batch check, normalisation, mask term and
parameter groups are `models.base.Policy`'s); `ActModel` is the network:

    images ─ VisionBackbone (shared ResNet-18 + shared TSA) ─ + camera embedding ─┐
    task ── TextEncoder (DoRA / frozen / full / none) ────────────────────────────┤ BCA (optional)
    [CLS, state, action chunk] ─ CVAE encoder (training only) ─ z ─┐              │
    state ─────────────────────────────────────────────────────────┴─ encoder [z, state, text, visual]
    k learned queries ─ decoder ─ LayerNorm ─┬─ action head → (B, k, D)
                                             └─ mask head   → (B, k) validity logits
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import torch
from torch import Tensor, nn

from models.act.configuration_act import ActConfig
from models.base import Policy
from models.common.focus import (
    FocusEncoder,
    PositionTokens,
    gripper_swap_frames,
    masked_mean,
    oracle_slots,
    position_estimate_kwargs,
    position_teacher_slots,
)
from models.common.fusion import BidirectionalCrossAttention
from models.common.text import TextEncoder
from models.common.vision import VisionBackbone


def sinusoidal_positions(n: int, dim: int) -> Tensor:
    """(n, dim) 1-D sinusoidal positions (Vaswani et al.), as ACT uses for the CVAE encoder's input."""
    pos = torch.arange(n, dtype=torch.float32)[:, None]
    freq = torch.exp(torch.arange(0, dim, 2, dtype=torch.float32) * (-math.log(10000.0) / dim))
    out = torch.zeros(n, dim)
    out[:, 0::2] = torch.sin(pos * freq)
    out[:, 1::2] = torch.cos(pos * freq[: dim // 2])
    return out


class EncoderLayer(nn.Module):
    """DETR/ACT transformer encoder layer: positions are added to queries and keys only, not to values."""

    def __init__(self, dim: int, n_heads: int, dim_ff: int, dropout: float, pre_norm: bool):
        super().__init__()
        self.attn = nn.MultiheadAttention(dim, n_heads, dropout=dropout, batch_first=True)
        self.ff = nn.Sequential(nn.Linear(dim, dim_ff), nn.ReLU(), nn.Dropout(dropout), nn.Linear(dim_ff, dim))
        self.norm1, self.norm2 = nn.LayerNorm(dim), nn.LayerNorm(dim)
        self.drop1, self.drop2 = nn.Dropout(dropout), nn.Dropout(dropout)
        self.pre_norm = pre_norm

    def forward(self, x: Tensor, pos: Tensor, key_padding_mask: Tensor | None = None) -> Tensor:
        """x: (B, N, D); pos: (1 or B, N, D); key_padding_mask: (B, N) True = ignore. Returns (B, N, D)."""
        h = self.norm1(x) if self.pre_norm else x
        qk = h + pos
        x = x + self.drop1(self.attn(qk, qk, h, key_padding_mask=key_padding_mask, need_weights=False)[0])
        if not self.pre_norm:
            x = self.norm1(x)
        h = self.norm2(x) if self.pre_norm else x
        x = x + self.drop2(self.ff(h))
        return x if self.pre_norm else self.norm2(x)


class DecoderLayer(nn.Module):
    """DETR/ACT decoder layer: self-attention over the k queries, cross-attention into the encoder output."""

    def __init__(self, dim: int, n_heads: int, dim_ff: int, dropout: float, pre_norm: bool):
        super().__init__()
        self.self_attn = nn.MultiheadAttention(dim, n_heads, dropout=dropout, batch_first=True)
        self.cross_attn = nn.MultiheadAttention(dim, n_heads, dropout=dropout, batch_first=True)
        self.ff = nn.Sequential(nn.Linear(dim, dim_ff), nn.ReLU(), nn.Dropout(dropout), nn.Linear(dim_ff, dim))
        self.norm1, self.norm2, self.norm3 = nn.LayerNorm(dim), nn.LayerNorm(dim), nn.LayerNorm(dim)
        self.drop1, self.drop2, self.drop3 = nn.Dropout(dropout), nn.Dropout(dropout), nn.Dropout(dropout)
        self.pre_norm = pre_norm

    def forward(
        self, x: Tensor, memory: Tensor, query_pos: Tensor, memory_pos: Tensor, memory_pad: Tensor | None
    ) -> Tensor:
        """x: (B, k, D); memory: (B, N, D); query_pos: (1, k, D); memory_pos: (1 or B, N, D). Returns (B, k, D)."""
        h = self.norm1(x) if self.pre_norm else x
        qk = h + query_pos
        x = x + self.drop1(self.self_attn(qk, qk, h, need_weights=False)[0])
        if not self.pre_norm:
            x = self.norm1(x)
        h = self.norm2(x) if self.pre_norm else x
        attn = self.cross_attn(
            h + query_pos, memory + memory_pos, memory, key_padding_mask=memory_pad, need_weights=False
        )[0]
        x = x + self.drop2(attn)
        if not self.pre_norm:
            x = self.norm2(x)
        h = self.norm3(x) if self.pre_norm else x
        x = x + self.drop3(self.ff(h))
        return x if self.pre_norm else self.norm3(x)


class ActModel(nn.Module):
    """The network. Inputs are already normalised; `ActPolicy` does the checks and the normalisation."""

    def __init__(self, config: ActConfig):
        super().__init__()
        self.config = c = config
        d = c.dim_model
        layer_args = (d, c.n_heads, c.dim_feedforward, c.dropout, c.pre_norm)

        # One trunk and one TSA for all cameras (paper 003 §4.2.2: "a single TSA module is shared across
        # multi-camera views"); a learned per-camera embedding tells the encoder which view a token is from.
        self.focus = c.vision.backbone == "focus"
        self.oracle = c.vision.backbone == "oracle"
        if self.oracle:
            # The oracle rung: one token per object slot from its true position, no pixels.
            self.vision = None
            self.position_tokens = PositionTokens(d)
        elif self.focus:
            # Conditioned on the pooled instruction; its own camera embeddings (the FiLM needs them too).
            self.vision = FocusEncoder(
                d,
                cond_dim=d,
                n_cameras=len(c.cameras),
                channels=c.vision.channels,
                map_pool=c.vision.map_pool,
                use_tsa=c.vision.use_tsa,
                tsa_temperature=c.vision.tsa_temperature,
                tsa_kernel_size=c.vision.tsa_kernel_size,
                position_tokens=c.vision.position_tokens,
                peak_window=c.vision.peak_window,
                object_embedding=c.localization.object_embedding_weight > 0,
                state_dim=c.state_dim if c.vision.position_state else 0,
                robot_slot=c.vision.robot_slot,
                tokens=c.vision.tokens,
                position_from=c.vision.position_from,
                position_swap=c.vision.position_swap,
                **position_estimate_kwargs(c.vision, c.cameras),
            )
        else:
            self.vision = VisionBackbone(
                d,
                weights=c.vision.weights,
                use_tsa=c.vision.use_tsa,
                tsa_temperature=c.vision.tsa_temperature,
                tsa_kernel_size=c.vision.tsa_kernel_size,
                feature_layer=c.vision.feature_layer,
                norm=c.vision.norm,
            )
        # Which camera a ResNet token comes from (the focus encoder has its own embeddings).
        self.camera_embed = nn.Embedding(len(c.cameras), d) if self.vision.__class__ is VisionBackbone else None

        self.text = TextEncoder(c.text, d) if c.use_text else None
        # Text tokens come out of the text transformer already position-aware; in the ACT encoder they get
        # one learned "type" position so attention can tell them from visual tokens.
        self.text_pos = nn.Parameter(torch.zeros(1, 1, d)) if c.use_text else None
        self.bca = BidirectionalCrossAttention(d, c.n_heads, c.dropout) if c.use_bca else None

        if c.use_vae:
            self.vae_cls = nn.Parameter(torch.zeros(1, 1, d))
            self.vae_state_proj = nn.Linear(c.state_dim, d)
            self.vae_action_proj = nn.Linear(c.action_dim, d)
            self.vae_encoder = nn.ModuleList(EncoderLayer(*layer_args) for _ in range(c.n_vae_encoder_layers))
            self.vae_latent_proj = nn.Linear(d, 2 * c.latent_dim)
            # Derived, not learned: kept out of the state dict.
            self.register_buffer("vae_pos", sinusoidal_positions(2 + c.chunk_size, d)[None], persistent=False)

        self.latent_proj = nn.Linear(c.latent_dim, d)
        self.state_proj = nn.Linear(c.state_dim, d)
        self.pos_1d = nn.Parameter(torch.zeros(1, 2, d))  # positions of the [latent, state] tokens
        self.encoder = nn.ModuleList(EncoderLayer(*layer_args) for _ in range(c.n_encoder_layers))
        # ACT's "k learned queries": zero content plus a learned position per chunk step.
        self.query_pos = nn.Parameter(torch.zeros(1, c.chunk_size, d))
        self.decoder = nn.ModuleList(DecoderLayer(*layer_args) for _ in range(c.n_decoder_layers))
        self.decoder_norm = nn.LayerNorm(d)  # the "shared normalized representation" of paper 003 A.4

        self.action_head = nn.Linear(d, c.action_dim)
        self.mask_head = nn.Linear(d, 1) if c.mask.enabled else None
        self._reset_parameters()

    def _reset_parameters(self) -> None:
        # Xavier on the transformer weights as in ACT; small normal init for the learned embeddings.
        for module in (self.encoder, self.decoder, *([self.vae_encoder] if self.config.use_vae else [])):
            for p in module.parameters():
                if p.dim() > 1:
                    nn.init.xavier_uniform_(p)
        for p in (self.pos_1d, self.query_pos, self.text_pos, getattr(self, "vae_cls", None)):
            if p is not None:
                nn.init.normal_(p, std=0.02)

    def encode_latent(self, state: Tensor, action: Tensor, action_is_pad: Tensor) -> tuple[Tensor, Tensor]:
        """CVAE posterior. state: (B, S); action: (B, k, D); action_is_pad: (B, k). Returns mu, logvar: (B, L)."""
        b = state.shape[0]
        tokens = torch.cat(
            [self.vae_cls.expand(b, -1, -1), self.vae_state_proj(state)[:, None], self.vae_action_proj(action)], dim=1
        )
        pad = torch.cat([torch.zeros(b, 2, dtype=torch.bool, device=state.device), action_is_pad], dim=1)
        for layer in self.vae_encoder:
            tokens = layer(tokens, self.vae_pos, key_padding_mask=pad)
        mu, logvar = self.vae_latent_proj(tokens[:, 0]).chunk(2, dim=-1)
        return mu, logvar

    def forward(
        self,
        images: list[Tensor],
        state: Tensor,
        texts: list[str] | None = None,
        action: Tensor | None = None,
        action_is_pad: Tensor | None = None,
        aux: dict | None = None,
        privileged: Tensor | None = None,
        teacher: Tensor | None = None,
        as_rendered: Tensor | None = None,
    ) -> tuple[Tensor, Tensor | None, tuple[Tensor, Tensor] | None]:
        """Predict a normalised action chunk and its validity logits.

        images: one (B, 3, H, W) ImageNet-normalised tensor per camera, in `config.cameras` order;
        state: (B, S) normalised; texts: B strings (when text is on);
        action: (B, k, D) normalised and action_is_pad: (B, k), only to sample z from the CVAE posterior;
        aux: a dict to receive the focus backbone's outputs ("focus": its dict over the n_cam*B images, camera-major;
        "positions": (B, K, 3) in metres), for the localisation losses;
        privileged: (B, K, 4) true slot positions (m) and presence, for the oracle (`vision.backbone="oracle"`);
        teacher: the same, in training, for the focus backbone's `vision.position_teacher`;
        as_rendered: (B,) bool, in training, the samples `vision.gripper_swap` may pair.
        Returns actions (B, k, D), mask_logits (B, k) or None, (mu, logvar) each (B, latent) or None.
        """
        c = self.config
        b = state.shape[0]
        if c.use_vae and self.training and action is not None:
            mu, logvar = self.encode_latent(state, action, action_is_pad)
            z = mu + torch.randn_like(mu) * (0.5 * logvar).exp()
            posterior = (mu, logvar)
        else:
            # Inference (and evaluation) uses the prior mean z = 0, as ACT does.
            z = state.new_zeros(b, c.latent_dim)
            posterior = None

        txt = txt_pad = None
        if self.text is not None:
            txt, txt_pad = self.text(texts)  # (B, L, D), (B, L); encodes each distinct instruction once

        # All cameras through the shared trunk in one call: one larger batch is faster than n small ones.
        if self.oracle:
            if privileged is None:
                raise ValueError("the oracle policy needs the true object positions (focus.positions, focus.present)")
            vis, vis_pos = self.position_tokens(privileged)  # (B, K, D) each
        elif self.focus:
            cond = masked_mean(txt, txt_pad) if txt is not None else None
            teach = c.vision.position_teacher if self.training else 0.0
            vis, vis_pos, focus_aux = self.vision(
                images, cond, teacher=teacher, teacher_prob=teach, state=state, as_rendered=as_rendered
            )
            if aux is not None:
                aux.update(focus_aux)
        else:
            n_cam = len(images)
            vis, vis_pos = self.vision(torch.cat(images, dim=0))  # (n_cam*B, N, D), (1, N, D)
            n = vis.shape[1]
            vis = vis.view(n_cam, b, n, -1) + self.camera_embed.weight[:, None, None, :]
            vis = vis.permute(1, 0, 2, 3).reshape(b, n_cam * n, -1)  # (B, n_cam*N, D), camera-major
            vis_pos = vis_pos.repeat(1, n_cam, 1)

        tokens = [self.latent_proj(z)[:, None], self.state_proj(state)[:, None]]
        pos = [self.pos_1d.expand(b, -1, -1)]
        pad = None
        if txt is not None:
            if self.bca is not None:
                # Both fused streams replace their inputs in the encoder sequence (paper 003 Fig. 3/4c); visual
                # queries carry their 2-D positions, as in the encoder.
                vis, txt = self.bca(vis, txt, txt_pad, visual_pos=vis_pos)
            tokens.append(txt)
            pos.append(self.text_pos.expand(b, txt.shape[1], -1))
            no_pad = torch.zeros(b, 2, dtype=torch.bool, device=state.device)
            pad = torch.cat([no_pad, txt_pad, torch.zeros(b, vis.shape[1], dtype=torch.bool, device=state.device)], 1)
        tokens.append(vis)
        pos.append(vis_pos.expand(b, -1, -1))
        x = torch.cat(tokens, dim=1)
        pos = torch.cat(pos, dim=1)

        for layer in self.encoder:
            x = layer(x, pos, key_padding_mask=pad)
        q = torch.zeros(b, c.chunk_size, c.dim_model, dtype=x.dtype, device=x.device)
        for layer in self.decoder:
            q = layer(q, x, self.query_pos, pos, pad)
        h = self.decoder_norm(q)  # (B, k, D)

        actions = self.action_head(h)
        mask_logits = self.mask_head(h).squeeze(-1) if self.mask_head is not None else None
        return actions, mask_logits, posterior


class ActPolicy(Policy):
    """ACT + action-validity mask head behind the `Policy` contract (see models/base.py)."""

    name = "act"
    config_class = ActConfig
    config: ActConfig

    def __init__(self, config: ActConfig, stats: Mapping[str, Any] | None = None):
        super().__init__(config, stats)
        self.model = ActModel(config)

    def _inputs(self, batch: Mapping[str, Any]) -> tuple[list[Tensor], Tensor, list[str] | None, Tensor | None]:
        """(images, normalised state, texts, true slots (B, K, 4) for the oracle else None)."""
        state, texts = self.state_input(batch), self.texts_input(batch)
        if self.config.privileged:
            return [], state, texts, oracle_slots(batch, self.device)
        return self.camera_images(batch, normalize=True), state, texts, None

    def forward(self, batch: dict, step: int) -> tuple[Tensor, dict[str, float]]:
        """Loss = L1 (valid steps) + λ(step)·BCE (all k steps) + kl_weight·KL; metrics as floats.

        batch: see the class docstring of `Policy`; needs action (B, k, D) and action_is_pad (B, k).
        """
        c = self.config
        self.check_batch(batch, training=True)
        images, state, texts, privileged = self._inputs(batch)
        target, is_pad = self.action_targets(batch)
        aux: dict = {}
        focus = c.vision.backbone == "focus"
        teacher = position_teacher_slots(batch, c.vision.position_teacher, self.device) if focus else None
        rendered = gripper_swap_frames(batch, c.vision.gripper_swap, self.training, self.device) if focus else None
        pred, mask_logits, posterior = self.model(
            images, state, texts, target, is_pad, aux=aux, privileged=privileged, teacher=teacher, as_rendered=rendered
        )

        # L1 averaged over the valid (non-padded) elements of the whole batch (paper 003 A.4 "averaged over
        # the available steps"), not diluted by the padded tail as a plain mean over k would be.
        valid = (~is_pad).to(pred.dtype)
        n_valid = valid.sum() * c.action_dim
        l1 = ((pred - target).abs() * valid[..., None]).sum() / n_valid.clamp_min(1.0)
        metrics = {"l1": l1.item()}
        loss = self.add_mask_loss(l1, mask_logits, is_pad, step, metrics)
        if posterior is not None:
            mu, logvar = posterior
            kl = (-0.5 * (1 + logvar - mu.pow(2) - logvar.exp())).sum(-1).mean()
            loss = loss + c.kl_weight * kl
            metrics["kl"] = kl.item()
        else:
            metrics["kl"] = 0.0
        loss = self.add_localization_loss(loss, batch, aux, self.model.vision, self.processor.normalize_image, metrics)
        metrics["loss"] = loss.item()
        return loss, metrics

    def focus_condition(self, texts: list[str]) -> Tensor:
        """The FiLM condition ActModel gives the focus backbone: the mean of the instruction's text tokens."""
        if self.model.text is None:
            raise ValueError("fit.data.referral needs a policy that reads its instruction (policy.text.mode != none)")
        txt, txt_pad = self.model.text(texts)
        return masked_mean(txt, txt_pad)

    @torch.no_grad()
    def predict_action_chunk(self, batch: dict) -> dict[str, Tensor]:
        """{"action": (B, k, D) unnormalised, "valid_prob": (B, k)} with z = 0. Call `eval()` first."""
        self.check_batch(batch, training=False)
        images, state, texts, privileged = self._inputs(batch)
        pred, mask_logits, _ = self.model(images, state, texts, privileged=privileged)
        return self.chunk_output(self.processor.unnormalize_action(pred), mask_logits)

    def backbone_parameters(self) -> list[nn.Parameter]:
        """The ResNet trunk (none for the focus and oracle backbones, which train at the policy's rate)."""
        return self.model.vision.backbone_parameters() if self.model.vision is not None else []

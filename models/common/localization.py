"""Object-localisation supervision of the focus backbone (issue 17): its settings and its training losses.

The network that these losses train (heat maps, keypoints, visibility, the position head, the crop encoder) is in
models/common/focus.py; what is here runs in training only, on the targets a batch carries: per camera the
relevant-object masks (`focus.masks.<cam>`), the objects' 3-D positions (`focus.positions`, `focus.present`) and a
crop of the target (`focus.object_crop`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import torch
import torch.nn.functional as F
from torch import Tensor

from data.keys import (
    FOCUS_OBJECT_CROP,
    FOCUS_OBJECT_CROP_VALID,
    FOCUS_OBJECT_NAME,
    FOCUS_POSITIONS,
    FOCUS_PRESENT,
    FOCUS_REFERRAL_TASK,
    focus_mask_key,
    focus_referral_key,
    focus_robot_key,
    image_key,
)
from models.common.focus import POSITION_GATES, POSITION_SCALE, FocusEncoder, pixel_coordinates


@dataclass
class LocalizationConfig:
    """Object-localisation supervision (issue 17, beyond both papers; focus backbone only): from the visual features,
    where the current sub-task's objects are. Per camera the heat maps learn the relevant-object masks (cross-entropy),
    their soft-argmax the mask centroid (L1) and a visibility bit (BCE); with `position_weight > 0` a linear head on
    every camera's object-slot tokens regresses the objects' 3-D positions (L1 in units of `POSITION_SCALE` m) where
    the batch has them. Training only: inference skips nothing and computes nothing extra (the heat maps are part
    of the forward pass anyway). Batches without the targets (no masks in the dataset) train without these terms.

    enabled=False, or weight 0, turns the mask terms off; checkpoints written before the field existed read as off.
    """

    enabled: bool = False
    weight: float = 1.0
    position_weight: float = 1.0
    # Paper 002 §3.2's object embedding, as a training signal: an encoder of the target's own crop (training only)
    # and the target slot's features of the full / masked / crop view are pulled together, apart from other objects'
    # crops in the batch (supervised contrastive, crops of the same named object are positives). 0 = off (no
    # encoder is built). See README, results table 0, for whether it helps.
    object_embedding_weight: float = 0.0
    # The heat maps' loss on the referrals a training set draws (fit.data.referral: another object of the scene named
    # instead of the target; one more backbone pass over those samples), as a multiple of `weight`. Off while the
    # data carry no referrals.
    referral_weight: float = 1.0

    def errors(self) -> list[str]:
        out = []
        weights = (self.weight, self.position_weight, self.object_embedding_weight, self.referral_weight)
        if not all(w >= 0 for w in weights):
            out.append(
                "localization.weight, position_weight, object_embedding_weight and referral_weight must be >= 0, got "
                + ", ".join(str(w) for w in weights)
            )
        return out


def object_embedding_loss(slot: Tensor, crop: Tensor, names: Tensor, valid: Tensor, temperature: float = 0.1):
    """Supervised contrastive loss (Khosla et al. 2020) between the target slots' embeddings (B, E) and the crops'
    (B, E), both unit norm: row i's positives are the crops of samples showing the same named object (names (B,),
    -1 = unnamed: only itself); rows and columns without a crop (valid False) are left out. Returns a scalar."""
    keep = valid.bool()
    if keep.sum() < 2:
        return slot.new_zeros(())
    slot, crop, names = slot[keep].float(), crop[keep].float(), names[keep]
    logits = slot @ crop.T / temperature  # (n, n)
    same = (names[:, None] == names[None, :]) & (names[:, None] >= 0)
    positive = same | torch.eye(len(names), dtype=torch.bool, device=names.device)
    log_p = logits.log_softmax(-1)
    return -((log_p * positive).sum(-1) / positive.sum(-1)).mean()


def position_loss(predicted: Tensor, target: Tensor, present: Tensor) -> Tensor:
    """L1 over xyz in POSITION_SCALE units, mean over present slots. predicted / target (B, K, 3) m, present (B, K)."""
    err = (predicted.float() - target.float()).abs().sum(-1) / POSITION_SCALE
    weight = present.float()
    return (err * weight).sum() / weight.sum().clamp_min(1.0)


# A predicted log-scale outside this range is clamped in the likelihood: below e^-5 (0.7 mm) no error is that
# small, above e^2 (0.7 m) no estimate is that far; the clamp keeps one wild sample from blowing up the loss.
LOG_SCALE_RANGE = (-5.0, 2.0)


def position_scale_loss(log_scales: Tensor, estimates: Tensor, target: Tensor, present: Tensor) -> Tensor:
    """The Laplace negative log-likelihood of each estimate's own error under its predicted scale, mean over present
    slots and estimates: |e| / b + log b with |e| the mean absolute error over xyz in POSITION_SCALE units, detached
    (the scales learn how far off each estimate is; they never move the estimates). log_scales (B, K, E), estimates
    (B, K, E, 3) m, target (B, K, 3) m, present (B, K). Minimised at b = |e|: the scales are the expected errors."""
    err = (estimates.detach().float() - target.float()[:, :, None]).abs().mean(-1) / POSITION_SCALE  # (B, K, E)
    log_b = log_scales.float().clamp(*LOG_SCALE_RANGE)
    nll = err * torch.exp(-log_b) + log_b
    weight = present.float()[..., None].expand_as(nll)
    return (nll * weight).sum() / weight.sum().clamp_min(1.0)


def mask_targets(masks: Tensor, cells: tuple[int, int]) -> tuple[Tensor, Tensor, Tensor]:
    """Relevant-object masks (N, K, H, W) {0, 1} -> per slot the target distribution over the (h, w) heat-map cells
    (the fraction of each cell the object covers, normalised), its centroid (N, K, 2) in [-1, 1] keypoint coordinates
    and visibility (N, K) bool (at least one pixel)."""
    n, k, height, width = masks.shape
    m = masks.float()
    area = m.flatten(2).sum(-1)  # (N, K) pixels
    visible = area >= 1
    xs = (torch.arange(width, device=m.device, dtype=m.dtype) + 0.5) / width * 2 - 1
    ys = (torch.arange(height, device=m.device, dtype=m.dtype) + 0.5) / height * 2 - 1
    safe = area.clamp_min(1.0)
    centroid = torch.stack([(m.sum(2) * xs).sum(-1) / safe, (m.sum(3) * ys).sum(-1) / safe], dim=-1)
    h, w = cells
    cover = F.adaptive_avg_pool2d(m, (h, w)) if (height, width) != (h, w) else m
    dist = cover / cover.flatten(2).sum(-1).clamp_min(1e-8)[..., None, None]
    return dist, centroid, visible


def localization_loss(out: dict[str, Tensor], masks: Tensor) -> tuple[Tensor, dict[str, float]]:
    """Heat-map cross-entropy + keypoint L1 to the mask centroid (visible slots) + visibility BCE (all slots).

    out: a FocusBackbone output over N images; masks: (N, K, H, W) {0, 1} relevant-object masks of those images.
    Returns the loss and metrics: the three parts and the mean keypoint error in pixels of the visible slots.
    """
    heat = out["heat_logits"].float()
    n, k, h, w = heat.shape
    height, width = masks.shape[-2:]
    dist, centroid, visible = mask_targets(masks, (h, w))
    log_p = heat.flatten(2).log_softmax(-1).view(n, k, h, w)
    weight = visible.float()
    n_visible = weight.sum().clamp_min(1.0)
    ce = (-(dist * log_p).flatten(2).sum(-1) * weight).sum() / n_visible
    err = (out["keypoints"].float() - centroid).abs().sum(-1)  # (N, K) in keypoint units
    l1 = (err * weight).sum() / n_visible
    vis = F.binary_cross_entropy_with_logits(out["visibility_logits"].float(), weight)
    pixels = pixel_coordinates(out["keypoints"].float(), height, width) - pixel_coordinates(centroid, height, width)
    px_err = (pixels.norm(dim=-1) * weight).sum() / n_visible
    loss = ce + l1 + vis
    metrics = {"loc_ce": ce.item(), "loc_l1": l1.item(), "loc_vis": vis.item(), "loc_px": px_err.item()}
    if not math.isfinite(metrics["loc_px"]):
        metrics["loc_px"] = float("nan")
    return loss, metrics


def _slot_loss(
    focus: dict[str, Tensor], batch: Mapping[str, Any], mask_keys: list[str], cameras: list[str], device,
    rows: Tensor | None = None,
) -> tuple[Tensor, dict[str, float]]:
    """localization_loss of a backbone output against the batch's masks under `mask_keys` (one per camera), with the
    robot's where the backbone has a robot slot; rows: the batch rows `focus` was computed on (None = all)."""

    def gather(key: str) -> Tensor:
        t = batch[key].to(device)
        return t if rows is None else t[rows]

    masks = torch.cat([gather(k) for k in mask_keys], dim=0)  # camera-major, like the images
    if focus["heat_logits"].shape[1] > masks.shape[1]:  # a robot slot (vision.robot_slot)
        robot_keys = [focus_robot_key(cam) for cam in cameras]
        if all(k in batch for k in robot_keys):
            robot = torch.cat([gather(k) for k in robot_keys], dim=0)
            masks = torch.cat([masks, robot.to(masks.dtype)], dim=1)
        else:  # no robot masks in this data: the object slots alone are supervised
            k = masks.shape[1]
            focus = {**focus, **{n: focus[n][:, :k] for n in ("heat_logits", "keypoints", "visibility_logits")}}
    return localization_loss(focus, masks)


def referral_terms(
    cfg: LocalizationConfig,
    batch: Mapping[str, Any],
    cameras: list[str],
    device,
    encoder: FocusEncoder,
    normalize_image: Callable[[Tensor], Tensor],
    condition: Callable[[list[str]], Tensor],
) -> tuple[Tensor | None, dict[str, float]]:
    """The heat maps' loss on the batch's referrals (fit.data.referral), weighted by cfg.weight * referral_weight:
    the backbone runs once more on the samples that carry one (their camera images through `normalize_image`, the
    policy's own), conditioned on the referral's instruction (`condition`: B' instructions -> (B', cond_dim), the
    policy's own text path), against its masks. (None, {}) without referrals or with the weight at 0."""
    referral_keys = [focus_referral_key(cam) for cam in cameras]
    texts = list(batch.get(FOCUS_REFERRAL_TASK, []))
    picked = [i for i, t in enumerate(texts) if t]
    if cfg.weight * cfg.referral_weight <= 0 or not picked or not all(k in batch for k in referral_keys):
        return None, {}
    rows = torch.tensor(picked, device=device)
    images = [normalize_image(batch[image_key(cam)].to(device)[rows]) for cam in cameras]
    out = encoder.focus_maps(images, condition([texts[i] for i in picked]))
    loc, metrics = _slot_loss(out, batch, referral_keys, cameras, device, rows)
    named = {"loc_ref_ce": metrics["loc_ce"], "loc_ref_px": metrics["loc_px"]}
    return cfg.weight * cfg.referral_weight * loc, named


def localization_terms(
    cfg: LocalizationConfig,
    batch: Mapping[str, Any],
    aux: dict,
    cameras: list[str],
    device,
    encoder: FocusEncoder | None = None,
    normalize_image: Callable[[Tensor], Tensor] | None = None,
) -> tuple[Tensor, dict[str, float]]:
    """The localisation loss of a policy with a FocusEncoder on whatever targets the batch carries: the mask terms
    where every camera has `focus.masks.<cam>`, the position term where it has `focus.positions` / `focus.present`,
    the object-embedding term where it has `focus.object_crop` (`encoder` and the policy's `normalize_image`)."""
    loss = aux["positions"].new_zeros(())
    metrics: dict[str, float] = {}
    mask_keys = [focus_mask_key(cam) for cam in cameras]
    if cfg.weight > 0 and all(k in batch for k in mask_keys):
        loc, metrics = _slot_loss(aux["focus"], batch, mask_keys, cameras, device)
        loss = loss + cfg.weight * loc
    if cfg.position_weight > 0 and FOCUS_POSITIONS in batch and FOCUS_PRESENT in batch:
        target, present = batch[FOCUS_POSITIONS].to(device), batch[FOCUS_PRESENT].to(device)
        pos_l1 = position_loss(aux["positions"], target, present)
        loss = loss + cfg.position_weight * pos_l1
        metrics["loc_pos"] = pos_l1.item()
        # vision.wrist_ray: the position head's and the wrist ray's own estimates learn the positions too, each on
        # its own, so the gate that mixes them chooses between two trained estimates (models.common.focus.WristRayHead)
        for name, branch in aux.get("position_branches", {}).items():
            branch_l1 = position_loss(branch, target, present)
            loss = loss + cfg.position_weight * branch_l1
            metrics[f"loc_pos_{name}"] = branch_l1.item()
        if "position_log_scales" in aux:  # vision.wrist_mix=precision: each estimate's predicted error scale
            branches = torch.stack([aux["position_branches"][name] for name in ("head", "wrist")], dim=2)  # (B,K,2,3)
            nll = position_scale_loss(aux["position_log_scales"], branches, target, present)
            loss = loss + cfg.position_weight * nll
            metrics["loc_pos_nll"] = nll.item()
        for gate in POSITION_GATES:
            if gate in aux:
                metrics[gate] = aux[gate].float().mean().item()
    if cfg.object_embedding_weight > 0 and "slot_embedding" in aux and FOCUS_OBJECT_CROP in batch:
        crops = normalize_image(batch[FOCUS_OBJECT_CROP].to(device))
        emb = object_embedding_loss(
            aux["slot_embedding"],
            encoder.object_embedding(crops),
            batch[FOCUS_OBJECT_NAME].to(device),
            batch[FOCUS_OBJECT_CROP_VALID].to(device),
        )
        loss = loss + cfg.object_embedding_weight * emb
        metrics["loc_obj"] = emb.item()
    return loss, metrics


__all__ = [
    "LocalizationConfig",
    "localization_loss",
    "localization_terms",
    "mask_targets",
    "object_embedding_loss",
    "position_loss",
    "referral_terms",
]

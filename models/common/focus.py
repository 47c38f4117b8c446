"""The `focus` vision backbone: a small GroupNorm conv net that finds the instruction's objects and says where they are.

Beyond both papers (issue 17): on 2 CPU cores a ResNet-18 from random weights never learned to find "the red cylinder"
among distractors, while a policy given only the relevant objects' pixels did. This backbone makes that focus a
learned, supervised part of the network that runs on full views:

    image (B, 3, H, W) ─ stem: 2x2/2 conv 16 ─ 3x3/2 conv C ─┬─ 3x3 conv C + FiLM(instruction) ─ 3x3 conv C + FiLM ─ F
                                                               (stride 4: 24 x 32 cells at 96 x 128)
    F ─ 1x1 conv ─ K heat-map logits (K = 2 object slots: the sub-task's target, its related object)
      ├─ spatial softmax per slot ─ keypoint (x, y) in [-1, 1] (soft-argmax around the peak) + pooled features
      ├─ max logit ─ affine ─ visibility logit per slot
      └─ TSA (optional) ─ average pool ─ 1x1 conv ─ coarse map tokens (with 2-D sine positions)

Tokens per image: K keypoint tokens (Linear of [x, y, visibility, pooled features]) and the coarse map tokens.
The heat maps are trained with the relevant-object masks when the batch has them (models/common/localization.py),
so "where is the target" is learned from every pixel of every frame instead of from the action loss alone; at
inference they cost one 1x1 convolution.

Choices: GroupNorm (per-sample statistics; diffusion_policy's choice for trunks trained from scratch); FiLM from the
pooled instruction features on the last two convolutions (Perez et al. 2018), zero-initialised so it starts as the
identity; the stem's 2x2 stride-2 "patchify" costs a tenth of a 3x3 conv at full resolution (scripts/bench_train.py).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from data.keys import FOCUS_POSITIONS, FOCUS_PRESENT, FRAME_AS_RENDERED
from models.common.vision import TemperatureScaledSpatialAttention, shared_or_new_tsa, sinusoidal_positions_2d

# The two object slots every sub-task fills: the object it acts on and the one it relates it to (receptacle or base of
# a place; empty during a grasp).
FOCUS_SLOTS = ("target", "related")
# With `vision.robot_slot`, one more heat map after them: the gripper, trained on the masks' ROBOT_INSTANCE pixels. The
# robot's state says where it is in the world, so its keypoint tells the position head where a camera looks (a moved
# camera moves the gripper's keypoint and the objects' alike; issue 25's `camera` preset).
ROBOT_SLOT = "robot"
# What FocusEncoder gives the policy (`tokens`) and what its position head reads (`position_from`); see FocusEncoder.
ENCODER_TOKENS = ("all", "positions")
POSITION_INPUTS = ("slots", "keypoints")
GROUP_CHANNELS = 8  # channels per GroupNorm group
STRIDE = 4  # input pixels per heat-map cell


def _group_norm(channels: int) -> nn.GroupNorm:
    return nn.GroupNorm(max(1, channels // GROUP_CHANNELS), channels)


class FiLM(nn.Module):
    """Feature-wise affine from a conditioning vector: `x * (1 + gamma(c)) + beta(c)`, the identity at init."""

    def __init__(self, cond_dim: int, channels: int):
        super().__init__()
        self.proj = nn.Linear(cond_dim, 2 * channels)
        nn.init.zeros_(self.proj.weight)
        nn.init.zeros_(self.proj.bias)

    def forward(self, x: Tensor, cond: Tensor) -> Tensor:
        """x: (N, C, h, w); cond: (N, cond_dim)."""
        gamma, beta = self.proj(cond)[:, :, None, None].chunk(2, dim=1)
        return x * (1 + gamma) + beta


def camera_windows(peak_window: int | Sequence[int], n_cameras: int) -> list[int]:
    """`vision.peak_window` as one window per camera: an integer for every camera, or a list with one per camera (in
    the policy's `cameras` order). Why per camera: the top camera sees ~8-pixel objects, where a window keeps a map
    split between look-alikes on the likelier one; the wrist camera sees the target large, where a 5-cell window
    around the peak cuts the object and the keypoint follows the peak instead of the object (issue 25)."""
    if not valid_peak_window(peak_window, n_cameras):
        raise ValueError(
            f"vision.peak_window={peak_window!r} must be an integer >= 0 or a list of one per camera ({n_cameras}); "
            "0 = soft-argmax over the whole map"
        )
    return [peak_window] * n_cameras if isinstance(peak_window, int) else list(peak_window)


def _valid_per_camera(value, n_cameras: int | None, valid_one: Callable[[Any], bool]) -> bool:
    """One valid value for every camera, or a list of them with one per camera (any length while the cameras are
    not known: None)."""
    if isinstance(value, (list, tuple)):
        return (n_cameras is None or len(value) == n_cameras) and all(map(valid_one, value))
    return valid_one(value)


def valid_peak_window(peak_window, n_cameras: int | None) -> bool:
    """An integer >= 0, or a list of them with one per camera."""
    is_window = lambda w: isinstance(w, int) and not isinstance(w, bool) and w >= 0  # noqa: E731
    return _valid_per_camera(peak_window, n_cameras, is_window)


def valid_position_swap(position_swap, n_cameras: int | None) -> bool:
    """A share in [0, 1], or a list of them with one per camera."""
    is_share = lambda p: isinstance(p, (int, float)) and not isinstance(p, bool) and 0.0 <= p <= 1.0  # noqa: E731
    return _valid_per_camera(position_swap, n_cameras, is_share)


def valid_end_effector_dims(dims, state_dim: int) -> bool:
    """`vision.end_effector_dims`: 3 distinct dims of a state of `state_dim` numbers (the gripper's xyz)."""
    dims = list(dims)
    return len(dims) == 3 and len(set(dims)) == 3 and all(isinstance(d, int) and 0 <= d < state_dim for d in dims)


def check_position_estimates(vision, cameras: Sequence[str], state_dim: int, need) -> None:
    """The wrist ray / table lift settings of a policy's `vision` config (ACT's and π's alike: the same field
    names): `need(ok, message)` for each rule, the caller's way of refusing."""
    ray, lift = vision.wrist_ray, vision.table_lift
    if ray is not None:
        need(
            vision.backbone == "focus" and vision.position_state,
            f"vision.wrist_ray is the focus backbone's position head reading the state; it needs "
            f"vision.backbone=focus and vision.position_state=true, got backbone={vision.backbone!r}, "
            f"position_state={vision.position_state}",
        )
        need(not cameras or ray in cameras, f"vision.wrist_ray={ray!r} must name one of the cameras {list(cameras)}")
        need(
            valid_end_effector_dims(vision.end_effector_dims, state_dim),
            f"vision.end_effector_dims must be 3 distinct dims of the state (state_dim {state_dim}), "
            f"got {list(vision.end_effector_dims)}",
        )
    if lift is not None:
        need(
            ray is not None and vision.wrist_mix == "gate" and lift != ray,
            f"vision.table_lift is a third estimate of the wrist ray's gate: it needs vision.wrist_ray set to "
            f"another camera and vision.wrist_mix=gate, got table_lift={lift!r}, wrist_ray={ray!r}, "
            f"wrist_mix={vision.wrist_mix!r}",
        )
        need(not cameras or lift in cameras, f"vision.table_lift={lift!r} must name one of the cameras {list(cameras)}")
    need(
        not vision.table_lift_relative or (lift is not None and vision.robot_slot),
        f"vision.table_lift_relative=true reads the gripper's keypoint in the lift's camera: it needs "
        f"vision.table_lift set and vision.robot_slot=true, got table_lift={lift!r}, robot_slot={vision.robot_slot}",
    )
    # The relative lift's training-only shares: each a share in [0, 1], and only with that lift.
    for name, what in (
        ("gripper_jitter", "moves the gripper's keypoint that the relative lift reads"),
        ("gripper_swap", "gives the relative lift another sample's gripper"),
    ):
        share = getattr(vision, name)
        need(
            isinstance(share, int | float) and not isinstance(share, bool) and 0.0 <= share <= 1.0,
            f"vision.{name} must be a share in [0, 1], got {share!r}",
        )
        need(
            not share or vision.table_lift_relative,
            f"vision.{name} {what}: it needs vision.table_lift_relative=true, got "
            f"table_lift_relative={vision.table_lift_relative}",
        )
    need(
        not vision.table_lift_both or vision.table_lift_relative,
        f"vision.table_lift_both=true keeps the plain lift beside the relative one: it needs "
        f"vision.table_lift_relative=true, got table_lift_relative={vision.table_lift_relative}",
    )
    window = vision.robot_window
    need(
        window is None or (isinstance(window, int) and not isinstance(window, bool) and window >= 0),
        f"vision.robot_window must be null (the camera's peak_window) or an integer >= 0 (0 = the whole map), "
        f"got {window!r}",
    )
    need(
        window is None or vision.robot_slot,
        f"vision.robot_window is the gripper slot's soft-argmax window: it needs vision.robot_slot=true, "
        f"got robot_slot={vision.robot_slot}",
    )
    mix = vision.wrist_mix
    need(mix in WRIST_MIXES, f"vision.wrist_mix must be one of {list(WRIST_MIXES)}, got {mix!r}")


def position_estimate_kwargs(vision, cameras: Sequence[str]) -> dict[str, Any]:
    """FocusEncoder's wrist ray / table lift arguments from a policy's `vision` config (ACT's and π's alike)."""

    def index(camera: str | None) -> int | None:
        return None if camera is None else list(cameras).index(camera)

    return {
        "wrist_camera": index(vision.wrist_ray), "end_effector_dims": vision.end_effector_dims,
        "wrist_mix": vision.wrist_mix, "lift_camera": index(vision.table_lift),
        "lift_relative": vision.table_lift_relative, "lift_both": vision.table_lift_both,
        "gripper_jitter": vision.gripper_jitter, "robot_window": vision.robot_window,
        "gripper_swap": vision.gripper_swap,
    }  # fmt: skip


def camera_swaps(position_swap: float | Sequence[float], n_cameras: int) -> list[float]:
    """`vision.position_swap` as one share per camera (a number for every camera, or a list in `cameras` order)."""
    if not valid_position_swap(position_swap, n_cameras):
        raise ValueError(
            f"vision.position_swap={position_swap!r} must be a share in [0, 1] or a list of one per camera "
            f"({n_cameras}); 0 = off"
        )
    shares = position_swap if isinstance(position_swap, (list, tuple)) else [position_swap] * n_cameras
    return [float(share) for share in shares]


def swap_camera_inputs(per_camera: Tensor, shares: Sequence[float]) -> Tensor:
    """per_camera: (n_cam, B, F), one camera's position-head input per sample. With probability shares[c] per
    sample, camera c's input is replaced by camera c's input of another sample of the batch (the others untouched).

    Why (issue 25, table 1b): the recipe's clean failures mostly start with a top-camera keypoint under 1 px off and
    a wrist keypoint 25-60 px off, on another thing in the wrist view; the position head trusts the wrist and its
    3-D estimate lands 3-8 cm away, beyond the 2 cm the decoder tolerates (table 1c). A wrist view that is right
    in 99 % of the training samples never teaches the head to doubt it; one that disagrees with the top camera
    and the state in a share of them does, while the target stays the truth."""
    n_cam, b = per_camera.shape[:2]
    if b < 2 or not any(shares):
        return per_camera
    out = per_camera.clone()
    for c, share in enumerate(shares):
        if share <= 0:
            continue
        other = (torch.arange(b, device=per_camera.device) + torch.randint(1, b, (b,), device=per_camera.device)) % b
        swap = torch.rand(b, device=per_camera.device) < share
        out[c] = torch.where(swap[:, None], per_camera[c, other], per_camera[c])
    return out


# vision.gripper_jitter's offset, per axis, in the keypoints' [-1, 1] coordinates: up to 0.15 is ~10 px across and
# ~7 px down the 96x128 top camera (~4 cm on the table), the size of the gripper keypoint's error that a new table
# made (the relative lift's `table` calls: 4.2 px at the median, 40 % of them 8 px or more).
GRIPPER_JITTER_SIZE = 0.15


def jitter_gripper_keypoint(geometry: Tensor, n_slots: int, share: float) -> Tensor:
    """geometry: (B, heat_slots * 3) one camera's keypoints + visibilities, the gripper's slot after the n_slots
    objects'. With probability `share` per sample the gripper's keypoint moves by a uniform offset of up to
    GRIPPER_JITTER_SIZE per axis (the rest untouched); training only (`vision.gripper_jitter`)."""
    b = geometry.shape[0]
    if share <= 0:
        return geometry
    out = geometry.clone().view(b, -1, 3)
    offset = (torch.rand(b, 2, device=geometry.device) * 2 - 1) * GRIPPER_JITTER_SIZE
    moved = (torch.rand(b, device=geometry.device) < share)[:, None]
    out[:, n_slots, :2] += (offset * moved).to(out.dtype)
    return out.view(b, -1)


def gripper_swap_rows(as_rendered: Tensor, share: float) -> Tensor:
    """as_rendered: (B,) bool, the samples whose frames are as the camera rendered them (data.keys.FRAME_AS_RENDERED)
    -> (B,) long: for each such sample, with probability `share`, another such sample of the batch; every other row
    its own index. Only as-rendered frames are paired: the training camera is fixed, so two of them place the
    gripper's keypoint and the target's in one image frame, where a geometric warp or a random shift would move one
    of them by up to ~15 px (~7 cm) against the other."""
    b = as_rendered.shape[0]
    rows = torch.arange(b, device=as_rendered.device)
    ok = as_rendered.bool()
    pool = rows[ok]
    if share <= 0 or len(pool) < 2:
        return rows
    place = torch.cumsum(ok.long(), 0) - 1  # each as-rendered sample's place in the pool
    other = pool[(place + torch.randint(1, len(pool), (b,), device=rows.device)) % len(pool)]
    return torch.where(ok & (torch.rand(b, device=rows.device) < share), other, rows)


def with_gripper_of(geometry: Tensor, rows: Tensor, n_slots: int) -> Tensor:
    """geometry: (B, heat_slots * 3) one camera's keypoints + visibilities -> the same with the gripper's slot (after
    the n_slots objects') taken from sample rows[i]; the objects' slots untouched."""
    b = geometry.shape[0]
    out = geometry.clone().view(b, -1, 3)
    out[:, n_slots] = geometry.view(b, -1, 3)[rows, n_slots]
    return out.view(b, -1)


def soft_argmax(logits: Tensor, window: int | Tensor = 0) -> tuple[Tensor, Tensor]:
    """logits: (N, K, h, w) -> probabilities (N, K, h, w) (softmax over each map), keypoints (N, K, 2) as (x, y).

    Coordinates are cell centres mapped to [-1, 1] (x: -1 = left edge of the image, y: -1 = top edge), so a keypoint
    reads the same at any feature resolution; `pixel_coordinates` turns them into pixels.

    window > 0: the softmax runs over the `window` x `window` cells around each map's peak only (a local soft-argmax,
    as in pose estimation's integral regression around the argmax). A map split between two look-alike objects then
    points at the likelier one instead of at the table between them; 0 = the whole map. A (N,) integer tensor: one
    window per sample; (N, K): one per sample and map (its 0s the whole map).
    """
    n, k, h, w = logits.shape
    flat = logits.flatten(2).float()
    per_sample = isinstance(window, Tensor)
    if per_sample or window > 0:
        peak = flat.argmax(-1)  # (N, K)
        rows = torch.arange(h, device=logits.device)
        cols = torch.arange(w, device=logits.device)
        if per_sample:  # a window of 0 reaches every cell: half-width h + w
            per_map = window if window.ndim == 2 else window[:, None]  # (N, K) or (N, 1)
            half = torch.where(per_map > 0, per_map // 2, h + w).to(logits.device)[..., None]
        else:
            half = window // 2
        near_r = (rows[None, None, :] - (peak // w)[..., None]).abs() <= half  # (N, K, h)
        near_c = (cols[None, None, :] - (peak % w)[..., None]).abs() <= half  # (N, K, w)
        near = (near_r[..., :, None] & near_c[..., None, :]).flatten(2)
        flat = flat.masked_fill(~near, float("-inf"))
    probs = flat.softmax(-1).view(n, k, h, w)
    xs = (torch.arange(w, device=logits.device, dtype=probs.dtype) + 0.5) / w * 2 - 1
    ys = (torch.arange(h, device=logits.device, dtype=probs.dtype) + 0.5) / h * 2 - 1
    x = (probs.sum(2) * xs).sum(-1)
    y = (probs.sum(3) * ys).sum(-1)
    return probs, torch.stack([x, y], dim=-1)


def pixel_coordinates(keypoints: Tensor, height: int, width: int) -> Tensor:
    """(..., 2) keypoints in [-1, 1] -> (..., 2) pixel coordinates (x, y), 0 = centre of the first pixel."""
    scale = keypoints.new_tensor([width / 2, height / 2])
    return (keypoints + 1) * scale - 0.5


class FocusBackbone(nn.Module):
    """See the module docstring. forward(images (N, 3, H, W) normalised, cond (N, cond_dim)) -> dict:

    tokens (N, T, dim_model), pos (1, T, dim_model) with T = K + map cells, heat_logits (N, K, h, w) (h = ceil(H/4)),
    keypoints (N, K, 2) in [-1, 1], visibility_logits (N, K), slot_features (N, K, dim_model) (the keypoint tokens).
    """

    def __init__(
        self,
        dim_model: int,
        cond_dim: int,
        channels: int = 32,
        map_pool: int = 8,
        use_tsa: bool = True,
        tsa_temperature: float = 1.0,
        tsa_kernel_size: int = 7,
        peak_window: int = 0,
        *,
        tsa: TemperatureScaledSpatialAttention | None = None,
        n_slots: int = len(FOCUS_SLOTS),
    ):
        super().__init__()
        if peak_window < 0:
            raise ValueError(f"vision.peak_window={peak_window} must be >= 0 (0 = soft-argmax over the whole map)")
        self.peak_window = peak_window
        if channels < GROUP_CHANNELS or channels % GROUP_CHANNELS:
            raise ValueError(f"vision.channels={channels} must be a positive multiple of {GROUP_CHANNELS}")
        if map_pool < 1:
            raise ValueError(f"vision.map_pool={map_pool} must be >= 1")
        self.dim_model = dim_model
        self.map_pool = map_pool
        k = n_slots
        self.stem = nn.Sequential(
            nn.Conv2d(3, 16, 2, stride=2),
            _group_norm(16),
            nn.ReLU(inplace=True),
            nn.Conv2d(16, channels, 3, stride=2, padding=1),
            _group_norm(channels),
            nn.ReLU(inplace=True),
        )
        self.conv1 = nn.Conv2d(channels, channels, 3, padding=1)
        self.norm1 = _group_norm(channels)
        self.film1 = FiLM(cond_dim, channels)
        self.conv2 = nn.Conv2d(channels, channels, 3, padding=1)
        self.norm2 = _group_norm(channels)
        self.film2 = FiLM(cond_dim, channels)
        self.heat = nn.Conv2d(channels, k, 1)
        # Visibility from the peak logit of each slot's map: a present object makes a confident peak.
        self.visibility_scale = nn.Parameter(torch.ones(k))
        self.visibility_bias = nn.Parameter(torch.zeros(k))
        self.slot_proj = nn.Linear(3 + channels, dim_model)
        self.slot_pos = nn.Parameter(torch.randn(1, k, dim_model) * 0.02)
        self.tsa = shared_or_new_tsa(tsa, use_tsa, tsa_kernel_size, tsa_temperature)
        self.map_proj = nn.Conv2d(channels + k, dim_model, 1)
        self._pos_cache: dict[tuple, Tensor] = {}

    def backbone_parameters(self) -> list[nn.Parameter]:
        """The conv trunk (the loop's `backbone` learning-rate group)."""
        return [p for m in (self.stem, self.conv1, self.norm1, self.conv2, self.norm2) for p in m.parameters()]

    def _map_positions(self, h: int, w: int, device, dtype) -> Tensor:
        key = (h, w, device, dtype)
        if key not in self._pos_cache:
            self._pos_cache[key] = sinusoidal_positions_2d(h, w, self.dim_model, device=device, dtype=dtype)
        return self._pos_cache[key]

    def forward(self, images: Tensor, cond: Tensor, window: Tensor | None = None) -> dict[str, Tensor]:
        """window: (N,) one soft-argmax window per image, or (N, K) one per image and slot, instead of `peak_window`
        (FocusEncoder's per camera, and its robot slot's whole map)."""
        if images.ndim != 4 or images.shape[1] != 3:
            raise ValueError(f"FocusBackbone expects images (N, 3, H, W), got {tuple(images.shape)}")
        x = self.stem(images)
        x = F.relu(self.film1(self.norm1(self.conv1(x)), cond))
        x = F.relu(self.film2(self.norm2(self.conv2(x)), cond))  # (N, C, h, w)
        heat = self.heat(x)  # (N, K, h, w)
        probs, keypoints = soft_argmax(heat, self.peak_window if window is None else window)
        visibility = heat.flatten(2).amax(-1).float() * self.visibility_scale + self.visibility_bias  # (N, K)
        pooled = torch.einsum("nkhw,nchw->nkc", probs.to(x.dtype), x)
        slot_in = torch.cat([keypoints.to(x.dtype), torch.sigmoid(visibility).to(x.dtype)[..., None], pooled], -1)
        slots = self.slot_proj(slot_in)  # (N, K, D)

        fmap = self.tsa(x) if self.tsa is not None else x
        fmap = torch.cat([fmap, heat.to(fmap.dtype)], dim=1)
        if self.map_pool > 1:
            fmap = F.avg_pool2d(fmap, self.map_pool, ceil_mode=True)
        fmap = self.map_proj(fmap)  # (N, D, h', w')
        _, _, mh, mw = fmap.shape
        map_tokens = fmap.flatten(2).transpose(1, 2)
        pos = torch.cat([self.slot_pos.to(map_tokens.dtype), self._map_positions(mh, mw, fmap.device, fmap.dtype)], 1)
        return {
            "tokens": torch.cat([slots, map_tokens], dim=1),
            "pos": pos,
            "heat_logits": heat,
            "keypoints": keypoints,
            "visibility_logits": visibility,
            "slot_features": slots,
        }


# Object positions enter and leave the networks in units of this many metres (a tabletop spans a few of them).
POSITION_SCALE = 0.1
# vision.wrist_mix: how WristRayHead mixes its ray with the position head's estimate (see its docstring).
WRIST_MIXES = ("gate", "precision")
# WristRayHead's mixing weights in the encoder's aux, in the gate's order: the ray's, the lift's, the plain lift's
# beside a relative one (each present only where that estimate is); what training logs and eval.localisation records.
POSITION_GATES = ("wrist_gate", "lift_gate", "lift_plain_gate")


class PositionTokens(nn.Module):
    """One token per object slot from its 3-D position (m) and presence (0..1): an MLP of [xyz / POSITION_SCALE,
    presence] plus a learned slot position. The oracle rung feeds it the true positions, the focus encoder its
    position head's estimate."""

    def __init__(self, dim_model: int):
        super().__init__()
        self.proj = nn.Sequential(nn.Linear(4, dim_model), nn.ReLU(), nn.Linear(dim_model, dim_model))
        self.pos = nn.Parameter(torch.randn(1, len(FOCUS_SLOTS), dim_model) * 0.02)

    def forward(self, slots: Tensor) -> tuple[Tensor, Tensor]:
        """slots: (B, K, 4) position (m) + presence -> tokens (B, K, D), pos (B, K, D)."""
        scaled = torch.cat([slots[..., :3] / POSITION_SCALE, slots[..., 3:]], dim=-1)
        tokens = self.proj(scaled.to(self.pos.dtype))
        return tokens, self.pos.expand(slots.shape[0], -1, -1)


class ObjectEmbedding(nn.Module):
    """The object embedding of paper 002 §3.2 from a (3, S, S) crop of one object: a small conv net, mean-pooled,
    projected and L2-normalised to `dim` (their crop goes through a pretrained VLM; none can be fetched here)."""

    def __init__(self, dim: int, channels: int = 32):
        super().__init__()
        layers, c_in = [], 3
        for c_out in (channels, 2 * channels, 2 * channels):
            layers += [nn.Conv2d(c_in, c_out, 3, stride=2, padding=1), _group_norm(c_out), nn.ReLU(inplace=True)]
            c_in = c_out
        self.net = nn.Sequential(*layers)
        self.proj = nn.Linear(c_in, dim)

    def forward(self, crops: Tensor) -> Tensor:
        """crops: (B, 3, S, S) normalised -> (B, dim), unit norm."""
        return F.normalize(self.proj(self.net(crops).mean((2, 3))), dim=-1)


class TableLift(nn.Module):
    """Each object slot's 3-D position from one fixed camera's keypoint of that slot alone (`vision.table_lift`,
    issue 25).

    Why: the grasp calls of the wrist-ray cells had the top camera's target keypoint 0.5-0.8 px from the mask
    centroid and the position head's estimate 3-12 cm off. A fixed camera maps a point resting on the table to the
    table by a homography (about 0.5 cm per top-camera pixel here), a function of the one keypoint: an MLP of the slot's
    (x, y, visibility) plus which slot it is has that form and reads nothing else (not the layout, the state or the
    pixels' appearance). Measured (table 1, `wrist + top lift`): with the gripper over 15 cm from the target it is
    1.3 cm off at the median on `clean` where the position head is 3.9. It is wrong where the object is off the table
    or under the gripper (carried, or within 5 cm: 2.5 cm off) and when the camera is moved (the `camera` preset: 4 cm);
    the gate that mixes it reads the state, the visibilities and its disagreement with the other estimates, and
    learnt where (weight 0.7 beyond 15 cm, 0.01 within 5 cm).

    relative (`vision.table_lift_relative`, issue 25's next lever): the `camera` preset moves the top camera by up to
    3 cm and 0.06 rad, which moves every keypoint in its view by about the same amount, so a homography of the slot's
    own keypoint maps the target to the wrong place (4.1 cm off beyond 15 cm, table 1). Here the lift reads the slot's
    keypoint minus the gripper's (the focus backbone's robot slot, `vision.robot_slot`), both visibilities and the
    normalised state, and adds the gripper's position from the state (a learnt scale per axis of its end-effector
    dims, as WristRayHead's ee term): the camera's shift cancels in the difference to first order, and what the
    state says is proprioception, not a privileged signal. It never reads the absolute keypoint, so no warp of the
    image (the `geometric` augmentation, a re-mounted camera) moves it but through the difference's rotation and scale.
    Measured (table 1, `wrist + top lift from the gripper`, 600 demonstrations): `camera` 28/50 against the plain
    lift's 21, but `table` 21 against 38 and `all` 13 against 23: it now also carries the gripper keypoint's error,
    which a new table's texture moves (7.8 cm off beyond 15 cm on `table`, target keypoints right).
    """

    def __init__(
        self,
        dim: int,
        heat_slots: int,
        n_slots: int,
        camera: int,
        *,
        relative: bool = False,
        state_dim: int = 0,
        end_effector_dims: Sequence[int] = (0, 1, 2),
    ):
        super().__init__()
        self.camera, self.heat_slots, self.n_slots, self.relative = camera, heat_slots, n_slots, relative
        if relative and (heat_slots != n_slots + 1 or not valid_end_effector_dims(list(end_effector_dims), state_dim)):
            raise ValueError(
                f"a relative table lift reads the gripper's slot and the state's end effector: it needs the robot slot "
                f"(heat_slots {heat_slots} = n_slots {n_slots} + 1) and 3 end-effector dims of the state (dim "
                f"{state_dim}), got {list(end_effector_dims)}"
            )
        self.register_buffer("slot_ids", torch.eye(n_slots), persistent=False)
        # relative: (dx, dy) to the gripper's keypoint, both visibilities, the state; else the slot's (x, y, vis)
        width = (4 + state_dim if relative else 3) + n_slots
        if relative:
            self.register_buffer("ee_dims", torch.tensor(list(end_effector_dims)), persistent=False)
            self.ee_scale = nn.Parameter(torch.zeros(3))  # metres / POSITION_SCALE per normalised state unit
        self.mlp = nn.Sequential(
            nn.Linear(width, dim), nn.ReLU(), nn.Linear(dim, dim), nn.ReLU(), nn.Linear(dim, 3)
        )  # fmt: skip

    def forward(self, geometry: Tensor, state: Tensor | None = None) -> Tensor:
        """geometry: (B, heat_slots * 3) the camera's keypoints + visibilities, state (B, S) normalised (relative
        only) -> (B, K, 3) m."""
        b = geometry.shape[0]
        slots = geometry.float().view(b, self.heat_slots, 3)
        own = slots[:, : self.n_slots]
        ids = self.slot_ids.to(own.dtype).expand(b, -1, -1)
        if not self.relative:
            return self.mlp(torch.cat([own, ids], dim=-1)) * POSITION_SCALE
        if state is None:
            raise ValueError("a relative table lift needs the state (where the gripper is)")
        gripper = slots[:, self.n_slots :].expand(-1, self.n_slots, -1)  # the robot slot, after the objects'
        state = state.float()
        parts = [own[..., :2] - gripper[..., :2], own[..., 2:], gripper[..., 2:]]
        parts += [state[:, None].expand(-1, self.n_slots, -1), ids]
        ee = state.index_select(1, self.ee_dims)[:, None, :]
        return (self.ee_scale * ee + self.mlp(torch.cat(parts, dim=-1))) * POSITION_SCALE


class WristRayHead(nn.Module):
    """The 3-D position of every object slot from a camera that rides on the gripper, in the form its geometry has,
    mixed with the position head's estimate by a learnt gate (`vision.wrist_ray`, issue 25).

    Why this form: the tabletop's gripper keeps its orientation (it moves in xyz only), and the wrist camera is
    fixed to it. A keypoint then fixes a ray whose direction does not depend on where the gripper is, and the ray
    meets the object's height at the gripper's position plus an offset proportional to the gripper's height above
    the object: target ~= ee + c + h * g(keypoint), with no camera calibration (c and g are learnt, and h is the
    end effector's z, affine in the normalised state). A ReLU head over [keypoints, state] has to approximate that
    product; from 540 demonstrations it stopped 3-4 cm off (table 1, `swap both`). Here the head computes
    ee_term + a(wrist geometry) + z * g(wrist geometry), where ee_term is a learnt scale per axis of the state's
    end-effector dims (metres per normalised unit: the state's std, learnt rather than read from the stats so that
    the head needs nothing but the state) and a, g are MLPs of the wrist camera's keypoints and visibilities. A
    re-mounted wrist camera (the `camera` preset tilts it by up to 0.06 rad) moves this estimate by h * 0.06, which
    shrinks as the gripper descends; a moved top camera does not move it at all.

    The gate (per slot, from every camera's visibilities, the state and the two estimates' disagreement) says how
    far to move from the position head's estimate to this one. Both estimates are also trained on their own
    (`position_branches`; models.common.localization), so neither is left to the gate to teach; the wrist one from
    the camera input before any swap (a swapped wrist keypoint is on another sample's object: the gate, not the
    ray, should learn from those).

    mix="precision" (issue 25's next lever): the gate learnt through the mixed estimate's loss gave the ray a quarter
    where it was twice as precise (5-15 cm from the target), likely because in training the mix reads the swapped
    wrist input, so the ray it mixes is wrong on the swapped share and the gate learns to doubt it everywhere. Here the
    same MLP instead predicts each estimate's Laplace scale per slot (log b, trained by the negative log-likelihood of
    that estimate's own detached error: the head's as read, the ray's as seen), and the mix weights the ray by its
    share of the precisions, b_head^2 / (b_head^2 + b_ray^2), detached, so that no loss but each estimate's own
    error moves it. The weight is returned where the gate is (what eval.localisation records).

    lift_camera (`vision.table_lift`, gate mix only): a third estimate, TableLift's, from that fixed camera. The gate
    then gives per slot logits for the ray and the lift against a fixed 0 for the head, mixed by their softmax (with
    the ray alone that softmax is the sigmoid above: the same parameters, the same estimate).

    lift_both (`vision.table_lift_both`, with lift_relative; issue 25's next lever): the plain lift is right far from
    the target under a fixed camera (1.3 cm beyond 15 cm on `clean`, table 1) and the relative one near the target and
    under a moved camera (0.9 cm within 5 cm, 3.6 cm beyond 15 cm on `camera` against 4.1), each wrong where the other
    is right. Both then enter the gate as separate estimates (a fourth logit; branch "lift_plain", weight
    "lift_plain_gate"), and the gate also reads their disagreement, the one input that says the camera moved (the
    plain lift moves with the keypoint, the relative one does not) or that the gripper's keypoint is off (the reverse).
    In training the `geometric` augmentation's warp is what makes them disagree. Measured (table 1, `plain and from
    the gripper`, 600 demonstrations): 34/50 `clean`, 27 `table`, 19 `camera`, 17 `all`, below the plain lift alone
    (41/38/21/23): the gate learnt a switch by distance to the target (the relative lift 0.82 within 5 cm, the plain
    one 0.57 beyond 15 cm) and kept it under a new table, where the relative lift is 9 cm off beyond 15 cm: in
    training the two disagree where they always do, not because a table or a camera changed.

    gripper_jitter (`vision.gripper_jitter`, with lift_relative; training only; issue 25's next lever after that): in
    that share of the samples the gripper's keypoint that the relative lift reads into the mix (and into the gate's
    disagreement inputs) is moved as a new table moved it (jitter_gripper_keypoint), the target staying the truth, so
    that the gate sees the relative lift wrong while the plain one is right, with the disagreement that says so. The
    relative lift's own loss reads the keypoint as seen, as the ray's reads the wrist input before any swap. Measured
    (table 1, `with gripper jitter 0.3`): 35/38/26/34/27/20 of 50 against both lifts' 34/34/27/34/19/17; the gate gives
    the plain lift more beyond 15 cm under a new table (0.45 against 0.36) but still switches by distance. The
    gripper's keypoint it was meant to doubt was off because of the top camera's window (see `robot_window`).

    gripper_swap (`vision.gripper_swap`, with lift_relative; training only; issue 25): in that share of the training
    samples whose frames are as rendered (`as_rendered`, no geometric warp or random shift), the relative lift reads
    another such sample's gripper, its top keypoint and visibility and the state (gripper_swap_rows), with this
    sample's target keypoint; the truth stays this sample's target. With the camera fixed in training, that pair is a
    real configuration: the gripper where the other sample had it. Why: in the failed episodes of the cells with the
    relative lift (and of the plain lift at 2000 demonstrations), 24-42 % of the approach's grasp calls (gripper over
    5 cm from the target) have a 3-D estimate off by about the gripper's own distance from the target (successes:
    0-4 %): the estimate sits at the gripper. A demonstration's gripper descends only
    onto its object, so a lift that reads the state can learn "gripper low: the object is here"; a policy that
    descends elsewhere is then told it has arrived. The lift's own loss and the mix both read the swapped inputs (the
    estimate stays right), the gate and the head this sample's. Measured (table 1, `with gripper swap 0.5`, 600
    demonstrations): 41/41/38/36/38/29 of 50 against 37/35/36/35/39/27 without it, within the intervals; the failed
    approaches' estimates left the gripper (9-12 cm from it, against 2.5-2.9), but those calls all come after the
    gripper closed away from the target (a missed grasp: the target's heat map then takes the closed, empty gripper
    for the held object), and the miss before them is the estimate's 2-4 cm error, which the swap did not change."""

    def __init__(
        self,
        dim: int,
        n_cameras: int,
        heat_slots: int,
        n_slots: int,
        state_dim: int,
        camera: int,
        end_effector_dims: Sequence[int],
        mix: str = "gate",
        lift_camera: int | None = None,
        lift_relative: bool = False,
        lift_both: bool = False,
        gripper_jitter: float = 0.0,
        gripper_swap: float = 0.0,
    ):
        super().__init__()
        dims = list(end_effector_dims)
        if gripper_jitter and not lift_relative:
            raise ValueError("gripper_jitter moves the gripper keypoint a relative lift reads: it needs lift_relative")
        if gripper_swap and not lift_relative:
            raise ValueError("gripper_swap gives a relative lift another sample's gripper: it needs lift_relative")
        self.gripper_jitter = float(gripper_jitter)
        self.gripper_swap = float(gripper_swap)
        if lift_both and (lift_camera is None or not lift_relative):
            raise ValueError(
                "lift_both keeps the plain lift beside the relative one: it needs lift_camera and lift_relative"
            )
        if mix not in WRIST_MIXES:
            raise ValueError(f"mix={mix!r} must be one of {list(WRIST_MIXES)}")
        if lift_camera is not None and (mix != "gate" or not 0 <= lift_camera < n_cameras or lift_camera == camera):
            raise ValueError(
                f"table_lift camera {lift_camera} must be one of the {n_cameras} cameras other than the wrist "
                f"camera {camera}, with mix='gate' (got {mix!r})"
            )
        if not 0 <= camera < n_cameras:
            raise ValueError(f"wrist_camera={camera} is not one of the {n_cameras} cameras")
        if not valid_end_effector_dims(dims, state_dim):
            raise ValueError(
                f"end_effector_dims={dims} must be 3 distinct dims of the state (dim {state_dim}): the wrist ray "
                f"head reads where the gripper is (vision.position_state must be on)"
            )
        self.camera, self.n_slots, self.mix = camera, n_slots, mix
        precision = mix == "precision"
        self.register_buffer("ee_dims", torch.tensor(dims), persistent=False)
        self.ee_scale = nn.Parameter(torch.zeros(3))  # metres / POSITION_SCALE per normalised state unit
        # a (offset) and g (slope over the gripper's height) per slot and axis, from the wrist camera's geometry.
        self.ray = nn.Sequential(nn.Linear(heat_slots * 3, dim), nn.ReLU(), nn.Linear(dim, n_slots * 6))
        # mix="precision" also reads the wrist camera's geometry as seen (where in the view the keypoint is) and
        # gives two log-scales per slot (the head's, the ray's) instead of one gate.
        self.lift = self.plain_lift = None
        if lift_camera is not None:
            self.lift = TableLift(
                dim, heat_slots, n_slots, lift_camera, relative=lift_relative, state_dim=state_dim,
                end_effector_dims=dims,
            )  # fmt: skip
        if lift_both:
            self.plain_lift = TableLift(dim, heat_slots, n_slots, lift_camera)
        # the estimates mixed into the head's: the ray, the lift, the plain lift beside a relative one
        mixed = 1 + (self.lift is not None) + lift_both
        # each mixed estimate's disagreement with the head's, and with lift_both the two lifts' with each other
        gate_in = n_cameras * heat_slots + state_dim + n_slots * 3 * (mixed + lift_both)
        gate_in += heat_slots * 3 if precision else 0
        gate_out = n_slots * (2 if precision else mixed)
        self.gate = nn.Sequential(nn.Linear(gate_in, dim), nn.ReLU(), nn.Linear(dim, gate_out))

    def estimate(self, wrist_geometry: Tensor, ee: Tensor) -> Tensor:
        """(B, heat_slots * 3) wrist keypoints + visibilities, (B, 3) normalised end effector -> (B, K, 3) m."""
        b = ee.shape[0]
        offset, slope = self.ray(wrist_geometry.float()).view(b, self.n_slots, 2, 3).unbind(2)
        height = ee[:, None, 2:3]
        return (self.ee_scale * ee[:, None, :] + offset + height * slope) * POSITION_SCALE

    def forward(
        self, head: Tensor, geometry: Tensor, seen_geometry: Tensor, visible: Tensor, state: Tensor,
        as_rendered: Tensor | None = None,
    ) -> dict[str, Any]:
        """head: (B, K, 3) m, the position head's estimate; geometry / seen_geometry: (n_cam, B, heat_slots * 3) the
        cameras' keypoints and visibilities as the heads read them (swapped in training) and as seen; visible:
        (n_cam, B, heat_slots); state (B, S) normalised. -> the encoder's aux entries: "positions" (B, K, 3) m mixed,
        "position_branches" {"head", "wrist"} for their own losses, "wrist_gate" (B, K) the ray's weight, and with
        mix="precision" "position_log_scales" (B, K, 2) (head, ray) for their likelihood; with lift_camera also the
        branch "lift" and "lift_gate" (B, K) the lift's weight; with lift_both also "lift_plain" and
        "lift_plain_gate". as_rendered: (B,) bool, training only, the samples gripper_swap may pair (None: none)."""
        ee = state.float().index_select(1, self.ee_dims)
        ray = self.estimate(geometry[self.camera], ee)
        b = ee.shape[0]
        seen = ray if seen_geometry is geometry else self.estimate(seen_geometry[self.camera], ee)
        precision = self.mix == "precision"
        # The precision weights read what evaluation will see: the unswapped wrist input and its estimate.
        disagree = (((seen if precision else ray) - head) / POSITION_SCALE).detach().abs().reshape(b, -1)
        parts = [visible.permute(1, 0, 2).reshape(b, -1), state.float(), disagree]
        branches = {"head": head, "wrist": seen}
        mixed = [ray]  # the estimates mixed into the head's, as the heads read their inputs
        lifted = {}  # each lift as mixed
        lifts = {"lift": self.lift, "lift_plain": self.plain_lift}
        for name, lifter in ((n, m) for n, m in lifts.items() if m is not None):
            lift_in, seen_in, lift_state = geometry[lifter.camera], seen_geometry[lifter.camera], state
            swapped = lifter.relative and self.training and self.gripper_swap > 0 and as_rendered is not None
            if swapped:  # another as-rendered sample's gripper, for the mix and the lift's own loss alike
                rows = gripper_swap_rows(as_rendered, self.gripper_swap)
                lift_in, lift_state = with_gripper_of(lift_in, rows, self.n_slots), state[rows]
                seen_in = lift_in if seen_geometry is geometry else with_gripper_of(seen_in, rows, self.n_slots)
            jittered = lifter.relative and self.training and self.gripper_jitter > 0
            if jittered:
                lift_in = jitter_gripper_keypoint(lift_in, self.n_slots, self.gripper_jitter)
            lift = lifter(lift_in, lift_state)
            parts.append(((lift - head) / POSITION_SCALE).detach().abs().reshape(b, -1))
            as_seen = seen_geometry is geometry and not jittered
            branches[name] = lift if as_seen else lifter(seen_in, lift_state)
            mixed.append(lift)
            lifted[name] = lift
        if self.plain_lift is not None:  # the lifts' disagreement: the camera moved, or the gripper's keypoint is off
            parts.append(((lifted["lift"] - lifted["lift_plain"]) / POSITION_SCALE).detach().abs().reshape(b, -1))
        if precision:
            parts.append(seen_geometry[self.camera].float())
        out = self.gate(torch.cat(parts, dim=-1)).view(b, self.n_slots, -1)
        aux: dict[str, Any] = {"position_branches": branches}
        if precision:
            aux["position_log_scales"] = out  # (head, ray) log Laplace scales
            weights = torch.sigmoid(2 * (out[..., :1] - out[..., 1:])).detach()
        else:
            # Softmax over (head, ray[, lift]) with the head's logit fixed at 0: the sigmoid when the ray is alone.
            weights = torch.softmax(torch.cat([torch.zeros_like(out[..., :1]), out], -1).float(), -1)[..., 1:]
        aux["positions"] = head + sum(weights[..., i, None] * (estimate - head) for i, estimate in enumerate(mixed))
        aux.update({gate: weights[..., i] for i, gate in enumerate(POSITION_GATES[: len(mixed)])})
        return aux


class FocusEncoder(nn.Module):
    """Every camera through one shared FocusBackbone, conditioned on the instruction, to encoder tokens.

    forward(images: one (B, 3, H, W) normalised tensor per camera, cond: (B, cond_dim) or None)
      -> tokens (B, T, D), pos (B, T, D), aux {"focus": the backbone's dict over the n_cam*B images (camera-major),
         "positions": (B, K, 3) m, the position head's estimate}.
    T = n_cam * (K + map cells) (+ K position tokens); with tokens="positions", the K position tokens only. The FiLM
    condition of camera c is cond projected to dim_model plus c's embedding (one trunk serves views as different as a
    top and a wrist camera).
    """

    def __init__(
        self,
        dim_model: int,
        cond_dim: int,
        n_cameras: int,
        channels: int = 32,
        map_pool: int = 8,
        use_tsa: bool = True,
        tsa_temperature: float = 1.0,
        tsa_kernel_size: int = 7,
        position_tokens: bool = True,
        peak_window: int | Sequence[int] = 0,
        object_embedding: bool = False,
        *,
        state_dim: int = 0,
        robot_slot: bool = False,
        tokens: str = "all",
        position_from: str = "slots",
        position_swap: float | Sequence[float] = 0.0,
        wrist_camera: int | None = None,
        end_effector_dims: Sequence[int] = (0, 1, 2),
        wrist_mix: str = "gate",
        lift_camera: int | None = None,
        lift_relative: bool = False,
        lift_both: bool = False,
        gripper_jitter: float = 0.0,
        robot_window: int | None = None,
        gripper_swap: float = 0.0,
    ):
        super().__init__()
        if robot_window is not None and (not robot_slot or robot_window < 0):
            raise ValueError(f"robot_window={robot_window} is the gripper slot's window (>= 0): it needs robot_slot")
        if tokens not in ENCODER_TOKENS or (tokens == "positions" and not position_tokens):
            raise ValueError(f"tokens={tokens!r} must be 'all', or 'positions' with position_tokens=True")
        if position_from not in POSITION_INPUTS:
            raise ValueError(f"position_from={position_from!r} must be one of {list(POSITION_INPUTS)}")
        k = len(FOCUS_SLOTS)
        self.state_dim = state_dim
        self.robot_slot = robot_slot
        self.tokens = tokens
        self.position_from = position_from
        heat_slots = k + int(robot_slot)  # the objects' slots, then the gripper's
        self.windows = camera_windows(peak_window, n_cameras)
        self.swaps = camera_swaps(position_swap, n_cameras)  # training only: see swap_camera_inputs
        # robot_window (`vision.robot_window`): the gripper slot's soft-argmax window on every camera, whatever the
        # camera's own. Why (issue 25): the window is for a map split between look-alike objects, and the gripper has
        # none; seen from above, a raised gripper is taller (up to ~37 px at 96x128) than a 5-cell (20 px) window, so
        # the windowed keypoint lands on a part of it, not on its centroid. Measured (table 1, `top 5 gripper 13`):
        # with 13 cells the gripper's top keypoint is 0.4-0.6 px off on `clean` (5 cells: up to 5.2), and the relative
        # lift that reads it rose from 13/50 to 24/50 on `all`.
        self.robot_window = robot_window
        slot_windows = [[win] * heat_slots for win in self.windows]
        if robot_window is not None:
            for row in slot_windows:
                row[-1] = robot_window
        uniform = len({win for row in slot_windows for win in row}) <= 1
        self.backbone = FocusBackbone(
            dim_model, dim_model, channels, map_pool, use_tsa, tsa_temperature, tsa_kernel_size,
            self.windows[0] if uniform else 0, n_slots=heat_slots,
        )  # fmt: skip
        # Windows that differ go to the backbone as one per image (camera-major) and slot, repeated over the batch.
        self.register_buffer("_slot_window", None if uniform else torch.tensor(slot_windows), persistent=False)
        self.cond_proj = nn.Linear(cond_dim, dim_model)
        self.camera_embed = nn.Embedding(n_cameras, dim_model)
        # Every slot's 3-D position from all cameras' slot tokens (trained by localization.position_weight), and with
        # state_dim > 0 from the robot state too: a wrist camera moves with the end effector, so its keypoints say
        # where an object is only together with where the camera is.
        # position_from="keypoints": 3 numbers per camera and slot (x, y, visibility) instead of a slot token.
        per_slot = 3 if position_from == "keypoints" else dim_model
        self.position_head = nn.Sequential(
            nn.Linear(n_cameras * heat_slots * per_slot + state_dim, dim_model), nn.ReLU(), nn.Linear(dim_model, k * 3)
        )
        self.wrist = None
        if wrist_camera is not None:
            self.wrist = WristRayHead(
                dim_model, n_cameras, heat_slots, k, state_dim, wrist_camera, end_effector_dims, wrist_mix, lift_camera,
                lift_relative, lift_both, gripper_jitter, gripper_swap,
            )  # fmt: skip
        elif lift_camera is not None:
            raise ValueError("table_lift is a third estimate of the wrist ray's gate: it needs wrist_camera")
        self.position_tokens = PositionTokens(dim_model) if position_tokens else None
        # Training only (LocalizationConfig.object_embedding_weight): the crop encoder and the slot's projection.
        self.object_embedding = ObjectEmbedding(dim_model, channels) if object_embedding else None
        self.slot_embedding = nn.Linear(dim_model, dim_model) if object_embedding else None

    def backbone_parameters(self) -> list[nn.Parameter]:
        """None: `fit.backbone_lr` is for pretrained trunks; this one starts from random weights and trains at
        `fit.lr` with the rest of the policy."""
        return []

    def focus_maps(self, images: list[Tensor], cond: Tensor | None) -> dict[str, Tensor]:
        """The backbone's dict over every camera's images (camera-major), each conditioned on cond and its camera:
        the heat maps alone, e.g. for an instruction other than the one the policy acts on (a referral)."""
        n_cam, b = len(images), images[0].shape[0]
        camera = self.camera_embed.weight[:, None, :].expand(n_cam, b, -1)
        film = camera + self.cond_proj(cond.to(camera.dtype))[None] if cond is not None else camera
        window = None if self._slot_window is None else self._slot_window.repeat_interleave(b, dim=0)
        return self.backbone(torch.cat(images, dim=0), film.reshape(n_cam * b, -1), window)

    def forward(
        self,
        images: list[Tensor],
        cond: Tensor | None,
        teacher: Tensor | None = None,
        teacher_prob: float = 0.0,
        state: Tensor | None = None,
        as_rendered: Tensor | None = None,
    ) -> tuple[Tensor, Tensor, dict]:
        """teacher: (B, K, 4) true slot positions (m) and presence; with probability `teacher_prob` per sample the
        position tokens are made from it instead of the estimate (training only; the caller passes 0 otherwise).
        state: (B, state_dim) normalised robot state, required when the encoder was built with state_dim > 0.
        as_rendered: (B,) bool, training only: the samples whose frames no augmentation moved (vision.gripper_swap)."""
        n_cam, b, k = len(images), images[0].shape[0], len(FOCUS_SLOTS)
        out = self.focus_maps(images, cond)
        n = out["tokens"].shape[1]
        tokens = out["tokens"].view(n_cam, b, n, -1) + self.camera_embed.weight[:, None, None, :]
        tokens = tokens.permute(1, 0, 2, 3).reshape(b, n_cam * n, -1)  # camera-major
        pos = out["pos"].repeat(1, n_cam, 1).expand(b, -1, -1)
        visible = torch.sigmoid(out["visibility_logits"].float())  # (n_cam*B, heat slots)
        # Geometry only: where each camera's maps peak and how sure they are, never what the pixels look like.
        geometry = torch.cat([out["keypoints"].float(), visible[..., None]], dim=-1).to(out["slot_features"].dtype)
        per_slot = geometry if self.position_from == "keypoints" else out["slot_features"]
        slots = per_slot.reshape(n_cam, b, -1)
        geometry = geometry.reshape(n_cam, b, -1)
        n_slot_in = slots.shape[-1]
        seen_geometry = geometry
        if self.training and any(self.swaps):
            # One swap for both heads: the wrist ray head's camera input is swapped where the MLP's is.
            swapped = swap_camera_inputs(torch.cat([slots, geometry], dim=-1), self.swaps)
            slots, geometry = swapped[..., :n_slot_in], swapped[..., n_slot_in:]
        slots = slots.permute(1, 0, 2).reshape(b, -1)
        if self.state_dim:
            if state is None or state.shape != (b, self.state_dim):
                got = None if state is None else tuple(state.shape)
                raise ValueError(f"this focus encoder's position head reads the state (B, {self.state_dim}), got {got}")
            slots = torch.cat([slots, state.to(slots.dtype)], dim=-1)
        positions = self.position_head(slots).view(b, k, 3).float() * POSITION_SCALE
        aux = {"focus": out, "positions": positions}
        if self.wrist is not None:
            aux.update(self.wrist(positions, geometry, seen_geometry, visible.view(n_cam, b, -1), state, as_rendered))
            positions = aux["positions"]
        if self.slot_embedding is not None:
            # The target slot of every camera, averaged: the policy's own "which object" features.
            target = out["slot_features"][:, 0].view(n_cam, b, -1).mean(0)
            aux["slot_embedding"] = F.normalize(self.slot_embedding(target), dim=-1)
        if self.position_tokens is not None:
            # Present where any camera sees the slot's object (a grasp's empty related slot: nowhere).
            seen = visible[:, :k].view(n_cam, b, k).amax(0)
            slots = torch.cat([positions, seen[..., None]], dim=-1)
            if teacher is not None and teacher_prob > 0:
                taught = torch.rand(b, device=slots.device) < teacher_prob
                slots = torch.where(taught[:, None, None], teacher.to(slots.dtype), slots)
            extra, extra_pos = self.position_tokens(slots)
            if self.tokens == "positions":
                tokens, pos = extra.to(tokens.dtype), extra_pos.to(pos.dtype)
            else:
                tokens = torch.cat([tokens, extra.to(tokens.dtype)], 1)
                pos = torch.cat([pos, extra_pos.to(pos.dtype)], 1)
        return tokens, pos, aux


def masked_mean(tokens: Tensor, pad: Tensor) -> Tensor:
    """tokens (B, L, D), pad (B, L) True = padding -> (B, D) mean over the real tokens."""
    keep = (~pad).to(tokens.dtype)[..., None]
    return (tokens * keep).sum(1) / keep.sum(1).clamp_min(1.0)


def true_slots(batch: Mapping[str, Any], device: torch.device) -> Tensor:
    """(B, K, 4): each focus slot's true position (m, zero where the slot is empty) and its presence bit."""
    positions = batch[FOCUS_POSITIONS].to(device=device, dtype=torch.float32)
    present = batch[FOCUS_PRESENT].to(device=device, dtype=torch.float32)[..., None]
    return torch.cat([positions * present, present], dim=-1)


def oracle_slots(batch: Mapping[str, Any], device: torch.device) -> Tensor:
    """The true slots an oracle policy (vision.backbone="oracle") reads instead of pixels; a clear error naming the
    missing key."""
    for key in (FOCUS_POSITIONS, FOCUS_PRESENT):
        if key not in batch:
            raise ValueError(
                f"batch is missing key '{key}' (vision.backbone='oracle' reads the true object positions; "
                f"train it on segment output of a dataset with ground_truth.object_positions); "
                f"batch has keys {sorted(batch)}"
            )
    return true_slots(batch, device)


def gripper_swap_frames(
    batch: Mapping[str, Any], gripper_swap: float, training: bool, device: torch.device
) -> Tensor | None:
    """(B,) bool, the training batch's as-rendered samples that `vision.gripper_swap` may pair (None when it is 0 or
    the policy is not training: validation batches carry no such key); a clear error when a training batch does not
    say which they are (the project's training set always does)."""
    if gripper_swap <= 0 or not training:
        return None
    if FRAME_AS_RENDERED not in batch:
        raise ValueError(
            f"vision.gripper_swap={gripper_swap} pairs samples whose frames are as rendered, and the batch does not "
            f"say which are (key '{FRAME_AS_RENDERED}', written by data.training.dataset's training set); batch has "
            f"keys {sorted(batch)}"
        )
    return batch[FRAME_AS_RENDERED].to(device=device, dtype=torch.bool)


def position_teacher_slots(batch: Mapping[str, Any], position_teacher: float, device: torch.device) -> Tensor | None:
    """The true slots a training batch gives `vision.position_teacher` (None when it is 0); a clear error when the
    batch has no positions (a dataset recorded without ground_truth.object_positions)."""
    if position_teacher <= 0:
        return None
    if FOCUS_POSITIONS not in batch or FOCUS_PRESENT not in batch:
        raise ValueError(
            f"vision.position_teacher={position_teacher} needs the true object positions "
            f"(focus.positions, focus.present: segment output of a dataset with ground_truth.object_positions)"
        )
    return true_slots(batch, device)


__all__ = [
    "ENCODER_TOKENS",
    "FOCUS_SLOTS",
    "POSITION_GATES",
    "POSITION_INPUTS",
    "POSITION_SCALE",
    "ROBOT_SLOT",
    "FiLM",
    "FocusBackbone",
    "FocusEncoder",
    "ObjectEmbedding",
    "PositionTokens",
    "masked_mean",
    "oracle_slots",
    "position_teacher_slots",
    "pixel_coordinates",
    "true_slots",
    "soft_argmax",
    "swap_camera_inputs",
    "valid_end_effector_dims",
    "valid_position_swap",
    "gripper_swap_frames",
    "gripper_swap_rows",
    "with_gripper_of",
    "WRIST_MIXES",
    "WristRayHead",
]

"""Image side of the policies: a ResNet-18 trunk, Temperature-Scaled Spatial Attention (paper 003 §4.2.2), a 1x1
projection to `dim_model` and 2-D sinusoidal positions.

Paper 003's code is not public; the choices made where its text is silent are marked "Choice:" below.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from pathlib import Path

import torch
import torchvision
from torch import Tensor, nn
from torchvision.ops.misc import FrozenBatchNorm2d

# Channels and stride (input pixels per feature cell) of torchvision resnet18's last two stages.
RESNET18_LAYERS = {3: (256, 16), 4: (512, 32)}
IMAGENET_WEIGHTS = "imagenet"  # `weights=` value meaning "torchvision's own cached ImageNet file"
# What normalises the trunk's activations: frozen BatchNorm (ACT / DETR / LeRobot, meant for a pretrained trunk) or
# GroupNorm with C/16 groups (diffusion_policy's choice for a trunk trained from scratch).
NORMS = ("frozen_bn", "group")
GROUP_NORM_CHANNELS = 16  # channels per group: 64 -> 4 groups ... 512 -> 32 groups


def _group_norm(channels: int) -> nn.GroupNorm:
    return nn.GroupNorm(max(1, channels // GROUP_NORM_CHANNELS), channels)


class TemperatureScaledSpatialAttention(nn.Module):
    """TSA (paper 003 §4.2.2): `F + alpha * tanh(conv([max_c F, mean_c F]) / T) ⊙ F`.

    One spatial map per image, broadcast over channels, so a single module serves every camera and any (C, H, W).

    Choice: `temperature` is a fixed hyper-parameter, not learned (the paper calls γ "a temperature parameter" without
    saying it is trained; a learned γ would only rescale the conv weights). `alpha` starts at 0 so the module is the
    identity at initialisation and cannot disturb pretrained features; α still gets a gradient (tanh(·)⊙F) on the
    first step, and the conv gets one as soon as α ≠ 0. Channel order of the conv input is [max, mean], as in the text.
    """

    def __init__(self, kernel_size: int = 7, temperature: float = 1.0, alpha_init: float = 0.0):
        super().__init__()
        if kernel_size < 1 or kernel_size % 2 == 0:
            raise ValueError(f"TSA kernel_size must be a positive odd integer (keeps H x W), got {kernel_size}")
        if not temperature > 0:
            raise ValueError(f"TSA temperature must be > 0, got {temperature}")
        self.temperature = float(temperature)
        # 2 channels (max, mean) -> 1 logit map; "channel-reduction convolution" in the paper.
        self.conv = nn.Conv2d(2, 1, kernel_size, padding=kernel_size // 2, bias=True)
        self.alpha = nn.Parameter(torch.tensor(float(alpha_init)))

    def attention_map(self, features: Tensor) -> Tensor:
        """features: (B, C, H, W) -> tanh(logits / T): (B, 1, H, W) in (-1, 1)."""
        pooled = torch.cat([features.amax(dim=1, keepdim=True), features.mean(dim=1, keepdim=True)], dim=1)
        return torch.tanh(self.conv(pooled) / self.temperature)

    def forward(self, features: Tensor) -> Tensor:
        """features: (B, C, H, W) -> (B, C, H, W)."""
        return features + self.alpha * self.attention_map(features) * features

    def extra_repr(self) -> str:
        return f"temperature={self.temperature}"


def shared_or_new_tsa(
    tsa: TemperatureScaledSpatialAttention | None, use_tsa: bool, kernel_size: int, temperature: float
) -> TemperatureScaledSpatialAttention | None:
    """The TSA a trunk applies: the one it is handed (shared across trunks), else a new one, else none."""
    if tsa is not None:
        return tsa
    return TemperatureScaledSpatialAttention(kernel_size, temperature) if use_tsa else None


def sinusoidal_positions_2d(height: int, width: int, dim_model: int, *, device=None, dtype=None) -> Tensor:
    """DETR / ACT style 2-D sine positions: (1, H*W, dim_model), row-major like `features.flatten(2)`.

    Half the channels encode the row, half the column; each half interleaves sin/cos over geometric frequencies with
    base 10000, on coordinates normalised to (0, 2π] so the code does not depend on the image size.
    """
    if dim_model % 4 != 0:
        raise ValueError(f"dim_model must be divisible by 4 for 2-D sine positions, got {dim_model}")
    half = dim_model // 2
    eps = 1e-6
    ys = torch.arange(1, height + 1, dtype=torch.float32, device=device) / (height + eps) * 2 * math.pi
    xs = torch.arange(1, width + 1, dtype=torch.float32, device=device) / (width + eps) * 2 * math.pi
    freqs = 10000 ** (2 * (torch.arange(half, dtype=torch.float32, device=device) // 2) / half)
    y = ys[:, None] / freqs  # (H, half)
    x = xs[:, None] / freqs  # (W, half)
    y = torch.stack([y[:, 0::2].sin(), y[:, 1::2].cos()], dim=2).flatten(1)  # (H, half)
    x = torch.stack([x[:, 0::2].sin(), x[:, 1::2].cos()], dim=2).flatten(1)  # (W, half)
    pos = torch.cat([y[:, None, :].expand(height, width, half), x[None, :, :].expand(height, width, half)], dim=2)
    return pos.reshape(1, height * width, dim_model).to(dtype=dtype or torch.float32)


def _imagenet_cache_file() -> Path:
    url = torchvision.models.ResNet18_Weights.IMAGENET1K_V1.url
    return Path(torch.hub.get_dir()) / "checkpoints" / url.rsplit("/", 1)[-1]


def load_resnet18_state_dict(weights: str | Path) -> dict[str, Tensor]:
    """Read a torchvision resnet18 state dict from `.pth` (weights_only) / `.safetensors`, or `"imagenet"` = the cache.

    Never downloads: a missing file is a FileNotFoundError that says where to put it.
    """
    if str(weights) == IMAGENET_WEIGHTS:
        path = _imagenet_cache_file()
        if not path.is_file():
            url = torchvision.models.ResNet18_Weights.IMAGENET1K_V1.url
            raise FileNotFoundError(
                f"weights='imagenet': torchvision's ResNet-18 ImageNet file is not in its cache ({path}); nothing is "
                f"downloaded here. Fetch {url} on a machine with network access and place it at {path}, or pass "
                "weights=<path to a resnet18 .pth/.safetensors state dict>, or weights=None for random init."
            )
    else:
        path = Path(weights)
        if not path.is_file():
            raise FileNotFoundError(
                f"vision backbone weights file {str(path)!r} does not exist (allowed: None, 'imagenet', or a path to "
                "a torchvision resnet18 state dict as .pth or .safetensors)"
            )
    if path.suffix == ".safetensors":
        from safetensors.torch import load_file

        state = load_file(str(path))
    else:
        state = torch.load(path, map_location="cpu", weights_only=True)
    if not isinstance(state, dict):
        raise ValueError(f"{path}: expected a resnet18 state dict (name -> tensor), got {type(state).__name__}")
    return state


class VisionBackbone(nn.Module):
    """ResNet-18 trunk (torchvision, up to layer4, or layer3) + optional TSA + 1x1 projection to dim_model + 2-D
    sinusoidal positions.

    images: (B, 3, H, W) ImageNet-normalised -> tokens (B, N, dim_model), pos (1, N, dim_model),
    N = ceil(H/s) * ceil(W/s) with s = 32 for layer4 (96x128 -> 3x4 = 12 tokens), 16 for layer3 (-> 6x8 = 48).

    feature_layer: ACT reads layer4 at 480x640 (15x20 cells). At the CPU demo's 96x128 layer4 leaves 3x4 cells of
    a quarter of the image wide each, far wider than an object, so where an object is must be read from the
    features' content alone; layer3 keeps 6x8 cells, 4x the tokens, and skips layer4's 8M parameters.

    Choices: TSA acts on the trunk's last map (512-channel layer4 or 256-channel layer3), before the projection (the
    paper applies it to "the encoded camera image features"); pass `tsa=` one module to several backbones to share it
    across cameras as the paper does.
    norm: "frozen_bn" (default) freezes BatchNorm as DETR / ACT / LeRobot do: with small per-camera batches,
    training-mode statistics are noisy, they make DDP differ from a single process on the combined batch, and they
    would mix the full / masked / crop views of a triplet batch. With random init the frozen layers are the identity,
    so a trunk trained from scratch is a ResNet without any normalisation. "group" puts GroupNorm in every BatchNorm's
    place (per-sample statistics, so none of the three problems above); diffusion_policy does this for trunks trained
    from scratch. With pretrained `weights` and "group" the BatchNorm running statistics are dropped and the affine
    scale and shift are loaded into the GroupNorms (a different normalisation: the features are not the pretrained
    ones until fine-tuned).
    """

    def __init__(
        self,
        dim_model: int,
        weights: str | None = None,
        use_tsa: bool = True,
        tsa_temperature: float = 1.0,
        tsa_kernel_size: int = 7,
        feature_layer: int = 4,
        norm: str = "frozen_bn",
        *,
        tsa: TemperatureScaledSpatialAttention | None = None,
    ):
        super().__init__()
        if feature_layer not in RESNET18_LAYERS:
            raise ValueError(f"vision.feature_layer={feature_layer!r}: allowed stages {sorted(RESNET18_LAYERS)}")
        if norm not in NORMS:
            raise ValueError(f"vision norm={norm!r}: allowed {list(NORMS)}")
        self.dim_model = dim_model
        self.feature_layer = feature_layer
        norm_layer = FrozenBatchNorm2d if norm == "frozen_bn" else _group_norm
        resnet = torchvision.models.resnet18(weights=None, norm_layer=norm_layer)
        if weights is not None:
            state = load_resnet18_state_dict(weights)
            # The classifier is not part of the trunk: accept files with or without it.
            state = {k: v for k, v in state.items() if not k.startswith("fc.")}
            if norm == "group":  # GroupNorm keeps no running statistics
                state = {k: v for k, v in state.items() if not k.endswith(("running_mean", "running_var"))}
            missing, unexpected = resnet.load_state_dict(state, strict=False)
            missing = [k for k in missing if not k.startswith("fc.")]
            unexpected = [k for k in unexpected if not k.endswith("num_batches_tracked")]
            if missing or unexpected:
                raise ValueError(
                    f"weights={str(weights)!r} is not a torchvision resnet18 state dict: missing {missing[:5]}"
                    f"{' ...' if len(missing) > 5 else ''}, unexpected {unexpected[:5]}"
                    f"{' ...' if len(unexpected) > 5 else ''}"
                )
        stages = ("conv1", "bn1", "relu", "maxpool", "layer1", "layer2", "layer3", "layer4")[: 4 + feature_layer]
        self.trunk = nn.Sequential(OrderedDict((name, getattr(resnet, name)) for name in stages))
        self.tsa = shared_or_new_tsa(tsa, use_tsa, tsa_kernel_size, tsa_temperature)
        self.proj = nn.Conv2d(RESNET18_LAYERS[feature_layer][0], dim_model, kernel_size=1)
        self._pos_cache: dict[tuple, Tensor] = {}

    def backbone_parameters(self) -> list[nn.Parameter]:
        """The ResNet trunk's parameters (the training loop gives them their own learning rate)."""
        return list(self.trunk.parameters())

    def positions(self, height: int, width: int, device, dtype) -> Tensor:
        """(1, height*width, dim_model) for a feature map of that size; cached (pure function of the size)."""
        key = (height, width, device, dtype)
        if key not in self._pos_cache:
            self._pos_cache[key] = sinusoidal_positions_2d(height, width, self.dim_model, device=device, dtype=dtype)
        return self._pos_cache[key]

    def forward(self, images: Tensor) -> tuple[Tensor, Tensor]:
        """images: (B, 3, H, W) -> tokens (B, N, dim_model), pos (1, N, dim_model)."""
        if images.ndim != 4 or images.shape[1] != 3:
            raise ValueError(f"VisionBackbone expects images (B, 3, H, W), got {tuple(images.shape)}")
        if images.device.type == "cpu" and torch.is_autocast_enabled("cpu"):
            # oneDNN's bf16 convolutions are fastest channels-last (~1.2x on the trunk's fwd+bwd, AMX CPU);
            # fp32 keeps the default layout so fp32 CPU runs stay as they were.
            images = images.contiguous(memory_format=torch.channels_last)
        features = self.trunk(images)  # (B, 512 or 256, h, w)
        if self.tsa is not None:
            features = self.tsa(features)
        features = self.proj(features)  # (B, D, h, w)
        _, _, h, w = features.shape
        tokens = features.flatten(2).transpose(1, 2)  # (B, h*w, D), row-major
        return tokens, self.positions(h, w, tokens.device, tokens.dtype)


__all__ = [
    "IMAGENET_WEIGHTS",
    "NORMS",
    "TemperatureScaledSpatialAttention",
    "VisionBackbone",
    "load_resnet18_state_dict",
    "sinusoidal_positions_2d",
]

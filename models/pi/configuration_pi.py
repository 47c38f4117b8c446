"""PiConfig: a π-style policy (π0 / SmolVLA family) with an action-validity mask head.

A vision-language prefix (a transformers vision tower + a transformers language model, each frozen with DoRA
adapters, frozen, or fully trained) encodes the camera images, the instruction and the state once per chunk; a small
transformer "action expert" turns k noisy action tokens into a velocity field by flow matching, and a mask head on
its output tokens says which of the k steps are still valid (paper 003 §4.3, carried over from ACT).

Plain dataclasses, so `dataclasses.asdict(cfg)` is the JSON stored in a checkpoint and `PiConfig(**that_json)`
rebuilds the same model (nested dicts are turned back into their dataclasses). The fields every policy has (cameras,
dims, image size, chunk) and their checks are `models.base.PolicyConfig`'s.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

from models.base import PolicyConfig
from models.common.adapters import ADAPTER_MODES
from models.common.focus import check_position_estimates, valid_peak_window, valid_position_swap
from models.common.localization import LocalizationConfig
from models.common.mask_head import MaskHeadConfig


@dataclass
class PretrainedPartConfig:
    """One pretrained transformers model of the prefix and how it trains.

    name_or_path: a hub id (offline: it must already be in the HF cache) or a local folder readable by
    `from_pretrained`. mode: dora (base frozen, DoRA adapters on every attention / MLP projection, or on
    `target_modules`), frozen, or full.
    """

    name_or_path: str | None = None
    mode: str = "dora"
    lora_r: int = 8
    lora_alpha: int = 16
    lora_dropout: float = 0.0
    target_modules: list[str] | None = None


# `vision.backbone`: "siglip" (a transformers vision tower, π0's) or "focus" (models/common/focus.py, issue 17: the
# small instruction-conditioned conv net with object heat maps that the CPU ACT uses, its tokens projected to the
# language model's width and conditioned on the instruction's input embeddings) or "oracle" (the ladder's first rung, as
# ActConfig's: one token per object slot from its true position, no pixels; privileged, for diagnosis only).
PI_BACKBONES = ("siglip", "focus", "oracle")
# `language.fusion`: what the language model reads (LanguageModelConfig).
LANGUAGE_FUSIONS = ("joint", "late")


@dataclass
class VisionTowerConfig(PretrainedPartConfig):
    """The prefix's image encoder. backbone="siglip": a SigLIP-like vision tower (SiglipVisionModel, or the vision
    half of a SigLIP / CLIP checkpoint); each camera image is resized with padding (aspect kept, as π0 does) to the
    tower's own `image_size`. backbone="focus": models.common.focus.FocusEncoder at the camera's own resolution
    (`channels`, `map_pool`, TSA, `position_tokens`, `peak_window` as in ActConfig.vision; name_or_path and mode
    unused). Both normalise with `image_mean` / `image_std` (SigLIP's 0.5 / 0.5 by default: inputs in [-1, 1]).
    Checkpoints written before `backbone` existed read as "siglip".
    """

    image_mean: list[float] = field(default_factory=lambda: [0.5, 0.5, 0.5])
    image_std: list[float] = field(default_factory=lambda: [0.5, 0.5, 0.5])
    backbone: str = "siglip"
    channels: int = 32
    map_pool: int = 8
    use_tsa: bool = True
    tsa_temperature: float = 1.0
    tsa_kernel_size: int = 7
    position_tokens: bool = True
    peak_window: int | list[int] = 0
    robot_slot: bool = False  # as ActConfig.vision.robot_slot
    # As ActConfig.vision's (focus only): training samples whose position tokens come from the true positions, and
    # the position head reading the robot state. Off for checkpoints before the fields.
    position_teacher: float = 0.0
    position_state: bool = False
    # As ActConfig.vision.position_swap (focus only, training only); off for checkpoints before the field.
    position_swap: float | list[float] = 0.0
    # As ActConfig.vision's (focus only, issue 25's 3-D estimates, ported for issue 28's shift rows): the wrist
    # camera's ray, how it mixes with the position head's estimate, the fixed camera's table lift and whether it reads
    # against the gripper's slot. Off for checkpoints before the fields.
    wrist_ray: str | None = None
    end_effector_dims: list[int] = field(default_factory=lambda: [0, 1, 2])
    wrist_mix: str = "gate"
    table_lift: str | None = None
    table_lift_relative: bool = False
    table_lift_both: bool = False
    gripper_jitter: float = 0.0
    robot_window: int | None = None  # as ActConfig.vision.robot_window
    gripper_swap: float = 0.0  # as ActConfig.vision.gripper_swap


@dataclass
class LanguageModelConfig(PretrainedPartConfig):
    """A language model with per-layer hidden states (Llama / Qwen2 / Gemma / SmolLM2 / BERT-like), fed embeddings.

    max_length: instruction token budget. hidden_layer: which entry of `hidden_states` (index into the tuple of
    n_layers + 1, negative from the end) the action expert reads; SmolVLA finds the middle of a VLM as good as its
    top and cheaper, so this is a setting. tokenizer_name_or_path: where the tokenizer lives if not beside the weights.
    num_layers: keep only the model's first `num_layers` transformer layers (SmolVLA's cut of its VLM: the layers
    above are neither loaded nor computed, unlike `hidden_layer` alone); None = all. `hidden_layer` then counts in the
    kept layers, and the last kept one goes through the model's final norm where it has one (Llama's does). On the
    CPU the language model is most of a π step (issue 28; scripts/bench_pi_profile.py).
    fusion: what the language model reads. "joint" (π0): the image tokens, the state token and the instruction
    together, and the expert attends to all of their hidden states. "late": the instruction alone; the expert attends
    to the image tokens, the state token and the instruction's hidden states side by side, and the focus backbone's
    FiLM condition is the mean of those hidden states (as ACT's). Then the language model runs once per distinct
    instruction of a batch on its ~10 tokens, and a frozen one once per instruction for the whole run (its hidden
    states are remembered like ACT's frozen text features): the CPU preset's lever (issue 28), at the price of the
    images no longer being read through the pretrained model. Checkpoints without it read as "joint".
    """

    max_length: int = 32
    hidden_layer: int = -1
    num_layers: int | None = None
    fusion: str = "joint"
    tokenizer_name_or_path: str | None = None


@dataclass
class ExpertConfig:
    """The action expert: pre-norm transformer blocks over the k action tokens, cross-attending to the prefix."""

    dim: int = 256
    n_layers: int = 4
    n_heads: int = 4
    dim_feedforward: int = 1024
    dropout: float = 0.0


@dataclass
class FlowConfig:
    """Flow matching as in π0: x_t = t·ε + (1−t)·a, target ε − a, t ~ Beta(alpha, beta) scaled into (time_min, 1].

    num_steps: Euler steps from t = 1 (noise) to t = 0 (actions) at inference.
    draws_per_sample: flow times (each with its own noise) trained per sample on one prefix (issue 28). π0 draws
    one; the prefix (vision tower, language model) is most of a step and the expert is small, so several draws on
    the same prefix lower the flow loss's variance for little time. 1 = π0; checkpoints without it read as 1.
    """

    num_steps: int = 10
    time_beta_alpha: float = 1.5
    time_beta_beta: float = 1.0
    time_min: float = 0.001
    draws_per_sample: int = 1


def _default_vision() -> VisionTowerConfig:
    # GPU configs name a real SigLIP; the CPU demo builds a tiny random one (configs/policy/pi.yaml).
    return VisionTowerConfig(name_or_path=None)


def _default_language() -> LanguageModelConfig:
    return LanguageModelConfig(name_or_path=None)


@dataclass
class PiConfig(PolicyConfig):
    """π-style flow-matching policy + mask head. Defaults are a GPU-sized setting; configs/policy/pi.yaml shrinks it.

    Shapes the policy expects (keys from data/keys.py): as ActConfig — observation.images.<cam> (B, 3, H, W) uint8
    for every cam in `cameras`, observation.state (B, state_dim), action (B, chunk_size, action_dim) and
    action_is_pad (B, chunk_size) for training, task: list[str] of length B (always read: the prefix needs it).

    max_state_dim / max_action_dim: as in π0, state and actions are zero-padded to these sizes inside the model, so
    one expert shape serves robots of different dimensions; a larger dimension is an error, not a silent cut.
    """

    # cameras, state_dim, action_dim, image_size: PolicyConfig's; a re-declared default keeps its field's place.
    chunk_size: int = 50  # k
    n_action_steps: int = 50
    max_state_dim: int = 32
    max_action_dim: int = 32

    vision: VisionTowerConfig = field(default_factory=_default_vision)
    language: LanguageModelConfig = field(default_factory=_default_language)
    expert: ExpertConfig = field(default_factory=ExpertConfig)
    flow: FlowConfig = field(default_factory=FlowConfig)
    mask: MaskHeadConfig = field(default_factory=MaskHeadConfig)
    # Object-localisation supervision of the focus backbone (as ActConfig.localization; off by default).
    localization: LocalizationConfig = field(default_factory=LocalizationConfig)

    NESTED: ClassVar[dict[str, type]] = {
        "vision": VisionTowerConfig,
        "language": LanguageModelConfig,
        "expert": ExpertConfig,
        "flow": FlowConfig,
        "mask": MaskHeadConfig,
        "localization": LocalizationConfig,
    }

    def _coerce(self) -> None:
        super()._coerce()
        for part in (self.vision, self.language):
            if part.target_modules is not None:
                part.target_modules = list(part.target_modules)
        self.vision.image_mean = [float(v) for v in self.vision.image_mean]
        self.vision.image_std = [float(v) for v in self.vision.image_std]

    def errors(self) -> list[str]:
        errors = super().errors()

        def need(ok: bool, msg: str) -> None:
            if not ok:
                errors.append(msg)

        need(
            1 <= self.state_dim <= self.max_state_dim,
            f"state_dim={self.state_dim} must be in [1, max_state_dim={self.max_state_dim}]",
        )
        need(
            1 <= self.action_dim <= self.max_action_dim,
            f"action_dim={self.action_dim} must be in [1, max_action_dim={self.max_action_dim}]",
        )
        v = self.vision
        need(v.backbone in PI_BACKBONES, f"vision.backbone must be one of {list(PI_BACKBONES)}, got {v.backbone!r}")
        need(v.channels >= 8 and v.channels % 8 == 0, f"vision.channels must be a multiple of 8, got {v.channels}")
        need(v.map_pool >= 1, f"vision.map_pool must be >= 1, got {v.map_pool}")
        n_cameras = len(self.cameras) or None
        need(
            valid_peak_window(v.peak_window, n_cameras),
            f"vision.peak_window must be an integer >= 0 or a list of one per camera ({n_cameras or 'any number'}), "
            f"got {v.peak_window!r}",
        )
        need(
            not (self.localization.enabled and v.backbone != "focus"),
            f"localization.enabled needs vision.backbone='focus' (the heat maps it trains), got {v.backbone!r}",
        )
        need(
            valid_position_swap(v.position_swap, n_cameras),
            f"vision.position_swap must be a share in [0, 1] or a list of one per camera "
            f"({n_cameras or 'any number'}), got {v.position_swap!r}",
        )
        need(0.0 <= v.position_teacher <= 1.0, f"vision.position_teacher must be in [0, 1], got {v.position_teacher}")
        check_position_estimates(v, self.cameras, self.state_dim, need)
        for field_name in ("position_teacher", "position_state", "position_swap"):
            need(
                not getattr(v, field_name) or v.backbone == "focus",
                f"vision.{field_name} is the focus backbone's (its position tokens and head), got "
                f"backbone={v.backbone!r}",
            )
        need(
            v.position_teacher == 0 or v.position_tokens,
            "vision.position_teacher makes position tokens; it needs vision.position_tokens=true",
        )
        for name, part in (("vision", self.vision), ("language", self.language)):
            if name == "vision" and v.backbone != "siglip":
                continue  # trained from scratch (focus) or no pixels at all (oracle): no checkpoint, no adapter mode
            need(bool(part.name_or_path), f"{name}.name_or_path must name a model or a local folder, got None")
            need(part.mode in ADAPTER_MODES, f"{name}.mode must be one of {ADAPTER_MODES}, got {part.mode!r}")
            need(part.lora_r >= 1, f"{name}.lora_r must be >= 1, got {part.lora_r}")
            need(0.0 <= part.lora_dropout < 1.0, f"{name}.lora_dropout must be in [0, 1), got {part.lora_dropout}")
        need(
            len(self.vision.image_mean) == 3 and len(self.vision.image_std) == 3 and min(self.vision.image_std) > 0,
            f"vision.image_mean / image_std must be 3 numbers (std > 0), got {self.vision.image_mean}, "
            f"{self.vision.image_std}",
        )
        need(self.language.max_length >= 2, f"language.max_length must be >= 2, got {self.language.max_length}")
        n = self.language.num_layers
        need(
            n is None or (isinstance(n, int) and not isinstance(n, bool) and n >= 1),
            f"language.num_layers must be None (all) or an integer >= 1, got {n!r}",
        )
        need(
            self.language.fusion in LANGUAGE_FUSIONS,
            f"language.fusion must be one of {list(LANGUAGE_FUSIONS)}, got {self.language.fusion!r}",
        )
        e = self.expert
        need(e.dim >= 2 and e.dim % 2 == 0, f"expert.dim must be even and >= 2, got {e.dim}")
        need(e.n_heads >= 1 and e.dim % e.n_heads == 0, f"expert.dim={e.dim} must be divisible by n_heads={e.n_heads}")
        need(e.n_layers >= 1, f"expert.n_layers must be >= 1, got {e.n_layers}")
        need(e.dim_feedforward >= 1, f"expert.dim_feedforward must be >= 1, got {e.dim_feedforward}")
        need(0.0 <= e.dropout < 1.0, f"expert.dropout must be in [0, 1), got {e.dropout}")
        f = self.flow
        need(f.num_steps >= 1, f"flow.num_steps must be >= 1 (Euler steps from noise to actions), got {f.num_steps}")
        need(
            f.time_beta_alpha > 0 and f.time_beta_beta > 0,
            f"flow.time_beta_alpha/beta must be > 0, got {f.time_beta_alpha}, {f.time_beta_beta}",
        )
        need(0.0 <= f.time_min < 1.0, f"flow.time_min must be in [0, 1), got {f.time_min}")
        draws = f.draws_per_sample
        need(
            isinstance(draws, int) and not isinstance(draws, bool) and draws >= 1,
            f"flow.draws_per_sample must be an integer >= 1 (flow times per prefix in training), got {draws!r}",
        )
        return errors

    # use_text: PolicyConfig's True (the instruction is part of the prefix, always).

    @property
    def privileged(self) -> bool:
        """The policy reads simulator state (`focus.positions`, `focus.present`) at inference: the oracle rung."""
        return self.vision.backbone == "oracle"

"""What every policy shares (ACT, the π-style policy): `PolicyConfig` and the `Policy` contract.

The training loop, checkpointing and inference only ever talk to a `Policy` (built by name with
`models.policy.make_policy`):

    loss, metrics = policy(batch, step)                       # training / validation
    out = policy.predict_action_chunk(batch)                  # {"action": (B, k, D), "valid_prob": (B, k)}

The base owns what is the same for every policy: the batch check, the normalisation of state and actions
(`processor`, a `Normalizer`), the mask-head term of the loss, the valid-probability of a policy without a mask
head, the optimizer's parameter groups and closed-loop `select_action`. A policy module holds only its network and
its own loss. This module imports no policy, so the policies and the registry can both import it.
"""

from __future__ import annotations

import abc
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

import torch
from torch import Tensor, nn

from data.keys import ACTION, ACTION_IS_PAD, FOCUS_REFERRAL_TASK, OBS_STATE, TASK, image_key
from models.common.localization import localization_terms, referral_terms
from models.common.mask_head import mask_loss
from models.common.nested import from_mapping
from models.common.normalize import Normalizer

if TYPE_CHECKING:
    from models.common.localization import LocalizationConfig
    from models.common.mask_head import MaskHeadConfig


@dataclass
class PolicyConfig:
    """The fields every policy config has, first in its JSON: what the data must deliver, how much of a chunk runs.

    cameras: the views read, in this order; state_dim / action_dim: observation.state (B, S) and action (B, k, D);
    image_size: (H, W) of every camera image; chunk_size: k, the actions predicted at once; n_action_steps: those run
    from one chunk before predicting again. Subclasses re-declare defaults as they need (a re-declared field keeps its
    place) and declare `mask: MaskHeadConfig` and `localization: LocalizationConfig` themselves, last, where their
    checkpoints' JSON has them; `NESTED` names every nested config dataclass, rebuilt from the plain dicts of a
    checkpoint's JSON or a Hydra DictConfig.
    """

    cameras: list[str] = field(default_factory=lambda: ["top", "wrist"])
    state_dim: int = 14
    action_dim: int = 14
    # (H, W). A list, not a tuple, so asdict() equals the config read back from its JSON (resume compares them).
    image_size: list[int] = field(default_factory=lambda: [240, 320])
    chunk_size: int = 100
    n_action_steps: int = 100

    NESTED: ClassVar[dict[str, type]] = {}
    if TYPE_CHECKING:  # declared by every subclass (see the class docstring)
        mask: MaskHeadConfig
        localization: LocalizationConfig

    def __post_init__(self) -> None:
        for name, cls in self.NESTED.items():
            value = getattr(self, name)
            if not isinstance(value, cls):
                setattr(self, name, from_mapping(cls, value, f"{type(self).__name__}.{name}"))
        self._coerce()
        self.validate()

    def _coerce(self) -> None:
        """Turn the containers of a JSON / DictConfig value into the plain types the config holds."""
        self.cameras = list(self.cameras)
        self.image_size = [int(s) for s in self.image_size]

    def validate(self) -> None:
        """Raise ValueError naming every offending field and its value."""
        errors = self.errors() + self.mask.errors() + self.localization.errors()
        if errors:
            raise ValueError(f"invalid {type(self).__name__}: " + "; ".join(errors))

    def errors(self) -> list[str]:
        """What is wrong with these settings, one message per field; subclasses extend it with their own fields."""
        errors: list[str] = []

        def need(ok: bool, msg: str) -> None:
            if not ok:
                errors.append(msg)

        need(len(self.cameras) >= 1, f"cameras must name at least one camera, got {self.cameras!r}")
        need(len(set(self.cameras)) == len(self.cameras), f"cameras has duplicates: {self.cameras!r}")
        need(
            len(self.image_size) == 2 and all(s >= 1 for s in self.image_size),
            f"image_size must be (H, W) with H, W >= 1, got {self.image_size!r}",
        )
        need(self.chunk_size >= 1, f"chunk_size must be >= 1, got {self.chunk_size}")
        need(
            1 <= self.n_action_steps <= self.chunk_size,
            f"n_action_steps must be in [1, chunk_size={self.chunk_size}], got {self.n_action_steps}",
        )
        return errors

    @property
    def action_delta_indices(self) -> list[int]:
        """Frame offsets of the action targets the dataset must deliver: the next k actions, t .. t+k-1."""
        return list(range(self.chunk_size))

    @property
    def observation_delta_indices(self) -> None:
        """Observations are the current frame only."""
        return None

    @property
    def use_text(self) -> bool:
        """The policy reads the instruction (`task`)."""
        return True

    @property
    def privileged(self) -> bool:
        """The policy reads simulator state (`focus.positions`, `focus.present`) instead of pixels at inference."""
        return False


def check_batch(config: PolicyConfig, batch: Mapping[str, Any], training: bool) -> int:
    """Check a batch against a policy config (cameras, image_size, state_dim, action_dim, chunk_size, use_text).

    Raises ValueError naming the key and expected vs. got; returns the batch size B.
    """
    c = config
    keys = sorted(batch)
    if OBS_STATE not in batch:
        raise ValueError(f"batch is missing key '{OBS_STATE}'; batch has keys {keys}")
    state = batch[OBS_STATE]
    if state.ndim != 2 or state.shape[1] != c.state_dim:
        raise ValueError(f"'{OBS_STATE}': expected (B, state_dim={c.state_dim}), got {tuple(state.shape)}")
    b = state.shape[0]
    h, w = c.image_size
    # A privileged (oracle) policy reads no pixels: its inputs are checked by the policy itself.
    for cam in [] if getattr(c, "privileged", False) else c.cameras:
        key = image_key(cam)
        if key not in batch:
            raise ValueError(f"batch is missing key '{key}' (config.cameras={c.cameras}); batch has keys {keys}")
        img = batch[key]
        if tuple(img.shape) != (b, 3, h, w):
            raise ValueError(f"'{key}': expected shape ({b}, 3, {h}, {w}) (B, 3, H, W), got {tuple(img.shape)}")
    if c.use_text:
        texts = batch.get(TASK)
        if texts is None:
            raise ValueError(f"batch is missing key '{TASK}' (the policy reads the instruction); batch has keys {keys}")
        if isinstance(texts, str) or len(texts) != b or not all(isinstance(t, str) for t in texts):
            raise ValueError(f"'{TASK}': expected a list of {b} strings, got {texts!r:.200}")
    if training:
        for key, shape in ((ACTION, (b, c.chunk_size, c.action_dim)), (ACTION_IS_PAD, (b, c.chunk_size))):
            if key not in batch:
                raise ValueError(f"batch is missing key '{key}' (needed for the loss); batch has keys {keys}")
            if tuple(batch[key].shape) != shape:
                raise ValueError(f"'{key}': expected shape {shape}, got {tuple(batch[key].shape)}")
    return b


class Policy(nn.Module, abc.ABC):
    """Abstract policy. Subclasses set `name` and `config_class`, build their network after `super().__init__`, and
    implement `forward`, `predict_action_chunk` and `backbone_parameters`.

    Batch contract (keys from data/keys.py; a policy checks what it reads and raises ValueError naming the key):
      observation.images.<cam>: (B, 3, H, W) uint8; observation.state: (B, S) float32;
      action: (B, k, D) float32 and action_is_pad: (B, k) bool (training only); task: list[str] of length B.
    """

    name: ClassVar[str]
    config_class: ClassVar[type[PolicyConfig]]

    def __init__(self, config: PolicyConfig, stats: Mapping[str, Any] | None = None):
        """stats: lerobot's meta/stats.json layout ({"observation.state": {"mean", "std"}, "action": {...}}); None
        when the state dict of a checkpoint will be loaded right after."""
        super().__init__()
        config.validate()
        self.config = config
        # The attribute's name is in every checkpoint's state-dict keys (`processor.action_mean`, ...).
        self.processor = Normalizer(config.state_dim, config.action_dim, stats)
        self.reset()

    @abc.abstractmethod
    def forward(self, batch: dict, step: int) -> tuple[Tensor, dict[str, float]]:
        """Training loss (scalar, differentiable) and metrics as plain floats; `step` drives loss schedules."""

    @abc.abstractmethod
    def predict_action_chunk(self, batch: dict) -> dict[str, Tensor]:
        """{"action": (B, k, D) unnormalised, "valid_prob": (B, k) probability that step i is still valid}."""

    @abc.abstractmethod
    def backbone_parameters(self) -> list[nn.Parameter]:
        """The pretrained trunk's parameters, trained at `fit.backbone_lr` (frozen ones are left out later)."""

    # ---- inputs ---------------------------------------------------------------------------------------------

    def check_batch(self, batch: Mapping[str, Any], training: bool) -> int:
        """`check_batch` against this policy's config; returns B."""
        return check_batch(self.config, batch, training)

    @property
    def device(self) -> torch.device:
        return self.processor.state_mean.device

    def state_input(self, batch: Mapping[str, Any]) -> Tensor:
        """observation.state (B, S), on the policy's device and normalised."""
        return self.processor.normalize_state(batch[OBS_STATE].to(self.device))

    def camera_images(self, batch: Mapping[str, Any], normalize: bool) -> list[Tensor]:
        """One (B, 3, H, W) tensor per camera in `config.cameras` order, on the device; ImageNet-normalised floats
        with `normalize`, else the batch's uint8 (for a network that normalises its images itself)."""
        images = [batch[image_key(cam)].to(self.device) for cam in self.config.cameras]
        return [self.processor.normalize_image(i) for i in images] if normalize else images

    def texts_input(self, batch: Mapping[str, Any]) -> list[str] | None:
        """The B instructions, or None for a policy that reads none."""
        return list(batch[TASK]) if self.config.use_text else None

    def action_targets(self, batch: Mapping[str, Any]) -> tuple[Tensor, Tensor]:
        """(action (B, k, D) normalised, action_is_pad (B, k) bool), on the device."""
        is_pad = batch[ACTION_IS_PAD].to(device=self.device, dtype=torch.bool)
        return self.processor.normalize_action(batch[ACTION].to(self.device)), is_pad

    # ---- loss terms every policy adds -----------------------------------------------------------------------

    def add_mask_loss(
        self, loss: Tensor, logits: Tensor | None, is_pad: Tensor, step: int, metrics: dict[str, float]
    ) -> Tensor:
        """loss + λ(step)·BCE of the mask logits (B, k) against "step is real" over all k steps (paper 003 A.4).

        Records bce, mask_acc and lambda in `metrics`; without a mask head (logits None) bce = lambda = 0.
        """
        if logits is None:
            metrics.update({"bce": 0.0, "lambda": 0.0})
            return loss
        lam = self.config.mask.weight(step)
        bce, acc = mask_loss(logits, is_pad)
        metrics.update({"bce": bce.item(), "mask_acc": acc.item(), "lambda": float(lam)})
        return loss + lam * bce

    def add_localization_loss(
        self,
        loss: Tensor,
        batch: Mapping[str, Any],
        aux: dict,
        encoder: nn.Module | None,
        normalize_image: Callable[[Tensor], Tensor],
        metrics: dict[str, float],
    ) -> Tensor:
        """loss + the focus backbone's localisation terms (models/common/localization.py) when they are on and the
        network filled `aux`; their metrics go into `metrics`. normalize_image: how the network normalises a crop."""
        c = self.config
        if not (c.localization.enabled and "focus" in aux):
            return loss
        loc, loc_metrics = localization_terms(
            c.localization, batch, aux, c.cameras, self.device, encoder, normalize_image
        )
        metrics.update(loc_metrics)
        if FOCUS_REFERRAL_TASK in batch:
            ref, ref_metrics = referral_terms(
                c.localization, batch, c.cameras, self.device, encoder, normalize_image, self.focus_condition
            )
            if ref is not None:
                loc = loc + ref
                metrics.update(ref_metrics)
        return loss + loc

    def focus_condition(self, texts: list[str]) -> Tensor:
        """(B, cond_dim): what this policy's focus backbone is conditioned on for these B instructions, through the
        same text path as the instruction it acts on (for a referral's heat maps, fit.data.referral)."""
        raise ValueError(
            f"policy {self.name!r} does not train on referrals (fit.data.referral); set fit.data.referral=0"
        )

    # ---- outputs --------------------------------------------------------------------------------------------

    def chunk_output(self, action: Tensor, mask_logits: Tensor | None) -> dict[str, Tensor]:
        """{"action": (B, k, D), "valid_prob": (B, k)}. Without a mask head every step is reported valid
        (valid_prob = 1), so callers need no special case."""
        valid_prob = torch.sigmoid(mask_logits) if mask_logits is not None else torch.ones_like(action[..., 0])
        return {"action": action, "valid_prob": valid_prob}

    def parameter_groups(self) -> dict[str, list[nn.Parameter]]:
        """Trainable parameters split for the optimizer: {"backbone": `backbone_parameters()`, "other": the rest}."""
        backbone = [p for p in self.backbone_parameters() if p.requires_grad]
        ids = {id(p) for p in backbone}
        return {"backbone": backbone, "other": [p for p in self.parameters() if p.requires_grad and id(p) not in ids]}

    # ---- closed-loop control --------------------------------------------------------------------------------

    def reset(self) -> None:
        """Forget the per-episode state (the queue of `select_action`). Call at every episode start."""
        self._queue: deque[tuple[Tensor, Tensor]] = deque()

    def select_action(self, batch: dict) -> dict[str, Tensor]:
        """One step of closed-loop control: {"action": (B, D), "valid_prob": (B,)}.

        Predicts a chunk when the queue is empty and then serves its first `config.n_action_steps` steps,
        so a chunk is predicted every n_action_steps calls (temporal ensembling is the inference wrapper's).
        """
        queue = getattr(self, "_queue", None)
        if queue is None:
            self.reset()
            queue = self._queue
        if not queue:
            out = self.predict_action_chunk(batch)
            n = self.config.n_action_steps
            for i in range(n):
                queue.append((out["action"][:, i], out["valid_prob"][:, i]))
        action, valid_prob = queue.popleft()
        return {"action": action, "valid_prob": valid_prob}


__all__ = ["Policy", "PolicyConfig", "check_batch"]

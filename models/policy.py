"""The contract every policy follows (ACT, the π-style policy) and the registry the loop builds from.

The training loop, checkpointing and inference only ever talk to a `Policy`:

    policy = make_policy("act", config_dict, stats)          # stats: lerobot meta/stats.json layout
    loss, metrics = policy(batch, step)                       # training / validation
    out = policy.predict_action_chunk(batch)                  # {"action": (B, k, D), "valid_prob": (B, k)}

A checkpoint stores `policy.name`, `dataclasses.asdict(policy.config)` and `policy.state_dict()` (weights and
normalisation statistics); `make_policy(name, config_dict, stats=None)` + `load_state_dict` rebuilds it.
"""

from __future__ import annotations

import abc
import dataclasses
from collections import deque
from collections.abc import Mapping
from typing import Any, ClassVar

from torch import Tensor, nn


class Policy(nn.Module, abc.ABC):
    """Abstract policy. Subclasses set `name` and `config_class` and are registered with `@register_policy`.

    Batch contract (keys from data/keys.py; a policy checks what it reads and raises ValueError naming the key):
      observation.images.<cam>: (B, 3, H, W) uint8; observation.state: (B, S) float32;
      action: (B, k, D) float32 and action_is_pad: (B, k) bool (training only); task: list[str] of length B.
    """

    name: ClassVar[str]
    config_class: ClassVar[type]
    config: Any  # a dataclass instance; dataclasses.asdict(config) is JSON-serialisable

    @abc.abstractmethod
    def forward(self, batch: dict, step: int) -> tuple[Tensor, dict[str, float]]:
        """Training loss (scalar, differentiable) and metrics as plain floats; `step` drives loss schedules."""

    @abc.abstractmethod
    def predict_action_chunk(self, batch: dict) -> dict[str, Tensor]:
        """{"action": (B, k, D) unnormalised, "valid_prob": (B, k) probability that step i is still valid}."""

    @abc.abstractmethod
    def parameter_groups(self) -> dict[str, list[nn.Parameter]]:
        """Trainable parameters split for the optimizer: {"backbone": [...], "other": [...]}, disjoint."""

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


def check_batch(config: Any, batch: Mapping[str, Any], training: bool) -> int:
    """Check a batch against a policy config (cameras, image_size, state_dim, action_dim, chunk_size, use_text).

    Raises ValueError naming the key and expected vs. got; returns the batch size B.
    """
    from data.keys import ACTION, ACTION_IS_PAD, OBS_STATE, TASK, image_key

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


POLICIES: dict[str, type[Policy]] = {}


def register_policy(cls: type[Policy]) -> type[Policy]:
    """Class decorator: POLICIES[cls.name] = cls."""
    if cls.name in POLICIES and POLICIES[cls.name] is not cls:
        raise ValueError(f"policy name {cls.name!r} registered twice: {POLICIES[cls.name]} and {cls}")
    POLICIES[cls.name] = cls
    return cls


def available_policies() -> list[str]:
    """Names `policy.name` may take."""
    _import_builtin_policies()
    return sorted(POLICIES)


def _import_builtin_policies() -> None:
    # Imported here, not at module top: the policy modules import this one for `Policy`.
    import models.act  # noqa: F401
    import models.pi  # noqa: F401


def make_policy(name: str, config_dict: Mapping[str, Any] | Any, stats: Mapping[str, Any] | None) -> Policy:
    """Build policy `name` from its config (a dict, e.g. asdict() of a checkpoint's config, or the dataclass).

    stats: dataset statistics for normalisation ({"observation.state": {"mean", "std"}, "action": {...}});
    None when the state dict of a checkpoint will be loaded right after.
    """
    _import_builtin_policies()
    if name not in POLICIES:
        raise ValueError(f"unknown policy {name!r}; known policies: {sorted(POLICIES)}")
    cls = POLICIES[name]
    if isinstance(config_dict, cls.config_class):
        config = config_dict
    else:
        config_dict = dict(config_dict)
        known = {f.name for f in dataclasses.fields(cls.config_class)}
        unknown = sorted(set(config_dict) - known)
        if unknown:
            raise ValueError(f"policy {name!r}: unknown config keys {unknown}; known keys are {sorted(known)}")
        config = cls.config_class(**config_dict)
    return cls(config, stats)

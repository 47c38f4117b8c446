"""The built-in tabletop's settings (`env.*`), shared by collect (demonstrations) and evaluate (rollouts).

No MuJoCo import here: train/config.py composes this into the project config before any GL backend is chosen.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from data.errors import ConfigError
from data.sim.limits import CAMERAS, MAX_DISTRACTORS, RESOLUTION_RANGE


@dataclass
class EnvConfig:
    """The built-in tabletop, shared by collect (demonstrations) and evaluate (rollouts)."""

    height: int = 96
    width: int = 128
    cameras: list[str] = field(default_factory=lambda: ["top", "wrist"])
    n_distractors: int = 3
    control_hz: int = 10


def validate_env(cfg: EnvConfig) -> None:
    lo, hi = RESOLUTION_RANGE
    for name in ("height", "width"):
        value = getattr(cfg, name)
        if not lo <= value <= hi:
            raise ConfigError(f"env.{name}={value} is out of range; allowed: {lo}..{hi}")
    if not 0 <= cfg.n_distractors <= MAX_DISTRACTORS:
        raise ConfigError(f"env.n_distractors={cfg.n_distractors} is out of range; allowed: 0..{MAX_DISTRACTORS}")
    unknown = [c for c in cfg.cameras if c not in CAMERAS]
    if unknown or not cfg.cameras:
        raise ConfigError(
            f"env.cameras={list(cfg.cameras)} is not valid; allowed: a non-empty subset of {list(CAMERAS)}"
        )
    if cfg.control_hz <= 0:
        raise ConfigError(f"env.control_hz={cfg.control_hz} must be a positive integer")

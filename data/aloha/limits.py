"""The aloha world's names and ranges, and its checks of `collect.*` / `env.*` (no MuJoCo or gym-aloha import)."""

from __future__ import annotations

from data.errors import ConfigError

TASKS = ("transfer_cube",)
CAMERAS = ("top", "angle", "left_wrist", "right_wrist")  # gym-aloha's MJCF cameras a policy may read
SHIFTS = ("clean", "table", "lighting", "all")  # evaluation looks of gym-aloha's own scene (env.py)


def validate_aloha_collect(cfg) -> None:
    """collect.* for world=aloha: its task and training look."""
    if cfg.task not in TASKS:
        raise ConfigError(
            f"collect.task='{cfg.task}' is not a task of collect.world=aloha; allowed: {', '.join(TASKS)}"
        )
    if cfg.shift not in SHIFTS:
        raise ConfigError(f"collect.shift='{cfg.shift}' is not an aloha look; allowed: {', '.join(SHIFTS)}")


def validate_aloha_env(cfg) -> None:
    """env.* for world=aloha: its cameras (the tabletop's size range applies as everywhere)."""
    unknown = [c for c in cfg.cameras if c not in CAMERAS]
    if unknown or not cfg.cameras or len(set(cfg.cameras)) < len(cfg.cameras):
        raise ConfigError(f"env.cameras={list(cfg.cameras)} is not valid for collect.world=aloha; allowed: a "
                          f"non-empty subset of {list(CAMERAS)}")

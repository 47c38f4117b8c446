"""The Hydra config as `python -m train` composes it, in-process, for tests that check what a command line gives."""

from __future__ import annotations

from pathlib import Path

from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from train.config import Config, register_configs

ROOT = Path(__file__).resolve().parents[2]


def compose_config(*overrides: str) -> Config:
    """The typed config of `python -m train OVERRIDES...` (configs/config.yaml)."""
    register_configs()
    with initialize_config_dir(config_dir=str(ROOT / "configs"), version_base="1.3"):
        return OmegaConf.to_object(compose("config", overrides=list(overrides)))

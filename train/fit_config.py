"""`fit.*`: the training loop's settings (FitConfig) and their checks, before any work."""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import torch

from data.errors import ConfigError
from data.training.config import TrainingSetConfig

METRICS = "metrics.jsonl"


@dataclass
class FitConfig:
    # A LeRobotDataset root; empty = DIR/triplets if it is complete, else DIR/collect.
    dataset: str | None = None
    repo_id: str = "local/dataset"
    steps: int = 1500  # the main job (stage=all) sets its own sizes in configs/config.yaml
    batch_size: int = 16
    grad_accum: int = 1
    lr: float = 1e-4
    backbone_lr: float = 1e-5
    weight_decay: float = 1e-4
    warmup_steps: int = 100
    min_lr_ratio: float = 0.1  # cosine decays to lr * min_lr_ratio
    grad_clip: float = 10.0
    # auto: bf16 on GPUs that have it, else fp16; fp32 on CPUs (so CPU runs, tests and the committed CPU
    # results stay exact). bf16 on a CPU: autocast with bf16 convolutions and matmuls, the trunk's input
    # channels-last; 1.24x the samples/s of the CPU ACT on an AMX CPU (README, Benchmarks).
    amp: str = "auto"  # auto | bf16 | fp16 (GPU only) | none
    ema_decay: float = 0.0  # 0 = off
    val_every: int = 500
    save_every: int = 500
    keep_last: int = 3  # checkpoints kept on disk
    log_every: int = 10
    # Closed-loop progress: every `rollout_every` steps, export the checkpoint and roll it out for
    # `rollout_episodes` clean episodes (stage=fit only; 0 = off). Training loss says little about success.
    rollout_every: int = 0
    rollout_episodes: int = 20
    # The presets those rollouts run on (issue 25: robustness is watched while training, not only at the end).
    rollout_presets: list[str] = field(default_factory=lambda: ["clean"])
    num_workers: int = 0
    # Data-parallel processes on this machine for `python -m train` (gloo on CPUs; train/local_processes.py): they
    # split `batch_size` and the cores. Under torchrun or Slurm leave it at 1 (they start the processes; there
    # batch_size is per process).
    processes: int = 1
    resume: bool = True  # continue from DIR/fit/checkpoints/last when it exists
    deterministic: bool = True  # torch.use_deterministic_algorithms (exact resume on CPU)
    logger: str = "wandb"  # wandb | none
    wandb_mode: str = "offline"  # offline | online (opt in to syncing)
    wandb_project: str = "objmask"
    device: str = "auto"  # auto | cpu | cuda
    data: TrainingSetConfig = field(default_factory=TrainingSetConfig)
    # Set by the main job's object-centric levers (configs/object_centric/act.yaml): on a dataset without the
    # tabletop's own segmentation and true positions the fit turns those levers off, in one line, instead of refusing
    # them (train/levers.py). Explicit settings without it are refused as before.
    adapt_levers: bool = False


LOGGERS = ("wandb", "none")
AMP_MODES = ("auto", "bf16", "fp16", "none")


def validate_fit(cfg: FitConfig) -> None:
    for name in ("steps", "batch_size", "grad_accum", "save_every", "val_every", "log_every", "rollout_episodes"):
        if getattr(cfg, name) < 1:
            raise ConfigError(f"fit.{name}={getattr(cfg, name)} must be >= 1")
    if cfg.logger not in LOGGERS:
        raise ConfigError(f"fit.logger='{cfg.logger}' is not a logger; allowed: {', '.join(LOGGERS)}")
    if cfg.amp not in AMP_MODES:
        raise ConfigError(f"fit.amp='{cfg.amp}' is not valid; allowed: {', '.join(AMP_MODES)}")
    if cfg.amp == "fp16" and resolve_device(cfg.device).type == "cpu":
        raise ConfigError(
            "fit.amp=fp16 needs a GPU (float16 on a CPU is slow and needs loss scaling); use bf16 or none"
        )
    if not 0 <= cfg.ema_decay < 1:
        raise ConfigError(f"fit.ema_decay={cfg.ema_decay} must be in [0, 1)")
    if cfg.processes < 1:
        raise ConfigError(f"fit.processes={cfg.processes} must be >= 1")
    if cfg.processes > 1 and int(os.environ.get("WORLD_SIZE", "1")) > 1:
        raise ConfigError(f"fit.processes={cfg.processes} under torchrun / Slurm, which start the processes: use 1")
    if cfg.batch_size % cfg.processes:
        raise ConfigError(f"fit.batch_size={cfg.batch_size} must split evenly over fit.processes={cfg.processes}")
    from data.sim.limits import SHIFT_PRESETS

    bad = [p for p in cfg.rollout_presets if p not in SHIFT_PRESETS]
    if bad or not cfg.rollout_presets or len(set(cfg.rollout_presets)) != len(cfg.rollout_presets):
        raise ConfigError(
            f"fit.rollout_presets={list(cfg.rollout_presets)} is not valid; allowed: a non-empty list of distinct "
            f"{', '.join(SHIFT_PRESETS)}"
        )
    if cfg.rollout_every < 0:
        raise ConfigError(f"fit.rollout_every={cfg.rollout_every} must be >= 0 (0 = no rollouts during training)")


def resolve_device(name: str) -> torch.device:
    """`fit.device`: auto = the GPU when there is one, else the CPU."""
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(name)

"""The one training loop (`stage=fit`), shared by every policy in `models.policy.POLICIES`.

AdamW with a separate backbone learning rate, warm-up + cosine, gradient clipping and accumulation,
bf16/fp16 autocast on GPUs, optional EMA, an episode-level validation split, DDP through torchrun (gloo
on CPUs), exact resume from the last checkpoint, tqdm progress, wandb (offline unless the user opts
in), and loss-curve PNGs at the end.

Exact resume: every random draw is a function of (seed, step) or lives in saved state. Samples come in
a per-epoch permutation fixed by (seed, epoch), so the loop can restart at any position; the view drawn
for a sample is fixed by (seed, epoch, index) in the dataset; torch's RNG (dropout, the CVAE's noise) is
saved with each checkpoint; the DataLoader gets its own generator so creating one draws nothing from it.
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.distributed as dist
from torch.utils.data import DataLoader
from tqdm import tqdm

from data.errors import ConfigError
from data.training.dataset import ChunkDataset, collate, train_val_datasets
from models.checkpoint_files import CheckpointError, load_model_state, read_policy_config
from train.checkpoint import last_checkpoint, load_training_state, save_checkpoint
from train.fit_config import METRICS, FitConfig, resolve_device, validate_fit
from train.fit_logger import FitLogger
from train.parallel import Dist, init_distributed, mean_over_ranks
from train.sampling import EpochIndexed, ResumableSampler
from train.schedule import Ema, lr_factor

# --- the loop ---------------------------------------------------------------------------------------


def _to_device(batch: dict, device: torch.device) -> dict:
    return {k: v.to(device, non_blocking=True) if torch.is_tensor(v) else v for k, v in batch.items()}


def _autocast(cfg: FitConfig, device: torch.device):
    if device.type == "cpu" and cfg.amp == "bf16":
        return torch.autocast(device_type="cpu", dtype=torch.bfloat16), None
    if device.type != "cuda" or cfg.amp == "none":
        return torch.autocast(device_type=device.type, enabled=False), None
    dtype = (
        torch.bfloat16 if cfg.amp == "bf16" or (cfg.amp == "auto" and torch.cuda.is_bf16_supported()) else torch.float16
    )
    scaler = torch.amp.GradScaler("cuda") if dtype == torch.float16 else None
    return torch.autocast(device_type="cuda", dtype=dtype), scaler


def _fill_policy_config(policy_cfg: dict[str, Any], train_set: ChunkDataset) -> dict[str, Any]:
    """Take cameras, dimensions and image size from the dataset where the config leaves them empty;
    where it names them, they must agree with the dataset."""
    filled = dict(policy_cfg)
    found = {
        "cameras": list(train_set.camera_names),
        "state_dim": int(train_set.state_dim),
        "action_dim": int(train_set.action_dim),
    }
    for key, value in found.items():
        if key not in filled:
            continue
        if filled[key] in (None, [], 0):
            filled[key] = value
        elif filled[key] != value:
            raise ConfigError(f"policy.{key}={filled[key]!r} does not match the dataset's {value!r}")
    if "image_size" in filled and filled["image_size"] in (None, [], 0):
        filled["image_size"] = list(train_set.image_shape[1:])  # (3, H, W) -> [H, W]
    return filled


def _policy_config_for_resume(checkpoint: Path, name: str, config: dict[str, Any]) -> None:
    record = read_policy_config(checkpoint)
    if record["policy"] != name:
        raise CheckpointError(f"{checkpoint} holds a '{record['policy']}' policy, not '{name}'; pass overwrite=true")
    saved = record["config"]
    diff = [
        f"{k}: {saved.get(k)!r} -> {config.get(k)!r}"
        for k in sorted(set(saved) | set(config))
        if saved.get(k) != config.get(k)
    ]
    if diff:
        raise CheckpointError(
            f"{checkpoint} was trained with another policy config ({'; '.join(diff)}); "
            "pass overwrite=true to start over"
        )


def fit(
    cfg: FitConfig,
    policy_name: str,
    policy_cfg: dict[str, Any],
    run_dir: Path,
    dataset_root: Path,
    seed: int = 0,
    segments: Path | None = None,
    rollouts: Callable[[int, Path], dict[str, float]] | None = None,
) -> dict[str, Any]:
    """Train `policy_name` on the LeRobotDataset at `dataset_root`; checkpoints go to `run_dir/checkpoints`.

    segments: stage=segment's output for that dataset (sub-task boundaries and instructions, in-memory masked /
    crop views, localisation targets; see data.training.dataset.ChunkDataset).
    rollouts: called on the main process with (step, checkpoint folder) every `cfg.rollout_every` steps before
    the last; its numbers (e.g. closed-loop success) go to the log beside the losses."""
    from models.policy import make_policy

    validate_fit(cfg)
    run_dir = Path(run_dir)
    device = resolve_device(cfg.device)
    world = init_distributed(device)
    if device.type == "cuda":
        device = torch.device("cuda", world.local_rank)
        torch.cuda.set_device(device)
    if cfg.deterministic and device.type == "cpu":
        torch.use_deterministic_algorithms(True)
    torch.manual_seed(seed)
    np.random.seed(seed % 2**32)

    # Data: chunk windows follow the policy's chunk size; one place says how long a chunk is.
    data_cfg = dataclasses.replace(cfg.data, chunk_size=int(policy_cfg.get("chunk_size", cfg.data.chunk_size)))
    # Errors about the dataset name the setting it came from: fit.dataset, else the pipeline's own stage output.
    setting = "fit.dataset" if cfg.dataset else "dataset"
    train_set, val_set = train_val_datasets(
        dataset_root, cfg.repo_id, data_cfg, seed=seed, segments=segments, dataset_setting=setting
    )
    train_eps, val_eps = list(train_set.episodes), list(val_set.episodes) if val_set is not None else []
    # What the policy's users must respect, recorded in every checkpoint (and so in the export).
    trained_on = {"action_space": train_set.action_space}

    policy_cfg = _fill_policy_config(policy_cfg, train_set)
    policy = make_policy(policy_name, policy_cfg, train_set.stats).to(device)
    policy_cfg = dataclasses.asdict(policy.config)

    groups = policy.parameter_groups()
    optimizer = torch.optim.AdamW(
        [
            {"params": groups.get("backbone", []), "lr": cfg.backbone_lr, "name": "backbone"},
            {"params": groups.get("other", []), "lr": cfg.lr, "name": "other"},
        ],
        lr=cfg.lr,
        weight_decay=cfg.weight_decay,
        fused=device.type == "cuda",
    )
    scheduler = torch.optim.lr_scheduler.LambdaLR(
        optimizer, lambda s: lr_factor(s, cfg.warmup_steps, cfg.steps, cfg.min_lr_ratio)
    )
    ema = Ema(policy, cfg.ema_decay) if cfg.ema_decay > 0 else None

    start_step = 0
    checkpoint = last_checkpoint(run_dir) if cfg.resume else None
    if checkpoint is not None:
        _policy_config_for_resume(checkpoint, policy_name, policy_cfg)
        load_model_state(policy, checkpoint)
        start_step = load_training_state(checkpoint, optimizer, scheduler).step
        if ema is not None and (checkpoint / "pretrained_model" / "ema.safetensors").is_file():
            from safetensors.torch import load_file

            ema.state = load_file(checkpoint / "pretrained_model" / "ema.safetensors")
        if world.main:
            print(f"[fit] resuming from step {start_step} ({checkpoint})")

    model = policy
    if world.world > 1:
        # Gradients as views of DDP's buckets: no copy of every gradient into them per step.
        model = torch.nn.parallel.DistributedDataParallel(
            policy,
            device_ids=[device.index] if device.type == "cuda" else None,
            find_unused_parameters=True,
            gradient_as_bucket_view=True,
        )

    per_step = cfg.batch_size * cfg.grad_accum
    sampler = ResumableSampler(len(train_set), seed, world.rank, world.world, start=start_step * per_step)
    loader = DataLoader(
        EpochIndexed(train_set),
        batch_size=cfg.batch_size,
        sampler=sampler,
        num_workers=cfg.num_workers,
        pin_memory=device.type == "cuda",
        persistent_workers=cfg.num_workers > 0,
        # numpy stacking: default_collate's torch.stack was up to 100x slower with 2 threads on 2 busy cores.
        collate_fn=collate,
        generator=torch.Generator().manual_seed(seed),
    )
    autocast, scaler = _autocast(cfg, device)
    logger = FitLogger(cfg, run_dir, policy_name, policy_cfg, world.main)
    batches = iter(loader)
    history: list[dict[str, float]] = []
    wait_s = step_s = 0.0
    samples = 0
    bar = tqdm(
        total=cfg.steps,
        initial=start_step,
        desc=f"fit {policy_name}",
        unit="step",
        dynamic_ncols=True,
        disable=not world.main,
    )
    model.train()
    step = start_step
    try:
        for step in range(start_step, cfg.steps):
            started = time.perf_counter()
            optimizer.zero_grad(set_to_none=True)
            sums: dict[str, float] = {}
            for _ in range(cfg.grad_accum):
                fetch = time.perf_counter()
                batch = next(batches)
                wait_s += time.perf_counter() - fetch
                batch = _to_device(batch, device)
                with autocast:
                    loss, metrics = model(batch, step)
                if not torch.isfinite(loss):
                    episodes = sorted(set(batch["episode_index"].tolist())) if "episode_index" in batch else "?"
                    raise FloatingPointError(
                        f"loss is {loss.item()} at step {step} (batch from episodes {episodes}); "
                        f"the last good checkpoint is {last_checkpoint(run_dir)}"
                    )
                scaled = loss / cfg.grad_accum
                (scaler.scale(scaled) if scaler else scaled).backward()
                for k, v in {"loss": loss.item(), **metrics}.items():
                    sums[k] = sums.get(k, 0.0) + float(v) / cfg.grad_accum
            if scaler:
                scaler.unscale_(optimizer)
            grad_norm = torch.nn.utils.clip_grad_norm_(policy.parameters(), cfg.grad_clip)
            if scaler:
                scaler.step(optimizer)
                scaler.update()
            else:
                optimizer.step()
            scheduler.step()
            if ema is not None:
                ema.update(policy, step)
            step_s += time.perf_counter() - started
            samples += per_step * world.world
            record = {**mean_over_ranks(sums, world), "grad_norm": float(grad_norm), "lr": scheduler.get_last_lr()[-1]}
            done = step + 1
            if done % cfg.log_every == 0 or done == cfg.steps:
                record["samples_per_s"] = samples / max(step_s, 1e-9)
                record["data_wait"] = wait_s / max(step_s, 1e-9)
                logger.log(done, record)
                bar.set_postfix(loss=f"{record['loss']:.4f}", sps=f"{record['samples_per_s']:.1f}")
            history.append({"step": done, **record})
            if val_set is not None and (done % cfg.val_every == 0 or done == cfg.steps):
                val = validate(model, val_set, cfg, device, done, world)
                logger.log(done, val)
                history[-1].update(val)
            rollout_now = rollouts is not None and cfg.rollout_every > 0 and done % cfg.rollout_every == 0
            rollout_now = rollout_now and done < cfg.steps  # the last one is stage=evaluate's
            if world.main and (done % cfg.save_every == 0 or done == cfg.steps or rollout_now):
                save_checkpoint(
                    run_dir,
                    done,
                    policy_name,
                    policy_cfg,
                    policy.state_dict(),
                    optimizer,
                    scheduler,
                    ema_state=ema.state if ema else None,
                    keep_last=cfg.keep_last,
                    data=trained_on,
                )
            if world.main and rollout_now:
                closed_loop = rollouts(done, last_checkpoint(run_dir))
                logger.log(done, closed_loop)
                history[-1].update(closed_loop)
                bar.write(f"[fit] step {done}: " + ", ".join(f"{k} {v:.3g}" for k, v in closed_loop.items()))
            if world.world > 1:
                dist.barrier()
            bar.update(1)
    finally:
        bar.close()
        logger.close()
    summary = {
        "steps": cfg.steps,
        "resumed_from": start_step,
        "samples_per_s": samples / max(step_s, 1e-9),
        "data_wait_share": wait_s / max(step_s, 1e-9),
        # Seconds inside training steps (data + forward + backward + optimizer) of this run, resumed part only.
        "step_time_s": step_s,
        "final": history[-1] if history else {},
        "train_episodes": train_eps,
        "val_episodes": val_eps,
        "policy": policy_name,
    }
    if world.main:
        from train.plots import plot_loss_curves

        plot_loss_curves(run_dir / METRICS, run_dir / "loss_curves.png")
        (run_dir / "summary.json").write_text(json.dumps(summary, indent=2))
        print(
            f"[fit] {cfg.steps} steps, {summary['samples_per_s']:.1f} samples/s, "
            f"data wait {100 * summary['data_wait_share']:.1f}% of the step; checkpoints in {run_dir / 'checkpoints'}"
        )
    return summary


@torch.no_grad()
def validate(model, val_set: ChunkDataset, cfg: FitConfig, device: torch.device, step: int, world: Dist) -> dict:
    """Mean validation loss (and its parts) over the held-out episodes, full views only."""
    model.eval()
    loader = DataLoader(val_set, batch_size=cfg.batch_size, shuffle=False, num_workers=0, collate_fn=collate)
    sums: dict[str, float] = {}
    count = 0
    # Validation draws nothing from the training RNG stream: restore it afterwards.
    rng = torch.get_rng_state()
    for batch in loader:
        batch = _to_device(batch, device)
        loss, metrics = model(batch, step)
        n = len(batch["task"])
        for k, v in {"loss": loss.item(), **metrics}.items():
            sums[k] = sums.get(k, 0.0) + float(v) * n
        count += n
    torch.set_rng_state(rng)
    model.train()
    return {f"val/{k}": v / max(count, 1) for k, v in sums.items()}

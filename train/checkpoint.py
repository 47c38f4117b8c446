"""Training checkpoints as data: safetensors for tensors, JSON for everything else. Never pickles.

    DIR/fit/checkpoints/<step:06d>/
        pretrained_model/config.json          {"format_version", "policy", "config", "data"}: enough to rebuild the
                                              policy; `data`: what it was trained on (action_space)
        pretrained_model/model.safetensors    weights, normalisation buffers included
        pretrained_model/ema.safetensors      EMA weights (if EMA is on)
        training_state/optimizer.safetensors  optimizer tensors, keyed "<param index>.<name>"
        training_state/state.json             step, optimizer hyper-parameters and scalars, scheduler, RNG
        training_state/rng.safetensors        torch (and CUDA) RNG states
    DIR/fit/checkpoints/last                  text file: the newest complete checkpoint's folder name

A checkpoint is written to `.<step>.tmp/` and renamed into place before `last` is replaced (os.replace),
so a kill at any moment leaves the previous checkpoint loadable.
"""

from __future__ import annotations

import errno
import json
import os
import random
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from safetensors import SafetensorError
from safetensors.torch import save_file

from models.checkpoint_files import (
    FORMAT_VERSION,
    MODEL_DIR,
    CheckpointError,
    load_weights,
)

LAST = "last"
STATE_DIR = "training_state"


def _contiguous(tensors: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    # safetensors refuses shared or non-contiguous storage; clone breaks the sharing (e.g. tied weights).
    return {k: v.detach().to("cpu").contiguous().clone() for k, v in tensors.items()}


def optimizer_to_data(optimizer: torch.optim.Optimizer) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    """Split an optimizer's state dict into tensors (safetensors) and plain data (JSON)."""
    state = optimizer.state_dict()
    tensors, scalars = {}, {}
    for index, values in state["state"].items():
        for name, value in values.items():
            if torch.is_tensor(value):
                tensors[f"{index}.{name}"] = value
            else:
                scalars[f"{index}.{name}"] = value
    return _contiguous(tensors), {"param_groups": state["param_groups"], "scalars": scalars}


def optimizer_from_data(optimizer: torch.optim.Optimizer, tensors: dict[str, torch.Tensor], data: dict) -> None:
    state: dict[int, dict[str, Any]] = {}
    for key, value in tensors.items():
        index, name = key.split(".", 1)
        state.setdefault(int(index), {})[name] = value
    for key, value in data["scalars"].items():
        index, name = key.split(".", 1)
        state.setdefault(int(index), {})[name] = value
    optimizer.load_state_dict({"state": state, "param_groups": data["param_groups"]})


def rng_to_data() -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    tensors = {"torch": torch.get_rng_state()}
    if torch.cuda.is_available():
        for i, s in enumerate(torch.cuda.get_rng_state_all()):
            tensors[f"cuda.{i}"] = s
    np_state = np.random.get_state()
    py_state = random.getstate()
    data = {
        "numpy": [np_state[0], np_state[1].tolist(), *np_state[2:]],
        "python": [py_state[0], list(py_state[1]), py_state[2]],
    }
    return tensors, data


def rng_from_data(tensors: dict[str, torch.Tensor], data: dict[str, Any]) -> None:
    torch.set_rng_state(tensors["torch"])
    cuda = [tensors[k] for k in sorted(k for k in tensors if k.startswith("cuda."))]
    if cuda and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(cuda)
    kind, keys, pos, has_gauss, cached = data["numpy"]
    np.random.set_state((kind, np.asarray(keys, dtype=np.uint32), pos, has_gauss, cached))
    version, state, gauss = data["python"]
    random.setstate((version, tuple(state), gauss))


@dataclass
class TrainingState:
    step: int
    scheduler: dict[str, Any]
    extra: dict[str, Any]


def save_checkpoint(
    run_dir: Path,
    step: int,
    policy_name: str,
    policy_config: dict[str, Any],
    model_state: dict[str, torch.Tensor],
    optimizer: torch.optim.Optimizer,
    scheduler: torch.optim.lr_scheduler.LRScheduler,
    extra: dict[str, Any] | None = None,
    ema_state: dict[str, torch.Tensor] | None = None,
    keep_last: int | None = None,
    data: dict[str, Any] | None = None,
) -> Path:
    """Write checkpoint `step` atomically and point `last` at it; returns its folder. A full disk stops the run with
    one line (CheckpointError: which file, how much space the checkpoint needs and how much is free) and leaves the
    previous checkpoint as `last`. `data`: what the policy was trained on that its users must respect (e.g.
    {"action_space": "delta"}), kept beside the policy config and carried into the export."""
    root = Path(run_dir) / "checkpoints"
    root.mkdir(parents=True, exist_ok=True)
    name = f"{step:06d}"
    tmp = root / f".{name}.tmp"
    with _one_line_when_the_disk_is_full(Path(run_dir), step, tmp, (model_state, ema_state or {}, optimizer)):
        shutil.rmtree(tmp, ignore_errors=True)
        (tmp / MODEL_DIR).mkdir(parents=True)
        (tmp / STATE_DIR).mkdir()
        config = {"format_version": FORMAT_VERSION, "policy": policy_name, "config": policy_config, "data": data or {}}
        (tmp / MODEL_DIR / "config.json").write_text(json.dumps(config, indent=2))
        save_file(_contiguous(model_state), tmp / MODEL_DIR / "model.safetensors")
        if ema_state is not None:
            save_file(_contiguous(ema_state), tmp / MODEL_DIR / "ema.safetensors")
        opt_tensors, opt_data = optimizer_to_data(optimizer)
        save_file(opt_tensors, tmp / STATE_DIR / "optimizer.safetensors")
        rng_tensors, rng_data = rng_to_data()
        save_file(_contiguous(rng_tensors), tmp / STATE_DIR / "rng.safetensors")
        state = {
            "step": step,
            "optimizer": opt_data,
            "scheduler": scheduler.state_dict(),
            "rng": rng_data,
            "extra": extra or {},
        }
        (tmp / STATE_DIR / "state.json").write_text(json.dumps(state, indent=2, default=_json_default))
        final = root / name
        if final.exists():
            shutil.rmtree(final)
        tmp.rename(final)
        pointer = root / f".{LAST}.tmp"
        pointer.write_text(name)
        os.replace(pointer, root / LAST)
        if keep_last:
            done = sorted(p for p in root.iterdir() if p.is_dir() and p.name.isdigit())
            for old in done[:-keep_last]:
                shutil.rmtree(old)
    return final


@contextmanager
def _one_line_when_the_disk_is_full(
    run_dir: Path, step: int, tmp: Path, contents: tuple[dict[str, torch.Tensor], dict[str, torch.Tensor], Any]
) -> Iterator[None]:
    """Around a checkpoint's writes: any OS error removes the half-written `tmp`; a full disk becomes one
    CheckpointError line (which file, about how much the checkpoint needs, how much is free, what is kept)."""
    try:
        yield
    except (OSError, SafetensorError) as err:
        shutil.rmtree(tmp, ignore_errors=True)
        if not _is_disk_full(err):
            raise
        model_state, ema_state, optimizer = contents
        needed = sum(_tensor_bytes(t) for t in (model_state, ema_state, optimizer_to_data(optimizer)[0]))
        free = shutil.disk_usage(tmp.parent).free
        kept = last_checkpoint(run_dir)
        raise CheckpointError(
            f"no space left on the device writing {getattr(err, 'filename', None) or tmp}: checkpoint {step} needs "
            f"about {needed / 2**20:.0f} MB and {free / 2**20:.0f} MB are free on {tmp.parent}; "
            + (f"the last checkpoint ({kept.name}) is kept" if kept else "no checkpoint was written")
        ) from None


def _is_disk_full(err: BaseException) -> bool:
    # safetensors reports ENOSPC as a SafetensorError whose message carries the OS's text, not an errno.
    return getattr(err, "errno", None) == errno.ENOSPC or "No space left on device" in str(err)


def _tensor_bytes(tensors: dict[str, torch.Tensor]) -> int:
    return sum(t.numel() * t.element_size() for t in tensors.values())


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if torch.is_tensor(value):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not JSON data")


def last_checkpoint(run_dir: Path) -> Path | None:
    """The newest complete checkpoint folder, or None."""
    pointer = Path(run_dir) / "checkpoints" / LAST
    if not pointer.is_file():
        return None
    path = pointer.parent / pointer.read_text().strip()
    return path if (path / MODEL_DIR / "model.safetensors").is_file() else None


def load_training_state(
    checkpoint: Path,
    optimizer: torch.optim.Optimizer,
    scheduler: torch.optim.lr_scheduler.LRScheduler,
) -> TrainingState:
    checkpoint = Path(checkpoint)
    state = json.loads((checkpoint / STATE_DIR / "state.json").read_text())
    optimizer_from_data(optimizer, load_weights(checkpoint / STATE_DIR / "optimizer.safetensors"), state["optimizer"])
    scheduler.load_state_dict(state["scheduler"])
    rng_from_data(load_weights(checkpoint / STATE_DIR / "rng.safetensors"), state["rng"])
    return TrainingState(step=int(state["step"]), scheduler=state["scheduler"], extra=state.get("extra", {}))

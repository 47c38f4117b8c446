"""Reading the model half of a training checkpoint (`<step>/pretrained_model/`), and weights files in general.

Lives under models/ because the exporter and loaders read it (a robot's loader must not depend on the trainer);
train/checkpoint.py writes these files and the training state beside them.

    pretrained_model/config.json          {"format_version", "policy", "config"}: enough to rebuild the policy
    pretrained_model/model.safetensors    weights, normalisation buffers included
    pretrained_model/ema.safetensors      EMA weights (if EMA is on)
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file

from data.errors import PipelineError

FORMAT_VERSION = 1
MODEL_DIR = "pretrained_model"


class CheckpointError(PipelineError, RuntimeError):
    """A checkpoint cannot be used for what was asked (wrong policy, shapes, format, a damaged file)."""


def load_weights(file: Path, error: type[Exception] = CheckpointError) -> dict[str, torch.Tensor]:
    """safetensors.torch.load_file, but a truncated or damaged file raises `error` naming it (safetensors' own
    message names neither the file nor what to do)."""
    try:
        return load_file(file)
    except (SafetensorError, OSError, ValueError) as err:
        raise error(f"{file}: not a readable safetensors file ({err}); write it again (re-run fit or export)") from None


def read_policy_config(checkpoint: Path) -> dict[str, Any]:
    path = Path(checkpoint) / MODEL_DIR / "config.json"
    try:
        record = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise CheckpointError(f"{path}: cannot read the checkpoint's policy config ({err})") from None
    if record.get("format_version") != FORMAT_VERSION:
        raise CheckpointError(
            f"{checkpoint}: checkpoint format_version={record.get('format_version')!r}, "
            f"this code reads {FORMAT_VERSION}"
        )
    return record


def check_state_dict(model: torch.nn.Module, state: dict[str, torch.Tensor], where: str) -> None:
    """Raise CheckpointError naming every missing / unexpected key and every shape mismatch."""
    own = model.state_dict()
    missing = sorted(set(own) - set(state))
    unexpected = sorted(set(state) - set(own))
    shapes = [
        f"{k}: checkpoint {tuple(state[k].shape)} vs model {tuple(own[k].shape)}"
        for k in sorted(set(own) & set(state))
        if state[k].shape != own[k].shape
    ]
    if missing or unexpected or shapes:
        parts = []
        if missing:
            parts.append(f"missing {missing[:5]}{' ...' if len(missing) > 5 else ''}")
        if unexpected:
            parts.append(f"unexpected {unexpected[:5]}{' ...' if len(unexpected) > 5 else ''}")
        if shapes:
            parts.append("shape mismatch " + "; ".join(shapes[:5]))
        raise CheckpointError(f"{where} does not fit the model: " + ", ".join(parts))


def load_model_state(model: torch.nn.Module, checkpoint: Path, file: str = "model.safetensors") -> None:
    """Load weights, checking keys and shapes first and naming every mismatch."""
    state = load_weights(Path(checkpoint) / MODEL_DIR / file)
    check_state_dict(model, state, str(checkpoint))
    model.load_state_dict(state)

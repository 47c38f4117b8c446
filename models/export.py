"""Self-describing exported policies: `checkpoints/<name>/` is plain data a robot can load.

    config.json          {"format_version", "policy", "config", "source"}: enough to rebuild the policy
    model.safetensors    weights and normalisation statistics
    text_encoder/        ACT: the text model's files (tokenizer, config, safetensors weights), when it has one
    vision_tower/, language_model/   π: the prefix's pretrained models, the same way
    README.md            model card: data, training settings, metrics once known

Loading never unpickles and never instantiates a class named by the files: the policy class comes
from our registry by name, its config is checked by its dataclass, and the weights' keys and shapes are
checked against the model before they are copied in; every mismatch is named.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

from safetensors.torch import load_file, save_file

FORMAT_VERSION = 1
CONFIG = "config.json"
WEIGHTS = "model.safetensors"
TEXT_DIR = "text_encoder"
# Config sections that name a pretrained transformers model (`name_or_path`) -> the export's sub-folder holding it.
PRETRAINED_DIRS = {"text": TEXT_DIR, "vision": "vision_tower", "language": "language_model"}
# Files that would be unpickled by a careless loader; an export never contains them.
PICKLE_SUFFIXES = (".pkl", ".pickle", ".pt", ".pth", ".bin", ".ckpt")


class ExportError(ValueError):
    """An export folder that this code cannot (or will not) load."""


def _looks_pickled(file: Path) -> bool:
    """A pickle suffix, or a pickle stream's opening (PROTO opcode 0x80 and protocol 2..5) in a file
    that is not safetensors (whose first 8 bytes are a header length and may start with 0x80)."""
    if file.suffix in PICKLE_SUFFIXES:
        return True
    if file.suffix == ".safetensors":
        return False
    with open(file, "rb") as handle:
        head = handle.read(2)
    return len(head) == 2 and head[0] == 0x80 and 2 <= head[1] <= 5


def _find_target(value: Any, where: str = "config") -> str | None:
    if isinstance(value, dict):
        for key, item in value.items():
            if key == "_target_":
                return f"{where}._target_"
            found = _find_target(item, f"{where}.{key}")
            if found:
                return found
    elif isinstance(value, list):
        for i, item in enumerate(value):
            found = _find_target(item, f"{where}[{i}]")
            if found:
                return found
    return None


def check_export_folder(path: Path) -> dict[str, Any]:
    """Read config.json after refusing pickles, `_target_`s and newer format versions."""
    path = Path(path)
    if not (path / CONFIG).is_file() or not (path / WEIGHTS).is_file():
        raise ExportError(f"{path} is not an exported policy (needs {CONFIG} and {WEIGHTS})")
    for file in path.rglob("*"):
        if file.is_file() and _looks_pickled(file):
            raise ExportError(f"{path}: refusing {file.relative_to(path)}: pickled files are never loaded")
    record = json.loads((path / CONFIG).read_text())
    target = _find_target(record)
    if target:
        raise ExportError(f"{path}: refusing {target}: exported configs name no classes to instantiate")
    version = record.get("format_version")
    if not isinstance(version, int) or version > FORMAT_VERSION:
        raise ExportError(
            f"{path}: format_version={version!r} is newer than this code reads ({FORMAT_VERSION}); update the project"
        )
    for key in ("policy", "config"):
        if key not in record:
            raise ExportError(f"{path}/{CONFIG} has no '{key}'")
    return record


def _save_pretrained_folder(name_or_path: str, out: Path) -> None:
    """Copy a local model folder, or a hub model's folder in the offline HF cache, leaving pickled files out."""
    source = Path(name_or_path)
    if not source.is_dir():
        from huggingface_hub import snapshot_download

        try:
            source = Path(snapshot_download(name_or_path, local_files_only=True))
        except Exception as err:  # noqa: BLE001 - any failure here means "not available offline"
            msg = f"cannot export {name_or_path!r}: it is neither a local folder nor in the offline HF cache ({err})"
            raise ExportError(msg) from err
    shutil.copytree(source, out, ignore=shutil.ignore_patterns(*[f"*{s}" for s in PICKLE_SUFFIXES]))


def _pretrained_sections(config: dict[str, Any]) -> list[tuple[dict[str, Any], str]]:
    """(config section, export sub-folder) for every section that names a pretrained model the policy loads."""
    out = []
    for key, folder in PRETRAINED_DIRS.items():
        section = config.get(key)
        if isinstance(section, dict) and section.get("name_or_path") and section.get("mode", "none") != "none":
            out.append((section, folder))
    return out


def export_policy(checkpoint: Path, out: Path, card: dict[str, Any], use_ema: bool = False) -> Path:
    """Turn a fit checkpoint folder (`.../checkpoints/<step>`) into an export folder `out` (must not exist)."""
    from train.checkpoint import MODEL_DIR, read_policy_config

    checkpoint, out = Path(checkpoint), Path(out)
    record = read_policy_config(checkpoint)
    config = json.loads(json.dumps(record["config"]))
    out.mkdir(parents=True)
    for section, folder in _pretrained_sections(config):
        _save_pretrained_folder(section["name_or_path"], out / folder)
        tokenizer = section.get("tokenizer_name_or_path")
        if tokenizer and tokenizer != section["name_or_path"]:
            _save_pretrained_folder(tokenizer, out / folder / "tokenizer")
            section["tokenizer_name_or_path"] = f"{folder}/tokenizer"
        elif tokenizer:
            section["tokenizer_name_or_path"] = folder
        # Relative to the export folder, so the folder can be moved or copied to a robot.
        section["name_or_path"] = folder
    weights = "ema.safetensors" if use_ema and (checkpoint / MODEL_DIR / "ema.safetensors").is_file() else WEIGHTS
    save_file(load_file(checkpoint / MODEL_DIR / weights), out / WEIGHTS)
    meta = {
        "format_version": FORMAT_VERSION,
        "policy": record["policy"],
        "config": config,
        "source": {"checkpoint": str(checkpoint), "weights": weights},
    }
    (out / CONFIG).write_text(json.dumps(meta, indent=2))
    (out / "README.md").write_text(model_card(meta, card))
    return out


def _resolve_pretrained_paths(config: dict[str, Any], folder: Path) -> dict[str, Any]:
    """Turn the export-relative model paths that `export_policy` wrote back into paths under `folder`."""
    config = json.loads(json.dumps(config))
    for section, sub in _pretrained_sections(config):
        for key in ("name_or_path", "tokenizer_name_or_path"):
            value = section.get(key)
            if value and (value == sub or value.startswith(f"{sub}/")):
                section[key] = str(folder / value)
    return config


def load_exported(path: Path, device: str = "cpu"):
    """(policy in eval mode on `device`, config.json record) from an export folder."""
    from models.policy import make_policy
    from train.checkpoint import CheckpointError, check_state_dict

    path = Path(path)
    record = check_export_folder(path)
    policy = make_policy(record["policy"], _resolve_pretrained_paths(record["config"], path), stats=None)
    state = load_file(path / WEIGHTS)
    try:
        check_state_dict(policy, state, str(path))
    except CheckpointError as err:
        raise ExportError(str(err)) from None
    policy.load_state_dict(state)
    return policy.to(device).eval(), record


def _architecture_line(policy: str, config: dict[str, Any]) -> str:
    mask = (config.get("mask") or {}).get("enabled")
    if policy == "pi":
        vision, language = config.get("vision") or {}, config.get("language") or {}
        expert, flow = config.get("expert") or {}, config.get("flow") or {}
        return (
            f"- chunk size {config.get('chunk_size')}, vision tower `{vision.get('mode')}`, language model "
            f"`{language.get('mode')}` (hidden state {language.get('hidden_layer')}), expert dim {expert.get('dim')} "
            f"x {expert.get('n_layers')} layers, {flow.get('num_steps')} Euler steps, mask head {mask}"
        )
    return (
        f"- chunk size {config.get('chunk_size')}, dim_model {config.get('dim_model')}, text "
        f"`{(config.get('text') or {}).get('mode')}`, TSA {(config.get('vision') or {}).get('use_tsa')}, "
        f"BCA {config.get('use_bca')}, mask head {mask}"
    )


def model_card(meta: dict[str, Any], card: dict[str, Any]) -> str:
    config = meta["config"]
    fit = card.get("fit", {})
    final = card.get("final", {})
    metrics = card.get("metrics")
    lines = [
        f"# {card.get('name', 'policy')}: {meta['policy']} policy",
        "",
        "Exported by objmask (`python -m train stage=export`). Load it with",
        "`models.inference.InferencePolicy.from_pretrained(<this folder>)`.",
        "",
        "## Data",
        f"- dataset: `{card.get('dataset', '?')}`",
        f"- training episodes: {card.get('train_episodes', '?')}, validation episodes: {card.get('val_episodes', '?')}",
        f"- cameras: {config.get('cameras')}, image size {config.get('image_size')}, "
        f"state dim {config.get('state_dim')}, action dim {config.get('action_dim')}",
        "",
        "## Training",
        f"- steps: {fit.get('steps', '?')}, batch size {fit.get('batch_size', '?')}, lr {fit.get('lr', '?')}, "
        f"backbone lr {fit.get('backbone_lr', '?')}",
        _architecture_line(meta["policy"], config),
        f"- final training metrics: {json.dumps({k: round(v, 4) for k, v in final.items() if isinstance(v, float)})}",
        "",
        "## Evaluation",
        json.dumps(metrics, indent=2) if metrics else "Not evaluated yet (`stage=evaluate` writes its metrics here).",
        "",
    ]
    return "\n".join(lines)

"""Self-describing exported policies: `checkpoints/<name>/` is plain data a robot can load.

    config.json          {"format_version", "policy", "config", "source", "weights_in_folders"}: enough to rebuild
                         the policy
    model.safetensors    weights and normalisation statistics, less the pretrained weights training left unchanged
    text_encoder/        ACT: the text model's files (tokenizer, config, safetensors weights), when it has one
    vision_tower/, language_model/   π: the prefix's pretrained models, the same way
    README.md            model card: data, training settings, metrics once known

A pretrained model that training left untouched (a frozen encoder, the base weights under DoRA) is stored once,
in its folder: config.json's "weights_in_folders" lists those keys of the policy and a SHA-256 of their bytes, the
loader takes them from the policy it builds from the folders, and refuses the export when they differ.

Loading never unpickles and never instantiates a class named by the files: the policy class comes
from our registry by name, its config is checked by its dataclass, and the weights' keys and shapes are
checked against the model before they are copied in; every mismatch is named.
"""

from __future__ import annotations

import hashlib
import json
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from safetensors.torch import save_file

from data.errors import PipelineError
from models.checkpoint_files import MODEL_DIR, CheckpointError, check_state_dict, load_weights, read_policy_config

# 2: model.safetensors may leave out the weights listed in "weights_in_folders" (version 1 exports still load).
FORMAT_VERSION = 2
CONFIG = "config.json"
WEIGHTS = "model.safetensors"
TEXT_DIR = "text_encoder"
# Config sections that name a pretrained transformers model (`name_or_path`) -> the export's sub-folder holding it.
PRETRAINED_DIRS = {"text": TEXT_DIR, "vision": "vision_tower", "language": "language_model"}
# Files that would be unpickled by a careless loader; an export never contains them.
PICKLE_SUFFIXES = (".pkl", ".pickle", ".pt", ".pth", ".bin", ".ckpt")


class ExportError(PipelineError, ValueError):
    """An export folder that this code cannot (or will not) load."""


@dataclass
class ExportConfig:
    # Where `checkpoints/<name>/` goes (relative to the current folder, like workdir).
    checkpoints_dir: str = "checkpoints"
    # Export the EMA weights instead of the raw ones (needs fit.ema_decay > 0).
    use_ema: bool = False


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
    try:
        record = json.loads((path / CONFIG).read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise ExportError(f"{path / CONFIG}: not readable JSON ({err}); export the policy again") from None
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
        if section.get("backbone") == "focus" if isinstance(section, dict) else False:
            continue  # π's focus image encoder is trained from scratch: its weights are in model.safetensors
        if isinstance(section, dict) and section.get("name_or_path") and section.get("mode", "none") != "none":
            out.append((section, folder))
    return out


def export_policy(checkpoint: Path, out: Path, card: dict[str, Any], use_ema: bool = False) -> Path:
    """Turn a fit checkpoint folder (`.../checkpoints/<step>`) into an export folder `out` (must not exist)."""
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
    state = load_weights(checkpoint / MODEL_DIR / weights)
    in_folders = _weights_in_folders(record["policy"], config, out, state)
    save_file({k: v for k, v in state.items() if k not in in_folders}, out / WEIGHTS)
    meta = {
        "format_version": FORMAT_VERSION,
        "policy": record["policy"],
        "config": config,
        # What the policy was trained on (fit's checkpoint record; {} in checkpoints written before it had one).
        "data": record.get("data", {}),
        "source": {"checkpoint": str(checkpoint), "weights": weights},
        "weights_in_folders": {"keys": sorted(in_folders), "sha256": _digest({k: state[k] for k in in_folders})},
    }
    (out / CONFIG).write_text(json.dumps(meta, indent=2))
    (out / "README.md").write_text(model_card(meta, card))
    return out


def _digest(tensors: dict[str, torch.Tensor]) -> str:
    """SHA-256 over the names, dtypes, shapes and bytes of `tensors`, in key order."""
    h = hashlib.sha256()
    for key in sorted(tensors):
        t = tensors[key].detach().cpu().contiguous()
        h.update(f"{key}|{t.dtype}|{tuple(t.shape)}|".encode())
        h.update(t.reshape(-1).view(torch.uint8).numpy().tobytes())
    return h.hexdigest()


def _pretrained_prefixes(policy: torch.nn.Module) -> list[str]:
    """State-dict prefixes of the outermost transformers models inside `policy` (with any peft layers in them)."""
    import transformers

    prefixes: list[str] = []
    for name, module in policy.named_modules():
        if isinstance(module, transformers.PreTrainedModel) and not any(name.startswith(p) for p in prefixes):
            prefixes.append(f"{name}.")
    return prefixes


def _weights_in_folders(policy_name: str, config: dict[str, Any], out: Path, state: dict[str, torch.Tensor]) -> set:
    """Keys of `state` inside a pretrained model that a policy built from the export's folders holds bit for bit.

    Only keys under a transformers model count, so a value that merely happens to match a fresh random init is never
    left out; the SHA-256 written beside the keys catches anything else (another file in the folder, an init that
    changed) when the export is loaded.
    """
    if not _pretrained_sections(config):
        return set()
    from models.policy import make_policy

    with torch.random.fork_rng(devices=[]):  # building draws random inits: keep the caller's stream as it was
        built = make_policy(policy_name, _resolve_pretrained_paths(config, out), stats=None)
    prefixes = tuple(_pretrained_prefixes(built))
    own = built.state_dict()
    return {
        k
        for k, v in state.items()
        if k.startswith(prefixes) and k in own and own[k].shape == v.shape and torch.equal(own[k], v)
    }


def _restore_folder_weights(policy, state: dict[str, torch.Tensor], record: dict[str, Any], path: Path) -> dict:
    """`state` plus the weights the export keeps only in its pretrained folders, checked against their SHA-256."""
    listed = record.get("weights_in_folders") or {"keys": []}
    if not listed["keys"]:
        return state
    own = policy.state_dict()
    absent = [k for k in listed["keys"] if k not in own]
    if absent:
        raise ExportError(f"{path}: the policy has no {absent[:3]}, listed in {CONFIG}'s weights_in_folders")
    restored = {k: own[k] for k in listed["keys"]}
    if _digest(restored) != listed["sha256"]:
        folders = sorted({folder for _, folder in _pretrained_sections(record["config"])})
        raise ExportError(
            f"{path}: the pretrained weights in {folders} are not the ones this policy was exported with "
            f"({len(restored)} tensors, SHA-256 differs); export it again from its checkpoint"
        )
    return {**state, **restored}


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

    path = Path(path)
    record = check_export_folder(path)
    policy = make_policy(record["policy"], _resolve_pretrained_paths(record["config"], path), stats=None)
    state = _restore_folder_weights(policy, load_weights(path / WEIGHTS, ExportError), record, path)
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

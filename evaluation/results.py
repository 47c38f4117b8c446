"""Ablation results: one JSON file per table in `benchmarks/results/`, one cell per evaluated variant.

An experiment preset (`configs/experiment/*.yaml`) sets `results.table` and `results.cell` (the labels
that name the cell, e.g. `{demos: 75, views: triplets}`); after `stage=evaluate` the cell is written into
`<results.dir>/<table>.json` with the evaluation's numbers, the exact command, the machine and the
training budget. A cell with the same labels is replaced, so re-running a cell updates it.
`scripts/results_table.py` turns the files into the README's results section (see `evaluation/report.py`).

No torch or MuJoCo import here: train/config.py imports `ResultsConfig`.
"""

from __future__ import annotations

import json
import os
import platform
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from data.errors import ConfigError

RESULTS_DIR = "benchmarks/results"


@dataclass
class ResultsConfig:
    # The table the cell belongs to (the file <dir>/<table>.json); None = record nothing.
    table: str | None = None
    # The labels that identify the cell within its table.
    cell: dict[str, Any] = field(default_factory=dict)
    dir: str = RESULTS_DIR
    # The command that reproduces the cell; filled in by `python -m train` from Hydra's overrides.
    command: str | None = None
    # Set by the stages from `debug=true`: a debug run's cell is marked, and the report refuses to show it.
    debug: bool = False


def validate_results(cfg: ResultsConfig) -> None:
    if cfg.table is None:
        return
    if not cfg.table or "/" in cfg.table or cfg.table.startswith("."):
        raise ConfigError(f"results.table={cfg.table!r} must be a plain file name")
    if not cfg.cell:
        raise ConfigError("results.cell must name the cell (e.g. {views: full, demos: 25}) when results.table is set")
    bad = [k for k, v in cfg.cell.items() if not isinstance(v, str | int | float | bool)]
    if bad:
        raise ConfigError(f"results.cell values must be plain strings or numbers; not: {bad}")


def machine_description() -> str:
    """What the numbers were measured on: CPU count and model, the GPU if one was used."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    gpu = "no GPU"
    try:
        import torch

        if torch.cuda.is_available():
            gpu = torch.cuda.get_device_name(0)
    except ImportError:
        pass
    return f"{os.cpu_count()} CPU cores ({cpu}), {gpu}"


def preset_summary(m: dict[str, Any]) -> dict[str, Any]:
    """The numbers a results table shows, from one preset of metrics.json."""
    jump = m["boundary_jump"]
    return {
        "episodes": m["episodes"],
        "successes": m["successes"],
        "success_rate": m["success_rate"],
        "success_ci95": m["success_ci95"],
        "plan_done_rate": m["plan_done_rate"],
        "subtask_success": [s["success_rate"] for s in m["subtask_success"]],
        "steps_to_success": m["steps_to_success"],
        "episode_steps": m["episode_steps"],
        "boundary_jump_mean": jump["boundary"]["mean"],
        "within_jump_mean": jump["within"]["mean"],
        "jerk_rms": m["jerk"]["rms"],
        "switches": m["switches"],
        "false_switches": m.get("false_switches"),  # None in cells recorded before it was counted
        **({"localisation": m["localisation"]} if "localisation" in m else {}),
    }


def fit_description(fit_record: dict[str, Any] | None) -> dict[str, Any]:
    """The training budget behind a cell, from the fit's completion record (settings + summary)."""
    if not fit_record:
        return {}
    settings, summary = fit_record.get("settings", {}), fit_record.get("summary", {})
    fit = settings.get("fit", {})
    out = {
        "dataset": settings.get("dataset"),
        "steps": fit.get("steps"),
        "batch_size": fit.get("batch_size"),
        "samples_per_s": summary.get("samples_per_s"),
        "step_time_s": summary.get("step_time_s"),
        "train_episodes": len(summary.get("train_episodes", [])),
        "val_episodes": len(summary.get("val_episodes", [])),
        "final": summary.get("final", {}),
    }
    return {k: v for k, v in out.items() if v is not None}


def cell_record(cfg: ResultsConfig, metrics: dict[str, Any], fit_record: dict[str, Any] | None) -> dict[str, Any]:
    """One cell of a results table from an evaluation's metrics.json and the fit's completion record."""
    ev = metrics["eval"]
    return {
        "labels": dict(cfg.cell),
        "command": cfg.command,
        "debug": cfg.debug,
        "machine": machine_description(),
        "date": time.strftime("%Y-%m-%d"),
        "policy": metrics["policy"],
        "policy_config": metrics["policy_config"],
        "eval": {
            k: ev.get(k)
            for k in ("task", "episodes", "execution", "offset", "align_window", "switching", "max_steps", "flow_steps")
        }
        # A cell of another world says which env it ran in, and under which of that env's own settings.
        | ({"env_id": ev["env_id"], "env_kwargs": ev.get("env_kwargs") or {}} if ev.get("env_id") else {}),
        "fit": fit_description(fit_record),
        "presets": {name: preset_summary(m) for name, m in metrics["presets"].items()},
    }


def _export_euler_steps(cell: dict[str, Any]) -> Any:
    # Table 0's π cells before `euler` ran with pi.yaml's flow.num_steps, 10, unchanged since policy=pi landed.
    return 10 if cell.get("policy") == "pi" else "none"


# Labels added to a table after some of its cells were recorded: the value those older cells ran with, so they
# keep their row (and a rerun of such a cell replaces it instead of sitting beside it).
LABEL_DEFAULTS: dict[str, dict[str, Any]] = {
    # Table 0's `euler` arrived after its cells: a π cell's Euler steps, `none` for ACT (a function of the cell).
    "ladder": {"euler": _export_euler_steps},
    # policy.vision.feature_layer, env.n_distractors, policy.vision.norm and the image size arrived after table 0's
    # first cells; they were 4, 3, frozen BatchNorm and 96x128.
    "tuning": {"features": "layer4", "distractors": 3, "norm": "frozen_bn", "image": "96x128"},
    # The gripper slot (policy.vision.robot_slot), what the decoder reads (vision.tokens / position_from) and the
    # position loss weight arrived after the shift table's first cells, which ran without the slot, with every token
    # and the slot tokens, at localization.position_weight 1, without the object embedding, with frozen text features,
    # 96x128 cameras, no referrals, the whole-map soft-argmax, no camera swap for the position head and no wrist ray.
    "shift": {
        "robot": False, "reads": "all/slots", "position_weight": 1.0, "object_embedding": 0.0, "text": "frozen",
        "image": "96x128", "referral": 0.0, "window": 0, "swap": 0.0, "ray": "none",
    },  # fmt: skip
}


def cell_labels(table: str, cell: dict[str, Any]) -> dict[str, Any]:
    """The cell's labels with the table's `LABEL_DEFAULTS` filled in where the cell predates a label."""
    defaults = {k: v(cell) if callable(v) else v for k, v in LABEL_DEFAULTS.get(table, {}).items()}
    return {**defaults, **cell["labels"]}


def record_cell(cfg: ResultsConfig, metrics_path: Path, fit_record: dict[str, Any] | None = None) -> Path:
    """Write the cell into <dir>/<table>.json (replacing the cell with the same labels); returns the file."""
    validate_results(cfg)
    metrics = json.loads(Path(metrics_path).read_text())
    cell = cell_record(cfg, metrics, fit_record)
    path = Path(cfg.dir) / f"{cfg.table}.json"
    table = json.loads(path.read_text()) if path.is_file() else {"table": cfg.table, "cells": []}
    same = cell_labels(cfg.table, cell)
    table["cells"] = [c for c in table["cells"] if cell_labels(cfg.table, c) != same] + [cell]
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f".tmp-{os.getpid()}")
    tmp.write_text(json.dumps(table, indent=1) + "\n")
    tmp.replace(path)
    print(f"[results] {path}: cell {cell['labels']}", flush=True)
    return path

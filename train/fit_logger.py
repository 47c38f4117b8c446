"""The fit's metrics log: metrics.jsonl always (the loss plots read it), wandb when asked (offline by default)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

from train.fit_config import METRICS, FitConfig


class FitLogger:
    """metrics.jsonl always (plots read it); wandb when asked, offline unless the user opts in."""

    def __init__(self, cfg: FitConfig, run_dir: Path, policy: str, policy_cfg: dict, main: bool):
        self.main = main
        self.run = None
        if not main:
            return
        run_dir.mkdir(parents=True, exist_ok=True)
        self.file = open(run_dir / METRICS, "a")
        if cfg.logger == "wandb":
            import wandb

            self.run = wandb.init(
                project=cfg.wandb_project,
                dir=str(run_dir),
                mode=cfg.wandb_mode,
                config={"fit": dataclasses.asdict(cfg), "policy": policy, "policy_config": policy_cfg},
                resume="allow",
                id=_wandb_id(run_dir),
            )

    def log(self, step: int, values: dict[str, float]) -> None:
        if not self.main:
            return
        self.file.write(json.dumps({"step": step, **values}) + "\n")
        self.file.flush()
        if self.run is not None:
            self.run.log(values, step=step)

    def close(self) -> None:
        if self.main:
            self.file.close()
            if self.run is not None:
                self.run.finish()


def _wandb_id(run_dir: Path) -> str:
    """One wandb run per fit folder, so a resumed fit continues the same run."""
    path = run_dir / "wandb_id"
    if not path.exists():
        import uuid

        path.write_text(uuid.uuid4().hex[:12])
    return path.read_text().strip()

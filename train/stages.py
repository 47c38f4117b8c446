"""Stage name -> run function. Each run function takes the typed `Config` and returns its output folder.

No Hydra in here: `train/__main__.py` composes the config and calls `run(cfg)`; tests and notebooks can
call the same functions with a `Config()` they build themselves.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path

from train.atomic import StageOutput, build_atomically
from train.config import PIPELINE, CollectConfig, Config, Stage, validate_collect, validate_env

# Where each stage that is not built yet is tracked, so `stage=<name>` can say so.
NOT_BUILT = {
    "segment": "issue #3",
    "triplets": "issue #3",
    "fit": "issue #4",
    "export": "issue #5",
    "evaluate": "issue #5",
}


class StageNotBuiltError(RuntimeError):
    """The requested stage does not exist yet."""


def debug_collect(cfg: CollectConfig) -> CollectConfig:
    """`debug=true`: two episodes simulated in the main process, so collect finishes in seconds."""
    return dataclasses.replace(cfg, episodes=min(cfg.episodes, 2), workers=0)


def run_collect(cfg: Config) -> StageOutput:
    from data.collect import collect_demonstrations
    from data.sim.gl import ensure_gl

    collect_cfg = debug_collect(cfg.collect) if cfg.debug else cfg.collect
    validate_env(cfg.env)
    validate_collect(collect_cfg)
    ensure_gl()
    # Everything that changes the dataset's contents; `workers` does not (episodes are seeded by index).
    settings = {
        "seed": cfg.seed,
        "env": dataclasses.asdict(cfg.env),
        "collect": {k: v for k, v in dataclasses.asdict(collect_cfg).items() if k != "workers"},
    }

    def build(tmp: Path) -> dict:
        return collect_demonstrations(tmp, collect_cfg, cfg.env, seed=cfg.seed).as_dict()

    return build_atomically(Path(cfg.workdir), "collect", settings, build, overwrite=cfg.overwrite)


STAGES: dict[str, Callable[[Config], StageOutput]] = {"collect": run_collect}


def run_stage(name: str, cfg: Config) -> StageOutput:
    if name not in STAGES:
        raise StageNotBuiltError(f"stage={name} is not built yet (tracked in {NOT_BUILT[name]})")
    return STAGES[name](cfg)


def run(cfg: Config) -> list[StageOutput]:
    """Run `cfg.stage`, or with `stage=all` every built stage of the pipeline in order."""
    stage = cfg.stage.value if isinstance(cfg.stage, Stage) else str(cfg.stage)
    if stage != "all":
        return [run_stage(stage, cfg)]
    outputs = []
    for name in PIPELINE:
        if name not in STAGES:
            print(f"[all] stopping before '{name}': not built yet (tracked in {NOT_BUILT[name]})")
            break
        outputs.append(run_stage(name, cfg))
    return outputs

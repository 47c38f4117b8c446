"""Stage name -> run function. Each run function takes the typed `Config` and returns its output folder.

No Hydra in here: `train/__main__.py` composes the config and calls `run(cfg)`; tests and notebooks can
call the same functions with a `Config()` they build themselves.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path

from train.atomic import StageOutput, build_atomically
from train.config import PIPELINE, CollectConfig, Config, ConfigError, Stage, validate_collect, validate_env

# Where each stage that is not built yet is tracked, so `stage=<name>` can say so.
NOT_BUILT = {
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


def _segment_source(cfg: Config) -> tuple[Path, str]:
    """The dataset `segment` reads: `source=` if given, else the completed `DIR/collect`."""
    from train.atomic import is_complete

    if cfg.source:
        root = Path(cfg.source).expanduser().resolve()
        if not (root / "meta" / "info.json").is_file():
            raise ConfigError(f"source={cfg.source} is not a LeRobotDataset (no meta/info.json)")
        return root, f"local/{root.name}"
    root = Path(cfg.workdir) / "collect"
    if not is_complete(root):
        raise ConfigError(f"stage=segment needs a completed {root} (run stage=collect first) or source=PATH")
    return root.resolve(), cfg.collect.repo_id


def run_segment(cfg: Config) -> StageOutput:
    from data.segment import segment_dataset
    from data.segment.config import validate_segment

    validate_segment(cfg.segment)
    source_root, repo_id = _segment_source(cfg)
    settings = {
        "seed": cfg.seed,
        "debug": cfg.debug,
        "source": str(source_root),
        "source_marker": _marker_time(source_root),
        "segment": dataclasses.asdict(cfg.segment),
    }

    def build(tmp: Path) -> dict:
        return segment_dataset(tmp, cfg.segment, source_root, repo_id=repo_id, seed=cfg.seed, debug=cfg.debug)

    return build_atomically(Path(cfg.workdir), "segment", settings, build, overwrite=cfg.overwrite)


def run_triplets(cfg: Config) -> StageOutput:
    from data.triplets import VIEWS_AS_EPISODES, build_triplets, validate_triplets
    from train.atomic import is_complete

    validate_triplets(cfg.triplets)
    segment_root = Path(cfg.workdir) / "segment"
    if not is_complete(segment_root):
        raise ConfigError(f"stage=triplets needs a completed {segment_root} (run stage=segment first)")
    settings = {
        "seed": cfg.seed,
        "debug": cfg.debug,
        "segment_marker": _marker_time(segment_root),
        "triplets": dataclasses.asdict(cfg.triplets),
    }

    def build(tmp: Path) -> dict:
        return build_triplets(tmp, cfg.triplets, segment_root, seed=cfg.seed, debug=cfg.debug)

    out = build_atomically(Path(cfg.workdir), "triplets", settings, build, overwrite=cfg.overwrite)
    link = Path(cfg.workdir) / f"triplets_{VIEWS_AS_EPISODES}"
    if cfg.triplets.views_as_episodes and not link.exists():
        # A relative link into the completed output: `lerobot-train --dataset.root=DIR/triplets_views_as_episodes`.
        link.symlink_to(Path("triplets") / VIEWS_AS_EPISODES, target_is_directory=True)
    return out


def _marker_time(root: Path) -> float | None:
    """When an upstream stage output was completed: a re-made input invalidates what was built from it."""
    from train.atomic import read_marker

    record = read_marker(root)
    return record.get("finished") if record else None


STAGES: dict[str, Callable[[Config], StageOutput]] = {
    "collect": run_collect,
    "segment": run_segment,
    "triplets": run_triplets,
}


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

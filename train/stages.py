"""Stage name -> run function. Each run function takes the typed `Config` and returns its output folder.

No Hydra in here: `train/__main__.py` composes the config and calls `run(cfg)`; tests and notebooks can
call the same functions with a `Config()` they build themselves.
"""

from __future__ import annotations

import dataclasses
import json
import shutil
import time
from collections.abc import Callable
from pathlib import Path

from data.collect.demonstrations import CollectConfig, validate_collect
from data.errors import ConfigError
from data.sim.config import validate_env
from train.atomic import StageOutput, StageOutputError, build_atomically
from train.config import PIPELINE, Config, Stage, data_root, evaluate_root
from train.fit_stage import check_fit_settings, run_fit


def debug_collect(cfg: CollectConfig) -> CollectConfig:
    """`debug=true`: two episodes simulated in the main process, so collect finishes in seconds."""
    return dataclasses.replace(cfg, episodes=min(cfg.episodes, 2), workers=0)


def check_collect(collect_cfg: CollectConfig, env_cfg) -> None:
    """collect.* and env.* against the world they collect in, before any work."""
    validate_collect(collect_cfg)
    if collect_cfg.world == "aloha":
        from data.aloha.limits import validate_aloha_collect, validate_aloha_env

        validate_aloha_collect(collect_cfg)
        validate_aloha_env(env_cfg)
    else:
        validate_env(env_cfg)


def collect_settings(cfg: Config) -> dict:
    """Everything that changes collect's dataset; `workers` does not (episodes are seeded by index). `world` is
    recorded only when it is not the tabletop, which every output made before the setting existed is, `retry`
    with `miss_cm` only when there are misses, and `lookalikes` only when there are look-alike layouts."""
    collect_cfg = debug_collect(cfg.collect) if cfg.debug else cfg.collect
    ignored = ("workers",) if collect_cfg.world != "tabletop" else ("workers", "world")
    if not collect_cfg.retry:  # recorded misses: only where there are any, like `world`
        ignored = (*ignored, "retry", "miss_cm")
    if not collect_cfg.lookalikes:  # look-alike layouts alike
        ignored = (*ignored, "lookalikes")
    return {
        "seed": cfg.seed,
        "env": dataclasses.asdict(cfg.env),
        "collect": {k: v for k, v in dataclasses.asdict(collect_cfg).items() if k not in ignored},
    }


def run_collect(cfg: Config) -> StageOutput:
    from data.collect.demonstrations import collect_demonstrations
    from data.sim.gl import ensure_gl

    collect_cfg = debug_collect(cfg.collect) if cfg.debug else cfg.collect
    check_collect(collect_cfg, cfg.env)
    aloha = collect_cfg.world == "aloha"
    if aloha:
        from data.aloha import require_aloha

        require_aloha()
    ensure_gl()

    def build(tmp: Path) -> dict:
        if aloha:
            from data.aloha.record import record_transfer_cube

            return record_transfer_cube(tmp, collect_cfg, cfg.env, seed=cfg.seed).as_dict()
        return collect_demonstrations(tmp, collect_cfg, cfg.env, seed=cfg.seed).as_dict()

    return build_atomically(data_root(cfg), "collect", collect_settings(cfg), build, overwrite=cfg.overwrite)


def _segment_source(cfg: Config) -> tuple[Path, str]:
    """The dataset `segment` reads: `source=` if given, else the completed `DIR/collect`."""
    from train.atomic import is_complete

    if cfg.source:
        root = Path(cfg.source).expanduser().resolve()
        if not (root / "meta" / "info.json").is_file():
            raise ConfigError(f"source={cfg.source} is not a LeRobotDataset (no meta/info.json)")
        return root, f"local/{root.name}"
    root = data_root(cfg) / "collect"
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

    return build_atomically(data_root(cfg), "segment", settings, build, overwrite=cfg.overwrite)


def run_triplets(cfg: Config) -> StageOutput:
    from data.triplets.build import VIEWS_AS_EPISODES, build_triplets, validate_triplets
    from train.atomic import is_complete

    validate_triplets(cfg.triplets)
    segment_root = data_root(cfg) / "segment"
    if not is_complete(segment_root):
        raise ConfigError(f"stage=triplets needs a completed {segment_root} (run stage=segment first)")
    settings = {
        "seed": cfg.seed,
        "debug": cfg.debug,
        "segment_marker": _marker_time(segment_root),
        # `write` only says whether stage=all builds this; it does not change what is built.
        "triplets": {k: v for k, v in dataclasses.asdict(cfg.triplets).items() if k != "write"},
    }

    def build(tmp: Path) -> dict:
        return build_triplets(tmp, cfg.triplets, segment_root, seed=cfg.seed, debug=cfg.debug)

    out = build_atomically(data_root(cfg), "triplets", settings, build, overwrite=cfg.overwrite)
    link = data_root(cfg) / f"triplets_{VIEWS_AS_EPISODES}"
    if cfg.triplets.views_as_episodes and not link.exists():
        # A relative link into the completed output: `lerobot-train --dataset.root=DIR/triplets_views_as_episodes`.
        link.symlink_to(Path("triplets") / VIEWS_AS_EPISODES, target_is_directory=True)
    return out


def run_export(cfg: Config) -> StageOutput:
    """DIR/fit's last checkpoint -> DIR/export (atomic) and a copy at checkpoints/<name>/."""
    from models.export import export_policy
    from train.atomic import read_marker
    from train.checkpoint import last_checkpoint

    if not cfg.name or "/" in cfg.name or cfg.name.startswith("."):
        raise ConfigError(f"name={cfg.name!r} must be a plain folder name (checkpoints/<name>)")
    run_dir = Path(cfg.workdir) / "fit"
    checkpoint = last_checkpoint(run_dir)
    if checkpoint is None:
        raise ConfigError(f"stage=export needs a checkpoint in {run_dir / 'checkpoints'} (run stage=fit first)")
    fit_record = read_marker(run_dir) or {}
    settings = {
        "checkpoint": str(checkpoint.resolve()),
        "fit_marker": _marker_time(run_dir),
        "export": dataclasses.asdict(cfg.export),
    }

    def build(tmp: Path) -> dict:
        summary = fit_record.get("summary", {})
        card = {
            "name": cfg.name,
            "dataset": fit_record.get("settings", {}).get("dataset"),
            "fit": fit_record.get("settings", {}).get("fit", {}),
            "final": summary.get("final", {}),
            "train_episodes": len(summary.get("train_episodes", [])) or "?",
            "val_episodes": len(summary.get("val_episodes", [])) if summary else "?",
        }
        export_policy(checkpoint, tmp, card, use_ema=cfg.export.use_ema)
        return {"checkpoint": str(checkpoint), "name": cfg.name}

    out = build_atomically(Path(cfg.workdir), "export", settings, build, overwrite=cfg.overwrite)
    _publish(out.path, Path(cfg.export.checkpoints_dir) / cfg.name, cfg.overwrite)
    return out


def _publish(export_dir: Path, target: Path, overwrite: bool) -> None:
    """Copy the export to checkpoints/<name>/ (temp copy + rename); an existing different one needs overwrite."""
    from train.atomic import MARKER

    if target.exists():
        same = (target / "config.json").is_file() and (
            (target / "config.json").read_text() == (export_dir / "config.json").read_text()
        )
        if same and not overwrite:
            print(f"[export] {target} is up to date")
            return
        if not overwrite:
            raise StageOutputError(f"{target} holds another export; pass overwrite=true or choose another name=")
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.parent / f".{target.name}.tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    shutil.copytree(export_dir, tmp, ignore=shutil.ignore_patterns(MARKER))
    if target.exists():
        shutil.rmtree(target)
    tmp.rename(target)
    print(f"[export] {target} (load with InferencePolicy.from_pretrained('{target}'))")


def _marker_time(root: Path) -> float | None:
    """When an upstream stage output was completed: a re-made input invalidates what was built from it."""
    from train.atomic import read_marker

    record = read_marker(root)
    return record.get("finished") if record else None


def resolve_checkpoint(cfg: Config) -> Path:
    """`checkpoint=` if given, else the pipeline's completed DIR/export."""
    from train.atomic import is_complete

    if cfg.checkpoint:
        path = Path(cfg.checkpoint).expanduser()
        if not (path / "config.json").is_file():
            raise ConfigError(f"checkpoint={cfg.checkpoint} is not an export folder (no config.json)")
        return path.resolve()
    export = Path(cfg.workdir) / "export"
    if not is_complete(export):
        raise ConfigError(f"stage=evaluate needs checkpoint=PATH or a completed {export} (run stage=export first)")
    return export.resolve()


def run_evaluate(cfg: Config) -> StageOutput:
    """`stage=evaluate`: evaluation.run.evaluate_policy into DIR/evaluate (or `evaluate_dir`), built atomically and
    reused when nothing changed; records the results cell if `results.table` is set; prints the metrics path as
    its last line."""
    from evaluation.config import METRICS, debug_eval, validate_eval
    from evaluation.run import evaluate_policy
    from models.export import CONFIG

    eval_cfg = debug_eval(cfg.eval) if cfg.debug else cfg.eval
    validate_env(cfg.env)
    validate_eval(eval_cfg)
    checkpoint = resolve_checkpoint(cfg)
    export_meta = json.loads((checkpoint / CONFIG).read_text())
    try:
        from models.inference import check_execution_fits

        check_execution_fits(eval_cfg.execution, export_meta, "eval.execution")
    except ValueError as err:
        raise ConfigError(str(err)) from None
    settings = {
        "seed": cfg.seed,
        "checkpoint": str(checkpoint),
        # The export's config.json and weights' time: a re-export invalidates the metrics.
        "checkpoint_config": export_meta,
        "checkpoint_mtime": (checkpoint / "model.safetensors").stat().st_mtime,
        "env": dataclasses.asdict(cfg.env),
        # Episodes are seeded by index: the worker count does not change the results.
        "eval": {k: v for k, v in dataclasses.asdict(eval_cfg).items() if k != "workers"},
    }

    def build(tmp: Path) -> dict:
        path = evaluate_policy(checkpoint, eval_cfg, cfg.env, tmp, seed=cfg.seed)
        metrics = json.loads(path.read_text())
        return {
            g: {"success_rate": m["success_rate"], "success_ci95": m["success_ci95"]}
            for g, m in metrics["presets"].items()
        }

    target = evaluate_root(cfg)
    out = build_atomically(target.parent, target.name, settings, build, overwrite=cfg.overwrite)
    if cfg.results.table:
        from evaluation.results import record_cell
        from train.atomic import read_marker

        # The fit that made the checkpoint: an export lives in DIR/export beside DIR/fit.
        fit_dir = checkpoint.parent / "fit"
        fit_record = read_marker(fit_dir) if fit_dir.is_dir() else None
        record_cell(dataclasses.replace(cfg.results, debug=cfg.debug), out.path / METRICS, fit_record)
    print(out.path / METRICS, flush=True)
    return out


STAGES: dict[str, Callable[[Config], StageOutput]] = {
    "collect": run_collect,
    "segment": run_segment,
    "triplets": run_triplets,
    "fit": run_fit,
    "export": run_export,
    "evaluate": run_evaluate,
}


def run_stage(name: str, cfg: Config) -> StageOutput:
    return STAGES[name](cfg)


def run(cfg: Config) -> list[StageOutput]:
    """Run `cfg.stage`, or with `stage=all` every stage of the pipeline in order."""
    from evaluation.results import validate_results

    validate_results(cfg.results)
    stage = cfg.stage.value if isinstance(cfg.stage, Stage) else str(cfg.stage)
    if stage != "all":
        return [run_stage(stage, cfg)]
    started = time.time()
    check_all_settings(cfg)  # before collecting: a bad later setting would otherwise surface minutes later
    # The views dataset only where asked for: fit derives the views from DIR/segment in memory (TripletsConfig.write).
    names = [n for n in PIPELINE if n != "triplets" or cfg.triplets.write]
    outputs = [run_stage(name, cfg) for name in names]
    _print_where_things_are(cfg)
    print(summary_line(evaluate_root(cfg) / "metrics.json", time.time() - started), flush=True)
    return outputs


def check_all_settings(cfg: Config) -> None:
    """stage=all: every stage's settings, before the first stage starts (each stage checks its own again)."""
    from data.segment.config import validate_segment
    from data.triplets.build import validate_triplets
    from evaluation.config import debug_eval, validate_eval

    validate_env(cfg.env)
    validate_collect(debug_collect(cfg.collect) if cfg.debug else cfg.collect)
    validate_segment(cfg.segment)
    if cfg.triplets.write:
        try:
            validate_triplets(cfg.triplets)
        except ConfigError:
            raise
        except ValueError as err:  # its helpers' messages name the triplets.* setting
            raise ConfigError(str(err)) from None
    check_fit_settings(cfg)
    validate_eval(debug_eval(cfg.eval) if cfg.debug else cfg.eval)


def summary_line(metrics_path: Path, seconds: float) -> str:
    """The main job's last line: the policy's success on every preset evaluated (`clean` first) with its Wilson
    interval, and the wall time of the stages on this machine."""
    from evaluation.results import machine_description

    metrics = json.loads(Path(metrics_path).read_text())
    presets = metrics["presets"]
    names = sorted(presets, key=lambda name: name != "clean")  # clean first, the rest in evaluation order
    task = (metrics.get("env") or {}).get("task") or "the task"
    parts = []
    for i, name in enumerate(names):
        m = presets[name]
        lo, hi = m["success_ci95"]
        wilson = "95 % Wilson " if i == 0 else ""
        parts.append(f"{name}: {m['successes']}/{m['episodes']} = {m['success_rate']:.2f} [{wilson}{lo:.2f}-{hi:.2f}]")
    return f"[all] {task} success on {', '.join(parts)}; stages took {seconds / 60:.1f} min on {machine_description()}"


def _print_where_things_are(cfg: Config) -> None:
    """After `stage=all`: the checkpoint, the metrics and the pictures a user wants to open next."""
    workdir = Path(cfg.workdir)
    things = {
        "checkpoint": Path(cfg.export.checkpoints_dir) / cfg.name,
        "metrics": evaluate_root(cfg) / "metrics.json",
        "collect contact sheet": data_root(cfg) / "collect" / "contact_sheet.png",
        "triplet preview": data_root(cfg) / "triplets" / "preview.png",
        "loss curves": workdir / "fit" / "loss_curves.png",
        "trajectory plot": evaluate_root(cfg) / "trajectory_naive_vs_align.png",
        "videos": evaluate_root(cfg) / "videos",
    }
    print("[all] done:")
    for what, path in things.items():
        if path.exists():
            print(f"  {what:22s} {path}")

"""Stage name -> run function. Each run function takes the typed `Config` and returns its output folder.

No Hydra in here: `train/__main__.py` composes the config and calls `run(cfg)`; tests and notebooks can
call the same functions with a `Config()` they build themselves.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import os
import shutil
import time
from collections.abc import Callable
from pathlib import Path

from train.atomic import StageOutput, StageOutputError, build_atomically
from train.config import (
    PIPELINE,
    CollectConfig,
    Config,
    ConfigError,
    Stage,
    data_root,
    evaluate_root,
    validate_collect,
    validate_env,
)
from train.evaluation import run_evaluate
from train.loop import FitConfig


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

    return build_atomically(data_root(cfg), "collect", settings, build, overwrite=cfg.overwrite)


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
    from data.triplets import VIEWS_AS_EPISODES, build_triplets, validate_triplets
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


# `debug=true`: policies this small train a few steps in seconds on 2 cores. Nested dicts are merged key by key.
DEBUG_POLICY = {
    "act": {
        "dim_model": 64,
        "n_heads": 4,
        "dim_feedforward": 128,
        "n_encoder_layers": 1,
        "n_vae_encoder_layers": 1,
        "n_decoder_layers": 1,
    },
    "pi": {
        "expert": {"dim": 64, "n_layers": 1, "n_heads": 4, "dim_feedforward": 128},
        "language": {"max_length": 16},
        "flow": {"num_steps": 3},
    },
}


def _merged(base: dict, change: dict) -> dict:
    out = dict(base)
    for key, value in change.items():
        out[key] = _merged(dict(out[key]), value) if isinstance(value, dict) and key in out else value
    return out


def _fit_dataset(cfg: Config) -> tuple[Path, str, Path | None]:
    """(dataset root, repo id, segment output or None) of the fit: fit.dataset if given; else DIR/triplets when
    complete (a views dataset on disk); else DIR/segment when complete (its source dataset, with the views and
    localisation targets derived in memory from its sub-tasks and masks); else DIR/collect."""
    from data.segment.layout import read_source
    from train.atomic import is_complete

    if cfg.fit.dataset:
        root = Path(cfg.fit.dataset).expanduser().resolve()
        if not (root / "meta" / "info.json").is_file():
            raise ConfigError(f"fit.dataset={cfg.fit.dataset} is not a LeRobotDataset (no meta/info.json)")
        return root, cfg.fit.repo_id, None
    triplets, segment, collect = (data_root(cfg) / name for name in ("triplets", "segment", "collect"))
    if is_complete(triplets):
        return triplets.resolve(), cfg.triplets.repo_id, None
    if is_complete(segment):
        source = read_source(segment)
        return Path(source["root"]).resolve(), source.get("repo_id", cfg.collect.repo_id), segment.resolve()
    if is_complete(collect):
        return collect.resolve(), cfg.collect.repo_id, None
    raise ConfigError(
        f"stage=fit needs fit.dataset=PATH or a completed {data_root(cfg) / 'segment'}, triplets or collect"
    )


def fit_settings(cfg: Config) -> tuple[FitConfig, dict]:
    """The fit and policy settings a run uses, after `debug=true` shrinks them."""
    fit_cfg, policy = cfg.fit, dict(cfg.policy)
    if cfg.debug:
        fit_cfg = dataclasses.replace(
            fit_cfg,
            steps=min(fit_cfg.steps, 6),
            batch_size=min(fit_cfg.batch_size, 4),
            save_every=3,
            val_every=3,
            log_every=1,
            warmup_steps=1,
            processes=1,
        )
        policy = _merged(policy, DEBUG_POLICY.get(policy.get("name"), {}))
        policy["chunk_size"] = min(int(policy.get("chunk_size", 10)), 10)
        policy["n_action_steps"] = min(int(policy.get("n_action_steps", 10)), policy["chunk_size"])
    return fit_cfg, policy


def check_fit_settings(cfg: Config) -> None:
    """Everything of `stage=fit`'s settings that can be checked without its data, so that `stage=all` stops with
    one line before it collects anything: fit.*, fit.data.* and the policy's own fields."""
    import dataclasses as dc

    from data.sample_views import check_shift_pad
    from data.training_set import validate_training_set
    from models.policy import POLICIES, available_policies
    from train.loop import validate_fit

    fit_cfg, policy = fit_settings(cfg)
    name = policy.pop("name", None)
    if name not in available_policies():
        raise ConfigError(f"policy.name={name!r} is not a policy; allowed: {', '.join(available_policies())}")
    # The fields fit takes from the dataset get stand-ins; everything else is checked by the config class.
    stand_in = {"cameras": ["camera"], "state_dim": 1, "action_dim": 1, "image_size": [96, 128]}
    known = {f.name for f in dc.fields(POLICIES[name].config_class)}
    unknown = sorted(set(policy) - known)
    try:
        validate_fit(fit_cfg)
        validate_training_set(fit_cfg.data)
        if not cfg.fit.dataset:  # the tabletop's frames, as collect will write them
            check_shift_pad(fit_cfg.data.shift_pad, (cfg.env.height, cfg.env.width), "fit.data.shift_pad")
        if unknown:
            raise ValueError(f"unknown keys {unknown}; known keys are {sorted(known)}")
        POLICIES[name].config_class(**{**policy, **{k: v for k, v in stand_in.items() if policy.get(k) in ([], 0)}})
    except ValueError as err:
        # fit.* messages name their setting; a policy config's name its field under `policy.`.
        raise ConfigError(f"policy: {err}" if "Config" in str(err) or unknown else str(err)) from None


def _check_localisation_data(policy: dict, dataset_root: Path, segments: Path | None) -> None:
    """A policy that learns (or reads) where the sub-task's objects are needs data that says so."""
    vision = policy.get("vision") or {}
    localization = policy.get("localization") or {}
    if vision.get("backbone") == "oracle" and segments is None:
        raise ConfigError(
            "policy.vision.backbone=oracle reads the true object positions: it needs stage=segment's output for the "
            f"fit dataset ({dataset_root}) and ground_truth.object_positions in it (the tabletop's collect writes both)"
        )
    if localization.get("enabled") and segments is None:
        raise ConfigError(
            f"policy.localization.enabled=true needs localisation targets, and the fit dataset {dataset_root} comes "
            "without stage=segment's output (its masks, and 3-D positions where the dataset has "
            "ground_truth.object_positions); run stage=segment first, or set policy.localization.enabled=false"
        )
    if vision.get("backbone") == "focus" and float(vision.get("position_teacher") or 0) > 0 and segments is None:
        raise ConfigError(
            f"policy.vision.position_teacher={vision['position_teacher']} needs the true object positions, and the fit "
            f"dataset {dataset_root} comes without stage=segment's output; run stage=segment first, or set "
            "policy.vision.position_teacher=0"
        )


def _check_shift_against_images(pad: int, dataset_root: Path) -> None:
    """fit.data.shift_pad against the dataset's smallest camera image (one line, before the data loads)."""
    from data.sample_views import check_shift_pad

    features = json.loads((dataset_root / "meta" / "info.json").read_text()).get("features", {})
    sizes = [f["shape"][:2] for f in features.values() if f.get("dtype") in ("video", "image")]
    if sizes:
        try:
            check_shift_pad(pad, (min(h for h, _ in sizes), min(w for _, w in sizes)), "fit.data.shift_pad")
        except ValueError as err:
            raise ConfigError(f"{err}; the images of {dataset_root} are {sizes[0][0]} x {sizes[0][1]}") from None


def run_fit(cfg: Config) -> StageOutput:
    """Train into DIR/fit. Not built by rename: a fit is long, so it resumes from its last checkpoint
    instead (and the completion marker is written when it ends)."""
    from train.atomic import MARKER, read_marker

    check_fit_settings(cfg)
    fit_cfg, policy = fit_settings(cfg)
    name = policy.pop("name", None)
    dataset_root, repo_id, segments = _fit_dataset(cfg)
    _check_localisation_data(policy, dataset_root, segments)
    _check_shift_against_images(fit_cfg.data.shift_pad, dataset_root)
    fit_cfg = dataclasses.replace(fit_cfg, repo_id=repo_id)
    run_dir = Path(cfg.workdir) / "fit"
    settings = {
        "seed": cfg.seed,
        "debug": cfg.debug,
        "dataset": str(dataset_root),
        "segments": str(segments) if segments else None,
        "policy": {"name": name, **policy},
        "fit": {
            k: v for k, v in dataclasses.asdict(fit_cfg).items() if k not in ("resume", "num_workers", "processes")
        },
    }
    settings = json.loads(json.dumps(settings, default=str))
    rank = int(os.environ.get("RANK", "0"))
    record = read_marker(run_dir) if run_dir.exists() else None
    if cfg.overwrite and run_dir.exists() and rank == 0:
        shutil.rmtree(run_dir)
        record = None
    elif record is not None:
        if record["settings"] == settings:
            print(f"[fit] reusing the completed run in {run_dir} (overwrite=true to train again)")
            return StageOutput(run_dir, reused=True, summary=record.get("summary", {}))
        raise StageOutputError(
            f"{run_dir} holds a completed fit with other settings; pass overwrite=true to replace it"
        )
    elif (
        run_dir.exists()
        and any(run_dir.iterdir())
        and not (run_dir / "checkpoints").exists()
        and not (run_dir / "settings.json").exists()
    ):
        raise StageOutputError(f"{run_dir} exists but is not a fit run; move it away or choose another workdir=")
    run_dir.mkdir(parents=True, exist_ok=True)
    if rank == 0:
        (run_dir / "settings.json").write_text(json.dumps(settings, indent=2))
    if fit_cfg.processes > 1:
        from train.local_processes import run_local_processes

        per_process = dataclasses.replace(fit_cfg, batch_size=fit_cfg.batch_size // fit_cfg.processes, processes=1)
        print(f"[fit] {fit_cfg.processes} data-parallel processes, batch {per_process.batch_size} each")
        job = functools.partial(_fit_job, cfg, per_process, name, policy, run_dir, dataset_root, segments)
        run_local_processes(fit_cfg.processes, job)
        summary = json.loads((run_dir / "summary.json").read_text())  # rank 0 wrote it
    else:
        summary = _fit_job(cfg, fit_cfg, name, policy, run_dir, dataset_root, segments)
    if rank == 0:
        (run_dir / MARKER).write_text(
            json.dumps({"stage": "fit", "settings": settings, "summary": summary}, indent=2, default=str)
        )
    return StageOutput(run_dir, reused=False, summary=summary)


def _fit_job(
    cfg: Config, fit_cfg: FitConfig, name: str, policy: dict, run_dir: Path, dataset_root: Path, segments: Path | None
) -> dict:
    """One process's fit (module level, so that `fit.processes` can hand it to spawned processes)."""
    from train.loop import fit

    rollouts = _progress_rollouts(cfg, run_dir) if fit_cfg.rollout_every else None
    return fit(fit_cfg, name, policy, run_dir, dataset_root, seed=cfg.seed, segments=segments, rollouts=rollouts)


def _progress_rollouts(cfg: Config, run_dir: Path):
    """fit's closed-loop progress check: export a checkpoint to run_dir/rollouts/<step>/policy and roll it out
    on `fit.rollout_episodes` clean episodes with the evaluation settings (one process, no videos); the
    success rate and its Wilson interval go to the fit log, and a line to run_dir/rollouts.jsonl."""
    from models.export import export_policy
    from train.evaluation import evaluate_policy

    eval_cfg = dataclasses.replace(
        cfg.eval, episodes=cfg.fit.rollout_episodes, presets=["clean"], workers=1, videos=0, trajectory_steps=0
    )

    def rollouts(step: int, checkpoint: Path) -> dict[str, float]:
        out = run_dir / "rollouts" / str(step)
        if out.exists():
            shutil.rmtree(out)
        # The same weights stage=export will publish (the EMA's when export.use_ema is on).
        export_policy(checkpoint, out / "policy", {"name": f"fit step {step}"}, use_ema=cfg.export.use_ema)
        started = time.time()
        metrics = json.loads(evaluate_policy(out / "policy", eval_cfg, cfg.env, out, seed=cfg.seed).read_text())
        clean = metrics["presets"]["clean"]
        line = {
            "step": step,
            "successes": clean["successes"],
            "episodes": clean["episodes"],
            "success_ci95": clean["success_ci95"],
            "seconds": round(time.time() - started, 1),
        }
        with open(run_dir / "rollouts.jsonl", "a") as f:
            f.write(json.dumps(line) + "\n")
        shutil.rmtree(out / "policy")  # the weights are in the fit checkpoint already
        return {"rollout_success": clean["success_rate"], "rollout_ci_low": clean["success_ci95"][0]}

    return rollouts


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
    from train.results import validate_results

    validate_results(cfg.results)
    stage = cfg.stage.value if isinstance(cfg.stage, Stage) else str(cfg.stage)
    if stage != "all":
        return [run_stage(stage, cfg)]
    started = time.time()
    check_fit_settings(cfg)  # before collecting: a bad fit setting would otherwise surface minutes later
    # The views dataset only where asked for: fit derives the views from DIR/segment in memory (TripletsConfig.write).
    names = [n for n in PIPELINE if n != "triplets" or cfg.triplets.write]
    outputs = [run_stage(name, cfg) for name in names]
    _print_where_things_are(cfg)
    print(summary_line(evaluate_root(cfg) / "metrics.json", time.time() - started), flush=True)
    return outputs


def summary_line(metrics_path: Path, seconds: float) -> str:
    """The main job's last line: the policy's success on `clean` (or the first preset evaluated) with its Wilson
    interval, and the wall time of the stages on this machine."""
    from train.results import machine_description

    metrics = json.loads(Path(metrics_path).read_text())
    presets = metrics["presets"]
    name = "clean" if "clean" in presets else next(iter(presets))
    m = presets[name]
    lo, hi = m["success_ci95"]
    task = (metrics.get("env") or {}).get("task") or "the task"
    return (
        f"[all] {task} success on {name}: {m['successes']}/{m['episodes']} = {m['success_rate']:.2f} "
        f"[95 % Wilson {lo:.2f}-{hi:.2f}]; stages took {seconds / 60:.1f} min on {machine_description()}"
    )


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

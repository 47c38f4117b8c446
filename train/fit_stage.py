"""`stage=fit`: the fit's settings and their checks against the dataset (before any work), then the training loop
(train/loop.py) in this process or in `fit.processes` local data-parallel ones, with closed-loop progress rollouts.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import os
import shutil
import time
from pathlib import Path

from data.errors import ConfigError
from models.tiny import TINY_POLICIES, with_tiny_sizes
from train.atomic import StageOutput, StageOutputError, stage_lock
from train.config import Config, data_root
from train.fit_config import FitConfig

NOT_RUN_SETTINGS = ("resume", "num_workers", "processes", "adapt_levers")  # they do not change what is trained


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
        # The segment output it was built from gives its sub-tasks' objects and masks (localisation targets).
        from data.triplets.index import read_index

        index = read_index(triplets)
        built_from = index[0] if index and is_complete(index[0]) else None
        return triplets.resolve(), cfg.triplets.repo_id, built_from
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
        # The tests' tiny sizes (models/tiny.py), so a debug run trains in seconds; a policy without them keeps its own.
        if policy.get("name") in TINY_POLICIES:
            policy = with_tiny_sizes(policy)
    return fit_cfg, policy


def check_fit_settings(cfg: Config) -> None:
    """Everything of `stage=fit`'s settings that can be checked without its data, so that `stage=all` stops with
    one line before it collects anything: fit.*, fit.data.* and the policy's own fields."""
    import dataclasses as dc

    from data.training.config import validate_training_set
    from data.training.sample_views import check_shift_pad
    from models.policy import POLICIES, available_policies
    from train.fit_config import validate_fit

    fit_cfg, policy = fit_settings(cfg)
    name = policy.pop("name", None)
    if name not in available_policies():
        raise ConfigError(f"policy.name={name!r} is not a policy; allowed: {', '.join(available_policies())}")
    if cfg.fit.dataset and fit_cfg.adapt_levers:
        # Check what run_fit will train on that dataset (the levers off where it cannot feed them; train/levers.py),
        # not the tabletop's camera names against a dataset whose cameras are not known yet. Only fit.dataset exists
        # before stage=all's work; the pipeline's own outputs are checked in run_fit.
        from train.levers import levers_for_the_data

        dataset_root, _, segments = _fit_dataset(cfg)
        fit_cfg, policy = levers_for_the_data(fit_cfg, policy, name, dataset_root, segments, say=False)
    # The fields fit takes from the dataset get stand-ins; everything else is checked by the config class. The
    # cameras are the tabletop's where collect will write them; another dataset's are known only once it is open,
    # so a per-camera setting (vision.peak_window as a list) gets as many stand-ins and is checked then.
    windows = (policy.get("vision") or {}).get("peak_window")
    cameras = [f"camera{i}" for i in range(len(windows) if isinstance(windows, list) and windows else 1)]
    # The state's size is the dataset's too: a stand-in that holds vision.end_effector_dims, checked again then.
    ee_dims = (policy.get("vision") or {}).get("end_effector_dims")
    ee_dims = [d for d in ee_dims if isinstance(d, int)] if isinstance(ee_dims, list) else []
    stand_in = {
        "cameras": list(cfg.env.cameras) if not cfg.fit.dataset else cameras,
        "state_dim": 1 + max([0, *ee_dims]),
        "action_dim": 1,
        "image_size": [96, 128],
    }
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
    _check_referral_policy(fit_cfg.data.referral, name, policy)


def _check_referral_policy(referral: float, name: str, policy: dict) -> None:
    """fit.data.referral trains the focus backbone's heat maps through the policy's instruction: a policy that has no
    such backbone, or does not train its localisation, would load the referrals and ignore them."""
    if not referral:
        return
    vision, localization = policy.get("vision") or {}, policy.get("localization") or {}
    backbone, on = vision.get("backbone", "focus"), bool(localization.get("enabled", False))
    if name != "act" or backbone != "focus" or not on:
        raise ConfigError(
            f"fit.data.referral={referral} trains an ACT focus backbone's heat maps (policy.name=act, "
            f"policy.vision.backbone=focus, policy.localization.enabled=true); this policy is {name!r} with "
            f"backbone {backbone!r}, localisation {'on' if on else 'off'}"
        )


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


def _adapt_to_the_data(policy: dict, dataset_root: Path) -> dict:
    """The defaults that depend on what the dataset holds, decided before any work and said in one line each. A
    dataset recorded on a robot has no true object positions: the focus backbone then learns where the objects are
    from the masks alone (no position teacher; the position head has no targets and is skipped)."""
    from data.keys import GT_OBJECT_POSITIONS

    features = json.loads((dataset_root / "meta" / "info.json").read_text()).get("features", {})
    vision = dict(policy.get("vision") or {})
    teacher = float(vision.get("position_teacher") or 0)
    if vision.get("backbone") == "focus" and teacher > 0 and GT_OBJECT_POSITIONS not in features:
        print(
            f"[fit] {dataset_root} has no {GT_OBJECT_POSITIONS}: localisation from the masks alone "
            f"(policy.vision.position_teacher {teacher} -> 0)",
            flush=True,
        )
        policy = {**policy, "vision": {**vision, "position_teacher": 0.0}}
    return policy


def _check_shift_against_images(pad: int, dataset_root: Path) -> None:
    """fit.data.shift_pad against the dataset's smallest camera image (one line, before the data loads)."""
    from data.training.sample_views import check_shift_pad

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
    check_fit_settings(cfg)
    fit_cfg, policy = fit_settings(cfg)
    name = policy.pop("name", None)
    dataset_root, repo_id, segments = _fit_dataset(cfg)
    from train.levers import levers_for_the_data

    fit_cfg, policy = levers_for_the_data(fit_cfg, policy, name, dataset_root, segments)
    policy = _adapt_to_the_data(policy, dataset_root)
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
        # adapt_levers only says how the settings above were reached (train/levers.py): not a setting of the run
        "fit": {k: v for k, v in dataclasses.asdict(fit_cfg).items() if k not in NOT_RUN_SETTINGS},
    }
    settings = json.loads(json.dumps(settings, default=str))
    rank = int(os.environ.get("RANK", "0"))
    if rank != 0:  # torchrun's other ranks: rank 0 holds the folder for all of them
        return _train_or_reuse(cfg, fit_cfg, name, policy, run_dir, dataset_root, segments, settings, rank)
    # One fit per folder: a second run would train from scratch into the same checkpoints and log. The lock is the
    # kernel's, so a killed run's lock file does not block its resume.
    with stage_lock(Path(cfg.workdir), "fit"):
        return _train_or_reuse(cfg, fit_cfg, name, policy, run_dir, dataset_root, segments, settings, rank)


def _train_or_reuse(
    cfg: Config,
    fit_cfg: FitConfig,
    name: str,
    policy: dict,
    run_dir: Path,
    dataset_root: Path,
    segments: Path | None,
    settings: dict,
    rank: int,
) -> StageOutput:
    """run_fit's work once the folder is ours: reuse a completed run with the same settings, refuse one with other
    settings, else train (resuming from the last checkpoint) and mark the run complete."""
    from train.atomic import MARKER, read_marker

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
    on `fit.rollout_episodes` episodes of each of `fit.rollout_presets` with the evaluation settings (one process, no
    videos); the success rates go to the fit log, and a line per preset to run_dir/rollouts.jsonl."""
    from evaluation.run import evaluate_policy
    from models.export import export_policy

    eval_cfg = dataclasses.replace(
        cfg.eval,
        episodes=cfg.fit.rollout_episodes,
        presets=list(cfg.fit.rollout_presets),
        workers=1,
        videos=0,
        trajectory_steps=0,
        localisation=False,
    )

    def rollouts(step: int, checkpoint: Path) -> dict[str, float]:
        out = run_dir / "rollouts" / str(step)
        if out.exists():
            shutil.rmtree(out)
        # The same weights stage=export will publish (the EMA's when export.use_ema is on).
        export_policy(checkpoint, out / "policy", {"name": f"fit step {step}"}, use_ema=cfg.export.use_ema)
        started = time.time()
        metrics = json.loads(evaluate_policy(out / "policy", eval_cfg, cfg.env, out, seed=cfg.seed).read_text())
        seconds = round(time.time() - started, 1)
        logged: dict[str, float] = {}
        with open(run_dir / "rollouts.jsonl", "a") as f:
            for preset, m in metrics["presets"].items():
                line = {
                    "step": step,
                    "preset": preset,
                    "successes": m["successes"],
                    "episodes": m["episodes"],
                    "success_ci95": m["success_ci95"],
                    "seconds": seconds,
                }
                f.write(json.dumps(line) + "\n")
                # clean keeps its old names in the log; other presets get theirs as a suffix
                suffix = "" if preset == "clean" else f"_{preset}"
                logged[f"rollout_success{suffix}"] = m["success_rate"]
                logged[f"rollout_ci_low{suffix}"] = m["success_ci95"][0]
        shutil.rmtree(out / "policy")  # the weights are in the fit checkpoint already
        return logged

    return rollouts

"""Roll an exported policy out under every visual-shift preset and measure it.

    evaluate_policy(checkpoint, EvalConfig(), EnvConfig(), out_dir) -> out_dir/metrics.json

Output folder:
    metrics.json                     per preset: success (95 % Wilson interval), per-sub-task success, steps and
                                     seconds to success, chunk-boundary jumps, jerk, latency; settings on top
    episodes.jsonl                   one line per episode (seed, success, steps, its own jump / jerk numbers)
    localisation.jsonl               eval.localisation only: one line per policy call (evaluation/localisation.py's
                                     record with its preset, episode, step t and the episode's success)
    rollouts/<preset>.npz            the per-step records every number is computed from (see `EpisodeResult`)
    videos/<preset>.mp4              the first `videos` episodes, top camera, sub-task instruction overlaid
    trajectory_naive_vs_align.png    end-effector path of one episode under naive and align execution,
                                     chunk boundaries marked

Seeds. Episode e of every preset resets the env with `episode_env_seed(seed, seed_offset + e)`, the same
function of (seed, index) that collect uses for its attempts (`SeedSequence([seed, attempt])`). Collect's attempt
indices stay below episodes x max_attempts_per_episode, far below `seed_offset` (10 000), so evaluation never
replays a training layout. All presets share the episode seeds: the env draws the layout and the appearance
from two independent streams of one seed, so episode e has the same objects and poses under every preset and the
presets are compared on paired layouts.

Rollouts run in `workers` spawned processes (one MuJoCo renderer and one torch thread each), one task per
episode (evaluation/workers.py); `workers <= 1` runs them in this process.
"""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path
from typing import Any

from evaluation.config import LOCALISATION_LOG, METRICS, TRAJECTORY_PNG, EvalConfig, validate_eval
from evaluation.envs import episode_env_seed
from evaluation.episode import EpisodeResult
from evaluation.media import overlay_text, plot_trajectories, write_video
from evaluation.metrics import UNITS, episode_summary, preset_metrics, smoothness
from evaluation.rollout import save_rollouts
from evaluation.workers import close_worker_envs, init_worker, load_policy, run_task


def evaluate_policy(checkpoint: Path, cfg: EvalConfig, env_cfg, out_dir: Path, seed: int = 0) -> Path:
    """Roll the export folder `checkpoint` out for `cfg.episodes` episodes per preset into `out_dir` (created);
    returns out_dir/metrics.json. See the module docstring for the files and the seeds."""
    import multiprocessing as mp

    from evaluation.lerobot_policy import is_lerobot_folder, lerobot_record
    from models.export import check_export_folder

    validate_eval(cfg)
    checkpoint, out_dir = Path(checkpoint).resolve(), Path(out_dir)
    lerobot = is_lerobot_folder(checkpoint)
    record = lerobot_record(checkpoint) if lerobot else check_export_folder(checkpoint)
    if lerobot:  # the naive-vs-align plot re-runs our execution modes, which a LeRobot policy does not have
        cfg = dataclasses.replace(cfg, trajectory_steps=0)
    policy_config = record["config"]
    out_dir.mkdir(parents=True, exist_ok=True)
    started = time.time()
    groups = [cfg.env_id] if cfg.env_id else list(cfg.presets)
    seeds = [episode_env_seed(seed, cfg.seed_offset + e) for e in range(cfg.episodes)]
    tasks: list[tuple] = []
    if cfg.trajectory_steps:
        # First, so that its two short rollouts overlap the episodes.
        first = cfg.env_id or ("clean" if "clean" in groups else groups[0])
        tasks.append(("trajectory", first, 0, seeds[0], False))
    tasks += [("episode", g, e, s, e < cfg.videos) for g in groups for e, s in enumerate(seeds)]

    init = (str(checkpoint), dataclasses.asdict(cfg), dataclasses.asdict(env_cfg))
    results: dict[str, list[EpisodeResult]] = {g: [] for g in groups}
    trajectory: dict[str, EpisodeResult] | None = None

    def collect(result: Any) -> None:
        nonlocal trajectory
        if isinstance(result, dict):
            trajectory = result
            return
        results[result.preset].append(result)
        outcome = f"success at step {result.steps_to_success}" if result.success else "no success"
        print(
            f"[evaluate] {result.preset} episode {result.episode + 1}/{cfg.episodes}: {outcome} ({result.steps} steps)",
            flush=True,
        )

    if cfg.workers <= 1:
        import torch

        # One thread here too: the forward passes alternate with OSMesa rendering, and with a second busy process
        # on the machine a 2-thread forward waits on a descheduled thread (measured 1.3 s vs 10-90 s per run).
        threads = torch.get_num_threads()
        init_worker(*init, single_thread=True)
        try:
            for task in tasks:
                collect(run_task(task))
        finally:
            close_worker_envs()
            torch.set_num_threads(threads)
    else:
        # Load it here first: a Pool whose initializer raises respawns the worker forever instead of failing,
        # so a bad setting (eval.policy_opts) or export would hang the stage rather than name the problem.
        load_policy(str(checkpoint), cfg, cfg.execution)  # raises here if it would in the workers; then dropped
        with mp.get_context("spawn").Pool(cfg.workers, initializer=init_worker, initargs=(*init, True)) as pool:
            for result in pool.imap_unordered(run_task, tasks):
                collect(result)
            # Let the workers exit on their own: the context manager terminates them, and a worker killed while it
            # holds a semaphore leaves it to the resource tracker, which warns ("leaked semaphore") after the
            # metrics path that stage=evaluate prints last. The CLI test of that last line passed with and without
            # these two calls on 2026-12-18 (1 preset, 1 episode, 2 workers), so the warning's trigger is not pinned.
            pool.close()
            pool.join()

    metrics: dict[str, Any] = {
        "format_version": 1,
        "checkpoint": str(checkpoint),
        "policy": record["policy"],
        "policy_config": {k: policy_config.get(k) for k in ("cameras", "image_size", "chunk_size", "n_action_steps")}
        | {
            "mask_head": bool((policy_config.get("mask") or {}).get("enabled")),
            "text_mode": (policy_config.get("text") or {}).get("mode"),
        },
        "eval": dataclasses.asdict(cfg),
        "env": {
            "env_id": cfg.env_id,
            "task": None if cfg.env_id else cfg.task,
            **dataclasses.asdict(env_cfg),
            "height_width_used": policy_config.get("image_size"),
        },
        "seed": seed,
        "seeding": f"env seed of episode e = SeedSequence([{seed}, {cfg.seed_offset} + e]).generate_state(1)[0], "
        "the same for every preset (paired layouts); collect uses indices below seed_offset",
        "units": UNITS,
        "presets": {},
    }
    episodes_log = []
    located_log = []  # eval.localisation: every policy call's record, with its episode's outcome
    codec = None
    for group in groups:
        runs = sorted(results[group], key=lambda r: r.episode)
        metrics["presets"][group] = preset_metrics(runs)
        episodes_log += [episode_summary(r) for r in runs]
        located_log += [
            {"preset": group, "episode": r.episode, "success": r.success, **x}
            for r in runs
            for x in r.localisation or []
        ]
        save_rollouts(runs, out_dir / "rollouts" / f"{group}.npz")
        frames = [overlay_text(*f) for r in runs if r.frames for f in r.frames]
        video = None
        if frames:
            video = Path("videos") / f"{group.replace('/', '_').replace(':', '_')}.mp4"
            codec = write_video(frames, out_dir / video, runs[0].fps)
            video = str(video)
        metrics["presets"][group]["video"] = video
    metrics["video_codec"] = codec
    # The plot draws the end effector's x, y, z: not for an env that declares none (joint-space arms).
    if trajectory is not None and all(r.ee is not None for r in trajectory.values()):
        plot_trajectories(trajectory, out_dir / TRAJECTORY_PNG)
        metrics["trajectory"] = {
            "plot": TRAJECTORY_PNG,
            "preset": next(iter(trajectory.values())).preset,
            "seed": next(iter(trajectory.values())).seed,
            **{mode: smoothness(r) for mode, r in trajectory.items()},
        }
    metrics["wall_s"] = time.time() - started
    with open(out_dir / "episodes.jsonl", "w") as handle:
        for line in episodes_log:
            handle.write(json.dumps(line) + "\n")
    if located_log:
        with open(out_dir / LOCALISATION_LOG, "w") as handle:
            for line in located_log:
                handle.write(json.dumps(line) + "\n")
    path = out_dir / METRICS
    path.write_text(json.dumps(metrics, indent=2))
    return path

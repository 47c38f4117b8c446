"""`stage=evaluate`: roll an exported policy out under every visual-shift preset and measure it.

    evaluate_policy(checkpoint, EvalConfig(), EnvConfig(), out_dir) -> out_dir/metrics.json

Output folder:
    metrics.json                     per preset: success (95 % Wilson interval), per-sub-task success, steps and
                                     seconds to success, chunk-boundary jumps, jerk, latency; settings on top
    episodes.jsonl                   one line per episode (seed, success, steps, its own jump / jerk numbers)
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
episode; `workers <= 1` runs them in this process. No module-level import of torch, MuJoCo or train.config
here: train/config.py imports `EvalConfig` from this file.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from data.keys import OBS_STATE, image_key

METRICS = "metrics.json"
TRAJECTORY_PNG = "trajectory_naive_vs_align.png"
# data.sim.limits.SHIFT_PRESETS, spelt out: importing data.sim imports MuJoCo and picks its GL backend, which
# train/config.py (importing this file) must not do. tests/train/test_evaluation.py checks that they agree.
ALL_PRESETS = ("clean", "distractors", "table", "lighting", "camera", "all")
EXECUTIONS = ("naive", "ensemble", "align", "shift")
SWITCHINGS = ("mask", "fixed")
# Preferred first: H.264 plays everywhere; MPEG-4 part 2 is the fallback every ffmpeg build can encode.
VIDEO_CODECS = ("libx264", "mpeg4")
VIDEO_SCALE = 3  # 128x96 renders are too small for readable text
UNITS = {
    "boundary_jump": "m: Euclidean norm of the change of the commanded end-effector target (action x, y, z) "
    "between consecutive control steps",
    "jerk.mean_squared": "m^2/s^6: mean over steps of |third finite difference of the measured end-effector "
    "position x fps^3|^2",
    "jerk.rms": "m/s^3: square root of jerk.mean_squared",
    "steps_to_success": "control steps until the env first reports success",
    "seconds_to_success": "s of simulated time: steps_to_success / env.fps",
    "latency_s": "s of wall time of one policy(obs) call (wrapper + forward when it re-plans)",
    "forward_latency_s": "s of wall time of predict_action_chunk, over the steps that ran it",
}


@dataclass
class EvalConfig:
    episodes: int = 8  # per preset (the main job; issue 7's tables use >= 50)
    presets: list[str] = field(default_factory=lambda: list(ALL_PRESETS))
    task: str = "pick_place"
    execution: str = "align"  # naive | ensemble | align | shift (InferencePolicy)
    offset: int = 2  # align / shift: resume at i* + offset (paper 002 Table 3)
    # align / shift: look for i* in the chunk's first `align_window` steps only (None = the whole chunk, paper 002's
    # rule). A grasp chunk descends, closes and lifts back to where it began; searched whole, its nearest point is
    # the end and execution skips the grasp (measured on one checkpoint, 30 clean episodes: whole chunk 16/30,
    # window 5 22/30, window 3 21/30, naive 22/30).
    align_window: int | None = 5
    switching: str = "mask"  # mask | fixed
    # Any other InferencePolicy keyword (completion_n, completion_threshold, steps_per_subtask,
    # max_steps_per_subtask, n_action_steps, ensemble_m, ...).
    policy_opts: dict[str, Any] = field(default_factory=dict)
    workers: int = 2  # rollout processes; <= 1 runs in this process
    videos: int = 1  # episodes per preset written to videos/<preset>.mp4
    max_steps: int | None = None  # per episode; None = the env's own budget
    # A gymnasium id (`gymnasium.make(env_id)`, "module:Env-v0" imports the module first) whose observations have
    # the dataset's keys, instead of the tabletop. `presets` are then ignored: one group named after the id.
    env_id: str | None = None
    seed_offset: int = 10_000  # see the module docstring
    trajectory_steps: int = 40  # length of the naive-vs-align rollout of the trajectory plot (0 = no plot)


def validate_eval(cfg: EvalConfig) -> None:
    from data.sim.limits import SHIFT_PRESETS, TASK_FAMILIES
    from train.config import ConfigError

    if cfg.episodes < 1:
        raise ConfigError(f"eval.episodes={cfg.episodes} must be at least 1")
    if cfg.env_id is None:
        bad = [p for p in cfg.presets if p not in SHIFT_PRESETS]
        if bad or not cfg.presets:
            raise ConfigError(
                f"eval.presets={list(cfg.presets)} is not valid; allowed: a non-empty list of "
                f"{', '.join(SHIFT_PRESETS)}"
            )
        if len(set(cfg.presets)) != len(cfg.presets):
            raise ConfigError(f"eval.presets={list(cfg.presets)} has duplicates")
        if cfg.task not in TASK_FAMILIES:
            raise ConfigError(f"eval.task='{cfg.task}' is not a task family; allowed: {', '.join(TASK_FAMILIES)}")
    if cfg.execution not in EXECUTIONS:
        raise ConfigError(f"eval.execution='{cfg.execution}' is not valid; allowed: {', '.join(EXECUTIONS)}")
    if cfg.switching not in SWITCHINGS:
        raise ConfigError(f"eval.switching='{cfg.switching}' is not valid; allowed: {', '.join(SWITCHINGS)}")
    for name in ("offset", "workers", "videos", "seed_offset", "trajectory_steps"):
        if getattr(cfg, name) < 0:
            raise ConfigError(f"eval.{name}={getattr(cfg, name)} must be >= 0")
    if cfg.max_steps is not None and cfg.max_steps < 1:
        raise ConfigError(f"eval.max_steps={cfg.max_steps} must be None or >= 1")
    if cfg.align_window is not None and cfg.align_window < 1:
        raise ConfigError(f"eval.align_window={cfg.align_window} must be None or >= 1")
    clash = {"execution", "offset", "align_window", "switching", "device"} & set(cfg.policy_opts)
    if clash:
        raise ConfigError(f"eval.policy_opts sets {sorted(clash)}; use eval.<name> instead")


# ---------------------------------------------------------------------------------------------------- metrics


def wilson_interval(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion: (centre ∓ half-width) with
    centre = (p̂ + z²/2n) / (1 + z²/n), half = z / (1 + z²/n) · sqrt(p̂(1 − p̂)/n + z²/4n²).
    Unlike p̂ ± z·sqrt(p̂(1 − p̂)/n) it stays inside [0, 1] and is not empty at 0/n or n/n."""
    if n < 1 or not 0 <= successes <= n:
        raise ValueError(f"wilson_interval needs n >= 1 and 0 <= successes <= n, got successes={successes}, n={n}")
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z / denom * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


def target_jumps(
    actions: np.ndarray, replanned: np.ndarray, dims: tuple[int, ...] = (0, 1, 2)
) -> tuple[np.ndarray, np.ndarray]:
    """Split ‖a_t − a_{t−1}‖ over the pose dims into chunk-boundary and within-chunk steps.

    actions: (T, D) executed actions (absolute end-effector targets); replanned: (T,) bool, True where the
    action at t comes from a chunk that started at t. Step t >= 1 is a boundary step when replanned[t].
    Returns (boundary (Nb,), within (Nw,)) float64 arrays of jumps in the actions' units (m).
    """
    actions = np.asarray(actions, dtype=np.float64)
    replanned = np.asarray(replanned, dtype=bool)
    if actions.ndim != 2 or replanned.shape != actions.shape[:1]:
        raise ValueError(f"actions must be (T, D) and replanned (T,), got {actions.shape} and {replanned.shape}")
    if len(actions) < 2:
        return np.zeros(0), np.zeros(0)
    jumps = np.linalg.norm(np.diff(actions[:, list(dims)], axis=0), axis=1)
    at_boundary = replanned[1:]
    return jumps[at_boundary], jumps[~at_boundary]


def squared_jerk(positions: np.ndarray, fps: float) -> np.ndarray:
    """(T − 3,) ‖Δ³x_t · fps³‖² of positions (T, P) sampled at `fps` Hz: squared jerk in (units/s³)², m²/s⁶ for
    metres. Empty for T < 4."""
    positions = np.asarray(positions, dtype=np.float64)
    if positions.ndim != 2:
        raise ValueError(f"positions must be (T, P), got {positions.shape}")
    if len(positions) < 4:
        return np.zeros(0)
    jerk = np.diff(positions, n=3, axis=0) * float(fps) ** 3
    return (jerk**2).sum(axis=1)


def _stats(values: np.ndarray) -> dict[str, float | int | None]:
    values = np.asarray(values, dtype=np.float64)
    if values.size == 0:
        return {"mean": None, "max": None, "n": 0}
    return {"mean": float(values.mean()), "max": float(values.max()), "n": int(values.size)}


def _latency(values: np.ndarray) -> dict[str, float | int | None]:
    values = np.asarray(values, dtype=np.float64)
    if values.size == 0:
        return {"mean": None, "p95": None, "max": None, "n": 0}
    return {
        "mean": float(values.mean()),
        "p95": float(np.percentile(values, 95)),
        "max": float(values.max()),
        "n": int(values.size),
    }


def smoothness(actions: np.ndarray, replanned: np.ndarray, ee: np.ndarray, fps: float) -> dict[str, Any]:
    """Boundary-jump and jerk summary of one rollout: actions (T, D), replanned (T,), ee (T + 1, 3) m."""
    boundary, within = target_jumps(actions, replanned)
    return _smoothness_summary(boundary, within, squared_jerk(ee, fps))


def _smoothness_summary(boundary: np.ndarray, within: np.ndarray, jerk_sq: np.ndarray) -> dict[str, Any]:
    b, w = _stats(boundary), _stats(within)
    ratio = b["mean"] / w["mean"] if b["mean"] is not None and w["mean"] else None
    jerk = float(jerk_sq.mean()) if jerk_sq.size else None
    return {
        "boundary_jump": {"boundary": b, "within": w, "boundary_over_within": ratio},
        "jerk": {"mean_squared": jerk, "rms": math.sqrt(jerk) if jerk is not None else None, "n": int(jerk_sq.size)},
    }


# ---------------------------------------------------------------------------------------------------- seeds, env


def episode_env_seed(seed: int, index: int) -> int:
    """The env seed of episode `index`: collect's rule (`data.collect.episode_seed`) on an index >= seed_offset."""
    return int(np.random.SeedSequence([seed, index]).generate_state(1)[0])


def make_eval_env(cfg: EvalConfig, env_cfg, preset: str, policy_config: dict[str, Any]):
    """The tabletop under `preset` with the policy's cameras and image size, or `gymnasium.make(cfg.env_id)`."""
    if cfg.env_id:
        import gymnasium

        kwargs = {"max_episode_steps": cfg.max_steps} if cfg.max_steps else {}
        return gymnasium.make(cfg.env_id, **kwargs)
    from data.sim import TabletopEnv

    height, width = policy_config.get("image_size") or (env_cfg.height, env_cfg.width)
    return TabletopEnv(
        task=cfg.task,
        n_distractors=env_cfg.n_distractors,
        shift=preset,
        height=int(height),
        width=int(width),
        cameras=tuple(policy_config.get("cameras") or env_cfg.cameras),
        render_masks=False,
        max_steps=cfg.max_steps,
        control_hz=env_cfg.control_hz,
    )


def _env_budget(env, cfg: EvalConfig) -> int:
    if cfg.max_steps:
        return int(cfg.max_steps)
    budget = getattr(env.unwrapped, "max_steps", None) or getattr(env.spec, "max_episode_steps", None)
    if not budget:
        raise ValueError(f"env {cfg.env_id or cfg.task} has no step budget; set eval.max_steps")
    return int(budget)


def _plan(env, info: dict) -> tuple[list[str], list[str]]:
    """(instructions, kinds) of the episode's sub-tasks: the tabletop's task_spec, else info["plan"] /
    info["instruction"] of another env, else one unnamed sub-task."""
    spec = getattr(env.unwrapped, "task_spec", None)
    if spec is not None:
        return [s.instruction for s in spec.subtasks], [s.kind for s in spec.subtasks]
    plan = info.get("plan") or ([info["instruction"]] if info.get("instruction") else [""])
    return list(plan), ["subtask"] * len(plan)


def _plan_objects(env) -> list[tuple[int, int]]:
    """(target id, related id) of every sub-task of the tabletop's episode, for a privileged (oracle) policy."""
    spec = getattr(env.unwrapped, "task_spec", None)
    if spec is None:
        raise ValueError(f"the oracle policy needs the tabletop's task spec; env {env} has none")
    return [tuple(int(i) for i in s.objects) for s in spec.subtasks]


def _with_object_positions(obs: dict, info: dict) -> dict:
    """obs + ground_truth.object_positions (the env's info: row i = instance id i + 1)."""
    from data.keys import GT_OBJECT_POSITIONS

    if "object_positions" not in info:
        raise ValueError("the oracle policy needs info['object_positions'] (the tabletop's privileged state)")
    return {**obs, GT_OBJECT_POSITIONS: np.asarray(info["object_positions"], dtype=np.float32)}


def _fps(env, default: float) -> float:
    """Control rate (Hz): the tabletop's `fps`, else the env's metadata["render_fps"], else `default`."""
    unwrapped = env.unwrapped
    return float(getattr(unwrapped, "fps", None) or unwrapped.metadata.get("render_fps") or default)


def _camera_frame(env, obs: dict) -> np.ndarray:
    """Top-camera RGB for the video: from the observation when the policy sees it, else rendered."""
    key = image_key("top")
    if key in obs:
        return np.asarray(obs[key])
    if hasattr(env.unwrapped, "render_camera"):
        return env.unwrapped.render_camera("top")[0]
    images = [k for k in sorted(obs) if k.startswith("observation.images.")]
    if not images:
        raise ValueError(f"no camera image to record a video from; observation keys {sorted(obs)}")
    return np.asarray(obs[images[0]])


def _overlay(frame: np.ndarray, lines: list[str], ok: bool) -> np.ndarray:
    import cv2

    h, w = frame.shape[:2]
    big = cv2.resize(frame, (w * VIDEO_SCALE, h * VIDEO_SCALE), interpolation=cv2.INTER_NEAREST)
    # yuv420p needs even sides.
    big = big[: big.shape[0] // 2 * 2, : big.shape[1] // 2 * 2].copy()
    for i, text in enumerate(lines):
        y = 16 + 16 * i
        cv2.putText(big, text, (5, y), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (0, 0, 0), 3, cv2.LINE_AA)
        colour = (90, 255, 90) if ok and i == 0 else (255, 255, 255)
        cv2.putText(big, text, (5, y), cv2.FONT_HERSHEY_SIMPLEX, 0.42, colour, 1, cv2.LINE_AA)
    return big


# ---------------------------------------------------------------------------------------------------- rollouts


@dataclass
class EpisodeResult:
    """One rollout. Per-step arrays: index t is control step t (T steps); `ee` has T + 1 rows (the reset
    observation first). actions (T, D); replanned, success (T,) bool; subtask (T,) int (sub-task of the action);
    latency, forward_latency (T,) s (forward 0 where the policy did not run)."""

    preset: str
    episode: int
    seed: int
    plan: list[str]
    kinds: list[str]
    fps: float
    success: bool  # the env reported success at some step
    success_at_end: bool
    steps_to_success: int | None
    subtask_success: list[bool]
    plan_done: bool  # the wrapper finished its plan
    switches: dict[str, int]
    ee: np.ndarray
    actions: np.ndarray
    replanned: np.ndarray
    subtask: np.ndarray
    success_steps: np.ndarray
    latency: np.ndarray
    forward_latency: np.ndarray
    # Video episodes: (top-camera RGB (H, W, 3) uint8, overlay lines, success so far) per frame; the overlay is
    # drawn (upscaled) only when the video is written, so results stay small to send between processes.
    frames: list[tuple[np.ndarray, list[str], bool]] | None = None

    @property
    def steps(self) -> int:
        return len(self.actions)

    def summary(self) -> dict[str, Any]:
        return {
            "preset": self.preset,
            "episode": self.episode,
            "seed": self.seed,
            "plan": self.plan,
            "success": self.success,
            "success_at_end": self.success_at_end,
            "steps": self.steps,
            "steps_to_success": self.steps_to_success,
            "subtask_success": self.subtask_success,
            "plan_done": self.plan_done,
            "switches": self.switches,
            **smoothness(self.actions, self.replanned, self.ee, self.fps),
            "latency_s": _latency(self.latency),
        }


def rollout(
    env,
    policy,
    seed: int,
    budget: int,
    preset: str = "",
    episode: int = 0,
    video: bool = False,
    stop_when_done: bool = True,
    default_fps: float = 10.0,
) -> EpisodeResult:
    """One episode: reset(seed), reset(plan), step until the env reports success AND the wrapper finished its
    plan, or the env truncates, or `budget` steps (`stop_when_done=False`: only the last two)."""
    obs, info = env.reset(seed=seed)
    plan, kinds = _plan(env, info)
    # The oracle rung reads the true positions of the sub-task's objects (simulator state, tabletop only).
    privileged = bool(getattr(policy, "privileged", False))
    if privileged:
        policy.reset(plan=plan, plan_objects=_plan_objects(env))
    else:
        policy.reset(plan=plan)
    fps = _fps(env, default_fps)
    ee = [np.asarray(obs[OBS_STATE], dtype=np.float64)[:3]]
    actions, replanned, subtask, success, latency, forward = [], [], [], [], [], []
    switches: dict[str, int] = {}
    frames: list[tuple[np.ndarray, list[str], bool]] | None = [] if video else None
    first_success = None
    subtask_success = [False] * len(plan)
    for t in range(budget):
        started = time.perf_counter()
        action = policy(_with_object_positions(obs, info) if privileged else obs)
        latency.append(time.perf_counter() - started)
        last = policy.last_info
        index = int(last.get("subtask_index", policy.subtask_index))
        if frames is not None:
            text = plan[min(index, len(plan) - 1)] or "(no instruction)"
            lines = [f"{preset} ep {episode} t={t}", text]
            frames.append((_camera_frame(env, obs).copy(), lines, bool(first_success)))
        obs, _, terminated, truncated, info = env.step(action)
        ok = bool(info.get("success", terminated))
        actions.append(np.asarray(action, dtype=np.float64))
        replanned.append(bool(last.get("replanned", False)))
        subtask.append(index)
        success.append(ok)
        forward.append(float(last.get("policy_latency_s", 0.0)))
        if last.get("switched"):
            switches[last["switched"]] = switches.get(last["switched"], 0) + 1
        ee.append(np.asarray(obs[OBS_STATE], dtype=np.float64)[:3])
        subtask_success = list(info.get("subtask_success", [ok]))
        if ok and first_success is None:
            first_success = t + 1
        if truncated or (stop_when_done and ok and policy.done):
            break
    if frames is not None:
        status = "SUCCESS" if first_success else "no success"
        frames.append((_camera_frame(env, obs).copy(), [f"{preset} ep {episode}: {status}"], bool(first_success)))
    return EpisodeResult(
        preset=preset,
        episode=episode,
        seed=seed,
        plan=plan,
        kinds=kinds,
        fps=fps,
        success=first_success is not None,
        success_at_end=bool(success[-1]) if success else False,
        steps_to_success=first_success,
        subtask_success=[bool(s) for s in subtask_success],
        plan_done=bool(policy.done),
        switches=switches,
        ee=np.stack(ee),
        actions=np.stack(actions) if actions else np.zeros((0, 4)),
        replanned=np.array(replanned, bool),
        subtask=np.array(subtask, np.int64),
        success_steps=np.array(success, bool),
        latency=np.array(latency),
        forward_latency=np.array(forward),
        frames=frames,
    )


# Per rollout process: the policy, the envs (one per preset, built on first use) and the settings.
_WORKER: dict[str, Any] = {}


def _init_worker(checkpoint: str, cfg: dict, env_cfg: dict, single_thread: bool) -> None:
    import torch

    from data.sim.gl import ensure_gl
    from train.config import EnvConfig

    if single_thread:
        torch.set_num_threads(1)
    ensure_gl()
    _WORKER.clear()
    _WORKER.update(checkpoint=checkpoint, cfg=EvalConfig(**cfg), env_cfg=EnvConfig(**env_cfg), envs={})
    _WORKER["policy"] = _load_policy(checkpoint, _WORKER["cfg"], _WORKER["cfg"].execution)


def _load_policy(checkpoint: str, cfg: EvalConfig, execution: str):
    from models.inference import InferencePolicy

    return InferencePolicy.from_pretrained(
        checkpoint,
        device="cpu",
        execution=execution,
        offset=cfg.offset,
        align_window=cfg.align_window,
        switching=cfg.switching,
        **cfg.policy_opts,
    )


def _worker_env(preset: str):
    envs = _WORKER["envs"]
    if preset not in envs:
        envs[preset] = make_eval_env(_WORKER["cfg"], _WORKER["env_cfg"], preset, _WORKER["policy"].meta["config"])
    return envs[preset]


def _run_task(task: tuple) -> Any:
    kind, preset, episode, seed, video = task
    cfg: EvalConfig = _WORKER["cfg"]
    env = _worker_env(preset)
    fps = _WORKER["env_cfg"].control_hz
    try:
        if kind == "episode":
            return rollout(env, _WORKER["policy"], seed, _env_budget(env, cfg), preset, episode, video, default_fps=fps)
        # The trajectory plot: the same seed under naive and align, a fixed number of steps (no early stop).
        steps = min(cfg.trajectory_steps, _env_budget(env, cfg))
        out = {}
        for execution in ("naive", "align"):
            policy = _load_policy(_WORKER["checkpoint"], cfg, execution)
            out[execution] = rollout(env, policy, seed, steps, preset, episode, stop_when_done=False, default_fps=fps)
        return out
    except Exception as err:
        raise RuntimeError(
            f"{kind} of preset '{preset}', episode {episode} (env seed {seed}): {type(err).__name__}: {err}"
        ) from err


# ---------------------------------------------------------------------------------------------------- outputs


def video_codec() -> str:
    """The first of VIDEO_CODECS this PyAV build can encode."""
    import av

    for name in VIDEO_CODECS:
        try:
            av.codec.Codec(name, "w")
            return name
        except Exception:  # PyAV raises UnknownCodecError (or ValueError in older versions)
            continue
    raise RuntimeError(f"PyAV can encode none of {VIDEO_CODECS}")


def write_video(frames: list[np.ndarray], path: Path, fps: float) -> str:
    """Encode (H, W, 3) uint8 frames (even H, W) as MP4; returns the codec used."""
    import av

    codec = video_codec()
    path.parent.mkdir(parents=True, exist_ok=True)
    h, w = frames[0].shape[:2]
    with av.open(str(path), "w") as container:
        stream = container.add_stream(codec, rate=max(1, round(fps)))
        stream.width, stream.height, stream.pix_fmt = w, h, "yuv420p"
        for frame in frames:
            for packet in stream.encode(av.VideoFrame.from_ndarray(np.ascontiguousarray(frame), format="rgb24")):
                container.mux(packet)
        for packet in stream.encode():
            container.mux(packet)
    return codec


def plot_trajectories(runs: dict[str, EpisodeResult], path: Path) -> Path:
    """x, y, z of the measured end effector (solid) and of the commanded target (thin) per execution mode over
    control steps; markers where a new chunk starts."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    colours = {"naive": "tab:red", "align": "tab:blue"}
    for mode, run in runs.items():
        t = np.arange(run.steps + 1)
        starts = np.flatnonzero(run.replanned)
        jump = smoothness(run.actions, run.replanned, run.ee, run.fps)["boundary_jump"]["boundary"]["mean"]
        label = f"{mode} (mean boundary jump {jump * 100:.2f} cm)" if jump is not None else mode
        for d, ax in enumerate(axes):
            ax.plot(t, run.ee[:, d], "-", color=colours[mode], label=f"{label}: measured" if d == 0 else None)
            ax.plot(
                t[1:],
                run.actions[:, d],
                "--",
                lw=0.8,
                color=colours[mode],
                label=f"{mode}: commanded target" if d == 0 else None,
            )
            ax.plot(
                starts + 1,
                run.actions[starts, d],
                "o" if mode == "naive" else "^",
                color=colours[mode],
                ms=5,
                label=f"{mode}: chunk boundary" if d == 0 else None,
            )
    for d, ax in enumerate(axes):
        ax.set_ylabel(f"{'xyz'[d]} (m)")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("control step")
    first = next(iter(runs.values()))
    axes[0].set_title(f"end effector across chunk boundaries: preset '{first.preset}', env seed {first.seed}")
    axes[0].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def preset_metrics(results: list[EpisodeResult]) -> dict[str, Any]:
    """Aggregate one preset's episodes; jumps, jerk and latencies pool the steps of all episodes."""
    n = len(results)
    wins = [r for r in results if r.success]
    lo, hi = wilson_interval(len(wins), n)
    n_sub = max(len(r.subtask_success) for r in results)
    kinds = next(r.kinds for r in results if len(r.kinds) == n_sub)
    steps = [r.steps_to_success for r in wins]
    fps = results[0].fps
    switches: dict[str, int] = {}
    for r in results:
        for k, v in r.switches.items():
            switches[k] = switches.get(k, 0) + v
    boundary, within = zip(*(target_jumps(r.actions, r.replanned) for r in results), strict=True)
    forward = np.concatenate([r.forward_latency[r.forward_latency > 0] for r in results])
    return {
        "episodes": n,
        "successes": len(wins),
        "success_rate": len(wins) / n,
        "success_ci95": [lo, hi],
        "success_at_end_rate": sum(r.success_at_end for r in results) / n,
        "plan_done_rate": sum(r.plan_done for r in results) / n,
        "subtask_success": [
            {
                "index": i,
                "kind": kinds[i],
                "success_rate": sum(bool(r.subtask_success[i]) for r in results if i < len(r.subtask_success)) / n,
            }
            for i in range(n_sub)
        ],
        "steps_to_success": float(np.mean(steps)) if steps else None,
        "seconds_to_success": float(np.mean(steps)) / fps if steps else None,
        "episode_steps": float(np.mean([r.steps for r in results])),
        **_smoothness_summary(
            np.concatenate(boundary),
            np.concatenate(within),
            np.concatenate([squared_jerk(r.ee, r.fps) for r in results]),
        ),
        "latency_s": _latency(np.concatenate([r.latency for r in results])),
        "forward_latency_s": _latency(forward),
        "switches": switches,
        "seeds": [r.seed for r in results],
    }


def _save_rollouts(results: list[EpisodeResult], path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = {}
    for r in results:
        for name in ("ee", "actions", "replanned", "subtask", "success_steps", "latency", "forward_latency"):
            arrays[f"ep{r.episode:03d}/{name}"] = getattr(r, name)
    np.savez_compressed(path, **arrays)


# ---------------------------------------------------------------------------------------------------- entry


def evaluate_policy(checkpoint: Path, cfg: EvalConfig, env_cfg, out_dir: Path, seed: int = 0) -> Path:
    """Roll the export folder `checkpoint` out for `cfg.episodes` episodes per preset into `out_dir` (created);
    returns out_dir/metrics.json. See the module docstring for the files and the seeds."""
    import multiprocessing as mp

    from models.export import check_export_folder

    validate_eval(cfg)
    checkpoint, out_dir = Path(checkpoint).resolve(), Path(out_dir)
    record = check_export_folder(checkpoint)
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
        _init_worker(*init, single_thread=True)
        try:
            for task in tasks:
                collect(_run_task(task))
        finally:
            _close_worker_envs()
            torch.set_num_threads(threads)
    else:
        # Load it here first: a Pool whose initializer raises respawns the worker forever instead of failing,
        # so a bad setting (eval.policy_opts) or export would hang the stage rather than name the problem.
        _load_policy(str(checkpoint), cfg, cfg.execution)  # raises here if it would in the workers; then dropped
        with mp.get_context("spawn").Pool(cfg.workers, initializer=_init_worker, initargs=(*init, True)) as pool:
            for result in pool.imap_unordered(_run_task, tasks):
                collect(result)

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
    codec = None
    for group in groups:
        runs = sorted(results[group], key=lambda r: r.episode)
        metrics["presets"][group] = preset_metrics(runs)
        episodes_log += [r.summary() for r in runs]
        _save_rollouts(runs, out_dir / "rollouts" / f"{group}.npz")
        frames = [_overlay(*f) for r in runs if r.frames for f in r.frames]
        video = None
        if frames:
            video = Path("videos") / f"{group.replace('/', '_').replace(':', '_')}.mp4"
            codec = write_video(frames, out_dir / video, runs[0].fps)
            video = str(video)
        metrics["presets"][group]["video"] = video
    metrics["video_codec"] = codec
    if trajectory is not None:
        plot_trajectories(trajectory, out_dir / TRAJECTORY_PNG)
        metrics["trajectory"] = {
            "plot": TRAJECTORY_PNG,
            "preset": next(iter(trajectory.values())).preset,
            "seed": next(iter(trajectory.values())).seed,
            **{mode: smoothness(r.actions, r.replanned, r.ee, r.fps) for mode, r in trajectory.items()},
        }
    metrics["wall_s"] = time.time() - started
    with open(out_dir / "episodes.jsonl", "w") as handle:
        for line in episodes_log:
            handle.write(json.dumps(line) + "\n")
    path = out_dir / METRICS
    path.write_text(json.dumps(metrics, indent=2))
    return path


def _close_worker_envs() -> None:
    for env in _WORKER.get("envs", {}).values():
        env.close()
    _WORKER.clear()


def debug_eval(cfg: EvalConfig) -> EvalConfig:
    """`debug=true`: one short episode on at most two presets, so evaluate finishes in seconds."""
    return dataclasses.replace(
        cfg,
        episodes=1,
        presets=list(cfg.presets[:2]),
        max_steps=min(cfg.max_steps or 30, 30),
        videos=min(cfg.videos, 1),
        trajectory_steps=min(cfg.trajectory_steps, 20),
    )


def resolve_checkpoint(cfg) -> Path:
    """`checkpoint=` if given, else the pipeline's completed DIR/export."""
    from train.atomic import is_complete
    from train.config import ConfigError

    if getattr(cfg, "checkpoint", None):
        path = Path(cfg.checkpoint).expanduser()
        if not (path / "config.json").is_file():
            raise ConfigError(f"checkpoint={cfg.checkpoint} is not an export folder (no config.json)")
        return path.resolve()
    export = Path(cfg.workdir) / "export"
    if not is_complete(export):
        raise ConfigError(f"stage=evaluate needs checkpoint=PATH or a completed {export} (run stage=export first)")
    return export.resolve()


def run_evaluate(cfg) -> Any:
    """`stage=evaluate` on the project Config (needs `cfg.eval` and `cfg.checkpoint`): DIR/evaluate, built
    atomically and reused when nothing changed; prints the metrics path as its last line."""
    from models.export import CONFIG
    from train.atomic import build_atomically
    from train.config import evaluate_root, validate_env

    eval_cfg = debug_eval(cfg.eval) if cfg.debug else cfg.eval
    validate_env(cfg.env)
    validate_eval(eval_cfg)
    checkpoint = resolve_checkpoint(cfg)
    settings = {
        "seed": cfg.seed,
        "checkpoint": str(checkpoint),
        # The export's config.json and weights' time: a re-export invalidates the metrics.
        "checkpoint_config": json.loads((checkpoint / CONFIG).read_text()),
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
        from train.atomic import read_marker
        from train.results import record_cell

        # The fit that made the checkpoint: an export lives in DIR/export beside DIR/fit.
        fit_dir = checkpoint.parent / "fit"
        fit_record = read_marker(fit_dir) if fit_dir.is_dir() else None
        record_cell(dataclasses.replace(cfg.results, debug=cfg.debug), out.path / METRICS, fit_record)
    print(out.path / METRICS, flush=True)
    return out

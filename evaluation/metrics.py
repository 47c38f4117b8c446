"""Evaluation's numbers: success with its Wilson interval, per-sub-task success, chunk-boundary jumps, jerk,
latency; per episode (`episode_summary`) and per preset (`preset_metrics`)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from evaluation.episode import EpisodeResult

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


def latency_stats(values: np.ndarray) -> dict[str, float | int | None]:
    values = np.asarray(values, dtype=np.float64)
    if values.size == 0:
        return {"mean": None, "p95": None, "max": None, "n": 0}
    return {
        "mean": float(values.mean()),
        "p95": float(np.percentile(values, 95)),
        "max": float(values.max()),
        "n": int(values.size),
    }


def episode_jumps(result: EpisodeResult) -> tuple[np.ndarray, np.ndarray]:
    """target_jumps over the end-effector dims the env declares; none where it declares none."""
    if result.ee is None:
        return np.zeros(0), np.zeros(0)
    return target_jumps(result.actions, result.replanned, result.ee_dims)


def episode_jerk(result: EpisodeResult) -> np.ndarray:
    return squared_jerk(result.ee, result.fps) if result.ee is not None else np.zeros(0)


def smoothness(result: EpisodeResult) -> dict[str, Any]:
    """Boundary-jump and jerk summary of one rollout (null where the env declares no end effector: n = 0)."""
    return smoothness_summary(*episode_jumps(result), episode_jerk(result))


def smoothness_summary(boundary: np.ndarray, within: np.ndarray, jerk_sq: np.ndarray) -> dict[str, Any]:
    b, w = _stats(boundary), _stats(within)
    ratio = b["mean"] / w["mean"] if b["mean"] is not None and w["mean"] else None
    jerk = float(jerk_sq.mean()) if jerk_sq.size else None
    return {
        "boundary_jump": {"boundary": b, "within": w, "boundary_over_within": ratio},
        "jerk": {"mean_squared": jerk, "rms": math.sqrt(jerk) if jerk is not None else None, "n": int(jerk_sq.size)},
    }


def episode_summary(result: EpisodeResult) -> dict[str, Any]:
    """One episode's line of episodes.jsonl: its outcome, smoothness and latency."""
    return {
        "preset": result.preset,
        "episode": result.episode,
        "seed": result.seed,
        "plan": result.plan,
        "success": result.success,
        "success_at_end": result.success_at_end,
        "steps": result.steps,
        "steps_to_success": result.steps_to_success,
        "subtask_success": result.subtask_success,
        "plan_done": result.plan_done,
        "switches": result.switches,
        "false_switches": result.false_switches,
        "closes": result.closes,
        **smoothness(result),
        "latency_s": latency_stats(result.latency),
    }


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
    boundary, within = zip(*(episode_jumps(r) for r in results), strict=True)
    forward = np.concatenate([r.forward_latency[r.forward_latency > 0] for r in results])
    located = {}
    if all(r.localisation is not None for r in results):
        from evaluation.localisation import localisation_summary  # torch: only where the diagnostic ran

        located = {"localisation": localisation_summary([x for r in results for x in r.localisation])}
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
        **smoothness_summary(
            np.concatenate(boundary),
            np.concatenate(within),
            np.concatenate([episode_jerk(r) for r in results]),
        ),
        "latency_s": latency_stats(np.concatenate([r.latency for r in results])),
        "forward_latency_s": latency_stats(forward),
        "switches": switches,
        "false_switches": sum(r.false_switches for r in results),
        # Episodes with more gripper closes than grasps (a re-grasp after a miss), and how many of them succeeded.
        "regrasps": {"episodes": sum(r.regrasped for r in results),
                     "successes": sum(r.regrasped and r.success for r in results)},
        "seeds": [r.seed for r in results],
        **located,
    }

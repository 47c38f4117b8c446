"""Normalisation statistics of a training set, in lerobot's format (what the policies' normalisers read)."""

from __future__ import annotations

import numpy as np

# lerobot's stats also carry these quantiles (LeRobot's QUANTILES normalisation reads q01 / q99).
QUANTILES = (0.01, 0.10, 0.50, 0.90, 0.99)


def lerobot_stats(values: np.ndarray) -> dict[str, np.ndarray]:
    """values: (N, D) -> lerobot's per-feature stats: mean / std / min / max (D,), count (1,), q01..q99 (D,)."""
    values = values.astype(np.float64)
    stats = {
        "mean": values.mean(0),
        "std": values.std(0),
        "min": values.min(0),
        "max": values.max(0),
        "count": np.array([len(values)], dtype=np.int64),
    }
    for q in QUANTILES:
        stats[f"q{int(round(q * 100)):02d}"] = np.quantile(values, q, axis=0)
    return {k: v.astype(np.float32) if k != "count" else v for k, v in stats.items()}


ACTION_SPACES = ("absolute", "delta")


def action_space(state: np.ndarray, action: np.ndarray, dims: tuple[int, ...] = (0, 1, 2)) -> str:
    """"absolute" where the actions' `dims` are targets in the state's frame (each near the state it is taken in),
    "delta" where they are changes (each smaller than its distance to the state). state (N, S), action (N, D): the
    action taken at each state. Datasets whose state or action has fewer dims are called absolute (nothing to
    compare)."""
    if state.shape[1] <= max(dims) or action.shape[1] <= max(dims) or not len(state):
        return "absolute"
    s, a = state[:, list(dims)].astype(np.float64), action[:, list(dims)].astype(np.float64)
    to_state = float(np.median(np.linalg.norm(a - s, axis=1)))
    size = float(np.median(np.linalg.norm(a, axis=1)))
    return "delta" if size < to_state else "absolute"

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

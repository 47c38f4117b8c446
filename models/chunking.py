"""Chunk-execution math for the inference wrapper: pure numpy, no torch, no policy.

- Distance-based chunk alignment (paper 002 §3.4): with p the current end-effector pose and C = (p⁽⁰⁾ … p⁽ᵏ⁻¹⁾)
  the poses of the next chunk, `i* = argmin_i ‖p − p⁽ⁱ⁾‖` (`align_index`) and execution resumes at
  `i* + offset` (`aligned_start`, offset 2 in the paper, best in its Table 3). `shift_chunk` is the variant that
  translates the chunk onto p instead of only skipping to the closest step.
- ACT temporal ensembling (Zhao et al. 2023; paper 003 A.6 uses m = 0.01): `ensemble_weights`, `TemporalEnsembler`.
- The task-completion checker (paper 003 §3, §4.3, A.4, A.6): `CompletionChecker`.

Indices are 0-based throughout (the paper writes the chunk as p⁽¹⁾ … p⁽⁵⁰⁾).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence

import numpy as np


def _pose_dims(dims: Sequence[int] | None, size: int, what: str) -> list[int]:
    """`dims` as a list of valid indices into a vector of length `size` (all of them when None)."""
    if dims is None:
        return list(range(size))
    dims = [int(d) for d in dims]
    if not dims:
        raise ValueError(f"dims must name at least one pose dimension, got {dims}")
    bad = [d for d in dims if not 0 <= d < size]
    if bad:
        raise ValueError(f"dims {bad} are out of range for {what} of size {size} (dims={dims})")
    if len(set(dims)) != len(dims):
        raise ValueError(f"dims has duplicates: {dims}")
    return dims


def align_index(
    current_pose: np.ndarray, chunk_poses: np.ndarray, dims: Sequence[int] | None = None, window: int | None = None
) -> int:
    """i* = argmin_i ‖p − p⁽ⁱ⁾‖ (Euclidean) over the pose dimensions `dims` (default: all), i < `window`.

    current_pose: (P,); chunk_poses: (k, P) — `dims` index the last axis of both (for our absolute end-effector
    actions and ee-position states, dims (0, 1, 2) are x, y, z in both). On a tie the earliest index wins: it
    skips the fewest predicted steps. window: search only the first `window` steps (None = the whole chunk, paper
    002's rule). A chunk whose path comes back near where it starts (descend, close, lift: the lift ends where the
    descent began) has its nearest point at the end, and a whole-chunk search then skips the grasp itself.
    """
    p = np.asarray(current_pose, dtype=np.float64)
    c = np.asarray(chunk_poses, dtype=np.float64)
    if p.ndim != 1:
        raise ValueError(f"current_pose: expected shape (P,), got {p.shape}")
    if c.ndim != 2 or c.shape[0] < 1:
        raise ValueError(f"chunk_poses: expected shape (k >= 1, P), got {c.shape}")
    if window is not None:
        if window < 1:
            raise ValueError(f"window must be None or >= 1, got {window}")
        c = c[:window]
    dims = _pose_dims(dims, min(p.shape[0], c.shape[1]), f"current_pose {p.shape} / chunk_poses {c.shape}")
    p, c = p[dims], c[:, dims]
    # np.argmin would silently pick a NaN row; a non-finite pose means something upstream is broken.
    if not np.isfinite(p).all():
        raise ValueError(f"current_pose is not finite over dims {dims}: {p.tolist()}")
    if not np.isfinite(c).all():
        raise ValueError(f"chunk_poses is not finite over dims {dims} (rows {np.where(~np.isfinite(c).all(1))[0]})")
    return int(np.argmin(np.linalg.norm(c - p, axis=1)))


def aligned_start(i_star: int, offset: int, k: int) -> int:
    """The chunk index execution resumes at: i* + offset, clamped to the last step k − 1.

    Past the end (i* + offset ≥ k: the robot already stands near the end of what the new chunk plans) the
    wrapper executes just the chunk's last action — its final target — and predicts again at the next step,
    from a fresh observation. Re-planning "now" instead would feed the same observation to the (deterministic,
    z = 0) policy and get the same chunk back, so it could loop without ever returning an action.
    """
    if not 0 <= i_star < k:
        raise ValueError(f"i_star must be in [0, k={k}), got {i_star}")
    if offset < 0:
        raise ValueError(f"offset must be >= 0, got {offset}")
    return min(int(i_star) + int(offset), k - 1)


def shift_chunk(
    chunk: np.ndarray, current_pose: np.ndarray, dims: Sequence[int] | None = None, anchor: int = 0
) -> np.ndarray:
    """The `shift` variant: translate the chunk so its pose at index `anchor` lands exactly on p.

    chunk: (k, D) absolute actions; current_pose: (P,); dims index both (default: all of min(P, D)). Only the
    pose dims move, by the same vector p − chunk[anchor] for every step; the others (the gripper) are untouched.
    The wrapper anchors at i* (`align_index`): the smallest translation that makes the path pass through p.
    Returns a new (k, D) array of the chunk's dtype.
    """
    chunk = np.asarray(chunk)
    p = np.asarray(current_pose)
    if chunk.ndim != 2 or chunk.shape[0] < 1:
        raise ValueError(f"chunk: expected shape (k >= 1, D), got {chunk.shape}")
    if p.ndim != 1:
        raise ValueError(f"current_pose: expected shape (P,), got {p.shape}")
    if not 0 <= anchor < chunk.shape[0]:
        raise ValueError(f"anchor must be in [0, k={chunk.shape[0]}), got {anchor}")
    dims = _pose_dims(dims, min(p.shape[0], chunk.shape[1]), f"current_pose {p.shape} / chunk {chunk.shape}")
    out = chunk.copy()
    out[:, dims] += (p[dims] - chunk[anchor, dims]).astype(chunk.dtype)
    return out


def ensemble_weights(n: int, m: float = 0.01) -> np.ndarray:
    """(n,) ACT temporal-ensembling weights w_i = exp(−m·i) / Σ_j exp(−m·j), i = 0 the OLDEST prediction.

    As in ACT, m > 0 gives the oldest prediction of a step the most weight; m = 0 is a plain mean; a smaller m
    (paper 003's 0.01) flattens the weights so that newer predictions count relatively more; m < 0 favours the
    newest. Weights sum to 1.
    """
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    if not math.isfinite(m):
        raise ValueError(f"m must be finite, got {m}")
    w = np.exp(-float(m) * np.arange(n, dtype=np.float64))
    return w / w.sum()


class TemporalEnsembler:
    """ACT temporal ensembling over the chunks predicted at consecutive steps.

    Call `update(actions, valid_prob)` once per control step with the chunk predicted at that step; it returns
    the action (and validity) for the current step as the `ensemble_weights` average of every stored chunk's
    prediction for this step (oldest first), then advances one step. `skip()` advances without a prediction
    (a step whose observation was unusable). Chunks may have different lengths; a chunk stops contributing
    once the current step is past its end.
    """

    def __init__(self, m: float = 0.01):
        if not math.isfinite(m):
            raise ValueError(f"ensemble m must be finite, got {m}")
        self.m = float(m)
        self.reset()

    def reset(self) -> None:
        """Forget every stored prediction; the next `update` is step 0."""
        # (step the chunk was predicted at, actions (k, D), valid_prob (k,)), oldest first.
        self._chunks: deque[tuple[int, np.ndarray, np.ndarray]] = deque()
        self.step = 0

    def update(self, actions: np.ndarray, valid_prob: np.ndarray | None = None) -> tuple[np.ndarray, float]:
        """actions: (k, D) predicted now for steps now .. now+k−1; valid_prob: (k,) or None (= all valid).

        Returns (action (D,) float32, valid_prob float) for the current step.
        """
        actions = np.asarray(actions, dtype=np.float32)
        if actions.ndim != 2 or actions.shape[0] < 1:
            raise ValueError(f"actions: expected shape (k >= 1, D), got {actions.shape}")
        if valid_prob is None:
            valid_prob = np.ones(actions.shape[0], np.float32)
        valid_prob = np.asarray(valid_prob, dtype=np.float32)
        if valid_prob.shape != actions.shape[:1]:
            raise ValueError(f"valid_prob: expected shape ({actions.shape[0]},), got {valid_prob.shape}")
        if self._chunks and self._chunks[0][1].shape[1] != actions.shape[1]:
            raise ValueError(f"actions: expected D={self._chunks[0][1].shape[1]}, got {actions.shape[1]}")
        self._chunks.append((self.step, actions, valid_prob))
        # Only chunks that still cover this step contribute (and are kept).
        while self._chunks and self.step - self._chunks[0][0] >= len(self._chunks[0][1]):
            self._chunks.popleft()
        live = [(a[self.step - s], v[self.step - s]) for s, a, v in self._chunks if self.step - s < len(a)]
        w = ensemble_weights(len(live), self.m)
        action = (w[:, None] * np.stack([a for a, _ in live])).sum(0).astype(np.float32)
        prob = float((w * np.array([v for _, v in live], dtype=np.float64)).sum())
        self.step += 1
        return action, prob

    def skip(self) -> None:
        """Advance one step without a new prediction (its predictions for the skipped step are dropped)."""
        self.step += 1


class CompletionChecker:
    """Paper 003's task-completion checker: a sub-task is complete once `n` consecutive EXECUTED actions have an
    invalid-probability strictly above `threshold` (A.6: n = 3, threshold 0.75).

    `update(invalid_prob)` with the executed step's 1 − valid_prob returns True from the n-th such step on (it
    latches until `reset()`); a step at or below the threshold restarts the count.
    """

    def __init__(self, n: int = 3, threshold: float = 0.75):
        if int(n) != n or n < 1:
            raise ValueError(f"completion n must be an integer >= 1, got {n}")
        if not 0.0 <= threshold < 1.0:
            raise ValueError(f"completion threshold must be in [0, 1), got {threshold}")
        self.n, self.threshold = int(n), float(threshold)
        self.reset()

    def reset(self) -> None:
        self.streak = 0  # consecutive invalid executed steps so far
        self.complete = False

    def update(self, invalid_prob: float) -> bool:
        """invalid_prob: 1 − valid_prob of the step just executed, in [0, 1]. Returns whether the sub-task is done."""
        invalid_prob = float(invalid_prob)
        if not 0.0 <= invalid_prob <= 1.0:  # also rejects NaN
            raise ValueError(f"invalid_prob must be in [0, 1], got {invalid_prob}")
        self.streak = self.streak + 1 if invalid_prob > self.threshold else 0
        self.complete = self.complete or self.streak >= self.n
        return self.complete

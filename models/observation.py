"""A controller's raw observations and a policy's answer to them: the checks and conversions `InferencePolicy` runs
on every step (models/inference.py), kept apart from its rules of when to predict, what to execute and when to switch.

An observation is {observation.images.<cam>: (H, W, 3) uint8, observation.state: (S,) float, and for the oracle
rung ground_truth.object_positions: (N, 3) m}; a batch is the policy's batch of one (models/base.py's contract).
Bad input raises ValueError naming the key, what was expected and what came; a broken policy output RuntimeError.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import torch

from data.keys import FOCUS_POSITIONS, FOCUS_PRESENT, GT_OBJECT_POSITIONS, OBS_STATE, TASK, image_key


def check_observation(
    obs: Mapping[str, np.ndarray], cameras: Sequence[str], image_size: tuple[int, int], state_dim: int
) -> np.ndarray:
    """Raise ValueError naming the key, expected vs got; returns observation.state as (S,) float32."""
    if not isinstance(obs, Mapping):
        raise ValueError(f"observation must be a dict of numpy arrays, got {type(obs).__name__}")
    keys = sorted(obs)
    h, w = image_size
    for cam in cameras:
        key = image_key(cam)
        if key not in obs:
            raise ValueError(
                f"observation is missing key '{key}' (policy cameras={list(cameras)}); observation has keys {keys}"
            )
        img = np.asarray(obs[key])
        if img.shape != (h, w, 3) or img.dtype != np.uint8:
            raise ValueError(
                f"'{key}': expected shape ({h}, {w}, 3) (H, W, 3) dtype uint8, got shape {img.shape} dtype {img.dtype}"
            )
    if OBS_STATE not in obs:
        raise ValueError(f"observation is missing key '{OBS_STATE}'; observation has keys {keys}")
    state = np.asarray(obs[OBS_STATE])
    # Any float width is accepted (float64 from another env is lossless enough); ints/bools mean a wrong array.
    if state.shape != (state_dim,) or not np.issubdtype(state.dtype, np.floating):
        raise ValueError(
            f"'{OBS_STATE}': expected shape ({state_dim},) (S,) of a float dtype, "
            f"got shape {state.shape} dtype {state.dtype}"
        )
    return state.astype(np.float32)


def observation_batch(
    obs: Mapping[str, np.ndarray], cameras: Sequence[str], task: str, device: torch.device
) -> dict[str, Any]:
    """A checked observation -> the policy's batch of one: images (1, 3, H, W) uint8, state (1, S) float32, task."""
    batch: dict[str, Any] = {
        # HWC -> CHW is a view; contiguous so the copy to the device is one block.
        image_key(cam): torch.from_numpy(np.ascontiguousarray(np.asarray(obs[image_key(cam)]).transpose(2, 0, 1)))
        .unsqueeze(0)
        .to(device)
        for cam in cameras
    }
    state = np.asarray(obs[OBS_STATE], dtype=np.float32)
    batch[OBS_STATE] = torch.from_numpy(state.copy()).unsqueeze(0).to(device)
    batch[TASK] = [task]
    return batch


def privileged_inputs(obs: Mapping[str, np.ndarray], ids: Sequence[int], device: torch.device) -> dict[str, Any]:
    """The oracle's batch entries: the true positions of the sub-task's objects (instance ids `ids`, 0 = none)."""
    if GT_OBJECT_POSITIONS not in obs:
        raise ValueError(
            f"observation is missing key '{GT_OBJECT_POSITIONS}' (the oracle policy reads the true object "
            f"positions); observation has keys {sorted(obs)}"
        )
    positions = np.asarray(obs[GT_OBJECT_POSITIONS], dtype=np.float32).reshape(-1, 3)
    rows, present = privileged_rows(positions, ids)
    return {
        FOCUS_POSITIONS: torch.from_numpy(rows).unsqueeze(0).to(device),
        FOCUS_PRESENT: torch.from_numpy(present).unsqueeze(0).to(device),
    }


def privileged_rows(positions: np.ndarray, ids: Sequence[int]) -> tuple[np.ndarray, np.ndarray]:
    """Rows of (N, 3) instance positions for slot ids (1-based, 0 = empty) -> positions (K, 3), present (K,)."""
    ids = np.asarray(ids, dtype=np.int64)
    present = (ids > 0) & (ids <= len(positions))
    rows = np.where(present[:, None], positions[np.clip(ids - 1, 0, len(positions) - 1)], 0.0)
    return rows.astype(np.float32), present


def chunk_arrays(out: Mapping[str, torch.Tensor], action_dim: int, task: str) -> tuple[np.ndarray, np.ndarray]:
    """A policy's answer for a batch of one -> actions (k, D) float32, valid_prob (k,) float32, checked."""
    actions = out["action"].detach().float().cpu().numpy()
    valid = out["valid_prob"].detach().float().cpu().numpy()
    if actions.ndim != 3 or actions.shape[0] != 1 or actions.shape[2] != action_dim:
        raise RuntimeError(f"policy returned 'action' of shape {actions.shape}, expected (1, k, {action_dim})")
    if valid.shape != actions.shape[:2]:
        raise RuntimeError(f"policy returned 'valid_prob' of shape {valid.shape}, expected {actions.shape[:2]}")
    if not (np.isfinite(actions).all() and np.isfinite(valid).all()):
        # A broken model, not bad input: holding would hide it.
        raise RuntimeError(f"policy returned non-finite actions or valid_prob for task {task!r}")
    return actions[0], valid[0]


__all__ = ["check_observation", "chunk_arrays", "observation_batch", "privileged_inputs", "privileged_rows"]

"""Shared by the InferencePolicy tests: a tiny random ACT, observations, and hand-made chunks stubbed in for its
predictions (so each test states exactly which actions and valid probabilities the wrapper sees)."""

from __future__ import annotations

import numpy as np
import torch

from data.keys import ACTION, OBS_STATE, image_key
from models.policy import make_policy
from models.tiny import tiny_policy

H = W = 32
TINY = {
    **tiny_policy("act"),
    "cameras": ["top"],
    "state_dim": 4,
    "action_dim": 4,
    "image_size": [H, W],
    "dropout": 0.0,
    "text": {"mode": "none"},
    "use_bca": False,
}
K = TINY["chunk_size"]  # 8
N_STEPS = TINY["n_action_steps"]  # 4
STATS = {
    OBS_STATE: {"mean": [0.0] * 4, "std": [1.0] * 4},
    ACTION: {"mean": [0.0, 0.0, 0.1, 0.5], "std": [0.1, 0.1, 0.05, 0.5]},
}


def tiny_act():
    """A tiny random ACT (seeded) with the sizes above."""
    torch.manual_seed(0)
    return make_policy("act", TINY, STATS)


def obs(state=(0.0, 0.0, 0.1, 0.0), seed: int = 0) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    return {
        image_key("top"): rng.integers(0, 256, (H, W, 3), dtype=np.uint8),
        OBS_STATE: np.asarray(state, dtype=np.float32),
    }


def line_chunk(call: int, k: int = K) -> np.ndarray:
    """(k, 4): step i of call c is at x = 0.1·i, y = c (so executed actions tell which chunk they came from)."""
    chunk = np.zeros((k, 4), np.float32)
    chunk[:, 0] = 0.1 * np.arange(k)
    chunk[:, 1] = call
    chunk[:, 3] = 0.5
    return chunk


def stub(monkeypatch, policy, chunk_fn=line_chunk, valid_fn=None) -> list[dict]:
    """Replace predict_action_chunk by hand-made chunks; returns the list of batches it was called with."""
    calls: list[dict] = []

    def predict(batch):
        c = len(calls)
        calls.append(batch)
        actions = chunk_fn(c)
        valid = np.ones(len(actions), np.float32) if valid_fn is None else valid_fn(c)
        valid = torch.as_tensor(valid, dtype=torch.float32)
        return {"action": torch.from_numpy(actions)[None], "valid_prob": valid[None]}

    monkeypatch.setattr(policy, "predict_action_chunk", predict)
    return calls

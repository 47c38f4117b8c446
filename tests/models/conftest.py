"""Shared by the policy tests (ACT and π): synthetic episodes whose actions a policy can learn in seconds."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from data.keys import ACTION, OBS_STATE, TASK, image_key

TASKS = ["pick the red cube", "push the blue block", "open the box"]


class SyntheticEpisodes:
    """E episodes of length T with a smooth per-episode action trajectory.

    Frame t of episode e: the state holds the current action and the progress t/T; the image shows the episode's
    colour and a bar whose width grows with t (both plus noise). The action chunk is a_e(t .. t+k-1), zero-padded
    and flagged `action_is_pad` past the episode end, so the number of valid steps is min(k, T - t).
    """

    def __init__(self, n_episodes: int = 3, length: int = 12, chunk: int = 8, size: int = 64, cameras=("top",)):
        self.E, self.T, self.k, self.size, self.cameras = n_episodes, length, chunk, size, list(cameras)
        t = np.arange(length)[None, :, None] / length
        e = np.arange(n_episodes)[:, None, None]
        # (E, T, 3): a different phase / slope per episode.
        self.actions = np.concatenate(
            [np.sin(2 * np.pi * t + e), np.cos(np.pi * t * (1 + e)), 2 * t - 1 + 0.3 * e], axis=2
        ).astype(np.float32)
        self.colours = np.array([[220, 40, 40], [40, 40, 220], [40, 200, 40]], dtype=np.float32)[:n_episodes]

    def stats(self) -> dict:
        flat = self.actions.reshape(-1, 3)
        state = np.concatenate([flat, np.linspace(0, 1, len(flat))[:, None]], 1)
        return {
            OBS_STATE: {"mean": state.mean(0).tolist(), "std": state.std(0).tolist()},
            ACTION: {"mean": flat.mean(0).tolist(), "std": flat.std(0).tolist()},
        }

    def batch(self, frames: list[tuple[int, int]], seed: int, noise: float = 0.02) -> dict:
        """frames: (episode, t) pairs -> a policy batch."""
        rng = np.random.default_rng(seed)
        b, k, s = len(frames), self.k, self.size
        images = np.zeros((b, 3, s, s), np.float32)
        state = np.zeros((b, 4), np.float32)
        action = np.zeros((b, k, 3), np.float32)
        is_pad = np.ones((b, k), bool)
        for j, (e, t) in enumerate(frames):
            images[j] = self.colours[e][:, None, None] * 0.5
            width = int(round(s * (t + 1) / self.T))
            images[j, :, : s // 4, :width] = 255.0  # progress bar along the top
            state[j, :3] = self.actions[e, t]
            state[j, 3] = t / self.T
            n_valid = min(k, self.T - t)
            action[j, :n_valid] = self.actions[e, t : t + n_valid]
            is_pad[j, :n_valid] = False
        images = np.clip(images + rng.normal(0, 255 * noise, images.shape), 0, 255).astype(np.uint8)
        state = state + rng.normal(0, noise, state.shape).astype(np.float32)
        out = {image_key(cam): torch.from_numpy(images.copy()) for cam in self.cameras}
        out.update(
            {
                OBS_STATE: torch.from_numpy(state),
                ACTION: torch.from_numpy(action),
                "action_is_pad": torch.from_numpy(is_pad),
                TASK: [TASKS[e] for e, _ in frames],
            }
        )
        return out

    def focus_batch(self, frames: list[tuple[int, int]], seed: int) -> dict:
        """`batch` plus the focus targets the training set adds from segment output: a square per slot, positions."""
        from data.keys import FOCUS_POSITIONS, FOCUS_PRESENT, focus_mask_key

        out = self.batch(frames, seed)
        b, s = len(frames), self.size
        masks = torch.zeros(b, 2, s, s, dtype=torch.uint8)
        masks[:, 0, 10:20, 30:40] = 1
        masks[:, 1, 40:50, 5:15] = 1
        out[FOCUS_POSITIONS] = torch.tensor([[0.1, 0.2, 0.02], [-0.1, 0.0, 0.01]]).expand(b, 2, 3).clone()
        out[FOCUS_PRESENT] = torch.ones(b, 2, dtype=torch.bool)
        for cam in self.cameras:
            out[focus_mask_key(cam)] = masks
        return out


@pytest.fixture
def episodes() -> SyntheticEpisodes:
    return SyntheticEpisodes()


@pytest.fixture
def make_episodes():
    """make_episodes(**kw) -> SyntheticEpisodes(**kw) (conftest cannot be imported under --import-mode=importlib)."""
    return SyntheticEpisodes

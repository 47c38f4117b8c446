"""One evaluation episode's record (EpisodeResult): what `rollout` makes and every metric is computed from. Its own
module, so that the rollout that makes it and the metrics that read it do not import each other."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass
class EpisodeResult:
    """One rollout. Per-step arrays: index t is control step t (T steps); `ee` has T + 1 rows (the reset
    observation first): the end effector's measured position (m) at the dims `ee_dims` of the state, which are also
    its target's in the actions; both None where the env declares no end effector (evaluation.envs.
    end_effector_dims). actions (T, D); replanned, success (T,) bool; subtask (T,) int (sub-task of the action);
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
    ee: np.ndarray | None
    actions: np.ndarray
    replanned: np.ndarray
    subtask: np.ndarray
    success_steps: np.ndarray
    latency: np.ndarray
    forward_latency: np.ndarray
    # Video episodes: (top-camera RGB (H, W, 3) uint8, overlay lines, success so far) per frame; the overlay is
    # drawn (upscaled) only when the video is written, so results stay small to send between processes.
    frames: list[tuple[np.ndarray, list[str], bool]] | None = None
    # eval.localisation: one record per policy call (evaluation/localisation.py: localisation_record).
    localisation: list[dict[str, Any]] | None = None
    # Switches to the next sub-task before the env had seen the current one succeed (paper 003's premature
    # switches): the checker or the clock moved on too early.
    false_switches: int = 0
    ee_dims: tuple[int, ...] | None = (0, 1, 2)

    @property
    def steps(self) -> int:
        return len(self.actions)

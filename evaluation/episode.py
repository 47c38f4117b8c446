"""One evaluation episode's record (EpisodeResult): what `rollout` makes and every metric is computed from. Its own
module, so that the rollout that makes it and the metrics that read it do not import each other."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

GRIPPER_SHUT = 0.5  # a gripper command above this closes the jaws (0 open .. 1 closed)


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
    gripper_dim: int | None = None  # the action's gripper command (evaluation.envs.gripper_command_dim)

    @property
    def closes(self) -> int | None:
        """How often the policy commanded the gripper shut (the command crossing 0.5 from open; the episode starts
        open), None where the env declares no gripper command. More closes than the plan has grasps: a re-grasp
        after a miss (issue 25's recovery)."""
        if self.gripper_dim is None or not len(self.actions):
            return None
        shut = np.asarray(self.actions)[:, self.gripper_dim] > GRIPPER_SHUT
        return int(np.count_nonzero(shut & ~np.r_[False, shut[:-1]]))

    @property
    def regrasped(self) -> bool:
        """The policy closed the gripper more often than its plan has grasp sub-tasks (a second try at a grasp)."""
        closes = self.closes
        return closes is not None and closes > sum(kind == "grasp" for kind in self.kinds)

    @property
    def steps(self) -> int:
        return len(self.actions)

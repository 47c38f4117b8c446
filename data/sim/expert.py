"""Scripted, noisy expert: a waypoint state machine per sub-task, reading privileged positions.

grasp:  above the object -> descend -> close -> lift
place:  carry above the destination -> lower -> open -> retreat
With `miss_offset` the first grasp misses on purpose, then recovers (recorded misses, issue 25):
        above the object -> descend beside it -> close on nothing -> reopen -> rise -> the grasp above
Demonstrations never miss, so a policy that closes its gripper a few cm off the object has never seen what to do next
(it was seen keeping the closed gripper for ever). DART (Laskey et al., 2017) records an expert's corrections from the
states its own disturbed execution reaches; here the disturbance is a whole miss, and the frames of the miss itself
(`in_miss`) are left out of the training set's chunk starts (data/training/chunk_columns.py), so the miss's actions
are never a label and what is learnt is the recovery: reopen, rise, find the object where it really is.
The sub-task label of each step comes from this script (which phase it is in), never from the
success checks, so success labels stay an independent judgement of the physics.
"""

import math

import numpy as np

from data.sim.env import EE_HIGH, EE_LOW, TabletopEnv
from data.sim.palette import RECEPTACLES

HOVER_Z = 0.10  # m, travel height of the grasp point: carried objects clear 5 cm tall clutter
SPEED = 0.15  # m/s, bounded setpoint speed
DROP_CLEARANCE = 0.01  # m between a carried object's bottom and its support when releasing
REACH_TOL = 0.008  # m, end-effector distance at which a motion phase counts as done
PHASE_TIMEOUT_S = 3.0  # a motion phase that cannot converge (e.g. blocked) moves on anyway
CLOSE_S, OPEN_S, SETTLE_S = 0.4, 0.3, 0.3
# Noise at noise=1 (standard deviations, m): per-phase waypoint offset and per-step action jitter.
WAYPOINT_XY_STD, WAYPOINT_XY_CLIP = 0.004, 0.008
WAYPOINT_Z_STD, WAYPOINT_Z_CLIP = 0.002, 0.004
ACTION_STD = 0.0015
GRIPPER_STD = 0.03

_GRASP_PHASES = ("above", "descend", "close", "lift")
# The recorded miss before the first grasp (see the module docstring): a descent beside the object, a close on nothing,
# then reopen and rise to the travel height before the grasp's own phases.
_MISS_PHASES = ("above", "miss_descend", "miss_close", "reopen", "rise")
_MISS_FRAMES = ("miss_descend", "miss_close")
_PLACE_PHASES = ("carry", "lower", "open", "retreat")


class ScriptedExpert:
    """``act() -> (action (4,) float32, subtask_index int, done bool)``; call ``reset()`` after
    every ``env.reset()``. ``noise`` scales all noise (0 = noiseless). ``miss_offset``: (x, y) m from the object
    where the first grasp of the episode closes on purpose before it recovers (None: no miss); ``in_miss`` is True
    while the action just returned belongs to that miss."""

    def __init__(self, env: TabletopEnv, rng: np.random.Generator | None = None, noise: float = 1.0,
                 miss_offset: tuple[float, float] | None = None):
        if noise < 0:
            raise ValueError(f"noise={noise!r} is invalid; allowed: a float >= 0")
        self.env = env
        self.rng = rng if rng is not None else np.random.default_rng()
        self.noise = float(noise)
        self.miss_offset = None if miss_offset is None else np.asarray(miss_offset, dtype=np.float64)
        self.in_miss = False

    def reset(self) -> None:
        if self.env.task_spec is None:
            raise RuntimeError("ScriptedExpert.reset() needs env.reset() first")
        self.plan = [(i, phase) for i, st in enumerate(self.env.task_spec.subtasks)
                     for phase in (_GRASP_PHASES if st.kind == "grasp" else _PLACE_PHASES)]
        if self.miss_offset is not None:
            first = next((n for n, (_, phase) in enumerate(self.plan) if phase == "above"), None)
            if first is not None:
                self.plan[first:first] = [(self.plan[first][0], phase) for phase in _MISS_PHASES]
        self.in_miss = False
        self.setpoint = self.env.ee_position()
        self.gripper = 0.0
        self.settle_left = math.ceil(SETTLE_S * self.env.control_hz)
        self._enter(0)

    def act(self) -> tuple[np.ndarray, int, bool]:
        if self.phase_index >= len(self.plan):
            self.settle_left -= 1
            return self._action(), len(self.env.task_spec.subtasks) - 1, self.settle_left <= 0
        subtask_index, phase = self.plan[self.phase_index]
        self.phase_steps += 1
        self.in_miss = phase in _MISS_FRAMES
        if phase in ("close", "open", "miss_close", "reopen"):
            self.gripper = 1.0 if phase in ("close", "miss_close") else 0.0
            if self.phase_steps >= self.hold_steps:
                self._enter(self.phase_index + 1)
        else:
            waypoint = self._waypoint(phase)
            self.setpoint = self.setpoint + _clip_norm(waypoint - self.setpoint,
                                                       SPEED / self.env.control_hz)
            reached = np.linalg.norm(self.env.ee_position() - waypoint) < REACH_TOL
            if reached or self.phase_steps >= PHASE_TIMEOUT_S * self.env.control_hz:
                self._enter(self.phase_index + 1)
        return self._action(), subtask_index, False

    # ------------------------------------------------------------------ internals
    def _enter(self, index: int) -> None:
        self.phase_index = index
        self.phase_steps = 0
        self.xy_noise = self._clipped_normal(WAYPOINT_XY_STD, WAYPOINT_XY_CLIP, 2)
        self.z_noise = float(self._clipped_normal(WAYPOINT_Z_STD, WAYPOINT_Z_CLIP, 1)[0])
        self.hold_steps = 0
        if index < len(self.plan):
            seconds = CLOSE_S if self.plan[index][1] in ("close", "miss_close") else OPEN_S
            extra = int(self.rng.integers(0, 2)) if self.noise > 0 else 0  # timing jitter
            self.hold_steps = math.ceil(seconds * self.env.control_hz) + extra
            self._grip_offset = None  # ee - object offset, measured when a place starts lowering

    def _waypoint(self, phase: str) -> np.ndarray:
        env = self.env
        subtask = env.task_spec.subtasks[self.plan[self.phase_index][0]]
        target_id, related_id = subtask.objects
        positions = env.object_positions().astype(np.float64)
        ee = env.ee_position()
        target = env.objects[target_id - 1]
        obj = positions[target_id - 1]
        if phase == "above":
            return np.array([*(obj[:2] + self.xy_noise), HOVER_Z + self.z_noise])
        if phase in ("descend", "miss_descend"):
            # Grasp at the object's centre height, never below the table clearance.
            xy = obj[:2] + self.xy_noise + (self.miss_offset if phase == "miss_descend" else 0.0)
            return np.array([*xy, max(obj[2] + self.z_noise, EE_LOW[2])])
        if phase in ("lift", "retreat", "rise"):
            return np.array([*self.setpoint[:2], HOVER_Z + self.z_noise])
        support = env.objects[related_id - 1]
        support_pos = positions[related_id - 1]
        # Align the carried object (not the jaws) with the destination: it may sit off-centre.
        held_offset = ee - obj
        if phase == "carry":
            xy = support_pos[:2] + held_offset[:2] + self.xy_noise
            return np.array([*xy, HOVER_Z + self.z_noise])
        # lower
        if support.kind == "receptacle":
            surface = RECEPTACLES[support.shape].surface
        else:
            surface = support_pos[2] + 0.5 * support.size[2]
        if self._grip_offset is None:
            self._grip_offset = held_offset
        obj_z = surface + 0.5 * target.size[2] + DROP_CLEARANCE + self.z_noise
        xy = support_pos[:2] + self._grip_offset[:2] + self.xy_noise
        return np.array([*xy, max(obj_z + self._grip_offset[2], EE_LOW[2])])

    def _action(self) -> np.ndarray:
        xyz = self.setpoint + self.rng.normal(0.0, ACTION_STD * self.noise, 3)
        grip = self.gripper + self.rng.normal(0.0, GRIPPER_STD * self.noise)
        return np.append(np.clip(xyz, EE_LOW, EE_HIGH), np.clip(grip, 0, 1)).astype(np.float32)

    def _clipped_normal(self, std: float, clip: float, n: int) -> np.ndarray:
        return np.clip(self.rng.normal(0.0, std * self.noise, n), -clip, clip)


def _clip_norm(vector: np.ndarray, limit: float) -> np.ndarray:
    norm = np.linalg.norm(vector)
    return vector if norm <= limit else vector * (limit / norm)

"""The transfer-cube adapter env: gym-aloha's joint-controlled task, observed in the pipeline's keys.

What is gym-aloha's: the MJCF scene, the physics and control period (dm_control, 50 Hz), the start pose, the cube's
layout rule (`reset(seed=s)` puts the cube where gym-aloha's AlohaTransferCube-v0 does), the action layout (14
absolute joint targets, grippers normalised 0 closed .. 1 open) and the reward that judges success (4 = the left
gripper holds the cube off the table; `terminated` then, as in gym-aloha). What is ours: the cameras are rendered at
the policy's size with one renderer and without shadows (gym-aloha renders three 480x640 views a step), the
observation is `observation.images.<cam>` + `observation.state` (the 14 joint positions), and `info` carries the
cube's segmentation (`masks`, the gripper arms as ROBOT_INSTANCE) and position for diagnostics, never for a policy.

`shift` re-colours gym-aloha's own scene for evaluation under visual shift: `table` (a wooden table top instead of
its dark grey), `lighting` (warm, dimmer, side-on lights), `all` (both). Demonstrations are recorded `clean`.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from data.aloha.limits import CAMERAS, SHIFTS
from data.aloha.physics import (
    CUBE_GEOM,
    EPISODE_STEPS,
    FPS,
    contact_reward,
    cube_pose,
    cube_position,
    make_task_env,
    reset_task_env,
)
from data.keys import OBS_STATE, ROBOT_INSTANCE, image_key

ENV_ID = "objmask/AlohaTransferCube-v0"
INSTRUCTION = "pick up the red cube with the right arm and hand it to the left arm"
# (kind, instruction) of the two sub-tasks the expert's labels mark: the grasp ends when the right gripper has shut.
SUBTASKS = (("grasp", "grasp the red cube with the right arm"), ("place", "hand the red cube to the left arm"))
CUBE_INSTANCE = 1
STATE_DIM = ACTION_DIM = 14
LIFTED_REWARD, SUCCESS_REWARD = 2, 4
# Shift values (training never sees them): gym-aloha's table is rgba 0.2 0.2 0.2; its three lights are 0.3 grey.
TABLE_RGBA = (0.55, 0.38, 0.22, 1.0)
LIGHT_DIFFUSE = (0.45, 0.33, 0.18)
LIGHT_DIR = ((0.8, 0.2, -0.4), (-0.6, 0.6, -0.5), (0.2, -0.9, -0.4))
HEADLIGHT_AMBIENT = (0.22, 0.2, 0.18)


class AlohaTransferCubeEnv(gym.Env):
    """Observations {image_key(cam): (H, W, 3) uint8, OBS_STATE: (14,) float32}; action (14,) joint targets.
    Info: success, reward, subtask_success [cube lifted by the right arm, handed over] (latched), plan, instruction,
    masks {cam: (H, W) uint8: 1 = cube, ROBOT_INSTANCE = the arms} if render_masks, object_positions (1, 3)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": FPS}

    def __init__(self, cameras: tuple[str, ...] = ("top",), height: int = 96, width: int = 128,
                 shift: str = "clean", render_masks: bool = True, max_steps: int = EPISODE_STEPS):
        cameras = tuple(cameras)
        if not cameras or any(c not in CAMERAS for c in cameras) or len(set(cameras)) < len(cameras):
            raise ValueError(f"cameras={cameras!r} is invalid; allowed: a non-empty subset of {CAMERAS}")
        if shift not in SHIFTS:
            raise ValueError(f"shift={shift!r} is not an aloha shift; allowed: {', '.join(SHIFTS)}")
        for name, value in (("height", height), ("width", width), ("max_steps", max_steps)):
            if not (isinstance(value, (int, np.integer)) and value >= 1):
                raise ValueError(f"{name}={value!r} must be a positive integer")
        from data.sim.mujoco_gl import mujoco  # picks the GL backend before dm_control renders anything
        from data.sim.render import SceneRenderer

        self.cameras, self.height, self.width, self.shift = cameras, int(height), int(width), shift
        self.render_masks, self.max_steps, self.control_hz = bool(render_masks), int(max_steps), FPS
        self._task_env = make_task_env()
        physics = self._task_env.physics
        model = physics.model.ptr
        _apply_shift(model, shift, mujoco)
        self._geom_instance = _geom_instances(model, mujoco)
        self._renderer = SceneRenderer(self.height, self.width, shadows=False)
        self._renderer.bind(model)
        self.action_space = gym.spaces.Box(-np.pi, np.pi, (ACTION_DIM,), np.float32)
        spaces = {image_key(c): gym.spaces.Box(0, 255, (self.height, self.width, 3), np.uint8) for c in cameras}
        spaces[OBS_STATE] = gym.spaces.Box(-np.inf, np.inf, (STATE_DIM,), np.float32)
        self.observation_space = gym.spaces.Dict(spaces)
        self._t = 0
        self._lifted = self._success = False

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        step = reset_task_env(self._task_env, cube_pose(seed))
        self._t = 0
        self._lifted = self._success = False
        return self._observe(step.observation["qpos"], reward=0)

    def step(self, action):
        action = np.asarray(action, dtype=np.float64).reshape(-1)
        if action.shape != (ACTION_DIM,):
            raise ValueError(f"action has shape {action.shape}; the transfer-cube env takes ({ACTION_DIM},) joints")
        step = self._task_env.step(action)
        self._t += 1
        reward = contact_reward(self._task_env)
        obs, info = self._observe(step.observation["qpos"], reward)
        return obs, float(reward), reward == SUCCESS_REWARD, self._t >= self.max_steps, info

    def render(self):
        return self._render(self.cameras[0])[0]

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def _render(self, camera: str):
        return self._renderer.render(self._task_env.physics.data.ptr, camera,
                                     self._geom_instance if self.render_masks else None)

    def _observe(self, qpos, reward: int):
        self._lifted |= reward >= LIFTED_REWARD
        self._success |= reward == SUCCESS_REWARD
        obs, masks = {OBS_STATE: np.asarray(qpos, dtype=np.float32)}, {}
        for camera in self.cameras:
            obs[image_key(camera)], mask = self._render(camera)
            if mask is not None:
                masks[camera] = mask
        info = {
            "success": reward == SUCCESS_REWARD,
            "reward": reward,
            "subtask_success": [self._lifted, self._success],
            "plan": [text for _, text in SUBTASKS],
            "instruction": INSTRUCTION,
            "object_positions": cube_position(self._task_env.physics)[None].astype(np.float32),
        }
        if self.render_masks:
            info["masks"] = masks
        return obs, info


def _geom_instances(model, mujoco) -> np.ndarray:
    """(ngeom,) uint8 instance id per geom: the cube 1, every geom of the two arms ROBOT_INSTANCE, the rest 0."""
    ids = np.zeros(model.ngeom, np.uint8)
    for geom in range(model.ngeom):
        body = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, model.geom_bodyid[geom]) or ""
        if body.startswith("vx300s"):
            ids[geom] = ROBOT_INSTANCE
    ids[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, CUBE_GEOM)] = CUBE_INSTANCE
    return ids


def _apply_shift(model, shift: str, mujoco) -> None:
    if shift in ("table", "all"):
        model.geom_rgba[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "table")] = TABLE_RGBA
    if shift in ("lighting", "all"):
        for light, direction in enumerate(LIGHT_DIR[: model.nlight]):
            model.light_diffuse[light] = LIGHT_DIFFUSE
            model.light_dir[light] = np.asarray(direction) / np.linalg.norm(direction)
        model.vis.headlight.ambient[:] = HEADLIGHT_AMBIENT


if ENV_ID not in gym.registry:
    gym.register(ENV_ID, entry_point="data.aloha.env:AlohaTransferCubeEnv", max_episode_steps=EPISODE_STEPS)

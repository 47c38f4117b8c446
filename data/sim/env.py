"""Gymnasium environment: a cluttered tabletop and a floating parallel-jaw gripper.

Each reset draws a layout (task objects + distractors) and an appearance (visual shift) from two
independent streams of the reset seed, compiles a fresh MJCF model, and lets it settle.
"""

import math

import gymnasium as gym
import numpy as np

from data.keys import OBS_STATE, ROBOT_INSTANCE, image_key
from data.sim.limits import CAMERAS, RESOLUTION_RANGE
from data.sim.mujoco_gl import mujoco
from data.sim.render import SceneRenderer
from data.sim.scene import EE_Z_MIN, FINGER_OPEN, TIMESTEP, body_name, build_scene_xml
from data.sim.shifts import check_preset, sample_appearance
from data.sim.success import SuccessChecker
from data.sim.tasks import SceneObject, TaskSpec, add_lookalike, check_family, check_n_distractors, sample_task

# End-effector targets are clipped to this box (m); z_min keeps the pads off the table.
EE_LOW = np.array([-0.30, -0.25, EE_Z_MIN])
EE_HIGH = np.array([0.30, 0.25, 0.30])
HOME = np.array([0.0, -0.05, 0.16])
HOME_JITTER = 0.03  # m, uniform per axis, from the layout stream
# The mocap target moves at most this fast (m/s) towards the commanded position: a policy that
# outputs a far-away target gets a fast but physical motion instead of a teleport.
MAX_EE_SPEED = 1.0
# Episode budgets in seconds (converted with control_hz): ~2x the expert's typical duration.
EPISODE_SECONDS = {"pick_place": 15.0, "stack": 15.0, "two_pick_place": 30.0}
SETTLE_SECONDS = 0.1  # physics run after a reset so objects start at rest
RECOLOUR_STREAM = 3  # which distractor reset(options={'lookalike': True}) recolours (beside layout, shift)


class TabletopEnv(gym.Env):
    """Observations: ``{image_key(cam): (H, W, 3) uint8 for cam in cameras, OBS_STATE: (4,)
    float32}``, state = end-effector position (m, world) + gripper closure in [0, 1] (0 open).
    Action: (4,) float32, absolute end-effector target (x, y, z) in m (clipped to the workspace
    box ``EE_LOW``..``EE_HIGH``) + gripper command in [0, 1] (0 open, 1 closed).
    Info: ``masks`` {cam: (H, W) uint8 instance ids, the gripper ``ROBOT_INSTANCE``} if
    ``render_masks``, ``success`` bool,
    ``subtask_success`` list[bool] (latched: the sub-task's end state was reached at some step of
    this episode), ``object_positions`` (N, 3) float32 body positions of ``self.objects``."""

    # end_effector_xyz: the dims of observation.state that hold the gripper's position (m) and of the action that hold
    # its target; evaluation's chunk-boundary jumps and jerk read them (evaluation.envs.end_effector_dims).
    # gripper_command: the action's gripper dim (0 open .. 1 closed), from which evaluation counts an episode's closes
    # (evaluation.envs.gripper_command_dim; a second close is a re-grasp).
    metadata = {"render_modes": ["rgb_array"], "end_effector_xyz": (0, 1, 2), "gripper_command": 3}

    def __init__(self, task: str = "pick_place", n_distractors: int = 3, shift: str = "clean",
                 height: int = 96, width: int = 128, cameras: tuple[str, ...] = CAMERAS,
                 render_masks: bool = True, max_steps: int | None = None, control_hz: int = 10):
        check_family(task)
        check_n_distractors(n_distractors)
        check_preset(shift)
        for name, value in (("height", height), ("width", width)):
            if not (isinstance(value, (int, np.integer)) and
                    RESOLUTION_RANGE[0] <= value <= RESOLUTION_RANGE[1]):
                raise ValueError(f"{name}={value!r} is out of range; allowed: integers "
                                 f"{RESOLUTION_RANGE[0]}..{RESOLUTION_RANGE[1]}")
        cameras = tuple(cameras)
        if not cameras or any(c not in CAMERAS for c in cameras) or len(set(cameras)) < len(cameras):
            raise ValueError(f"cameras={cameras!r} is invalid; allowed: a non-empty subset of "
                             f"{CAMERAS} without repeats")
        substeps = 1.0 / (control_hz * TIMESTEP) if control_hz > 0 else 0.0
        if not (isinstance(control_hz, (int, np.integer)) and substeps >= 1 and substeps.is_integer()):
            raise ValueError(f"control_hz={control_hz!r} is invalid; allowed: integers that divide "
                             f"{round(1 / TIMESTEP)} (the physics rate), e.g. 5, 10, 20, 25, 50")
        if max_steps is not None and not (isinstance(max_steps, (int, np.integer)) and max_steps > 0):
            raise ValueError(f"max_steps={max_steps!r} is invalid; allowed: None or a positive integer")

        self.task = task
        self.n_distractors = int(n_distractors)
        self.shift = shift
        self.height, self.width = int(height), int(width)
        self.cameras = cameras
        self.render_masks = bool(render_masks)
        self.control_hz = int(control_hz)
        self.fps = self.control_hz
        self.n_substeps = int(substeps)
        self.max_steps = int(max_steps) if max_steps is not None else math.ceil(
            EPISODE_SECONDS[task] * control_hz)

        self.action_space = gym.spaces.Box(
            low=np.append(EE_LOW, 0.0).astype(np.float32),
            high=np.append(EE_HIGH, 1.0).astype(np.float32), dtype=np.float32)
        spaces = {image_key(c): gym.spaces.Box(0, 255, (self.height, self.width, 3), np.uint8)
                  for c in cameras}
        # The measured end effector can overshoot the clipping box a little (weld lag, pushes).
        spaces[OBS_STATE] = gym.spaces.Box(np.append(EE_LOW - 0.1, 0.0).astype(np.float32),
                                           np.append(EE_HIGH + 0.1, 1.0).astype(np.float32))
        self.observation_space = gym.spaces.Dict(spaces)

        self._renderer = SceneRenderer(self.height, self.width)
        self.model: mujoco.MjModel | None = None
        self.data: mujoco.MjData | None = None
        self.task_spec: TaskSpec | None = None
        self.objects: list[SceneObject] = []
        self.appearance = None  # shifts.Appearance of the current episode
        self.episode_seed: int | None = None
        self.lookalike: SceneObject | None = None  # the distractor a reset recoloured (options['lookalike'])

    # ------------------------------------------------------------------ gymnasium API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        options = dict(options or {})
        lookalike = bool(options.pop("lookalike", False))
        if options:
            raise ValueError(f"options={options!r} is not supported; allowed: None, {{}} or {{'lookalike': bool}}")
        super().reset(seed=seed)
        # Without a seed, continue the env's own stream (gymnasium semantics), still through one
        # integer so that every episode can be replayed from `episode_seed`.
        self.episode_seed = int(seed) if seed is not None else int(self.np_random.integers(2**62))
        layout_seq, shift_seq = np.random.SeedSequence(self.episode_seed).spawn(2)
        layout_rng, shift_rng = np.random.default_rng(layout_seq), np.random.default_rng(shift_seq)

        self.task_spec, self.objects = sample_task(self.task, self.n_distractors, layout_rng)
        # A look-alike (collect.lookalikes): one distractor recoloured, from a stream of its own, so that everything
        # else of the layout, its looks and the expert's plan are those of the same seed without it.
        self.lookalike = None
        if lookalike:
            lookalike_rng = np.random.default_rng(np.random.SeedSequence([self.episode_seed, RECOLOUR_STREAM]))
            self.lookalike = add_lookalike(self.objects, lookalike_rng)
        home = HOME + layout_rng.uniform(-HOME_JITTER, HOME_JITTER, 3)
        self.appearance = sample_appearance(self.shift, shift_rng, self.objects)
        xml = build_scene_xml(self.objects, self.appearance, home, self.height, self.width)
        self.model = mujoco.MjModel.from_xml_string(xml)
        self.data = mujoco.MjData(self.model)
        self._index_model()
        self._renderer.bind(self.model)

        self.data.ctrl[:] = FINGER_OPEN
        mujoco.mj_forward(self.model, self.data)
        for _ in range(round(SETTLE_SECONDS / TIMESTEP)):
            mujoco.mj_step(self.model, self.data)
        self._steps = 0
        self._achieved = [False] * len(self.task_spec.subtasks)
        return self._observe()

    def step(self, action):
        if self.data is None:
            raise RuntimeError("step() called before reset()")
        action = np.asarray(action, dtype=np.float64).reshape(-1)
        if action.shape != (4,) or not np.all(np.isfinite(action)):
            raise ValueError(f"action={action!r} is invalid; allowed: 4 finite floats "
                             "(x, y, z in m, gripper in [0, 1])")
        target = np.clip(action[:3], EE_LOW, EE_HIGH)
        self.data.ctrl[:] = FINGER_OPEN * (1.0 - np.clip(action[3], 0.0, 1.0))
        start = self.data.mocap_pos[0].copy()
        move = target - start
        limit = MAX_EE_SPEED / self.control_hz
        if np.linalg.norm(move) > limit:
            move *= limit / np.linalg.norm(move)
        # Spread the motion over the control period: a jump per step would jerk the weld.
        for k in range(1, self.n_substeps + 1):
            self.data.mocap_pos[0] = start + move * (k / self.n_substeps)
            mujoco.mj_step(self.model, self.data)
        self._steps += 1
        obs, info = self._observe()
        reward = float(info["success"])
        truncated = self._steps >= self.max_steps and not info["success"]
        return obs, reward, bool(info["success"]), bool(truncated), info

    def render(self):
        """Top-camera RGB (H, W, 3) uint8 (``render_mode`` "rgb_array")."""
        return self._renderer.render(self.data, "top")[0]

    def render_camera(self, camera: str) -> tuple[np.ndarray, np.ndarray]:
        """RGB (H, W, 3) uint8 and instance mask (H, W) uint8 of ``camera`` ("top" | "wrist") in
        the current state, whatever ``cameras``/``render_masks`` say."""
        if camera not in CAMERAS:
            raise ValueError(f"camera={camera!r} is unknown; allowed values: {', '.join(CAMERAS)}")
        return self._renderer.render(self.data, camera, self._geom_mask_id)

    def close(self):
        self._renderer.close()
        super().close()

    # ------------------------------------------------------------------ privileged accessors
    def ee_position(self) -> np.ndarray:
        """(3,) measured end-effector (grasp point) position, m."""
        return self.data.xpos[self._gripper_body].copy()

    def gripper_closure(self) -> float:
        """0 = fully open, 1 = fully closed, from the finger joints."""
        opening = self.data.qpos[self._finger_qpos].sum() / (2 * FINGER_OPEN)
        return float(np.clip(1.0 - opening, 0.0, 1.0))

    def object_positions(self) -> np.ndarray:
        """(N, 3) float32 body positions of ``self.objects`` (row i = instance id i + 1), m."""
        return self.data.xpos[self._object_bodies].astype(np.float32)

    def subtask_state(self) -> list[bool]:
        """Whether each sub-task's end condition holds right now (not latched)."""
        return self._checker.evaluate(self.data)

    # ------------------------------------------------------------------ internals
    def _index_model(self) -> None:
        m = self.model
        self._gripper_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "gripper")
        self._finger_qpos = np.array([m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)]
                                      for j in ("finger_left", "finger_right")])
        self._object_bodies = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, body_name(o))
                                        for o in self.objects])
        # A bowl is many geoms but one instance: map every geom of an object's body to its id.
        body_instance = np.zeros(m.nbody, np.uint8)
        body_instance[self._object_bodies] = [o.instance_id for o in self.objects]
        self._geom_instance = body_instance[m.geom_bodyid]
        # The masks also mark the gripper (ROBOT_INSTANCE), so augmentation can keep it; the success checker
        # reads objects only.
        robot = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in ("gripper", "finger_left", "finger_right")]
        body_mask_id = body_instance.copy()
        body_mask_id[robot] = ROBOT_INSTANCE
        self._geom_mask_id = body_mask_id[m.geom_bodyid]
        pads = tuple(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, g) for g in ("pad_left", "pad_right"))
        self._checker = SuccessChecker(m, self.objects, self.task_spec.subtasks,
                                       list(self._object_bodies), self._geom_instance, pads)

    def _observe(self):
        obs, masks = {}, {}
        for camera in self.cameras:
            rgb, mask = self._renderer.render(
                self.data, camera, self._geom_mask_id if self.render_masks else None)
            obs[image_key(camera)] = rgb
            if self.render_masks:
                masks[camera] = mask
        obs[OBS_STATE] = np.append(self.ee_position(), self.gripper_closure()).astype(np.float32)
        now = self.subtask_state()
        self._achieved = [a or n for a, n in zip(self._achieved, now, strict=True)]
        places = [n for n, st in zip(now, self.task_spec.subtasks, strict=True) if st.kind == "place"]
        info = {"success": bool(all(places)), "subtask_success": list(self._achieved),
                "object_positions": self.object_positions()}
        if self.render_masks:
            info["masks"] = masks
        return obs, info

"""gym-aloha's transfer-cube task on dm_control physics: the joint-controlled task (what a policy drives and what
judges success) and the end-effector (mocap) one the scripted expert plans in.

Both are gym-aloha's own classes and MJCF assets; what changes is only what they observe. gym-aloha's tasks render
three cameras at 480x640 on every step (~0.2-0.6 s a step under OSMesa here); ours observe the joints alone and the
adapter (env.py) renders the policy's cameras at its size.
"""

from __future__ import annotations

import collections
import functools

import numpy as np

from data.aloha import require_aloha

# gym-aloha's control period (DT = 0.02 s) and episode length (400 steps, LeRobot's aloha evaluation budget).
FPS = 50
EPISODE_STEPS = 400
CUBE_GEOM = "red_box"
WELD_SOLIMP = (0.95, 0.99, 0.001)


@functools.cache  # one pair of classes per process, not a new pair for every env
def _task_classes():
    require_aloha()
    from gym_aloha.tasks.sim import TransferCubeTask
    from gym_aloha.tasks.sim_end_effector import TransferCubeEndEffectorTask

    class JointTask(TransferCubeTask):
        """gym-aloha's joint-position transfer-cube task; the cube's pose comes from `cube_pose` (set before reset)
        instead of the module-level BOX_POSE global, and the observation is the joints only."""

        cube_pose: np.ndarray | None = None

        def initialize_episode(self, physics):
            from gym_aloha.tasks import sim

            sim.BOX_POSE[0] = self.cube_pose  # read by TransferCubeTask.initialize_episode
            super().initialize_episode(physics)

        def get_observation(self, physics):
            return collections.OrderedDict(qpos=self.get_qpos(physics))

    class EndEffectorTask(TransferCubeEndEffectorTask):
        """gym-aloha's mocap transfer-cube task with a given cube pose (its own draws an unseeded one)."""

        cube_pose: np.ndarray | None = None

        def initialize_episode(self, physics):
            self.initialize_robots(physics)
            joint = physics.model.name2id("red_box_joint", "joint")
            start = physics.model.jnt_qposadr[joint]
            physics.data.qpos[start : start + 7] = self.cube_pose
            weld_grippers_at_rest(physics)
            super(TransferCubeEndEffectorTask, self).initialize_episode(physics)

        def get_observation(self, physics):
            return collections.OrderedDict(
                qpos=self.get_qpos(physics),
                gripper_ctrl=physics.data.ctrl.copy(),
                mocap_pose_left=np.concatenate([physics.data.mocap_pos[0], physics.data.mocap_quat[0]]),
                mocap_pose_right=np.concatenate([physics.data.mocap_pos[1], physics.data.mocap_quat[1]]),
            )

    return JointTask, EndEffectorTask


def make_task_env(end_effector: bool = False):
    """A dm_control `control.Environment` of the transfer-cube task (joint control, or mocap for the expert)."""
    require_aloha()
    from data.sim.gl import ensure_gl

    ensure_gl()  # dm_control reads MUJOCO_GL at its import, as MuJoCo does
    from dm_control import mujoco as dm_mujoco
    from dm_control.rl import control
    from gym_aloha.constants import ASSETS_DIR, DT

    joint_task, ee_task = _task_classes()
    name = "bimanual_viperx_end_effector_transfer_cube.xml" if end_effector else "bimanual_viperx_transfer_cube.xml"
    physics = dm_mujoco.Physics.from_xml_path(str(ASSETS_DIR / name))
    task = ee_task() if end_effector else joint_task()
    return control.Environment(physics, task, float("inf"), control_timestep=DT, flat_observation=False)


def weld_grippers_at_rest(physics) -> None:
    """Make each mocap weld hold its gripper_link where it is now, relative to the mocap's current pose (call with
    the arms and mocaps at their start poses). The MJCF gives the welds no `relpose`, and MuJoCo 3 then keeps the
    bodies' offset at the model's reference pose (every joint 0, the arms stretched out): measured, the grippers
    trailed their targets by up to 13 cm and turned about them (gym-aloha's own factory refuses its end-effector
    tasks). eq_data of a weld: anchor (3), position of body2 in body1's frame (3), its quaternion (4), ..."""
    from dm_control.mujoco.wrapper.mjbindings import mjlib

    physics.forward()
    for i in range(physics.model.neq):
        body1, body2 = physics.model.eq_obj1id[i], physics.model.eq_obj2id[i]
        p1, p2 = physics.data.xpos[body1], physics.data.xpos[body2]
        q1, q2 = physics.data.xquat[body1], physics.data.xquat[body2]
        inverse = np.zeros(4)
        mjlib.mju_negQuat(inverse, q1)
        relative = np.zeros(4)
        mjlib.mju_mulQuat(relative, inverse, q2)
        offset = np.zeros(3)
        mjlib.mju_rotVecQuat(offset, p2 - p1, inverse)
        physics.model.eq_data[i, 3:6] = offset
        physics.model.eq_data[i, 6:10] = relative
        # The MJCF's solimp (0.25 0.25) lets gravity sag the grippers 3-5 cm below their targets and trail them in
        # motion, so a hand-over misses by the sag of two arms; near-rigid welds track within millimetres.
        physics.model.eq_solimp[i, :3] = WELD_SOLIMP


def cube_pose(seed: int | None) -> np.ndarray:
    """The cube's start pose (xyz, quat wxyz) of layout `seed`: gym-aloha's own rule, so that seed s is the layout
    gym-aloha's AlohaTransferCube-v0 draws for reset(seed=s)."""
    require_aloha()
    from gym_aloha.utils import sample_box_pose

    return np.asarray(sample_box_pose(seed), dtype=np.float64)


def reset_task_env(env, pose: np.ndarray):
    env.task.cube_pose = np.asarray(pose, dtype=np.float64)
    return env.reset()


def contact_reward(env) -> int:
    """gym-aloha's reward of the current state: 4 = the left gripper holds the cube off the table (success)."""
    return int(env.task.get_reward(env.physics))


def cube_position(physics) -> np.ndarray:
    return np.asarray(physics.named.data.geom_xpos[CUBE_GEOM], dtype=np.float64).copy()

"""Scripted bimanual expert for transfer-cube: waypoints for each gripper, planned in the mocap (end-effector) task,
then replayed as joint positions in the joint task, which is what a policy drives and what judges success.

The schedule follows the scripted policy of the ACT paper's simulated transfer-cube task (Zhao et al. 2023): the right
arm descends on the cube with its gripper pitched, grasps and lifts it to a meeting point in the middle; the left arm
comes in rotated so that its fingers close across the cube, grasps, and the right arm lets go. The times, offsets and
the fingertip frame are ours, chosen by running it. Noise (per episode, seeded) moves the meeting point and the approach
heights by a few millimetres so that the demonstrations are not one trajectory translated with the cube.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from data.aloha.physics import EPISODE_STEPS, contact_reward, cube_position, make_task_env, reset_task_env

OPEN, CLOSED = 1.0, 0.0  # gym-aloha's normalised gripper command
MEET = np.array([0.0, 0.5, 0.25])  # m, where the cube changes hands, between the fingertips (above the centre line)
CUBE_HALF = 0.02  # m, the cube's half size: it rests with its centre this high
RIGHT_CLOSED_AT = 150  # steps: the right gripper has shut on the cube
LIFT_AT = 180  # the labels' first hand-over frame: the right arm has closed and lifted the cube ~6 cm
LEFT_CLOSED_AT = 310  # the left gripper has shut on the carried cube; the right opens over the next 30 steps
NOISE_STD, NOISE_CLIP = 0.004, 0.008  # m, at noise=1
HANDOVER_PLAN_AT = 230  # step at which the left arm's approach is re-planned around where the cube is held
RECEIVE_DEPTH = 0.008  # m, the left pads' point this far short of the cube's centre
PAD_REACH = 0.025  # m, from the fingers' centroids to the point between their pads


@dataclass(frozen=True)
class Waypoint:
    """Where the point between an arm's finger pads should be at step t, the gripper's rotation from its start
    orientation (world frame, wxyz), and the gripper command."""

    t: int
    tcp: np.ndarray
    turn: np.ndarray
    gripper: float


@dataclass(frozen=True)
class ArmFrame:
    """What turns a fingertip waypoint into a mocap command, read from the physics at reset."""

    start_tcp: np.ndarray  # the fingertips' midpoint at reset (world)
    start_quat: np.ndarray  # the gripper_link's orientation at reset
    tcp_in_gripper: np.ndarray  # the fingertips' midpoint in the gripper_link frame
    gripper_in_mocap: np.ndarray  # the weld's offset of gripper_link in the mocap frame

    def mocap(self, tcp: np.ndarray, turn: np.ndarray) -> np.ndarray:
        """(7,) mocap position and quaternion that put the fingertips' midpoint at `tcp`, turned by `turn`."""
        gripper_quat = quat_mul(turn, self.start_quat)
        gripper_pos = tcp - quat_rotate(gripper_quat, self.tcp_in_gripper)
        # The mocap started at identity orientation, so the weld holds gripper = turn * start: the mocap's own
        # orientation is `turn`.
        return np.concatenate([gripper_pos - quat_rotate(turn, self.gripper_in_mocap), turn])


IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def quat_about(axis, degrees: float) -> np.ndarray:
    axis = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    half = np.radians(degrees) / 2
    return np.concatenate([[np.cos(half)], np.sin(half) * axis])


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array([
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    ])


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    w, x, y, z = q
    matrix = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])
    return matrix @ np.asarray(v, dtype=np.float64)


def plan_waypoints(cube_xyz: np.ndarray, left: ArmFrame, right: ArmFrame, rng: np.random.Generator,
                   noise: float) -> tuple[list[Waypoint], list[Waypoint]]:
    """(left, right) fingertip waypoints of one episode for a cube resting at `cube_xyz` (its x, y)."""

    def jitter() -> np.ndarray:
        return np.clip(rng.normal(0.0, NOISE_STD * noise, 3), -NOISE_CLIP * noise, NOISE_CLIP * noise)

    cube = np.array([cube_xyz[0], cube_xyz[1], CUBE_HALF])
    meet = MEET + jitter()
    pick = quat_about([0, 1, 0], -60)  # the right gripper pitched down onto the cube
    grasp = cube + jitter() * np.array([0.5, 0.5, 0.0])
    right_wp = [
        Waypoint(0, right.start_tcp, IDENTITY, OPEN),
        Waypoint(80, cube + np.array([0.0, 0.0, 0.06]) + jitter(), pick, OPEN),
        Waypoint(120, grasp, pick, OPEN),
        Waypoint(RIGHT_CLOSED_AT, grasp, pick, CLOSED),
        Waypoint(220, meet, pick, CLOSED),
        Waypoint(LEFT_CLOSED_AT + 10, meet, pick, CLOSED),
        Waypoint(LEFT_CLOSED_AT + 30, meet, pick, OPEN),
        Waypoint(EPISODE_STEPS, meet + np.array([0.08, 0.0, 0.03]), pick, OPEN),
    ]
    left_wp = [
        Waypoint(0, left.start_tcp, IDENTITY, OPEN),
        Waypoint(100, left.start_tcp, IDENTITY, OPEN),
        *receive_waypoints(meet),
    ]
    return left_wp, right_wp


def receive_waypoints(cube: np.ndarray) -> list[Waypoint]:
    """The left arm's hand-over from 230 steps on, around where the carried cube's centre is: in from the side,
    the pads over the cube's near half (not its centre: the right fingers hold the far side), close, carry away."""
    receive = quat_about([1, 0, 0], 90)  # the left fingers close across the carried cube (top and bottom faces)
    hold = cube + np.array([-RECEIVE_DEPTH, 0.0, 0.0])
    return [
        Waypoint(HANDOVER_PLAN_AT, cube + np.array([-0.10, 0.0, 0.0]), receive, OPEN),
        Waypoint(280, hold, receive, OPEN),
        Waypoint(LEFT_CLOSED_AT, hold, receive, CLOSED),
        Waypoint(LEFT_CLOSED_AT + 30, hold, receive, CLOSED),
        Waypoint(EPISODE_STEPS, hold + np.array([-0.07, 0.0, 0.03]), receive, CLOSED),
    ]


def interpolate(waypoints: list[Waypoint], t: int) -> tuple[np.ndarray, np.ndarray, float]:
    """(fingertip point, turn, gripper command) at step t: linear between the waypoints around it (the quaternion
    normalised; consecutive waypoints differ by at most 90 degrees)."""
    for before, after in zip(waypoints, waypoints[1:], strict=False):
        if before.t <= t <= after.t:
            w = (t - before.t) / max(after.t - before.t, 1)
            turn = (1 - w) * before.turn + w * after.turn
            return ((1 - w) * before.tcp + w * after.tcp, turn / np.linalg.norm(turn),
                    (1 - w) * before.gripper + w * after.gripper)
    last = waypoints[-1]
    return last.tcp, last.turn, last.gripper


def arm_frames(physics) -> tuple[ArmFrame, ArmFrame]:
    """(left, right) ArmFrame of the mocap task's physics right after reset."""
    frames = []
    for index, arm in enumerate(("left", "right")):
        link = f"vx300s_{arm}/gripper_link"
        position = np.asarray(physics.named.data.xpos[link], dtype=np.float64).copy()
        quat = np.asarray(physics.named.data.xquat[link], dtype=np.float64).copy()
        tips = [physics.named.data.geom_xpos[f"vx300s_{arm}/10_{side}_gripper_finger"] for side in ("left", "right")]
        inverse = quat * np.array([1.0, -1.0, -1.0, -1.0])
        # The fingers' mesh centroids sit ~2.5 cm behind the pads that hold the cube (measured: a held cube's centre
        # hangs 2.8 cm below their midpoint); the grasp point is that far further along the fingers (gripper x).
        tcp_local = quat_rotate(inverse, np.mean(tips, axis=0) - position) + np.array([PAD_REACH, 0.0, 0.0])
        frames.append(ArmFrame(start_tcp=position + quat_rotate(quat, tcp_local), start_quat=quat,
                               tcp_in_gripper=tcp_local,
                               gripper_in_mocap=np.asarray(physics.model.eq_data[index, 3:6], dtype=np.float64).copy()))
    return frames[0], frames[1]


def expert_joint_trajectory(pose: np.ndarray, rng: np.random.Generator, noise: float = 1.0,
                            steps: int = EPISODE_STEPS, env=None) -> tuple[np.ndarray, int]:
    """Plan one episode in the mocap task from the cube pose: ((steps, 14) joint-position actions, the mocap task's
    best reward). The actions are the arms' joint angles the mocap welds produced, with each gripper's command
    in place of its measured opening (as the ACT paper's replay does), in gym-aloha's action layout."""
    from gym_aloha.constants import normalize_puppet_gripper_position

    env = env if env is not None else make_task_env(end_effector=True)
    reset_task_env(env, pose)
    left, right = arm_frames(env.physics)
    left_wp, right_wp = plan_waypoints(pose[:3], left, right, rng, noise)
    actions, best = [], 0
    for t in range(steps):
        if t == HANDOVER_PLAN_AT:  # the expert reads the cube's true position (privileged, like the tabletop's)
            left_wp = [w for w in left_wp if w.t < HANDOVER_PLAN_AT] + receive_waypoints(cube_position(env.physics))
        command = []
        for frame, waypoints in ((left, left_wp), (right, right_wp)):
            tcp, turn, gripper = interpolate(waypoints, t)
            command.append(np.concatenate([frame.mocap(tcp, turn), [gripper]]))
        step = env.step(np.concatenate(command))
        qpos = np.asarray(step.observation["qpos"], dtype=np.float64).copy()
        ctrl = step.observation["gripper_ctrl"]
        qpos[6] = normalize_puppet_gripper_position(ctrl[0])
        qpos[13] = normalize_puppet_gripper_position(ctrl[2])
        actions.append(qpos)
        best = max(best, contact_reward(env))
    return np.stack(actions).astype(np.float32), best

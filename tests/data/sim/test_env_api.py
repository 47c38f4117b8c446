"""Observation/info layout, metadata, and success judged from physics alone."""

import json
from dataclasses import asdict

import mujoco
import numpy as np
import pytest

from data.keys import OBS_STATE, image_key
from data.sim import TabletopEnv


@pytest.fixture(scope="module")
def env():
    env = TabletopEnv(task="pick_place", n_distractors=3, height=48, width=64)
    yield env
    env.close()


def test_observation_and_info_layout(env):
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    for cam in ("top", "wrist"):
        assert obs[image_key(cam)].shape == (48, 64, 3) and obs[image_key(cam)].dtype == np.uint8
        assert info["masks"][cam].shape == (48, 64) and info["masks"][cam].dtype == np.uint8
    state = obs[OBS_STATE]
    assert state.shape == (4,) and state.dtype == np.float32
    assert 0.0 <= state[3] < 0.1, "the gripper starts open"
    n = len(env.objects)
    assert info["object_positions"].shape == (n, 3) and info["object_positions"].dtype == np.float32
    assert info["success"] is False and info["subtask_success"] == [False, False]
    assert env.fps == 10


def test_metadata_is_consistent_and_json(env):
    env.reset(seed=1)
    ids = [o.instance_id for o in env.objects]
    assert ids == list(range(1, len(ids) + 1))
    json.dumps([asdict(o) for o in env.objects])
    json.dumps(asdict(env.task_spec))
    grasp, place = env.task_spec.subtasks
    target = env.objects[grasp.objects[0] - 1]
    receptacle = env.objects[place.objects[1] - 1]
    assert grasp.kind == "grasp" and grasp.objects == (target.instance_id, 0)
    assert place.kind == "place" and place.objects[0] == target.instance_id
    assert target.role == "target" and receptacle.kind == "receptacle"
    assert grasp.instruction == f"grasp the {target.name}"
    assert target.name in env.task_spec.instruction and receptacle.name in env.task_spec.instruction
    assert len({o.name for o in env.objects}) == len(env.objects), "names must be unique"
    roles = [o.role for o in env.objects]
    assert roles.count("distractor") == 3


def test_action_is_clipped_and_gripper_closes(env):
    env.reset(seed=2)
    for _ in range(15):
        obs, *_ = env.step(np.array([5.0, -5.0, 5.0, 1.0], np.float32))
    high = env.action_space.high
    np.testing.assert_allclose(obs[OBS_STATE][:2], [high[0], -high[1]], atol=0.01)
    assert obs[OBS_STATE][2] <= high[2] + 0.01
    assert obs[OBS_STATE][3] > 0.95, "an empty gripper closes fully"


def test_truncates_at_max_steps():
    env = TabletopEnv(task="stack", max_steps=3, height=32, width=32, cameras=("top",), render_masks=False)
    try:
        obs, _ = env.reset(seed=0)
        hold = np.append(obs[OBS_STATE][:3], 0.0)
        flags = [env.step(hold)[3] for _ in range(3)]
    finally:
        env.close()
    assert flags == [False, False, True]


def _teleport(env, instance_id, position):
    body = env._object_bodies[instance_id - 1]
    adr = env.model.jnt_qposadr[env.model.body_jntadr[body]]
    env.data.qpos[adr : adr + 7] = [*position, 1, 0, 0, 0]
    env.data.qvel[env.model.jnt_dofadr[env.model.body_jntadr[body]] :][:6] = 0
    mujoco.mj_forward(env.model, env.data)


def _idle(env, n=10):
    hold = np.append(env.ee_position(), 0.0)
    for _ in range(n):
        out = env.step(hold)
    return out


@pytest.mark.parametrize("task", ["pick_place", "stack"])
def test_place_success_comes_from_physics(task):
    env = TabletopEnv(task=task, height=32, width=32, cameras=("top",), render_masks=False)
    try:
        env.reset(seed=3)
        _, place = env.task_spec.subtasks
        target, support = (env.objects[i - 1] for i in place.objects)
        *_, info = _idle(env, 3)
        assert not info["success"]
        top = support.position[2] + (support.size[2] / 2 if support.kind == "object" else 0.01)
        _teleport(env, target.instance_id, (*support.position[:2], top + target.size[2] / 2 + 0.005))
        _, reward, terminated, _, info = _idle(env)
        assert info["success"] and terminated and reward == 1.0
        assert info["subtask_success"] == [False, True], "a grasp needs the fingers, not a teleport"
        # Knock it off again: success is the current state, not a latch.
        _teleport(env, target.instance_id, (0.22, -0.18, target.size[2] / 2))
        *_, info = _idle(env)
        assert not info["success"]
    finally:
        env.close()


def test_floating_object_is_not_grasped():
    env = TabletopEnv(task="pick_place", height=32, width=32, cameras=("top",), render_masks=False)
    try:
        env.reset(seed=4)
        env.model.opt.gravity[:] = 0  # keep it up without the gripper
        target = env.objects[0]
        _teleport(env, target.instance_id, (*target.position[:2], 0.12))
        *_, info = _idle(env, 3)
        assert info["subtask_success"][0] is False
    finally:
        env.close()

"""The expert's recorded miss (collect.retry, issue 25): it closes on nothing beside the object, reopens and still
solves the task, and says which of its actions belong to the miss."""

import numpy as np

from data.sim import ScriptedExpert, TabletopEnv
from data.sim.success import LIFT_HEIGHT

OFFSET = (0.045, 0.01)


def _run(env, seed, miss_offset):
    obs, info = env.reset(seed=seed)
    expert = ScriptedExpert(env, rng=np.random.default_rng(seed), miss_offset=miss_offset)
    expert.reset()
    target = env.task_spec.subtasks[0].objects[0]
    rows = []  # per step: in_miss, gripper command, ee xy - target xy, target z, state closure after the step
    while True:
        action, _, done = expert.act()
        if done:
            break
        obj = env.object_positions()[target - 1]
        obs, _, _, truncated, info = env.step(action)
        rows.append((expert.in_miss, action[3], env.ee_position()[:2] - obj[:2], obj[2], obs["observation.state"][3]))
        if truncated:
            break
    return info["success"], rows


def test_the_miss_closes_on_nothing_beside_the_object_then_the_expert_recovers():
    env = TabletopEnv(task="pick_place", height=32, width=32, cameras=("top",), render_masks=False)
    try:
        for seed in range(3):
            success, rows = _run(env, seed, OFFSET)
            plain_success, plain = _run(env, seed, None)
            assert success and plain_success
            miss = np.array([r[0] for r in rows])
            assert not any(r[0] for r in plain)
            # One contiguous run of miss frames, before the real grasp, ending in a close.
            first, last = np.flatnonzero(miss)[[0, -1]]
            assert miss[first : last + 1].all() and rows[last][1] > 0.5
            # The jaws closed beside the object, about the offset from it (on nothing, or on a distractor there),
            # and the object never left the table.
            assert np.linalg.norm(rows[last][2] - OFFSET) < 0.015 and rows[last][4] > 0.3
            after = [r[1] for r in rows[last + 1 :]]
            reopened = next(i for i, g in enumerate(after) if g < 0.5)
            heights = [r[3] for r in rows[: last + 2 + reopened]]
            assert max(heights) - min(heights) < 0.005 < LIFT_HEIGHT
            # Then it reopens before it closes again, and the episode is longer than the one without the miss.
            assert any(g > 0.5 for g in after[reopened:])
            assert len(rows) > len(plain)
    finally:
        env.close()

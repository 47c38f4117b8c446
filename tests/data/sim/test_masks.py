"""Instance masks mark exactly the pixels where each object is drawn."""

import mujoco
import numpy as np
import pytest

from data.keys import ROBOT_INSTANCE
from data.sim import TabletopEnv


def _recoloured_pixels(env: TabletopEnv, camera: str, instance_id: int) -> np.ndarray:
    """(H, W) bool: pixels that change when the instance's geoms get a contrasting colour."""
    before, _ = env.render_camera(camera)
    geoms = np.flatnonzero(env._geom_instance == instance_id)
    saved = env.model.geom_rgba[geoms].copy()
    # Per channel, jump to the far end of [0, 1]: every lit pixel of the object changes.
    env.model.geom_rgba[geoms, :3] = np.where(saved[:, :3] > 0.5, 0.0, 1.0)
    after, _ = env.render_camera(camera)
    env.model.geom_rgba[geoms] = saved
    return np.any(before != after, axis=-1)


@pytest.fixture(scope="module")
def env():
    env = TabletopEnv(task="pick_place", n_distractors=4, height=96, width=128)
    yield env
    env.close()


@pytest.mark.parametrize("camera", ["top", "wrist"])
@pytest.mark.parametrize("seed", [0, 7])
def test_mask_matches_drawn_object(env, camera, seed):
    # Reset twice so the renderer has been re-bound to a new model before we check it.
    env.reset(seed=seed + 100)
    env.reset(seed=seed)
    _, mask = env.render_camera(camera)
    checked = 0
    for obj in env.objects:
        changed = _recoloured_pixels(env, camera, obj.instance_id)
        in_mask = mask == obj.instance_id
        if in_mask.sum() < 4:  # out of view (e.g. the wrist camera sees part of the table only)
            assert changed.sum() < 4
            continue
        iou = (changed & in_mask).sum() / (changed | in_mask).sum()
        assert iou > 0.95, f"{camera}: {obj.name} mask IoU {iou:.3f}"
        checked += 1
    assert checked >= (3 if camera == "top" else 1)
    # Ids are exactly those of env.objects and the gripper's; everything else (table, sky) is 0.
    assert set(np.unique(mask)) <= {0, ROBOT_INSTANCE} | {o.instance_id for o in env.objects}


def test_multi_geom_receptacle_is_one_instance(env):
    env.reset(seed=0)
    bowl_like = [o for o in env.objects if o.kind == "receptacle"]
    assert bowl_like
    for obj in bowl_like:
        geoms = np.flatnonzero(env._geom_instance == obj.instance_id)
        assert len(geoms) >= 1
    _, mask = env.render_camera("top")
    assert all((mask == o.instance_id).any() for o in bowl_like)


def test_the_gripper_is_marked_and_the_table_is_background(env):
    env.reset(seed=3)
    _, mask = env.render_camera("top")
    bodies = [
        mujoco.mj_name2id(env.model, mujoco.mjtObj.mjOBJ_BODY, name)
        for name in ("gripper", "finger_left", "finger_right")
    ]
    gripper_geoms = np.flatnonzero(np.isin(env.model.geom_bodyid, bodies))
    before, _ = env.render_camera("top")
    saved = env.model.geom_rgba[gripper_geoms].copy()
    env.model.geom_rgba[gripper_geoms, :3] = np.where(saved[:, :3] > 0.5, 0.0, 1.0)
    after, _ = env.render_camera("top")
    env.model.geom_rgba[gripper_geoms] = saved
    recoloured = np.any(before != after, axis=-1)
    assert recoloured.sum() > 20  # the gripper is in view
    assert (mask[recoloured] == ROBOT_INSTANCE).mean() > 0.95  # its pixels carry the robot's id
    assert ((mask == ROBOT_INSTANCE) & ~recoloured).sum() <= 0.05 * recoloured.sum()  # and nothing else does
    assert (mask == 0).mean() > 0.5  # the table (most of the top camera's view): no object, no robot


def test_closing_another_env_leaves_masks_intact():
    # mujoco.Renderer showed this failure (one closed renderer corrupting another's segmentation);
    # every env here owns its GL context, so a second env must not disturb the first.
    first = TabletopEnv(task="stack", height=48, width=64)
    try:
        first.reset(seed=2)
        reference = first.render_camera("top")
        second = TabletopEnv(task="pick_place", height=48, width=64)
        second.reset(seed=3)
        second.render_camera("top")
        second.close()
        rgb, mask = first.render_camera("top")
        np.testing.assert_array_equal(rgb, reference[0])
        np.testing.assert_array_equal(mask, reference[1])
    finally:
        first.close()

"""Per-sample augmentation of the training set: what it keeps, what it changes, where it never runs."""

from pathlib import Path

import cv2
import numpy as np
import pytest
import torch
from helpers.datasets import small_segmented

from data import keys
from data.errors import ConfigError
from data.keys import ROBOT_INSTANCE
from data.training.config import TrainingSetConfig
from data.training.dataset import ChunkDataset, train_val_datasets
from data.triplets.sample_augment import (
    AUGMENT_OPS,
    SampleAugmentConfig,
    SampleAugmenter,
    draw_homography,
    keep_mask,
    random_background,
    recolour_objects,
    recolour_table,
    replace_background,
    safe_colour,
    target_hue,
    warp,
)

COLLECT_ID = "local/tabletop"


def _scene(h=48, w=64):
    """A wood-coloured table, a red target (1), a blue receptacle (2), a green distractor (3), the robot."""
    image = np.empty((h, w, 3), np.uint8)
    image[:] = (158, 128, 92)
    image[:, : w // 2] = (120, 97, 70)  # a shadow over the left half of the table
    instances = np.zeros((h, w), np.uint8)
    for oid, colour, (y, x) in ((1, (216, 30, 25), (8, 8)), (2, (30, 76, 216), (30, 40)), (3, (38, 165, 50), (8, 44))):
        instances[y : y + 8, x : x + 8] = oid
        image[y : y + 8, x : x + 8] = colour
    instances[36:44, 4:12] = ROBOT_INSTANCE
    image[36:44, 4:12] = (30, 30, 30)
    return image, instances


def test_background_replacement_keeps_every_relevant_object_and_robot_pixel_and_changes_the_rest():
    image, instances = _scene()
    keep = keep_mask(instances, [1])
    assert keep.sum() == 64 + 64  # the target and the robot
    for seed in range(20):
        out = replace_background(image, keep, np.random.default_rng(seed))
        np.testing.assert_array_equal(out[keep], image[keep])
        background = np.broadcast_to(random_background(np.random.default_rng(seed), image.shape[:2]), image.shape)
        np.testing.assert_array_equal(out[~keep], background[~keep])  # every other pixel is the new background
    # Over draws, the other objects and the table change (a draw may by chance repeat a colour, not all of them).
    changed = np.mean([(replace_background(image, keep, np.random.default_rng(s)) != image).any(-1)[~keep].mean()
                       for s in range(20)])
    assert changed > 0.9


def test_table_recolour_keeps_objects_and_robot_and_the_shadow_stays_darker():
    image, instances = _scene()
    table = instances == 0
    for seed in range(10):
        out = recolour_table(image, table, np.random.default_rng(seed), target_hue(image, instances == 1))
        np.testing.assert_array_equal(out[~table], image[~table])
        left, right = out[:, :4].astype(float).sum(-1), out[:, -4:].astype(float).sum(-1)
        assert left.mean() <= right.mean() + 1  # the shadowed half stays the darker one, whatever the colour


def test_robot_table_paints_the_table_in_the_robots_own_colour_and_nothing_else():
    image, instances = _scene()
    robot, table = instances == ROBOT_INSTANCE, instances == 0
    robot_rgb = np.array([40.0, 70.0, 110.0])  # a tinted robot, so that "its colour" is not just a grey level
    image[robot] = robot_rgb
    target = (image.transpose(2, 0, 1), instances == 1)

    def tone(out):  # 1 - cos(angle) between each bright-enough table pixel's colour and the robot's: 0 = its hue
        pixels = out[table].astype(float)
        pixels = pixels[pixels.sum(-1) > 90]
        cosine = pixels @ robot_rgb / (np.linalg.norm(pixels, axis=-1) * np.linalg.norm(robot_rgb))
        return np.median(1 - cosine) if len(pixels) else np.nan

    for seed in range(10):
        augmenter = SampleAugmenter(SampleAugmentConfig(ops=["table"], prob=1.0, robot_table=1.0))
        augmenter.begin(np.random.default_rng(seed), [target])
        out = augmenter.objects(image.copy(), instances, [1])
        np.testing.assert_array_equal(out[~table], image[~table])  # the robot and the objects are never touched
        assert tone(out) < 0.005  # the table is the robot's colour under its shading and texture
    # Off (the default) the table draws other colours; no robot in view falls back to them too.
    for cfg, scene in ((SampleAugmentConfig(ops=["table"], prob=1.0), instances),
                       (SampleAugmentConfig(ops=["table"], prob=1.0, robot_table=1.0), np.where(robot, 0, instances))):
        tones = []
        for seed in range(10):
            augmenter = SampleAugmenter(cfg)
            augmenter.begin(np.random.default_rng(seed), [target])
            tones.append(tone(augmenter.objects(image.copy(), scene, [1])))
        assert np.nanmedian(tones) > 0.02


def test_new_distractor_colours_keep_away_from_the_target_hue():
    image, instances = _scene()
    reference = target_hue(image, instances == 1)
    assert reference is not None and (reference[0] < 15 or reference[0] > 345)  # the red target
    for seed in range(200):
        colour = safe_colour(np.random.default_rng(seed), reference)
        hsv = cv2.cvtColor((colour / 255.0).astype(np.float32)[None, None], cv2.COLOR_RGB2HSV)[0, 0]
        gap = min(abs(hsv[0] - reference[0]), 360 - abs(hsv[0] - reference[0]))
        assert gap >= 44.5 or hsv[1] < 1e-3, (colour, hsv)
    colours: dict[int, np.ndarray] = {}
    out = recolour_objects(image, instances, [3], np.random.default_rng(0), reference, colours)
    keep = instances != 3
    np.testing.assert_array_equal(out[keep], image[keep])
    assert 3 in colours and not np.array_equal(out[instances == 3], image[instances == 3])


def test_lookalikes_paint_the_named_objects_in_the_target_colour_and_survive_background_and_distractors():
    image, instances = _scene()
    target = instances == 1
    for ops in (["lookalikes"], ["lookalikes", "background"], ["lookalikes", "distractors"]):
        augmenter = SampleAugmenter(SampleAugmentConfig(ops=ops, prob=1.0))
        augmenter.begin(np.random.default_rng(0), [(image.transpose(2, 0, 1), target)])
        out = augmenter.objects(image.copy(), instances, [1], [3])
        np.testing.assert_array_equal(out[target], image[target])  # the target itself is never touched
        # The look-alike (a green object) now has the red target's colour under its own (flat) shading.
        np.testing.assert_allclose(out[instances == 3].mean(0), image[target].mean(0), atol=1.5)
        if ops == ["lookalikes"]:  # alone it changes nothing else
            np.testing.assert_array_equal(out[instances != 3], image[instances != 3])
    # Not drawn for this sample (prob 0), or no target in view: nothing is painted.
    off = SampleAugmenter(SampleAugmentConfig(ops=["lookalikes"], prob=0.0))
    off.begin(np.random.default_rng(0), [(image.transpose(2, 0, 1), target)])
    np.testing.assert_array_equal(off.objects(image.copy(), instances, [1], [3]), image)
    unseen = SampleAugmenter(SampleAugmentConfig(ops=["lookalikes"], prob=1.0))
    unseen.begin(np.random.default_rng(0), [(image.transpose(2, 0, 1), np.zeros_like(target))])
    np.testing.assert_array_equal(unseen.objects(image.copy(), instances, [1], [3]), image)


def test_geometric_augmentation_moves_the_mask_and_the_image_together():
    image, instances = _scene()
    mask = (instances == 1).astype(np.uint8)
    cfg = SampleAugmentConfig(ops=["geometric"])
    for seed in range(20):
        homography = draw_homography(cfg, np.random.default_rng(seed), image.shape[:2])
        moved, moved_mask = warp(image, homography), warp(mask, homography, nearest=True)
        red = (moved[..., 0] > 150) & (moved[..., 1] < 90) & (moved[..., 2] < 90)
        ys, xs = np.nonzero(moved_mask)
        ry, rx = np.nonzero(red)
        assert len(ys) > 30 and len(ry) > 30
        assert abs(xs.mean() - rx.mean()) < 1.0 and abs(ys.mean() - ry.mean()) < 1.0
        assert (red & (moved_mask > 0)).sum() >= 0.8 * min(red.sum(), moved_mask.sum())
    assert not np.array_equal(moved_mask, mask)  # it does move


@pytest.mark.parametrize(
    "augment, match",
    [
        ({"ops": ["blur"]}, r"fit\.data\.augment\.ops: 'blur' is not an augmentation; allowed: background, table"),
        ({"ops": ["table", "table"]}, r"names an augmentation twice"),
        ({"ops": ["photometric"], "prob": 1.5}, r"fit\.data\.augment\.prob=1\.5 is out of range; allowed"),
        ({"ops": ["geometric"], "rotate_deg": -1}, r"fit\.data\.augment\.rotate_deg=-1 is out of range"),
        ({"robot_table": 1.5}, r"fit\.data\.augment\.robot_table=1\.5 is out of range; allowed: a number in \[0, 1"),
        ({"blobs": 11}, r"fit\.data\.augment\.blobs=11 is out of range; allowed: an integer in 0\.\.10"),
        ({"ops": ["photometric"], "robot_table": 0.5}, r"robot_table=0\.5 paints a share of the `table` recolours, but "
         r"fit\.data\.augment\.ops=\['photometric'\] has no table; allowed: add table to ops, or robot_table=0"),
    ],
)
def test_bad_augmentation_settings_are_one_line_naming_the_setting(augment, match):
    with pytest.raises(ConfigError, match=match) as err:
        SampleAugmenter(SampleAugmentConfig(**augment))
    assert "\n" not in str(err.value)


# ------------------------------------------------------------------------------------------ on the training set


@pytest.fixture(scope="module")
def roots(tmp_path_factory) -> dict[str, Path]:
    return small_segmented(tmp_path_factory.mktemp("sample_augment"), seed=3)


def _dataset(roots, train=True, **augment) -> ChunkDataset:
    cfg = TrainingSetConfig(chunk_size=8, views="full", shift_pad=0, augment=SampleAugmentConfig(**augment))
    return ChunkDataset(roots["collect"], COLLECT_ID, cfg, [0, 1], train=train, segments=roots["segment"])


def test_the_sim_masks_mark_the_robot(roots):
    from data.segment.layout import read_episode_masks

    masks = read_episode_masks(roots["segment"], 0)
    assert all((m == ROBOT_INSTANCE).any() for m in masks.values())  # the gripper, in both cameras
    # The training samples carry it as the robot slot's target, beside the object slots' masks.
    ds = _dataset(roots)
    sample = ds[5]
    t = int(sample["frame_index"])
    for cam in ("top", "wrist"):
        robot = sample[keys.focus_robot_key(cam)].numpy()
        assert robot.shape == (1, 48, 64) and sample[keys.focus_mask_key(cam)].shape == (2, 48, 64)
        np.testing.assert_array_equal(robot[0], masks[cam][t] == ROBOT_INSTANCE)


def test_every_operation_keeps_labels_and_focus_targets_and_validation_is_never_augmented(roots):
    plain = _dataset(roots)
    val = _dataset(roots, train=False, ops=list(AUGMENT_OPS), prob=1.0)
    augmented = _dataset(roots, ops=list(AUGMENT_OPS), prob=1.0)
    changed = 0
    for g in range(0, plain.num_frames, 9):
        a, p, v = augmented[g], plain[g], val[g]
        for key in (keys.OBS_STATE, keys.ACTION, keys.FOCUS_POSITIONS, keys.FOCUS_PRESENT):
            assert torch.equal(a[key], p[key]), key
        assert a[keys.TASK] == p[keys.TASK]
        for cam in ("top", "wrist"):
            image = keys.image_key(cam)
            assert torch.equal(v[image], p[image])  # validation samples: the decoded frame, untouched
            changed += not torch.equal(a[image], p[image])
        # Reproducible: the same sample of the same epoch gets the same look.
        assert torch.equal(augmented[g][keys.image_key("top")], a[keys.image_key("top")])
    assert changed >= 0.9 * 2 * len(range(0, plain.num_frames, 9))


def test_object_level_augmentation_keeps_the_relevant_objects_pixels(roots):
    from data.segment.layout import read_episode_masks, read_segments

    ds = _dataset(roots, ops=["background"], prob=1.0)
    seg = {s.episode_index: s for s in read_segments(roots["segment"])}[0]
    masks = read_episode_masks(roots["segment"], 0)
    frames = ds.source.frames(0, keys.image_key("top"))
    for sub in seg.subtasks:
        t = (sub.start + sub.end) // 2
        g = int(np.flatnonzero((ds.columns.episode_of == 0) & (ds.columns.frame_index == t))[0])
        out = ds[g][keys.image_key("top")].permute(1, 2, 0).numpy()
        keep = keep_mask(masks["top"][t], sub.relevant_ids)
        np.testing.assert_array_equal(out[keep], frames[t][keep])
        assert (out[~keep] != frames[t][~keep]).any(-1).mean() > 0.5


def test_object_level_augmentation_without_masks_is_refused_before_any_work(roots):
    cfg = TrainingSetConfig(chunk_size=8, augment=SampleAugmentConfig(ops=["photometric", "table"]))
    with pytest.raises(ConfigError, match=r"fit\.data\.augment\.ops=\['photometric', 'table'\]: table need instance "
                       r"masks .* allowed without masks: photometric, geometric"):
        train_val_datasets(roots["collect"], COLLECT_ID, cfg)
    # Without masks, the photometric and geometric operations work.
    cfg = TrainingSetConfig(chunk_size=8, augment=SampleAugmentConfig(ops=["photometric", "geometric"]))
    train, _ = train_val_datasets(roots["collect"], COLLECT_ID, cfg)
    assert train[0][keys.image_key("top")].shape == (3, 48, 64)


def test_lookalikes_are_the_objects_of_another_shape_and_colour_and_need_them_in_the_segment_output(roots, tmp_path):
    import json
    import shutil

    from data.segment.layout import read_segments

    ds = _dataset(roots, ops=["lookalikes"], prob=1.0)
    targets = ds._targets
    scenes = {s.episode_index: s for s in read_segments(roots["segment"])}
    found = 0
    for j, (target_id, _) in enumerate(targets.objects):
        episode = int(ds.columns.episode_of[np.flatnonzero(targets.sub_of == j)[0]])
        objects = {int(o["instance_id"]): o for o in scenes[episode].objects}
        target = objects[target_id]
        for oid, o in objects.items():
            other = o["kind"] == "object" and oid not in targets.relevant[j]
            unlike = o["shape"] != target["shape"] and o["colour"] != target["colour"]
            assert (oid in targets.lookalikes[j]) == (other and unlike), (j, o["name"], target["name"])
        found += len(targets.lookalikes[j])
    assert found > 0
    # Segment output whose objects carry names only (as a foreign dataset's might): refused before any work.
    bare = tmp_path / "segment"
    shutil.copytree(roots["segment"], bare)
    lines = []
    for line in (bare / "segments.jsonl").read_text().splitlines():
        episode = json.loads(line)
        episode["objects"] = [{k: v for k, v in o.items() if k not in ("colour", "shape")} for o in episode["objects"]]
        lines.append(json.dumps(episode))
    (bare / "segments.jsonl").write_text("\n".join(lines) + "\n")
    cfg = TrainingSetConfig(chunk_size=8, views="full", shift_pad=0, augment=SampleAugmentConfig(ops=["lookalikes"]))
    with pytest.raises(ConfigError, match="lookalikes paints other objects in the target's colour and needs"):
        ChunkDataset(roots["collect"], COLLECT_ID, cfg, [0, 1], train=True, segments=bare)


def test_a_training_sample_says_whether_its_frames_are_as_rendered(roots):
    """data.keys.FRAME_AS_RENDERED (what policy.vision.gripper_swap pairs): true exactly where no geometric warp ran on
    a full view without random shift; validation samples do not carry it."""
    plain, photometric = _dataset(roots), _dataset(roots, ops=["photometric"], prob=1.0)
    geometric = _dataset(roots, ops=["geometric", "photometric"], prob=0.5)
    flags = []
    for g in range(0, plain.num_frames, 7):
        assert bool(plain[g][keys.FRAME_AS_RENDERED]) and bool(photometric[g][keys.FRAME_AS_RENDERED])
        flags.append(bool(geometric[g][keys.FRAME_AS_RENDERED]))
        assert flags[-1] == ("geometric" not in geometric._augmenter.active)  # the draw of the sample just read
    assert 0.2 < np.mean(flags) < 0.8
    shifted = ChunkDataset(roots["collect"], COLLECT_ID, TrainingSetConfig(chunk_size=8, views="full", shift_pad=4),
                           [0, 1], train=True, segments=roots["segment"])  # fmt: skip
    assert not bool(shifted[3][keys.FRAME_AS_RENDERED])
    assert keys.FRAME_AS_RENDERED not in _dataset(roots, train=False)[3]

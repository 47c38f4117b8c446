"""fit.data.referral: training samples that also name another object of the scene, with that object's masks."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from helpers.datasets import small_segmented

from data import keys
from data.errors import ConfigError
from data.segment.layout import read_episode_masks, read_segments
from data.training.config import TrainingSetConfig
from data.training.dataset import ChunkDataset
from data.triplets.sample_augment import SampleAugmentConfig

COLLECT_ID = "local/tabletop"
CAMERAS = ("top", "wrist")


@pytest.fixture(scope="module")
def roots(tmp_path_factory) -> dict[str, Path]:
    return small_segmented(tmp_path_factory.mktemp("referral"), seed=5)


def _dataset(roots, referral, train=True, segments=None, augment=None, **draw) -> ChunkDataset:
    cfg = TrainingSetConfig(
        chunk_size=8, views="full", shift_pad=0, referral=referral, augment=SampleAugmentConfig(**(augment or {})),
        **draw,
    )
    return ChunkDataset(
        roots["collect"], COLLECT_ID, cfg, [0, 1], train=train, segments=segments or roots["segment"]
    )


def test_a_referral_names_another_movable_object_and_carries_its_masks(roots):
    scenes = {s.episode_index: s for s in read_segments(roots["segment"])}
    masks = {e: read_episode_masks(roots["segment"], e) for e in scenes}
    ds = _dataset(roots, referral=1.0)
    carried = 0
    for g in range(0, ds.num_frames, 3):
        sample = ds[g]
        episode, t = int(sample["episode_index"]), int(sample["frame_index"])
        seg = scenes[episode]
        sub = seg.subtask_at(t)
        objects = {int(o["instance_id"]): o for o in seg.objects}
        target = objects[sub.target_id]["name"]
        text = sample[keys.FOCUS_REFERRAL_TASK]
        assert sample[keys.TASK] == sub.instruction  # the policy still acts on its own instruction
        named = [oid for oid, o in objects.items() if text == sub.instruction.replace(target, o["name"])]
        assert len(named) == 1, (text, sub.instruction)  # exactly one object of the scene, never the target
        oid = named[0]
        assert oid not in (sub.target_id, sub.related_id) and objects[oid]["kind"] == "object"
        for cam in CAMERAS:
            got = sample[keys.focus_referral_key(cam)].numpy()
            np.testing.assert_array_equal(got[0], masks[episode][cam][t] == oid)
            np.testing.assert_array_equal(got[1], (masks[episode][cam][t] == sub.related_id) & (sub.related_id > 0))
            # The sample's own focus masks stay the target's.
            own = sample[keys.focus_mask_key(cam)].numpy()[0]
            np.testing.assert_array_equal(own, masks[episode][cam][t] == sub.target_id)
        carried += 1
    assert carried > 10
    # Reproducible: a function of (seed, epoch, sample), so another instance (a DataLoader worker) draws the same.
    again = _dataset(roots, referral=1.0)
    assert [again[g][keys.FOCUS_REFERRAL_TASK] for g in range(9)] == [ds[g][keys.FOCUS_REFERRAL_TASK] for g in range(9)]


def test_the_share_follows_the_setting_and_validation_and_off_carry_none(roots):
    half = _dataset(roots, referral=0.5)
    texts = [half[g][keys.FOCUS_REFERRAL_TASK] for g in range(half.num_frames)]
    share = np.mean([bool(t) for t in texts])
    assert 0.35 < share < 0.65, share
    empty = next(g for g, t in enumerate(texts) if not t)
    assert all(not half[empty][keys.focus_referral_key(c)].any() for c in CAMERAS)  # no referral: zero masks
    for ds in (_dataset(roots, referral=0.5, train=False), _dataset(roots, referral=0.0)):
        sample = ds[0]
        assert keys.FOCUS_REFERRAL_TASK not in sample and keys.focus_referral_key("top") not in sample


def test_background_replacement_keeps_the_referred_object(roots):
    ds = _dataset(roots, referral=1.0, augment={"ops": ["background", "lookalikes"], "prob": 1.0})
    checked = 0
    for g in range(0, ds.num_frames, 7):
        sample = ds[g]
        episode, t = int(sample["episode_index"]), int(sample["frame_index"])
        frame = ds.source.frames(episode, keys.image_key("top"))[t]  # (H, W, 3)
        seen = sample[keys.focus_referral_key("top")].numpy()[0].astype(bool)
        out = sample[keys.image_key("top")].permute(1, 2, 0).numpy()
        # Neither replaced nor painted in the target's colour: the object the referral names looks as it does.
        np.testing.assert_array_equal(out[seen], frame[seen])
        checked += int(seen.sum() > 0)
    assert checked > 3


@pytest.mark.parametrize("value", [-0.1, 1.5, True, "half"])
def test_an_out_of_range_share_is_one_line_naming_the_setting(roots, value):
    allowed = r"fit\.data\.referral=.* is out of range; allowed: a number in \[0, 1\]"
    with pytest.raises(ConfigError, match=allowed) as err:
        _dataset(roots, referral=value)
    assert "\n" not in str(err.value)


def test_referrals_need_named_objects_and_masks(roots, tmp_path):
    cfg = TrainingSetConfig(chunk_size=8, views="full", shift_pad=0, referral=0.5)
    with pytest.raises(ConfigError, match="fit.data.referral=0.5: a referral names another movable object"):
        ChunkDataset(roots["collect"], COLLECT_ID, cfg, [0, 1], train=True)  # no segment output: no masks
    # Objects without names of their own (a foreign dataset's "object 3"): nothing to name.
    bare = tmp_path / "segment"
    shutil.copytree(roots["segment"], bare)
    lines = []
    for line in (bare / "segments.jsonl").read_text().splitlines():
        episode = json.loads(line)
        for o in episode["objects"]:
            if o["kind"] == "object" and o["role"] != "target":
                o["name"] = f"object {o['instance_id']}"
        lines.append(json.dumps(episode))
    (bare / "segments.jsonl").write_text("\n".join(lines) + "\n")
    with pytest.raises(ConfigError, match="sub-tasks have none"):
        _dataset(roots, referral=0.5, segments=bare)



# The module's fixture (seed 5): episode 0's target, a yellow cube (id 1), has a look-alike, a yellow cylinder (id 5);
# episode 1 places a yellow cylinder (1) in a blue bowl (2) beside another receptacle, a purple pad (4).
LOOKALIKE_EPISODE, LOOKALIKE_ID = 0, 5
PLACE_EPISODE, OTHER_RECEPTACLE = 1, 4


def _scene_check(roots):
    scenes = {s.episode_index: s for s in read_segments(roots["segment"])}
    names = {e: {int(o["instance_id"]): o for o in s.objects} for e, s in scenes.items()}
    assert names[LOOKALIKE_EPISODE][1]["colour"] == names[LOOKALIKE_EPISODE][LOOKALIKE_ID]["colour"]
    assert names[LOOKALIKE_EPISODE][1]["shape"] != names[LOOKALIKE_EPISODE][LOOKALIKE_ID]["shape"]
    assert names[PLACE_EPISODE][OTHER_RECEPTACLE]["kind"] == "receptacle"
    return scenes, names


def _referrals_of(ds: ChunkDataset, scenes: dict) -> list[dict]:
    """Every sample's referral, read back from the sample: its episode, frame, sub-task, instruction, top masks."""
    out = []
    for i in range(len(ds)):
        sample = ds[i]
        if sample[keys.FOCUS_REFERRAL_TASK]:
            episode, t = int(sample["episode_index"]), int(sample["frame_index"])
            text, masks = sample[keys.FOCUS_REFERRAL_TASK], sample[keys.focus_referral_key("top")].numpy()
            out.append({"episode": episode, "t": t, "sub": scenes[episode].subtask_at(t), "text": text, "masks": masks})
    return out


def test_related_referrals_name_another_receptacle_and_keep_the_target(roots):
    scenes, names = _scene_check(roots)
    masks = {e: read_episode_masks(roots["segment"], e)["top"] for e in scenes}
    pad = names[PLACE_EPISODE][OTHER_RECEPTACLE]["name"]
    related = _referrals_of(_dataset(roots, referral=1.0, referral_related=True), scenes)
    swapped = [r for r in related if pad in r["text"] and r["sub"].kind == "place" and r["episode"] == PLACE_EPISODE]
    assert len(swapped) >= 3
    for r in swapped:
        sub, frame = r["sub"], masks[r["episode"]][r["t"]]
        own = names[r["episode"]][sub.related_id]["name"]
        assert r["text"] == sub.instruction.replace(own, pad)  # only the receptacle's name is replaced
        np.testing.assert_array_equal(r["masks"][0], frame == sub.target_id)  # the target is kept in its slot
        np.testing.assert_array_equal(r["masks"][1], frame == OTHER_RECEPTACLE)
    # Without the setting a referral never names a receptacle, and its related slot stays the sub-task's own.
    plain = _referrals_of(_dataset(roots, referral=1.0), scenes)
    assert plain and not any(pad in r["text"] for r in plain)
    for r in plain:
        frame = masks[r["episode"]][r["t"]]
        np.testing.assert_array_equal(r["masks"][1], (frame == r["sub"].related_id) & (r["sub"].related_id > 0))


def test_lookalike_referrals_name_the_same_colour_stand_in(roots):
    scenes, names = _scene_check(roots)
    alike = names[LOOKALIKE_EPISODE][LOOKALIKE_ID]["name"]
    drawn = _referrals_of(_dataset(roots, referral=1.0, referral_lookalikes=1.0), scenes)
    first = [r for r in drawn if r["episode"] == LOOKALIKE_EPISODE]
    assert first and all(alike in r["text"] for r in first)  # every referral of a sub-task with a look-alike
    # A sub-task without one keeps the uniform draw: more than one object named.
    others = {r["text"] for r in drawn if r["episode"] != LOOKALIKE_EPISODE and r["sub"].kind == "grasp"}
    assert len(others) > 1
    uniform = _referrals_of(_dataset(roots, referral=1.0), scenes)
    assert {r["text"] for r in uniform if r["episode"] == LOOKALIKE_EPISODE} - {r["text"] for r in first}


def test_lookalike_repeat_draws_those_sub_tasks_frames_again(roots):
    once, thrice = _dataset(roots, referral=0.5), _dataset(roots, referral=0.5, lookalike_repeat=3)
    rows = once.columns.sample_rows
    hard = np.asarray(once.columns.episode_of)[rows] == LOOKALIKE_EPISODE  # both its sub-tasks have the look-alike
    assert len(thrice) == len(once) + 2 * int(hard.sum())
    extra = [int(thrice[i]["episode_index"]) for i in range(len(once), len(thrice), 5)]
    assert extra and set(extra) == {LOOKALIKE_EPISODE}
    assert len(_dataset(roots, referral=0.5, train=False, lookalike_repeat=3)) == len(
        _dataset(roots, referral=0.5, train=False)
    )  # validation samples are never repeated


@pytest.mark.parametrize(
    ("settings", "message"),
    [
        ({"referral": 0.5, "referral_lookalikes": 1.5}, r"fit\.data\.referral_lookalikes=1\.5 is out of range"),
        ({"referral": 0.5, "referral_related": "yes"}, r"fit\.data\.referral_related='yes' is not valid"),
        ({"referral": 0.0, "referral_lookalikes": 0.5}, r"fit\.data\.referral=0 draws none"),
        ({"referral": 0.5, "lookalike_repeat": 0}, r"fit\.data\.lookalike_repeat=0 is out of range"),
        ({"referral": 0.5, "lookalike_repeat": 2.5}, r"fit\.data\.lookalike_repeat=2\.5 is out of range"),
    ],
)
def test_bad_referral_draw_settings_are_one_line_naming_the_setting(roots, settings, message):
    with pytest.raises(ConfigError, match=message) as err:
        _dataset(roots, **settings)
    assert "\n" not in str(err.value)


def test_lookalike_repeat_needs_look_alikes(roots, tmp_path):
    plain = tmp_path / "segment"
    shutil.copytree(roots["segment"], plain)
    lines = []
    for line in (plain / "segments.jsonl").read_text().splitlines():
        episode = json.loads(line)
        for o in episode["objects"]:
            o["colour"] = f"colour {o['instance_id']}"  # no two objects share a colour
        lines.append(json.dumps(episode))
    (plain / "segments.jsonl").write_text("\n".join(lines) + "\n")
    with pytest.raises(ConfigError, match=r"lookalike_repeat=2 repeats the sub-tasks with a look-alike.*allowed: 1"):
        _dataset(roots, referral=0.5, lookalike_repeat=2, segments=plain)

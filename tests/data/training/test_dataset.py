"""The fit training set: exact action chunks and padding, shared labels across views, reproducible view draws."""

import shutil
from pathlib import Path

import numpy as np
import pytest
import torch
from helpers.datasets import put_nan_in_action

from data import keys
from data.collect.demonstrations import collect_demonstrations
from data.errors import ConfigError, DatasetError
from data.keys import ACTION_IS_PAD
from data.segment import SegmentConfig, segment_dataset
from data.segment.source import SourceDataset
from data.training.chunk_columns import FRAME_INDEX
from data.training.config import TrainingSetConfig
from data.training.dataset import VIEW_INDEX, ChunkDataset, collate, train_val_datasets
from data.training.episode_split import episode_groups, split_episodes
from data.triplets.build import TripletsConfig, build_triplets, view_key
from train.config import CollectConfig, EnvConfig

K = 8
TRIPLETS_ID = "local/tabletop_triplets"
COLLECT_ID = "local/tabletop"


@pytest.fixture(scope="module")
def roots(tmp_path_factory) -> dict[str, Path]:
    base = tmp_path_factory.mktemp("training_set")
    env = EnvConfig(height=48, width=64)  # small frames: the test is about indexing, not pixels
    collect_demonstrations(base / "collect", CollectConfig(task="pick_place", episodes=3, workers=0), env, seed=1)
    segment_dataset(base / "segment", SegmentConfig(), base / "collect")
    build_triplets(base / "triplets", TripletsConfig(views_as_episodes=False, preview=False), base / "segment")
    return {"collect": base / "collect", "triplets": base / "triplets", "segment": base / "segment"}


@pytest.fixture(scope="module")
def source(roots) -> SourceDataset:
    return SourceDataset.open(roots["triplets"], TRIPLETS_ID)


def _ds(source, episodes=None, train=True, seed=0, **overrides) -> ChunkDataset:
    # No random shift unless a test asks for it: these tests compare pixels with the decoded frames.
    cfg = TrainingSetConfig(**{"chunk_size": K, "shift_pad": 0, **overrides})
    eps = list(range(source.num_episodes)) if episodes is None else episodes
    return ChunkDataset(source.root, TRIPLETS_ID, cfg, eps, seed=seed, train=train, source=source)


@pytest.fixture(scope="module")
def all_views(source) -> ChunkDataset:
    return _ds(source, views="all")


def _samples_of(ds: ChunkDataset, episode: int) -> list[dict]:
    return [s for s in (ds[i] for i in range(len(ds))) if int(s["episode_index"]) == episode]


@pytest.mark.slow
def test_actions_are_the_datasets_next_k_and_the_tail_is_padded(source):
    ds = _ds(source, views="full", cache=False, pad_at="episode")  # labels need no pixels
    for ep in range(source.num_episodes):
        cols = source.columns(ep, [keys.OBS_STATE, keys.ACTION])
        actions, n = cols[keys.ACTION], len(cols[keys.ACTION])
        samples = _samples_of(ds, ep)
        assert [int(s[FRAME_INDEX]) for s in samples] == list(range(n))
        for t, s in enumerate(samples):
            real = min(K, n - t)
            assert s[keys.ACTION].shape == (K, 4) and s[keys.ACTION].dtype == torch.float32
            np.testing.assert_array_equal(s[keys.ACTION][:real].numpy(), actions[t : t + real])
            np.testing.assert_array_equal(s[keys.OBS_STATE].numpy(), cols[keys.OBS_STATE][t])
            # Past the end: the last action repeated, flagged as padding.
            np.testing.assert_array_equal(s[keys.ACTION][real:].numpy(), np.repeat(actions[-1:], K - real, 0))
            assert s[ACTION_IS_PAD].tolist() == [False] * real + [True] * (K - real)
        assert samples[-1][ACTION_IS_PAD].tolist() == [False] + [True] * (K - 1)
        assert not samples[n - K][ACTION_IS_PAD].any() and samples[n - K + 1][ACTION_IS_PAD].sum() == 1


def test_chunks_end_at_the_sub_task_end_by_default(source):
    ds = _ds(source, views="full", cache=False)  # pad_at="subtask"
    for ep in range(source.num_episodes):
        cols = source.columns(ep, [keys.ACTION, keys.SUBTASK_INDEX])
        actions, labels = cols[keys.ACTION], cols[keys.SUBTASK_INDEX].reshape(-1)
        samples = _samples_of(ds, ep)
        for t, s in enumerate(samples):
            end = t + int(np.argmax(labels[t:] != labels[t])) if (labels[t:] != labels[t]).any() else len(labels)
            real = min(K, end - t)
            # Never an action of the next sub-task: its last action repeats, flagged invalid.
            np.testing.assert_array_equal(s[keys.ACTION][:real].numpy(), actions[t : t + real])
            np.testing.assert_array_equal(s[keys.ACTION][real:].numpy(), np.repeat(actions[end - 1 : end], K - real, 0))
            assert s[ACTION_IS_PAD].tolist() == [False] * real + [True] * (K - real)
        grasp_end = int(np.flatnonzero(labels == 0).max())
        assert samples[grasp_end][ACTION_IS_PAD].tolist() == [False] + [True] * (K - 1)


def test_the_three_views_of_a_frame_share_every_label(all_views, source):
    ds = all_views
    assert ds.views == [0, 1, 2]
    for g in (0, 17, ds.num_frames - 1):
        full, masked, crop = (ds[3 * g + v] for v in range(3))
        assert [int(s[VIEW_INDEX]) for s in (full, masked, crop)] == [0, 1, 2]
        for s in (masked, crop):
            for key in (keys.OBS_STATE, keys.ACTION, ACTION_IS_PAD, "episode_index", FRAME_INDEX):
                assert torch.equal(s[key], full[key]), key
            assert s[keys.TASK] == full[keys.TASK]
        # Each view's pixels are that key's decoded frame, under the plain camera key.
        ep, t = int(full["episode_index"]), int(full[FRAME_INDEX])
        for v, s in enumerate((full, masked, crop)):
            frame = source.frames(ep, view_key("top", ("full", "masked", "crop")[v]))[t]
            assert s[keys.image_key("top")].shape == (3, 48, 64) and s[keys.image_key("top")].dtype == torch.uint8
            np.testing.assert_array_equal(s[keys.image_key("top")].permute(1, 2, 0).numpy(), frame)
            assert view_key("top", "masked") not in s
        assert not torch.equal(full[keys.image_key("top")], masked[keys.image_key("top")])


def test_views_all_triples_the_samples_and_validation_is_full_only(all_views, source):
    full = _ds(source, views="full", cache=False)
    assert len(all_views) == 3 * len(full) == 3 * full.num_frames
    val = _ds(source, episodes=[1], train=False, views="all")
    assert len(val) == val.num_frames and val.views == [0]
    assert {int(val[i][VIEW_INDEX]) for i in range(len(val))} == {0}
    # Validation pixels are the full view of the same frame.
    s = val[5]
    frame = source.frames(1, keys.image_key("wrist"))[int(s[FRAME_INDEX])]
    np.testing.assert_array_equal(s[keys.image_key("wrist")].permute(1, 2, 0).numpy(), frame)
    # Only the full keys are cached for validation.
    assert val.cache_bytes == val.num_frames * 2 * 3 * 48 * 64


def test_view_sampling_follows_view_probs_and_is_reproducible(source):
    ds = _ds(source, cache=False, view_probs=[0.5, 0.25, 0.25], seed=7)
    draws = []
    for epoch in range(12):
        ds.set_epoch(epoch)
        draws.append([ds.view_of(i)[1] for i in range(len(ds))])
    freq = np.bincount(np.concatenate(draws), minlength=3) / sum(map(len, draws))
    np.testing.assert_allclose(freq, [0.5, 0.25, 0.25], atol=0.03)
    # Same (seed, epoch) -> same views, in another instance too; another epoch or seed -> others.
    again = _ds(source, cache=False, view_probs=[0.5, 0.25, 0.25], seed=7)
    again.set_epoch(3)
    assert [again.view_of(i)[1] for i in range(len(ds))] == draws[3]
    assert draws[3] != draws[4]
    other = _ds(source, cache=False, seed=8)
    other.set_epoch(3)
    assert [other.view_of(i)[1] for i in range(len(ds))] != draws[3]
    # __getitem__ reports the drawn view.
    ds.set_epoch(3)
    assert [int(ds[i][VIEW_INDEX]) for i in range(0, 40, 4)] == draws[3][0:40:4]
    only_crop = _ds(source, cache=False, view_probs=[0, 0, 1])
    assert {only_crop.view_of(i)[1] for i in range(len(only_crop))} == {2}


def test_dataloader_workers_draw_the_views_of_the_main_process(source):
    ds = _ds(source, episodes=[0], seed=3)
    loader = torch.utils.data.DataLoader(ds, batch_size=16, num_workers=2, persistent_workers=True)
    for epoch in (0, 1):
        ds.set_epoch(epoch)
        got = torch.cat([b[VIEW_INDEX] for b in loader]).tolist()
        assert got == [ds.view_of(i)[1] for i in range(len(ds))], f"epoch {epoch}"
    batch = next(iter(loader))
    assert batch[keys.image_key("top")].shape == (16, 3, 48, 64) and batch[ACTION_IS_PAD].shape == (16, K)
    assert isinstance(batch[keys.TASK], list) and isinstance(batch[keys.TASK][0], str)
    # The numpy collate gives default_collate's batch.
    samples = [ds[i] for i in range(5)]
    ours, default = collate(samples), torch.utils.data.default_collate(samples)
    assert ours.keys() == default.keys()
    for key, value in default.items():
        assert ours[key] == value if key == keys.TASK else torch.equal(ours[key], value), key


def test_cache_off_gives_the_same_samples(all_views, source):
    uncached = _ds(source, views="all", cache=False)
    assert uncached.cache_bytes == 0 and all_views.cache_bytes == all_views.num_frames * 6 * 3 * 48 * 64
    for i in (0, 5, 3 * 40 + 2):
        a, b = all_views[i], uncached[i]
        for key in a:
            assert a[key] == b[key] if key == keys.TASK else torch.equal(a[key], b[key]), key


def test_tasks_are_sub_task_instructions_and_stats_cover_the_train_episodes(source):
    ds = _ds(source, episodes=[0, 2], views="full", cache=False)
    tasks = {s[keys.TASK] for s in _samples_of(ds, 0)}
    assert len(tasks) >= 2 and any(t.startswith("grasp the ") for t in tasks)
    actions = np.concatenate([source.columns(e, [keys.ACTION])[keys.ACTION] for e in (0, 2)])
    stats = ds.stats[keys.ACTION]
    assert int(stats["count"][0]) == len(actions) == ds.num_frames
    np.testing.assert_allclose(stats["mean"], actions.mean(0), rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(stats["max"], actions.max(0))
    assert set(ds.stats) == {keys.OBS_STATE, keys.ACTION} and {"std", "min", "q01", "q99"} <= set(stats)
    assert (ds.state_dim, ds.action_dim, ds.camera_names, ds.image_shape) == (4, 4, ["top", "wrist"], (3, 48, 64))


def test_split_is_episode_level_deterministic_and_disjoint(roots):
    for n in (2, 3, 10, 57):
        train, val = split_episodes(n, 0.2, seed=0)
        assert (train, val) == split_episodes(n, 0.2, seed=0)
        assert not set(train) & set(val) and sorted(train + val) == list(range(n))
        assert len(val) >= 1 and len(train) >= 1
    assert split_episodes(1, 0.5, seed=0) == ([0], [])  # one episode: nothing to hold out
    assert split_episodes(10, 0.0, seed=0) == (list(range(10)), [])
    assert split_episodes(57, 0.2, seed=0) != split_episodes(57, 0.2, seed=1)
    # Augmented copies stay on their original's side.
    groups = [0, 0, 2, 2, 4, 4]
    for seed in range(5):
        train, val = split_episodes(6, 0.3, seed=seed, groups=groups)
        assert all((e in val) == (groups.index(groups[e]) in val) for e in range(6))
    train, val = train_val_datasets(roots["triplets"], TRIPLETS_ID, TrainingSetConfig(chunk_size=K, cache=False))
    assert sorted(train.episodes + val.episodes) == [0, 1, 2] and len(val.episodes) == 1
    assert {int(val[i]["episode_index"]) for i in range(len(val))} == set(val.episodes)


def test_plain_collect_dataset_falls_back_to_full_views(roots):
    cfg = TrainingSetConfig(chunk_size=K, views="all", shift_pad=0)
    ds = ChunkDataset(roots["collect"], COLLECT_ID, cfg, [0, 1])
    assert ds.views == [0] and len(ds) == ds.num_frames and ds.camera_names == ["top", "wrist"]
    source = ds.source
    assert episode_groups(source) == [0, 1, 2]
    s = ds[len(ds) - 1]
    assert int(s[VIEW_INDEX]) == 0 and s[ACTION_IS_PAD].tolist() == [False] + [True] * (K - 1)
    assert s[keys.TASK] == str(source.dataset.meta.episodes[1]["tasks"][0])  # the episode's task
    frame = source.frames(1, keys.image_key("top"))[-1]
    np.testing.assert_array_equal(s[keys.image_key("top")].permute(1, 2, 0).numpy(), frame)


@pytest.mark.parametrize(
    "overrides, episodes, error, match",
    [
        (
            {"cameras": ["top", "front"]},
            None,
            ConfigError,
            r"^fit.data.cameras: camera 'front' \(key observation.images.front\)",
        ),
        (
            {"chunk_size": 10_000},
            None,
            ConfigError,
            r"^fit.data.chunk_size=10000 is larger than every episode .*\(longest: \d+ frames\)",
        ),
        ({"chunk_size": 0}, None, ConfigError, r"^fit.data.chunk_size=0 must be"),
        ({"view_probs": [0.5, 0.5]}, None, ConfigError, r"^fit.data.view_probs=\[0.5, 0.5\]"),
        ({"view_probs": [1.0, -0.5, 0.5]}, None, ConfigError, r"^fit.data.view_probs=\[1.0, -0.5, 0.5\]"),
        ({"view_probs": [0, 0, 0]}, None, ConfigError, r"^fit.data.view_probs=\[0, 0, 0\]"),
        (
            {"views": "some"},
            None,
            ConfigError,
            r"^fit.data.views='some' is not a view mode; allowed: full, sample, all",
        ),
        ({"pad_at": "chunk"}, None, ConfigError, r"^fit.data.pad_at='chunk' is not valid; allowed: subtask, episode"),
        ({"shift_pad": 13}, None, ConfigError, r"^fit.data.shift_pad=13 is out of range; allowed: an integer in 0..12"),
        ({"val_fraction": 1.0}, None, ConfigError, r"^fit.data.val_fraction=1.0 must be in \[0, 1\)"),
        # A caller's mistake, not a setting's: a plain ValueError.
        ({}, [0, 9], ValueError, r"episodes: index 9 is out of range; .* has 3 episodes"),
    ],
)
def test_bad_input_is_named(source, overrides, episodes, error, match):
    with pytest.raises(error, match=match) as info:
        _ds(source, episodes=episodes, cache=False, **overrides)
    assert "\n" not in str(info.value)


def test_nan_in_action_is_named(roots, tmp_path):
    root = tmp_path / "nan"
    shutil.copytree(roots["collect"], root)
    put_nan_in_action(root, episode=1, frame=5, dim=2)
    cfg = TrainingSetConfig(chunk_size=K, cache=False)
    ChunkDataset(root, COLLECT_ID, cfg, [0])  # episode 0 is clean
    # One line naming the dataset, episode, frame and key.
    with pytest.raises(DatasetError) as info:
        ChunkDataset(root, COLLECT_ID, cfg, [0, 1])
    assert str(info.value) == f"{root}: episode 1, frame 5: non-finite value in 'action' (dimension 2: nan)"


def test_unreadable_dataset_names_the_setting_and_root(roots, tmp_path):
    cfg = TrainingSetConfig(chunk_size=K, cache=False)
    with pytest.raises(
        DatasetError, match=rf"^fit.dataset={tmp_path} is not a LeRobotDataset v3 \(no meta/info.json\)$"
    ):
        train_val_datasets(tmp_path, COLLECT_ID, cfg, dataset_setting="fit.dataset")
    with pytest.raises(DatasetError, match=rf"^source={tmp_path} is not a LeRobotDataset v3"):  # the default name
        ChunkDataset(tmp_path, COLLECT_ID, cfg, [0])
    broken = tmp_path / "broken"
    shutil.copytree(roots["collect"], broken)
    path = next((broken / "data").rglob("*.parquet"))
    path.write_bytes(path.read_bytes()[:300])  # a truncated parquet file
    with pytest.raises(DatasetError, match=rf"^fit.dataset={broken} cannot be read as a LeRobotDataset v3: \w+"):
        train_val_datasets(broken, COLLECT_ID, cfg, dataset_setting="fit.dataset")
    source = SourceDataset.open(roots["collect"], COLLECT_ID, setting="fit.dataset")
    with pytest.raises(DatasetError, match=rf"^fit.dataset={roots['collect']} has no key 'reward', needed by x"):
        source.require("reward", "x", DatasetError)


def test_bad_segment_masks_are_named(roots, tmp_path):
    from data.segment.layout import masks_path, read_episode_masks

    segments = tmp_path / "segment"
    shutil.copytree(roots["segment"], segments)
    cfg = TrainingSetConfig(chunk_size=K, cache=False, shift_pad=0)
    masks = read_episode_masks(segments, 1)
    np.savez_compressed(masks_path(segments, 1), **{**masks, "top": masks["top"][:-1]})  # a frame short
    with pytest.raises(DatasetError) as info:
        ChunkDataset(roots["collect"], COLLECT_ID, cfg, [0, 1], segments=segments)
    message = str(info.value)
    assert (
        message.startswith(f"{masks_path(segments, 1)}: episode 1: masks for 'top' have shape ") and "\n" not in message
    )
    assert "key observation.images.top" in message
    masks_path(segments, 1).unlink()
    with pytest.raises(DatasetError, match=r"episode_000001.npz: no masks for episode 1 of "):
        ChunkDataset(roots["collect"], COLLECT_ID, cfg, [0, 1], segments=segments)
    lines = (segments / "segments.jsonl").read_text().splitlines()
    (segments / "segments.jsonl").write_text("\n".join(lines[:2]) + "\n")  # as with segment.max_episodes=2
    with pytest.raises(DatasetError, match=r"no sub-tasks for episode 2 of .* segment.max_episodes"):
        ChunkDataset(roots["collect"], COLLECT_ID, cfg, [0, 2], segments=segments)
    with pytest.raises(DatasetError, match=r"no_such is not stage=segment's output for .* \(no segments.jsonl\)$"):
        ChunkDataset(roots["collect"], COLLECT_ID, cfg, [0], segments=tmp_path / "no_such")


# ---------------------------------------------------------------------------------------- from segment output


@pytest.fixture(scope="module")
def from_segment(roots) -> ChunkDataset:
    """The collect dataset read with its segment output: in-memory views and focus targets."""
    cfg = TrainingSetConfig(chunk_size=K, views="all", shift_pad=0)
    return ChunkDataset(roots["collect"], COLLECT_ID, cfg, [0, 1], segments=roots["segment"])


def test_segment_output_gives_views_sub_task_instructions_and_focus_targets(from_segment, roots):
    from data.segment.layout import read_episode_masks, read_segments

    ds = from_segment
    assert ds.views == [0, 1, 2] and len(ds) == 3 * ds.num_frames
    seg = {s.episode_index: s for s in read_segments(roots["segment"])}[1]
    masks = read_episode_masks(roots["segment"], 1)
    source = ds.source
    positions = source.columns(1, [keys.GT_OBJECT_POSITIONS])[keys.GT_OBJECT_POSITIONS]
    for sub in seg.subtasks:
        t = (sub.start + sub.end) // 2
        g = int(np.flatnonzero((ds.columns.episode_of == 1) & (ds.columns.frame_index == t))[0])
        full, masked, crop = (ds[3 * g + v] for v in range(3))
        assert full[keys.TASK] == masked[keys.TASK] == sub.instruction  # the sub-task's, not the episode's
        frame = source.frames(1, keys.image_key("top"))[t]
        np.testing.assert_array_equal(full[keys.image_key("top")].permute(1, 2, 0).numpy(), frame)
        # Focus masks: the sub-task's target and related object in this frame's instance ids.
        focus = full[keys.focus_mask_key("top")].numpy()
        assert focus.shape == (2, 48, 64) and focus.dtype == np.uint8
        np.testing.assert_array_equal(focus[0], masks["top"][t] == sub.target_id)
        np.testing.assert_array_equal(focus[1], (masks["top"][t] == sub.related_id) & (sub.related_id > 0))
        assert full[keys.FOCUS_PRESENT].tolist() == [True, sub.related_id > 0]
        expected = positions[t].reshape(-1, 3)[[sub.target_id - 1, max(sub.related_id, 1) - 1]]
        np.testing.assert_allclose(full[keys.FOCUS_POSITIONS][0].numpy(), expected[0])
        if sub.related_id:
            np.testing.assert_allclose(full[keys.FOCUS_POSITIONS][1].numpy(), expected[1])
        # The masked view keeps exactly the relevant pixels; its focus masks are the full view's.
        keep = np.isin(masks["top"][t], sub.relevant_ids)
        got = masked[keys.image_key("top")].permute(1, 2, 0).numpy()
        np.testing.assert_array_equal(got[keep], frame[keep])
        assert got[~keep].max() == 0
        assert torch.equal(masked[keys.focus_mask_key("top")], full[keys.focus_mask_key("top")])
        for s in (masked, crop):
            for key in (keys.OBS_STATE, keys.ACTION, ACTION_IS_PAD):
                assert torch.equal(s[key], full[key]), key


def test_random_shift_runs_on_training_samples_only(roots):
    cfg = TrainingSetConfig(chunk_size=K, views="full", shift_pad=4)
    train = ChunkDataset(roots["collect"], COLLECT_ID, cfg, [0], segments=roots["segment"])
    val = ChunkDataset(roots["collect"], COLLECT_ID, cfg, [0], train=False, segments=roots["segment"])
    frames = train.source.frames(0, keys.image_key("top"))
    moved = 0
    for g in range(0, train.num_frames, 7):
        t = int(train[g][FRAME_INDEX])
        shifted, plain = train[g][keys.image_key("top")].numpy(), val[g][keys.image_key("top")].numpy()
        np.testing.assert_array_equal(plain.transpose(1, 2, 0), frames[t])  # validation: never shifted
        moved += not np.array_equal(shifted, plain)
        # The focus masks move with the pixels: the target's pixels keep their colour.
        focus = train[g][keys.focus_mask_key("top")].numpy()[0].astype(bool)
        if focus.any():
            unshifted = val[g][keys.focus_mask_key("top")].numpy()[0].astype(bool)
            assert abs(int(focus.sum()) - int(unshifted.sum())) <= 4 * 8 + 16  # only edge rows / columns change
    assert moved >= 0.8 * len(range(0, train.num_frames, 7))
    # Reproducible: the same sample of the same epoch is shifted the same way.
    assert torch.equal(train[3][keys.image_key("wrist")], train[3][keys.image_key("wrist")])


def test_the_action_space_is_told_from_the_data(roots):
    """The tabletop's actions are end-effector targets; the same trajectories recorded as deltas are told apart."""
    from data.training.stats import action_space

    src = SourceDataset.open(roots["collect"], COLLECT_ID)
    cols = src.columns(0, [keys.OBS_STATE, keys.ACTION])
    state, action = cols[keys.OBS_STATE], cols[keys.ACTION]
    assert action_space(state, action) == "absolute"
    delta = action.copy()
    delta[:, :3] = action[:, :3] - state[:, :3]
    assert action_space(state, delta) == "delta"
    train, _ = train_val_datasets(roots["collect"], COLLECT_ID, TrainingSetConfig(chunk_size=K), seed=0)
    assert train.action_space == "absolute"

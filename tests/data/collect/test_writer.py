"""data/collect/writer.py: what our stages add around lerobot's dataset writer."""

import os
import threading

import av
import numpy as np
import pytest

from data.collect.writer import keep_scheduling

pytestmark = pytest.mark.skipif(not hasattr(os, "sched_getscheduler"), reason="Linux scheduling API")


def _encode_av1(path) -> None:
    with av.open(str(path), "w") as container:
        stream = container.add_stream("libsvtav1", rate=10)
        stream.width, stream.height, stream.pix_fmt = 64, 48, "yuv420p"
        for _ in range(3):
            frame = av.VideoFrame.from_ndarray(np.zeros((48, 64, 3), np.uint8), format="rgb24")
            for packet in stream.encode(frame):
                container.mux(packet)
        for packet in stream.encode():
            container.mux(packet)


def _policy_after(fn) -> int:
    """Scheduling policy of a fresh thread after it ran fn (a thread, so this test's own thread is untouched)."""
    out = {}

    def run():
        fn()
        out["policy"] = os.sched_getscheduler(0)

    t = threading.Thread(target=run)
    t.start()
    t.join()
    return out["policy"]


def test_keep_scheduling_undoes_svt_av1_switching_a_root_thread_to_real_time(tmp_path):
    if os.geteuid() != 0:
        pytest.skip("SVT-AV1 only raises the priority of threads that run as root")
    # The precondition this guard exists for: without it, the encoding thread comes back SCHED_FIFO.
    assert _policy_after(lambda: _encode_av1(tmp_path / "a.mp4")) == os.SCHED_FIFO

    def guarded():
        with keep_scheduling():
            _encode_av1(tmp_path / "b.mp4")

    assert _policy_after(guarded) == os.SCHED_OTHER


def test_label_map_stats_match_lerobots_keys_and_shapes_with_exact_quantiles():
    from lerobot.datasets.compute_stats import DEFAULT_QUANTILES, get_feature_stats

    from data.collect.writer import label_map_stats

    rng = np.random.default_rng(0)
    masks = rng.integers(0, 6, size=(40, 12, 16)).astype(np.uint8) * (rng.random((40, 12, 16)) < 0.3)
    ours = label_map_stats(masks, DEFAULT_QUANTILES)
    theirs = get_feature_stats(masks, axis=0, keepdims=False, quantile_list=DEFAULT_QUANTILES)
    assert set(ours) == set(theirs)
    assert all(ours[k].shape == theirs[k].shape for k in theirs)
    columns = masks.reshape(-1, 16).astype(np.float64)
    for k in ("min", "max", "mean", "std", "count"):
        np.testing.assert_allclose(ours[k], theirs[k], rtol=1e-5)
    for q in DEFAULT_QUANTILES:
        key = f"q{int(q * 100):02d}"
        np.testing.assert_array_equal(ours[key], np.quantile(columns, q, axis=0, method="inverted_cdf"))
        # lerobot's histogram estimate of an integer quantile lands within a fraction of an id of the exact one.
        np.testing.assert_allclose(ours[key], theirs[key], atol=0.05)


def _write_two_episodes(root, lean: bool, **create) -> None:
    from data.collect.writer import create_dataset, finalize, save_episode

    features = {
        "observation.images.top": {"dtype": "video", "shape": (16, 16, 3), "names": ["height", "width", "channels"]},
        "ground_truth.masks.top": {"dtype": "uint8", "shape": (16, 16), "names": ["height", "width"]},
        "observation.state": {"dtype": "float32", "shape": (4,), "names": None},
    }
    dataset = create_dataset(repo_id="local/t", fps=10, features=features, root=root, **create)
    rng = np.random.default_rng(1)
    for _ in range(2):
        for _ in range(6):
            dataset.add_frame(
                {
                    "observation.images.top": rng.integers(0, 255, (16, 16, 3), dtype=np.uint8),
                    "ground_truth.masks.top": rng.integers(0, 4, (16, 16), dtype=np.uint8),
                    "observation.state": rng.random(4, dtype=np.float32),
                    "task": "pick",
                }
            )
        if lean:
            save_episode(dataset)
        else:
            with keep_scheduling():
                dataset.save_episode(parallel_encoding=False)
    finalize(dataset)


def test_save_episode_writes_the_rows_and_stats_lerobot_writes(tmp_path):
    import json

    import pyarrow.parquet as pq

    _write_two_episodes(tmp_path / "lean", lean=True)
    _write_two_episodes(tmp_path / "lerobot", lean=False)
    files = sorted((tmp_path / "lerobot" / "data").rglob("*.parquet"))
    assert files
    for path in files:
        theirs = pq.read_table(path)
        ours = pq.read_table(tmp_path / "lean" / path.relative_to(tmp_path / "lerobot"))
        assert theirs.num_rows == 12 and ours.equals(theirs)
        # The same features schema; lerobot's map pass only adds a `fingerprint` of itself.
        features = [json.loads(t.schema.metadata[b"huggingface"])["info"]["features"] for t in (ours, theirs)]
        assert features[0] == features[1]
    ours, theirs = (json.loads((tmp_path / d / "meta" / "stats.json").read_text()) for d in ("lean", "lerobot"))
    assert set(ours) == set(theirs)
    for key in theirs:
        assert set(ours[key]) == set(theirs[key])
        for stat in ("min", "max", "mean", "count"):
            np.testing.assert_allclose(ours[key][stat], theirs[key][stat], rtol=1e-5, atol=1e-6)


def test_episodes_split_over_video_files_read_back_as_written(tmp_path):
    from data.segment.source import SourceDataset

    _write_two_episodes(tmp_path / "one", lean=True)
    _write_two_episodes(tmp_path / "split", lean=True, video_files_size_in_mb=1e-6)  # a new file per episode
    key = "observation.images.top"
    videos = {d: sorted((tmp_path / d / "videos").rglob("*.mp4")) for d in ("one", "split")}
    assert len(videos["one"]) == 1 and len(videos["split"]) == 2
    one, split = (SourceDataset.open(tmp_path / d, "local/t") for d in ("one", "split"))
    pairs = zip(one.frames_of_episodes(key, [0, 1]), split.frames_of_episodes(key, [0, 1]), strict=True)
    for (ep_a, a), (ep_b, b) in pairs:
        assert ep_a == ep_b and a.shape == b.shape == (6, 16, 16, 3)
        np.testing.assert_array_equal(a, b)

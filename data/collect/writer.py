"""Small wrappers around lerobot's dataset writer shared by the stages that write datasets."""

from __future__ import annotations

import contextlib
import os
import shutil
import warnings
from collections.abc import Iterator
from pathlib import Path

import numpy as np


def quiet_encoders() -> None:
    """Keep SVT-AV1's per-video configuration dump, FFmpeg's per-file notes ("moving the moov atom")
    and datasets' map bars off the console, where they would bury the stage's own progress bar."""
    os.environ.setdefault("SVT_LOG", "1")
    os.environ.setdefault("HF_DATASETS_DISABLE_PROGRESS_BARS", "1")
    # The variable is what keeps them off: lerobot re-enables datasets' bars after each load, and datasets refuses
    # with this warning, which would otherwise land in the middle of the stage's output.
    warnings.filterwarnings("ignore", message="Cannot enable progress bars", category=UserWarning)
    import av
    import datasets

    av.logging.set_libav_level(av.logging.ERROR)
    datasets.disable_progress_bars()


def remove_staging_images(root: Path) -> None:
    """lerobot stages frames as PNGs under images/ for the video encoder and leaves the empty folders."""
    images = Path(root) / "images"
    if images.is_dir() and not any(p.is_file() for p in images.rglob("*")):
        shutil.rmtree(images)


# lerobot's streaming encoder drops a frame, with only a log warning, when a camera's queue stays full for 0.1 s; on a
# busy 2-core machine it did. Our stages add the frames of an episode that is already in memory, so the producer
# always outruns the encoder and the queue fills to the episode's length whatever its bound: an unbounded queue
# (maxsize 0) costs no more memory than that and never drops.
UNBOUNDED_ENCODER_QUEUE = 0


def video_encoder():
    """The camera videos' encoder: H.264 at 4:4:4 chroma, constant quality 0 (near-lossless), 2-frame GOPs.

    lerobot's default (SVT-AV1, 4:2:0 chroma, CRF 30) halves the colour resolution: on 96 x 128 tabletop frames
    the decoded training frames were 30 dB from the renders a policy sees at evaluation (up to 247 levels off at
    object edges, where the colour that names the target lives). H.264 4:4:4 CRF 0: 52 dB, at most 2 levels off,
    1.2 KB per frame, and a third of SVT-AV1's encoding time (measured on 200 frames, one core). Short GOPs keep
    random access cheap for readers that seek.
    """
    from lerobot.configs.video import RGBEncoderConfig

    return RGBEncoderConfig(vcodec="h264", pix_fmt="yuv444p", crf=0, g=2, preset="veryfast")


# lerobot appends each episode's video to its camera's current file by re-muxing that whole file, packet by packet in
# Python, and starts a new file only past `video_files_size_in_mb` (default 200). Our frames are ~1.2 KB, so at the
# default every camera stayed in one file and the append grew with the dataset: collect slowed from 0.6 s per episode
# over the first 100 to 1.1 s near episode 400 (600 episodes, 2-core AMD EPYC), 70 % of it re-muxing. 2 MB files
# (~1700 frames, ~27 episodes of 63 frames) bound the re-mux; readers take the file from each episode's metadata.
VIDEO_FILE_SIZE_MB = 2


def create_dataset(**kwargs):
    """`LeRobotDataset.create(**kwargs)` with videos encoded as frames are added (`video_encoder()`), a queue
    that never drops, and small video files (`VIDEO_FILE_SIZE_MB`)."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    return LeRobotDataset.create(
        **{"video_files_size_in_mb": VIDEO_FILE_SIZE_MB, **kwargs},
        use_videos=True,
        streaming_encoding=True,
        encoder_queue_maxsize=UNBOUNDED_ENCODER_QUEUE,
        rgb_encoder=video_encoder(),
    )


@contextlib.contextmanager
def keep_scheduling() -> Iterator[None]:
    """Put the calling thread's scheduling policy back as it was after the block.

    SVT-AV1 (lerobot's default video encoder), run as root, switches the thread that opens it to SCHED_FIFO at
    priority 99 and leaves it there; every process started from that thread afterwards inherits it. On our 2-core
    machine two such processes spinning in an OpenMP wait starved everything else: a 2-step test fit ran for 30
    minutes. Encoding goes through here, so the pipeline's later stages and workers run at normal priority.
    """
    if not hasattr(os, "sched_getscheduler"):  # not Linux
        yield
        return
    policy, param = os.sched_getscheduler(0), os.sched_getparam(0)
    try:
        yield
    finally:
        if (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority) != (policy, param.sched_priority):
            os.sched_setscheduler(0, policy, param)


def label_map_stats(array: np.ndarray, quantiles: list[float]) -> dict[str, np.ndarray]:
    """lerobot's per-episode statistics of a (T, H, W) feature, computed in one vectorised pass.

    Same keys and shapes as `lerobot.datasets.compute_stats.get_feature_stats(array, axis=0, keepdims=False)`:
    per column W, over the T * H values above it. lerobot fills a histogram per column and searches it once per
    quantile in Python; for our two (96, 128) instance-id masks that was 0.25 s of every episode. Exact quantiles
    here, in the sense lerobot's histogram search approximates (the smallest value whose CDF reaches q: an id, never
    a blend of two)."""
    columns = array.reshape(-1, array.shape[-1]).astype(np.float64)
    stats = {
        "min": columns.min(axis=0),
        "max": columns.max(axis=0),
        "mean": columns.mean(axis=0),
        "std": columns.std(axis=0),
        "count": np.array([array.shape[0]], dtype=np.int64),
    }
    for q, value in zip(quantiles, np.quantile(columns, quantiles, axis=0, method="inverted_cdf"), strict=True):
        stats[f"q{int(q * 100):02d}"] = value
    return stats


def _is_label_map(feature: dict) -> bool:
    return feature["dtype"] in ("uint8", "int16", "int32", "int64") and len(feature["shape"]) == 2


# scripts/bench_collect.py turns this off to time lerobot's own per-episode path beside ours.
LEAN_EPISODE_WRITES = True


@contextlib.contextmanager
def _lean_episode_writes(writer_module) -> Iterator[None]:
    """Two of lerobot's per-episode costs, made cheap for the duration of one `save_episode`:

    - statistics of 2-D integer features (our ground-truth masks) through `label_map_stats`; all others as lerobot
      computes them;
    - `embed_images`, a per-row `datasets.map` that only changes tables holding embeddable features (`Image`,
      `Audio`): ours hold none (cameras are videos), and the pass cost 0.19 s of every 63-frame episode in Array2D
      schema conversions.
    Together they were 0.44 of every episode's 0.85 s on 2 cores (AMD EPYC, 100 episodes). The parquet rows are the
    same bytes; tests/data/test_writer.py checks both against lerobot's own functions.
    """
    if not LEAN_EPISODE_WRITES:
        yield
        return
    from datasets.features.features import require_storage_embed
    from lerobot.datasets.compute_stats import DEFAULT_QUANTILES

    compute_episode_stats, embed_images = writer_module.compute_episode_stats, writer_module.embed_images

    def episode_stats(episode_data: dict, features: dict, quantile_list: list[float] | None = None) -> dict:
        quantiles = quantile_list or DEFAULT_QUANTILES
        label_maps = {k for k in episode_data if k in features and _is_label_map(features[k])}
        others = {k: v for k, v in episode_data.items() if k not in label_maps}
        stats = compute_episode_stats(others, features, quantiles)
        stats.update({k: label_map_stats(np.asarray(episode_data[k]), quantiles) for k in label_maps})
        return stats

    def embed_if_needed(dataset):
        if any(require_storage_embed(feature) for feature in dataset.features.values()):
            return embed_images(dataset)
        return dataset

    writer_module.compute_episode_stats, writer_module.embed_images = episode_stats, embed_if_needed
    try:
        yield
    finally:
        writer_module.compute_episode_stats, writer_module.embed_images = compute_episode_stats, embed_images


def save_episode(dataset) -> None:
    """`dataset.save_episode()`, refusing an episode whose video lost frames (the encoder only warns about it).

    In-process encoding: with small cameras a process pool per episode costs more than it saves.
    """
    from lerobot.datasets import dataset_writer

    encoder = getattr(getattr(dataset, "writer", None), "_streaming_encoder", None)
    dropped = {k: n for k, n in (getattr(encoder, "_dropped_frames", None) or {}).items() if n}
    if dropped:
        raise RuntimeError(f"the video encoder dropped frames {dropped}; the episode is not saved")
    with keep_scheduling(), _lean_episode_writes(dataset_writer):
        dataset.save_episode(parallel_encoding=False)


def finalize(dataset) -> None:
    """`dataset.finalize()` (flushes the last episode's videos) at normal scheduling priority afterwards."""
    with keep_scheduling():
        dataset.finalize()

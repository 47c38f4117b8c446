"""Data-stage speed on this machine: segment (sim masks), triplets + captions, and SAM encoder calls.

    .venv/bin/python scripts/bench_triplets.py [--task pick_place] [--episodes 6]

Triplets is timed three ways in the same process: views + captions computed in memory only (the
competitor that writes nothing), the `views` layout written, and both layouts written; each prints its
ratio to the in-memory rate. SAM runs with the tiny random model (the count of image-encoder calls per
frame depends only on the keyframe stride, not on the model's size).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from data.sim.gl import ensure_gl  # noqa: E402

ensure_gl()  # MuJoCo reads MUJOCO_GL once, when first imported: choose it before that

import numpy as np  # noqa: E402

from data import keys  # noqa: E402
from data.collect.demonstrations import CollectConfig, collect_demonstrations  # noqa: E402
from data.segment import SamConfig, SegmentConfig, segment_dataset  # noqa: E402
from data.segment.layout import read_episode_masks, read_segments  # noqa: E402
from data.segment.source import SourceDataset  # noqa: E402
from data.sim.config import EnvConfig  # noqa: E402
from data.triplets.build import TripletsConfig, build_triplets, episode_views  # noqa: E402
from data.triplets.captions import caption_episode  # noqa: E402


def in_memory_rate(segment_root: Path, collect_root: Path, cfg: TripletsConfig) -> float:
    """Frames/s of decoding + views + captions with nothing written."""
    src = SourceDataset.open(collect_root, "local/tabletop")
    cameras = ["top", "wrist"]
    rng = np.random.default_rng(0)
    frames, start = 0, time.perf_counter()
    for seg in read_segments(segment_root):
        images = {keys.image_key(c): src.frames(seg.episode_index, keys.image_key(c)) for c in cameras}
        cols = src.columns(seg.episode_index, [keys.OBS_STATE, keys.ACTION, keys.GT_OBJECT_POSITIONS])
        masks = read_episode_masks(segment_root, seg.episode_index)
        captions = caption_episode(
            seg, cols.pop(keys.GT_OBJECT_POSITIONS), cols[keys.OBS_STATE][:, :3], masks, cfg.captions
        )
        episode_views(seg, images, masks, cols, cameras, cfg, captions, rng)
        frames += seg.length
    return frames / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", default="pick_place")
    parser.add_argument("--episodes", type=int, default=6)
    args = parser.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        collect_demonstrations(
            tmp / "collect", CollectConfig(task=args.task, episodes=args.episodes), EnvConfig(), seed=0
        )
        start = time.perf_counter()
        seg_summary = segment_dataset(tmp / "segment", SegmentConfig(), tmp / "collect")
        segment_fps = seg_summary["frames"] / (time.perf_counter() - start)

        base = TripletsConfig(preview=False)
        memory = in_memory_rate(tmp / "segment", tmp / "collect", base)
        one = build_triplets(tmp / "t1", dataclasses.replace(base, views_as_episodes=False), tmp / "segment")
        both = build_triplets(tmp / "t2", base, tmp / "segment")

        sam_rows = []
        for stride in (1, 5, 10):
            cfg = SegmentConfig(masks="sam", sam=SamConfig(model_type="tiny", keyframe_stride=stride))
            summary = segment_dataset(tmp / f"sam{stride}", cfg, tmp / "collect")
            sam_rows.append((stride, summary["sam_encoder_calls"], summary["frames"] * len(summary["cameras"])))

    print()
    print(
        f"machine: {os.cpu_count()} CPUs, no GPU; task={args.task}, {args.episodes} episodes, 96x128, cameras top+wrist"
    )
    print(f"segment (labels + sim masks + quality checks): {segment_fps:8.1f} frames/s")
    print(f"triplets views + captions, in memory         : {memory:8.1f} frames/s  (1.00x)")
    rate = one["frames_per_second"]
    print(f"triplets written, views layout               : {rate:8.1f} frames/s  ({rate / memory:.2f}x)")
    rate = both["frames_per_second"]
    print(f"triplets written, views + views_as_episodes  : {rate:8.1f} frames/s  ({rate / memory:.2f}x)")
    for stride, calls, camera_frames in sam_rows:
        print(
            f"sam keyframe_stride={stride:<2}: {calls} encoder calls for {camera_frames} camera-frames "
            f"= {calls / camera_frames:.3f} per camera-frame"
        )


if __name__ == "__main__":
    main()

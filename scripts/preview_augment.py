"""A picture of what fit's per-sample augmentation does (data/triplets/sample_augment.py): one row per operation, the
same frames in every row, each camera with the target's focus mask outlined (it must stay on the object).

    .venv/bin/python scripts/preview_augment.py [--dataset DIR/collect --segments DIR/segment] \
        [--out docs/augment_preview.png]

Without --dataset it collects and segments 2 pick_place episodes in a temporary folder first.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from data.sim.gl import ensure_gl  # noqa: E402

ensure_gl()

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from data import keys  # noqa: E402
from data.training.config import TrainingSetConfig  # noqa: E402
from data.training.dataset import ChunkDataset  # noqa: E402
from data.triplets.sample_augment import AUGMENT_OPS, SampleAugmentConfig  # noqa: E402

ROWS = [("none", []), *((op, [op]) for op in AUGMENT_OPS), ("all", list(AUGMENT_OPS))]


def preview(dataset: Path, segments: Path, out: Path, frames: int = 3, scale: int = 2) -> Path:
    rows = []
    for name, ops in ROWS:
        cfg = TrainingSetConfig(views="full", shift_pad=0, augment=SampleAugmentConfig(ops=ops, prob=1.0))
        ds = ChunkDataset(dataset, "local/preview", cfg, [0], seed=0, train=True, segments=segments)
        tiles = []
        for g in np.linspace(0, len(ds) - 1, frames).astype(int):
            sample = ds[int(g)]
            for cam in ds.camera_names:
                image = np.ascontiguousarray(sample[keys.image_key(cam)].numpy().transpose(1, 2, 0))
                target = sample[keys.focus_mask_key(cam)].numpy()[0]
                edge = cv2.morphologyEx(target, cv2.MORPH_GRADIENT, np.ones((3, 3), np.uint8)) > 0
                image[edge] = 255
                tiles.append(image)
        row = np.concatenate(tiles, axis=1)
        row = cv2.resize(row, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
        label = np.full((row.shape[0], 150, 3), 255, np.uint8)
        cv2.putText(label, name, (6, row.shape[0] // 2 + 6), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (0, 0, 0), 1, cv2.LINE_AA)
        rows.append(np.concatenate([label, row], axis=1))
    out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(out), cv2.cvtColor(np.concatenate(rows, axis=0), cv2.COLOR_RGB2BGR))
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--dataset", type=Path, default=None)
    parser.add_argument("--segments", type=Path, default=None)
    parser.add_argument("--out", type=Path, default=Path("docs/augment_preview.png"))
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        dataset, segments = args.dataset, args.segments
        if dataset is None:
            from data.collect.demonstrations import CollectConfig, collect_demonstrations
            from data.segment import SegmentConfig, segment_dataset
            from data.sim.config import EnvConfig

            dataset, segments = Path(tmp) / "collect", Path(tmp) / "segment"
            collect_demonstrations(dataset, CollectConfig(episodes=2, workers=0, contact_sheet=False), EnvConfig(), 1)
            segment_dataset(segments, SegmentConfig(), dataset)
        elif segments is None:
            parser.error("--dataset needs --segments (stage=segment's output for it: the masks)")
        print(preview(dataset, segments, args.out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

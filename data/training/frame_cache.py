"""The training set's pixels: every frame of its image keys decoded once into a uint8 cache in RAM, or decoded one
frame at a time (`fit.data.cache=false`, for datasets larger than RAM; far slower).

The cache makes `ChunkDataset.__getitem__` array indexing; DataLoader workers started by fork share it
copy-on-write.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from data.errors import ConfigError, DatasetError
from data.segment.source import SourceDataset
from data.training.chunk_columns import ChunkColumns
from data.training.config import KEY


class FrameStore:
    """(3, H, W) uint8 frames of `image_keys` by row g of the set (`columns`)."""

    def __init__(
        self,
        source: SourceDataset,
        image_keys: list[str],
        episodes: list[int],
        columns: ChunkColumns,
        cache: bool,
    ):
        self.source = source
        self.episodes = list(episodes)
        self.columns = columns
        self.cache: dict[str, np.ndarray] | None = self._build(image_keys) if cache else None

    def frame(self, key: str, g: int) -> np.ndarray:
        """Frame g of `key`: (3, H, W) uint8, a copy (a caller normalising in place must not write into the
        cache)."""
        return self.cache[key][g].copy() if self.cache is not None else self._decode(key, g)

    @property
    def nbytes(self) -> int:
        """RAM held by the cache (0 without one)."""
        return sum(a.nbytes for a in self.cache.values()) if self.cache else 0

    def _build(self, image_keys: list[str]) -> dict[str, np.ndarray]:
        src, cols = self.source, self.columns
        n = cols.n_frames
        shapes = {key: src.image_shape(key) for key in image_keys}
        need = sum(n * 3 * h * w for h, w in shapes.values())
        available = _mem_available()
        if available is not None and need > available:
            raise ConfigError(
                f"{KEY}.cache=true needs {need / 2**30:.1f} GiB for {n} frames x {len(shapes)} image keys, "
                f"more than the {available / 2**30:.1f} GiB available; set {KEY}.cache=false or use fewer cameras"
            )
        cache = {}
        starts = dict(zip(self.episodes, cols.episode_starts(), strict=True))
        for key, (h, w) in shapes.items():
            # Stored channel-first, transposed once here, so a sample is one contiguous (3, H, W) copy.
            out = np.empty((n, 3, h, w), dtype=np.uint8)
            for ep, frames in src.frames_of_episodes(key, self.episodes):  # (T, H, W, C) each
                start = starts[ep]
                length = cols.episode_length(ep)
                if frames.shape[0] != length or frames.shape[1:3] != (h, w):
                    raise DatasetError(
                        f"{src.root}: episode {ep}: '{key}' decoded to {frames.shape[:3]} (frames, H, W), expected "
                        f"({length}, {h}, {w})"
                    )
                if frames.shape[-1] == 1:
                    frames = np.repeat(frames, 3, axis=-1)
                out[start : start + length] = frames[..., :3].transpose(0, 3, 1, 2)
            cache[key] = out
        return cache

    def _decode(self, key: str, g: int) -> np.ndarray:
        """Frame g of `key` without the cache -> (3, H, W) uint8."""
        src, cols = self.source, self.columns
        ep = int(cols.episode_of[g])
        if src.features[key]["dtype"] == "video":
            from lerobot.datasets.video_utils import decode_video_frames

            meta = src.dataset.meta
            ts = float(meta.episodes[ep][f"videos/{key}/from_timestamp"]) + float(cols.timestamp[g])
            frames = decode_video_frames(
                src.root / meta.get_video_file_path(ep, key),
                [ts],
                src.dataset.tolerance_s,
                backend="pyav",
                return_uint8=True,
            )
            out = frames[0].numpy()
            return np.ascontiguousarray(np.repeat(out, 3, axis=0) if out.shape[0] == 1 else out[:3])
        start, _ = src.episode_range(ep)
        row = start + g - int(cols.episode_start[g])
        return chw_uint8(src.dataset.hf_dataset[row][key])[:3]


def chw_uint8(image: Any) -> np.ndarray:
    """One stored image (PIL, HWC / CHW array, uint8 or float in [0, 1]) -> (3, H, W) uint8."""
    out = np.asarray(image)
    if out.ndim == 2:
        out = out[..., None]
    if out.shape[-1] not in (1, 3, 4) and out.shape[0] in (1, 3, 4):  # channel-first storage
        out = out.transpose(1, 2, 0)
    if out.dtype != np.uint8:
        out = np.clip(np.round(out * 255.0 if out.max() <= 1.0 else out), 0, 255).astype(np.uint8)
    return np.ascontiguousarray(out.transpose(2, 0, 1))


def _mem_available() -> int | None:
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return None

"""Which cameras and views a training set has, and the per-sample view draw.

A camera's views are its full key and, on stage=triplets' output, its `_masked` / `_crop` keys (with stage=segment's
output they are drawn from the masks instead). Which view a sample shows is a function of (seed, epoch, index)
alone, so every DataLoader worker and DDP rank draws the same one.
"""

from __future__ import annotations

from data import keys
from data.errors import ConfigError, DatasetError
from data.keys import VIEWS
from data.segment.source import SourceDataset, camera_name
from data.training.config import KEY


def resolve_cameras(source: SourceDataset, wanted: list[str], mask_keys: set[str] = frozenset()) -> list[str]:
    """`fit.data.cameras` (empty = every camera that is not the _masked / _crop view of another one). A mask key
    (`mask_keys`) is never a camera: a robot has no target mask at run time, so a policy must not learn from one."""
    names = [camera_name(k) for k in source.visual_keys() if k not in mask_keys]
    if wanted:
        masks = [c for c in wanted if keys.image_key(c) in mask_keys]
        if masks:
            raise ConfigError(
                f"{KEY}.cameras: '{masks[0]}' (key {keys.image_key(masks[0])}) holds masks, not camera frames (stage="
                f"segment reads it as masks); a policy input must exist at run time; cameras: {', '.join(names)}"
            )
        missing = [c for c in wanted if c not in names]
        if missing:
            raise ConfigError(
                f"{KEY}.cameras: camera '{missing[0]}' (key {keys.image_key(missing[0])}) is not in "
                f"{source.root}; it has cameras: {', '.join(names)}"
            )
        return list(wanted)
    views = {f"{c}_{v}" for c in names for v in VIEWS[1:]}
    cams = [c for c in names if c not in views]
    if not cams:
        raise DatasetError(f"{source.root} has no camera (no observation.images.* key)")
    return cams


def resolve_view_keys(source: SourceDataset, cameras: list[str], from_segments: bool) -> dict[str, list[str | None]]:
    """camera -> [full key, masked key or None, crop key or None]. With segment output (`from_segments`) the views
    come from its masks instead (a views dataset's own _masked / _crop keys are not read then)."""
    out = {}
    for cam in cameras:
        full = keys.image_key(cam)
        row: list[str | None] = [full]
        if from_segments:
            out[cam] = [full, None, None]
            continue
        for view in VIEWS[1:]:
            key = keys.image_key(f"{cam}_{view}")
            if source.has(key):
                if source.image_shape(key) != source.image_shape(full):
                    raise DatasetError(
                        f"{source.root}: {key} is {source.image_shape(key)} but {full} is "
                        f"{source.image_shape(full)}; views of one camera must share a size"
                    )
                row.append(key)
            else:
                row.append(None)
        out[cam] = row
    return out


_M64 = (1 << 64) - 1


def _mix(x: int) -> int:
    """splitmix64: a stateless 64-bit hash, so a view depends on (seed, epoch, index) only."""
    x = (x + 0x9E3779B97F4A7C15) & _M64
    x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & _M64
    x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & _M64
    return x ^ (x >> 31)


def uniform(seed: int, epoch: int, index: int) -> float:
    """A number in [0, 1) from (seed, epoch, index)."""
    return (_mix(_mix(_mix(seed & _M64) ^ (epoch & _M64)) ^ index) >> 11) / float(1 << 53)

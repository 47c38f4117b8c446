"""Small wrappers around lerobot's dataset writer shared by the stages that write datasets."""

from __future__ import annotations

import os
import shutil
from pathlib import Path


def quiet_encoders() -> None:
    """Keep SVT-AV1's per-video configuration dump, FFmpeg's per-file notes ("moving the moov atom")
    and datasets' map bars off the console, where they would bury the stage's own progress bar."""
    os.environ.setdefault("SVT_LOG", "1")
    os.environ.setdefault("HF_DATASETS_DISABLE_PROGRESS_BARS", "1")
    import av
    import datasets

    av.logging.set_libav_level(av.logging.ERROR)
    datasets.disable_progress_bars()


def remove_staging_images(root: Path) -> None:
    """lerobot stages frames as PNGs under images/ for the video encoder and leaves the empty folders."""
    images = Path(root) / "images"
    if images.is_dir() and not any(p.is_file() for p in images.rglob("*")):
        shutil.rmtree(images)

"""Tiny random vision towers for the CPU demo and the tests, written with `save_pretrained` so they load through the
same `from_pretrained` path as a user's real SigLIP.

Nothing is downloaded: the weights are a fixed function of the seed (drawn in a forked RNG, so building one changes
no caller's random stream), and the folder is written to a temporary name and renamed, so processes that race to
build it (DDP ranks) never see half a model.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

import torch

from models.tiny import DEMO_SIGLIP_VISION

# The CPU demo's tower (96 x 96 input, 36 tokens); its sizes are in the one table of tiny sizes, models/tiny.py.
DEMO_VISION = DEMO_SIGLIP_VISION
TINY_MARKER = "objmask_tiny.json"


def cache_dir() -> Path:
    """Where built-in tiny models live: $OBJMASK_CACHE, else $XDG_CACHE_HOME/objmask, else ~/.cache/objmask."""
    if os.environ.get("OBJMASK_CACHE"):
        return Path(os.environ["OBJMASK_CACHE"])
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "objmask"


def save_tiny_vision_tower(folder: str | Path, seed: int = 0, **sizes) -> Path:
    """A random SiglipVisionModel (DEMO_VISION sizes, overridden by `sizes`) saved into `folder` (created)."""
    from transformers import SiglipVisionConfig, SiglipVisionModel

    folder = Path(folder)
    # No pooling head: the policy reads per-patch tokens, and an unused head would only carry dead weights.
    config = SiglipVisionConfig(**{**DEMO_VISION, **sizes}, vision_use_head=False)
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        model = SiglipVisionModel(config)
    model.save_pretrained(folder)
    (folder / TINY_MARKER).write_text(json.dumps({"seed": seed, "sizes": {**DEMO_VISION, **sizes}}, indent=2))
    return folder


def demo_vision_tower() -> str:
    """`${tiny_vision_tower:}` in configs/policy/pi.yaml: the demo's random tower, built once into the cache."""
    target = cache_dir() / "tiny_siglip_vision_v1"
    if (target / TINY_MARKER).is_file():
        return str(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".tiny_siglip_vision.", dir=target.parent))
    try:
        save_tiny_vision_tower(tmp)
        try:
            tmp.rename(target)
        except OSError:
            if not (target / TINY_MARKER).is_file():  # another process won the race: fine; anything else: raise
                raise
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return str(target)


__all__ = ["DEMO_VISION", "cache_dir", "demo_vision_tower", "save_tiny_vision_tower"]

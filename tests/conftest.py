"""Test-wide environment: no network, headless MuJoCo."""

import os

# Set before any test module imports mujoco / huggingface libraries.
os.environ.setdefault("MUJOCO_GL", "osmesa")
os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])
os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("HF_DATASETS_OFFLINE", "1")
os.environ.setdefault("WANDB_MODE", "offline")
# Built-in tiny models (`${tiny_vision_tower:}`) go to a per-run folder, not the user's cache.
if "OBJMASK_CACHE" not in os.environ:
    import tempfile

    os.environ["OBJMASK_CACHE"] = tempfile.mkdtemp(prefix="objmask-test-cache-")


import subprocess  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import pytest  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _train(*overrides: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """`python -m train <overrides>` in a subprocess, as a user types it; returns the finished process."""
    # Without what this test process's own in-process stages left in its environment (data/collect/writer.py:
    # quiet_encoders), which a user's fresh shell does not have.
    leftovers = ("HF_DATASETS_DISABLE_PROGRESS_BARS", "SVT_LOG")
    path = os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])  # the user's own kept after
    env = {**{k: v for k, v in os.environ.items() if k not in leftovers}, "PYTHONPATH": path}
    return subprocess.run(
        [sys.executable, "-m", "train", *overrides], cwd=cwd, env=env, capture_output=True, text=True, timeout=600
    )


def _normal_priority() -> None:
    # SVT-AV1, lerobot's default encoder, switches a root thread that encodes to SCHED_FIFO 99 for good (see
    # data/collect/writer.py: keep_scheduling); a fixture that writes a dataset directly must not leave later tests and
    # their subprocesses real-time.
    if hasattr(os, "sched_getscheduler") and os.sched_getscheduler(0) != os.SCHED_OTHER:
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))


@pytest.fixture(autouse=True)
def _normal_scheduling():
    _normal_priority()
    yield
    _normal_priority()


@pytest.fixture
def train_cli():
    return _train


@pytest.fixture(scope="session")
def triplets(tmp_path_factory) -> Path:
    """A 3-episode triplets dataset made by the real stages, shared by the fit, launcher and diagnosis tests."""
    from helpers.datasets import small_triplets

    return small_triplets(tmp_path_factory.mktemp("fit"))

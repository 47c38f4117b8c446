import ctypes.util

import pytest

from data.sim import gl
from train.config import Config, Stage
from train.stages import run_collect


def test_missing_gl_library_is_one_clear_error(monkeypatch, tmp_path):
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    monkeypatch.setattr(ctypes.util, "find_library", lambda name: None)
    with pytest.raises(
        gl.GLUnavailableError, match="MUJOCO_GL=osmesa: libOSMesa not found; install Debian's libosmesa6"
    ):
        gl.ensure_gl()
    # The collect stage checks before any work starts: nothing is written.
    cfg = Config(stage=Stage.collect, workdir=str(tmp_path / "w"), debug=True)
    with pytest.raises(gl.GLUnavailableError):
        run_collect(cfg)
    assert not (tmp_path / "w").exists()


def test_present_library_passes(monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    assert gl.ensure_gl() == "osmesa"

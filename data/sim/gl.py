"""Pick MuJoCo's off-screen GL backend before `mujoco` is imported, and fail early when it is missing.

MuJoCo reads ``MUJOCO_GL`` once, at import. Without a display we need EGL (GPU machines) or OSMesa
(software, the CPU default here); a missing library otherwise surfaces much later as an opaque
PyOpenGL traceback in the middle of a stage.
"""

from __future__ import annotations

import ctypes.util
import logging
import os
from pathlib import Path

from data.errors import PipelineError

_LIBRARIES = {"osmesa": "OSMesa", "egl": "EGL"}
_INSTALL_HINT = {
    "osmesa": "install Debian's libosmesa6 (bash scripts/setup.sh does)",
    "egl": "install the GPU driver's libEGL (e.g. libegl1) or set MUJOCO_GL=osmesa",
}


class GLUnavailableError(PipelineError, RuntimeError):
    """The selected MuJoCo GL backend cannot be loaded."""


def default_backend() -> str:
    """EGL where an NVIDIA device and libEGL exist, OSMesa otherwise."""
    if Path("/dev/nvidia0").exists() and ctypes.util.find_library("EGL"):
        return "egl"
    return "osmesa"


def ensure_gl() -> str:
    """Set ``MUJOCO_GL`` (and PyOpenGL's platform) if unset; raise if its library is missing."""
    # PyOpenGL announces at INFO that its optional C accelerator is absent; Hydra shows INFO logs.
    logging.getLogger("OpenGL").setLevel(logging.WARNING)
    backend = os.environ.setdefault("MUJOCO_GL", default_backend())
    if backend in _LIBRARIES:
        os.environ.setdefault("PYOPENGL_PLATFORM", backend)
        if ctypes.util.find_library(_LIBRARIES[backend]) is None:
            raise GLUnavailableError(
                f"MUJOCO_GL={backend}: lib{_LIBRARIES[backend]} not found; {_INSTALL_HINT[backend]}"
            )
    return backend

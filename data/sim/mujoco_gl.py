"""`from data.sim.mujoco_gl import mujoco`: MuJoCo, imported after its off-screen GL backend is chosen.

MuJoCo reads MUJOCO_GL once, at its import; every simulator module imports it through here, so the backend is
picked (and its library checked, data/sim/gl.py) whichever module loads first.
"""

from data.sim.gl import ensure_gl

ensure_gl()

import mujoco  # noqa: E402

__all__ = ["mujoco"]

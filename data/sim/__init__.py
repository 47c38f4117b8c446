"""Built-in MuJoCo tabletop simulator: gymnasium env, task families, visual shifts, scripted expert.

The env and the expert load lazily: importing `data.sim.limits` or `data.sim.config` (names, ranges, settings)
must not import MuJoCo, which reads MUJOCO_GL once at its import (data/sim/gl.py picks it first).
"""

from data.sim.limits import MAX_DISTRACTORS, MAX_OBJECTS, SHIFT_PRESETS, TASK_FAMILIES

__all__ = ["TabletopEnv", "ScriptedExpert", "TASK_FAMILIES", "SHIFT_PRESETS", "MAX_DISTRACTORS", "MAX_OBJECTS"]


def __getattr__(name: str):
    if name == "TabletopEnv":
        from data.sim.env import TabletopEnv

        return TabletopEnv
    if name == "ScriptedExpert":
        from data.sim.expert import ScriptedExpert

        return ScriptedExpert
    raise AttributeError(f"module 'data.sim' has no attribute '{name}'")

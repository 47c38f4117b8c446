"""Built-in MuJoCo tabletop simulator: gymnasium env, task families, visual shifts, scripted expert."""

from data.sim.gl import ensure_gl

# MuJoCo reads MUJOCO_GL when it is first imported: choose (and check) the backend before that.
ensure_gl()

from data.sim.env import TabletopEnv
from data.sim.expert import ScriptedExpert
from data.sim.limits import MAX_DISTRACTORS, MAX_OBJECTS, SHIFT_PRESETS, TASK_FAMILIES

__all__ = ["TabletopEnv", "ScriptedExpert", "TASK_FAMILIES", "SHIFT_PRESETS", "MAX_DISTRACTORS",
           "MAX_OBJECTS"]

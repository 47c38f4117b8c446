"""Names and ranges of the tabletop's settings, importable without MuJoCo (config validation uses them)."""

TASK_FAMILIES: tuple[str, ...] = ("pick_place", "stack", "two_pick_place")
SHIFT_PRESETS: tuple[str, ...] = ("clean", "distractors", "table", "lighting", "camera", "all")
# Looks for collecting training data only, never an evaluation preset: `randomised` is classical domain
# randomisation (data/sim/shifts.py), the comparison row of issue 25.
TRAINING_LOOKS: tuple[str, ...] = ("randomised",)
CAMERAS: tuple[str, ...] = ("top", "wrist")
MAX_DISTRACTORS = 8
RESOLUTION_RANGE = (32, 1024)
# Object instances a scene may hold (task objects + distractors + a shift's extra distractors); fixes the
# row count of the per-frame ground-truth position feature.
MAX_OBJECTS = 16

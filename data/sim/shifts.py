"""Visual shift presets: how a scene looks, never how it moves.

An ``Appearance`` is drawn from the shift RNG stream of a reset, separate from the layout stream, so
the physics of a seed is the same under every preset. The training ("clean") values are always
drawn first and in the same order; a preset then overrides only its own part, so e.g. `lighting`
differs from `clean` of the same seed in the lights alone.
"""

from dataclasses import dataclass, field

import numpy as np

from data.sim.limits import SHIFT_PRESETS, TRAINING_LOOKS
from data.sim.palette import SHAPES, UNSEEN_COLOURS, footprint_radius
from data.sim.tasks import SceneObject, free_spot_avoiding

# Which visual factors each preset changes away from the training distribution.
_FACTORS = {  # keys: SHIFT_PRESETS
    "clean": (),
    "distractors": ("distractors",),
    "table": ("table",),
    "lighting": ("lighting",),
    "camera": ("camera",),
    "all": ("distractors", "table", "lighting", "camera"),
}
# Table colours the shift uses (never drawn in training, which keeps to light wood tones).
_UNSEEN_TABLES = {
    "slate": (0.22, 0.27, 0.42),
    "felt": (0.10, 0.38, 0.20),
    "charcoal": (0.12, 0.12, 0.13),
    "marble": (0.86, 0.86, 0.90),
    "terracotta": (0.70, 0.32, 0.22),
}
N_DECOYS = (2, 4)  # inclusive range of visual-only extra objects under `distractors`


@dataclass
class Decoy:
    """A visual-only object (no collision, no joint): ``size`` full extent (m), ``position`` its
    centre resting on the table (m). Decoys are not in ``env.objects`` and are 0 in the masks:
    they are background the policy must ignore, and keeping them out leaves ``object_positions``
    (and every id) identical across presets."""

    name: str
    rgb: tuple[float, float, float]
    shape: str
    size: tuple[float, float, float]
    position: tuple[float, float, float]


@dataclass
class Appearance:
    """Everything the renderer sees that physics does not. Angles in radians, colours RGB in [0, 1].
    ``table_texture``: None (plain) or (builtin, rgb2, repeat) for a MuJoCo builtin 2-D texture.
    ``camera_offsets``: camera name -> (dpos (3,) m, drot (3,) rotation vector rad)."""

    preset: str
    table_rgb: tuple[float, float, float]
    table_texture: tuple[str, tuple[float, float, float], float] | None
    light_dir: tuple[float, float, float]
    light_rgb: tuple[float, float, float]
    ambient: float
    camera_offsets: dict[str, tuple[tuple[float, ...], tuple[float, ...]]] = field(default_factory=dict)
    decoys: list[Decoy] = field(default_factory=list)


def check_preset(shift: str) -> None:
    if shift not in SHIFT_PRESETS + TRAINING_LOOKS:
        raise ValueError(f"shift={shift!r} is unknown; allowed values: {', '.join(SHIFT_PRESETS + TRAINING_LOOKS)}")


def sample_appearance(shift: str, rng: np.random.Generator, objects: list[SceneObject]) -> Appearance:
    check_preset(shift)
    look = _training_look(shift, rng)
    if shift == "randomised":
        _randomise(look, rng.spawn(1)[0])
        return look
    factors = _FACTORS[shift]
    # Each factor draws from its own child stream so that adding one factor (as `all` does)
    # leaves the others' draws unchanged.
    streams = dict(zip(("distractors", "table", "lighting", "camera"), rng.spawn(4), strict=True))
    if "table" in factors:
        _shift_table(look, streams["table"])
    if "lighting" in factors:
        _shift_lighting(look, streams["lighting"])
    if "camera" in factors:
        _shift_camera(look, streams["camera"])
    if "distractors" in factors:
        look.decoys = _decoys(streams["distractors"], objects)
    return look


def _training_look(shift: str, rng: np.random.Generator) -> Appearance:
    """The training range: light wood tables, light from above, nominal cameras."""
    wood = np.array([0.62, 0.50, 0.36]) + rng.uniform(-0.05, 0.05, 3)
    tilt = rng.uniform(0.0, 0.25)
    azimuth = rng.uniform(0, 2 * np.pi)
    return Appearance(
        preset=shift,
        table_rgb=_tuple(np.clip(wood, 0, 1)),
        table_texture=None,
        light_dir=_direction(tilt, azimuth),
        light_rgb=_tuple(np.full(3, rng.uniform(0.55, 0.7))),
        ambient=float(rng.uniform(0.3, 0.4)),
        camera_offsets={},
    )


def _shift_table(look: Appearance, rng: np.random.Generator) -> None:
    name = str(rng.choice(tuple(_UNSEEN_TABLES)))
    base = np.array(_UNSEEN_TABLES[name])
    look.table_rgb = _tuple(base)
    if rng.random() < 0.7:
        builtin = str(rng.choice(("checker", "gradient")))
        second = np.clip(base * rng.uniform(0.4, 0.7) + rng.uniform(0, 0.15, 3), 0, 1)
        look.table_texture = (builtin, _tuple(second), float(rng.uniform(3, 10)))


def _shift_lighting(look: Appearance, rng: np.random.Generator) -> None:
    # Strongly raking light from a random side, dimmer or brighter, tinted warm or cool.
    look.light_dir = _direction(rng.uniform(0.6, 1.1), rng.uniform(0, 2 * np.pi))
    tint = np.array((1.0, 0.78, 0.55)) if rng.random() < 0.5 else np.array((0.6, 0.75, 1.0))
    look.light_rgb = _tuple(np.clip(tint * rng.uniform(0.45, 1.0), 0, 1))
    look.ambient = float(rng.uniform(0.08, 0.2))


def _shift_camera(look: Appearance, rng: np.random.Generator) -> None:
    # A few centimetres and degrees: a re-mounted camera, not a new viewpoint.
    look.camera_offsets = {
        "top": (_tuple(rng.uniform(-0.03, 0.03, 3)), _tuple(rng.uniform(-0.06, 0.06, 3))),
        "wrist": (_tuple(rng.uniform(-0.008, 0.008, 3)), _tuple(rng.uniform(-0.06, 0.06, 3))),
    }


# Classical domain randomisation for training data (`collect.shift=randomised`; issue 25's comparison row), from ranges
# chosen apart from the evaluation presets': plain table colours at least RANDOM_TABLE_GAP (RGB distance) from every
# unseen table colour (and never the presets' textures); light tilted 0.25-0.55 rad (training: 0-0.25, `lighting`:
# 0.6-1.1) in a near-white colour (the preset's warm / cool tints are not drawn) and ambient 0.2-0.3 (training 0.3-0.4,
# `lighting` 0.08-0.2); camera jitter half the `camera` preset's range (a camera offset range around zero cannot be
# disjoint from another one around zero: the larger half of that preset's offsets stay unseen).
RANDOM_TABLE_GAP = 0.2
RANDOM_TILT = (0.25, 0.55)
RANDOM_AMBIENT = (0.2, 0.3)
RANDOM_CAMERA = {"top": (0.015, 0.03), "wrist": (0.004, 0.03)}  # camera -> (max |dpos| m, max |drot| rad) per axis


def _randomise(look: Appearance, rng: np.random.Generator) -> None:
    unseen = np.array(list(_UNSEEN_TABLES.values()))
    while True:
        rgb = rng.uniform(0.05, 0.95, 3)
        if np.linalg.norm(unseen - rgb, axis=1).min() >= RANDOM_TABLE_GAP:
            break
    look.table_rgb = _tuple(rgb)
    look.light_dir = _direction(rng.uniform(*RANDOM_TILT), rng.uniform(0, 2 * np.pi))
    look.light_rgb = _tuple(np.clip(rng.uniform(0.5, 0.8) * rng.uniform(0.92, 1.08, 3), 0, 1))
    look.ambient = float(rng.uniform(*RANDOM_AMBIENT))
    look.camera_offsets = {
        cam: (_tuple(rng.uniform(-dpos, dpos, 3)), _tuple(rng.uniform(-drot, drot, 3)))
        for cam, (dpos, drot) in RANDOM_CAMERA.items()
    }


def _decoys(rng: np.random.Generator, objects: list[SceneObject]) -> list[Decoy]:
    occupied = [(np.array(o.position[:2]), footprint_radius(o.size)) for o in objects]
    decoys = []
    for _ in range(int(rng.integers(N_DECOYS[0], N_DECOYS[1] + 1))):
        shape = str(rng.choice(tuple(SHAPES)))
        colour = str(rng.choice(tuple(UNSEEN_COLOURS)))
        size = SHAPES[shape].size
        xy = free_spot_avoiding(size, occupied, rng)
        if xy is None:  # a crowded table simply gets fewer decoys
            continue
        occupied.append((xy, footprint_radius(size)))
        decoys.append(Decoy(f"{colour} {shape}", UNSEEN_COLOURS[colour], shape, size,
                            (float(xy[0]), float(xy[1]), 0.5 * size[2])))
    return decoys


def _direction(tilt: float, azimuth: float) -> tuple[float, float, float]:
    """Unit vector pointing down, ``tilt`` rad away from vertical."""
    return _tuple(np.array([np.sin(tilt) * np.cos(azimuth), np.sin(tilt) * np.sin(azimuth),
                            -np.cos(tilt)]))


def _tuple(values) -> tuple[float, ...]:
    return tuple(float(v) for v in values)

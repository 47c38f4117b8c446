"""What the tabletop can hold: object shapes, receptacle kinds and named colours.

Sizes are in metres. ``size`` is always the full extent of the axis-aligned bounding box
``(x, y, z)``, the same convention for every shape and receptacle, so callers never need to know
whether MuJoCo wants half-sizes or radii (``scene.py`` converts).
"""

from dataclasses import dataclass

# Training colours (RGB in [0, 1]). Instructions use these names.
TRAIN_COLOURS: dict[str, tuple[float, float, float]] = {
    "red": (0.85, 0.12, 0.10),
    "green": (0.15, 0.65, 0.20),
    "blue": (0.12, 0.30, 0.85),
    "yellow": (0.95, 0.85, 0.10),
    "purple": (0.55, 0.20, 0.70),
    "orange": (0.98, 0.50, 0.05),
}

# Colours never seen in training: only the `distractors` visual shift uses them.
UNSEEN_COLOURS: dict[str, tuple[float, float, float]] = {
    "pink": (1.00, 0.55, 0.75),
    "cyan": (0.10, 0.85, 0.90),
    "brown": (0.45, 0.28, 0.12),
    "white": (0.95, 0.95, 0.95),
}


@dataclass(frozen=True)
class ShapeSpec:
    """A movable object shape. ``size``: full bounding-box extent (x, y, z) in metres."""

    name: str
    size: tuple[float, float, float]
    graspable: bool  # the expert only grasps these; spheres roll out of flat jaws


# Boxes stay axis-aligned (no yaw at reset) because the gripper has no wrist yaw: a rotated cube
# would meet the jaws on an edge. Widths (<= 5 cm) leave >= 1 cm per side in the 7 cm open jaws.
SHAPES: dict[str, ShapeSpec] = {
    "cube": ShapeSpec("cube", (0.045, 0.045, 0.045), graspable=True),
    "cylinder": ShapeSpec("cylinder", (0.042, 0.042, 0.05), graspable=True),
    "sphere": ShapeSpec("sphere", (0.044, 0.044, 0.044), graspable=False),
}
GRASPABLE_SHAPES = tuple(name for name, spec in SHAPES.items() if spec.graspable)


@dataclass(frozen=True)
class ReceptacleSpec:
    """A static receptacle. ``size``: full extent (x, y, z) in metres; ``surface``: height of the
    face an object rests on; ``inner_half``: half-width (square) or radius (round) of the region
    whose interior counts as "in/on"; ``preposition``: the word instructions use."""

    name: str
    size: tuple[float, float, float]
    surface: float
    inner_half: float
    round: bool
    preposition: str


# Bowl inner radius 6.7 cm: the open jaws reach 4.5 cm from the centre, so they clear the wall.
BOWL_WALL = 0.008
_BOWL = ReceptacleSpec("bowl", (0.15, 0.15, 0.03), surface=0.006, inner_half=0.075 - BOWL_WALL,
                            round=True, preposition="in")
RECEPTACLES: dict[str, ReceptacleSpec] = {
    "bowl": _BOWL,
    "plate": ReceptacleSpec("plate", (0.14, 0.14, 0.008), surface=0.008, inner_half=0.07,
                            round=True, preposition="on"),
    "pad": ReceptacleSpec("pad", (0.12, 0.12, 0.004), surface=0.004, inner_half=0.06,
                          round=False, preposition="on"),
}


def footprint_radius(size: tuple[float, float, float]) -> float:
    """Radius (m) of an object's table footprint for packing: the largest half-extent. Cube
    corners reach 30 % further, which the packing gaps in ``tasks.py`` absorb."""
    return 0.5 * max(size[0], size[1])

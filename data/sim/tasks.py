"""Task families: which objects a scene holds, where they stand, and what the instruction says.

Everything here is plain data drawn from one RNG (the layout stream of a reset), so the physics of
an episode is a function of the reset seed alone. Success is judged from physics in ``success.py``.
"""

from dataclasses import dataclass, field

import numpy as np

from data.sim.limits import MAX_DISTRACTORS, MAX_OBJECTS, TASK_FAMILIES
from data.sim.palette import GRASPABLE_SHAPES, RECEPTACLES, SHAPES, TRAIN_COLOURS, footprint_radius

# The largest family (two_pick_place: 2 objects + 2 receptacles) with every distractor must fit the
# ground-truth position rows. (Shift decoys are not instances: see shifts.py.)
assert 4 + MAX_DISTRACTORS <= MAX_OBJECTS

# Object centres are sampled inside this table region (m); the table itself is larger.
WORKSPACE_X = (-0.25, 0.25)
WORKSPACE_Y = (-0.20, 0.20)
# Extra clearance between footprints (m). Around anything the jaws straddle (a grasp target or a
# stack base) the open jaws reach 4.5 cm from its centre plus waypoint noise, hence the wider gap.
GAP_DEFAULT = 0.012
GAP_JAWS = 0.032
# Distractors are receptacles with this probability, at most one per scene (they are large).
P_RECEPTACLE_DISTRACTOR = 0.25


@dataclass
class SceneObject:
    """One object instance. ``instance_id``: 1..N in ``env.objects`` order (0 = no object in masks).
    ``kind``: "object" (free body) or "receptacle" (static). ``role``: "target" (to be moved),
    "receptacle" (place destination), "base" (stack base), "distractor". ``size``: full
    bounding-box extent (x, y, z) in m. ``position``: initial body origin (x, y, z) in m: the centre
    for objects, the centre of the base on the table (z = 0) for receptacles."""

    instance_id: int
    name: str
    colour: str
    shape: str
    kind: str
    role: str
    size: tuple[float, float, float]
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass
class SubTask:
    """``kind``: "grasp" | "place"; ``objects``: (target_id, related_id), related = receptacle or
    stack base of a place, 0 for a grasp."""

    kind: str
    instruction: str
    objects: tuple[int, int]


@dataclass
class TaskSpec:
    family: str
    instruction: str
    subtasks: list[SubTask] = field(default_factory=list)


def check_family(task: str) -> None:
    if task not in TASK_FAMILIES:
        raise ValueError(f"task={task!r} is unknown; allowed values: {', '.join(TASK_FAMILIES)}")


def check_n_distractors(n_distractors: int) -> None:
    if not (isinstance(n_distractors, (int, np.integer)) and 0 <= n_distractors <= MAX_DISTRACTORS):
        raise ValueError(f"n_distractors={n_distractors!r} is out of range; allowed: integers "
                         f"0..{MAX_DISTRACTORS}")


def sample_task(task: str, n_distractors: int, rng: np.random.Generator
                ) -> tuple[TaskSpec, list[SceneObject]]:
    """Draws the objects of a ``task`` episode, their positions and the instruction."""
    check_family(task)
    check_n_distractors(n_distractors)
    picker = _NamePicker(rng)
    if task == "stack":
        top = picker.object("target", shapes=("cube",))
        base = picker.object("base", shapes=("cube",))
        pairs = [(top, base)]
    else:
        n_pairs = 2 if task == "two_pick_place" else 1
        pairs = [(picker.object("target", GRASPABLE_SHAPES), picker.receptacle("receptacle"))
                 for _ in range(n_pairs)]
    objects = [obj for pair in pairs for obj in pair]
    has_receptacle_distractor = False
    for _ in range(n_distractors):
        if not has_receptacle_distractor and rng.random() < P_RECEPTACLE_DISTRACTOR:
            objects.append(picker.receptacle("distractor"))
            has_receptacle_distractor = True
        else:
            objects.append(picker.object("distractor", tuple(SHAPES)))
    for i, obj in enumerate(objects):
        obj.instance_id = i + 1
    _place(objects, rng)
    return _spec(task, pairs), objects


def add_lookalike(objects: list[SceneObject], rng: np.random.Generator) -> SceneObject | None:
    """Recolours one distractor in the colour of the first pair's object of its kind (the target for a movable one,
    the receptacle for a receptacle) and returns it; None where none can. The kind is drawn first, uniformly among
    the kinds that have a distractor that can, so a receptacle (a scene holds at most one distractor receptacle) is
    drawn about as often as an object; then one distractor of that kind.
    It keeps its shape, which must differ from that object's, and its new name must be free: the instruction still
    names exactly one object, and only the shape word tells the two apart (collect.lookalikes; issue 25). Colour
    is not a physical property here, so positions, sizes and the expert's plan stay those of the layout drawn."""
    first = {}
    for o in objects:
        if o.role in ("target", "receptacle", "base"):
            first.setdefault(o.kind, o)
    names = {o.name for o in objects}
    candidates = [
        (d, first[d.kind]) for d in objects
        if d.role == "distractor" and d.kind in first and d.shape != first[d.kind].shape
        and f"{first[d.kind].colour} {d.shape}" not in names
    ]  # fmt: skip
    if not candidates:
        return None
    kinds = sorted({d.kind for d, _ in candidates})
    kind = kinds[int(rng.integers(len(kinds)))]
    candidates = [c for c in candidates if c[0].kind == kind]
    distractor, named = candidates[int(rng.integers(len(candidates)))]
    distractor.colour, distractor.name = named.colour, f"{named.colour} {distractor.shape}"
    return distractor


def place_phrase(destination: SceneObject) -> str:
    """"in the blue bowl" / "on the green cube"."""
    word = RECEPTACLES[destination.shape].preposition if destination.kind == "receptacle" else "on"
    return f"{word} the {destination.name}"


def _spec(task: str, pairs: list[tuple[SceneObject, SceneObject]]) -> TaskSpec:
    subtasks = []
    clauses = []
    for obj, dest in pairs:
        phrase = place_phrase(dest)
        subtasks.append(SubTask("grasp", f"grasp the {obj.name}", (obj.instance_id, 0)))
        subtasks.append(SubTask("place", f"place the {obj.name} {phrase}",
                                (obj.instance_id, dest.instance_id)))
        clauses.append(f"the {obj.name} {phrase}")
    if task == "stack":
        instruction = f"stack the {pairs[0][0].name} on the {pairs[0][1].name}"
    else:
        instruction = "put " + " and ".join(clauses)
    return TaskSpec(task, instruction, subtasks)


class _NamePicker:
    """Draws colour x shape combinations whose names are unique in the scene, so that every
    instruction names exactly one object."""

    def __init__(self, rng: np.random.Generator):
        self.rng = rng
        self.used: set[str] = set()

    def _pick(self, shapes: tuple[str, ...]) -> tuple[str, str]:
        """(colour, shape): a shape that still has an unused colour, then one of its free colours."""
        free = {shape: [c for c in TRAIN_COLOURS if f"{c} {shape}" not in self.used] for shape in shapes}
        open_shapes = [shape for shape in shapes if free[shape]]
        shape = str(self.rng.choice(open_shapes))
        return str(self.rng.choice(free[shape])), shape

    def object(self, role: str, shapes: tuple[str, ...]) -> SceneObject:
        colour, shape = self._pick(shapes)
        return self._make(colour, shape, "object", role, SHAPES[shape].size)

    def receptacle(self, role: str) -> SceneObject:
        colour, shape = self._pick(tuple(RECEPTACLES))
        return self._make(colour, shape, "receptacle", role, RECEPTACLES[shape].size)

    def _make(self, colour, shape, kind, role, size) -> SceneObject:
        name = f"{colour} {shape}"
        self.used.add(name)
        return SceneObject(0, name, colour, shape, kind, role, tuple(size))


def _place(objects: list[SceneObject], rng: np.random.Generator,
           attempts: int = 50, tries_per_object: int = 200) -> None:
    """Non-overlapping positions in the workspace, largest footprints first (random sequential
    packing fails far less often that way). Restarts the whole layout when an object finds no room."""
    order = sorted(objects, key=lambda o: -footprint_radius(o.size))
    for _ in range(attempts):
        placed: list[tuple[np.ndarray, float, bool]] = []
        for obj in order:
            xy = _free_spot(obj, placed, rng, tries_per_object)
            if xy is None:
                break
            z = 0.0 if obj.kind == "receptacle" else 0.5 * obj.size[2]
            obj.position = (float(xy[0]), float(xy[1]), z)
            placed.append((xy, footprint_radius(obj.size), obj.role in ("target", "base")))
        else:
            return
    raise RuntimeError(f"could not lay out {len(objects)} objects in the workspace "
                       f"{WORKSPACE_X} x {WORKSPACE_Y} after {attempts} attempts; use fewer distractors")


def _free_spot(obj: SceneObject, placed, rng: np.random.Generator, tries: int):
    radius = footprint_radius(obj.size)
    straddled = obj.role in ("target", "base")
    lo = np.array([WORKSPACE_X[0], WORKSPACE_Y[0]]) + radius
    hi = np.array([WORKSPACE_X[1], WORKSPACE_Y[1]]) - radius
    for _ in range(tries):
        xy = rng.uniform(lo, hi)
        if all(np.linalg.norm(xy - other) >= radius + r + (GAP_JAWS if straddled or s else GAP_DEFAULT)
               for other, r, s in placed):
            return xy
    return None


def free_spot_avoiding(size: tuple[float, float, float], occupied: list[tuple[np.ndarray, float]],
                       rng: np.random.Generator, tries: int = 200):
    """An (x, y) in the workspace clear of ``occupied`` [(xy, radius)], or None. Used by the
    visual shift to put extra decoys where they cannot hide the task objects."""
    radius = footprint_radius(size)
    lo = np.array([WORKSPACE_X[0], WORKSPACE_Y[0]]) + radius
    hi = np.array([WORKSPACE_X[1], WORKSPACE_Y[1]]) - radius
    for _ in range(tries):
        xy = rng.uniform(lo, hi)
        if all(np.linalg.norm(xy - other) >= radius + r + GAP_DEFAULT for other, r in occupied):
            return xy
    return None

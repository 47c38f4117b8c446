"""The scene graph of one frame: objects (and the gripper) as nodes, spatial relations between them as edges.

What a seed caption (data/triplets/captions.py) is written from. Directions are viewer-centric, as seen from the top
camera on the robot's side of the table (the convention of CLEVR-style spatial language): world +x is "right",
+y (away from the robot) is "behind", -y is "in front of". The gripper is one more node, with the same words.
The 2-D variant (external data without 3-D positions) uses image-plane words instead: left / right / above /
below (smaller / larger row) / near / overlapping.

    graph = scene_graph(episode.objects, positions[t], gripper[t])
    graph.predicates(1, 2)  # e.g. {"left", "near"}: object 1 is left of and near object 2
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

# Pseudo instance id of the gripper in a SceneGraph (0 already means "no object" in masks and sub-tasks).
GRIPPER = -1
# Receptacle shapes an object goes *in*; everything else (plates, pads, a stack base) it goes *on*. Matches
# the prepositions of the tabletop's instructions ("in the blue bowl", "on the green plate").
CONTAINER_SHAPES = frozenset({"bowl", "box", "basket", "bin", "cup", "mug", "pot", "drawer"})
# Footprint radius (m) and height (m) assumed for an object whose metadata carries no `size`.
DEFAULT_SIZE = (0.04, 0.04, 0.04)
# How far (m) an object's bottom may sit from a support's top and still count as resting on it
# (contact jitter, a plate's lip).
SUPPORT_TOL_M = 0.015

# Predicate → the words a caption uses for "<subject> <words> the <object>".
PHRASES = {
    "left": "left of",
    "right": "right of",
    "front": "in front of",
    "behind": "behind",
    "above": "above",
    "below": "below",
    "near": "near",
    "in": "in",
    "on": "on",
    "under": "under",
    "overlapping": "overlapping",
}


@dataclass
class SceneNode:
    """One object (or the gripper). ``xy``: (2,) world x, y in m, or image (col, row) in px;
    ``z``: bottom and top height (m) in world graphs, None in image graphs; ``radius``: footprint
    radius (m / px); ``info``: the object's metadata (kind, shape, size, area, bbox, ...)."""

    id: int
    name: str
    xy: np.ndarray
    radius: float
    z: tuple[float, float] | None = None
    info: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Relation:
    """``subject`` is ``predicate`` ``object``: Relation(1, "left", 2) = "object 1 is left of object 2"."""

    subject: int
    predicate: str
    object: int


@dataclass
class SceneGraph:
    """Objects and their pairwise relations in one frame. ``frame``: "world" (3-D metadata; predicates
    left/right/front/behind/near/in/on, and "under" towards the gripper) or "image" (masks;
    left/right/above/below/near/overlapping)."""

    frame: str
    nodes: dict[int, SceneNode]
    relations: list[Relation]
    min_offset: float
    near: float

    def name(self, node_id: int) -> str:
        return self.nodes[node_id].name

    def predicates(self, subject: int, obj: int) -> set[str]:
        return {r.predicate for r in self.relations if r.subject == subject and r.object == obj}

    def gap(self, a: int, b: int) -> float:
        """Distance between the footprints of ``a`` and ``b`` (m / px; negative when they overlap)."""
        na, nb = self.nodes[a], self.nodes[b]
        return float(np.linalg.norm(na.xy - nb.xy)) - na.radius - nb.radius

    def objects(self) -> list[int]:
        """Instance ids of the objects (not the gripper), ascending."""
        return sorted(i for i in self.nodes if i != GRIPPER)

    def describe(self) -> list[str]:
        """The relations as short lines ("red cube is left of blue bowl"), the cleaned metadata an LLM
        refiner would be prompted with (paper 001)."""
        return [f"{self.name(r.subject)} is {PHRASES[r.predicate]} {self.name(r.object)}" for r in self.relations]


def _size(obj: Mapping[str, Any]) -> tuple[float, float, float]:
    size = obj.get("size") or DEFAULT_SIZE
    return float(size[0]), float(size[1]), float(size[2])


def is_receptacle(obj: Mapping[str, Any]) -> bool:
    return obj.get("kind") == "receptacle"


def _check_objects(objects: Sequence[Mapping[str, Any]]) -> None:
    for obj in objects:
        if "instance_id" not in obj or "name" not in obj:
            raise ValueError(f"objects: every object needs 'instance_id' and 'name', got {dict(obj)}")
        if int(obj["instance_id"]) < 1:
            raise ValueError(f"objects: instance_id must be >= 1 (0 = no object), got {obj['instance_id']}")


def scene_graph(
    objects: Sequence[Mapping[str, Any]],
    positions: np.ndarray,
    gripper_pos: np.ndarray | None,
    visible_ids: set[int] | Sequence[int] | None = None,
    near_m: float = 0.05,
    min_offset_m: float = 0.02,
) -> SceneGraph:
    """Scene graph of one frame from 3-D metadata.

    objects: metadata dicts (``instance_id``, ``name``; optionally ``kind``, ``shape``, ``size`` as the
        full (x, y, z) extent in m). positions: (N, 3) world positions, row i = instance id i + 1 (the
        layout of ``ground_truth.object_positions``): an object's centre, a receptacle's base centre.
    gripper_pos: (3,) or None. visible_ids: objects to include (None = all).
    """
    _check_objects(objects)
    positions = np.asarray(positions, dtype=np.float64)
    max_id = max((int(o["instance_id"]) for o in objects), default=0)
    if positions.ndim != 2 or positions.shape[1] != 3 or positions.shape[0] < max_id:
        raise ValueError(
            f"positions: expected (N >= {max_id}, 3) with row i = instance id i + 1, got shape {positions.shape}"
        )
    nodes: dict[int, SceneNode] = {}
    for obj in objects:
        oid = int(obj["instance_id"])
        if visible_ids is not None and oid not in visible_ids:
            continue
        pos = positions[oid - 1]
        if not np.all(np.isfinite(pos)):
            raise ValueError(f"positions: instance {oid} ('{obj['name']}') has a non-finite position {pos}")
        sx, sy, sz = _size(obj)
        # Receptacle origins sit on the table (base centre); free objects' origins are their centres.
        bottom = pos[2] if is_receptacle(obj) else pos[2] - sz / 2
        nodes[oid] = SceneNode(
            oid, str(obj["name"]), pos[:2].copy(), 0.5 * max(sx, sy), (float(bottom), float(bottom + sz)), dict(obj)
        )
    relations: list[Relation] = []
    ids = sorted(nodes)
    for a in ids:
        for b in ids:
            if a == b:
                continue
            support = _support(nodes[a], nodes[b])
            if support is not None:
                relations.append(Relation(a, support, b))
            elif _support(nodes[b], nodes[a]) is None:
                # A resting pair is described by in/on alone: "left of the bowl it sits in" is noise.
                relations += _planar(nodes[a], nodes[b], ("left", "right"), ("front", "behind"), near_m, min_offset_m)
    if gripper_pos is not None:
        g = np.asarray(gripper_pos, dtype=np.float64).reshape(-1)
        if g.shape != (3,) or not np.all(np.isfinite(g)):
            raise ValueError(f"gripper_pos: expected a finite (3,) position, got {g}")
        nodes[GRIPPER] = SceneNode(GRIPPER, "gripper", g[:2].copy(), 0.0, (float(g[2]), float(g[2])))
        for a in ids:
            na = nodes[a]
            inside = np.all(np.abs(na.xy - g[:2]) <= max(na.radius, min_offset_m))
            if inside and na.z[1] <= g[2]:
                relations.append(Relation(a, "under", GRIPPER))
            else:
                relations += _planar(na, nodes[GRIPPER], ("left", "right"), ("front", "behind"), near_m, min_offset_m)
    return SceneGraph("world", nodes, relations, min_offset_m, near_m)


def _support(a: SceneNode, b: SceneNode) -> str | None:
    """ "in" / "on" when ``a`` rests in / on ``b`` (world graphs), else None: a's centre is over b's
    footprint and a's bottom is between b's floor and rim (containers) or at b's top (anything else)."""
    if is_receptacle(a.info) or a.radius > b.radius:
        return None  # receptacles are static on the table; nothing rests on something smaller than itself
    half = 0.5 * np.asarray(_size(b.info)[:2])
    if np.any(np.abs(a.xy - b.xy) > half):
        return None
    a_bottom, (b_bottom, b_top) = a.z[0], b.z
    if is_receptacle(b.info) and b.info.get("shape") in CONTAINER_SHAPES:
        return "in" if b_bottom - SUPPORT_TOL_M <= a_bottom <= b_top else None
    return "on" if abs(a_bottom - b_top) <= SUPPORT_TOL_M else None


def _planar(
    a: SceneNode, b: SceneNode, x_words: tuple[str, str], y_words: tuple[str, str], near: float, min_offset: float
) -> list[Relation]:
    """Directional relations of ``a`` towards ``b`` from centre offsets, and "near" from footprint gap.
    x_words / y_words: the predicate for a negative / positive offset along that axis."""
    out = []
    d = a.xy - b.xy
    for axis, words in ((0, x_words), (1, y_words)):
        if abs(d[axis]) > min_offset:
            out.append(Relation(a.id, words[int(d[axis] > 0)], b.id))
    gap = float(np.linalg.norm(d)) - a.radius - b.radius
    if gap <= near:
        out.append(Relation(a.id, "near", b.id))
    return out


def scene_graph_from_masks(
    mask: np.ndarray,
    names: Mapping[int, str] | Sequence[Mapping[str, Any]],
    gripper_px: Sequence[float] | None = None,
    near_px: float = 6.0,
    min_offset_px: float = 3.0,
    min_px: int = 1,
) -> SceneGraph:
    """Scene graph of one frame from an instance mask, for data without 3-D positions.

    mask: (H, W) integer instance ids (0 = none). names: {instance id: name} or object metadata dicts.
    gripper_px: the gripper's (col, row) in the image, if known. Objects with fewer than ``min_px``
    pixels are absent. Each node's ``info`` holds ``area`` (px), ``bbox`` (col0, row0, col1, row1,
    inclusive) and ``centroid`` (col, row). Predicates: left/right (column), above/below (row),
    near (bbox gap <= near_px), overlapping (bboxes intersect: in 2-D, "in"/"on" and occlusion look alike).
    """
    mask = np.asarray(mask)
    if mask.ndim != 2 or not np.issubdtype(mask.dtype, np.integer):
        raise ValueError(f"mask: expected (H, W) integer instance ids, got {mask.dtype} {mask.shape}")
    if not isinstance(names, Mapping):
        _check_objects(names)
        names = {int(o["instance_id"]): str(o["name"]) for o in names}
    counts = np.bincount(mask.ravel().astype(np.int64), minlength=max(names, default=0) + 1)
    rows, cols = np.indices(mask.shape)
    nodes: dict[int, SceneNode] = {}
    for oid in sorted(names):
        if oid < 1 or oid >= counts.size or counts[oid] < min_px:
            continue
        sel = mask == oid
        r, c = rows[sel], cols[sel]
        bbox = (int(c.min()), int(r.min()), int(c.max()), int(r.max()))
        centroid = np.array([c.mean(), r.mean()])
        # Footprint radius of the equal-area disc: gaps between blobs then approximate pixel gaps.
        nodes[oid] = SceneNode(
            oid,
            names[oid],
            centroid,
            float(np.sqrt(counts[oid] / np.pi)),
            None,
            {"area": int(counts[oid]), "bbox": bbox, "centroid": tuple(centroid)},
        )
    relations: list[Relation] = []
    ids = sorted(nodes)
    for a in ids:
        for b in ids:
            if a == b:
                continue
            ba, bb = nodes[a].info["bbox"], nodes[b].info["bbox"]
            gap_c = max(bb[0] - ba[2], ba[0] - bb[2]) - 1  # empty columns between the boxes (< 0: overlap)
            gap_r = max(bb[1] - ba[3], ba[1] - bb[3]) - 1
            if gap_c < 0 and gap_r < 0:
                relations.append(Relation(a, "overlapping", b))
            rel = [
                r
                for r in _planar(nodes[a], nodes[b], ("left", "right"), ("above", "below"), near_px, min_offset_px)
                if r.predicate != "near"
            ]
            relations += rel
            if max(gap_c, gap_r, 0) <= near_px and not (gap_c < 0 and gap_r < 0):
                relations.append(Relation(a, "near", b))
    if gripper_px is not None:
        g = np.asarray(gripper_px, dtype=np.float64).reshape(-1)
        if g.shape != (2,):
            raise ValueError(f"gripper_px: expected (col, row), got {g}")
        nodes[GRIPPER] = SceneNode(GRIPPER, "gripper", g, 0.0)
        for a in ids:
            relations += _planar(
                nodes[a], nodes[GRIPPER], ("left", "right"), ("above", "below"), near_px, min_offset_px
            )
    return SceneGraph("image", nodes, relations, min_offset_px, near_px)

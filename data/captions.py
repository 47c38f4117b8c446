"""Seed captions: scene metadata → visible objects → spatial relations → one concise sentence.

Paper 001 §3.3.2 condenses a scene into one sentence that names at most three landmarks and where they
are; the paper has GPT-4 write it from cleaned metadata. Here deterministic templates write it from a
small scene graph, and an optional refinement hook (``CaptionConfig.refiner``) may rewrite it.

Directions are viewer-centric, as seen from the top camera on the robot's side of the table (the
convention of CLEVR-style spatial language): world +x is "right", +y (away from the robot) is
"behind", -y is "in front of". The gripper is described with the same words, as one more landmark.
The 2-D variant (external data without 3-D positions) uses image-plane words instead: left / right /
above / below (smaller / larger row) / near / overlapping.

    graph = scene_graph(episode.objects, positions[t], gripper[t])
    seed_caption(subtask, graph)  # "grasp the red cube behind the gripper, left of the blue bowl and near ..."
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from data.hooks import load_callable
from data.segment.layout import EpisodeSegments, Subtask

PER_CHOICES = ("frame", "subtask")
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
# A direction is "diagonal" (two words, e.g. "behind and left of") when its smaller component is at
# least this fraction of the larger one.
DIAGONAL_RATIO = 0.6

# Predicate → the words a caption uses for "<subject> <words> the <object>".
PHRASES = {
    "left": "left of", "right": "right of", "front": "in front of", "behind": "behind",
    "above": "above", "below": "below", "near": "near", "in": "in", "on": "on", "under": "under",
    "overlapping": "overlapping",
}


@dataclass
class CaptionConfig:
    """Settings of seed captions (the triplets stage stores one caption per frame)."""

    enabled: bool = True
    # "subtask": one caption per sub-task, computed at its first frame and repeated (stable text per
    # segment, like the instruction); "frame": recomputed at every frame (tracks the moving gripper).
    per: str = "subtask"
    # Paper 001 asks for "up to three landmarks"; a place's receptacle counts as one.
    max_landmarks: int = 3
    # Two objects are "near" when the gap between their footprints is at most this (m; px in 2-D).
    near_m: float = 0.05
    near_px: float = 6.0
    # Offsets below this (m; px in 2-D) along an axis are "level": no left/right (or front/behind) there.
    min_offset_m: float = 0.02
    min_offset_px: float = 3.0
    # Describe the sub-task's anchor relative to the gripper too (paper 001: "relative to the agent").
    mention_gripper: bool = True
    # Visibility from masks: an object is visible when it has at least this many pixels in a camera.
    visible_min_px: int = 4
    # Camera whose masks give the 2-D graph when there are no 3-D positions; None = the first one.
    # Visibility uses every camera given (the wrist camera sees what the top one may not).
    camera: str | None = None
    # "module:function" called as f(caption: str, graph: SceneGraph) -> str to refine each caption (the
    # hook for a language model). None = templates only. Nothing shipped needs a download.
    refiner: str | None = None


def validate_caption_config(cfg: CaptionConfig) -> None:
    """Raises ValueError naming the setting (``triplets.captions.<name>``) and what is allowed."""
    if cfg.per not in PER_CHOICES:
        raise ValueError(f"triplets.captions.per={cfg.per!r} is unknown; allowed values: {', '.join(PER_CHOICES)}")
    if not isinstance(cfg.max_landmarks, int) or isinstance(cfg.max_landmarks, bool) or cfg.max_landmarks < 0:
        raise ValueError(f"triplets.captions.max_landmarks={cfg.max_landmarks!r} must be an integer >= 0")
    for name in ("near_m", "near_px", "min_offset_m", "min_offset_px"):
        value = getattr(cfg, name)
        if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
            raise ValueError(f"triplets.captions.{name}={value!r} must be a finite number >= 0")
    if not isinstance(cfg.visible_min_px, int) or cfg.visible_min_px < 1:
        raise ValueError(f"triplets.captions.visible_min_px={cfg.visible_min_px!r} must be an integer >= 1")
    if cfg.refiner is not None and ":" not in cfg.refiner:
        raise ValueError(f"triplets.captions.refiner={cfg.refiner!r} must be 'module:function' or null")


# ----------------------------------------------------------------------------------------------------
# Scene graph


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


def _is_receptacle(obj: Mapping[str, Any]) -> bool:
    return obj.get("kind") == "receptacle"


def _check_objects(objects: Sequence[Mapping[str, Any]]) -> None:
    for obj in objects:
        if "instance_id" not in obj or "name" not in obj:
            raise ValueError(f"objects: every object needs 'instance_id' and 'name', got {dict(obj)}")
        if int(obj["instance_id"]) < 1:
            raise ValueError(f"objects: instance_id must be >= 1 (0 = no object), got {obj['instance_id']}")


def scene_graph(objects: Sequence[Mapping[str, Any]], positions: np.ndarray, gripper_pos: np.ndarray | None,
                visible_ids: set[int] | Sequence[int] | None = None, near_m: float = 0.05,
                min_offset_m: float = 0.02) -> SceneGraph:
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
        raise ValueError(f"positions: expected (N >= {max_id}, 3) with row i = instance id i + 1, "
                         f"got shape {positions.shape}")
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
        bottom = pos[2] if _is_receptacle(obj) else pos[2] - sz / 2
        nodes[oid] = SceneNode(oid, str(obj["name"]), pos[:2].copy(), 0.5 * max(sx, sy),
                               (float(bottom), float(bottom + sz)), dict(obj))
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
                relations += _planar(nodes[a], nodes[b], ("left", "right"), ("front", "behind"),
                                     near_m, min_offset_m)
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
                relations += _planar(na, nodes[GRIPPER], ("left", "right"), ("front", "behind"),
                                     near_m, min_offset_m)
    return SceneGraph("world", nodes, relations, min_offset_m, near_m)


def _support(a: SceneNode, b: SceneNode) -> str | None:
    """"in" / "on" when ``a`` rests in / on ``b`` (world graphs), else None: a's centre is over b's
    footprint and a's bottom is between b's floor and rim (containers) or at b's top (anything else)."""
    if _is_receptacle(a.info) or a.radius > b.radius:
        return None  # receptacles are static on the table; nothing rests on something smaller than itself
    half = 0.5 * np.asarray(_size(b.info)[:2])
    if np.any(np.abs(a.xy - b.xy) > half):
        return None
    a_bottom, (b_bottom, b_top) = a.z[0], b.z
    if _is_receptacle(b.info) and b.info.get("shape") in CONTAINER_SHAPES:
        return "in" if b_bottom - SUPPORT_TOL_M <= a_bottom <= b_top else None
    return "on" if abs(a_bottom - b_top) <= SUPPORT_TOL_M else None


def _planar(a: SceneNode, b: SceneNode, x_words: tuple[str, str], y_words: tuple[str, str], near: float,
            min_offset: float) -> list[Relation]:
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


def scene_graph_from_masks(mask: np.ndarray, names: Mapping[int, str] | Sequence[Mapping[str, Any]],
                           gripper_px: Sequence[float] | None = None, near_px: float = 6.0,
                           min_offset_px: float = 3.0, min_px: int = 1) -> SceneGraph:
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
        nodes[oid] = SceneNode(oid, names[oid], centroid, float(np.sqrt(counts[oid] / np.pi)),
                               None, {"area": int(counts[oid]), "bbox": bbox, "centroid": tuple(centroid)})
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
            rel = [r for r in _planar(nodes[a], nodes[b], ("left", "right"), ("above", "below"),
                                      near_px, min_offset_px) if r.predicate != "near"]
            relations += rel
            if max(gap_c, gap_r, 0) <= near_px and not (gap_c < 0 and gap_r < 0):
                relations.append(Relation(a, "near", b))
    if gripper_px is not None:
        g = np.asarray(gripper_px, dtype=np.float64).reshape(-1)
        if g.shape != (2,):
            raise ValueError(f"gripper_px: expected (col, row), got {g}")
        nodes[GRIPPER] = SceneNode(GRIPPER, "gripper", g, 0.0)
        for a in ids:
            relations += _planar(nodes[a], nodes[GRIPPER], ("left", "right"), ("above", "below"),
                                 near_px, min_offset_px)
    return SceneGraph("image", nodes, relations, min_offset_px, near_px)


# ----------------------------------------------------------------------------------------------------
# Captions


def choose_landmarks(subtask: Subtask, graph: SceneGraph, max_landmarks: int = 3) -> list[int]:
    """Instance ids of the caption's landmarks, at most ``max_landmarks``, in caption order.

    The related object (a place's receptacle / base) comes first; then what the anchor rests in or on;
    then the nearest *distinctive* objects to the anchor (footprint gap, ties by id): an object whose
    name another object in the graph shares would not tell the reader which one is meant. The target is
    never its own landmark. The anchor is the related object of a place, else the target.
    """
    if max_landmarks < 0:
        raise ValueError(f"max_landmarks={max_landmarks} must be >= 0")
    target, related = subtask.target_id, subtask.related_id
    if max_landmarks == 0 or target not in graph.nodes:
        return []
    chosen: list[int] = []
    if related and related in graph.nodes and related != target:
        chosen.append(related)
    anchor = chosen[0] if chosen else target
    names = [graph.name(i) for i in graph.objects()]
    candidates = [i for i in graph.objects()
                  if i not in (target, related) and names.count(graph.name(i)) == 1
                  and graph.name(i) != graph.name(target)]
    supports = [i for i in candidates if graph.predicates(anchor, i) & {"in", "on"}]
    rest = sorted((i for i in candidates if i not in supports), key=lambda i: (graph.gap(anchor, i), i))
    for i in supports + rest:
        if len(chosen) >= max_landmarks:
            break
        chosen.append(i)
    return chosen


def relation_phrase(graph: SceneGraph, subject: int, obj: int) -> str:
    """Words for "<subject> ... <obj>" without the object's name, e.g. "left of", "behind and right of",
    "in", "near", "under" (obj rests on subject), "holding" (obj rests in subject)."""
    preds = graph.predicates(subject, obj)
    for p in ("in", "on", "under", "overlapping"):
        if p in preds:
            return PHRASES[p]
    back = graph.predicates(obj, subject)
    if "on" in back:
        return "under"
    if "in" in back:
        return "holding"
    d = graph.nodes[subject].xy - graph.nodes[obj].xy
    words = [w for w in ("left", "right", "front", "behind", "above", "below") if w in preds]
    x_word = next((w for w in words if w in ("left", "right")), None)
    y_word = next((w for w in words if w not in ("left", "right")), None)
    if x_word and y_word:
        small, large = sorted((abs(d[0]), abs(d[1])))
        if small < DIAGONAL_RATIO * large:
            return PHRASES[x_word if abs(d[0]) > abs(d[1]) else y_word]
        if "near" in preds:
            return "near"  # close and diagonal: two direction words would over-specify a neighbour
        return f"{PHRASES[y_word]} and {PHRASES[x_word]}"  # "behind and left of", "in front of and right of"
    if x_word or y_word:
        return PHRASES[x_word or y_word]
    return "near"  # level on both axes: the centres almost coincide


def _the(graph: SceneGraph, node_id: int) -> str:
    return f"the {graph.name(node_id)}"


def _join(parts: list[str]) -> str:
    return parts[0] if len(parts) == 1 else ", ".join(parts[:-1]) + " and " + parts[-1]


def _place_word(graph: SceneGraph, related: int) -> str:
    info = graph.nodes[related].info
    return "in" if _is_receptacle(info) and info.get("shape") in CONTAINER_SHAPES else "on"


def seed_caption(subtask: Subtask, graph: SceneGraph, max_landmarks: int = 3, mention_gripper: bool = True) -> str:
    """One concise sentence: the sub-task's verb phrase, the anchor relative to the gripper, then up to
    ``max_landmarks`` landmarks relative to the anchor (the target; a place's receptacle).

    "grasp the red cube behind the gripper, left of the blue bowl and near the green cylinder"
    "place the red cube in the blue bowl in front of the gripper, behind the yellow cube"

    A place's receptacle is named by the verb phrase and counts as the first landmark; with
    ``max_landmarks=0`` the caption is the bare verb phrase. A target the graph does not hold (unknown
    id, not visible) leaves the sub-task's own instruction unchanged.
    """
    if max_landmarks < 0:
        raise ValueError(f"max_landmarks={max_landmarks} must be >= 0")
    target, related = subtask.target_id, subtask.related_id
    if target not in graph.nodes:
        return subtask.instruction
    landmarks = choose_landmarks(subtask, graph, max_landmarks)
    names_related = subtask.kind == "place" and related in graph.nodes and related != target
    if names_related:
        text = f"place {_the(graph, target)} {_place_word(graph, related)} {_the(graph, related)}"
        anchor = related
    elif subtask.kind == "grasp":
        text = f"grasp {_the(graph, target)}"
        anchor = target
    else:
        text = f"move {_the(graph, target)}"
        anchor = target
    if mention_gripper and GRIPPER in graph.nodes and anchor != GRIPPER:
        text += f" {relation_phrase(graph, anchor, GRIPPER)} the gripper"
    # choose_landmarks puts the related object first; the verb phrase already names it.
    others = landmarks[1:] if names_related else landmarks
    if others:
        text += ", " + _join([f"{relation_phrase(graph, anchor, i)} {_the(graph, i)}" for i in others])
    return text


def load_refiner(spec: str) -> Callable[[str, SceneGraph], str]:
    """The function named by ``triplets.captions.refiner`` ("package.module:function")."""
    return load_callable(spec, "triplets.captions.refiner")


def visible_ids(masks: Mapping[str, np.ndarray], frame: int, min_px: int) -> set[int]:
    """Instance ids with at least ``min_px`` pixels at ``frame`` in any camera; masks: camera → (T, H, W)."""
    seen: set[int] = set()
    for m in masks.values():
        counts = np.bincount(np.asarray(m[frame]).ravel().astype(np.int64))
        seen |= {int(i) for i in np.nonzero(counts >= min_px)[0] if i > 0}
    return seen


def caption_episode(episode: EpisodeSegments, positions: np.ndarray | None, gripper: np.ndarray | None,
                    masks: Mapping[str, np.ndarray] | None, cfg: CaptionConfig) -> list[str]:
    """Seed caption of every frame of an episode: list of ``episode.length`` strings.

    positions: (T, N, 3) world positions (row i = instance id i + 1) or None; gripper: (T, 3) or None;
    masks: camera → (T, H, W) instance ids, or None. With positions the graph is 3-D and masks (if
    given) only decide which objects are visible; without positions the graph comes from the masks of
    ``cfg.camera``. The sub-task's target and related object are always in the graph, visible or not
    (whether the target is visible is the quality checks' business). Frames in no sub-task get the
    episode instruction. ``cfg.enabled=False`` gives empty strings.
    """
    validate_caption_config(cfg)
    T = episode.length
    if not cfg.enabled:
        return [""] * T
    where = f"episode {episode.episode_index}"
    if positions is not None:
        positions = np.asarray(positions)
        if positions.ndim != 3 or positions.shape[0] != T or positions.shape[2] != 3:
            raise ValueError(f"{where}: positions must be (T={T}, N, 3), got {positions.shape}")
    if gripper is not None:
        gripper = np.asarray(gripper)
        if gripper.shape != (T, 3):
            raise ValueError(f"{where}: gripper must be (T={T}, 3), got {gripper.shape}")
    if masks is not None:
        for cam, m in masks.items():
            if np.ndim(m) != 3 or len(m) != T:
                raise ValueError(f"{where}: masks for '{cam}' must be (T={T}, H, W), got {np.shape(m)}")
        if cfg.camera is not None and cfg.camera not in masks:
            raise ValueError(f"triplets.captions.camera={cfg.camera!r} has no masks; cameras: {', '.join(masks)}")
    if positions is None and not masks:
        raise ValueError(f"{where}: captions need positions (3-D) or masks (2-D); got neither")
    refine = load_refiner(cfg.refiner) if cfg.refiner else None

    def caption_at(t: int, sub: Subtask) -> str:
        keep = {sub.target_id, sub.related_id} - {0}
        if positions is not None:
            vis = None if masks is None else visible_ids(masks, t, cfg.visible_min_px) | keep
            graph = scene_graph(episode.objects, positions[t], None if gripper is None else gripper[t], vis,
                                cfg.near_m, cfg.min_offset_m)
        else:
            cam = cfg.camera or next(iter(masks))
            # The 2-D graph has no gripper: its pixel position is not known from masks alone.
            graph = scene_graph_from_masks(masks[cam][t], episode.objects, None, cfg.near_px, cfg.min_offset_px,
                                           cfg.visible_min_px)
        text = seed_caption(sub, graph, cfg.max_landmarks, cfg.mention_gripper)
        if refine is not None:
            text = refine(text, graph)
            if not isinstance(text, str) or not text.strip():
                raise ValueError(f"triplets.captions.refiner={cfg.refiner!r} returned {text!r} at {where}, frame {t}; "
                                 "expected a non-empty string")
        return text

    out = [episode.instruction] * T
    for sub in episode.subtasks:
        lo, hi = max(sub.start, 0), min(sub.end, T - 1)
        if lo > hi:
            continue
        if cfg.per == "subtask":
            out[lo:hi + 1] = [caption_at(lo, sub)] * (hi - lo + 1)
        else:
            out[lo:hi + 1] = [caption_at(t, sub) for t in range(lo, hi + 1)]
    return out

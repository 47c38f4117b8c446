"""Seed captions: scene metadata → visible objects → spatial relations → one concise sentence.

Paper 001 §3.3.2 condenses a scene into one sentence that names at most three landmarks and where they
are; the paper has GPT-4 write it from cleaned metadata. Here deterministic templates write it from a
small scene graph (data/triplets/scene_graph.py: the objects, the gripper and their relations in one frame), and an
optional refinement hook (``CaptionConfig.refiner``) may rewrite it.

This module holds the grammar (which landmarks, which words) and the per-episode captioning; the scene
graph's names are importable from here too. A bad ``triplets.captions.*`` setting raises ConfigError
(data.errors) naming it.

    graph = scene_graph(episode.objects, positions[t], gripper[t])
    seed_caption(subtask, graph)  # "grasp the red cube behind the gripper, left of the blue bowl and near ..."
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from data.errors import ConfigError
from data.hooks import load_callable
from data.keys import object_ids
from data.segment.layout import EpisodeSegments, Subtask
from data.triplets.scene_graph import (
    CONTAINER_SHAPES,
    GRIPPER,
    PHRASES,
    SceneGraph,
    is_receptacle,
    scene_graph,
    scene_graph_from_masks,
)

PER_CHOICES = ("frame", "subtask")
# A direction is "diagonal" (two words, e.g. "behind and left of") when its smaller component is at
# least this fraction of the larger one.
DIAGONAL_RATIO = 0.6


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
    """Raises ConfigError naming the setting (``triplets.captions.<name>``) and what is allowed."""
    if cfg.per not in PER_CHOICES:
        raise ConfigError(f"triplets.captions.per={cfg.per!r} is unknown; allowed values: {', '.join(PER_CHOICES)}")
    if not isinstance(cfg.max_landmarks, int) or isinstance(cfg.max_landmarks, bool) or cfg.max_landmarks < 0:
        raise ConfigError(f"triplets.captions.max_landmarks={cfg.max_landmarks!r} must be an integer >= 0")
    for name in ("near_m", "near_px", "min_offset_m", "min_offset_px"):
        value = getattr(cfg, name)
        if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
            raise ConfigError(f"triplets.captions.{name}={value!r} must be a finite number >= 0")
    if not isinstance(cfg.visible_min_px, int) or cfg.visible_min_px < 1:
        raise ConfigError(f"triplets.captions.visible_min_px={cfg.visible_min_px!r} must be an integer >= 1")
    if cfg.refiner is not None and ":" not in cfg.refiner:
        raise ConfigError(f"triplets.captions.refiner={cfg.refiner!r} must be 'module:function' or null")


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
    candidates = [
        i
        for i in graph.objects()
        if i not in (target, related) and names.count(graph.name(i)) == 1 and graph.name(i) != graph.name(target)
    ]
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
    return "in" if is_receptacle(info) and info.get("shape") in CONTAINER_SHAPES else "on"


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
    return load_callable(spec, "triplets.captions.refiner", ConfigError)


def visible_ids(masks: Mapping[str, np.ndarray], frame: int, min_px: int) -> set[int]:
    """Instance ids with at least ``min_px`` pixels at ``frame`` in any camera; masks: camera → (T, H, W)."""
    seen: set[int] = set()
    for m in masks.values():
        counts = np.bincount(np.asarray(m[frame]).ravel().astype(np.int64))
        seen |= set(object_ids(np.nonzero(counts >= min_px)[0]))
    return seen


def caption_episode(
    episode: EpisodeSegments,
    positions: np.ndarray | None,
    gripper: np.ndarray | None,
    masks: Mapping[str, np.ndarray] | None,
    cfg: CaptionConfig,
) -> list[str]:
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
            raise ConfigError(f"triplets.captions.camera={cfg.camera!r} has no masks; cameras: {', '.join(masks)}")
    if positions is None and not masks:
        raise ValueError(f"{where}: captions need positions (3-D) or masks (2-D); got neither")
    refine = load_refiner(cfg.refiner) if cfg.refiner else None

    def caption_at(t: int, sub: Subtask) -> str:
        keep = {sub.target_id, sub.related_id} - {0}
        if positions is not None:
            vis = None if masks is None else visible_ids(masks, t, cfg.visible_min_px) | keep
            graph = scene_graph(
                episode.objects,
                positions[t],
                None if gripper is None else gripper[t],
                vis,
                cfg.near_m,
                cfg.min_offset_m,
            )
        else:
            cam = cfg.camera or next(iter(masks))
            # The 2-D graph has no gripper: its pixel position is not known from masks alone.
            graph = scene_graph_from_masks(
                masks[cam][t], episode.objects, None, cfg.near_px, cfg.min_offset_px, cfg.visible_min_px
            )
        text = seed_caption(sub, graph, cfg.max_landmarks, cfg.mention_gripper)
        if refine is not None:
            text = refine(text, graph)
            if not isinstance(text, str) or not text.strip():
                raise ConfigError(
                    f"triplets.captions.refiner={cfg.refiner!r} returned {text!r} at {where}, frame {t}; "
                    "expected a non-empty string"
                )
        return text

    out = [episode.instruction] * T
    for sub in episode.subtasks:
        lo, hi = max(sub.start, 0), min(sub.end, T - 1)
        if lo > hi:
            continue
        if cfg.per == "subtask":
            out[lo : hi + 1] = [caption_at(lo, sub)] * (hi - lo + 1)
        else:
            out[lo : hi + 1] = [caption_at(t, sub) for t in range(lo, hi + 1)]
    return out

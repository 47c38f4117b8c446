"""Temporal segmentation of an episode into object-anchored sub-tasks (paper 002 §3.2, Table 1).

Three sources, all returning a list of `Subtask` that covers frames 0..T-1 without gaps or overlaps:

- `labels`: runs of `subtask_index`; with our sidecar (meta/tabletop/episodes.jsonl) its kind, instruction
  and objects are taken verbatim, so the sub-tasks equal what collect's expert did.
- `heuristic`: gripper events. A *close* event (state[gripper_dim] crosses `gripper_threshold` to its closed side,
  `gripper_closed` high or low, both found from the data unless set: `resolve_gripper`, and stays there
  `min_event_frames`) ends the approach; the grasp sub-task runs on through the lift until the first
  end-effector speed minimum after it (the arm stops rising before it carries). An *open* event ends the
  carry; the place runs on through the retreat to the next speed minimum. Frames after the last boundary
  join the last sub-task (the robot settles); an episode without events is one `move` with the episode's own
  instruction.
  Target of a grasp: the object nearest the end effector at the close event, from
  `ground_truth.object_positions` (world frame, the same frame as state[ee_dims]); without positions the
  only object if there is one, else 0 ("unknown") — `refine_targets_from_masks` then picks the instance
  whose mask moves most while the gripper is closed. Related object of a place: the object nearest the
  carried one in x-y at the open event (what it was put in or on), positions permitting, else 0.
- `callable`: `segmenter="module:function"`, called as `fn(frames)` with the episode's arrays
  (`observation.state`, `action`, `observation.images.<cam>` (T, H, W, 3) uint8, ...) and returning a list of
  dicts with `start`, `end` (inclusive) and optionally `kind`, `instruction`, `target_id`, `related_id`,
  `local_goal`. The hook for a video-language model.

Task-relevant set (`relevant_ids`, what the masked view keeps; paper 000 prunes everything a step does not
need): a grasp keeps its target only, a place keeps target ∪ destination; a `move` keeps its target if known.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from data import keys
from data.hooks import load_callable
from data.keys import object_ids
from data.segment.config import SegmentConfig, SegmentConfigError
from data.segment.layout import Subtask

# --------------------------------------------------------------------------- names and language


def _object(objects: list[dict[str, Any]], instance_id: int) -> dict[str, Any] | None:
    for obj in objects:
        if int(obj["instance_id"]) == int(instance_id):
            return obj
    return None


def noun(objects: list[dict[str, Any]], instance_id: int) -> str:
    """"the red cube" for a named object, "object 3" for an unnamed one, "the object" if unknown."""
    obj = _object(objects, instance_id) if instance_id else None
    if obj is None:
        return "the object"
    name = str(obj["name"])
    return name if name.startswith("object ") else f"the {name}"


def bare(objects: list[dict[str, Any]], instance_id: int) -> str:
    """"red cube" / "object 3" / "object" (for local goals, which drop the article)."""
    return noun(objects, instance_id).removeprefix("the ")


def preposition(objects: list[dict[str, Any]], related_id: int) -> str:
    """"in" for bowls and bins, "on" for plates, pads and other objects (our palette), else "on"."""
    obj = _object(objects, related_id)
    if obj is None or obj.get("kind") != "receptacle":
        return "on"
    from data.sim.palette import RECEPTACLES

    spec = RECEPTACLES.get(str(obj.get("shape")))
    return spec.preposition if spec is not None else "on"


def describe(kind: str, target_id: int, related_id: int, objects: list[dict[str, Any]]) -> tuple[str, str]:
    """(object-aware instruction, local goal) in the style of paper 002, Table 1."""
    target = noun(objects, target_id)
    if kind == "grasp":
        return f"grasp {target}", f"{bare(objects, target_id)} lifted"
    if kind == "place":
        if related_id:
            prep = preposition(objects, related_id)
            return (f"place {target} {prep} {noun(objects, related_id)}",
                    f"{bare(objects, target_id)} {prep} {bare(objects, related_id)}")
        return f"place {target}", f"{bare(objects, target_id)} placed"
    if target_id:
        return f"move {target}", f"{bare(objects, target_id)} moved"
    return "move the gripper", "gripper moved"


def relevant_set(kind: str, target_id: int, related_id: int) -> list[int]:
    ids = [target_id] + ([related_id] if kind == "place" else [])
    return sorted({int(i) for i in ids if i})


def make_subtask(index: int, kind: str, start: int, end: int, target_id: int, related_id: int,
                 objects: list[dict[str, Any]], instruction: str | None = None,
                 local_goal: str | None = None) -> Subtask:
    text, goal = describe(kind, target_id, related_id, objects)
    return Subtask(index=index, kind=kind, instruction=instruction or text, start=int(start), end=int(end),
                   target_id=int(target_id), related_id=int(related_id),
                   relevant_ids=relevant_set(kind, target_id, related_id), local_goal=local_goal or goal)


def check_cover(subtasks: list[Subtask], length: int, episode: int, source: str) -> None:
    """Sub-tasks must tile frames 0..length-1 in order: nothing dropped, nothing counted twice."""
    expected = 0
    for sub in subtasks:
        if sub.start != expected or sub.end < sub.start:
            raise ValueError(f"episode {episode}: {source} sub-task {sub.index} spans frames {sub.start}..{sub.end}, "
                             f"expected it to start at frame {expected} (sub-tasks must tile 0..{length - 1})")
        expected = sub.end + 1
    if expected != length:
        raise ValueError(f"episode {episode}: {source} sub-tasks end at frame {expected - 1}, "
                         f"the episode at {length - 1}")


# --------------------------------------------------------------------------- (a) labels


def from_labels(episode: int, frames: dict[str, np.ndarray], objects: list[dict[str, Any]],
                sidecar: dict[str, Any] | None) -> list[Subtask]:
    labels = np.asarray(frames[keys.SUBTASK_INDEX]).reshape(-1).astype(np.int64)
    length = len(labels)
    runs = _runs(labels)
    if sidecar and sidecar.get("subtasks"):
        subtasks = []
        for meta in sidecar["subtasks"]:
            if meta.get("start") is None:  # the expert never got there: no frames to label
                continue
            target, related = (list(meta.get("objects", [0, 0])) + [0, 0])[:2]
            subtasks.append(make_subtask(int(meta["index"]), str(meta["kind"]), meta["start"], meta["end"],
                                         target, related, objects, instruction=str(meta["instruction"])))
        sidecar_runs = [(s.index, s.start, s.end) for s in subtasks]
        if sidecar_runs != runs:
            raise ValueError(f"episode {episode}: key '{keys.SUBTASK_INDEX}' runs {runs} disagree with the sidecar "
                             f"meta/tabletop/episodes.jsonl sub-tasks {sidecar_runs}")
        check_cover(subtasks, length, episode, "labels")
        return subtasks
    pairs = np.asarray(frames[keys.SUBTASK_OBJECTS]) if keys.SUBTASK_OBJECTS in frames else None
    subtasks = []
    for index, start, end in runs:
        target, related = (int(pairs[start][0]), int(pairs[start][1])) if pairs is not None else (0, 0)
        kind = "place" if related else ("grasp" if target else "move")
        subtasks.append(make_subtask(index, kind, start, end, target, related, objects))
    check_cover(subtasks, length, episode, "labels")
    return subtasks


def _runs(labels: np.ndarray) -> list[tuple[int, int, int]]:
    """[(label, start, end)] of consecutive equal labels."""
    if len(labels) == 0:
        return []
    cuts = np.flatnonzero(np.diff(labels)) + 1
    starts = np.r_[0, cuts]
    ends = np.r_[cuts - 1, len(labels) - 1]
    return [(int(labels[s]), int(s), int(e)) for s, e in zip(starts, ends, strict=True)]


# --------------------------------------------------------------------------- (b) heuristic


def gripper_events(gripper: np.ndarray, closed_above: float, min_frames: int) -> list[tuple[int, str]]:
    """[(frame, "close" | "open")]: the first frame of each change of the debounced closed/open state."""
    closed = np.asarray(gripper, dtype=np.float64) > closed_above
    events: list[tuple[int, str]] = []
    if len(closed) == 0:
        return events
    runs = _runs(closed.astype(np.int64))
    stable = None
    for value, start, end in runs:
        if end - start + 1 < min_frames and stable is not None:
            continue  # a blip: keep the previous stable state
        if stable is not None and value != stable:
            events.append((start, "close" if value else "open"))
        stable = value
    return events


def speed_dip_after(speed: np.ndarray, frame: int, limit: int, high: float, low: float) -> int | None:
    """The first local speed minimum after `frame` once the arm has moved (speed > high) and slowed
    (speed < low), before `limit`; None if there is none."""
    i = frame + 1
    while i < limit and speed[i] <= high:
        i += 1
    while i < limit and speed[i] >= low:
        i += 1
    if i >= limit:
        return None
    while i + 1 < limit and speed[i + 1] <= speed[i]:
        i += 1
    return i


def _positions(frames: dict[str, np.ndarray], objects: list[dict[str, Any]]) -> np.ndarray | None:
    """(T, N, 3) positions of instance ids 1..N where known, else None."""
    if keys.GT_OBJECT_POSITIONS not in frames:
        return None
    pos = np.asarray(frames[keys.GT_OBJECT_POSITIONS], dtype=np.float64)
    n = max((int(o["instance_id"]) for o in objects), default=0)
    if n == 0:  # external data: instances are the rows that are not all zero
        n = int(np.max(np.flatnonzero(np.abs(pos).sum(axis=(0, 2)) > 0), initial=-1)) + 1
    return pos[:, :n] if n else None


def gripper_dims(cfg: SegmentConfig) -> list[int]:
    """The state dimension of each arm's gripper: `gripper_dims`, or `gripper_dim` alone."""
    return list(cfg.gripper_dims) or [cfg.gripper_dim]


def check_state_dims(cfg: SegmentConfig, state_dim: int) -> None:
    if max(gripper_dims(cfg)) >= state_dim or max(cfg.ee_dims) >= state_dim:
        name = f"gripper_dims={list(cfg.gripper_dims)}" if cfg.gripper_dims else f"gripper_dim={cfg.gripper_dim}"
        raise SegmentConfigError(
            f"segment.{name} / segment.ee_dims={list(cfg.ee_dims)} index past '{keys.OBS_STATE}' of size {state_dim}")


@dataclass(frozen=True)
class GripperRule:
    """One arm's gripper, decided: its state dimension, which side of `threshold` is closed, and its name."""

    dim: int
    closed: str  # high | low
    threshold: float
    arm: str = ""  # "" for a single arm: its instructions name no arm


def resolve_grippers(cfg: SegmentConfig, states: list[np.ndarray]) -> tuple[list[GripperRule], str]:
    """Every arm's GripperRule from the states of every episode (`states`: one (T, D) array each), and one line
    saying what was decided (`resolve_gripper`, arm by arm)."""
    dims = gripper_dims(cfg)
    names = list(cfg.arm_names) if cfg.arm_names else ([f"arm {i + 1}" for i in range(len(dims))] if len(dims) > 1
                                                     else [""])
    rules, lines = [], []
    for dim, name in zip(dims, names, strict=True):
        decided, line = resolve_gripper(dataclasses.replace(cfg, gripper_dim=dim), [s[:, dim] for s in states])
        rules.append(GripperRule(dim, decided.gripper_closed, float(decided.gripper_threshold), name))
        lines.append(f"{name}: {line}" if name else line)
    return rules, "; ".join(lines)


def _start_frames(length: int) -> int:
    """The frames at an episode's start in which the gripper is still leaving its rest pose: the first tenth."""
    return max(1, length // 10)


def resolve_gripper(cfg: SegmentConfig, gripper: list[np.ndarray]) -> tuple[SegmentConfig, str]:
    """`cfg` with `gripper_closed` (high | low) and `gripper_threshold` decided from the gripper dimension's values
    of every episode (`gripper`: one (T,) array each) where they are "auto" / None, and one line saying what was
    decided and from what. Threshold: halfway between the values' 5th and 95th percentiles. Polarity: demonstrations
    start with the gripper open, so the side of the threshold where the median of the episodes' first tenths lies
    is open."""
    values = np.concatenate([np.asarray(g, np.float64).ravel() for g in gripper]) if gripper else np.zeros(1)
    lo, hi = (float(v) for v in np.percentile(values, [5, 95]))
    threshold = cfg.gripper_threshold if cfg.gripper_threshold is not None else (lo + hi) / 2
    how_threshold = "set" if cfg.gripper_threshold is not None else f"halfway between {lo:.3g} and {hi:.3g}"
    closed = cfg.gripper_closed
    if closed == "auto":
        # The first tenth of each episode, not its first frame: gym-aloha's start pose holds the fingers at 0.10 of
        # their opening and the demonstration opens them over its first ~12 of 400 frames.
        starts = [np.asarray(g[: _start_frames(len(g))], np.float64) for g in gripper if len(g)]
        first = float(np.median(np.concatenate(starts))) if starts else threshold
        closed = "low" if first > threshold else "high"
        how_closed = f"auto: the episodes' first tenths sit at {first:.3g}, open"
    else:
        how_closed = "set"
    line = (f"gripper: {keys.OBS_STATE}[{cfg.gripper_dim}] is closed {'above' if closed == 'high' else 'below'} "
            f"{threshold:.3g} (threshold {how_threshold}; polarity {how_closed})")
    return dataclasses.replace(cfg, gripper_closed=closed, gripper_threshold=float(threshold)), line


def from_heuristic(episode: int, frames: dict[str, np.ndarray], objects: list[dict[str, Any]],
                   cfg: SegmentConfig, instruction: str | None = None,
                   rules: list[GripperRule] | None = None) -> list[Subtask]:
    """The sub-tasks of one episode from its gripper events (module docstring). `rules`: every arm's gripper as
    decided from the whole dataset (`resolve_grippers`); None: from `cfg` where it is set, else from this episode's
    values. `instruction`: the episode's own, given to an episode without events (one `move` sub-task)."""
    state = np.asarray(frames[keys.OBS_STATE], dtype=np.float64)
    length = len(state)
    check_state_dims(cfg, state.shape[1])
    if rules is None:
        rules, _ = resolve_grippers(cfg, [state])
    ee = state[:, list(cfg.ee_dims)]
    speed = np.r_[0.0, np.linalg.norm(np.diff(ee, axis=0), axis=1)]
    ref = float(np.percentile(speed, 90)) if length > 1 else 0.0
    events: list[tuple[int, str, str]] = []  # (frame, close | open, arm), every arm's in time order
    for rule in rules:
        sign = 1.0 if rule.closed == "high" else -1.0  # "closed below t" is "-value closed above -t"
        found = gripper_events(sign * state[:, rule.dim], sign * rule.threshold, cfg.min_event_frames)
        if found and found[0][1] == "open" and found[0][0] < _start_frames(length):
            found = found[1:]  # the start pose's fingers opening (gym-aloha's rest at 0.10), not a release
        events += [(frame, what, rule.arm) for frame, what in found]
    events.sort(key=lambda e: e[0])
    positions = _positions(frames, objects)

    cuts: list[tuple[int, str, int, str]] = []  # (first frame, kind, event frame, arm)
    start = 0
    for k, (frame, what, arm) in enumerate(events):
        limit = events[k + 1][0] if k + 1 < len(events) else length
        dip = speed_dip_after(speed, frame, limit, cfg.speed_high * ref, cfg.speed_low * ref) if ref > 0 else None
        end = (dip - 1) if dip is not None else limit - 1
        cuts.append((start, "grasp" if what == "close" else "place", frame, arm))
        start = end + 1
        if start >= length:
            break
    subtasks: list[Subtask] = []
    if not cuts:
        target = _only_object(objects)
        return [make_subtask(0, "move", 0, length - 1, target, 0, objects, instruction=instruction or None)]
    target = 0
    for index, (first, kind, event, arm) in enumerate(cuts):
        last = cuts[index + 1][0] - 1 if index + 1 < len(cuts) else length - 1
        related = 0
        if kind == "grasp":
            target = _nearest(positions[event], ee[event]) if positions is not None else _only_object(objects)
        else:
            if target == 0 and positions is not None:  # started the episode holding something
                target = _nearest(positions[event], ee[event])
            if target == 0 and positions is None:
                target = _only_object(objects)
            if positions is not None and target:
                related = _nearest(positions[event, :, :2], positions[event, target - 1, :2], exclude=target)
        text, goal = describe(kind, target, related, objects)
        subtasks.append(make_subtask(index, kind, first, last, target, related, objects,
                                     instruction=f"{text} with the {arm}" if arm else None, local_goal=goal))
    check_cover(subtasks, length, episode, "heuristic")
    return subtasks


def _nearest(points: np.ndarray, to: np.ndarray, exclude: int = 0) -> int:
    """Instance id (row + 1) of the point nearest `to`; 0 if there is none."""
    d = np.linalg.norm(points - to[None], axis=1)
    d[np.abs(points).sum(axis=1) == 0] = np.inf  # rows of absent objects
    if exclude:
        d[exclude - 1] = np.inf
    return int(np.argmin(d)) + 1 if np.isfinite(d).any() else 0


def _only_object(objects: list[dict[str, Any]]) -> int:
    return int(objects[0]["instance_id"]) if len(objects) == 1 else 0


def refine_targets_from_masks(subtasks: list[Subtask], masks: dict[str, np.ndarray],
                              objects: list[dict[str, Any]]) -> bool:
    """Fill unknown targets (0) of a grasp/place pair with the instance whose mask centroid moves most
    over the place (the carried object moves, the rest stand still). Returns whether anything changed."""
    if not masks:
        return False
    changed = False
    cam_masks = next(iter(masks.values()))  # the first camera: the static one on our tabletop
    for k, sub in enumerate(subtasks):
        if sub.target_id or sub.kind not in ("grasp", "place"):
            continue
        place = sub if sub.kind == "place" else (subtasks[k + 1] if k + 1 < len(subtasks) else None)
        if place is None:
            continue
        first, last = cam_masks[place.start], cam_masks[place.end]
        best, best_move = 0, 0.0
        for inst in np.unique(np.concatenate([np.unique(first), np.unique(last)])):
            if not object_ids([inst]) or not (first == inst).any() or not (last == inst).any():
                continue
            move = float(np.linalg.norm(_centroid(first == inst) - _centroid(last == inst)))
            if move > best_move:
                best, best_move = int(inst), move
        if best:
            text, goal = describe(sub.kind, best, sub.related_id, objects)
            sub.target_id, sub.instruction, sub.local_goal = best, text, goal
            sub.relevant_ids = relevant_set(sub.kind, best, sub.related_id)
            changed = True
    return changed


def _centroid(mask: np.ndarray) -> np.ndarray:
    ys, xs = np.nonzero(mask)
    return np.array([xs.mean(), ys.mean()])


# --------------------------------------------------------------------------- (c) callable


def load_segmenter(spec: str) -> Callable[[dict[str, np.ndarray]], list[dict[str, Any]]]:
    return load_callable(spec, "segment.segmenter", SegmentConfigError)


def from_callable(episode: int, frames: dict[str, np.ndarray], objects: list[dict[str, Any]],
                  segmenter: Callable, name: str) -> list[Subtask]:
    length = len(frames[keys.OBS_STATE]) if keys.OBS_STATE in frames else len(next(iter(frames.values())))
    raw = segmenter(frames)
    if not isinstance(raw, (list, tuple)) or not raw:
        raise ValueError(f"episode {episode}: segment.segmenter={name!r} returned {type(raw).__name__}, "
                         "expected a non-empty list of dicts with 'start' and 'end'")
    subtasks = []
    for index, seg in enumerate(raw):
        if not isinstance(seg, dict) or "start" not in seg or "end" not in seg:
            raise ValueError(f"episode {episode}: segment.segmenter={name!r} segment {index} is {seg!r}; "
                             "expected a dict with 'start' and 'end' (inclusive frames)")
        target, related = int(seg.get("target_id", 0)), int(seg.get("related_id", 0))
        kind = str(seg.get("kind", "place" if related else ("grasp" if target else "move")))
        subtasks.append(make_subtask(index, kind, int(seg["start"]), int(seg["end"]), target, related, objects,
                                     instruction=seg.get("instruction"), local_goal=seg.get("local_goal")))
    check_cover(subtasks, length, episode, f"segmenter {name!r}")
    return subtasks

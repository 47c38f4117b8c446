"""Why did the failed episodes fail? Their first grasp estimate and their layouts against the successful episodes'.

    failure_breakdown(eval_dir) -> {preset: {"success": stats, "failure": stats}}
    failure_causes(eval_dir) -> {preset: {"causes": {cause: n}, "layouts": {kind: {"episodes", "successes"}}}}

Reads an evaluation folder written with `eval.localisation=true` (episodes.jsonl, localisation.jsonl, metrics.json)
of the tabletop. Per preset and outcome, over the episodes' first grasp call (the one that sets the approach's
course): the median 3-D error of the target estimate (cm), the share that lies nearer another object than the
target ("wrong object"), the median top-camera keypoint error (px, where the target is in view), and the last grasp
call's median error (does the estimate recover on the way?), and over every grasp call of the approach (the gripper
over APPROACH_CM from the target) the share whose estimate lies nearer the gripper than the target ("at the
gripper": the estimate has followed the gripper, as after a missed grasp; logs written before `ee_offset_cm` give
None). The layouts are re-drawn from the episodes' seeds (the env draws a layout from the seed alone, so no
rollout is needed) to count the target's look-alikes: the distractors sharing its colour, and those sharing its
shape. A policy whose failures sit on layouts with a same-colour distractor and whose failed first estimates land on
another object tells colours apart but not shapes.
"""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from evaluation.config import LOCALISATION_LOG, METRICS

APPROACH_CM = 5.0  # a grasp call with the gripper farther than this from its target is the approach's


def _median(values: list[float]) -> float | None:
    return float(np.median(values)) if values else None


def _look_alikes(task: str, n_distractors: int, seeds: set[int]) -> dict[int, tuple[int, int, int]]:
    """seed -> (distractor objects of the first target's colour, of its shape, distractor receptacles of the first
    receptacle's colour) on that seed's layout. The layout is the same under every preset (paired layouts; a
    preset's decoys are not task objects), so it is drawn once."""
    from data.sim import TabletopEnv

    env = TabletopEnv(task=task, n_distractors=n_distractors, shift="clean", render_masks=False)
    out = {}
    try:
        for seed in sorted(seeds):
            env.reset(seed=seed)
            target_id = env.task_spec.subtasks[0].objects[0]
            target = next(o for o in env.objects if o.instance_id == target_id)
            others = [o for o in env.objects if o.role == "distractor" and o.kind == "object"]
            colour = sum(o.colour == target.colour for o in others)
            receptacle = next((o for o in env.objects if o.role == "receptacle"), None)
            bins = [o for o in env.objects if o.role == "distractor" and o.kind == "receptacle"]
            bin_colour = sum(o.colour == receptacle.colour for o in bins) if receptacle is not None else 0
            out[seed] = (colour, sum(o.shape == target.shape for o in others), bin_colour)
    finally:
        env.close()
    return out


def _stats(calls: list[list[dict[str, Any]]], look: list[tuple[int, int]]) -> dict[str, Any]:
    first = [c[0] for c in calls if c]
    top = [r["px"].get("top", [None])[0] for r in first]
    approach = [r for c in calls for r in c if r["ee_cm"][0] is not None and r["ee_cm"][0] > APPROACH_CM]
    offsets = [(r["ee_offset_cm"][0], r["cm"][0]) for r in approach if r.get("ee_offset_cm", [None])[0] is not None]
    return {
        "episodes": len(calls),
        "first_cm": _median([r["cm"][0] for r in first]),
        "first_wrong_object": float(np.mean([r["other_cm"][0] < r["cm"][0] for r in first])) if first else None,
        "first_top_px": _median([p for p in top if p is not None]),
        "last_cm": _median([c[-1]["cm"][0] for c in calls if c]),
        "approach_at_gripper": float(np.mean([off < cm for off, cm in offsets])) if offsets else None,
        "same_colour_distractors": float(np.mean([x[0] for x in look])) if look else None,
        "same_shape_distractors": float(np.mean([x[1] for x in look])) if look else None,
        "same_colour_receptacles": float(np.mean([x[2] for x in look])) if look else None,
    }


def _read(eval_dir: Path) -> tuple[dict, list[dict[str, Any]], dict[tuple[str, int], list[dict[str, Any]]]]:
    """(the evaluation's env settings, its episodes, each episode's policy calls in step order)."""
    eval_dir = Path(eval_dir)
    log = eval_dir / LOCALISATION_LOG
    if not log.is_file():
        raise FileNotFoundError(f"{log} does not exist: evaluate with eval.localisation=true first")
    env = json.loads((eval_dir / METRICS).read_text())["env"]
    if env.get("env_id"):
        raise ValueError(f"{eval_dir} evaluated env {env['env_id']!r}; the breakdown re-draws tabletop layouts only")
    calls: dict[tuple[str, int], list[dict[str, Any]]] = defaultdict(list)
    for line in log.read_text().splitlines():
        record = json.loads(line)
        calls[(record["preset"], record["episode"])].append(record)
    for records in calls.values():
        records.sort(key=lambda r: r["t"])
    episodes = [json.loads(line) for line in (eval_dir / "episodes.jsonl").read_text().splitlines()]
    return env, episodes, calls


def failure_breakdown(eval_dir: Path, kind: str = "grasp") -> dict[str, dict[str, Any]]:
    env, episodes, all_calls = _read(eval_dir)
    calls = {key: _slot_calls(records, kind, 0) for key, records in all_calls.items()}
    look = _look_alikes(env["task"], env["n_distractors"], {e["seed"] for e in episodes})
    out: dict[str, dict[str, Any]] = {}
    for preset in dict.fromkeys(e["preset"] for e in episodes):
        mine = [e for e in episodes if e["preset"] == preset]
        out[preset] = {
            outcome: _stats(
                [calls.get((preset, e["episode"]), []) for e in mine if e["success"] == ok],
                [look[e["seed"]] for e in mine if e["success"] == ok],
            )
            for outcome, ok in (("success", True), ("failure", False))
        }
    return out


# A failed episode's cause, from its sub-tasks' outcome and its policy calls (the first sub-task a grasp, the second
# a place onto the receptacle, as the tabletop's pick_place plans them):
CAUSES = (
    "wrong object",  # the grasp failed, and its estimate lay nearer another object than the target
    "missed grasp",  # the grasp failed with the estimate on the target
    "never placed",  # grasped, and no policy call ever acted on the place (the sub-task never switched)
    "wrong receptacle",  # grasped, and the place's receptacle estimate lay nearer another object
    "dropped",  # grasped, and the object left the gripper away from the receptacle with the estimate on it
    "missed place",  # grasped, the estimate on the receptacle, the object not on it at the end
)
WRONG_SHARE = 0.3  # the share of a sub-task's calls nearer another object that makes it "wrong" (not one glance)
DROP_CM = 4.0  # the gripper this far from the carried object: it has left the gripper
AT_RECEPTACLE_CM = 5.0  # ... this near the receptacle when it did: a release, not a drop
# The layouts a look-alike makes hard: another object of the target's colour, another receptacle of the
# receptacle's colour (the colour that the instruction names, with another shape).
LAYOUTS = ("no look-alike", "same-colour object", "same-colour receptacle")


def _slot_calls(calls: list[dict[str, Any]], kind: str, slot: int) -> list[dict[str, Any]]:
    """The calls of sub-tasks of `kind` whose focus slot `slot` has an estimate and a nearest other object (logs
    written before `other_cm` have none)."""
    return [
        r for r in calls if r.get("kind") == kind and len(r["cm"]) > slot and r["cm"][slot] is not None
        and r.get("other_cm", [None] * (slot + 1))[slot] is not None
    ]  # fmt: skip


def _wrong(calls: list[dict[str, Any]], slot: int) -> bool:
    near = [r["other_cm"][slot] < r["cm"][slot] for r in calls]
    return bool(near) and float(np.mean(near)) > WRONG_SHARE


def episode_cause(episode: dict[str, Any], calls: list[dict[str, Any]]) -> str | None:
    """CAUSES' entry for a failed episode of the tabletop (None for a success), from its policy calls in step order
    (localisation.jsonl's records: per focus slot the estimate's error `cm`, its distance to the nearest other object
    `other_cm`, the gripper's distance to the slot's object `ee_cm`)."""
    if episode["success"]:
        return None
    done = episode.get("subtask_success") or [False]
    if not done[0]:
        return "wrong object" if _wrong(_slot_calls(calls, "grasp", 0), 0) else "missed grasp"
    place = _slot_calls(calls, "place", 1)
    if not place:
        return "never placed"
    if _wrong(place, 1):
        return "wrong receptacle"
    left = next((r for r in place if r["ee_cm"][0] is not None and r["ee_cm"][0] > DROP_CM), None)
    if left is not None and left["ee_cm"][1] is not None and left["ee_cm"][1] > AT_RECEPTACLE_CM:
        return "dropped"
    return "missed place"


def layout_kind(look: tuple[int, int, int]) -> str:
    """LAYOUTS' entry of a layout from _look_alikes' counts; a same-colour receptacle first (the rarer kind)."""
    return LAYOUTS[2] if look[2] else LAYOUTS[1] if look[0] else LAYOUTS[0]


def failure_causes(eval_dir: Path) -> dict[str, dict[str, Any]]:
    """Per preset: how many failed episodes each cause (CAUSES) took, and per layout kind (LAYOUTS) how many
    episodes and successes there were. A policy that finds the named colour and not the shape loses the look-alike
    layouts and keeps the others."""
    env, episodes, calls = _read(eval_dir)
    look = _look_alikes(env["task"], env["n_distractors"], {e["seed"] for e in episodes})
    out: dict[str, dict[str, Any]] = {}
    for preset in dict.fromkeys(e["preset"] for e in episodes):
        mine = [e for e in episodes if e["preset"] == preset]
        causes = dict.fromkeys(CAUSES, 0)
        layouts = {kind: {"episodes": 0, "successes": 0} for kind in LAYOUTS}
        for e in mine:
            cause = episode_cause(e, calls.get((preset, e["episode"]), []))
            if cause is not None:
                causes[cause] += 1
            kind = layouts[layout_kind(look[e["seed"]])]
            kind["episodes"] += 1
            kind["successes"] += int(bool(e["success"]))
        out[preset] = {"causes": causes, "layouts": layouts}
    return out


__all__ = ["CAUSES", "LAYOUTS", "episode_cause", "failure_breakdown", "failure_causes", "layout_kind"]

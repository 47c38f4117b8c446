"""Why did the failed episodes fail? Their first grasp estimate and their layouts against the successful episodes'.

    failure_breakdown(eval_dir) -> {preset: {"success": stats, "failure": stats}}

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


def _look_alikes(task: str, n_distractors: int, seeds: set[int]) -> dict[int, tuple[int, int]]:
    """seed -> (distractors of the first target's colour, of its shape) on that seed's layout. The layout is the
    same under every preset (paired layouts; a preset's decoys are not task objects), so it is drawn once."""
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
            out[seed] = (colour, sum(o.shape == target.shape for o in others))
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
    }


def failure_breakdown(eval_dir: Path, kind: str = "grasp") -> dict[str, dict[str, Any]]:
    eval_dir = Path(eval_dir)
    log = eval_dir / LOCALISATION_LOG
    if not log.is_file():
        raise FileNotFoundError(f"{log} does not exist: evaluate with eval.localisation=true first")
    metrics = json.loads((eval_dir / METRICS).read_text())
    env = metrics["env"]
    if env.get("env_id"):
        raise ValueError(f"{eval_dir} evaluated env {env['env_id']!r}; the breakdown re-draws tabletop layouts only")
    calls: dict[tuple[str, int], list[dict[str, Any]]] = defaultdict(list)
    for line in log.read_text().splitlines():
        record = json.loads(line)
        if record.get("kind") == kind and record["cm"][0] is not None and record.get("other_cm", [None])[0] is not None:
            calls[(record["preset"], record["episode"])].append(record)
    episodes = [json.loads(line) for line in (eval_dir / "episodes.jsonl").read_text().splitlines()]
    look = _look_alikes(env["task"], env["n_distractors"], {e["seed"] for e in episodes})
    out: dict[str, dict[str, Any]] = {}
    for preset in dict.fromkeys(e["preset"] for e in episodes):
        mine = [e for e in episodes if e["preset"] == preset]
        out[preset] = {
            outcome: _stats(
                [sorted(calls[(preset, e["episode"])], key=lambda r: r["t"]) for e in mine if e["success"] == ok],
                [look[e["seed"]] for e in mine if e["success"] == ok],
            )
            for outcome, ok in (("success", True), ("failure", False))
        }
    return out


__all__ = ["failure_breakdown"]

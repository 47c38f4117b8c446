"""Does the focus backbone find the object its instruction names? Its first-call heat maps under other instructions.

    referral_accuracy(export_dir, presets, layouts) -> {preset: {camera: {relation: {"hits", "n", "rate", "ci"}}}}

On the evaluation's own layouts (the same seeds, so the same objects and poses as its episodes), at the first
policy call (the arm at home, nothing but the instruction says which object is meant), the first sub-task's
instruction is given once naming its target and once naming each other movable object of the scene instead ("grasp
the red cube" -> "grasp the green sphere"). A call is a hit in a camera where the peak of the target slot's heat map
lies on the named object (within HIT_MARGIN_PX of its true mask); a keypoint hit where the slot's keypoint (the
soft-argmax the policy reads, pulled between two peaks where the map is split) does. The named objects are grouped
by how they differ from the episode's target: `target` (its own instruction), `other colour` (a colour of their
own), `same colour` (the target's colour, another shape). A backbone that reads the whole instruction finds all
three; one that learned to follow the named colour and the gripper's approach finds `other colour` and misses
`same colour`.

The masks are rendered for this measurement only; the policy acts on nothing here (no step is taken).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from data.keys import image_key
from evaluation.envs import episode_env_seed
from evaluation.metrics import wilson_interval
from models.common.focus import FocusEncoder, pixel_coordinates
from models.observation import observation_batch

RELATIONS = ("target", "other colour", "same colour")
HIT_MARGIN_PX = 2  # the peak cell, widened by this many pixels: a 4-pixel cell on an 8-pixel object's edge counts
MIN_VISIBLE_PX = 4  # an object with fewer pixels in a camera is not in view there


def _relation(obj, target) -> str | None:
    if obj.instance_id == target.instance_id:
        return "target"
    if obj.colour != target.colour:
        return "other colour"
    if obj.shape != target.shape:
        return "same colour"
    return None  # a twin of the target: no instruction tells them apart


def peak_hits(heat: np.ndarray, masks: np.ndarray, named: Sequence[int]) -> list[bool | None]:
    """heat (N, h, w) logits of one camera, masks (H, W) instance ids, named: N instance ids -> per row, whether the
    peak cell (widened by HIT_MARGIN_PX) touches the named object's pixels; None where it is not in view."""
    n, h, w = heat.shape
    height, width = masks.shape
    sy, sx = height / h, width / w
    out: list[bool | None] = []
    for row, oid in zip(heat.reshape(n, -1).argmax(-1), named, strict=True):
        if int((masks == oid).sum()) < MIN_VISIBLE_PX:
            out.append(None)
            continue
        r, c = divmod(int(row), w)
        y0, y1 = max(0, int(r * sy) - HIT_MARGIN_PX), min(height, int((r + 1) * sy) + HIT_MARGIN_PX)
        x0, x1 = max(0, int(c * sx) - HIT_MARGIN_PX), min(width, int((c + 1) * sx) + HIT_MARGIN_PX)
        out.append(bool((masks[y0:y1, x0:x1] == oid).any()))
    return out


def keypoint_hits(points: np.ndarray, masks: np.ndarray, named: Sequence[int]) -> list[bool | None]:
    """points (N, 2) keypoints in pixels (x, y), masks (H, W) instance ids, named: N ids -> per row, whether the
    keypoint lies within HIT_MARGIN_PX of the named object's pixels; None where it is not in view."""
    out: list[bool | None] = []
    for (x, y), oid in zip(points, named, strict=True):
        ys, xs = np.nonzero(masks == oid)
        if len(ys) < MIN_VISIBLE_PX:
            out.append(None)
            continue
        out.append(bool(np.hypot(xs - x, ys - y).min() <= HIT_MARGIN_PX))
    return out


def _pool(hits: list[tuple[bool, bool]]) -> dict[str, Any]:
    k, n = int(sum(h for h, _ in hits)), len(hits)
    kp = int(sum(h for _, h in hits))
    return {
        "hits": k, "n": n, "rate": k / n if n else None, "ci": list(wilson_interval(k, n)) if n else None,
        "keypoint_hits": kp, "keypoint_rate": kp / n if n else None,
    }  # fmt: skip


@torch.inference_mode()
def referral_accuracy(
    export_dir: Path,
    presets: Sequence[str] = ("clean",),
    layouts: int = 50,
    task: str = "pick_place",
    n_distractors: int = 3,
    seed: int = 0,
    seed_offset: int = 10_000,
) -> dict[str, Any]:
    """See the module docstring. `seed`, `seed_offset`: the evaluation's (eval.seed_offset), so layout e is its
    episode e."""
    from data.sim import TabletopEnv
    from models.export import load_exported

    policy, record = load_exported(Path(export_dir))
    encoders = [m for m in policy.modules() if isinstance(m, FocusEncoder)]
    if not encoders:
        backbone = record["config"].get("vision", {}).get("backbone")
        raise ValueError(f"{export_dir}: the referral diagnostic reads a focus backbone; this policy has {backbone!r}")
    encoder, cameras = encoders[0], list(policy.config.cameras)
    height, width = policy.config.image_size
    result: dict[str, Any] = {}
    for preset in presets:
        env = TabletopEnv(
            task=task, n_distractors=n_distractors, shift=preset, height=int(height), width=int(width),
            cameras=tuple(cameras), render_masks=True,
        )  # fmt: skip
        hits: dict[str, dict[str, list[tuple[bool, bool]]]] = {c: {r: [] for r in RELATIONS} for c in cameras}
        try:
            for e in range(layouts):
                obs, info = env.reset(seed=episode_env_seed(seed, seed_offset + e))
                first = env.task_spec.subtasks[0]
                target = next(o for o in env.objects if o.instance_id == first.objects[0])
                if target.name not in first.instruction:
                    continue
                named = [(o, _relation(o, target)) for o in env.objects if o.kind == "object"]
                named = [(o, r) for o, r in named if r is not None and o.instance_id != first.objects[1]]
                texts = [first.instruction.replace(target.name, o.name) for o, _ in named]
                batch = observation_batch(obs, cameras, first.instruction, policy.device)
                images = [policy.processor.normalize_image(batch[image_key(c)]).expand(len(texts), -1, -1, -1)
                          for c in cameras]  # fmt: skip
                out = encoder.focus_maps(images, policy.focus_condition(texts))
                heat = out["heat_logits"][:, 0].float()
                heat = heat.view(len(cameras), len(texts), *heat.shape[-2:]).cpu().numpy()
                points = pixel_coordinates(out["keypoints"][:, 0].float(), int(height), int(width))
                points = points.view(len(cameras), len(texts), 2).cpu().numpy()
                ids = [o.instance_id for o, _ in named]
                for ci, cam in enumerate(cameras):
                    found = peak_hits(heat[ci], info["masks"][cam], ids)
                    near = keypoint_hits(points[ci], info["masks"][cam], ids)
                    for (_, relation), hit, kp in zip(named, found, near, strict=True):
                        if hit is not None:
                            hits[cam][relation].append((hit, bool(kp)))
        finally:
            env.close()
        result[preset] = {cam: {r: _pool(h) for r, h in by.items()} for cam, by in hits.items()}
    return result


__all__ = ["HIT_MARGIN_PX", "RELATIONS", "keypoint_hits", "peak_hits", "referral_accuracy"]

"""Does a shift break finding the objects, or acting on them? The focus backbone's localisation error in rollouts.

With `eval.localisation=true` every policy call of an evaluation episode is checked against the simulator: per
camera, the keypoint of each focus slot (the sub-task's target, its related object) against the centroid of that
object's true mask, in pixels, where the object is in view; and the position head's 3-D estimate against the true
position, in cm. The masks and positions are rendered for this measurement only and never reach the policy.

    probe = FocusProbe(policy)                       # a forward hook on the policy's FocusEncoder
    action = policy(obs)
    if policy.last_info["replanned"]:
        record = localisation_record(probe.take(), info["masks"], info["object_positions"], ids, cameras)

`localisation_summary(records)` pools one preset's records: per camera and slot the median and mean pixel error and
the share of calls "lost" (further than LOST_PX from the object), per slot the median 3-D error and the share
further than LOST_CM. A preset whose success falls while these stay at `clean`'s level fails in control (the decoder
reads appearance); one whose errors grow fails in perception.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from data.keys import ROBOT_INSTANCE
from models.common.focus import FOCUS_SLOTS, POSITION_GATES, FocusEncoder, pixel_coordinates

# An object this many pixels or more away from its keypoint (2 heat-map cells at stride 4) counts as lost; an object
# with fewer than MIN_VISIBLE_PX pixels in a camera is not in view there.
LOST_PX = 8.0
MIN_VISIBLE_PX = 4
LOST_CM = 2.0  # half a cube's width: a grasp aimed this far off misses
# The gripper's distance to the slot's object splits the calls of a sub-task into stages for the tail breakdown:
# at the object (< 5 cm: the fingers around it, the wrist camera on it), closing in (5-15 cm), approaching (beyond).
GRIPPER_STAGES_CM = (("at the object", 0.0, 5.0), ("closing in", 5.0, 15.0), ("approaching", 15.0, float("inf")))


class FocusProbe:
    """Keeps the focus outputs of an InferencePolicy's latest forward pass (batch of one)."""

    def __init__(self, policy):
        encoders = [m for m in policy.policy.modules() if isinstance(m, FocusEncoder)]
        if not encoders:
            raise ValueError(
                "eval.localisation=true measures the focus backbone; this policy has none "
                f"(vision.backbone={policy.meta['config'].get('vision', {}).get('backbone')!r})"
            )
        self.cameras = list(policy.cameras)
        self.latest: dict[str, np.ndarray] | None = None
        self._handle = encoders[0].register_forward_hook(self._hook)

    def _hook(self, module, args, output) -> None:
        _, _, aux = output
        focus, n_cam = aux["focus"], len(self.cameras)
        keypoints = focus["keypoints"].detach().float().cpu().numpy()
        self.latest = {
            "keypoints": keypoints.reshape(n_cam, -1, *keypoints.shape[1:])[:, 0],  # (n_cam, K, 2) in [-1, 1]
            "heat_hw": tuple(focus["heat_logits"].shape[-2:]),
            "positions": aux["positions"].detach().float().cpu().numpy()[0],  # (K, 3) m
        }
        if "position_branches" in aux:  # vision.wrist_ray: the two estimates it mixes, and its gate
            self.latest["branches"] = {
                name: value.detach().float().cpu().numpy()[0] for name, value in aux["position_branches"].items()
            }
            self.latest["gate"] = aux["wrist_gate"].detach().float().cpu().numpy()[0]  # (K,)
            for gate in POSITION_GATES[1:]:  # vision.table_lift (and table_lift_both): the lifts' weights
                if gate in aux:
                    self.latest[gate] = aux[gate].detach().float().cpu().numpy()[0]

    def take(self) -> dict[str, np.ndarray] | None:
        out, self.latest = self.latest, None
        return out

    def close(self) -> None:
        self._handle.remove()


def mask_centroid(mask: np.ndarray) -> np.ndarray | None:
    """(x, y) pixel centroid of a (H, W) bool mask (0 = centre of the first pixel), None below MIN_VISIBLE_PX."""
    ys, xs = np.nonzero(mask)
    if len(xs) < MIN_VISIBLE_PX:
        return None
    return np.array([xs.mean(), ys.mean()])


def localisation_record(
    focus: Mapping[str, Any],
    masks: Mapping[str, np.ndarray],
    positions: np.ndarray,
    ids: Sequence[int],
    cameras: Sequence[str],
    kind: str | None = None,
    ee: np.ndarray | None = None,
) -> dict[str, Any]:
    """One policy call: {"px": {camera: [error or None per slot]}, "cm": [error or None per slot], "kind": the
    sub-task's kind (grasp, place, ...) or None, "other_cm": [per slot, the estimate's distance to the nearest
    *other* object, or None], "ee_cm": [per slot, the end effector's distance to that object, or None],
    "ee_offset_cm": [per slot, the estimate's distance to the end effector, or None]}; with
    `vision.wrist_ray` also "branch_cm": {"head", "wrist": [per slot, that estimate's error]} and "gate": [per slot,
    the weight the mix gives the wrist ray's estimate]; with `vision.robot_slot` also "robot_px": {camera: the
    gripper slot's keypoint against the gripper's mask centroid, or None} (the relative table lift reads it).

    An estimate nearer another object than its own (other_cm < cm) has picked the wrong object; one that is far
    from every object is imprecise. ee_cm says how close the gripper was: the calls of the approach (far, the object
    seen only from above) against those of the grasp itself (near, the wrist camera on it, the fingers around it).
    An approach's estimate nearer the gripper than its object (ee_offset_cm < cm) has followed the gripper; measured
    (issue 25, table 1), such calls come after the gripper closed away from its object: a miss not recovered.

    focus: FocusProbe.take(); masks: camera -> (H, W) instance ids; positions: (N, 3) true positions (row i = id i + 1);
    ids: the sub-task's (target id, related id), 0 = empty slot (no error); ee: (3,) the end effector's position."""
    import torch

    px: dict[str, list[float | None]] = {}
    robot_px: dict[str, float | None] = {}
    for c, cam in enumerate(cameras):
        h, w = masks[cam].shape
        points = pixel_coordinates(torch.from_numpy(focus["keypoints"][c]), h, w).numpy()
        row: list[float | None] = []
        for k, oid in enumerate(ids):
            centre = mask_centroid(masks[cam] == oid) if oid > 0 else None
            row.append(None if centre is None else float(np.linalg.norm(points[k] - centre)))
        px[cam] = row
        if len(points) > len(ids):  # vision.robot_slot: the gripper's keypoint, after the objects' slots
            centre = mask_centroid(masks[cam] == ROBOT_INSTANCE)
            robot_px[cam] = None if centre is None else float(np.linalg.norm(points[len(ids)] - centre))

    def slot_cm(estimate: np.ndarray) -> list[float | None]:
        return [
            float(np.linalg.norm(estimate[k] - positions[oid - 1]) * 100) if oid > 0 else None
            for k, oid in enumerate(ids)
        ]

    cm = slot_cm(focus["positions"])
    positions = np.asarray(positions, dtype=np.float64)
    other_cm: list[float | None] = []
    for k, oid in enumerate(ids):
        others = np.delete(positions, oid - 1, axis=0) if oid > 0 else None
        other_cm.append(
            None if others is None or not len(others)
            else float(np.linalg.norm(others - focus["positions"][k], axis=1).min() * 100)
        )  # fmt: skip
    ee_cm = [
        float(np.linalg.norm(np.asarray(ee, dtype=np.float64)[:3] - positions[oid - 1]) * 100)
        if oid > 0 and ee is not None
        else None
        for oid in ids
    ]
    ee_offset_cm = [
        float(np.linalg.norm(np.asarray(focus["positions"][k], np.float64) - np.asarray(ee, np.float64)[:3]) * 100)
        if oid > 0 and ee is not None
        else None
        for k, oid in enumerate(ids)
    ]
    record = {"px": px, "cm": cm, "kind": kind, "other_cm": other_cm, "ee_cm": ee_cm, "ee_offset_cm": ee_offset_cm}
    if robot_px:
        record["robot_px"] = robot_px
    if "branches" in focus:
        # vision.wrist_ray: each estimate's own error (cm per slot) and the gate's weight on the wrist ray's.
        record["branch_cm"] = {name: slot_cm(estimate) for name, estimate in focus["branches"].items()}
        record["gate"] = [float(g) for g in focus["gate"]]
        for gate in POSITION_GATES[1:]:
            if gate in focus:
                record[gate] = [float(g) for g in focus[gate]]
    return record


def _pool(values: list[float], lost: float) -> dict[str, Any]:
    if not values:
        return {"n": 0, "median": None, "mean": None, "lost": None}
    v = np.asarray(values)
    return {"n": int(v.size), "median": float(np.median(v)), "mean": float(v.mean()), "lost": float((v >= lost).mean())}


def localisation_summary(records: list[dict[str, Any]]) -> dict[str, Any]:
    """One preset's records pooled: {"px": {camera: {slot: stats}}, "cm": {slot: stats}} (stats: n, median, mean,
    lost = the share at LOST_PX / LOST_CM or more), with the thresholds, and "cm_by_kind": {sub-task kind: {slot:
    stats}}: a grasp needs its target within ~2 cm (README table 1c), a place mostly its receptacle; "tail_by_kind":
    {sub-task kind: _tail(...)}: where the target's misses fall."""
    cameras = sorted({cam for r in records for cam in r["px"]})
    px = {
        cam: {
            slot: _pool([r["px"][cam][k] for r in records if cam in r["px"] and r["px"][cam][k] is not None], LOST_PX)
            for k, slot in enumerate(FOCUS_SLOTS)
        }
        for cam in cameras
    }
    cm = {
        slot: _pool([r["cm"][k] for r in records if r["cm"][k] is not None], LOST_CM)
        for k, slot in enumerate(FOCUS_SLOTS)
    }
    kinds = sorted({r["kind"] for r in records if r.get("kind")})
    cm_by_kind = {
        kind: {
            slot: _pool([r["cm"][k] for r in records if r.get("kind") == kind and r["cm"][k] is not None], LOST_CM)
            for k, slot in enumerate(FOCUS_SLOTS)
        }
        for kind in kinds
    }
    tail_by_kind = {kind: _tail([r for r in records if r.get("kind") == kind], cameras) for kind in kinds}
    out = {
        "px": px, "cm": cm, "cm_by_kind": cm_by_kind, "tail_by_kind": tail_by_kind, "lost_px": LOST_PX,
        "lost_cm": LOST_CM, "calls": len(records),
    }  # fmt: skip
    if any("robot_px" in r for r in records):  # vision.robot_slot: the gripper's keypoint per camera
        out["robot_px"] = {
            cam: _pool([r["robot_px"][cam] for r in records if r.get("robot_px", {}).get(cam) is not None], LOST_PX)
            for cam in cameras
        }
    return out


def _wrong_object(record: dict[str, Any]) -> bool:
    """The target slot's estimate lies nearer another object than the target (False with no other object)."""
    other = record.get("other_cm", [None])[0]
    return other is not None and other < record["cm"][0]


def _tail(records: list[dict[str, Any]], cameras: list[str]) -> dict[str, Any]:
    """Where the target slot's 3-D misses fall: per gripper stage (GRIPPER_STAGES_CM) the calls' share, median and
    lost share, and of the lost calls the share that picked another object (nearer another object than its own)
    and the share each camera saw the target in. Records without ee_cm / other_cm (older ones) are left out."""
    rows = [r for r in records if r["cm"][0] is not None and r.get("ee_cm", [None])[0] is not None]
    out: dict[str, Any] = {"n": len(rows)}
    for name, low, high in GRIPPER_STAGES_CM:
        stage = [r for r in rows if low <= r["ee_cm"][0] < high]
        lost = [r for r in stage if r["cm"][0] >= LOST_CM]
        out[name] = {
            **_pool([r["cm"][0] for r in stage], LOST_CM),
            "share": len(stage) / len(rows) if rows else None,
            "lost_wrong_object": sum(_wrong_object(r) for r in lost) / len(lost) if lost else None,
            "lost_seen_by": {
                cam: sum(r["px"].get(cam, [None])[0] is not None for r in lost) / len(lost) if lost else None
                for cam in cameras
            },
        }
    return out


__all__ = ["FocusProbe", "localisation_record", "localisation_summary", "mask_centroid"]

"""The main job's object-centric levers (configs/object_centric/<policy>.yaml) on data that cannot feed them.

They read what only the built-in tabletop's own segmentation gives: every object's and the gripper's masks, the
objects' names (the referrals) and the objects' true positions (the 3-D estimates' targets). A dataset recorded
elsewhere (issue 27: masks under the user's own key, no true positions) has none of these, and the main job's
defaults must still train on it: there the fit turns those levers off, in one line naming each, and keeps the
appearance augmentation that reads no mask. The levers file is the one list of what they are, and the policy's own
config file (configs/policy/<policy>.yaml) says what "off" is, so nothing here repeats either.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

from omegaconf import OmegaConf

from data.keys import GT_OBJECT_POSITIONS
from data.segment.layout import read_summary
from data.triplets.sample_augment import OBJECT_OPS
from train.fit_config import FitConfig

CONFIGS = Path(__file__).resolve().parents[1] / "configs"


def data_feeds_the_levers(dataset_root: Path, segments: Path | None) -> tuple[bool, str]:
    """(whether the fit data has the tabletop's own segmentation and true positions, what it lacks if not)."""
    features = json.loads((dataset_root / "meta" / "info.json").read_text()).get("features", {})
    backend = read_summary(segments).get("mask_backend") if segments is not None else None
    lacks = []
    if backend != "sim":
        lacks.append(f"masks from {backend}" if backend else "no stage=segment output")
    if GT_OBJECT_POSITIONS not in features:
        lacks.append(f"no {GT_OBJECT_POSITIONS}")
    return not lacks, ", ".join(lacks)


def _policy_vision_defaults(name: str) -> dict:
    path = CONFIGS / "policy" / f"{name}.yaml"
    return OmegaConf.to_container(OmegaConf.load(path)).get("vision", {}) if path.is_file() else {}


def drop_levers(
    fit_cfg: FitConfig, policy: dict, name: str, why: str, say: bool = True
) -> tuple[FitConfig, dict, list[str]]:
    """fit and policy settings with the levers of configs/object_centric/<name>.yaml off: the object-level
    augmentation ops and the robot-coloured table, the referrals, and the policy.vision levers at the policy's own
    defaults. Returns the changes said as `key old -> new` (and prints them in one line, unless `say` is false)."""
    path = CONFIGS / "object_centric" / f"{name}.yaml"
    if not path.is_file():
        return fit_cfg, policy, []
    levers = OmegaConf.to_container(OmegaConf.load(path))
    data, augment = fit_cfg.data, fit_cfg.data.augment
    changes: list[str] = []
    ops = [op for op in augment.ops if op not in OBJECT_OPS]
    if ops != list(augment.ops):
        changes.append(f"fit.data.augment.ops {list(augment.ops)} -> {ops}")
    off_augment = type(augment)()
    robot_table = off_augment.robot_table
    if augment.robot_table != robot_table:
        changes.append(f"fit.data.augment.robot_table {augment.robot_table} -> {robot_table}")
    off_data = type(data)()
    draw = ("referral", "referral_related", "referral_lookalikes", "lookalike_repeat")  # the referrals and their draw
    referrals = {k: getattr(off_data, k) for k in draw}
    changes += [f"fit.data.{k} {getattr(data, k)} -> {v}" for k, v in referrals.items() if getattr(data, k) != v]
    augment = dataclasses.replace(augment, ops=ops, robot_table=robot_table)
    fit_cfg = dataclasses.replace(fit_cfg, data=dataclasses.replace(data, augment=augment, **referrals))
    defaults, vision = _policy_vision_defaults(name), dict(policy.get("vision") or {})
    for key in levers.get("policy", {}).get("vision", {}):
        if key in defaults and vision.get(key) != defaults[key]:
            changes.append(f"policy.vision.{key} {vision.get(key)} -> {defaults[key]}")
            vision[key] = defaults[key]
    if changes and say:
        print(
            f"[fit] the data has not the tabletop's own segmentation ({why}): the object-centric levers that read "
            f"every object's and the gripper's masks, names and true positions are off ({'; '.join(changes)}); "
            "object_centric=none trains without any of them",
            flush=True,
        )
    return fit_cfg, {**policy, "vision": vision}, changes


def levers_for_the_data(
    fit_cfg: FitConfig, policy: dict, name: str, dataset_root: Path, segments: Path | None, say: bool = True
) -> tuple[FitConfig, dict]:
    """The fit and policy settings to train on this data: as given, unless the levers file set fit.adapt_levers and
    the data cannot feed them (data_feeds_the_levers), then with them off (drop_levers)."""
    if not fit_cfg.adapt_levers:
        return fit_cfg, policy
    feeds, lacks = data_feeds_the_levers(dataset_root, segments)
    if feeds:
        return fit_cfg, policy
    fit_cfg, policy, _ = drop_levers(fit_cfg, policy, name, lacks, say=say)
    return fit_cfg, policy

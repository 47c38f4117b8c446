"""The registry the training loop, the export and the evaluation build policies from, by name.

    policy = make_policy("act", config_dict, stats)          # stats: lerobot meta/stats.json layout
    loss, metrics = policy(batch, step)                       # the contract: models/base.py

A checkpoint stores `policy.name`, `dataclasses.asdict(policy.config)` and `policy.state_dict()` (weights and
normalisation statistics); `make_policy(name, config_dict, stats=None)` + `load_state_dict` rebuilds it.

The imports run one way: this module imports the policies, which import `models.base`, never this module. `Policy`,
`PolicyConfig` and `check_batch` are re-exported for the callers that import the contract from here.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from models.act.modeling_act import ActPolicy
from models.base import Policy, PolicyConfig, check_batch
from models.pi.modeling_pi import PiPolicy

POLICIES: dict[str, type[Policy]] = {ActPolicy.name: ActPolicy, PiPolicy.name: PiPolicy}


def register_policy(cls: type[Policy]) -> type[Policy]:
    """Class decorator for a policy defined outside models/: POLICIES[cls.name] = cls."""
    if cls.name in POLICIES and POLICIES[cls.name] is not cls:
        raise ValueError(f"policy name {cls.name!r} registered twice: {POLICIES[cls.name]} and {cls}")
    POLICIES[cls.name] = cls
    return cls


def available_policies() -> list[str]:
    """Names `policy.name` may take."""
    return sorted(POLICIES)


def make_policy(name: str, config_dict: Mapping[str, Any] | Any, stats: Mapping[str, Any] | None) -> Policy:
    """Build policy `name` from its config (a dict, e.g. asdict() of a checkpoint's config, or the dataclass).

    stats: dataset statistics for normalisation ({"observation.state": {"mean", "std"}, "action": {...}});
    None when the state dict of a checkpoint will be loaded right after.
    """
    if name not in POLICIES:
        raise ValueError(f"unknown policy {name!r}; known policies: {sorted(POLICIES)}")
    cls = POLICIES[name]
    if isinstance(config_dict, cls.config_class):
        config = config_dict
    else:
        config_dict = dict(config_dict)
        known = {f.name for f in dataclasses.fields(cls.config_class)}
        unknown = sorted(set(config_dict) - known)
        if unknown:
            raise ValueError(f"policy {name!r}: unknown config keys {unknown}; known keys are {sorted(known)}")
        config = cls.config_class(**config_dict)
    return cls(config, stats)


__all__ = [
    "POLICIES",
    "Policy",
    "PolicyConfig",
    "available_policies",
    "check_batch",
    "make_policy",
    "register_policy",
]

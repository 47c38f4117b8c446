"""Nested config dataclasses rebuilt from the plain dicts of a checkpoint's JSON or a Hydra DictConfig."""

from __future__ import annotations

import dataclasses
from typing import Any


def from_mapping(cls: type, value: Any, where: str) -> Any:
    """`cls(**value)` for a mapping, with an error that names the nested field (`where`) and the unknown keys."""
    if not hasattr(value, "keys"):
        raise ValueError(f"{where} must be a {cls.__name__} or a mapping, got {type(value).__name__}")
    value = dict(value)
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(value) - known)
    if unknown:
        raise ValueError(f"{where}: unknown keys {unknown}; known keys are {sorted(known)}")
    return cls(**value)


__all__ = ["from_mapping"]

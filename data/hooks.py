"""User hooks named in configs as "package.module:function" (a segmenter, a caption refiner, ...)."""

from __future__ import annotations

import importlib
from collections.abc import Callable


def load_callable(spec: str, setting: str, error: type[ValueError] = ValueError) -> Callable:
    """Import the callable `spec` names; errors name the setting (e.g. `segment.segmenter`)."""
    module_name, _, attr = spec.partition(":")
    if not module_name or not attr:
        raise error(f"{setting}={spec!r} must be 'package.module:function'")
    try:
        fn = getattr(importlib.import_module(module_name), attr)
    except (ImportError, AttributeError) as err:
        raise error(f"{setting}={spec!r} cannot be imported: {err}") from err
    if not callable(fn):
        raise error(f"{setting}={spec!r} is not callable")
    return fn

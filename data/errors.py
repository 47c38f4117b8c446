"""The project's error contract: the bottom layer every stage, validator and entry point shares.

Both entry points (`python -m train`, `scripts/evaluate.py`) catch `PipelineError` and print its message as one
line (`error: ...`): the message names the setting, file, episode or key and what is allowed. `ConfigError` is
exit status 2 (a bad setting, before any work), every other `PipelineError` exit status 1 (bad input found while
working). Anything else is a bug and keeps its traceback.
"""

from __future__ import annotations


class PipelineError(Exception):
    """Bad input the user can fix; the message is the whole report (one line)."""


class ConfigError(PipelineError, ValueError):
    """A setting has a value the stage cannot use; the message names the setting and what is allowed."""


class DatasetError(PipelineError, ValueError):
    """A dataset cannot be used as it is: the message names its root (or file), the episode, frame and key."""

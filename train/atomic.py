"""Atomic stage outputs: build in a temporary folder, rename into place, mark complete.

Layout inside the pipeline's working folder ``DIR``:

    DIR/<stage>/                 completed output; holds MARKER
    DIR/.<stage>.tmp-<pid>/      being built (a killed run leaves it; the next run removes it)
    DIR/.<stage>.old-<pid>/      a replaced output being deleted (overwrite=true)
    DIR/.<stage>.lock            held (fcntl) while a run builds (or trains: fit), so two runs never share a folder;
                                 it names its holder

A completed output is reused when it was made with the same settings; other settings, or a folder
without the marker (not ours), stop the stage with a message instead of silently replacing data.
"""

from __future__ import annotations

import fcntl
import json
import os
import shutil
import socket
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from data.errors import PipelineError

MARKER = ".stage_complete.json"


class StageOutputError(PipelineError, RuntimeError):
    """The stage's output folder cannot be used or replaced as asked."""


@dataclass
class StageOutput:
    path: Path
    reused: bool
    summary: dict[str, Any]


def read_marker(path: Path) -> dict[str, Any] | None:
    """The completion record of a stage output folder, or None if it is not a completed output."""
    marker = path / MARKER
    if not marker.is_file():
        return None
    return json.loads(marker.read_text())


def is_complete(path: Path) -> bool:
    return read_marker(path) is not None


def _settings_diff(old: dict[str, Any], new: dict[str, Any], prefix: str = "") -> list[str]:
    """The settings that differ, as "key: old -> new". A setting the old output predates (absent from its record)
    counts as unchanged while it is off (None, false, 0 or empty): a feature added later with an off default did
    not change what the output holds, so outputs made before it stay reusable. Any other value, and a setting
    that was removed or renamed, is a difference."""
    diffs = []
    for key in sorted(set(old) | set(new)):
        a, b = old.get(key), new.get(key)
        if key not in old and isinstance(b, dict):
            a = {}  # a group of settings added since: each of them judged on its own
        if isinstance(a, dict) and isinstance(b, dict):
            diffs += _settings_diff(a, b, f"{prefix}{key}.")
        elif key not in old and not b:
            continue
        elif a != b:
            diffs.append(f"{prefix}{key}: {a!r} -> {b!r}")
    return diffs


@contextmanager
def stage_lock(workdir: Path, stage: str) -> Iterator[None]:
    """Hold ``DIR/.<stage>.lock`` while this process works on ``stage`` in ``workdir``; a second run on the same folder
    stops with one line naming the holder (pid, host, start time). The lock is the kernel's (fcntl), so a killed
    holder leaves nothing that blocks the next run: its lock file is just a file."""
    workdir.mkdir(parents=True, exist_ok=True)
    path = workdir / f".{stage}.lock"
    # "a+", not "w": opening must not wipe the holder's line before we know whether we hold the lock.
    with open(path, "a+") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            holder = handle.read().strip() or "another process"
            raise StageOutputError(
                f"another run is working on '{stage}' in {workdir} right now ({holder}); wait for it to end, or "
                "choose another workdir="
            ) from None
        try:
            handle.seek(0)
            handle.truncate()
            started = time.strftime("%Y-%m-%d %H:%M:%S")
            handle.write(f"pid {os.getpid()} on {socket.gethostname()}, since {started}")
            handle.flush()
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def build_atomically(
    workdir: Path,
    stage: str,
    settings: dict[str, Any],
    build: Callable[[Path], dict[str, Any]],
    overwrite: bool = False,
    log: Callable[[str], None] = print,
) -> StageOutput:
    """Produce ``workdir/stage`` with ``build(tmp_path) -> summary``; ``build`` must create ``tmp_path``.

    ``settings`` (plain JSON data) decides whether an existing completed output can be reused.
    """
    workdir = Path(workdir)
    if workdir.exists() and not workdir.is_dir():
        raise StageOutputError(f"workdir={workdir} is a file, not a folder")
    workdir.mkdir(parents=True, exist_ok=True)
    final = workdir / stage
    settings = json.loads(json.dumps(settings))  # normalise tuples etc. so comparisons are exact

    # Reusing a completed output only reads it (its marker is written before the rename that publishes it): no lock,
    # so the cells of a sweep that share data_workdir can start together while one of them holds it.
    record = read_marker(final) if final.exists() and not overwrite else None
    if record is not None and not _settings_diff(record.get("settings", {}), settings):
        log(f"[{stage}] reusing the completed output in {final} (overwrite=true to redo it)")
        return StageOutput(final, reused=True, summary=record.get("summary", {}))

    with stage_lock(workdir, stage):
        if final.exists():
            record = read_marker(final)
            if record is None:
                raise StageOutputError(
                    f"{final} exists but is not a completed '{stage}' output (no {MARKER}); "
                    "move it away or choose another workdir="
                )
            if not overwrite:
                diff = _settings_diff(record.get("settings", {}), settings)
                if diff:
                    raise StageOutputError(
                        f"{final} was made with other settings ({'; '.join(diff)}); pass overwrite=true to replace it"
                    )
                log(f"[{stage}] reusing the completed output in {final} (overwrite=true to redo it)")
                return StageOutput(final, reused=True, summary=record.get("summary", {}))

        for leftover in [*workdir.glob(f".{stage}.tmp-*"), *workdir.glob(f".{stage}.old-*")]:
            log(f"[{stage}] removing the incomplete leftover {leftover}")
            shutil.rmtree(leftover)

        tmp = workdir / f".{stage}.tmp-{os.getpid()}"
        started = time.time()
        try:
            summary = build(tmp) or {}
            if not tmp.is_dir():
                raise StageOutputError(f"stage '{stage}' finished without writing {tmp}")
            record = {
                "stage": stage,
                "settings": settings,
                "summary": summary,
                "started": started,
                "finished": time.time(),
            }
            (tmp / MARKER).write_text(json.dumps(record, indent=2, default=str))
            if final.exists():  # overwrite=true of a completed output: swap, then delete the old one
                old = workdir / f".{stage}.old-{os.getpid()}"
                final.rename(old)
                tmp.rename(final)
                shutil.rmtree(old)
            else:
                tmp.rename(final)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
    return StageOutput(final, reused=False, summary=summary)

"""The tabular side of the training set: per frame its state, action chunk, padding, task and sub-task.

One read of the dataset's columns (`SourceDataset.all_columns`), checked (finite state and action, episode
lengths that match the rows) and laid out so that the action chunk of any frame is one contiguous slice.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from data import keys
from data.errors import DatasetError
from data.segment.layout import EpisodeSegments
from data.segment.source import SourceDataset
from data.training.config import TrainingSetConfig

FRAME_INDEX = "frame_index"


@dataclass
class ChunkColumns:
    """Row g = frame g of the set (its episodes in order, N frames in all)."""

    state: np.ndarray  # (N, S) float32
    # (N + spans*(k-1), D) float32: each span's actions, then k-1 copies of its last one (see load_chunk_columns).
    action: np.ndarray
    pad: np.ndarray  # (N + spans*(k-1),) bool: True on those copies
    chunk_at: np.ndarray  # (N,): row of frame g's chunk in action / pad
    frame_index: np.ndarray  # (N,) int64: the frame's index in its episode
    episode_of: np.ndarray  # (N,) int64
    episode_start: np.ndarray  # (N,): first row of frame g's episode
    timestamp: np.ndarray  # (N,) float64
    task_index: np.ndarray  # (N,) int64: index into task_names, -1 where the dataset has none
    task_names: list[str]
    # (N,) int64: index of frame g's sub-task in its episode's segments (zeros without segment output).
    subtask: np.ndarray
    # (N,) bool: frame g's chunk holds none of the expert's recorded miss frames (keys.EXPERT_MISS), so it may be a
    # sample; all True on data without that column.
    chunk_ok: np.ndarray | None = None

    @property
    def sample_rows(self) -> np.ndarray:
        """The frames whose chunk is a sample (every frame but those whose chunk holds a recorded miss)."""
        return np.arange(self.n_frames) if self.chunk_ok is None else np.flatnonzero(self.chunk_ok)

    @property
    def n_frames(self) -> int:
        return len(self.state)

    @property
    def action_rows(self) -> np.ndarray:
        """Real (unpadded) rows of `action`, for the stats."""
        return np.flatnonzero(~self.pad)

    def episode_starts(self) -> list[int]:
        """First row of each episode, in the set's order."""
        firsts = np.flatnonzero(np.r_[True, self.episode_of[1:] != self.episode_of[:-1]])
        return [int(i) for i in firsts]

    def episode_length(self, episode: int) -> int:
        return int((self.episode_of == episode).sum())


def load_chunk_columns(
    source: SourceDataset,
    episodes: list[int],
    cfg: TrainingSetConfig,
    segments: dict[int, EpisodeSegments],
) -> ChunkColumns:
    """The columns of `episodes`; with segment output (`segments`: episode -> its sub-tasks) a frame's task is its
    sub-task's instruction and chunks end at sub-task ends. Raises DatasetError naming the dataset root, episode,
    frame and key of a non-finite state or action."""
    src, k = source, cfg.chunk_size
    lengths = np.asarray(src.dataset.meta.episodes["length"], dtype=np.int64)
    names = [keys.OBS_STATE, keys.ACTION, FRAME_INDEX, "task_index", "timestamp", keys.SUBTASK_INDEX, keys.EXPERT_MISS]
    states, actions, pads, frame_idx, tasks, times, chunk_ok = [], [], [], [], [], [], []
    ep_of, start_of, chunk_at, subtask = [], [], [], []
    task_names: dict[str, int] = {}
    offset = padded = 0
    table = src.all_columns(names)
    for ep in episodes:
        start, stop = src.episode_range(ep)
        cols = {name: values[start:stop] for name, values in table.items()}
        n = int(lengths[ep])
        if stop - start != n:
            raise DatasetError(
                f"{src.root}: episode {ep}: meta/episodes gives it {n} frames, the data has {stop - start} rows"
            )
        for key in (keys.OBS_STATE, keys.ACTION):
            values = cols[key].reshape(n, -1)
            bad = np.argwhere(~np.isfinite(values.astype(np.float64)))
            if bad.size:
                frame = int(cols[FRAME_INDEX][bad[0, 0]]) if FRAME_INDEX in cols else int(bad[0, 0])
                raise DatasetError(
                    f"{src.root}: episode {ep}, frame {frame}: non-finite value in '{key}' "
                    f"(dimension {int(bad[0, 1])}: {values[bad[0, 0], bad[0, 1]]})"
                )
        state = cols[keys.OBS_STATE].reshape(n, -1).astype(np.float32)
        action = cols[keys.ACTION].reshape(n, -1).astype(np.float32)
        spans, frame_sub = _spans(segments.get(ep), n, cols, cfg.pad_at)
        # Each span (a sub-task, or the episode) gets k-1 copies of its last action after it, flagged as
        # padding: the chunk of any frame is then one contiguous slice that never crosses into the next span.
        for lo, hi in spans:
            chunk_at.append(padded + np.arange(hi - lo))
            actions.append(np.concatenate([action[lo:hi], np.repeat(action[hi - 1 : hi], k - 1, axis=0)]))
            pads.append(np.concatenate([np.zeros(hi - lo, bool), np.ones(k - 1, bool)]))
            padded += hi - lo + k - 1
        states.append(state)
        frame_idx.append(cols[FRAME_INDEX].reshape(n) if FRAME_INDEX in cols else np.arange(n))
        if segments:
            # The frame's task is its sub-task's object-aware instruction (what the inference plan sends).
            seg = segments[ep]
            ids = [task_names.setdefault(seg.subtasks[j].instruction, len(task_names)) for j in frame_sub]
            tasks.append(np.asarray(ids, dtype=np.int64))
        else:
            tasks.append(cols["task_index"].reshape(n) if "task_index" in cols else np.full(n, -1))
        subtask.append(frame_sub)
        if keys.EXPERT_MISS in cols:
            chunk_ok.append(_chunk_free_of_misses(cols[keys.EXPERT_MISS], n, k))
        times.append(cols["timestamp"].reshape(n) if "timestamp" in cols else np.zeros(n))
        ep_of.append(np.full(n, ep, np.int64))
        start_of.append(np.full(n, offset, np.int64))
        offset += n
    if segments:
        names_list = list(task_names)
    else:
        meta_tasks = src.dataset.meta.tasks
        by_index = {} if meta_tasks is None else {int(r.task_index): str(t) for t, r in meta_tasks.iterrows()}
        names_list = [by_index.get(int(i), "") for i in range(max(by_index, default=-1) + 1)]
    return ChunkColumns(
        state=np.concatenate(states),
        action=np.concatenate(actions),
        pad=np.concatenate(pads),
        chunk_at=np.concatenate(chunk_at),
        frame_index=np.concatenate(frame_idx).astype(np.int64),
        episode_of=np.concatenate(ep_of),
        episode_start=np.concatenate(start_of),
        timestamp=np.concatenate(times).astype(np.float64),
        task_index=np.concatenate(tasks).astype(np.int64),
        task_names=names_list,
        subtask=np.concatenate(subtask).astype(np.int64),
        chunk_ok=np.concatenate(chunk_ok) if chunk_ok else None,
    )


def _chunk_free_of_misses(miss: np.ndarray, n: int, k: int) -> np.ndarray:
    """(n,) bool: frame t's chunk, frames t .. t+k-1, holds no recorded miss frame. The miss frames' actions (a descent
    beside the object, a close on nothing) must never be a label; the frames after them, the recovery, are
    (data/sim/expert.py)."""
    seen = np.concatenate([[0], np.cumsum(miss.reshape(n) > 0)])
    ends = np.minimum(np.arange(n) + k, n)
    return seen[ends] - seen[:n] == 0


def _spans(
    seg: EpisodeSegments | None, n: int, cols: dict[str, np.ndarray], pad_at: str
) -> tuple[list[tuple[int, int]], np.ndarray]:
    """[(first, end)) frame ranges an action chunk may not cross, and per frame its sub-task's index in the
    episode's segments (zeros without segment output). See `TrainingSetConfig.pad_at`."""
    frame_sub = np.zeros(n, dtype=np.int64)
    if seg is not None:
        for j, sub in enumerate(seg.subtasks):
            frame_sub[max(sub.start, 0) : min(sub.end, n - 1) + 1] = j
        labels = frame_sub
    elif keys.SUBTASK_INDEX in cols:
        labels = cols[keys.SUBTASK_INDEX].reshape(n)
    else:
        labels = np.zeros(n, dtype=np.int64)
    if pad_at == "episode":
        return [(0, n)], frame_sub
    cuts = [0, *(np.flatnonzero(labels[1:] != labels[:-1]) + 1).tolist(), n]
    return list(zip(cuts[:-1], cuts[1:], strict=True)), frame_sub

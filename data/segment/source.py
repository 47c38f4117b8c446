"""Read access to the source LeRobotDataset v3: per-episode tabular columns, decoded frames, our sidecar.

Tabular columns come from `ds.hf_dataset` (parquet through pyarrow) a whole episode at a time; video
frames are decoded per episode with lerobot's PyAV decoder, never through `ds[i]` (which decodes every
camera of every frame it is asked for).

Errors name the setting the dataset came from (`SourceDataset.open(..., setting="fit.dataset")`; `source` by
default, as stage=segment calls it) and its root: a dataset that cannot be read is a `DatasetError`; a key a
setting needs but the dataset lacks is a `ConfigError` by default (the setting is what to change).
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from data import keys
from data.errors import ConfigError, DatasetError, PipelineError

SIDECAR = Path("meta") / "tabletop"


@dataclass
class SourceDataset:
    root: Path
    repo_id: str
    dataset: Any  # lerobot LeRobotDataset
    sidecar: dict[int, dict[str, Any]]  # episode index -> meta/tabletop/episodes.jsonl row ({} if none)
    # The setting `root` came from, as errors name it: `source` (stage=segment), `fit.dataset`, ...
    setting: str = "source"

    @classmethod
    def open(cls, root: Path, repo_id: str, setting: str = "source") -> SourceDataset:
        """Raises DatasetError `<setting>=<root> ...` where `root` is not a readable LeRobotDataset v3."""
        from datasets.exceptions import DatasetsError
        from lerobot.datasets.lerobot_dataset import LeRobotDataset

        root = Path(root)
        where = f"{setting}={root}"
        if not (root / "meta" / "info.json").is_file():
            raise DatasetError(f"{where} is not a LeRobotDataset v3 (no meta/info.json)")
        # Checked here because lerobot, missing either, goes to the Hugging Face Hub for `repo_id` instead and
        # reports a download error (or "offline mode is enabled") that does not name the folder.
        for part in ("meta/episodes", "data"):
            if not (root / part).is_dir():
                raise DatasetError(f"{where} is not a LeRobotDataset v3 (no {part}/ folder)")
        _check_video_files(root, where)
        try:
            dataset = LeRobotDataset(repo_id, root=root)
        except (OSError, ValueError, KeyError, DatasetsError) as err:  # broken JSON or parquet, a missing field
            # `datasets` wraps a broken parquet file in "An error occurred while generating the dataset"; its cause
            # names the file.
            cause = err.__cause__ if isinstance(err, DatasetsError) and err.__cause__ is not None else err
            raise DatasetError(f"{where} cannot be read as a LeRobotDataset v3: {_one_line(cause)}") from err
        sidecar: dict[int, dict[str, Any]] = {}
        path = root / SIDECAR / "episodes.jsonl"
        if path.is_file():
            for n, line in enumerate(path.read_text().splitlines(), 1):
                if line.strip():
                    try:
                        row = json.loads(line)
                        sidecar[int(row["episode_index"])] = row
                    except (ValueError, KeyError, TypeError) as err:
                        raise DatasetError(f"{where}: {path} line {n} is not an episode row: {_one_line(err)}") from err
        return cls(root, repo_id, dataset, sidecar, setting)

    # ------------------------------------------------------------------ what the dataset holds
    @property
    def features(self) -> dict[str, dict[str, Any]]:
        return self.dataset.meta.features

    @property
    def fps(self) -> int:
        return int(self.dataset.meta.fps)

    @property
    def num_episodes(self) -> int:
        return int(self.dataset.meta.total_episodes)

    def has(self, key: str) -> bool:
        return key in self.features

    def visual_keys(self) -> list[str]:
        """Every `observation.images.*` key stored as video or image."""
        return [
            k
            for k, f in self.features.items()
            if k.startswith(keys.OBS_IMAGES + ".") and f["dtype"] in ("video", "image")
        ]

    def mask_image_keys(self, named: list[str] | tuple[str, ...] = ()) -> set[str]:
        """The image keys that hold masks, not camera frames: those `named` (segment.mask_keys' values, or the ones
        a segment output recorded) and any `observation.images.*_mask` key (the naming rule). Never a camera."""
        return {k for k in self.visual_keys() if k.endswith("_mask")} | set(named)

    def image_shape(self, key: str) -> tuple[int, int]:
        """(H, W) of an image/video key, from the feature's declared shape and names."""
        feature = self.features[key]
        shape = tuple(feature["shape"])
        names = feature.get("names") or []
        if len(shape) == 3 and list(names)[:1] in (["channels"], ["channel"]):
            return int(shape[1]), int(shape[2])
        return int(shape[0]), int(shape[1])

    def require(self, key: str, why: str, error: type[PipelineError] = ConfigError) -> None:
        """`error` where the dataset has no `key`: ConfigError (the default) where a setting asks for the key (e.g.
        `segment.temporal=labels`), DatasetError where every use needs it (the training set's action)."""
        if not self.has(key):
            raise error(
                f"{self.setting}={self.root} has no key '{key}', needed by {why}; "
                f"it has: {', '.join(sorted(self.features))}"
            )

    # ------------------------------------------------------------------ one episode
    def episode_range(self, episode: int) -> tuple[int, int]:
        row = self.dataset.meta.episodes[episode]
        return int(row["dataset_from_index"]), int(row["dataset_to_index"])

    def episode_instruction(self, episode: int) -> str:
        if episode in self.sidecar:
            return str(self.sidecar[episode]["instruction"])
        tasks = self.dataset.meta.episodes[episode]["tasks"]
        return str(tasks[0]) if len(tasks) else ""

    def columns(self, episode: int, names: list[str]) -> dict[str, np.ndarray]:
        """Tabular columns of one episode: name -> (T, ...) array."""
        names = [n for n in names if self.has(n)]
        if not names:
            return {}
        start, stop = self.episode_range(episode)
        table = self.dataset.hf_dataset.select_columns(names).with_format("numpy")
        rows = table[start:stop]
        return {n: np.asarray(rows[n]) for n in names}

    def all_columns(self, names: list[str]) -> dict[str, np.ndarray]:
        """Tabular columns of every row at once: name -> (N, ...) array (slice with `episode_range`). One read
        instead of one per episode, which costs a copy of the table's index each time."""
        names = [n for n in names if self.has(n)]
        if not names:
            return {}
        rows = self.dataset.hf_dataset.select_columns(names).with_format("numpy")[:]
        return {n: np.asarray(rows[n]) for n in names}

    def frames(self, episode: int, key: str) -> np.ndarray:
        """(T, H, W, C) uint8 frames of an image or video key."""
        feature = self.features[key]
        start, stop = self.episode_range(episode)
        if feature["dtype"] == "video":
            from lerobot.datasets.video_utils import decode_video_frames

            meta = self.dataset.meta
            timestamps = np.asarray(
                self.dataset.hf_dataset.select_columns(["timestamp"]).with_format("numpy")[start:stop]["timestamp"],
                dtype=np.float64,
            )
            offset = float(meta.episodes[episode][f"videos/{key}/from_timestamp"])
            path = self.root / meta.get_video_file_path(episode, key)
            frames = decode_video_frames(
                path, (offset + timestamps).tolist(), self.dataset.tolerance_s, backend="pyav", return_uint8=True
            )
            return np.ascontiguousarray(frames.numpy().transpose(0, 2, 3, 1))
        rows = self.dataset.hf_dataset.select_columns([key])[start:stop][key]
        images = [np.asarray(img) for img in rows]
        out = np.stack(images) if images else np.zeros((0, 1, 1, 3), np.uint8)
        if out.ndim == 3:
            out = out[..., None]
        if out.dtype != np.uint8:  # float images in [0, 1]
            out = np.clip(np.round(out * 255.0 if out.max() <= 1.0 else out), 0, 255).astype(np.uint8)
        if out.shape[-1] not in (1, 3, 4) and out.shape[1] in (1, 3, 4):  # channel-first storage
            out = out.transpose(0, 2, 3, 1)
        return out

    def frames_of_episodes(self, key: str, episodes: list[int]) -> Iterator[tuple[int, np.ndarray]]:
        """(episode, (T, H, W, C) uint8 frames) for each of `episodes`, in that order; for many episodes at once.

        Video keys: every video file is decoded once, front to back, and each episode's frames are picked from it by
        timestamp. `frames()` per episode seeks to a keyframe and re-reads the timestamp column each time: on 400
        episodes that took minutes where this takes seconds."""
        if self.features[key]["dtype"] != "video":
            for ep in episodes:
                yield ep, self.frames(ep, key)
            return
        import av

        meta = self.dataset.meta
        timestamps = np.asarray(
            self.dataset.hf_dataset.select_columns(["timestamp"]).with_format("numpy")[:]["timestamp"], np.float64
        ).reshape(-1)
        by_file: dict[Path, list[int]] = {}
        for ep in episodes:
            by_file.setdefault(self.root / meta.get_video_file_path(ep, key), []).append(ep)
        decoded: dict[int, np.ndarray] = {}
        for path, file_episodes in by_file.items():
            with av.open(str(path)) as container:
                stream = container.streams.video[0]
                pts, images = [], []
                for frame in container.decode(stream):
                    if frame.pts is None:
                        continue
                    pts.append(float(frame.pts * stream.time_base))
                    images.append(frame.to_ndarray(format="rgb24"))
            pts_arr = np.asarray(pts)
            for ep in file_episodes:
                start, stop = self.episode_range(ep)
                wanted = float(meta.episodes[ep][f"videos/{key}/from_timestamp"]) + timestamps[start:stop]
                index = np.clip(np.searchsorted(pts_arr, wanted - 1e-6), 0, len(pts_arr) - 1)
                # The nearer of the two neighbours, and no further off than lerobot's own tolerance.
                before = np.clip(index - 1, 0, len(pts_arr) - 1)
                index = np.where(np.abs(pts_arr[before] - wanted) < np.abs(pts_arr[index] - wanted), before, index)
                off = np.abs(pts_arr[index] - wanted)
                worst = float(off.max()) if len(index) else 0.0
                if worst > self.dataset.tolerance_s:
                    raise DatasetError(
                        f"{path}: episode {ep}, frame {int(off.argmax())}: the video frame of '{key}' is {worst:.3f} s "
                        f"from its timestamp (tolerance {self.dataset.tolerance_s} s); the video does not match the "
                        "dataset's timestamps"
                    )
                decoded[ep] = np.stack([images[i] for i in index]) if len(index) else np.zeros((0, 1, 1, 3), np.uint8)
        for ep in episodes:
            yield ep, decoded.pop(ep)


def _check_video_files(root: Path, where: str) -> None:
    """Every video file the episodes index names must be on disk: lerobot, missing one, goes to the Hub for it and
    reports a network error ("offline mode is enabled") that names neither the file nor the camera."""
    import pyarrow.parquet as pq

    info = json.loads((root / "meta" / "info.json").read_text())
    template = info.get("video_path")
    video_keys = [k for k, f in info.get("features", {}).items() if f.get("dtype") == "video"]
    if not template or not video_keys:
        return
    for part in sorted((root / "meta" / "episodes").rglob("*.parquet")):
        columns = [f"videos/{k}/{n}" for k in video_keys for n in ("chunk_index", "file_index")]
        try:
            table = pq.read_table(part, columns=columns + ["episode_index"])
        except (OSError, KeyError, ValueError):
            return  # an index lerobot reads differently: its own checks report it
        rows = table.to_pydict()
        for key in video_keys:
            files = set(zip(rows[f"videos/{key}/chunk_index"], rows[f"videos/{key}/file_index"], strict=True))
            for chunk, file in sorted(files):
                path = root / template.format(video_key=key, chunk_index=chunk, file_index=file)
                if not path.is_file():
                    episodes = [
                        e
                        for e, c, f in zip(
                            rows["episode_index"], rows[f"videos/{key}/chunk_index"], rows[f"videos/{key}/file_index"],
                            strict=True,
                        )
                        if (c, f) == (chunk, file)
                    ]
                    raise DatasetError(
                        f"{where}: the video file {path} of camera '{key}' is missing (episodes "
                        f"{_ranges(episodes)} are stored in it); restore it or record the dataset again"
                    )


def _ranges(values: list[int]) -> str:
    values = sorted(set(values))
    return f"{values[0]}-{values[-1]}" if len(values) > 1 else str(values[0])


def _one_line(err: BaseException) -> str:
    """`Type: first line of the message`: errors are reported as one line."""
    text = str(err).strip().splitlines()
    return f"{type(err).__name__}: {text[0]}" if text else type(err).__name__


def camera_name(image_key: str) -> str:
    """`observation.images.top` -> `top`."""
    return image_key[len(keys.OBS_IMAGES) + 1 :]


def default_mask_key(camera: str) -> str:
    return f"{keys.image_key(camera)}_mask"


def object_names_from_ids(ids: list[int]) -> list[dict[str, Any]]:
    """Object metadata for external data without names: "object 1", ..."""
    return [{"instance_id": int(i), "name": f"object {int(i)}"} for i in sorted(set(ids)) if int(i) > 0]


_ID = re.compile(r"^object (\d+)$")


def is_unnamed(obj: dict[str, Any]) -> bool:
    return bool(_ID.match(str(obj.get("name", ""))))

"""A PNG grid of full / masked / crop views of sampled frames, with their instruction and caption."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from data.collect.contact_sheet import label_tile


def save_triplet_preview(episodes, cameras: list[str], path: Path, frames_per_episode: int = 3, scale: int = 2):
    """episodes: `EpisodeViews`; one row per sampled frame: for each camera full | masked | crop."""
    from data.keys import VIEWS, view_key

    rows = []
    for ep in episodes:
        length = len(ep.tasks)
        for t in np.linspace(0, length - 1, num=min(frames_per_episode, length)).round().astype(int):
            tiles = []
            for cam in cameras:
                for view in VIEWS:
                    image = ep.images[view_key(cam, view)][t]
                    big = cv2.resize(image, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
                    tiles.append(label_tile(big, f"{cam} {view}"))
            row = np.concatenate(tiles, axis=1)
            text = np.full((30, row.shape[1], 3), 0, dtype=np.uint8)
            cv2.putText(
                text,
                f"ep {ep.source_episode} t={t}  task: {ep.tasks[t]}",
                (4, 12),
                cv2.FONT_HERSHEY_SIMPLEX,
                0.4,
                (255, 255, 255),
                1,
                cv2.LINE_AA,
            )
            cv2.putText(
                text,
                f"caption: {ep.captions[t]}",
                (4, 26),
                cv2.FONT_HERSHEY_SIMPLEX,
                0.4,
                (200, 230, 255),
                1,
                cv2.LINE_AA,
            )
            rows.append(np.concatenate([text, row], axis=0))
    sheet = np.concatenate(rows, axis=0)
    path = Path(path)
    if not cv2.imwrite(str(path), cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR)):
        raise OSError(f"could not write the preview to {path}")
    return path

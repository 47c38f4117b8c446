"""Evaluation's pictures: the episode videos (MP4, instruction overlaid) and the naive-vs-align trajectory plot."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from evaluation.metrics import smoothness

if TYPE_CHECKING:
    from evaluation.episode import EpisodeResult

# Preferred first: H.264 plays everywhere; MPEG-4 part 2 is the fallback every ffmpeg build can encode.
VIDEO_CODECS = ("libx264", "mpeg4")
VIDEO_SCALE = 3  # 128x96 renders are too small for readable text


def overlay_text(frame: np.ndarray, lines: list[str], ok: bool) -> np.ndarray:
    import cv2

    h, w = frame.shape[:2]
    big = cv2.resize(frame, (w * VIDEO_SCALE, h * VIDEO_SCALE), interpolation=cv2.INTER_NEAREST)
    # yuv420p needs even sides.
    big = big[: big.shape[0] // 2 * 2, : big.shape[1] // 2 * 2].copy()
    for i, text in enumerate(lines):
        y = 16 + 16 * i
        cv2.putText(big, text, (5, y), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (0, 0, 0), 3, cv2.LINE_AA)
        colour = (90, 255, 90) if ok and i == 0 else (255, 255, 255)
        cv2.putText(big, text, (5, y), cv2.FONT_HERSHEY_SIMPLEX, 0.42, colour, 1, cv2.LINE_AA)
    return big


def video_codec() -> str:
    """The first of VIDEO_CODECS this PyAV build can encode."""
    import av

    for name in VIDEO_CODECS:
        try:
            av.codec.Codec(name, "w")
            return name
        except Exception:  # PyAV raises UnknownCodecError (or ValueError in older versions)
            continue
    raise RuntimeError(f"PyAV can encode none of {VIDEO_CODECS}")


def write_video(frames: list[np.ndarray], path: Path, fps: float) -> str:
    """Encode (H, W, 3) uint8 frames (even H, W) as MP4; returns the codec used."""
    import av

    codec = video_codec()
    path.parent.mkdir(parents=True, exist_ok=True)
    h, w = frames[0].shape[:2]
    with av.open(str(path), "w") as container:
        stream = container.add_stream(codec, rate=max(1, round(fps)))
        stream.width, stream.height, stream.pix_fmt = w, h, "yuv420p"
        for frame in frames:
            for packet in stream.encode(av.VideoFrame.from_ndarray(np.ascontiguousarray(frame), format="rgb24")):
                container.mux(packet)
        for packet in stream.encode():
            container.mux(packet)
    return codec


def plot_trajectories(runs: dict[str, EpisodeResult], path: Path) -> Path:
    """x, y, z of the measured end effector (solid) and of the commanded target (thin) per execution mode over
    control steps; markers where a new chunk starts."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    colours = {"naive": "tab:red", "align": "tab:blue"}
    for mode, run in runs.items():
        t = np.arange(run.steps + 1)
        starts = np.flatnonzero(run.replanned)
        jump = smoothness(run)["boundary_jump"]["boundary"]["mean"]
        label = f"{mode} (mean boundary jump {jump * 100:.2f} cm)" if jump is not None else mode
        for d, ax in enumerate(axes):
            ax.plot(t, run.ee[:, d], "-", color=colours[mode], label=f"{label}: measured" if d == 0 else None)
            ax.plot(
                t[1:],
                run.actions[:, d],
                "--",
                lw=0.8,
                color=colours[mode],
                label=f"{mode}: commanded target" if d == 0 else None,
            )
            ax.plot(
                starts + 1,
                run.actions[starts, d],
                "o" if mode == "naive" else "^",
                color=colours[mode],
                ms=5,
                label=f"{mode}: chunk boundary" if d == 0 else None,
            )
    for d, ax in enumerate(axes):
        ax.set_ylabel(f"{'xyz'[d]} (m)")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("control step")
    first = next(iter(runs.values()))
    axes[0].set_title(f"end effector across chunk boundaries: preset '{first.preset}', env seed {first.seed}")
    axes[0].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path

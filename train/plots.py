"""Loss-curve PNGs from a fit's metrics.jsonl."""

from __future__ import annotations

import json
from pathlib import Path


def read_metrics(path: Path) -> list[dict]:
    """Records by step; a resumed run re-logs steps after its checkpoint, and the later record wins."""
    by_step: dict[int, dict] = {}
    if Path(path).is_file():
        for line in Path(path).read_text().splitlines():
            if line.strip():
                record = json.loads(line)
                by_step.setdefault(record["step"], {}).update(record)
    return [by_step[s] for s in sorted(by_step)]


def plot_loss_curves(metrics: Path, out: Path) -> Path | None:
    """Total loss (train and validation) and each loss term on its own panel, log scale."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    records = read_metrics(metrics)
    if not records:
        return None
    terms = sorted(
        {k for r in records for k in r if not k.startswith("val/")}
        - {"step", "lr", "grad_norm", "samples_per_s", "data_wait"}
    )
    fig, axes = plt.subplots(1, len(terms), figsize=(4 * len(terms), 3.2), squeeze=False)
    for ax, term in zip(axes[0], terms, strict=True):
        for prefix, style in (("", "-"), ("val/", "o-")):
            points = [(r["step"], r[prefix + term]) for r in records if prefix + term in r]
            if points:
                xs, ys = zip(*points, strict=True)
                ax.plot(xs, ys, style, label="validation" if prefix else "train", markersize=3)
        ax.set_title(term)
        ax.set_xlabel("step")
        values = [r[term] for r in records if term in r]
        # Log scale only where a term spans orders of magnitude (losses), not for λ or accuracies.
        if values and min(values) > 0 and max(values) / min(values) > 10:
            ax.set_yscale("log")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return Path(out)

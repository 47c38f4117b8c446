"""The training / validation split of a dataset: whole episodes, augmented copies beside their original."""

from __future__ import annotations

import numpy as np

from data.segment.source import SourceDataset
from data.training.config import check_val_fraction

AUGMENTED = "augmented"  # per-frame flag written by stage=triplets (data.triplets.build.AUGMENTED)


def split_episodes(
    n_episodes: int, val_fraction: float, seed: int, groups: list[int] | None = None
) -> tuple[list[int], list[int]]:
    """Episode-level split -> (train, val), each sorted; deterministic in (n_episodes, val_fraction, seed).

    round(val_fraction * n) episodes go to validation, but at least 1 when val_fraction > 0 and at least
    1 always stays in training; so val is empty only for n_episodes == 1 or val_fraction == 0.
    `groups[e]` (optional) keeps episodes of one group on the same side: augmented copies of an episode
    (same actions, new backgrounds) would otherwise leak its labels into validation. Counts are then in
    groups.
    """
    if n_episodes < 1:
        raise ValueError(f"n_episodes={n_episodes}: need at least 1 episode")
    check_val_fraction(val_fraction)
    groups = list(range(n_episodes)) if groups is None else [int(g) for g in groups]
    if len(groups) != n_episodes:
        raise ValueError(f"groups has {len(groups)} entries for {n_episodes} episodes")
    names = sorted(set(groups))
    n_val = min(max(round(val_fraction * len(names)), 1 if val_fraction > 0 else 0), len(names) - 1)
    order = np.random.default_rng(seed).permutation(len(names))
    val_groups = {names[i] for i in order[:n_val]}
    train = [e for e in range(n_episodes) if groups[e] not in val_groups]
    val = [e for e in range(n_episodes) if groups[e] in val_groups]
    return train, val


def episode_groups(source: SourceDataset) -> list[int]:
    """Group id per episode: an augmented episode (triplets' `augmented` flag) joins the original before it."""
    n = source.num_episodes
    if not source.has(AUGMENTED):
        return list(range(n))
    table = source.dataset.hf_dataset.select_columns([AUGMENTED]).with_format("numpy")
    groups, current = [], 0
    for ep in range(n):
        start, _ = source.episode_range(ep)
        if not int(np.asarray(table[start][AUGMENTED]).reshape(-1)[0]):
            current = ep
        groups.append(current)
    return groups

"""The training loop's sample order: an endless, resumable, per-rank stream of epochs (a resumed fit draws the
samples the uninterrupted one would have)."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
from torch.utils.data import Dataset, Sampler

from data.errors import ConfigError
from data.training.dataset import ChunkDataset


class ResumableSampler(Sampler[int]):
    """Endless stream of indices `epoch * n + i`: per epoch a permutation fixed by (seed, epoch), this
    rank's share `perm[rank::world]` (cut to equal length), starting at sample `start` of the stream."""

    def __init__(self, n: int, seed: int, rank: int = 0, world: int = 1, start: int = 0):
        if n < world:
            raise ConfigError(f"{n} training samples cannot be split over {world} processes")
        self.n, self.seed, self.rank, self.world, self.start = n, seed, rank, world, start
        self.per_rank = n // world

    def __iter__(self) -> Iterator[int]:
        epoch, offset = divmod(self.start, self.per_rank)
        while True:
            perm = np.random.default_rng([self.seed, epoch]).permutation(self.n)[self.rank :: self.world]
            for i in perm[offset : self.per_rank]:
                yield epoch * self.n + int(i)
            epoch, offset = epoch + 1, 0

    def __len__(self) -> int:  # endless; DataLoader only needs a number
        return 2**62


class EpochIndexed(Dataset):
    """Maps a sampler index `epoch * n + i` to sample i drawn with that epoch's view choice."""

    def __init__(self, dataset: ChunkDataset):
        self.dataset = dataset

    def __len__(self) -> int:
        return len(self.dataset)

    def __getitem__(self, index: int) -> dict:
        epoch, i = divmod(index, len(self.dataset))
        self.dataset.set_epoch(epoch)
        return self.dataset[i]

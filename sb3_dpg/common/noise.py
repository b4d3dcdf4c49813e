"""The behaviour policy's Gaussian noise, drawn from its generator in blocks."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np


class BlockNormalNoise:
    """
    Standard normal values from one generator, drawn a block at a time and handed out a step at a time.

    numpy's ``Generator`` fills an array value by value, so the ``k``-th value handed out is the
    ``k``-th value that drawing one step at a time would have produced: seeded runs do not depend
    on the block size, and one call per block replaces one call per environment step. The unused
    rest of a block is kept (and saved with the model), so the stream continues across trials.

    :param seed: seed (or ``SeedSequence``) of the generator
    :param block_size: values drawn per call of the generator
    """

    #: Rows scaled at a time: a trial uses tens of them.
    window_rows = 64

    def __init__(self, seed: int | np.random.SeedSequence | None = None, block_size: int = 512) -> None:
        if block_size < 1:
            raise ValueError(f"block_size must be >= 1, got {block_size}")
        self.generator = np.random.default_rng(seed)
        self.block_size = int(block_size)
        self._values = np.zeros(0)
        self._position = 0

    def rows(self, shape: tuple[int, ...], scale: float) -> Iterator[np.ndarray]:
        """
        :param shape: the shape of one step's noise, ``(n_envs, action_dim)``
        :param scale: the standard deviation ``σ``
        :return: an endless iterator of ``σ·z`` with ``z`` standard normal of that shape; a value
            counts as used once its row has been yielded
        """
        size = math.prod(shape)
        while True:
            available = (len(self._values) - self._position) // size
            if available == 0:
                fresh = self.generator.standard_normal(max(self.block_size, size))
                self._values = np.concatenate([self._values[self._position :], fresh])
                self._position = 0
                available = len(self._values) // size
            available = min(available, self.window_rows)
            start = self._position
            scaled = scale * self._values[start : start + available * size].reshape(available, *shape)
            for index, row in enumerate(scaled, start=1):
                self._position = start + index * size
                yield row

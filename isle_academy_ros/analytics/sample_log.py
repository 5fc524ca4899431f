"""Stamped samples kept for a run's final, compactly.

The final is recomputed from every sample of the run (so it equals what ``score`` gets
from the bag); at 250 Hz per arm a sample kept as a tuple of an int and a small numpy
array costs ~250 bytes, ~8 MB a minute for two arms. :class:`SampleLog` keeps the stamps
(int64 ns) and values (float64) in fixed-size numpy chunks instead: 8 bytes a number.
"""
from __future__ import annotations

import numpy as np

__all__ = ['SampleLog']


class SampleLog:
    """Rows of ``width`` floats, each with an int64 stamp (ns), appended one at a time."""

    CHUNK_ROWS = 4096

    def __init__(self, width: int) -> None:
        self.width = width
        self._full: list[tuple[np.ndarray, np.ndarray]] = []
        self._stamps = np.empty(self.CHUNK_ROWS, dtype=np.int64)
        self._rows = np.empty((self.CHUNK_ROWS, width), dtype=float)
        self._used = 0

    def __len__(self) -> int:
        return len(self._full) * self.CHUNK_ROWS + self._used

    def append(self, stamp_ns: int, values) -> None:
        if self._used == self.CHUNK_ROWS:
            self._full.append((self._stamps, self._rows))
            self._stamps = np.empty(self.CHUNK_ROWS, dtype=np.int64)
            self._rows = np.empty((self.CHUNK_ROWS, self.width), dtype=float)
            self._used = 0
        self._stamps[self._used] = stamp_ns
        self._rows[self._used] = values
        self._used += 1

    def ordered(self) -> tuple[np.ndarray, np.ndarray]:
        """All stamps and rows, in stamp order (samples with equal stamps in the order they
        came)."""
        stamps = np.concatenate([s for s, _ in self._full] + [self._stamps[:self._used]])
        rows = np.concatenate([r for _, r in self._full] + [self._rows[:self._used]])
        order = np.argsort(stamps, kind='stable')
        return stamps[order], rows[order]

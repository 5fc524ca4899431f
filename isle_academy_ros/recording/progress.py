"""Progress of long work over a bag, as one self-overwriting line on a text stream."""
from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ['Progress']


class Progress:
    """``Progress(label, total)``; :meth:`update` with the amount done (same unit as
    ``total``, e.g. ns of bag time) redraws at most every ``period_s``; :meth:`done`
    ends the line. ``stream=None`` makes it silent."""

    def __init__(self, label: str, total: float, stream: TextIO | None = sys.stderr,
                 period_s: float = 0.2) -> None:
        self.label = label
        self.total = max(float(total), 1e-12)
        self.stream = stream
        self.period_s = period_s
        self._last_s = 0.0
        self.fraction = 0.0

    def update(self, done: float) -> None:
        self.fraction = min(1.0, max(0.0, float(done) / self.total))
        now = time.monotonic()
        if self.stream is not None and now - self._last_s >= self.period_s:
            self._last_s = now
            self.stream.write(f'\r{self.label}: {100 * self.fraction:5.1f} %')
            self.stream.flush()

    def done(self, note: str = '') -> None:
        self.fraction = 1.0
        if self.stream is not None:
            self.stream.write(f'\r{self.label}: 100.0 %{"  " + note if note else ""}\n')
            self.stream.flush()

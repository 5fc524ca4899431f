"""Rate limits on browser input, throttles on display streams, and the one driver.

Times are seconds on a monotonic clock passed in by the caller.
"""
from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ['TokenBucket', 'Throttle', 'DriverSeat', 'LatestSlots']


@dataclass
class TokenBucket:
    """At most ``rate_hz`` messages per second sustained, ``burst`` at once."""
    rate_hz: float
    burst: int
    _tokens: float = field(default=-1.0, repr=False)
    _last_s: float | None = field(default=None, repr=False)

    def allow(self, now_s: float) -> bool:
        if self._last_s is None:
            self._tokens = float(self.burst)
        else:
            self._tokens = min(float(self.burst),
                               self._tokens + (now_s - self._last_s) * self.rate_hz)
        self._last_s = now_s
        if self._tokens >= 1.0:
            self._tokens -= 1.0
            return True
        return False


@dataclass
class Throttle:
    """Passes a message when at least 1 / ``max_rate_hz`` has gone by since the last one
    passed (``max_rate_hz`` 0: every message)."""
    max_rate_hz: float
    _next_s: float = field(default=float('-inf'), repr=False)

    def allow(self, now_s: float) -> bool:
        if self.max_rate_hz <= 0:
            return True
        if now_s < self._next_s:
            return False
        period = 1.0 / self.max_rate_hz
        # Keep the phase (no drift below the rate) but never bank more than one period.
        self._next_s = max(self._next_s + period, now_s + 0.5 * period)
        return True


@dataclass
class DriverSeat:
    """One browser drives, the others watch. The first client to send input takes the
    seat; it is free again when that client leaves or sends nothing for ``idle_s``."""
    idle_s: float = 2.0
    driver: int | None = None
    _last_s: float = 0.0

    def claim(self, client_id: int, now_s: float) -> bool:
        if self.driver is not None and self.driver != client_id and \
                now_s - self._last_s > self.idle_s:
            self.driver = None
        if self.driver is None:
            self.driver = client_id
        if self.driver == client_id:
            self._last_s = now_s
            return True
        return False

    def leave(self, client_id: int) -> None:
        if self.driver == client_id:
            self.driver = None


@dataclass
class LatestSlots:
    """Latest wins per key: an item offered less than ``min_interval_s`` after the last
    one passed waits in its key's slot (replacing what waited there) until ``due``. A
    browser's stream that stalled and then arrives as a burst goes on as one message, as
    a device streaming at a steady rate would have sent it."""
    min_interval_s: float
    _last_s: dict = field(default_factory=dict, repr=False)
    _waiting: dict = field(default_factory=dict, repr=False)

    def offer(self, key, item, now_s: float):
        """``item`` when it may go now, else None (it waits)."""
        if now_s - self._last_s.get(key, float('-inf')) >= self.min_interval_s:
            self._last_s[key] = now_s
            self._waiting.pop(key, None)
            return item
        self._waiting[key] = item
        return None

    def due(self, now_s: float) -> list:
        """The waiting items whose interval has passed (they leave their slots)."""
        ready = [k for k in self._waiting
                 if now_s - self._last_s.get(k, float('-inf')) >= self.min_interval_s]
        for key in ready:
            self._last_s[key] = now_s
        return [self._waiting.pop(k) for k in ready]

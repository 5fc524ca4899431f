"""The portal's defences as plain functions: CSRF tokens bound to the signed session
cookie, a sliding-window rate limit for login attempts, and file names that cannot leave
a bag folder."""
from __future__ import annotations

import hmac
import secrets
import threading
import time
from collections import deque
from pathlib import Path

__all__ = ['new_csrf_token', 'csrf_matches', 'RateLimiter', 'safe_file_in', 'UnsafePath']


def new_csrf_token() -> str:
    return secrets.token_urlsafe(32)


def csrf_matches(expected: str | None, given: str | None) -> bool:
    """True only for a non-empty token equal to the session's (constant time)."""
    return bool(expected) and bool(given) and hmac.compare_digest(str(expected), str(given))


class RateLimiter:
    """At most ``limit`` events per key within ``window_s`` seconds (a sliding window);
    ``clock`` is injectable for tests."""

    def __init__(self, limit: int, window_s: float, clock=time.monotonic) -> None:
        self.limit, self.window_s, self.clock = limit, window_s, clock
        self._events: dict[str, deque] = {}
        self._lock = threading.Lock()

    def allow(self, key: str) -> tuple[bool, int]:
        """Count one event for ``key``: (allowed, seconds until the next is allowed)."""
        now = self.clock()
        with self._lock:
            events = self._events.setdefault(key, deque())
            while events and events[0] <= now - self.window_s:
                events.popleft()
            if len(events) >= self.limit:
                return False, max(1, int(events[0] + self.window_s - now + 0.999))
            events.append(now)
            if len(self._events) > 10_000:        # forget idle keys
                for stale in [k for k, v in self._events.items() if not v]:
                    del self._events[stale]
            return True, 0


class UnsafePath(ValueError):
    """A requested file name that is not a plain name inside the folder."""


def safe_file_in(folder: str | Path, name: str) -> Path:
    """The file ``name`` directly inside ``folder``; UnsafePath for an empty or absolute
    name, one with a separator or ``..``, a hidden one, or one that resolves (through a
    link) outside the folder."""
    if (not name or name.startswith(('/', '\\')) or '/' in name or '\\' in name
            or name in ('.', '..') or name.startswith('.') or '\0' in name
            or Path(name).is_absolute()):
        raise UnsafePath(f'{name!r} is not a plain file name')
    root = Path(folder).resolve()
    target = (root / name).resolve()
    if target.parent != root:
        raise UnsafePath(f'{name!r} leads outside the bag folder')
    return target

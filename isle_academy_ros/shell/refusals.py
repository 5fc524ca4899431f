"""Warnings for refused input: each names its topic, at most one a second per topic.

A flood of bad messages on one topic must neither fill the log nor hide a bad message on
another: rclpy's ``throttle_duration_sec`` throttles per call site, so one site that
serves several topics would report only one of them. Here each topic has its own second,
and the next warning says how many were refused silently in between.
"""
from __future__ import annotations

import time
from collections.abc import Callable

__all__ = ['RefusalLog', 'refusal_log']


class RefusalLog:
    """``refused(topic, why)`` logs ``<topic> ignored: <why>`` through ``warn``, at most
    once every ``period_s`` per topic."""

    def __init__(self, warn: Callable[[str], None], period_s: float = 1.0,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self._warn, self._period_s, self._clock = warn, period_s, clock
        self._last: dict[str, float] = {}
        self._silent: dict[str, int] = {}

    def refused(self, topic: str, why: str) -> None:
        """A message on ``topic`` was refused because ``why``."""
        self.warn(topic, f'{topic} ignored: {why}')

    def warn(self, key: str, text: str) -> None:
        """``text``, unless a warning of ``key`` went out less than ``period_s`` ago."""
        now = self._clock()
        last = self._last.get(key)
        if last is not None and now - last < self._period_s:
            self._silent[key] = self._silent.get(key, 0) + 1
            return
        self._last[key] = now
        silent = self._silent.pop(key, 0)
        more = f' ({silent} more refused in the last {now - last:.1f} s)' if silent else ''
        self._warn(f'{text}{more}')


def refusal_log(node) -> RefusalLog:
    """The node's :class:`RefusalLog` (made on first use), warning on its logger."""
    log = getattr(node, '_isle_refusals', None)
    if log is None:
        logger = node.get_logger()
        log = RefusalLog(lambda text: logger.warning(text))
        node._isle_refusals = log
    return log

"""The replay loop without ROS: bag time → monotonic deadlines, waiting, publishing.

Each message is due at ``start + (log_time - first - offset) / rate`` on a monotonic clock
(int nanoseconds). Deadlines are absolute, so a late publish does not delay the ones after
it (no drift accumulates). The clock, the waiting and the publishing are injected, so the
loop is tested with a fake clock.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass

from isle_academy_ros.recording.bag_reader import BagMessage

__all__ = ['ReplayTimeline', 'ReplayResult', 'run_replay', 'validate_rate']


def validate_rate(rate: float) -> float:
    """``rate`` as a float if it is finite and > 0, else ValueError."""
    rate = float(rate)
    if not math.isfinite(rate) or rate <= 0.0:
        raise ValueError(f'rate must be a finite number > 0, got {rate}')
    return rate


@dataclass(frozen=True)
class ReplayTimeline:
    """Maps bag log time (ns) to monotonic time (ns) for one pass through the bag:
    bag time ``origin_ns`` plays at monotonic ``start_ns``, then ``rate`` × real time."""
    origin_ns: int
    start_ns: int
    rate: float = 1.0

    def deadline_ns(self, log_time_ns: int) -> int:
        return self.start_ns + round((log_time_ns - self.origin_ns) / self.rate)

    def bag_time_ns(self, monotonic_ns: int) -> int:
        return self.origin_ns + round((monotonic_ns - self.start_ns) * self.rate)


@dataclass(frozen=True)
class ReplayResult:
    """How a replay ended: messages published, passes begun, stopped from outside."""
    published: int
    passes: int
    stopped: bool


def run_replay(messages: Callable[[], Iterable[BagMessage]],
               publish: Callable[[BagMessage], None], *,
               now_ns: Callable[[], int], wait_until: Callable[[int], bool],
               rate: float = 1.0, start_offset_ns: int = 0, loop: bool = False,
               on_clock: Callable[[int], None] | None = None,
               clock_period_ns: int = 10_000_000) -> ReplayResult:
    """Play ``messages()`` (log-time ordered) through ``publish`` on schedule.

    ``wait_until(deadline_ns)`` blocks until the monotonic deadline and returns False to
    stop the replay. Messages earlier than ``start_offset_ns`` after the first one are
    skipped. With ``loop`` the bag starts over after its last message. ``on_clock`` gets
    the bag time (ns) before each message and every ``clock_period_ns`` of waiting.
    """
    rate = validate_rate(rate)
    if start_offset_ns < 0:
        raise ValueError(f'start offset must be >= 0, got {start_offset_ns} ns')
    published = passes = 0
    while True:
        passes += 1
        timeline = None
        sent_this_pass = 0
        for message in messages():
            if timeline is None:
                timeline = ReplayTimeline(message.log_time_ns + start_offset_ns, now_ns(), rate)
            if message.log_time_ns < timeline.origin_ns:
                continue
            deadline = timeline.deadline_ns(message.log_time_ns)
            if not _wait(deadline, timeline, now_ns, wait_until, on_clock, clock_period_ns):
                return ReplayResult(published, passes, True)
            if on_clock is not None:
                on_clock(message.log_time_ns)
            publish(message)
            published += 1
            sent_this_pass += 1
        if not loop or sent_this_pass == 0:
            return ReplayResult(published, passes, False)


def _wait(deadline: int, timeline: ReplayTimeline, now_ns, wait_until, on_clock,
          clock_period_ns: int) -> bool:
    """Wait for ``deadline``, ticking the clock on the way; False if told to stop."""
    if on_clock is None:
        return wait_until(deadline)
    while (now := now_ns()) < deadline:
        step = min(deadline, now + clock_period_ns)
        if not wait_until(step):
            return False
        if step < deadline:
            on_clock(timeline.bag_time_ns(now_ns()))
    return wait_until(deadline)

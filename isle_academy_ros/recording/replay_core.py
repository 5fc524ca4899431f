"""The replay loop without ROS: bag time → monotonic deadlines, waiting, publishing.

Each message is due at ``start + (log_time - first - offset) / rate`` on a monotonic clock
(int nanoseconds). Deadlines are absolute, so a late publish does not delay the ones after
it (no drift accumulates). The clock, the waiting and the publishing are injected, so the
loop is tested with a fake clock.

:class:`PlaybackClock` is the monotonic clock of a replay that can be paused, resumed and
stepped one message at a time (the replay node's services); :func:`parse_remaps` reads
``/old:=/new`` topic remaps.
"""
from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass

from isle_academy_ros.recording.bag_reader import BagMessage

__all__ = ['ReplayTimeline', 'ReplayResult', 'PlaybackClock', 'run_replay', 'validate_rate',
           'parse_remaps']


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
               rate: float = 1.0, start_offset_ns: int = 0, duration_ns: int = 0,
               loop: bool = False,
               on_clock: Callable[[int], None] | None = None,
               clock_period_ns: int = 10_000_000) -> ReplayResult:
    """Play ``messages()`` (log-time ordered) through ``publish`` on schedule.

    ``wait_until(deadline_ns)`` blocks until the monotonic deadline and returns False to
    stop the replay. Messages earlier than ``start_offset_ns`` after the first one are
    skipped; with ``duration_ns`` > 0 only that much bag time after them is played. With
    ``loop`` the bag starts over after its last message. ``on_clock`` gets
    the bag time (ns) before each message and every ``clock_period_ns`` of waiting.
    """
    rate = validate_rate(rate)
    if start_offset_ns < 0:
        raise ValueError(f'start offset must be >= 0, got {start_offset_ns} ns')
    if duration_ns < 0:
        raise ValueError(f'duration must be >= 0, got {duration_ns} ns')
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
            if duration_ns and message.log_time_ns > timeline.origin_ns + duration_ns:
                break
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


def parse_remaps(rules: Iterable[str]) -> dict[str, str]:
    """``{"/old": "/new"}`` of rules ``"/old:=/new"`` (absolute names); ValueError naming
    the rule otherwise, or if one topic is remapped twice."""
    remaps: dict[str, str] = {}
    for rule in rules:
        old, sep, new = str(rule).partition(':=')
        old, new = old.strip(), new.strip()
        if not sep or not old.startswith('/') or not new.startswith('/') or ' ' in new:
            raise ValueError(f'remap {rule!r}: expected "/old_topic:=/new_topic"')
        if old in remaps:
            raise ValueError(f'remap {rule!r}: {old} is remapped twice')
        remaps[old] = new
    return remaps


def remapped(topics: Iterable[str], remaps: Mapping[str, str]) -> dict[str, str]:
    """``{recorded name: published name}``; ValueError if two topics would land on one."""
    result = {topic: remaps.get(topic, topic) for topic in topics}
    seen: dict[str, str] = {}
    for old, new in result.items():
        if new in seen:
            raise ValueError(f'remap: {seen[new]} and {old} would both be published on {new}')
        seen[new] = old
    return result


class PlaybackClock:
    """A monotonic clock (int ns) that stands still while paused.

    Replay deadlines are given in this clock. :meth:`wait_until` blocks until a deadline,
    for as long as the clock is paused, and returns False once :meth:`stop` was called.
    :meth:`step` while paused lets exactly one message through: the clock jumps to that
    message's deadline, and stays paused; the replay calls :meth:`published` after each
    message so the step is used up. Thread-safe (services call from another thread).
    """

    #: Below this much time to a deadline, waiting sleeps instead of waiting on the
    #: condition (ns): a pause or stop then takes effect up to this much later.
    SPIN_NS = 1_000_000

    def __init__(self, monotonic_ns: Callable[[], int] = time.monotonic_ns,
                 paused: bool = False) -> None:
        self._real = monotonic_ns
        self._cond = threading.Condition()
        self._offset = 0
        self._paused = False
        self._frozen = 0
        self._step = False
        self._stopped = False
        if paused:
            self.pause()

    @property
    def paused(self) -> bool:
        return self._paused

    def now_ns(self) -> int:
        with self._cond:
            return self._frozen if self._paused else self._real() - self._offset

    def pause(self) -> bool:
        """Stop the clock; False if it was paused already."""
        with self._cond:
            if self._paused:
                return False
            self._frozen = self._real() - self._offset
            self._paused = True
            self._cond.notify_all()
            return True

    def resume(self) -> bool:
        """Run the clock on from where it stopped; False if it was running."""
        with self._cond:
            if not self._paused:
                return False
            self._offset = self._real() - self._frozen
            self._paused = False
            self._step = False
            self._cond.notify_all()
            return True

    def step(self) -> bool:
        """While paused: release the next message; False (nothing done) if running."""
        with self._cond:
            if not self._paused:
                return False
            self._step = True
            self._cond.notify_all()
            return True

    def published(self) -> None:
        """A message went out: a pending step is used up."""
        with self._cond:
            self._step = False

    def stop(self) -> None:
        with self._cond:
            self._stopped = True
            self._cond.notify_all()

    def wait_until(self, deadline_ns: int) -> bool:
        """Block until this clock reaches ``deadline_ns``; False if stopped."""
        with self._cond:
            while not self._stopped:
                if self._paused:
                    if self._step:
                        self._frozen = max(self._frozen, deadline_ns)
                        return True
                    self._cond.wait()
                    continue
                remaining = deadline_ns - (self._real() - self._offset)
                if remaining <= 0:
                    return True
                if remaining > self.SPIN_NS:
                    self._cond.wait((remaining - self.SPIN_NS) / 1e9)
                else:  # the last millisecond: a plain sleep is more precise than a wait
                    self._cond.release()
                    try:
                        time.sleep(remaining / 1e9)
                    finally:
                        self._cond.acquire()
            return False

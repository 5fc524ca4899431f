"""A fixed-rate loop on a node's clock, in its own thread.

An rclpy timer at 1 kHz costs more in executor overhead than a control period's work,
so the loop runs on a thread of its own with absolute deadlines on the node's clock:
wall time, or simulated time under ``use_sim_time`` (then it wakes on each ``/clock``
jump and runs the periods the jump covered). Periods missed while the process was
descheduled are run back to back, so the control law keeps its own time (its per-period
step bounds stay true); more than ``max_catch_up`` overdue periods are dropped and
counted. ``body(now_ns, periods)`` runs the ``periods`` due at ``now_ns``.
"""
from __future__ import annotations

import collections
import threading
import time
from collections.abc import Callable

import numpy as np
from rclpy.clock import JumpThreshold
from rclpy.duration import Duration

from isle_academy_ros.shell.realtime import schedule_this_thread

__all__ = ['cycles_due', 'LoopTiming', 'FixedRateLoop']


def cycles_due(now_ns: int, next_ns: int, period_ns: int,
               max_catch_up: int) -> tuple[int, int, int]:
    """The periods due at ``now_ns`` when the next was due at ``next_ns``: (how many to
    run, when the one after them is due, how many are dropped). More than
    ``max_catch_up`` overdue periods (a starved process, a jump of simulated time) are
    dropped: one period runs and the schedule restarts from ``now_ns``."""
    if now_ns < next_ns:
        return 0, next_ns, 0
    due = (now_ns - next_ns) // period_ns + 1
    if due > max_catch_up:
        return 1, now_ns + period_ns, int(due - 1)
    return int(due), next_ns + due * period_ns, 0


class LoopTiming:
    """Statistics of a fixed-rate loop over a sliding window: periods run per second of
    the loop's clock, wake-ups per second, the wall time between wake-ups (jitter), the
    fraction of wall time spent working, and dropped periods."""

    def __init__(self, rate_hz: float, start_wall_s: float | None = None,
                 window: int = 2000) -> None:
        self.rate_hz = rate_hz
        self.gaps_s = collections.deque(maxlen=window)
        self.periods = self.wakeups = self.dropped = 0
        self.busy_s = 0.0
        self._last_wake = None
        self._since_wall = time.perf_counter() if start_wall_s is None else start_wall_s
        self._since_clock_ns = None

    def wake(self, wall_s: float, clock_ns: int) -> None:
        if self._last_wake is not None:
            self.gaps_s.append(wall_s - self._last_wake)
        self._last_wake = wall_s
        if self._since_clock_ns is None:
            self._since_clock_ns = clock_ns
        self.wakeups += 1

    def ran(self, periods: int, dropped: int, busy_s: float) -> None:
        self.periods += periods
        self.dropped += dropped
        self.busy_s += busy_s

    def report(self, wall_s: float, clock_ns: int) -> dict | None:
        """The statistics since the last report (None before two wake-ups); resets the
        counters (the jitter window slides)."""
        wall = wall_s - self._since_wall
        clock = 0.0 if self._since_clock_ns is None else (clock_ns - self._since_clock_ns) / 1e9
        if not self.gaps_s or wall <= 0 or clock <= 0:
            return None
        gaps = np.asarray(self.gaps_s) * 1e3
        stats = {'rate_hz': self.periods / clock, 'target_rate_hz': self.rate_hz,
                 'wakeups_per_s': self.wakeups / wall,
                 'wakeup_gap_p50_ms': float(np.percentile(gaps, 50)),
                 'wakeup_gap_p99_ms': float(np.percentile(gaps, 99)),
                 'wakeup_gap_max_ms': float(gaps.max()),
                 'dropped_periods': self.dropped, 'busy_fraction': self.busy_s / wall,
                 'clock_s_per_wall_s': clock / wall}
        self.periods = self.wakeups = self.dropped = 0
        self.busy_s = 0.0
        self._since_wall, self._since_clock_ns = wall_s, clock_ns
        return stats


class FixedRateLoop(threading.Thread):
    """Calls ``body(now_ns, periods)`` at ``rate_hz`` of ``clock`` (an rclpy Clock);
    ``on_error(exception)`` sees what ``body`` raises (the loop goes on). ``priority``:
    SCHED_FIFO for the loop's thread (:mod:`~isle_academy_ros.shell.realtime`; 0 keeps
    the normal scheduler); ``scheduling`` says what it got once the loop runs."""

    def __init__(self, clock, rate_hz: float, body: Callable[[int, int], None],
                 on_error: Callable[[Exception], None], max_catch_up_s: float = 0.05,
                 name: str = 'fixed_rate', priority: int = 0) -> None:
        super().__init__(name=name, daemon=True)
        self.clock, self.body, self.on_error = clock, body, on_error
        self.priority = priority
        self.scheduling: str | None = None
        self.period_ns = int(round(1e9 / rate_hz))
        self.max_catch_up = max(1, int(max_catch_up_s * rate_hz))
        self.timing = LoopTiming(rate_hz)
        self.stop_requested = threading.Event()
        self._tick = threading.Event()
        # Under simulated time the clock only moves when /clock arrives: wake on each jump.
        self._jump = clock.create_jump_callback(
            JumpThreshold(min_forward=Duration(nanoseconds=1), min_backward=None,
                          on_clock_change=True),
            post_callback=lambda _jump: self._tick.set())

    def stop(self) -> None:
        self.stop_requested.set()
        self._tick.set()
        self.join(timeout=2.0)

    def _simulated(self) -> bool:
        return bool(getattr(self.clock, 'ros_time_is_active', False))

    def run(self) -> None:
        self.scheduling = schedule_this_thread(self.priority)
        next_ns = self.clock.now().nanoseconds
        while not self.stop_requested.is_set():
            now_ns = self.clock.now().nanoseconds
            if now_ns < next_ns:
                if self._simulated():
                    self._tick.wait(0.1)
                    self._tick.clear()
                else:
                    time.sleep((next_ns - now_ns) / 1e9)
                continue
            wall = time.perf_counter()
            self.timing.wake(wall, now_ns)
            periods, next_ns, dropped = cycles_due(now_ns, next_ns, self.period_ns,
                                                   self.max_catch_up)
            try:
                self.body(now_ns, periods)
            except Exception as err:  # noqa: BLE001 — reported, the loop goes on
                if self.stop_requested.is_set():
                    return
                self.on_error(err)
            self.timing.ran(periods, dropped, time.perf_counter() - wall)

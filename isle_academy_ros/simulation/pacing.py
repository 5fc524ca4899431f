"""Pacing the physics on simulated time: the world may step on only while every live
input of the graph keeps up with it.

Pure: times are integers in ns for the simulation's clock and floats in s for the wall
clock (monotonic), both given by the caller. A *pace topic* is heard with the simulation
stamp it carries; the physics holds while one heard within the last ``silence_s`` of
wall time is stamped more than ``max_lead_ns`` behind the simulation. A topic silent
longer (its node gone, or starved for that long) no longer holds it.
"""
from __future__ import annotations

import threading

__all__ = ['Pacer']


class Pacer:
    def __init__(self, max_lead_ns: int, silence_s: float):
        if max_lead_ns <= 0 or silence_s <= 0:
            raise ValueError('max_lead_ns and silence_s must be > 0')
        self.max_lead_ns = max_lead_ns
        self.silence_s = silence_s
        self._heard: dict[str, tuple[int, float]] = {}
        self._lock = threading.Lock()   # heard on the executor, asked on the physics thread

    def heard(self, topic: str, stamp_ns: int, wall_s: float) -> None:
        """``topic`` arrived stamped ``stamp_ns`` at ``wall_s``; unstamped (0) is ignored."""
        if stamp_ns > 0:
            with self._lock:
                self._heard[topic] = (stamp_ns, wall_s)

    def may_advance(self, sim_ns: int, wall_s: float) -> bool:
        with self._lock:
            heard = list(self._heard.values())
        fresh_after = wall_s - self.silence_s
        return all(sim_ns - stamp <= self.max_lead_ns for stamp, at in heard if at > fresh_after)

    def lagging(self, sim_ns: int, wall_s: float) -> list[str]:
        """The live topics that hold the physics now (for diagnostics)."""
        with self._lock:
            heard = dict(self._heard)
        return sorted(topic for topic, (stamp, at) in heard.items()
                      if at > wall_s - self.silence_s and sim_ns - stamp > self.max_lead_ns)

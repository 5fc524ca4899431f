"""Pacing the physics on simulated time: the world may step on only while every live
input of the graph keeps up with it.

Pure: times are integers in ns for the simulation's clock and floats in s for the wall
clock (monotonic), both given by the caller. A *pace topic* is heard with the simulation
stamp it carries; the physics holds while one heard within the last ``silence_s`` of
wall time is stamped more than ``max_lead_ns`` behind the simulation. A topic silent
longer (its node gone, or starved for that long) no longer holds it.

:func:`physics_timing` says how the physics kept up over a stretch of wall time (what
arm_sim publishes on ``/arm_sim/timing``).
"""
from __future__ import annotations

import threading
from dataclasses import dataclass

__all__ = ['Pacer', 'PhysicsCounts', 'physics_timing']


@dataclass(frozen=True)
class PhysicsCounts:
    """What the physics loop has done so far: steps, state batches published, times it
    fell more than 0.1 s behind wall time and dropped the debt, and wall seconds held
    (waiting for the graph on simulated time)."""
    steps: int = 0
    states: int = 0
    behind: int = 0
    held_s: float = 0.0


def physics_timing(before: PhysicsCounts, after: PhysicsCounts, wall_s: float,
                   step_s: float, state_rate_hz: float) -> dict[str, float]:
    """The physics over ``wall_s`` of wall time between two counts: steps per wall second,
    the real-time factor (simulated s per wall s), state batches per second against
    ``state_rate_hz``, how often it dropped the debt of being behind, and the share of
    the time it was held."""
    if wall_s <= 0:
        raise ValueError(f'wall_s must be > 0, got {wall_s}')
    steps = after.steps - before.steps
    return {'steps_per_s': steps / wall_s, 'real_time_factor': steps * step_s / wall_s,
            'state_rate_hz': (after.states - before.states) / wall_s,
            'target_state_rate_hz': state_rate_hz,
            'fell_behind': float(after.behind - before.behind),
            'held_fraction': (after.held_s - before.held_s) / wall_s}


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

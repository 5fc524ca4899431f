"""The trainee's feet: minimum-jerk foot motion on the pedals (:class:`FootMotion`), the
closed-loop foot that works the pedals the trainee wants (:class:`PedalFoot`) and the
open-loop pedal script (:func:`parse_pedal_script`, ``_ScriptedFoot``).

Each sole moves like a person's foot, one minimum-jerk segment per waypoint (it starts and
stops at rest) at ``foot_speed_m_s`` on average: lift off the floor, move over the pedal,
lower onto its top, settle, push it down, hold, lift, move back, lower to rest.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from isle_academy_ros.config import ConfigError, script_entries
from isle_academy_ros.pedals.layout import Pedal, PedalLayout

__all__ = ['FootMotion', 'ScriptedPress', 'PedalFoot', 'parse_pedal_script', 'minimum_jerk',
           'press_waypoints', 'return_waypoints', 'FOOT_CLEARANCE_M', 'SETTLE_S']

#: How high (m) above a pedal's top a moving foot clears it.
FOOT_CLEARANCE_M = 0.03

#: How long (s) a foot rests on a pedal's top before pushing it down.
SETTLE_S = 0.1


def minimum_jerk(s: float) -> float:
    """The minimum-jerk profile: fraction of the way covered at time fraction ``s`` in
    [0, 1] (zero speed and acceleration at both ends, peak speed 1.875× the mean)."""
    s = min(max(s, 0.0), 1.0)
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


class FootMotion:
    """A sole moving through waypoints (console frame, m).

    :meth:`go` takes points ``(x, y, z)`` and pauses (a number of seconds). Each point is
    reached by a minimum-jerk segment lasting its length over ``speed_m_s`` (so the mean
    speed is ``speed_m_s``); a pause holds the position.
    """

    def __init__(self, rest: np.ndarray, speed_m_s: float) -> None:
        self.position = np.array(rest, dtype=float)
        self.speed = speed_m_s
        self._waypoints: list = []
        self._segment: tuple | None = None     # (start, end, duration_s, elapsed_s)

    def go(self, *waypoints) -> None:
        """Replace the remaining waypoints (the foot continues from where it is)."""
        self._waypoints = [float(w) if np.isscalar(w) else np.array(w, dtype=float)
                           for w in waypoints]
        self._segment = None

    @property
    def arrived(self) -> bool:
        return not self._waypoints and self._segment is None

    def _next_segment(self) -> bool:
        if not self._waypoints:
            return False
        target = self._waypoints.pop(0)
        if isinstance(target, float):
            self._segment = (self.position, self.position, target, 0.0)
        else:
            duration = float(np.linalg.norm(target - self.position)) / self.speed
            self._segment = (self.position.copy(), target, duration, 0.0)
        return True

    def step(self, dt: float) -> None:
        """Advance by ``dt`` seconds."""
        budget = dt
        while budget > 0.0 and (self._segment is not None or self._next_segment()):
            start, end, duration, elapsed = self._segment
            if elapsed + budget >= duration:
                budget -= duration - elapsed
                self.position = np.array(end, dtype=float)
                self._segment = None
            else:
                elapsed += budget
                budget = 0.0
                self.position = start + (end - start) * minimum_jerk(elapsed / duration)
                self._segment = (start, end, duration, elapsed)


@dataclass(frozen=True)
class ScriptedPress:
    """Press ``pedal`` from ``start_s`` (s since the trainee started): the foot travels to
    it, pushes it down and holds it for ``hold_s`` once down, then goes back to rest."""
    pedal: str
    start_s: float
    hold_s: float


def parse_pedal_script(text: str, layout: PedalLayout, *,
                       source: str = 'trainee parameters',
                       name: str = 'feet.pedal_script') -> tuple[ScriptedPress, ...]:
    """``'<pedal> <start_s> <hold_s>; ...'`` (empty = none), e.g. ``'clutch 1.0 3.0'``;
    ``ConfigError`` names ``source`` and the field."""
    presses = []
    for where, parts in script_entries(text, ('pedal', 'start_s', 'hold_s'), source=source,
                                       name=name):
        if parts[0] not in layout.names:
            raise ConfigError(f'{where}: no pedal {parts[0]!r} '
                              f'(pedals: {", ".join(layout.names)})')
        try:
            start_s, hold_s = float(parts[1]), float(parts[2])
        except ValueError:
            raise ConfigError(f'{where}: start_s and hold_s must be numbers') from None
        if not (0.0 <= start_s < 1e6 and 0.0 <= hold_s < 1e6):
            raise ConfigError(f'{where}: start_s and hold_s must be >= 0')
        presses.append(ScriptedPress(parts[0], start_s, hold_s))
    return tuple(sorted(presses, key=lambda p: p.start_s))


class _ScriptedFoot:
    """Runs the scripted presses of one foot: ``idle`` → ``pressing`` (travel, push) →
    ``holding`` → ``returning`` → ``idle``."""

    def __init__(self, motion: FootMotion, rest: np.ndarray) -> None:
        self.motion, self.rest = motion, rest
        self.queue: list[tuple[ScriptedPress, Pedal]] = []
        self.phase = 'idle'
        self.current: ScriptedPress | None = None
        self.pedal: Pedal | None = None
        self.release_at_s = 0.0

    @property
    def busy(self) -> bool:
        return self.phase != 'idle'

    def step(self, t_s: float, foot_free: bool) -> None:
        if self.phase == 'idle' and self.queue and t_s >= self.queue[0][0].start_s and foot_free:
            self.current, self.pedal = self.queue.pop(0)
            self.motion.go(*press_waypoints(self.motion.position, self.pedal))
            self.phase = 'pressing'
        elif self.phase == 'pressing' and self.motion.arrived:
            self.release_at_s = t_s + self.current.hold_s
            self.phase = 'holding'
        elif self.phase == 'holding' and t_s >= self.release_at_s:
            self.motion.go(*return_waypoints(self.motion.position, self.rest,
                                             self.pedal.top_height_m + FOOT_CLEARANCE_M))
            self.phase = 'returning'
        elif self.phase == 'returning' and self.motion.arrived:
            self.phase, self.current, self.pedal = 'idle', None, None


def press_waypoints(position: Sequence[float], pedal: Pedal) -> list:
    """From ``position``: lift to clear the pedal, move over it, lower onto its top,
    settle, push 1 cm below its press height."""
    lift = pedal.top_height_m + FOOT_CLEARANCE_M
    return [(position[0], position[1], max(lift, position[2])), (*pedal.centre, lift),
            pedal.rest_point(), SETTLE_S, pedal.press_point(0.01)]


def return_waypoints(position: Sequence[float], rest: Sequence[float], lift_m: float) -> list:
    """From ``position``: lift to ``lift_m``, move over ``rest`` and lower onto it."""
    return [(position[0], position[1], lift_m), (rest[0], rest[1], lift_m), tuple(rest)]


class PedalFoot:
    """One foot working the pedals the trainee wants, closed loop: it presses the
    wanted pedal, holds it while wanted, and goes back to rest when not (via rest when
    another pedal is wanted). ``down``: the wanted pedal shows pressed."""

    def __init__(self, motion: FootMotion, rest: np.ndarray, layout: PedalLayout) -> None:
        self.motion, self.rest, self.layout = motion, rest, layout
        self.phase = 'idle'
        self.pedal: Pedal | None = None

    @property
    def busy(self) -> bool:
        return self.phase != 'idle'

    def step(self, wanted: str | None, may_start: bool) -> None:
        if self.phase == 'idle' and wanted is not None and may_start:
            self.pedal = self.layout.pedal(wanted)
            self.motion.go(*press_waypoints(self.motion.position, self.pedal))
            self.phase = 'pressing'
        elif self.phase in ('pressing', 'holding') and (self.pedal.name != wanted):
            self.motion.go(*return_waypoints(self.motion.position, self.rest,
                                             self.pedal.top_height_m + FOOT_CLEARANCE_M))
            self.phase = 'returning'
        elif self.phase == 'pressing' and self.motion.arrived:
            self.phase = 'holding'
        elif self.phase == 'returning' and self.motion.arrived:
            self.phase, self.pedal = 'idle', None

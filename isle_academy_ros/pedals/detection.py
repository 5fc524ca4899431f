"""Pedal press detection from the two feet's sole points (pure: no rclpy, no clock reads).

Inputs are sole-point positions in the ``console`` frame (m, see
:mod:`isle_academy_ros.pedals.layout`) with their times as float seconds from one
monotonic clock, passed in by the caller. Outputs are :class:`PedalEvent` values with the
dVRK foot-pedal meaning: 0 released, 1 pressed, 2 quick tap.

Rules, per foot:

- **Which pedal**: the layout's rule (:meth:`PedalLayout.pedal_at`): the footprint that
  contains the sole point, else the largest overlap with the sole patch, then the nearest
  centre. A foot holds at most one pedal; a held pedal stays held while the sole stays at
  or below the pedal's release height and still touches its footprint (x-y hysteresis).
- **Hysteresis**: a pedal is pressed when the sole goes below ``press_height_m`` and
  released when it rises above ``release_height_m`` (or slides off).
- **Debounce**: a press or release counts only once its condition has held on every
  sample for ``debounce_s``.
- **Quick tap**: a release within ``tap_window_s`` of the press is reported as 2, then 0.
- **Unusable foot**: no sample for ``foot_timeout_s`` (see :meth:`PedalDetector.tick`)
  or a health report saying the tracker is lost or stuck releases its pedal at once, with
  the reason, and never as a tap.

Heights are measured from the calibrated floor of each foot
(:meth:`PedalDetector.calibrate_floor`) and the pedal block may be moved in the console
frame by a run-time offset (:meth:`PedalDetector.set_block_offset`). A pedal pressed by
both feet is released when the last foot leaves it.
"""
from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass, field as dc_field, fields
from typing import Any

from isle_academy_ros.config import ConfigError, number
from isle_academy_ros.pedals.layout import FOOT_NAMES, PedalLayout
from isle_academy_ros.pedals.minimap import FootView

__all__ = ['PedalValue', 'PedalEvent', 'DetectorConfig', 'detector_config',
           'CalibrationError', 'PedalDetector', 'MAX_BLOCK_OFFSET_M']

#: Largest accepted pedal block offset along each axis (m).
MAX_BLOCK_OFFSET_M = 0.5


class PedalValue(enum.IntEnum):
    """``buttons[0]`` of a dVRK foot-pedal Joy message."""
    RELEASED = 0
    PRESSED = 1
    TAP = 2


@dataclass(frozen=True)
class PedalEvent:
    """Pedal ``pedal`` took ``value`` at ``t_s`` (s) because of ``foot``, for ``reason``."""
    pedal: str
    value: PedalValue
    t_s: float
    foot: str
    reason: str


class CalibrationError(ValueError):
    """The floor cannot be calibrated now (a foot missing or clearly off the floor)."""


@dataclass(frozen=True)
class DetectorConfig:
    """Timing (s) and calibration limit (m) of the detector."""
    debounce_s: float = 0.03
    tap_window_s: float = 0.3
    foot_timeout_s: float = 0.2
    max_floor_offset_m: float = 0.05


_LIMITS = {'debounce_s': (0.0, 1.0), 'tap_window_s': (0.0, 5.0),
           'foot_timeout_s': (1e-3, 10.0), 'max_floor_offset_m': (0.0, 0.5)}


def detector_config(params: Mapping[str, Any], *, source: str = 'parameters') -> DetectorConfig:
    """A :class:`DetectorConfig` from a flat mapping (missing names take the defaults);
    :class:`~isle_academy_ros.config.ConfigError` names ``source`` and the field."""
    defaults = DetectorConfig()
    values = {}
    for f in fields(DetectorConfig):
        low, high = _LIMITS[f.name]
        values[f.name] = number(params, f.name, source=source,
                                default=getattr(defaults, f.name), minimum=low, maximum=high)
    if values['foot_timeout_s'] <= values['debounce_s']:
        raise ConfigError(f"{source}: field 'foot_timeout_s': must be longer than "
                          f"debounce_s ({values['debounce_s']} s)")
    return DetectorConfig(**values)


@dataclass
class _Candidate:
    """A press or release waiting out the debounce time."""
    kind: str            # 'press' or 'release'
    pedal: str
    since_s: float


@dataclass
class _Foot:
    floor_z_m: float = 0.0
    last_sample_s: float | None = None
    last_z_m: float | None = None
    last_xy_m: tuple[float, float] | None = None
    fresh: bool = False              # a sample came within foot_timeout_s
    blocked_reason: str | None = None  # the tracker was reported unusable
    held: str | None = None
    candidate: _Candidate | None = None


@dataclass
class PedalDetector:
    """Turns sole-point samples of both feet into pedal events (see the module docstring).

    Every method that may change a pedal returns the resulting events in order; feed
    them to the publishers. ``values()`` is the steady state (0 or 1) of every pedal.
    """
    layout: PedalLayout
    config: DetectorConfig = DetectorConfig()
    block_offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    _feet: dict[str, _Foot] = dc_field(
        default_factory=lambda: {foot: _Foot() for foot in FOOT_NAMES}, init=False)
    _pressed_since: dict[str, float] = dc_field(default_factory=dict, init=False)

    # ----- inputs -------------------------------------------------------------------
    def update_foot(self, foot: str, t_s: float, x: float, y: float,
                    z: float) -> list[PedalEvent]:
        """A sole-point sample of ``foot`` at ``t_s`` (s): position in the console frame (m).

        Ignored (no events) while the foot's tracker is reported unusable. Raises
        ``ValueError`` for an unknown foot or a sample older than the previous one.
        """
        f = self._foot(foot)
        if f.last_sample_s is not None and t_s < f.last_sample_s:
            raise ValueError(f'{foot} foot sample at {t_s} s is older than the previous '
                             f'one ({f.last_sample_s} s)')
        if f.blocked_reason is not None:
            return []
        f.last_sample_s, f.last_z_m, f.last_xy_m, f.fresh = t_s, z, (x, y), True
        ox, oy, oz = self.block_offset_m
        bx, by, height = x - ox, y - oy, z - f.floor_z_m - oz
        if f.held is not None:
            return self._follow_held(foot, f, t_s, bx, by, height)
        pedal = self.layout.pedal_at(bx, by)
        if pedal is None or height >= pedal.press_height_m:
            f.candidate = None
            return []
        if not self._debounced(f, 'press', pedal.name, t_s):
            return []
        return self._press(foot, f, pedal.name, t_s,
                           f'sole {height:.3f} m < press height {pedal.press_height_m} m')

    def set_foot_health(self, foot: str, t_s: float, usable: bool,
                        reason: str = '') -> list[PedalEvent]:
        """The tracker of ``foot`` became (un)usable at ``t_s``; unusable releases at once
        and ignores samples until it is reported usable again."""
        f = self._foot(foot)
        if usable:
            f.blocked_reason = None
            return []
        if f.blocked_reason is not None:
            return []
        f.blocked_reason = reason or 'tracker unusable'
        f.fresh, f.candidate = False, None
        return self._release(foot, f, t_s, f'{foot} foot tracker: {f.blocked_reason}',
                             allow_tap=False)

    def tick(self, t_s: float) -> list[PedalEvent]:
        """Check the foot timeouts at ``t_s``: a foot without a sample for more than
        ``foot_timeout_s`` releases its pedal at once."""
        events: list[PedalEvent] = []
        for foot, f in self._feet.items():
            if not f.fresh or t_s - f.last_sample_s <= self.config.foot_timeout_s:
                continue
            f.fresh, f.candidate = False, None
            age = t_s - f.last_sample_s
            events += self._release(
                foot, f, t_s, f'no {foot} foot pose for {age:.2f} s '
                f'(timeout {self.config.foot_timeout_s} s)', allow_tap=False)
        return events

    # ----- settings -----------------------------------------------------------------
    def configure(self, config: DetectorConfig) -> None:
        """New timing settings, effective from the next sample."""
        self.config = config

    def set_block_offset(self, x_m: float, y_m: float, z_m: float) -> None:
        """Move the pedal block by ``(x_m, y_m, z_m)`` in the console frame."""
        self.block_offset_m = (float(x_m), float(y_m), float(z_m))

    def calibrate_floor(self, t_s: float) -> dict[str, float]:
        """Take each foot's current sole height (console z, m) as its floor.

        Needs a sample of both feet within ``foot_timeout_s`` of ``t_s`` and both within
        ``max_floor_offset_m`` of z = 0 (else :class:`CalibrationError`, nothing changed).
        Returns the new floor height per foot.
        """
        floors = {}
        for foot, f in self._feet.items():
            if (f.blocked_reason is not None or f.last_sample_s is None
                    or t_s - f.last_sample_s > self.config.foot_timeout_s):
                why = f.blocked_reason or 'no current pose'
                raise CalibrationError(f'cannot calibrate the floor: {foot} foot: {why}')
            if abs(f.last_z_m) > self.config.max_floor_offset_m:
                raise CalibrationError(
                    f'cannot calibrate the floor: {foot} foot sole at z = {f.last_z_m:.3f} m, '
                    f'more than {self.config.max_floor_offset_m} m from the console floor; '
                    'put both feet flat on the floor')
            floors[foot] = f.last_z_m
        for foot, z in floors.items():
            self._feet[foot].floor_z_m = z
        return floors

    # ----- state --------------------------------------------------------------------
    def values(self) -> dict[str, int]:
        """Every pedal's steady value (0 released, 1 pressed), in layout order."""
        return {name: int(name in self._pressed_since) for name in self.layout.names}

    def held_by(self, foot: str) -> str | None:
        """The pedal ``foot`` holds down, if any."""
        return self._foot(foot).held

    def foot_view(self, foot: str) -> FootView | None:
        """Where ``foot`` is for the mini-map: its last sole point in block coordinates
        and its height above its floor; ``None`` while it has no current sample (timed out,
        tracker unusable, never seen)."""
        f = self._foot(foot)
        if not f.fresh or f.blocked_reason is not None or f.last_xy_m is None:
            return None
        ox, oy, _ = self.block_offset_m
        return FootView(f.last_xy_m[0] - ox, f.last_xy_m[1] - oy, f.last_z_m - f.floor_z_m)

    def floors(self) -> dict[str, float]:
        """The calibrated floor height (console z, m) of every foot."""
        return {foot: f.floor_z_m for foot, f in self._feet.items()}

    def floor(self, foot: str) -> float:
        """The calibrated floor height (console z, m) of ``foot``."""
        return self._foot(foot).floor_z_m

    # ----- internals ----------------------------------------------------------------
    def _foot(self, foot: str) -> _Foot:
        try:
            return self._feet[foot]
        except KeyError:
            raise ValueError(f"unknown foot {foot!r} (expected 'left' or 'right')") from None

    def _debounced(self, f: _Foot, kind: str, pedal: str, t_s: float) -> bool:
        c = f.candidate
        if c is None or c.kind != kind or c.pedal != pedal:
            c = f.candidate = _Candidate(kind, pedal, t_s)
        return t_s - c.since_s >= self.config.debounce_s

    def _follow_held(self, foot: str, f: _Foot, t_s: float, bx: float, by: float,
                     height: float) -> list[PedalEvent]:
        pedal = self.layout.pedal(f.held)
        if height > pedal.release_height_m:
            why = f'sole {height:.3f} m > release height {pedal.release_height_m} m'
        elif not self.layout.touches(pedal, bx, by):
            why = f'sole slid off at ({bx:.3f}, {by:.3f}) m'
        else:
            f.candidate = None
            return []
        if not self._debounced(f, 'release', pedal.name, t_s):
            return []
        return self._release(foot, f, t_s, why, allow_tap=True)

    def _press(self, foot: str, f: _Foot, pedal: str, t_s: float,
               reason: str) -> list[PedalEvent]:
        f.held, f.candidate = pedal, None
        if pedal in self._pressed_since:          # the other foot holds it already
            return []
        self._pressed_since[pedal] = t_s
        return [PedalEvent(pedal, PedalValue.PRESSED, t_s, foot, reason)]

    def _release(self, foot: str, f: _Foot, t_s: float, reason: str, *,
                 allow_tap: bool) -> list[PedalEvent]:
        pedal, f.held, f.candidate = f.held, None, None
        if pedal is None or any(o.held == pedal for o in self._feet.values()):
            return []
        held_s = t_s - self._pressed_since.pop(pedal)
        if allow_tap and held_s <= self.config.tap_window_s:
            tap = f'{reason}; quick tap ({held_s:.2f} s <= {self.config.tap_window_s} s)'
            return [PedalEvent(pedal, PedalValue.TAP, t_s, foot, tap),
                    PedalEvent(pedal, PedalValue.RELEASED, t_s, foot, reason)]
        return [PedalEvent(pedal, PedalValue.RELEASED, t_s, foot, reason)]

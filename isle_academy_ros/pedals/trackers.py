"""Foot-tracker health and the tracker-to-sole geometry (pure: no rclpy, no clock reads).

Two standalone VR trackers (~90 Hz) sit on the trainee's shoes. The VR bridge publishes
their poses in ``vr_world`` (REP-103: x forward, y left, z up, m). The feet trackers node
turns each into the pose of the foot's *sole point* (the sole under the ball of the foot)
in the ``console`` frame (see :mod:`isle_academy_ros.pedals.layout`):

    T_console_sole = inv(T_vr_console) · T_vr_tracker · T_tracker_sole

with ``T_vr_console`` the configured console placement (x, y, z, yaw about z) and
``T_tracker_sole`` the configured offset of the sole point in the tracker frame.

:class:`TrackerMonitor` judges one tracker from the samples handed to it, with times as
float seconds from any monotonic clock:

- ``MISSING``  never seen;
- ``LOST``     no message for more than ``timeout_s``;
- ``STUCK``    the rotation is valid but the position is missing (NaN, or exactly
  ``(0, 0, 0)`` as VR runtimes report an untracked device) or frozen bit-identical, for
  longer than ``stuck_timeout_s``;
- ``REJECTED`` the last message was unusable (wrong frame, NaN or non-unit quaternion, a
  position missing for less than ``stuck_timeout_s``);
- ``OK``.
"""
from __future__ import annotations

import enum
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field as dc_field
from pathlib import Path
from typing import Any

import numpy as np

from isle_academy_ros.config import ConfigError, field, load_yaml, number, vector
from isle_academy_ros.geometry import (inverse, quaternion_to_rotation, rot_z, rpy_to_rotation,
                                       transform)
from isle_academy_ros.pedals.layout import FOOT_NAMES

__all__ = ['VR_FRAME', 'Level', 'TrackerState', 'RejectedSample', 'ConsolePlacement',
           'SoleOffset', 'FootFrames', 'FeetTrackersConfig', 'TrackerHealth',
           'TrackerMonitor', 'feet_trackers_config', 'load_feet_trackers_config',
           'status_name', 'tracker_topic', 'foot_topic', 'config_parameters',
           'PARAMETER_DEFAULTS']

#: The frame of the VR bridge's tracker poses.
VR_FRAME = 'vr_world'

_TRACKER_ID = re.compile(r'[A-Za-z_][A-Za-z0-9_]*\Z')


class Level(enum.IntEnum):
    """Diagnostic levels, with the values of diagnostic_msgs/DiagnosticStatus."""
    OK = 0
    WARN = 1
    ERROR = 2


class TrackerState(enum.Enum):
    """What a tracker's samples say (see the module docstring)."""
    MISSING = 'missing'
    OK = 'ok'
    REJECTED = 'rejected'
    STUCK = 'stuck'
    LOST = 'lost'


class RejectedSample(ValueError):
    """A tracker sample that cannot be used; the message is the reason."""


def status_name(foot: str) -> str:
    """The DiagnosticStatus name of a foot's tracker, e.g. ``'feet_trackers: left foot'``."""
    return f'feet_trackers: {foot} foot'


def tracker_topic(tracker_id: str) -> str:
    """The VR bridge topic of a tracker: ``/vr/trackers/<tracker_id>/pose``."""
    return f'/vr/trackers/{tracker_id}/pose'


def foot_topic(foot: str) -> str:
    """The sole-pose topic of a foot: ``/feet/<foot>/pose`` (console frame)."""
    return f'/feet/{foot}/pose'


@dataclass(frozen=True)
class ConsolePlacement:
    """Where the console frame sits in ``vr_world``: origin ``(x_m, y_m, z_m)`` (m) and
    ``yaw_rad`` about vr_world's z axis (the console frame stays level)."""
    x_m: float = 0.0
    y_m: float = 0.0
    z_m: float = 0.0
    yaw_rad: float = 0.0

    @property
    def matrix(self) -> np.ndarray:
        """``T_vr_console`` (4×4): console coordinates to vr_world coordinates."""
        return transform(rot_z(self.yaw_rad), [self.x_m, self.y_m, self.z_m])


@dataclass(frozen=True)
class SoleOffset:
    """The sole point in the tracker frame: ``xyz_m`` (m) and roll-pitch-yaw ``rpy_rad``
    (rad) of the sole frame (x towards the toes, z up out of the sole when the tracker is
    mounted as intended)."""
    xyz_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def matrix(self) -> np.ndarray:
        """``T_tracker_sole`` (4×4)."""
        return transform(rpy_to_rotation(*self.rpy_rad), list(self.xyz_m))


@dataclass(frozen=True)
class FootFrames:
    """The fixed transforms between a foot's tracker (vr_world) and its sole (console)."""
    console: ConsolePlacement
    sole: SoleOffset

    def sole_in_console(self, T_vr_tracker: np.ndarray) -> np.ndarray:
        """``T_console_sole`` (4×4) from the tracker pose ``T_vr_tracker`` in vr_world."""
        return inverse(self.console.matrix) @ T_vr_tracker @ self.sole.matrix

    def tracker_in_vr(self, T_console_sole: np.ndarray) -> np.ndarray:
        """The inverse: the tracker pose in vr_world that puts the sole at
        ``T_console_sole`` (what an emulator publishes to aim a foot)."""
        return self.console.matrix @ T_console_sole @ inverse(self.sole.matrix)


@dataclass(frozen=True)
class FeetTrackersConfig:
    """Settings of the feet trackers node (times in s, rates in Hz).

    The defaults put the pedal block's front edge 0.45 m ahead of the vr_world origin
    (the trainee's seat), square to it, and the sole point 8 cm ahead of and 7 cm below a
    tracker strapped on the laces with its x axis towards the toes.
    """
    left_tracker_id: str = 'tracker_left_foot'
    right_tracker_id: str = 'tracker_right_foot'
    timeout_s: float = 0.25
    stuck_timeout_s: float = 0.5
    check_rate_hz: float = 20.0
    diagnostics_period_s: float = 1.0
    console: ConsolePlacement = ConsolePlacement(0.45, 0.0, 0.0, 0.0)
    left_sole: SoleOffset = SoleOffset((0.08, 0.0, -0.07))
    right_sole: SoleOffset = SoleOffset((0.08, 0.0, -0.07))

    def tracker_id(self, foot: str) -> str:
        return self.left_tracker_id if foot == 'left' else self.right_tracker_id

    def frames(self, foot: str) -> FootFrames:
        return FootFrames(self.console, self.left_sole if foot == 'left' else self.right_sole)


def config_parameters(config: FeetTrackersConfig) -> dict[str, Any]:
    """The flat ROS parameter set of ``config`` (the inverse of :func:`feet_trackers_config`)."""
    c = config.console
    return {
        'left_tracker_id': config.left_tracker_id,
        'right_tracker_id': config.right_tracker_id,
        'timeout_s': config.timeout_s,
        'stuck_timeout_s': config.stuck_timeout_s,
        'check_rate_hz': config.check_rate_hz,
        'diagnostics_period_s': config.diagnostics_period_s,
        'console_pose_xyz_yaw': [c.x_m, c.y_m, c.z_m, c.yaw_rad],
        'left_sole_offset_xyz': list(config.left_sole.xyz_m),
        'left_sole_offset_rpy': list(config.left_sole.rpy_rad),
        'right_sole_offset_xyz': list(config.right_sole.xyz_m),
        'right_sole_offset_rpy': list(config.right_sole.rpy_rad),
    }


#: Parameter names and defaults of the feet trackers node (from the dataclass defaults).
PARAMETER_DEFAULTS: dict[str, Any] = config_parameters(FeetTrackersConfig())


def _vector(params: Mapping, name: str, length: int, source: str) -> tuple[float, ...]:
    return vector(params, name, length, source=source, default=PARAMETER_DEFAULTS[name])


def feet_trackers_config(params: Mapping, *, source: str = 'parameters') -> FeetTrackersConfig:
    """Validate the flat parameter mapping of the feet trackers node (names as in
    :data:`PARAMETER_DEFAULTS`, missing ones take the default); ``ConfigError`` names
    ``source`` and the field."""
    ids = {}
    for foot in FOOT_NAMES:
        name = f'{foot}_tracker_id'
        ids[foot] = field(params, name, str, source=source, default=PARAMETER_DEFAULTS[name])
        if not _TRACKER_ID.match(ids[foot]):
            raise ConfigError(f"{source}: field '{name}': {ids[foot]!r} is not a valid "
                              'topic name token ([A-Za-z_][A-Za-z0-9_]*)')
    if ids['left'] == ids['right']:
        raise ConfigError(f"{source}: field 'right_tracker_id': both feet are bound to "
                          f"tracker {ids['left']!r}")
    times = {name: number(params, name, source=source, default=PARAMETER_DEFAULTS[name],
                          minimum=1e-3, maximum=60.0)
             for name in ('timeout_s', 'stuck_timeout_s', 'check_rate_hz',
                          'diagnostics_period_s')}
    x, y, z, yaw = _vector(params, 'console_pose_xyz_yaw', 4, source)
    soles = {foot: SoleOffset(_vector(params, f'{foot}_sole_offset_xyz', 3, source),
                              _vector(params, f'{foot}_sole_offset_rpy', 3, source))
             for foot in FOOT_NAMES}
    return FeetTrackersConfig(ids['left'], ids['right'], console=ConsolePlacement(x, y, z, yaw),
                              left_sole=soles['left'], right_sole=soles['right'], **times)


def load_feet_trackers_config(path: str | Path,
                              node_name: str = 'feet_trackers') -> FeetTrackersConfig:
    """The feet trackers settings from a ROS params file (``<node_name>:`` or ``/**:``
    ``ros__parameters:``), e.g. for an emulator that must aim the feet consistently."""
    data = load_yaml(path)
    source = str(path)
    if not isinstance(data, Mapping):
        raise ConfigError(f"{source}: field '<root>': expected a mapping")
    key = node_name if node_name in data else '/**'
    section = field(data, key, Mapping, source=source)
    params = field(section, 'ros__parameters', Mapping, source=source, prefix=key)
    return feet_trackers_config(params, source=source)


@dataclass(frozen=True)
class TrackerHealth:
    """A tracker's health at one instant: ``state``, diagnostic ``level``, ``reason``
    (human-readable), ``last_seen_age_s`` (s since the last message, ``None`` if never
    seen) and message counts."""
    foot: str
    tracker_id: str
    state: TrackerState
    level: Level
    reason: str
    last_seen_age_s: float | None
    accepted: int = 0
    rejected: int = 0

    @property
    def usable(self) -> bool:
        return self.state is TrackerState.OK


@dataclass
class _Run:
    """A run of consecutive samples with the same defect, from ``since_s``."""
    since_s: float | None = None

    def start(self, t_s: float) -> None:
        if self.since_s is None:
            self.since_s = t_s

    def reset(self) -> None:
        self.since_s = None

    def longer_than(self, t_s: float, limit_s: float) -> bool:
        return self.since_s is not None and t_s - self.since_s > limit_s


@dataclass
class TrackerMonitor:
    """Health of the tracker bound to one foot, fed sample by sample (times in s).

    :meth:`update` returns the validated tracker pose ``T_vr_tracker`` (4×4, vr_world) or
    raises :class:`RejectedSample` with the reason; :meth:`health` tells the state at a
    given time.
    """
    foot: str
    tracker_id: str
    timeout_s: float = 0.25
    stuck_timeout_s: float = 0.5
    _last_message_s: float | None = dc_field(default=None, init=False)
    _last_good_s: float | None = dc_field(default=None, init=False)
    _last_position: tuple | None = dc_field(default=None, init=False)
    _frozen: _Run = dc_field(default_factory=_Run, init=False)
    _no_position: _Run = dc_field(default_factory=_Run, init=False)
    _stuck_reason: str | None = dc_field(default=None, init=False)
    _reject_reason: str | None = dc_field(default=None, init=False)
    _accepted: int = dc_field(default=0, init=False)
    _rejected: int = dc_field(default=0, init=False)

    @classmethod
    def for_foot(cls, config: FeetTrackersConfig, foot: str) -> TrackerMonitor:
        """The monitor of ``foot``'s tracker as configured."""
        return cls(foot, config.tracker_id(foot), config.timeout_s, config.stuck_timeout_s)

    def update(self, t_s: float, frame_id: str, position: Sequence[float],
               quaternion: Sequence[float]) -> np.ndarray:
        """Judge one sample received at ``t_s``: position (m) and quaternion (x, y, z, w)
        of the tracker in ``frame_id`` (must be ``vr_world``)."""
        self._last_message_s = t_s
        self._stuck_reason = None
        try:
            T = self._check(t_s, frame_id, position, quaternion)
        except RejectedSample as err:
            self._reject_reason = str(err)
            self._rejected += 1
            raise
        self._reject_reason = None
        self._last_good_s = t_s
        self._accepted += 1
        return T

    def _check(self, t_s: float, frame_id: str, position, quaternion) -> np.ndarray:
        if frame_id != VR_FRAME:
            raise RejectedSample(f'frame {frame_id!r} is not {VR_FRAME!r}')
        try:
            R = quaternion_to_rotation(quaternion)
        except ValueError as err:
            raise RejectedSample(f'bad orientation: {err}') from err
        p = tuple(float(v) for v in position)
        if len(p) != 3:
            raise RejectedSample(f'position must have 3 components, got {len(p)}')
        if not all(math.isfinite(v) for v in p) or p == (0.0, 0.0, 0.0):
            self._frozen.reset()
            self._last_position = None
            self._no_position.start(t_s)
            what = 'position missing (rotation valid)'
            self._raise_if_stuck(what, self._no_position, t_s)
            raise RejectedSample(f'{what}: {list(p)}')
        self._no_position.reset()
        if p == self._last_position:
            self._raise_if_stuck('position frozen', self._frozen, t_s)
        else:
            self._frozen.reset()
            self._frozen.start(t_s)
            self._last_position = p
        return transform(R, p)

    def _raise_if_stuck(self, what: str, run: _Run, t_s: float) -> None:
        if run.longer_than(t_s, self.stuck_timeout_s):
            self._stuck_reason = (f'stuck: {what} for {t_s - run.since_s:.2f} s '
                                  f'(limit {self.stuck_timeout_s} s)')
            raise RejectedSample(self._stuck_reason)

    def health(self, t_s: float) -> TrackerHealth:
        """The tracker's health at time ``t_s`` (same clock as :meth:`update`)."""
        def make(state: TrackerState, level: Level, reason: str) -> TrackerHealth:
            return TrackerHealth(self.foot, self.tracker_id, state, level, reason, age,
                                 self._accepted, self._rejected)
        if self._last_message_s is None:
            age = None
            return make(TrackerState.MISSING, Level.ERROR,
                        f'tracker {self.tracker_id!r} never seen')
        age = max(0.0, t_s - self._last_message_s)
        if age > self.timeout_s:
            return make(TrackerState.LOST, Level.ERROR,
                        f'lost: no message for {age:.2f} s (timeout {self.timeout_s} s)')
        if self._stuck_reason is not None:
            return make(TrackerState.STUCK, Level.ERROR, self._stuck_reason)
        if self._reject_reason is not None:
            good_recently = (self._last_good_s is not None
                             and t_s - self._last_good_s <= self.timeout_s)
            return make(TrackerState.REJECTED, Level.WARN if good_recently else Level.ERROR,
                        f'rejected: {self._reject_reason}')
        return make(TrackerState.OK, Level.OK, 'tracking')

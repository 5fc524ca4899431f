"""Foot-tracker faults on demand, for the emulated trainee (pure: no rclpy, no clock reads).

A real foot tracker drops out, gets stuck or connects under another identity; the
trainee node replays such episodes so that every fault path of ``feet_trackers`` and
``pedal_detector`` can be exercised through the graph. An episode is one line of the
``faults.episodes`` parameter, ``'<foot> <kind> <start_s> <duration_s>'``, several
separated by ``;`` (times in s since the trainee started), e.g.
``'left no_position 2.5 1.5; right dropout 6 0.5'``. Kinds:

- ``dropout``     nothing is published (feet_trackers: LOST after its ``timeout_s``);
- ``frozen``      the last pose is published again, bit-identical (STUCK: position frozen);
- ``no_position`` valid rotation, position ``(0, 0, 0)`` as VR runtimes report an
  untracked device (REJECTED, then STUCK: position missing);
- ``wrong_id``    the pose goes out under ``<tracker_id>_wrong_id`` instead (the expected
  tracker is LOST; the other topic has no subscriber).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from isle_academy_ros.config import ConfigError, script_entries
from isle_academy_ros.pedals.layout import FOOT_NAMES

__all__ = ['FAULT_KINDS', 'FaultEpisode', 'parse_fault_episodes', 'FaultyTracker',
           'WRONG_ID_SUFFIX']

FAULT_KINDS = ('dropout', 'frozen', 'no_position', 'wrong_id')
WRONG_ID_SUFFIX = '_wrong_id'


@dataclass(frozen=True)
class FaultEpisode:
    """``kind`` on ``foot``'s tracker for ``duration_s`` from ``start_s`` (s)."""
    foot: str
    kind: str
    start_s: float
    duration_s: float

    def active(self, t_s: float) -> bool:
        return self.start_s <= t_s < self.start_s + self.duration_s


def parse_fault_episodes(text: str, *, source: str = 'trainee parameters',
                         name: str = 'faults.episodes') -> tuple[FaultEpisode, ...]:
    """The episodes of ``text`` (format in the module docstring; empty = none);
    ``ConfigError`` names ``source``, the field and the entry."""
    episodes = []
    for where, parts in script_entries(text, ('foot', 'kind', 'start_s', 'duration_s'),
                                       source=source, name=name):
        foot, kind = parts[:2]
        if foot not in FOOT_NAMES:
            raise ConfigError(f"{where}: foot must be one of {', '.join(FOOT_NAMES)}")
        if kind not in FAULT_KINDS:
            raise ConfigError(f"{where}: kind must be one of {', '.join(FAULT_KINDS)}")
        try:
            start_s, duration_s = float(parts[2]), float(parts[3])
        except ValueError:
            raise ConfigError(f'{where}: start_s and duration_s must be numbers') from None
        if not (0.0 <= start_s < 1e6 and 0.0 < duration_s < 1e6):
            raise ConfigError(f'{where}: need start_s >= 0 and duration_s > 0')
        episodes.append(FaultEpisode(foot, kind, start_s, duration_s))
    return tuple(episodes)


class FaultyTracker:
    """What one foot's tracker reports, given its true pose and the episodes.

    :meth:`report` takes the time (s since the trainee started) and the true tracker pose
    ``T_vr_tracker`` (4×4, vr_world) and returns ``(tracker_id, T)`` to publish on
    ``/vr/trackers/<tracker_id>/pose``, or ``None`` for no message.
    """

    def __init__(self, foot: str, tracker_id: str, episodes: tuple[FaultEpisode, ...]) -> None:
        self.foot, self.tracker_id = foot, tracker_id
        self.episodes = tuple(e for e in episodes if e.foot == foot)
        self._last: np.ndarray | None = None

    def active(self, t_s: float) -> FaultEpisode | None:
        """The episode in force at ``t_s`` (the first listed if several overlap)."""
        return next((e for e in self.episodes if e.active(t_s)), None)

    def report(self, t_s: float, T_vr_tracker: np.ndarray) -> tuple[str, np.ndarray] | None:
        episode = self.active(t_s)
        kind = episode.kind if episode else None
        if kind == 'dropout':
            return None
        if kind == 'frozen':
            if self._last is None:
                self._last = np.array(T_vr_tracker, dtype=float)
            return self.tracker_id, self._last
        if kind == 'no_position':
            T = np.array(T_vr_tracker, dtype=float)
            T[:3, 3] = 0.0
            return self.tracker_id, T
        self._last = np.array(T_vr_tracker, dtype=float)
        if kind == 'wrong_id':
            return self.tracker_id + WRONG_ID_SUFFIX, self._last
        return self.tracker_id, self._last

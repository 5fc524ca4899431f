"""The da Vinci Skills Simulator penalty metrics of one run, as pure pieces that
:class:`~isle_academy_ros.analytics.scoring.SessionScorer` composes.

Each metric (:data:`~isle_academy_ros.scenarios.definition.PENALTY_METRICS`) has a measured
value in its unit and costs ``max(0, value − threshold) × points_per_unit``:

- ``instrument_collisions``, ``excessive_force``, ``drops`` (count): ``/sim/events`` of
  type ``instrument_collision``, ``excessive_force``, ``drop`` (any instrument);
- ``missed_targets`` (count): ``/scenario/events`` of type ``missed_target``;
- ``instruments_out_of_view`` (s): time one of the scenario's instruments (the
  scenario's and any a step names) is not in the endoscope view (``/<PSM>/in_view``; in
  view until the first message says otherwise);
- ``misapplied_energy`` (s): time an energy pedal is down while none of those
  instruments touches a prop of role ``target`` (``contact_begin`` / ``contact_end``
  pairs);
- ``master_workspace_range`` (m, to the mm): the larger, over the masters, of the
  diagonal of the axis-aligned box of the master's positions (HRSV).

Times are int ns of ROS time; only what happens between the run's start and end counts.
"""
from __future__ import annotations

import numpy as np

from isle_academy_ros.pedals.layout import ENERGY_PEDALS
from isle_academy_ros.scenarios.model import MetricRule

__all__ = ['COUNTED_SIM_EVENTS', 'COUNTED_SCENARIO_EVENTS', 'MASTERS',
           'WORKSPACE_RESOLUTION_M', 'metric_points',
           'ConditionTime', 'TimedMetrics', 'WorkspaceBox', 'workspace_box']

#: ``/sim/events`` type → the count metric it adds one to.
COUNTED_SIM_EVENTS = {'instrument_collision': 'instrument_collisions',
                      'excessive_force': 'excessive_force', 'drop': 'drops'}
#: ``/scenario/events`` type → the count metric it adds one to.
COUNTED_SCENARIO_EVENTS = {'missed_target': 'missed_targets'}
#: The masters whose motion box ``master_workspace_range`` measures.
MASTERS = ('MTMR', 'MTML')
#: ``master_workspace_range`` is reported to this resolution (m; the dVSS reports cm).
#: The box hangs on a few extreme samples of a ~90 Hz stream, and a reader that lost
#: one of them (a stalled recorder) would see a box a fraction of a mm smaller; to the
#: mm, live and re-scored bag nearly always agree even then.
WORKSPACE_RESOLUTION_M = 0.001
#: Scenario events after which the props of the previous repetition are gone: arm_sim
#: drops their contacts without a ``contact_end``.
_SCENE_CHANGES = ('repetition_started', 'repetition_completed')


def metric_points(rule: MetricRule, value: float) -> float:
    """The points ``value`` (in the metric's unit) costs under ``rule``."""
    return max(0.0, value - rule.threshold) * rule.points_per_unit


class ConditionTime:
    """How long a condition held after ``start_ns``, told its value at every change in
    time order (int ns).

    A change stamped before the last one is taken as happening at the last one: the live
    tally, fed as messages arrive, is then a close estimate, and the final, fed in stamp
    order, is exact. ``episodes`` counts the periods that held for some time after
    ``start_ns``."""

    def __init__(self, start_ns: int) -> None:
        self._t = int(start_ns)
        self._holds = False
        self._counted = False      # the current holding period is in `episodes`
        self.total_ns = 0
        self.episodes = 0

    def set(self, stamp_ns: int, holds: bool) -> None:
        if stamp_ns > self._t:
            if self._holds:
                self.total_ns += stamp_ns - self._t
                self.episodes += not self._counted
                self._counted = True
            self._t = stamp_ns
        if holds != self._holds:
            self._holds, self._counted = holds, False

    def seconds(self, until_ns: int) -> float:
        """The time it held (s) up to ``until_ns``."""
        extra = until_ns - self._t if self._holds and until_ns > self._t else 0
        return (self.total_ns + extra) / 1e9

    def episodes_until(self, until_ns: int) -> int:
        return self.episodes + int(self._holds and not self._counted and until_ns > self._t)


class TimedMetrics:
    """``instruments_out_of_view`` and ``misapplied_energy`` of one run judged on
    ``instruments``: the state they depend on, fed in time order (see
    :class:`ConditionTime`), and the time each condition held since ``start_ns``."""

    def __init__(self, instruments: tuple[str, ...], start_ns: int) -> None:
        self.instruments = tuple(instruments)
        self.in_view = dict.fromkeys(self.instruments, True)   # until a message says not
        self.pedals_down: set[str] = set()
        self.touching: set[tuple] = set()   # (instrument, part, body) of target contacts
        self.out_of_view = ConditionTime(start_ns)
        self.misapplied = ConditionTime(start_ns)

    def feed(self, kind: str, payload, stamp_ns: int) -> None:
        """One input: ``('view', (arm, seen))``, ``('pedal', (name, pressed))``, ``('sim',
        event)`` (a target contact of an instrument) or ``('scenario', event)``."""
        if kind == 'view':
            arm, seen = payload
            self.in_view[arm] = bool(seen)
        elif kind == 'pedal':
            name, pressed = payload
            if pressed:
                self.pedals_down.add(name)
            else:
                self.pedals_down.discard(name)
        elif kind == 'sim':
            key = (payload.instrument, payload.part, payload.body)
            if payload.type == 'contact_begin':
                self.touching.add(key)
            else:
                self.touching.discard(key)
        elif kind == 'scenario' and payload.type in _SCENE_CHANGES:
            self.touching.clear()
        self.out_of_view.set(stamp_ns, not all(self.in_view.values()))
        self.misapplied.set(stamp_ns, bool(self.pedals_down) and not self.touching)

    @staticmethod
    def relevant(kind: str, payload, instruments: tuple[str, ...]) -> bool:
        """Whether an input changes these metrics (the rest need not be kept)."""
        if kind == 'sim':
            return payload.type in ('contact_begin', 'contact_end') and \
                payload.role == 'target' and payload.instrument in instruments
        if kind == 'scenario':
            return payload.type in _SCENE_CHANGES
        if kind == 'pedal':
            return payload[0] in ENERGY_PEDALS
        return kind == 'view' and payload[0] in instruments


class WorkspaceBox:
    """The axis-aligned box of one master's positions (m, in HRSV)."""

    def __init__(self) -> None:
        self.lower: np.ndarray | None = None
        self.upper: np.ndarray | None = None

    def add(self, positions: np.ndarray) -> None:
        """Widen the box to hold ``positions`` (N×3 or 3)."""
        p = np.asarray(positions, dtype=float).reshape(-1, 3)
        if len(p) == 0:
            return
        lo, hi = p.min(axis=0), p.max(axis=0)
        self.lower = lo if self.lower is None else np.minimum(self.lower, lo)
        self.upper = hi if self.upper is None else np.maximum(self.upper, hi)

    @property
    def diagonal_m(self) -> float:
        """The box's diagonal (m); 0 before the first position."""
        return 0.0 if self.lower is None else float(np.linalg.norm(self.upper - self.lower))

    def reported_m(self) -> float:
        """The diagonal to :data:`WORKSPACE_RESOLUTION_M`."""
        return round(round(self.diagonal_m / WORKSPACE_RESOLUTION_M) * WORKSPACE_RESOLUTION_M, 6)


def workspace_box(samples, start_ns: int, end_ns: int | None) -> WorkspaceBox:
    """The box of the (x, y, z) samples of ``samples`` (a
    :class:`~isle_academy_ros.analytics.sample_log.SampleLog`) stamped in
    ``[start_ns, end_ns]`` (no end: up to now)."""
    box = WorkspaceBox()
    if len(samples):
        stamps, xyz = samples.ordered()     # stamps exact as int64, not float
        inside = stamps >= start_ns
        if end_ns is not None:
            inside &= stamps <= end_ns
        box.add(xyz[inside])
    return box

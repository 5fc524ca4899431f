"""The score of one session: Σ efficiency points − Σ weighted penalties.

Efficiency metrics (time, economy of motion) start at their ``start_points`` and lose
``points_per_*`` for every unit past their threshold, down to 0. Penalties are of two
kinds: the contacts that the scenario names (e.g. glass) while the run is going, each
weighing its ``points``; and the da Vinci Skills Simulator metrics
(:mod:`isle_academy_ros.analytics.penalty_metrics`), each costing ``points_per_unit`` for
every unit of its value above its threshold. A run that did not pass scores 0 in total;
its breakdown still lists every metric. All inputs carry a time stamp (int ns of ROS
time: their own, or for the unstamped ``in_view`` the time it was sent), so feeding the
messages of a recording gives the same result as the live run.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from isle_academy_ros.analytics.penalty_metrics import COUNTED_SCENARIO_EVENTS, \
    COUNTED_SIM_EVENTS, TimedMetrics, WorkspaceBox, metric_points, workspace_box
from isle_academy_ros.analytics.sample_log import SampleLog
from isle_academy_ros.interfaces.events import ScenarioEvent, SimEvent
from isle_academy_ros.scenarios.model import PENALTY_METRICS, ScenarioDefinition

__all__ = ['MotionTally', 'SessionScorer', 'linear_points']


def linear_points(start_points: float, value: float, threshold: float, per_unit: float) -> float:
    """``start_points`` minus ``per_unit`` for each unit of ``value`` above ``threshold``,
    never below 0."""
    return max(0.0, start_points - max(0.0, value - threshold) * per_unit)


#: The step of the motion sums (2⁻⁴⁰ m or rad, about 1e-12): each per-sample change is
#: rounded to it and added as an integer, so a sum does not depend on how the samples were
#: batched (live in small batches, offline in one), and the live and the offline score of
#: the same samples are equal to the last digit.
MOTION_QUANTUM = 2.0 ** -40


def _quanta(values: np.ndarray) -> int:
    return int(np.rint(np.asarray(values, dtype=float) / MOTION_QUANTUM).astype(np.int64).sum())


#: Samples whose link frames the final's recompute takes at once.
RECOMPUTE_SLICE = 4096


@dataclass
class MotionTally:
    """Economy of motion of one arm, as the VR Isle Academy paper defines it: the summed
    position change (m) and rotation change (rad) of every link of the IK chain, plus the
    instrument-tip path length (m); summed exactly in steps of :data:`MOTION_QUANTUM`."""
    link_translation_m: float = 0.0
    link_rotation_rad: float = 0.0
    tip_path_m: float = 0.0
    _previous: np.ndarray | None = field(default=None, repr=False)
    _sums: list = field(default_factory=lambda: [0, 0, 0], repr=False)

    def add(self, frames: Sequence[np.ndarray]) -> None:
        """Account for the move from the previous link frames to ``frames`` (4×4, base
        first, tool tip last, all in the arm's base frame)."""
        self.add_batch(np.asarray(frames, dtype=float)[None])

    def add_batch(self, frames: np.ndarray) -> None:
        """:meth:`add` for a whole sequence at once: ``frames`` is N×L×4×4 (N samples in
        time order, L frames each, tool tip last)."""
        if len(frames) == 0:
            return
        if self._previous is not None:
            frames = np.concatenate([self._previous[None], frames])
        P, R = frames[..., :3, 3], frames[..., :3, :3]
        M = np.swapaxes(R[:-1], -1, -2) @ R[1:]           # relative rotation of each step
        cos = (np.trace(M, axis1=-2, axis2=-1) - 1.0) / 2.0
        sin = np.linalg.norm(np.stack([M[..., 2, 1] - M[..., 1, 2], M[..., 0, 2] - M[..., 2, 0],
                                       M[..., 1, 0] - M[..., 0, 1]], axis=-1), axis=-1) / 2.0
        for k, steps in enumerate((np.linalg.norm(P[1:] - P[:-1], axis=-1),
                                   np.arctan2(sin, cos),
                                   np.linalg.norm(P[1:, -1] - P[:-1, -1], axis=-1))):
            self._sums[k] += _quanta(steps)
        self.link_translation_m, self.link_rotation_rad, self.tip_path_m = (
            total * MOTION_QUANTUM for total in self._sums)
        self._previous = np.array(frames[-1])

    def pause(self) -> None:
        """Forget the last frames, so time outside the run adds nothing."""
        self._previous = None


class SessionScorer:
    """Accumulates the metrics of one run and produces its breakdown.

    ``frames_of`` maps joint positions of an instrument arm to its frames: every link
    frame, then the tool tip (see
    :class:`isle_academy_ros.analytics.score_keeper.InstrumentFrames`); if it also has a
    ``batch`` method (N×n joint positions → N×L×4×4), the final recompute uses it. Every
    sample and event is kept with its stamp: the live breakdown is tallied as inputs
    arrive, and the final one is recomputed from the inputs stamped inside the run, in
    stamp order, so it does not depend on the order in which they were delivered.
    """

    def __init__(self, definition: ScenarioDefinition,
                 frames_of: Callable[[np.ndarray], Sequence[np.ndarray]]) -> None:
        self.definition = definition
        self._frames_of = frames_of
        self.start_ns: int | None = None
        self.end_ns: int | None = None
        self.outcome: str | None = None
        self.reason = ''   # why the run ended as it did (the end event's reason)
        self.repetitions_done = 0
        self.motion: dict[str, MotionTally] = {}
        self.penalty_events: list[dict] = []
        self._samples: dict[str, SampleLog] = {}            # joints, for the final
        #: arm → (count, first, last stamp ns) of the joint samples the last recompute
        #: scored (what a bag's rescore must match; analytics reports it)
        self.scored_samples: dict[str, tuple[int, int, int]] = {}
        self._untallied: dict[str, list[np.ndarray]] = {}
        self._latest_ns: dict[str, int] = {}
        self._contacts: list[dict] = []
        self._roles = {p.contact_role: p for p in definition.penalties}
        self._rules = {m.name: m for m in definition.metrics}
        self._scenario_counted: list[dict] = []      # missed_target events
        self._counts: dict[str, int] = {}            # of penalty_events, by penalty
        self._fresh: list[dict] = []                 # penalty events not taken yet
        self._timed_inputs: list[tuple[int, str, object]] = []
        self._timed: TimedMetrics | None = None
        self._master_samples: dict[str, SampleLog] = {}     # x, y, z, for the final
        self._boxes: dict[str, WorkspaceBox] = {}

    @property
    def running(self) -> bool:
        return self.start_ns is not None and self.outcome is None

    def _inside(self, stamp_ns: int) -> bool:
        if self.start_ns is None or stamp_ns < self.start_ns:
            return False
        return self.end_ns is None or stamp_ns <= self.end_ns

    def _inside_mask(self, stamps: np.ndarray) -> np.ndarray:
        """Which of ``stamps`` (int64 ns) are inside the run, as :meth:`_inside`."""
        if self.start_ns is None:
            return np.zeros(len(stamps), dtype=bool)
        inside = stamps >= self.start_ns
        if self.end_ns is not None:
            inside &= stamps <= self.end_ns
        return inside

    def _live(self, stamp_ns: int) -> bool:
        return self.running and self._inside(stamp_ns)

    # -- scenario and simulation events ------------------------------------------------
    def on_scenario_event(self, event: ScenarioEvent) -> dict | None:
        """Feed a ``/scenario/events`` entry. Returns the final breakdown when it ends."""
        kind = event.type
        stamp = int(event.stamp_ns)
        if kind == 'started' and self.start_ns is None:
            self.start_ns = stamp
            self._start_live()
        elif kind == 'repetition_completed':
            self.repetitions_done += 1
        elif kind in ('passed', 'failed', 'aborted') and self.running:
            self.end_ns = stamp
            self.outcome = kind
            self.reason = str(event.reason or '')
            self._recompute()
            return self.breakdown(self.end_ns)
        self._keep_timed('scenario', event, stamp)
        if kind in COUNTED_SCENARIO_EVENTS:
            self._scenario_counted.append(event)
            if self._live(stamp):
                self._add_live(self._penalties_of(event, COUNTED_SCENARIO_EVENTS, self._counts))
        return None

    def on_sim_event(self, event: SimEvent) -> dict | None:
        """Feed a ``/sim/events`` entry; returns the penalty event it caused (a contact
        with glass, an excessive force...), if any (an event is of one kind, so it
        causes one at most)."""
        self._contacts.append(event)
        stamp = int(event.stamp_ns)
        self._keep_timed('sim', event, stamp)
        if not self._live(stamp):
            return None
        caused = self._add_live(self._penalties_of(event, COUNTED_SIM_EVENTS, self._counts))
        return caused[0] if caused else None

    def take_penalty_events(self) -> list[dict]:
        """The penalty events caused live since the last call (to publish them)."""
        fresh, self._fresh = self._fresh, []
        return fresh

    def _add_live(self, penalties: list[dict]) -> list[dict]:
        self.penalty_events += penalties
        self._fresh += penalties
        return penalties

    def _penalties_of(self, event: SimEvent | ScenarioEvent, counted: dict[str, str],
                      counts: dict[str, int]) -> list[dict]:
        """The penalty events ``event`` causes (``counted``: which event types add to a
        count metric), given ``counts`` of every penalty so far (updated); each carries
        the points it adds (a count metric's first ``threshold`` events add none)."""
        found = []
        rule = self._roles.get(getattr(event, 'role', None)) if counted is COUNTED_SIM_EVENTS else None
        if rule is not None and event.type == 'contact_begin':
            found.append((rule.name, rule.points))
        metric = self._rules.get(counted.get(event.type))
        if metric is not None:
            n = counts.get(metric.name, 0) + 1
            found.append((metric.name, metric_points(metric, n) - metric_points(metric, n - 1)))
        stamp = int(event.stamp_ns)
        penalties = []
        for name, points in found:
            counts[name] = counts.get(name, 0) + 1
            penalties.append({'type': 'penalty', 'penalty': name, 'points': round(points, 6),
                              'instrument': getattr(event, 'instrument', None), 'body': event.body,
                              'stamp_ns': stamp,
                              'elapsed_s': round((stamp - self.start_ns) / 1e9, 3)})
        return penalties

    # -- streamed inputs ---------------------------------------------------------------
    def on_joint_positions(self, arm: str, q: np.ndarray, stamp_ns: int) -> None:
        """Feed measured joint positions of ``arm`` (``PSM1``...) taken at ``stamp_ns``."""
        self.keep_joint_positions(arm, q, stamp_ns)
        if self._live(stamp_ns):
            self._untallied.setdefault(arm, []).append(np.array(q, dtype=float))

    def keep_joint_positions(self, arm: str, q: np.ndarray, stamp_ns: int) -> None:
        """Keep a sample for the final recompute only, without the live tally (offline
        scoring, where only the final breakdown is wanted, uses this)."""
        q = np.asarray(q, dtype=float)
        self._samples.setdefault(arm, SampleLog(len(q))).append(int(stamp_ns), q)
        self._seen(arm, stamp_ns)

    def on_master_position(self, master: str, xyz: Sequence[float], stamp_ns: int,
                           live: bool = True) -> None:
        """Feed the position (m, HRSV) of ``master`` (``MTMR``, ``MTML``) at ``stamp_ns``;
        ``live=False``: kept for the final only."""
        x, y, z = (float(v) for v in xyz)
        self._master_samples.setdefault(master, SampleLog(3)).append(int(stamp_ns), (x, y, z))
        self._seen(master, stamp_ns)
        if live and self._live(stamp_ns):
            self._boxes.setdefault(master, WorkspaceBox()).add((x, y, z))

    def on_pedal(self, pedal: str, pressed: bool, stamp_ns: int) -> None:
        """Feed the state of pedal ``pedal`` (``coag``...) at ``stamp_ns``."""
        self._seen(f'/footpedals/{pedal}', stamp_ns)
        self._keep_timed('pedal', (pedal, bool(pressed)), stamp_ns)

    def on_in_view(self, arm: str, seen: bool, stamp_ns: int) -> None:
        """Feed whether ``arm``'s tool tip is in the endoscope view, as of ``stamp_ns``
        (the message has no stamp: the time it was sent)."""
        self._keep_timed('view', (arm, bool(seen)), stamp_ns)

    def _keep_timed(self, kind: str, payload, stamp_ns: int) -> None:
        if not TimedMetrics.relevant(kind, payload, self.definition.instruments):
            return
        self._timed_inputs.append((int(stamp_ns), kind, payload))
        if self._timed is not None and self.running:
            self._timed.feed(kind, payload, int(stamp_ns))

    def _seen(self, source: str, stamp_ns: int) -> None:
        self._latest_ns[source] = max(int(stamp_ns), self._latest_ns.get(source, int(stamp_ns)))

    def latest_sample_ns(self) -> dict[str, int]:
        """The newest stamp (ns) of every stamped stream that has reported (the arms'
        joints, the masters, the pedals)."""
        return dict(self._latest_ns)

    # -- tallies -----------------------------------------------------------------------
    def _tally_live(self) -> None:
        """Add the samples that arrived since the last look to the live tally, in one
        batch per arm (a 250 Hz stream costs far less that way than one at a time)."""
        batch = getattr(self._frames_of, 'batch', None)
        for arm, pending in self._untallied.items():
            tally = self.motion.setdefault(arm, MotionTally())
            if batch is not None:
                tally.add_batch(batch(np.array(pending)))
            else:
                for q in pending:
                    tally.add(self._frames_of(q))
        self._untallied = {}

    def _replay_timed(self, until_ns: int | None) -> TimedMetrics:
        """The timed metrics from the kept inputs stamped up to ``until_ns`` (None: all),
        in stamp order."""
        timed = TimedMetrics(self.definition.instruments, self.start_ns)
        for stamp, kind, payload in sorted(self._timed_inputs, key=lambda r: (r[0], r[1])):
            if until_ns is None or stamp <= until_ns:
                timed.feed(kind, payload, stamp)
        return timed

    def _start_live(self) -> None:
        """The run started: the live tallies begin from what was kept before."""
        self._timed = self._replay_timed(None)
        self._boxes = {m: workspace_box(s, self.start_ns, None)
                       for m, s in self._master_samples.items()}

    def _recompute(self) -> None:
        self.motion, self._untallied = {}, {}
        batch = getattr(self._frames_of, 'batch', None)
        for arm, samples in self._samples.items():
            tally = MotionTally()
            stamps, rows = samples.ordered()
            mask = self._inside_mask(stamps)
            inside = rows[mask]
            scored = stamps[mask]
            self.scored_samples[arm] = (len(scored), int(scored[0]), int(scored[-1])) \
                if len(scored) else (0, 0, 0)
            if batch is not None and len(inside):
                # in slices: the frames of a long run at once would be N×L×4×4 floats
                # (~130 MB for 5 minutes at 250 Hz); the sums are in quanta, so exact
                for start in range(0, len(inside), RECOMPUTE_SLICE):
                    tally.add_batch(batch(inside[start:start + RECOMPUTE_SLICE]))
            else:
                for q in inside:
                    tally.add(self._frames_of(q))
            self.motion[arm] = tally
        events = [(int(e.stamp_ns), 0, e, COUNTED_SIM_EVENTS) for e in self._contacts] + \
            [(int(e.stamp_ns), 1, e, COUNTED_SCENARIO_EVENTS) for e in self._scenario_counted]
        self._counts, self.penalty_events = {}, []
        for stamp, _, event, counted in sorted(events, key=lambda r: r[:2]):
            if self._inside(stamp):
                self.penalty_events += self._penalties_of(event, counted, self._counts)
        self._timed = self._replay_timed(self.end_ns)
        self._boxes = {m: workspace_box(s, self.start_ns, self.end_ns)
                       for m, s in self._master_samples.items()}

    # -- the breakdown -----------------------------------------------------------------
    def _metric_penalties(self, until_ns: int) -> list[dict]:
        """One entry per penalty metric of the scenario: value in its unit, its rule and
        points. ``count`` and ``points_each`` (= ``points_per_unit``) are there for readers
        of the contact penalties' fields: events for the count metrics, episodes for the
        timed ones, masters over the threshold for the workspace range."""
        timed = self._timed
        boxes = {m: b.reported_m() for m, b in sorted(self._boxes.items())}
        entries = []
        for rule in self.definition.metrics:
            unit = PENALTY_METRICS.get(rule.name, '')
            extra = {}
            if unit == 'count':
                value = count = self._counts.get(rule.name, 0)
            elif rule.name == 'master_workspace_range':
                value = max(boxes.values(), default=0.0)
                count = sum(1 for v in boxes.values() if v > rule.threshold)
                extra = {'masters_m': boxes}
            else:
                clock = None if timed is None else \
                    timed.out_of_view if rule.name == 'instruments_out_of_view' else \
                    timed.misapplied
                value = 0.0 if clock is None else round(clock.seconds(until_ns), 6)
                count = 0 if clock is None else clock.episodes_until(until_ns)
            entries.append({'name': rule.name, 'unit': unit, 'value': value,
                            'threshold': rule.threshold, 'points_per_unit': rule.points_per_unit,
                            'points': round(metric_points(rule, value), 6), 'count': count,
                            'points_each': rule.points_per_unit, **extra})
        return entries

    def breakdown(self, now_ns: int) -> dict:
        """Every metric with its value, unit and points, the penalties and the total."""
        self._tally_live()
        d = self.definition
        end = self.end_ns if self.end_ns is not None else now_ns
        elapsed = 0.0 if self.start_ns is None else max(0.0, (end - self.start_ns) / 1e9)
        translation = sum(m.link_translation_m for m in self.motion.values())
        rotation = sum(m.link_rotation_rad for m in self.motion.values())
        economy = translation + d.economy_scoring.rotation_weight_m_per_rad * rotation
        tip_path = sum(m.tip_path_m for m in self.motion.values())
        time_points = linear_points(d.time_scoring.start_points, elapsed,
                                    d.time_scoring.threshold_s, d.time_scoring.points_per_s)
        economy_points = linear_points(d.economy_scoring.start_points, economy,
                                       d.economy_scoring.threshold,
                                       d.economy_scoring.points_per_unit)
        metrics = [
            {'name': 'time', 'value': round(elapsed, 6), 'unit': 's',
             'points': round(time_points, 6), 'max_points': d.time_scoring.start_points},
            {'name': 'economy_of_motion', 'value': round(economy, 6), 'unit': 'm',
             'points': round(economy_points, 6),
             'max_points': d.economy_scoring.start_points,
             'link_translation_m': round(translation, 6),
             'link_rotation_rad': round(rotation, 6)},
            {'name': 'tip_path_length', 'value': round(tip_path, 6), 'unit': 'm',
             'points': 0.0, 'max_points': 0.0},
        ]
        penalties = []
        for rule in d.penalties:
            count = self._counts.get(rule.name, 0)
            penalties.append({'name': rule.name, 'count': count, 'points_each': rule.points,
                              'points': round(count * rule.points, 6)})
        penalties += self._metric_penalties(end)
        efficiency = sum(m['points'] for m in metrics)
        penalty_points = sum(p['points'] for p in penalties)
        state = self.outcome or ('running' if self.running else 'waiting')
        total = max(0.0, efficiency - penalty_points) if state in ('passed', 'running') else 0.0
        return {'scenario': d.name, 'title': d.title, 'state': state, 'reason': self.reason,
                'repetitions_completed': self.repetitions_done,
                'repetitions': d.repetitions, 'metrics': metrics, 'penalties': penalties,
                'efficiency_points': round(efficiency, 6),
                'penalty_points': round(penalty_points, 6), 'total': round(total, 6)}

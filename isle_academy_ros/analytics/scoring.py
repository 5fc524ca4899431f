"""The score of one session: Σ efficiency points − Σ weighted penalties.

Efficiency metrics (time, economy of motion) start at their ``start_points`` and lose
``points_per_*`` for every unit past their threshold, down to 0. Penalties count the
contacts that the scenario names (e.g. glass) while the run is going, each weighing its
``points``. A run that did not pass scores 0 in total; its breakdown still lists every
metric. All inputs carry their own time stamps (int ns), so feeding the messages of a
recording gives the same result as the live run.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from isle_academy_ros.geometry import rotation_angle
from isle_academy_ros.scenarios.definition import ScenarioDefinition

__all__ = ['MotionTally', 'SessionScorer', 'linear_points']


def linear_points(start_points: float, value: float, threshold: float, per_unit: float) -> float:
    """``start_points`` minus ``per_unit`` for each unit of ``value`` above ``threshold``,
    never below 0."""
    return max(0.0, start_points - max(0.0, value - threshold) * per_unit)


@dataclass
class MotionTally:
    """Economy of motion of one arm, as the VR Isle Academy paper defines it: the summed
    position change (m) and rotation change (rad) of every link of the IK chain, plus the
    instrument-tip path length (m)."""
    link_translation_m: float = 0.0
    link_rotation_rad: float = 0.0
    tip_path_m: float = 0.0
    _previous: list | None = field(default=None, repr=False)

    def add(self, frames: Sequence[np.ndarray]) -> None:
        """Account for the move from the previous link frames to ``frames`` (4×4, base
        first, tool tip last, all in the arm's base frame)."""
        if self._previous is not None:
            for before, after in zip(self._previous, frames):
                self.link_translation_m += float(np.linalg.norm(after[:3, 3] - before[:3, 3]))
                self.link_rotation_rad += rotation_angle(before[:3, :3].T @ after[:3, :3])
            self.tip_path_m += float(np.linalg.norm(frames[-1][:3, 3] -
                                                    self._previous[-1][:3, 3]))
        self._previous = [f.copy() for f in frames]

    def add_batch(self, frames: np.ndarray) -> None:
        """:meth:`add` for a whole sequence at once: ``frames`` is N×L×4×4 (N samples in
        time order, L frames each, tool tip last)."""
        if len(frames) == 0:
            return
        if self._previous is not None:
            frames = np.concatenate([np.asarray(self._previous)[None], frames])
        P, R = frames[..., :3, 3], frames[..., :3, :3]
        self.link_translation_m += float(np.linalg.norm(P[1:] - P[:-1], axis=-1).sum())
        M = np.swapaxes(R[:-1], -1, -2) @ R[1:]           # relative rotation of each step
        cos = (np.trace(M, axis1=-2, axis2=-1) - 1.0) / 2.0
        sin = np.linalg.norm(np.stack([M[..., 2, 1] - M[..., 1, 2], M[..., 0, 2] - M[..., 2, 0],
                                       M[..., 1, 0] - M[..., 0, 1]], axis=-1), axis=-1) / 2.0
        self.link_rotation_rad += float(np.arctan2(sin, cos).sum())
        self.tip_path_m += float(np.linalg.norm(P[1:, -1] - P[:-1, -1], axis=-1).sum())
        self._previous = [f.copy() for f in frames[-1]]

    def pause(self) -> None:
        """Forget the last frames, so time outside the run adds nothing."""
        self._previous = None


class SessionScorer:
    """Accumulates the metrics of one run and produces its breakdown.

    ``frames_of`` maps joint positions of an instrument arm to its frames: every link
    frame, then the tool tip (see
    :class:`isle_academy_ros.analytics.score_keeper.InstrumentFrames`); if it also has a
    ``batch`` method (N×n joint positions → N×L×4×4), the final recompute uses it. Every sample and event is
    kept with its stamp: the live breakdown is tallied as samples arrive, and the final
    one is recomputed from the samples stamped inside the run, in stamp order, so it
    does not depend on the order in which the inputs were delivered.
    """

    def __init__(self, definition: ScenarioDefinition,
                 frames_of: Callable[[np.ndarray], Sequence[np.ndarray]]) -> None:
        self.definition = definition
        self._frames_of = frames_of
        self.start_ns: int | None = None
        self.end_ns: int | None = None
        self.outcome: str | None = None
        self.repetitions_done = 0
        self.motion: dict[str, MotionTally] = {}
        self.penalty_events: list[dict] = []
        self._samples: dict[str, list[tuple[int, np.ndarray]]] = {}
        self._untallied: dict[str, list[np.ndarray]] = {}
        self._latest_ns: dict[str, int] = {}
        self._contacts: list[dict] = []
        self._roles = {p.contact_role: p for p in definition.penalties}

    @property
    def running(self) -> bool:
        return self.start_ns is not None and self.outcome is None

    def _inside(self, stamp_ns: int) -> bool:
        if self.start_ns is None or stamp_ns < self.start_ns:
            return False
        return self.end_ns is None or stamp_ns <= self.end_ns

    def on_scenario_event(self, event: dict) -> dict | None:
        """Feed a ``/scenario/events`` entry. Returns the final breakdown when it ends."""
        kind = event.get('type')
        if kind == 'started' and self.start_ns is None:
            self.start_ns = int(event['stamp_ns'])
        elif kind == 'repetition_completed':
            self.repetitions_done += 1
        elif kind in ('passed', 'failed', 'aborted') and self.running:
            self.end_ns = int(event['stamp_ns'])
            self.outcome = kind
            self._recompute()
            return self.breakdown(self.end_ns)
        return None

    def on_joint_positions(self, arm: str, q: np.ndarray, stamp_ns: int) -> None:
        """Feed measured joint positions of ``arm`` (``PSM1``...) taken at ``stamp_ns``."""
        self.keep_joint_positions(arm, q, stamp_ns)
        if self.running and self._inside(stamp_ns):
            self._untallied.setdefault(arm, []).append(np.array(q, dtype=float))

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

    def latest_sample_ns(self) -> dict[str, int]:
        """The newest joint-sample stamp (ns) of every arm that has reported."""
        return dict(self._latest_ns)

    def keep_joint_positions(self, arm: str, q: np.ndarray, stamp_ns: int) -> None:
        """Keep a sample for the final recompute only, without the live tally (offline
        scoring, where only the final breakdown is wanted, uses this)."""
        self._samples.setdefault(arm, []).append((int(stamp_ns), np.array(q, dtype=float)))
        self._latest_ns[arm] = max(int(stamp_ns), self._latest_ns.get(arm, int(stamp_ns)))

    def _penalty_for(self, event: dict) -> dict | None:
        rule = self._roles.get(event.get('role'))
        if rule is None or event.get('type') != 'contact_begin':
            return None
        stamp = int(event.get('stamp_ns', 0))
        return {'type': 'penalty', 'penalty': rule.name, 'points': rule.points,
                'instrument': event.get('instrument'), 'body': event.get('body'),
                'stamp_ns': stamp, 'elapsed_s': round((stamp - self.start_ns) / 1e9, 3)}

    def on_sim_event(self, event: dict) -> dict | None:
        """Feed a ``/sim/events`` entry; returns the penalty event it caused, if any."""
        self._contacts.append(event)
        if not self.running or not self._inside(int(event.get('stamp_ns', 0))):
            return None
        penalty = self._penalty_for(event)
        if penalty is not None:
            self.penalty_events.append(penalty)
        return penalty

    def _recompute(self) -> None:
        self.motion, self._untallied = {}, {}
        batch = getattr(self._frames_of, 'batch', None)
        for arm, samples in self._samples.items():
            tally = MotionTally()
            inside = [q for stamp, q in sorted(samples, key=lambda s: s[0]) if self._inside(stamp)]
            if batch is not None and inside:
                tally.add_batch(batch(np.array(inside)))
            else:
                for q in inside:
                    tally.add(self._frames_of(q))
            self.motion[arm] = tally
        inside = sorted((e for e in self._contacts if self._inside(int(e.get('stamp_ns', 0)))),
                        key=lambda e: int(e['stamp_ns']))
        self.penalty_events = [p for p in map(self._penalty_for, inside) if p is not None]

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
            count = sum(1 for e in self.penalty_events if e['penalty'] == rule.name)
            penalties.append({'name': rule.name, 'count': count, 'points_each': rule.points,
                              'points': round(count * rule.points, 6)})
        efficiency = sum(m['points'] for m in metrics)
        penalty_points = sum(p['points'] for p in penalties)
        state = self.outcome or ('running' if self.running else 'waiting')
        total = max(0.0, efficiency - penalty_points) if state in ('passed', 'running') else 0.0
        return {'scenario': d.name, 'title': d.title, 'state': state,
                'repetitions_completed': self.repetitions_done,
                'repetitions': d.repetitions, 'metrics': metrics, 'penalties': penalties,
                'efficiency_points': round(efficiency, 6),
                'penalty_points': round(penalty_points, 6), 'total': round(total, 6)}

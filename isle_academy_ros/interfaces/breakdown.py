"""The score of a run: the final breakdown (``/score/final``, ``score.json``) and the
penalty events (``/score/penalty_events``)."""
from __future__ import annotations

from dataclasses import dataclass, field

from isle_academy_ros.interfaces.codec import OMIT_NONE
from isle_academy_ros.interfaces.events import RunState

__all__ = ['MetricLine', 'PenaltyLine', 'FinalBreakdown', 'PenaltyEvent']


@dataclass(frozen=True)
class MetricLine:
    """An efficiency metric: ``value`` in ``unit`` and the ``points`` it earns of
    ``max_points``; economy of motion also gives its two parts."""
    name: str
    value: float
    unit: str
    points: float
    max_points: float
    link_translation_m: float | None = field(default=None, metadata=OMIT_NONE)
    link_rotation_rad: float | None = field(default=None, metadata=OMIT_NONE)


@dataclass(frozen=True)
class PenaltyLine:
    """A penalty: a contact penalty of the scenario (``count`` × ``points_each``) or a
    penalty metric (max(0, ``value`` − ``threshold``) × ``points_per_unit``, in ``unit``;
    ``count`` and ``points_each`` = ``points_per_unit`` as for contact penalties;
    ``masters_m`` for the master workspace range)."""
    name: str
    count: int
    points_each: float
    points: float
    unit: str | None = field(default=None, metadata=OMIT_NONE)
    value: float | None = field(default=None, metadata=OMIT_NONE)
    threshold: float | None = field(default=None, metadata=OMIT_NONE)
    points_per_unit: float | None = field(default=None, metadata=OMIT_NONE)
    masters_m: dict[str, float] | None = field(default=None, metadata=OMIT_NONE)


@dataclass(frozen=True)
class FinalBreakdown:
    """A run's score: ``total`` = Σ efficiency − Σ penalties (clamped at 0), 0 for a run
    that did not pass; ``reason``: why it ended (empty while it runs)."""
    scenario: str
    title: str
    state: RunState
    reason: str
    repetitions_completed: int
    repetitions: int
    metrics: tuple[MetricLine, ...]
    penalties: tuple[PenaltyLine, ...]
    efficiency_points: float
    penalty_points: float
    total: float

    def penalty(self, name: str) -> PenaltyLine | None:
        return next((p for p in self.penalties if p.name == name), None)

    def metric(self, name: str) -> MetricLine | None:
        return next((m for m in self.metrics if m.name == name), None)


@dataclass(frozen=True)
class PenaltyEvent:
    """One event that cost points: the contact penalty or count metric ``penalty``, the
    ``points`` it adds, who (``instrument``) touched what (``body``), when."""
    type: str
    penalty: str
    points: float
    instrument: str | None
    body: str | None
    stamp_ns: int
    elapsed_s: float

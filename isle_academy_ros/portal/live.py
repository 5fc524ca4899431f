"""Live sessions for the portal's /live page, from the ``/score`` and ``/scenario``
topics of a graph on this ROS domain.

:class:`LiveBoard` is the plain core (fed decoded values, answers a frozen snapshot);
:class:`~isle_academy_ros.portal.live_node.LiveScores` wires it to rclpy on a background node (``/score/total``: running
total in ``vector.x``, scenario in ``header.frame_id``; ``/scenario/status``: state and
label, JSON; ``/score/final``: the final breakdown, JSON).
"""
from __future__ import annotations

import threading
from dataclasses import dataclass
from datetime import datetime, timezone

__all__ = ['LiveSession', 'LiveBoard']


@dataclass(frozen=True)
class LiveSession:
    scenario: str
    state: str
    total: float
    updated: str          # UTC, ISO seconds
    final: bool = False


def _now() -> str:
    return datetime.now(timezone.utc).strftime('%Y-%m-%d %H:%M:%S')


class LiveBoard:
    """The latest known state per scenario running on the domain (thread-safe)."""

    def __init__(self, clock=_now) -> None:
        self._clock = clock
        self._lock = threading.Lock()
        self._rows: dict[str, dict] = {}

    def _row(self, scenario: str) -> dict:
        return self._rows.setdefault(scenario, {'state': 'running', 'total': 0.0,
                                                'final': False})

    def on_total(self, scenario: str, total: float) -> None:
        with self._lock:
            row = self._row(scenario)
            if not row['final']:
                row.update(total=float(total), updated=self._clock())

    def on_status(self, status: dict) -> None:
        with self._lock:
            row = self._row(str(status.get('scenario', '?')))
            row.update(state=str(status.get('label') or status.get('state', '?')),
                       updated=self._clock())
            if status.get('state') in ('running', 'resetting', 'waiting'):
                row['final'] = False

    def on_final(self, final: dict) -> None:
        with self._lock:
            row = self._row(str(final.get('scenario', '?')))
            row.update(state=f"{final.get('state', '?')} (final)",
                       total=float(final.get('total', 0.0)), final=True, updated=self._clock())

    def snapshot(self) -> tuple[LiveSession, ...]:
        with self._lock:
            return tuple(LiveSession(name, row['state'], row['total'],
                                     row.get('updated', ''), row['final'])
                         for name, row in sorted(self._rows.items()))

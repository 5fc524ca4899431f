"""Live sessions for the portal's /live page, from the ``/score`` and ``/scenario``
topics of a graph on this ROS domain.

:class:`LiveBoard` is the plain core (fed decoded values, answers a frozen snapshot);
:class:`LiveScores` wires it to rclpy on a background node (``/score/total``: running
total in ``vector.x``, scenario in ``header.frame_id``; ``/scenario/status``: state and
label, JSON; ``/score/final``: the final breakdown, JSON).
"""
from __future__ import annotations

import json
import threading
from dataclasses import dataclass
from datetime import datetime, timezone

__all__ = ['LiveSession', 'LiveBoard', 'LiveScores']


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


class LiveScores(LiveBoard):
    """A :class:`LiveBoard` fed by a background rclpy node (``domain_id``: default
    ``ROS_DOMAIN_ID``); :meth:`close` when done."""

    def __init__(self, domain_id: int | None = None) -> None:
        super().__init__()
        from geometry_msgs.msg import Vector3Stamped
        from std_msgs.msg import String

        from isle_academy_ros.shell.background import BackgroundNode
        from isle_academy_ros.shell.qos import LATCHED, STREAM
        self.background = BackgroundNode('portal_live', domain_id)
        node = self.background.node
        node.create_subscription(Vector3Stamped, '/score/total', lambda m: self.on_total(
            m.header.frame_id, m.vector.x), STREAM)
        node.create_subscription(String, '/scenario/status', lambda m: self._json(
            m.data, self.on_status), LATCHED)
        node.create_subscription(String, '/score/final', lambda m: self._json(
            m.data, self.on_final), LATCHED)

    def _json(self, text: str, handler) -> None:
        try:
            value = json.loads(text)
        except ValueError:
            self.background.node.get_logger().warning('ignored a message that is not JSON')
            return
        if isinstance(value, dict):
            handler(value)

    def close(self) -> None:
        self.background.close()

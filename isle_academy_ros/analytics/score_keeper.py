"""The scoring rules of a session, fed message by message: one home for the live
``analytics`` node and for offline re-scoring of a bag (``score``, ``report``).

:class:`ScoreKeeper` takes the inputs the analytics node subscribes to
(``/scenario/definition``, ``/scenario/events``, ``/sim/events``, ``/PSM1|2/measured_js``)
in the order they arrive: a new
:class:`~isle_academy_ros.analytics.scoring.SessionScorer` when a definition of another
scenario arrives or the previous run is over; scenario events that come before their
definition are held back; joint samples without a scorer or of the wrong length are
dropped (counted).

A run's end (``passed``/``failed``/``aborted``) is not final at once: joint samples and
contacts stamped before the end may still be on their way on other topics. The keeper
finishes the run when every arm that reported has sent a sample stamped at or after the
end, or when :meth:`ScoreKeeper.finish` is called (at the end of a bag; by the node after
a grace period). The final breakdown is recomputed from the stamped samples inside the
run, so live and offline agree exactly given the same messages.

``live_tally`` keeps the scorer's live breakdown up to date as samples arrive (the node);
without it only the final is computed (offline), from all samples at once
(:meth:`InstrumentFrames.batch`).
"""
from __future__ import annotations

import json
from collections.abc import Callable, Sequence

import numpy as np

from isle_academy_ros.analytics.scoring import SessionScorer
from isle_academy_ros.control.kinematics import PSM_CHAIN, link_frames, link_frames_batch
from isle_academy_ros.scenarios.definition import definition_from_json
from isle_academy_ros.shell.messages import stamp_to_ns

__all__ = ['INSTRUMENTS', 'SCORED_TOPICS', 'ScoreKeeper', 'InstrumentFrames']

INSTRUMENTS = ('PSM1', 'PSM2')
#: The recorded topics the score depends on (all std_msgs/String but the joint states).
SCORED_TOPICS = ('/scenario/definition', '/scenario/events', '/sim/events',
                 *(f'/{arm}/measured_js' for arm in INSTRUMENTS))


class InstrumentFrames:
    """The frames the score follows for a PSM: its link frames (base first) and the tool
    tip last, all in the arm's base frame; the last joint vector is remembered, since an
    arm that holds still reports the same ``q`` again and again."""

    def __init__(self, chain=PSM_CHAIN) -> None:
        self.chain = chain
        self._last_key, self._last = None, None

    def __call__(self, q) -> list[np.ndarray]:
        key = np.asarray(q, dtype=float).tobytes()
        if key != self._last_key:
            links = link_frames(self.chain, q)
            self._last_key, self._last = key, [*links, links[-1] @ self.chain.tool_tip]
        return self._last

    def batch(self, Q: np.ndarray) -> np.ndarray:
        """N×n joint vectors → N×(n+2)×4×4 frames (links, then the tool tip)."""
        links = link_frames_batch(self.chain, Q)
        return np.concatenate([links, (links[:, -1] @ self.chain.tool_tip)[:, None]], axis=1)


class ScoreKeeper:
    """The scoring rules of a session (see the module docstring)."""

    def __init__(self, frames_of: Callable[[np.ndarray], Sequence[np.ndarray]] | None = None,
                 live_tally: bool = False) -> None:
        self._frames_of = frames_of or InstrumentFrames()
        self._live_tally = live_tally
        self.scorer: SessionScorer | None = None
        self.finals: list[dict] = []
        self.dropped_samples = 0
        self.problems: list[str] = []
        self._pending: list[dict] = []
        self._ending: dict | None = None

    def on_definition(self, text: str) -> None:
        """A ``/scenario/definition`` payload (JSON of the scenario)."""
        definition = definition_from_json(json.loads(text))
        if self.scorer is None or self.scorer.outcome is not None or \
                self.scorer.definition.name != definition.name:
            self.scorer = SessionScorer(definition, self._frames_of)
            pending, self._pending = self._pending, []
            for event in pending:
                self._apply(event)

    def on_scenario_event(self, text: str) -> None:
        """A ``/scenario/events`` payload (JSON)."""
        event = json.loads(text)
        if self.scorer is None or (self.scorer.outcome is not None and
                                   event.get('type') == 'started'):
            self._pending.append(event)
            return
        self._apply(event)

    def _apply(self, event: dict) -> None:
        if event.get('type') in ('passed', 'failed', 'aborted') and self.scorer.running:
            self._ending = event
            self._finish_when_complete()
            return
        self.scorer.on_scenario_event(event)

    @property
    def ending(self) -> bool:
        """A run has ended but its final breakdown waits for late samples."""
        return self._ending is not None

    def _finish_when_complete(self) -> None:
        end_ns = int(self._ending['stamp_ns'])
        samples = self.scorer.latest_sample_ns()
        if samples and all(stamp >= end_ns for stamp in samples.values()):
            self.finish()

    def finish(self) -> dict | None:
        """Finish an ended run now with the samples received so far; its final breakdown
        (also appended to :attr:`finals`), or None if no run was ending."""
        if self._ending is None:
            return None
        event, self._ending = self._ending, None
        final = self.scorer.on_scenario_event(event)
        if final is not None:
            self.finals.append(final)
        return final

    def on_sim_event(self, text: str) -> None:
        """A ``/sim/events`` payload (JSON)."""
        if self.scorer is not None:
            self.scorer.on_sim_event(json.loads(text))

    def on_joints(self, arm: str, position: Sequence[float], stamp_ns: int) -> None:
        """Measured joint positions of ``arm`` stamped ``stamp_ns``; ignored (counted in
        :attr:`dropped_samples`) without a scorer, or if not 6 finite values."""
        if self.scorer is None:
            return
        q = np.asarray(position, dtype=float)
        if q.shape != (PSM_CHAIN.dof,) or not np.all(np.isfinite(q)):
            self.dropped_samples += 1
            return
        if self._live_tally:
            self.scorer.on_joint_positions(arm, q, int(stamp_ns))
        else:
            self.scorer.keep_joint_positions(arm, q, int(stamp_ns))
        if self._ending is not None:
            self._finish_when_complete()

    def feed(self, topic: str, msg) -> None:
        """One message of :data:`SCORED_TOPICS` (a decoded ROS message), routed by topic."""
        if topic == '/scenario/definition':
            self.on_definition(msg.data)
        elif topic == '/scenario/events':
            self.on_scenario_event(msg.data)
        elif topic == '/sim/events':
            self.on_sim_event(msg.data)
        else:
            self.on_joints(topic.split('/')[1], msg.position, stamp_to_ns(msg.header.stamp))

    @property
    def final(self) -> dict | None:
        """The last final breakdown, or None if no run ended."""
        return self.finals[-1] if self.finals else None

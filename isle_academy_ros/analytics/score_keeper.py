"""The scoring rules of a session, fed message by message: one home for the live
``analytics`` node and for offline re-scoring of a bag (``score``, ``report``).

:class:`ScoreKeeper` takes the inputs the analytics node subscribes to
(:data:`SCORED_TOPICS`: ``/scenario/definition``, ``/scenario/events``, ``/sim/events``,
``/PSM1|2/measured_js``, ``/PSM1|2/in_view``, ``/MTMR|L/measured_cp``, the energy pedals)
in the order they arrive: a new
:class:`~isle_academy_ros.analytics.scoring.SessionScorer` when a definition of another
scenario arrives or the previous run is over; scenario events that come before their
definition are held back; samples without a scorer are dropped, and malformed ones
(joints of the wrong length, non-finite positions) are dropped and counted.

``/<PSM>/in_view`` has no stamp: it is timed by when it was sent, in ROS time. Live that
is the publisher's source timestamp (on wall time; the node's clock on simulated time);
in a bag the same source timestamp is the message's publish time, so both agree exactly.
A bag recorded on simulated time also holds ``/clock``: once the keeper has seen one, the
latest ``/clock`` time stands for the send time instead.

A run's end (``passed``/``failed``/``aborted``) is not final at once: samples and
contacts stamped before the end may still be on their way on other topics. The keeper
finishes the run when every stamped stream that reported (arms, masters, pedals) has sent
a sample stamped at or after the end, or when :meth:`ScoreKeeper.finish` is called (at the
end of a bag; by the node after a grace period). The final breakdown is recomputed from
the stamped inputs inside the run, so live and offline agree exactly given the same
messages.

``live_tally`` keeps the scorer's live breakdown up to date as samples arrive (the node);
without it only the final is computed (offline), from all samples at once
(:meth:`InstrumentFrames.batch`).
"""
from __future__ import annotations

import json
from collections import deque
from collections.abc import Callable, Sequence

import numpy as np

from isle_academy_ros.analytics.penalty_metrics import MASTERS
from isle_academy_ros.analytics.scoring import SessionScorer
from isle_academy_ros.interfaces.codec import CorridorError, from_text
from isle_academy_ros.interfaces.events import ScenarioEvent, ScenarioEventType, SimEvent
from isle_academy_ros.robot.kinematics import PSM_CHAIN, link_frames, link_frames_batch
from isle_academy_ros.pedals.layout import ENERGY_PEDALS, pedal_topic
from isle_academy_ros.scenarios.definition import definition_from_json
from isle_academy_ros.shell.stamps import stamp_to_ns

__all__ = ['INSTRUMENTS', 'MASTER_TOPICS', 'IN_VIEW_TOPICS', 'PEDAL_TOPICS', 'SCORED_TOPICS',
           'SCORED_STREAMS', 'ScoreKeeper', 'InstrumentFrames']

INSTRUMENTS = ('PSM1', 'PSM2')
#: Topic → master (geometry_msgs/PoseStamped in HRSV).
#: Refused inputs kept for a report (the rest are counted in ``dropped_samples``).
MAX_PROBLEMS = 100
MASTER_TOPICS = {f'/{m}/measured_cp': m for m in MASTERS}
#: Topic → instrument (std_msgs/Bool, unstamped).
IN_VIEW_TOPICS = {f'/{arm}/in_view': arm for arm in INSTRUMENTS}
#: Topic → energy pedal (sensor_msgs/Joy, ``buttons[0] == 1`` while pressed).
PEDAL_TOPICS = {pedal_topic(p): p for p in ENERGY_PEDALS}
#: The recorded topics the score depends on: std_msgs/String scenario and simulation
#: events, the arms' joint states, the topics above, and ``/clock`` (in bags recorded on
#: simulated time: the time of the unstamped ``in_view``).
SCORED_TOPICS = ('/scenario/definition', '/scenario/events', '/sim/events',
                 *(f'/{arm}/measured_js' for arm in INSTRUMENTS), *IN_VIEW_TOPICS,
                 *MASTER_TOPICS, *PEDAL_TOPICS, '/clock')
#: The scored topics published all the time, before a run as during it (the arms' states,
#: the masters, the energy pedals): a sample of them lost at a run's start is lost to its
#: score, so a session starts only once its listeners hear each one that has a publisher.
SCORED_STREAMS = (*(f'/{arm}/measured_js' for arm in INSTRUMENTS), *MASTER_TOPICS,
                  *PEDAL_TOPICS)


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
        self.problems: list[str] = []        # the first MAX_PROBLEMS, for a report
        self._refusals: deque[tuple[str, str]] = deque(maxlen=MAX_PROBLEMS)
        self._pending: list[ScenarioEvent] = []
        self._ending: ScenarioEvent | None = None
        self._clock_ns: int | None = None    # the latest /clock fed (simulated time)

    def on_definition(self, text: str) -> None:
        """A ``/scenario/definition`` payload (JSON of the scenario)."""
        definition = definition_from_json(json.loads(text))
        if self.scorer is None or self.scorer.outcome is not None or \
                self.scorer.definition.name != definition.name:
            self.scorer = SessionScorer(definition, self._frames_of)
            pending, self._pending = self._pending, []
            for event in pending:
                self._apply(event)

    def on_scenario_event(self, event: ScenarioEvent) -> None:
        """A scenario event (``/scenario/events``)."""
        # An event of another scenario than the scorer's (a menu switched scenarios and its
        # definition has not arrived yet) waits for that definition.
        if self.scorer is None or (self.scorer.outcome is not None and
                                   event.type == ScenarioEventType.STARTED) or \
                event.scenario != self.scorer.definition.name:
            self._pending.append(event)
            return
        self._apply(event)

    def _apply(self, event: ScenarioEvent) -> None:
        if event.type.ends_run and self.scorer.running:
            self._ending = event
            self._finish_when_complete()
            return
        self.scorer.on_scenario_event(event)

    @property
    def ending(self) -> bool:
        """A run has ended but its final breakdown waits for late samples."""
        return self._ending is not None

    def _finish_when_complete(self) -> None:
        end_ns = int(self._ending.stamp_ns)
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

    def on_sim_event(self, event: SimEvent) -> None:
        """A simulator event (``/sim/events``)."""
        if self.scorer is not None:
            self.scorer.on_sim_event(event)

    def on_joints(self, arm: str, position: Sequence[float], stamp_ns: int) -> None:
        """Measured joint positions of ``arm`` stamped ``stamp_ns``; ignored (counted in
        :attr:`dropped_samples`) without a scorer, or if not 6 finite values."""
        q = np.asarray(position, dtype=float)
        if q.shape != (PSM_CHAIN.dof,) or not np.all(np.isfinite(q)):
            self._refuse(f'/{arm}/measured_js', f'not {PSM_CHAIN.dof} finite joint positions')
            return
        if self.scorer is None:
            return
        if self._live_tally:
            self.scorer.on_joint_positions(arm, q, int(stamp_ns))
        else:
            self.scorer.keep_joint_positions(arm, q, int(stamp_ns))
        self._sample_arrived()

    def on_master(self, master: str, xyz: Sequence[float], stamp_ns: int) -> None:
        """The position (m, HRSV) of ``master`` stamped ``stamp_ns``; non-finite ones are
        dropped (counted)."""
        if not all(np.isfinite(xyz)):
            self._refuse(f'/{master}/measured_cp', 'a position that is not finite')
            return
        if self.scorer is None:
            return
        self.scorer.on_master_position(master, xyz, int(stamp_ns), live=self._live_tally)
        self._sample_arrived()

    def on_pedal(self, pedal: str, buttons: Sequence[int], stamp_ns: int) -> None:
        """An energy pedal's message (``buttons[0]``: 1 pressed; 0 released and 2, the
        quick tap reported at the release, are up) stamped ``stamp_ns``."""
        if len(buttons) != 1 or buttons[0] not in (0, 1, 2):
            self._refuse(pedal_topic(pedal), f'needs buttons=[v] with v 0, 1 or 2, got '
                         f'{len(buttons)} buttons')
            return
        if self.scorer is None:
            return
        self.scorer.on_pedal(pedal, buttons[0] == 1, int(stamp_ns))
        self._sample_arrived()

    def on_in_view(self, arm: str, seen: bool, sent_ns: int | None) -> None:
        """Whether ``arm`` is in the endoscope view, sent at ``sent_ns`` (ROS time; the
        latest ``/clock`` instead once one was fed). Without any time it is dropped
        (counted): it cannot be placed in the run."""
        if self.scorer is None:
            return
        when = self._clock_ns if self._clock_ns is not None else sent_ns
        if when is None:
            self.dropped_samples += 1
            return
        self.scorer.on_in_view(arm, bool(seen), int(when))

    def on_clock(self, stamp_ns: int) -> None:
        """A ``/clock`` message (simulated time, ns) of a bag recorded on simulated time."""
        self._clock_ns = int(stamp_ns)

    def _sample_arrived(self) -> None:
        if self._ending is not None:
            self._finish_when_complete()

    def take_penalty_events(self) -> list[dict]:
        """The penalty events the running scorer caused since the last call (live)."""
        return [] if self.scorer is None else self.scorer.take_penalty_events()

    def feed(self, topic: str, msg, sent_ns: int | None = None) -> None:
        """One message of :data:`SCORED_TOPICS` (a decoded ROS message), routed by topic;
        ``sent_ns``: when it was sent (ROS time, ns), used by the unstamped topics only
        (see the module docstring)."""
        if topic == '/scenario/definition':
            self.on_definition(msg.data)
        elif topic in ('/scenario/events', '/sim/events'):
            kind = ScenarioEvent if topic == '/scenario/events' else SimEvent
            try:
                event = from_text(kind, msg.data)
            except CorridorError as err:
                self._refuse(topic, str(err))
                return
            if kind is ScenarioEvent:
                self.on_scenario_event(event)
            else:
                self.on_sim_event(event)
        elif topic in MASTER_TOPICS:
            p = msg.pose.position
            self.on_master(MASTER_TOPICS[topic], (p.x, p.y, p.z), stamp_to_ns(msg.header.stamp))
        elif topic in PEDAL_TOPICS:
            self.on_pedal(PEDAL_TOPICS[topic], list(msg.buttons), stamp_to_ns(msg.header.stamp))
        elif topic in IN_VIEW_TOPICS:
            self.on_in_view(IN_VIEW_TOPICS[topic], msg.data, sent_ns)
        elif topic == '/clock':
            self.on_clock(stamp_to_ns(msg.clock))
        else:
            self.on_joints(topic.split('/')[1], msg.position, stamp_to_ns(msg.header.stamp))

    def _refuse(self, topic: str, why: str) -> None:
        self.dropped_samples += 1
        self._refusals.append((topic, why))
        if len(self.problems) < MAX_PROBLEMS:
            self.problems.append(f'{topic}: {why}')

    def take_refusals(self) -> list[tuple[str, str]]:
        """The (topic, why) of the inputs refused since the last call (the newest
        MAX_PROBLEMS)."""
        taken = list(self._refusals)
        self._refusals.clear()
        return taken

    @property
    def final(self) -> dict | None:
        """The last final breakdown, or None if no run ended."""
        return self.finals[-1] if self.finals else None

"""Events between the cores: what the simulator saw (``/sim/events``) and how the run of
a scenario goes (``/scenario/events``), and the states a run passes through.

Event types are string enums, so ``event.type == 'grasp'`` reads as before.
"""
from __future__ import annotations

import enum
from dataclasses import dataclass, field

from isle_academy_ros.interfaces.codec import OMIT_NONE

__all__ = ['SimEventType', 'SimEvent', 'RunState', 'TERMINAL_STATES', 'ScenarioEventType',
           'ScenarioEvent', 'DISABLED', 'FOLLOWING', 'CLUTCHED', 'TELEOP_STATES']

#: A master-arm pair's teleoperation state, as the dVRK publishes it on
#: ``/<MTM>_<PSM>/current_state``: not driving, following the master, or clutched.
DISABLED, FOLLOWING, CLUTCHED = 'DISABLED', 'ENABLED', 'CLUTCHED'
TELEOP_STATES = (DISABLED, FOLLOWING, CLUTCHED)


class SimEventType(enum.StrEnum):
    """See docs/interfaces.md (``/sim/events``) for when each is sent."""
    CONTACT_BEGIN = 'contact_begin'
    CONTACT_END = 'contact_end'
    INSTRUMENT_COLLISION = 'instrument_collision'
    ENVIRONMENT_COLLISION = 'environment_collision'
    EXCESSIVE_FORCE = 'excessive_force'
    GLASS_BROKEN = 'glass_broken'
    TOWER_DETACHED = 'tower_detached'
    GRASP = 'grasp'
    RELEASE = 'release'
    DROP = 'drop'
    PLACED = 'placed'
    OBJECT_FELL = 'object_fell'


@dataclass(frozen=True)
class SimEvent:
    """One thing the simulator saw: ``instrument`` (an arm, None for a body's own event)
    and its link ``part`` against ``body`` (of ``role``; ``instrument`` or ``camera`` for
    an arm) of scene ``repetition``; ``force_n`` (N) and ``position_m`` (``world``: the
    contact point or the body's position) at ``stamp_ns`` (int ns, ROS time). ``reason``
    (release, drop, placed, tower_detached), ``onto`` (placed), ``speed_m_s`` (a tower
    struck loose: the striking link's speed) and ``sim_time_ns`` (simulated time, set by
    arm_sim when it publishes) are written only when set."""
    type: SimEventType
    instrument: str | None
    part: str | None
    body: str
    role: str
    repetition: int | None
    force_n: float
    position_m: tuple[float, float, float]
    stamp_ns: int
    reason: str | None = field(default=None, metadata=OMIT_NONE)
    onto: str | None = field(default=None, metadata=OMIT_NONE)
    speed_m_s: float | None = field(default=None, metadata=OMIT_NONE)
    sim_time_ns: int | None = field(default=None, metadata=OMIT_NONE)


class RunState(enum.StrEnum):
    """A run of a scenario: waiting to start, running a repetition, resetting between
    two, and its three ends."""
    WAITING = 'waiting'
    RUNNING = 'running'
    RESETTING = 'resetting'
    PASSED = 'passed'
    FAILED = 'failed'
    ABORTED = 'aborted'


#: The states a run ends in.
TERMINAL_STATES: tuple[RunState, ...] = (RunState.PASSED, RunState.FAILED, RunState.ABORTED)


class ScenarioEventType(enum.StrEnum):
    STARTED = 'started'
    REPETITION_STARTED = 'repetition_started'
    STEP_COMPLETED = 'step_completed'
    STEP_REVERTED = 'step_reverted'
    MISSED_TARGET = 'missed_target'
    REPETITION_COMPLETED = 'repetition_completed'
    PASSED = 'passed'
    FAILED = 'failed'
    ABORTED = 'aborted'

    @property
    def ends_run(self) -> bool:
        return self.value in TERMINAL_STATES


@dataclass(frozen=True)
class ScenarioEvent:
    """One step of a run of ``scenario``: at ``repetition`` (1-based) of ``repetitions``
    and ``step`` (1-based), ``stamp_ns`` (int ns, ROS time) and ``elapsed_s`` since the
    start. ``body`` (the prop concerned), ``reason`` (why a run ended, a target was
    missed or a step reverted) and ``angle_deg`` (a centred camera's view angle, or the
    tool axis's angle off the way in of a step that judges it) are written only when set."""
    type: ScenarioEventType
    scenario: str
    repetition: int
    repetitions: int
    step: int
    stamp_ns: int
    elapsed_s: float
    body: str | None = field(default=None, metadata=OMIT_NONE)
    reason: str | None = field(default=None, metadata=OMIT_NONE)
    angle_deg: float | None = field(default=None, metadata=OMIT_NONE)

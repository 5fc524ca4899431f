"""Judging one run of a scenario: the state machine behind the scenario manager.

Pure: time is passed in as integer nanoseconds; inputs are simulator events
(:class:`~isle_academy_ros.interfaces.events.SimEvent`: contacts, grasps, placements,
failures), pedal states, the scope in use, the endoscope pose and the instrument-tip
pose (while :attr:`ScenarioSession.needs_tip`), all in ``world`` (m). Every transition
returns the
:class:`~isle_academy_ros.interfaces.events.ScenarioEvent` it produced (for
``/scenario/events``): besides the run's progress, ``missed_target`` when a target is
touched out of turn or with the wrong energy pedal.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from isle_academy_ros.geometry import angle_between
from isle_academy_ros.interfaces.events import TERMINAL_STATES, RunState, ScenarioEvent, \
    ScenarioEventType as E, SimEvent, SimEventType
from isle_academy_ros.interfaces.scene import PropRole, Scene
from isle_academy_ros.pedals.layout import ENERGY_PEDALS
from isle_academy_ros.robot.kinematics import ECM_SCOPE_TIPS
from isle_academy_ros.scenarios.model import REQUIRABLE_PEDALS, ScenarioDefinition, Step
from isle_academy_ros.scenarios.placement import empty_scene, scene_for_repetition

__all__ = ['ScenarioSession', 'JUDGED_PEDALS', 'STATUS_RATE_HZ', 'CAMERA_CHECK_RATE_HZ',
           'WAITING', 'RUNNING', 'RESETTING', 'PASSED', 'FAILED', 'ABORTED', 'TERMINAL_STATES']

WAITING, RUNNING, RESETTING = RunState.WAITING, RunState.RUNNING, RunState.RESETTING
PASSED, FAILED, ABORTED = RunState.PASSED, RunState.FAILED, RunState.ABORTED

#: The pedals a run is judged on (:meth:`ScenarioSession.on_pedal`): the ones steps may
#: require pressed, and the energy pedals.
JUDGED_PEDALS = (*REQUIRABLE_PEDALS, *ENERGY_PEDALS)

#: How often (Hz) the run is judged against its time limit and its status published.
STATUS_RATE_HZ = 2.0
#: How often (Hz) a ``centre`` step is judged from the endoscope pose.
CAMERA_CHECK_RATE_HZ = 20.0

#: One touch of a prop often begins several contacts (jaws, shaft) within moments: a prop
#: touched counts as a missed target at most once in this long (ns), and not at all this
#: long after it completed a step.
TOUCH_QUIET_NS = 1_000_000_000

#: The tip must rise this far (m) above the next repetition's approach point before the
#: next scene appears, so a new fixture never spawns around the instrument.
CLEARANCE_MARGIN_M = 0.0


@dataclass
class _Progress:
    repetition: int = 0
    step: int = 0
    pressed: frozenset = frozenset()   # the pedals pressed during this step


class ScenarioSession:
    """One run of ``definition``: ``start``, then feed contacts, tip positions and ticks."""

    def __init__(self, definition: ScenarioDefinition) -> None:
        self.definition = definition
        self.state = WAITING
        self.start_ns: int | None = None
        self.end_ns: int | None = None
        self._progress = _Progress()
        self._scene: Scene | None = None
        self._upcoming: Scene | None = None   # the next repetition's scene, while resetting
        self.pedals_down: set[str] = set()
        self.scope_deg = 0
        self._quiet_until: dict[str, int] = {}   # prop → no missed target before (ns)
        self._tip: np.ndarray | None = None      # the instrument tip (world), while needed
        self._contacts: dict[str, set] = {}      # prop → the instrument's parts touching it
        self._touch: SimEvent | None = None      # a wanted touch begun at a wrong tool angle

    # -- transitions -------------------------------------------------------------------
    def start(self, now_ns: int) -> list[ScenarioEvent]:
        if self.state != WAITING:
            return []
        self.state = RUNNING
        self.start_ns = now_ns
        self._scene = scene_for_repetition(self.definition, 0)
        return [self._event(E.STARTED, now_ns), self._event(E.REPETITION_STARTED, now_ns)] + \
            self._check_state_steps(now_ns)

    def abort(self, now_ns: int, reason: str = 'aborted by command') -> list[ScenarioEvent]:
        if self.state in TERMINAL_STATES:
            return []
        return self._finish(ABORTED, now_ns, reason)

    @property
    def step(self) -> Step | None:
        """The step awaited now (None unless running)."""
        if self.state != RUNNING:
            return None
        return self.definition.steps[self._progress.step]

    @property
    def instrument(self) -> str:
        """The PSM judged now: the awaited step's, else the scenario's."""
        step = self.step
        return step.instrument if step is not None and step.instrument else \
            self.definition.instrument

    def on_contact(self, event: SimEvent, now_ns: int) -> list[ScenarioEvent]:
        """A simulator event: a failure event the scenario names ends the run; a
        ``contact_begin`` / ``grasp`` / ``placed`` of the instrument judged now
        (:attr:`instrument`) with the awaited prop completes the current step (a touch of
        another target is a missed target); a ``drop`` of the object a ``place`` step
        carries, by either instrument, goes back to its grasp."""
        if self.state not in (RUNNING, RESETTING):
            return []
        if event.repetition not in (None, self._progress.repetition):
            return []  # an event of the previous repetition's props, still in flight
        kind = event.type
        if kind in self.definition.failure_events:
            return self._finish(FAILED, now_ns, f'{kind}: {event.body}')
        step = self.step
        if step is None:
            return []
        if kind == SimEventType.DROP and step.kind == 'place' and event.body == step.body:
            return self._back_to_grasp(step, now_ns)
        if event.instrument != self.instrument:
            return []
        if kind in (SimEventType.CONTACT_BEGIN, SimEventType.CONTACT_END):
            parts = self._contacts.setdefault(event.body, set())
            (parts.add if kind == SimEventType.CONTACT_BEGIN else parts.discard)(event.part)
            if not parts and self._touch is not None and self._touch.body == event.body:
                self._touch = None
        if kind == SimEventType.CONTACT_BEGIN and step.kind == 'touch':
            return self._on_touch(step, event, now_ns)
        if (kind == SimEventType.GRASP and step.kind == 'grasp' and event.body == step.body) \
                or (kind == SimEventType.PLACED and step.kind == 'place'
                    and event.body == step.body and event.onto == step.onto):
            return self._complete(now_ns, body=event.body)
        return []

    def _on_touch(self, step: Step, event: SimEvent, now_ns: int) -> list[ScenarioEvent]:
        wanted = event.body == step.body if step.body else event.role == step.role
        if not wanted:
            return self._missed(event, now_ns, 'another target') \
                if event.role == PropRole.TARGET else []
        if step.energy_pedal is not None:
            energy = self.pedals_down & set(ENERGY_PEDALS)
            if energy and step.energy_pedal not in energy:
                return self._missed(event, now_ns, f"energy {', '.join(sorted(energy))} "
                                                   f'instead of {step.energy_pedal}')
            if step.energy_pedal not in energy:
                return []
        if step.tool_axis_within_deg is not None:
            angle = self.tool_axis_deg()
            if angle is None or angle > step.tool_axis_within_deg:
                self._touch = event             # judged again while the touch lasts
                return []
            return self._complete(now_ns, body=event.body, angle_deg=round(angle, 3))
        return self._complete(now_ns, body=event.body)

    def _missed(self, event: SimEvent, now_ns: int, reason: str) -> list[ScenarioEvent]:
        body = event.body
        if now_ns < self._quiet_until.get(body, -1):
            return []
        self._quiet_until[body] = now_ns + TOUCH_QUIET_NS
        return [self._event(E.MISSED_TARGET, now_ns, body=body, reason=reason)]

    def _back_to_grasp(self, step: Step, now_ns: int) -> list[ScenarioEvent]:
        steps = self.definition.steps
        for k in range(self._progress.step - 1, -1, -1):
            if steps[k].kind == 'grasp' and steps[k].body == step.body:
                self._progress.step, self._progress.pressed = k, frozenset()
                return [self._event(E.STEP_REVERTED, now_ns, body=step.body,
                                    reason='dropped')]
        return []

    def _complete(self, now_ns: int, **extra) -> list[ScenarioEvent]:
        """The awaited step is done (once the pedals it requires were pressed)."""
        if not set(self.step.required_pedals) <= self._progress.pressed:
            return []
        if extra.get('body') is not None:
            self._quiet_until[extra['body']] = now_ns + TOUCH_QUIET_NS
        self._touch = None
        events = [self._event(E.STEP_COMPLETED, now_ns, **extra)]
        self._progress.step += 1
        self._progress.pressed = frozenset()
        if self._progress.step < len(self.definition.steps):
            return events + self._check_state_steps(now_ns)
        events.append(self._event(E.REPETITION_COMPLETED, now_ns))
        if self._progress.repetition + 1 >= self.definition.repetitions:
            return events + self._finish(PASSED, now_ns, 'all repetitions completed')
        self.state = RESETTING
        self._scene = None
        return events

    def on_pedal(self, name: str, pressed: bool, now_ns: int) -> list[ScenarioEvent]:
        """A pedal's state (``/footpedals/<name>``)."""
        if pressed:
            self.pedals_down.add(name)
        else:
            self.pedals_down.discard(name)
        if pressed and self.state == RUNNING:
            self._progress.pressed |= {name}
            step = self.step
            if name in step.required_pedals and step.kind in ('scope', 'centre'):
                return self._check_state_steps(now_ns)
        return []

    def on_scope(self, scope_deg: int, now_ns: int) -> list[ScenarioEvent]:
        """The scope the camera uses now (deg)."""
        self.scope_deg = int(scope_deg)
        return self._check_state_steps(now_ns)

    def _check_state_steps(self, now_ns: int) -> list[ScenarioEvent]:
        step = self.step
        if step is not None and step.kind == 'scope' and self.scope_deg == step.scope_deg:
            return self._complete(now_ns)
        return []

    def on_camera_pose(self, T_world_ecm_tip: np.ndarray, now_ns: int) -> list[ScenarioEvent]:
        """The endoscope tip pose (``ECM_tip`` in ``world``): a ``centre`` step completes
        when the view axis of the scope in use points within its angle of the body."""
        step = self.step
        if step is None or step.kind != 'centre':
            return []
        angle = self.view_angle_deg(T_world_ecm_tip, step.body)
        if angle is not None and angle <= step.within_deg:
            return self._complete(now_ns, body=step.body, angle_deg=round(angle, 3))
        return []

    def view_angle_deg(self, T_world_ecm_tip: np.ndarray, body: str) -> float | None:
        """The angle (deg) between the view axis and the direction to ``body``."""
        prop = self.scene().prop(body)
        if prop is None:
            return None
        camera = np.asarray(T_world_ecm_tip) @ ECM_SCOPE_TIPS[self.scope_deg]
        return math.degrees(angle_between(camera[:3, 2], np.asarray(prop.position_m) -
                                          camera[:3, 3]))

    @property
    def needs_tip(self) -> bool:
        """Whether the run needs the instrument tip's pose now (:meth:`on_tip_pose`):
        between repetitions, during a step that judges which way the jaws point and during
        a reach."""
        step = self.step
        return self.state == RESETTING or (step is not None and (
            step.tool_axis_within_deg is not None or step.kind == 'reach'))

    def tool_axis_deg(self) -> float | None:
        """The angle (deg) between the jaws (the tip's z axis) and the repetition's way in,
        None before a tip pose or without a way in."""
        axis = self.scene().approach_axis
        if self._tip is None or axis is None:
            return None
        return math.degrees(angle_between(self._tip[:3, 2], axis))

    def on_tip_pose(self, T_world_tip, now_ns: int) -> list[ScenarioEvent]:
        """The instrument tip's pose (4×4, ``world``): a touch begun at a wrong tool
        angle completes when the wrist has turned while it lasts, a reach when the tip is
        near enough; while resetting, the next repetition begins once the tip is clear of
        it."""
        self._tip = np.asarray(T_world_tip, float)
        if self.state == RUNNING:
            step = self.step
            if step.kind == 'touch' and self._touch is not None:
                return self._on_touch(step, self._touch, now_ns)
            if step.kind == 'reach':
                spot = np.asarray(self.scene().prop(step.body).position_m, float)
                if np.linalg.norm(self._tip[:3, 3] - spot) <= step.within_m:
                    return self._complete(now_ns, body=step.body)
            return []
        if self.state != RESETTING:
            return []
        tip_world_m = self._tip[:3, 3]
        # The tip is checked at the state rate while resetting: place the scene once.
        repetition = self._progress.repetition + 1
        if self._upcoming is None or self._upcoming.repetition != repetition:
            self._upcoming = scene_for_repetition(self.definition, repetition)
        upcoming = self._upcoming
        if tip_world_m[2] < upcoming.approach_position_m[2] + CLEARANCE_MARGIN_M:
            return []
        self._progress = _Progress(self._progress.repetition + 1)
        self.state = RUNNING
        self._scene = upcoming
        self._contacts, self._touch = {}, None
        return [self._event(E.REPETITION_STARTED, now_ns)] + self._check_state_steps(now_ns)

    def tick(self, now_ns: int) -> list[ScenarioEvent]:
        """Fail the run when its time limit has passed.

        The run ends at the limit itself, however late the tick that notices it: a
        manager that falls behind the clock (a loaded machine, a jump of simulated
        time) still records the same time for the same run.
        """
        if self.state in (RUNNING, RESETTING) and self.elapsed_s(now_ns) > \
                self.definition.time_limit_s:
            limit_ns = self.start_ns + round(self.definition.time_limit_s * 1e9)
            return self._finish(FAILED, limit_ns, 'time limit exceeded')
        return []

    # -- views -------------------------------------------------------------------------
    def elapsed_s(self, now_ns: int) -> float:
        if self.start_ns is None:
            return 0.0
        end = self.end_ns if self.end_ns is not None else now_ns
        return (end - self.start_ns) / 1e9

    def scene(self) -> Scene:
        """The props in the world now (none while waiting or between repetitions)."""
        if self._scene is None:
            return empty_scene(self.definition)
        return self._scene

    def instruction(self) -> str:
        if self.state == WAITING:
            return f'{self.definition.title}: waiting to start.'
        if self.state == RESETTING:
            return 'Well done. Withdraw the instrument for the next repetition.'
        if self.state in TERMINAL_STATES:
            return f'{self.definition.title}: {self.state}.'
        return self.definition.steps[self._progress.step].instruction

    def label(self) -> str:
        """The state as a front end shows it: waiting, repetition k of X, passed..."""
        if self.state in (RUNNING, RESETTING):
            return f'repetition {self._progress.repetition + 1} of {self.definition.repetitions}'
        return self.state

    def status(self, now_ns: int) -> dict:
        """The run now; ``current_step`` (the awaited :class:`Step` as a dict, None unless
        running) and ``active_targets`` (the props it concerns) let a front end or the
        trainee act on it."""
        step = self.step
        active = []
        if step is not None:
            active = [p.name for p in self.scene().props
                      if p.name in (step.body, step.onto) or
                      (step.role is not None and p.role == step.role)]
        return {'scenario': self.definition.name, 'title': self.definition.title,
                'state': self.state, 'label': self.label(),
                'repetition': self._progress.repetition + 1,
                'repetitions': self.definition.repetitions, 'step': self._progress.step + 1,
                'steps': len(self.definition.steps), 'instruction': self.instruction(),
                'avoid': list(self.definition.avoid),
                'instrument': self.instrument,
                'current_step': None if step is None else dict(vars(step)),
                'active_targets': active, 'scope_deg': self.definition.scope_deg,
                'elapsed_s': round(self.elapsed_s(now_ns), 3)}

    # -- helpers -----------------------------------------------------------------------
    def _finish(self, state: RunState, now_ns: int, reason: str) -> list[ScenarioEvent]:
        self.state = state
        self.end_ns = now_ns
        self._scene = None
        return [self._event(E(state.value), now_ns, reason=reason)]

    def _event(self, kind: E, now_ns: int, **extra) -> ScenarioEvent:
        return ScenarioEvent(kind, self.definition.name, self._progress.repetition + 1,
                             self.definition.repetitions, self._progress.step + 1, now_ns,
                             round(self.elapsed_s(now_ns), 3), **extra)

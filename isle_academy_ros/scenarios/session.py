"""Judging one run of a scenario: the state machine behind the scenario manager.

Pure: time is passed in as integer nanoseconds; inputs are simulated contact events
(dicts as published on ``/sim/events``) and the instrument-tip position in ``world`` (m).
Every transition returns the scenario events it produced (dicts for
``/scenario/events``).
"""
from __future__ import annotations

from dataclasses import dataclass

from isle_academy_ros.scenarios.definition import ScenarioDefinition, scene_for_repetition

__all__ = ['ScenarioSession', 'WAITING', 'RUNNING', 'RESETTING', 'PASSED', 'FAILED', 'ABORTED',
           'TERMINAL_STATES']

WAITING, RUNNING, RESETTING = 'waiting', 'running', 'resetting'
PASSED, FAILED, ABORTED = 'passed', 'failed', 'aborted'
TERMINAL_STATES = (PASSED, FAILED, ABORTED)

#: The tip must rise this far (m) above the next repetition's approach point before the
#: next scene appears, so a new fixture never spawns around the instrument.
CLEARANCE_MARGIN_M = 0.0


@dataclass
class _Progress:
    repetition: int = 0
    step: int = 0


class ScenarioSession:
    """One run of ``definition``: ``start``, then feed contacts, tip positions and ticks."""

    def __init__(self, definition: ScenarioDefinition) -> None:
        self.definition = definition
        self.state = WAITING
        self.start_ns: int | None = None
        self.end_ns: int | None = None
        self._progress = _Progress()
        self._scene: dict | None = None

    # -- transitions -------------------------------------------------------------------
    def start(self, now_ns: int) -> list[dict]:
        if self.state != WAITING:
            return []
        self.state = RUNNING
        self.start_ns = now_ns
        self._scene = scene_for_repetition(self.definition, 0)
        return [self._event('started', now_ns), self._event('repetition_started', now_ns)]

    def abort(self, now_ns: int, reason: str = 'aborted by command') -> list[dict]:
        if self.state in TERMINAL_STATES:
            return []
        return self._finish(ABORTED, now_ns, reason)

    def on_contact(self, event: dict, now_ns: int) -> list[dict]:
        """A ``contact_begin`` of the scenario's instrument with a prop of the awaited role
        completes the current step."""
        if self.state != RUNNING or event.get('type') != 'contact_begin':
            return []
        if event.get('instrument') != self.definition.instrument:
            return []
        if event.get('repetition') not in (None, self._progress.repetition):
            return []  # a contact with the previous repetition's props, still in flight
        step = self.definition.steps[self._progress.step]
        if event.get('role') != step.touch_role:
            return []
        events = [self._event('step_completed', now_ns, body=event.get('body'))]
        self._progress.step += 1
        if self._progress.step < len(self.definition.steps):
            return events
        events.append(self._event('repetition_completed', now_ns))
        if self._progress.repetition + 1 >= self.definition.repetitions:
            return events + self._finish(PASSED, now_ns, 'all repetitions completed')
        self.state = RESETTING
        self._scene = None
        return events

    def on_tip_position(self, tip_world_m, now_ns: int) -> list[dict]:
        """While resetting, the next repetition begins once the tip is clear of it."""
        if self.state != RESETTING:
            return []
        upcoming = scene_for_repetition(self.definition, self._progress.repetition + 1)
        if tip_world_m[2] < upcoming['approach_position_m'][2] + CLEARANCE_MARGIN_M:
            return []
        self._progress.repetition += 1
        self._progress.step = 0
        self.state = RUNNING
        self._scene = upcoming
        return [self._event('repetition_started', now_ns)]

    def tick(self, now_ns: int) -> list[dict]:
        """Fail the run when its time limit has passed."""
        if self.state in (RUNNING, RESETTING) and self.elapsed_s(now_ns) > \
                self.definition.time_limit_s:
            return self._finish(FAILED, now_ns, 'time limit exceeded')
        return []

    # -- views -------------------------------------------------------------------------
    def elapsed_s(self, now_ns: int) -> float:
        if self.start_ns is None:
            return 0.0
        end = self.end_ns if self.end_ns is not None else now_ns
        return (end - self.start_ns) / 1e9

    def scene(self) -> dict:
        """The props in the world now (empty while waiting or between repetitions)."""
        if self._scene is None:
            return {'scenario': self.definition.name, 'repetition': None, 'props': [],
                    'approach_position_m': None}
        return self._scene

    def instruction(self) -> str:
        if self.state == WAITING:
            return f'{self.definition.title}: waiting to start.'
        if self.state == RESETTING:
            return 'Well done. Withdraw the instrument above the cube for the next one.'
        if self.state in TERMINAL_STATES:
            return f'{self.definition.title}: {self.state}.'
        return self.definition.steps[self._progress.step].instruction

    def status(self, now_ns: int) -> dict:
        return {'scenario': self.definition.name, 'title': self.definition.title,
                'state': self.state, 'repetition': self._progress.repetition + 1,
                'repetitions': self.definition.repetitions, 'step': self._progress.step + 1,
                'steps': len(self.definition.steps), 'instruction': self.instruction(),
                'elapsed_s': round(self.elapsed_s(now_ns), 3)}

    # -- helpers -----------------------------------------------------------------------
    def _finish(self, state: str, now_ns: int, reason: str) -> list[dict]:
        self.state = state
        self.end_ns = now_ns
        self._scene = None
        return [self._event(state, now_ns, reason=reason)]

    def _event(self, kind: str, now_ns: int, **extra) -> dict:
        return {'type': kind, 'scenario': self.definition.name,
                'repetition': self._progress.repetition + 1,
                'repetitions': self.definition.repetitions, 'step': self._progress.step + 1,
                'stamp_ns': now_ns, 'elapsed_s': round(self.elapsed_s(now_ns), 3), **extra}

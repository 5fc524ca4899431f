"""A scripted trainee: a person at the console who watches the endoscope image and works
through a touch-the-target scenario with the devices only (hands and feet).

Pure: time is given in seconds; the observation says what the person sees (the
instrument tip and the targets in the camera view, the scenario state, whether the
clutch pedal shows pressed on the mini-map). The output is what the devices would
report: both hand (master) poses in ``HRSV``, the triggers, and both sole poses in the
``console`` frame. Positions in m.

Behaviour: the right hand drives the instrument tip to the approach point, then into
the target; when the hand has strayed ``hand_radius_m`` from its comfortable home the
trainee presses the clutch with the left foot, brings the hand home and releases, as
trainees re-centre on a real console.

Feet: each sole moves like a person's foot, one minimum-jerk segment per waypoint (it
starts and stops at rest) at ``foot_speed_m_s`` on average: lift off the floor, move over
the pedal, lower onto its top, settle, push it down, hold, lift, move back, lower to rest.
Besides the clutch the trainee does, a *pedal script* (:func:`parse_pedal_script`) makes
it press any pedal at given times, open loop, e.g. to exercise the pedal path and the
tracker faults of :mod:`isle_academy_ros.input.tracker_faults` through the graph.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from isle_academy_ros.config import ConfigError, script_entries
from isle_academy_ros.geometry import transform
from isle_academy_ros.pedals.layout import Pedal, PedalLayout

__all__ = ['Skill', 'Observation', 'Devices', 'FootMotion', 'Trainee', 'ScriptedPress',
           'parse_pedal_script', 'minimum_jerk', 'FOOT_CLEARANCE_M', 'SETTLE_S']

#: How high (m) above a pedal's top a moving foot clears it.
FOOT_CLEARANCE_M = 0.03

#: How long (s) a foot rests on a pedal's top before pushing it down.
SETTLE_S = 0.1


@dataclass(frozen=True)
class Skill:
    """How the person moves. ``tip_speed_m_s``: instrument-tip speed aimed for;
    ``approach_gain_per_s``: slows the tip near a goal; ``hand_radius_m``: how far the hand
    strays before re-centring; ``tremor_m``: hand tremor amplitude; ``perceived_scale``:
    the master-to-instrument scale the person has learnt; ``foot_speed_m_s``;
    ``tracker_noise_m``: the jitter of a real foot tracker (a still foot never reports
    the same position twice)."""
    tip_speed_m_s: float = 0.025
    approach_gain_per_s: float = 3.0
    approach_tolerance_m: float = 0.003
    hand_radius_m: float = 0.10
    recentre_speed_m_s: float = 0.3
    tremor_m: float = 0.0002
    perceived_scale: float = 0.2
    foot_speed_m_s: float = 0.6
    tracker_noise_m: float = 0.0004
    seed: int = 7


@dataclass(frozen=True)
class Observation:
    """What the person sees. Points in ``camera_view`` (m), None when not visible."""
    state: str
    tip: np.ndarray | None
    approach: np.ndarray | None
    target: np.ndarray | None
    withdraw: np.ndarray | None
    clutch_pressed: bool


@dataclass(frozen=True)
class Devices:
    right_hand: np.ndarray      # 4×4 in HRSV
    left_hand: np.ndarray       # 4×4 in HRSV
    right_trigger: float        # 0 released .. 1 squeezed
    left_trigger: float
    left_sole: np.ndarray       # 4×4 in console
    right_sole: np.ndarray      # 4×4 in console
    phase: str


def minimum_jerk(s: float) -> float:
    """The minimum-jerk profile: fraction of the way covered at time fraction ``s`` in
    [0, 1] (zero speed and acceleration at both ends, peak speed 1.875× the mean)."""
    s = min(max(s, 0.0), 1.0)
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


class FootMotion:
    """A sole moving through waypoints (console frame, m).

    :meth:`go` takes points ``(x, y, z)`` and pauses (a number of seconds). Each point is
    reached by a minimum-jerk segment lasting its length over ``speed_m_s`` (so the mean
    speed is ``speed_m_s``); a pause holds the position.
    """

    def __init__(self, rest: np.ndarray, speed_m_s: float) -> None:
        self.position = np.array(rest, dtype=float)
        self.speed = speed_m_s
        self._waypoints: list = []
        self._segment: tuple | None = None     # (start, end, duration_s, elapsed_s)

    def go(self, *waypoints) -> None:
        """Replace the remaining waypoints (the foot continues from where it is)."""
        self._waypoints = [float(w) if np.isscalar(w) else np.array(w, dtype=float)
                           for w in waypoints]
        self._segment = None

    @property
    def arrived(self) -> bool:
        return not self._waypoints and self._segment is None

    def _next_segment(self) -> bool:
        if not self._waypoints:
            return False
        target = self._waypoints.pop(0)
        if isinstance(target, float):
            self._segment = (self.position, self.position, target, 0.0)
        else:
            duration = float(np.linalg.norm(target - self.position)) / self.speed
            self._segment = (self.position.copy(), target, duration, 0.0)
        return True

    def step(self, dt: float) -> None:
        """Advance by ``dt`` seconds."""
        budget = dt
        while budget > 0.0 and (self._segment is not None or self._next_segment()):
            start, end, duration, elapsed = self._segment
            if elapsed + budget >= duration:
                budget -= duration - elapsed
                self.position = np.array(end, dtype=float)
                self._segment = None
            else:
                elapsed += budget
                budget = 0.0
                self.position = start + (end - start) * minimum_jerk(elapsed / duration)
                self._segment = (start, end, duration, elapsed)


@dataclass(frozen=True)
class ScriptedPress:
    """Press ``pedal`` from ``start_s`` (s since the trainee started): the foot travels to
    it, pushes it down and holds it for ``hold_s`` once down, then goes back to rest."""
    pedal: str
    start_s: float
    hold_s: float


def parse_pedal_script(text: str, layout: PedalLayout, *,
                       source: str = 'trainee parameters',
                       name: str = 'feet.pedal_script') -> tuple[ScriptedPress, ...]:
    """``'<pedal> <start_s> <hold_s>; ...'`` (empty = none), e.g. ``'clutch 1.0 3.0'``;
    ``ConfigError`` names ``source`` and the field."""
    presses = []
    for where, parts in script_entries(text, ('pedal', 'start_s', 'hold_s'), source=source,
                                       name=name):
        if parts[0] not in layout.names:
            raise ConfigError(f'{where}: no pedal {parts[0]!r} '
                              f'(pedals: {", ".join(layout.names)})')
        try:
            start_s, hold_s = float(parts[1]), float(parts[2])
        except ValueError:
            raise ConfigError(f'{where}: start_s and hold_s must be numbers') from None
        if not (0.0 <= start_s < 1e6 and 0.0 <= hold_s < 1e6):
            raise ConfigError(f'{where}: start_s and hold_s must be >= 0')
        presses.append(ScriptedPress(parts[0], start_s, hold_s))
    return tuple(sorted(presses, key=lambda p: p.start_s))


class _ScriptedFoot:
    """Runs the scripted presses of one foot: ``idle`` → ``pressing`` (travel, push) →
    ``holding`` → ``returning`` → ``idle``."""

    def __init__(self, motion: FootMotion, rest: np.ndarray) -> None:
        self.motion, self.rest = motion, rest
        self.queue: list[tuple[ScriptedPress, Pedal]] = []
        self.phase = 'idle'
        self.current: ScriptedPress | None = None
        self.pedal: Pedal | None = None
        self.release_at_s = 0.0

    @property
    def busy(self) -> bool:
        return self.phase != 'idle'

    def step(self, t_s: float, foot_free: bool) -> None:
        if self.phase == 'idle' and self.queue and t_s >= self.queue[0][0].start_s and foot_free:
            self.current, self.pedal = self.queue.pop(0)
            self.motion.go(*press_waypoints(self.motion.position, self.pedal))
            self.phase = 'pressing'
        elif self.phase == 'pressing' and self.motion.arrived:
            self.release_at_s = t_s + self.current.hold_s
            self.phase = 'holding'
        elif self.phase == 'holding' and t_s >= self.release_at_s:
            self.motion.go(*return_waypoints(self.motion.position, self.rest,
                                             self.pedal.top_height_m + FOOT_CLEARANCE_M))
            self.phase = 'returning'
        elif self.phase == 'returning' and self.motion.arrived:
            self.phase, self.current, self.pedal = 'idle', None, None


def press_waypoints(position: Sequence[float], pedal: Pedal) -> list:
    """From ``position``: lift to clear the pedal, move over it, lower onto its top,
    settle, push 1 cm below its press height."""
    lift = pedal.top_height_m + FOOT_CLEARANCE_M
    return [(position[0], position[1], max(lift, position[2])), (*pedal.centre, lift),
            pedal.rest_point(), SETTLE_S, pedal.press_point(0.01)]


def return_waypoints(position: Sequence[float], rest: Sequence[float], lift_m: float) -> list:
    """From ``position``: lift to ``lift_m``, move over ``rest`` and lower onto it."""
    return [(position[0], position[1], lift_m), (rest[0], rest[1], lift_m), tuple(rest)]


class Trainee:
    """The person. Call :meth:`step` at the device rate."""

    def __init__(self, skill: Skill, layout: PedalLayout, right_home: np.ndarray,
                 left_home: np.ndarray, pedal_script: Sequence[ScriptedPress] = ()) -> None:
        self.skill = skill
        self.layout = layout
        self.rng = np.random.default_rng(skill.seed)
        self.right_home = np.asarray(right_home, dtype=float)
        self.left_home = np.asarray(left_home, dtype=float)
        self.right = self.right_home.copy()
        clutch = layout.pedal('clutch')
        self.left_rest = np.array([-0.08, clutch.centre_y_m, 0.0])
        self.right_rest = np.array([-0.08, -0.10, 0.0])
        self.left_foot = FootMotion(self.left_rest, skill.foot_speed_m_s)
        self.right_foot = FootMotion(self.right_rest, skill.foot_speed_m_s)
        self.goal = 'approach'
        self.clutch_phase = 'idle'
        self.clutch_presses = 0
        self.t_s = 0.0
        self.scripted = {'left': _ScriptedFoot(self.left_foot, self.left_rest),
                         'right': _ScriptedFoot(self.right_foot, self.right_rest)}
        for press in pedal_script:
            pedal = layout.pedal(press.pedal)
            self.scripted[pedal.foot].queue.append((press, pedal))

    # -- feet ---------------------------------------------------------------------------
    def _clutch_step(self, obs: Observation) -> None:
        pedal = self.layout.pedal('clutch')
        above = (*pedal.centre, pedal.top_height_m + 0.03)
        if self.clutch_phase == 'to_pedal' and self.left_foot.arrived:
            self.left_foot.go(pedal.rest_point(), SETTLE_S, pedal.press_point(0.01))
            self.clutch_phase = 'pressing'
        elif self.clutch_phase == 'pressing' and obs.clutch_pressed:
            self.clutch_presses += 1
            self.clutch_phase = 'recentring'
        elif self.clutch_phase == 'recentring':
            offset = self.right_home[:3, 3] - self.right[:3, 3]
            distance = float(np.linalg.norm(offset))
            step = self.skill.recentre_speed_m_s * self._dt
            if distance <= step:
                self.right[:3, 3] = self.right_home[:3, 3]
                self.left_foot.go(above)
                self.clutch_phase = 'releasing'
            else:
                self.right[:3, 3] += offset * (step / distance)
        elif self.clutch_phase == 'releasing' and self.left_foot.arrived and \
                not obs.clutch_pressed:
            self.left_foot.go((self.left_rest[0], self.left_rest[1], above[2]), self.left_rest)
            self.clutch_phase = 'to_rest'
        elif self.clutch_phase == 'to_rest' and self.left_foot.arrived:
            self.clutch_phase = 'idle'

    def _start_clutch(self) -> None:
        if self.scripted['left'].busy:       # the left foot is on a scripted press
            return
        pedal = self.layout.pedal('clutch')
        lift = pedal.top_height_m + 0.03
        self.left_foot.go((self.left_rest[0], self.left_rest[1], lift),
                          (*pedal.centre, lift))
        self.clutch_phase = 'to_pedal'

    # -- hands --------------------------------------------------------------------------
    def _goal_point(self, obs: Observation) -> np.ndarray | None:
        if obs.state == 'resetting':
            self.goal = 'approach'
            return obs.withdraw
        if obs.state != 'running' or obs.approach is None or obs.target is None:
            return None
        if self.goal == 'approach' and obs.tip is not None and \
                np.linalg.norm(obs.approach - obs.tip) < self.skill.approach_tolerance_m:
            self.goal = 'target'
        return obs.approach if self.goal == 'approach' else obs.target

    def _drive_hand(self, obs: Observation, goal: np.ndarray) -> None:
        error = goal - obs.tip
        distance = float(np.linalg.norm(error))
        if distance < 1e-6:
            return
        speed = min(self.skill.tip_speed_m_s, self.skill.approach_gain_per_s * distance)
        tip_velocity = error / distance * speed
        self.right[:3, 3] += tip_velocity / self.skill.perceived_scale * self._dt
        strayed = np.linalg.norm(self.right[:3, 3] - self.right_home[:3, 3])
        if strayed > self.skill.hand_radius_m and distance > 0.005:
            self._start_clutch()

    def step(self, dt: float, obs: Observation) -> Devices:
        """Advance the person by ``dt`` seconds given what they see now."""
        self._dt = dt
        self.t_s += dt
        for side, routine in self.scripted.items():
            routine.step(self.t_s, side == 'right' or self.clutch_phase == 'idle')
        if self.clutch_phase != 'idle':
            self._clutch_step(obs)
        else:
            goal = self._goal_point(obs)
            if goal is not None and obs.tip is not None:
                self._drive_hand(obs, goal)
        self.left_foot.step(dt)
        self.right_foot.step(dt)
        right = self.right.copy()
        right[:3, 3] += self.rng.normal(0.0, self.skill.tremor_m, 3)
        noise = self.skill.tracker_noise_m
        return Devices(right, self.left_home.copy(), 1.0, 1.0,
                       transform(None, self.left_foot.position + self.rng.normal(0, noise, 3)),
                       transform(None, self.right_foot.position + self.rng.normal(0, noise, 3)),
                       f'{self.goal}/{self.clutch_phase}')

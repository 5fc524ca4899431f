"""A scripted trainee: a person at the console who watches the endoscope view and works
through a scenario's steps with the devices only (hands, triggers and feet).

Pure: time is given in seconds; the :class:`Observation` says what the person sees (the
awaited step and its props, the instrument tip, the camera, the pedals the mini-map
shows pressed, the scope in use), all in ``world`` (m). The output is what the devices
would report: both hand (master) poses in ``HRSV``, the triggers, and both sole poses in
the ``console`` frame.

Hands: the right hand drives the instrument tip through via points to each step's goal
(:mod:`~isle_academy_ros.input.trainee_tasks`): touch a target (with the energy pedal
the step names, pressed as the tip nears it), take a ring in the jaws (trigger), carry
it and let go over its goal. When the hand has strayed ``hand_radius_m`` from its home
the trainee presses the clutch with the left foot, brings the hands home and releases,
as trainees re-centre on a real console. To centre the camera on a prop they hold the
camera pedal and move both hands, "grabbing the world". A scope step is a press of the
scope pedal (``cam_minus``).

Skill (:class:`~isle_academy_ros.input.skill.Skill`) shapes all of it: speed, tremor,
overshoot at via points, a bowed path, hesitation before each step, pressing too hard,
clutch habits and energy-pedal mistakes; a step that does not complete (a wrong pedal,
a missed grasp) is retried from its last via point, as a person would.

Feet: each sole moves like a person's foot, one minimum-jerk segment per waypoint (it
starts and stops at rest) at ``foot_speed_m_s`` on average: lift off the floor, move over
the pedal, lower onto its top, settle, push it down, hold, lift, move back, lower to rest.
Besides the pedals the steps need, a *pedal script* (:func:`parse_pedal_script`) makes
it press any pedal at given times, open loop, e.g. to exercise the pedal path and the
tracker faults of :mod:`isle_academy_ros.input.tracker_faults` through the graph.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from isle_academy_ros.config import ConfigError, script_entries
from isle_academy_ros.geometry import transform
from isle_academy_ros.input.skill import Skill
from isle_academy_ros.input.trainee_tasks import carry_path, grasp_points, touch_path
from isle_academy_ros.pedals.layout import ENERGY_PEDALS, Pedal, PedalLayout

__all__ = ['Skill', 'Observation', 'Devices', 'FootMotion', 'Trainee', 'ScriptedPress',
           'parse_pedal_script', 'minimum_jerk', 'FOOT_CLEARANCE_M', 'SETTLE_S', 'HAND_HOMES_M',
           'hand_homes_from_parameters', 'DEVICE_RATE_HZ']

#: How often (Hz) the person's devices report (a VR runtime's rate).
DEVICE_RATE_HZ = 90.0

#: Where the person's hands rest (m, ``HRSV``) unless ``<side>_hand_home_m`` says otherwise.
HAND_HOMES_M = {'right': (0.35, -0.12, -0.25), 'left': (0.35, 0.12, -0.25)}


def hand_homes_from_parameters(get) -> dict[str, np.ndarray]:
    """T_HRSV_hand (4×4) of each hand at rest, from ``<side>_hand_home_m``."""
    return {side: transform(None, get(f'{side}_hand_home_m', list(home)))
            for side, home in HAND_HOMES_M.items()}


#: How high (m) above a pedal's top a moving foot clears it.
FOOT_CLEARANCE_M = 0.03

#: How long (s) a foot rests on a pedal's top before pushing it down.
SETTLE_S = 0.1

#: A step that has not completed this long (s) after the trainee's last move is retried.
RETRY_AFTER_S = 1.5

#: How far (m) past a round target's surface the tip aims to touch it.
TOUCH_DEPTH_M = 0.002

#: How close (m) a carried ring must pass each via point along a wire it is threaded on.
WIRE_TOLERANCE_M = 0.0012

#: Camera centring: hand speed (m/s) per unit of tan(angle off the view axis), and cap.
CAMERA_HAND_GAIN = 0.3
CAMERA_HAND_SPEED_M_S = 0.06

#: The scope pedal (toggles 0°/30°) and the camera pedal.
SCOPE_PEDAL, CAMERA_PEDAL, CLUTCH_PEDAL = 'cam_minus', 'camera', 'clutch'


@dataclass(frozen=True)
class Observation:
    """What the person sees, in ``world`` (m). ``step``: the awaited step (as in
    ``/scenario/status`` ``current_step``), ``step_id`` changes with every new step;
    ``tip``/``view``: 4×4 poses of the instrument tip and of ``camera_view`` (through
    the scope in use), None until seen; ``props``: name → scene prop (live positions);
    ``approach``/``withdraw``: the fixture's way in and the point to withdraw to between
    repetitions; ``pedals``: the pedals shown pressed."""
    state: str
    step: dict | None = None
    step_id: tuple = ()
    tip: np.ndarray | None = None
    view: np.ndarray | None = None
    props: dict = field(default_factory=dict)
    approach: np.ndarray | None = None
    withdraw: np.ndarray | None = None
    pedals: frozenset = frozenset()
    scope_deg: int = 0


@dataclass(frozen=True)
class Devices:
    right_hand: np.ndarray      # 4×4 in HRSV
    left_hand: np.ndarray       # 4×4 in HRSV
    right_trigger: float        # 0 released (jaws open) .. 1 squeezed (closed)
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


class PedalFoot:
    """One foot working the pedals the trainee wants, closed loop: it presses the
    wanted pedal, holds it while wanted, and goes back to rest when not (via rest when
    another pedal is wanted). ``down``: the wanted pedal shows pressed."""

    def __init__(self, motion: FootMotion, rest: np.ndarray, layout: PedalLayout) -> None:
        self.motion, self.rest, self.layout = motion, rest, layout
        self.phase = 'idle'
        self.pedal: Pedal | None = None

    @property
    def busy(self) -> bool:
        return self.phase != 'idle'

    def step(self, wanted: str | None, may_start: bool) -> None:
        if self.phase == 'idle' and wanted is not None and may_start:
            self.pedal = self.layout.pedal(wanted)
            self.motion.go(*press_waypoints(self.motion.position, self.pedal))
            self.phase = 'pressing'
        elif self.phase in ('pressing', 'holding') and (self.pedal.name != wanted):
            self.motion.go(*return_waypoints(self.motion.position, self.rest,
                                             self.pedal.top_height_m + FOOT_CLEARANCE_M))
            self.phase = 'returning'
        elif self.phase == 'pressing' and self.motion.arrived:
            self.phase = 'holding'
        elif self.phase == 'returning' and self.motion.arrived:
            self.phase, self.pedal = 'idle', None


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
        self.left = self.left_home.copy()
        clutch = layout.pedal(CLUTCH_PEDAL)
        self.left_rest = np.array([-0.08, clutch.centre_y_m, 0.0])
        self.right_rest = np.array([-0.08, -0.10, 0.0])
        self.left_foot = FootMotion(self.left_rest, skill.foot_speed_m_s)
        self.right_foot = FootMotion(self.right_rest, skill.foot_speed_m_s)
        self.pedal_feet = {'left': PedalFoot(self.left_foot, self.left_rest, layout),
                           'right': PedalFoot(self.right_foot, self.right_rest, layout)}
        self.scripted = {'left': _ScriptedFoot(self.left_foot, self.left_rest),
                         'right': _ScriptedFoot(self.right_foot, self.right_rest)}
        for press in pedal_script:
            pedal = layout.pedal(press.pedal)
            self.scripted[pedal.foot].queue.append((press, pedal))
        self.t_s = 0.0
        self.clutch_presses = 0
        self.recentring = None       # None | 'press' | 'moving' | 'release'
        self.trigger = 1.0
        self.step_id: tuple = ()
        self.task: dict = {}
        self.phase = 'idle'

    # -- steps --------------------------------------------------------------------------
    def _new_task(self, obs: Observation) -> None:
        """Plan the awaited step (a new one, or a retry of the same)."""
        step, tip = obs.step, obs.tip[:3, 3]
        kind = step['kind']
        retry = self.step_id == obs.step_id
        task = {'kind': kind, 'start_s': self.t_s + self.skill.hesitation_s, 'moves': [],
                'aim': None, 'retries': self.task.get('retries', -1) + 1 if retry else 0,
                'energy': None}
        first = obs.step_id[1] == 1 and task['retries'] == 0
        if kind == 'touch':
            goal, radius = self._touch_goal(obs, step)
            if goal is not None:
                task['moves'] = touch_path(obs.tip, goal, obs.approach, first)
                direction = goal - (task['moves'][-1] if task['moves'] else tip)
                direction /= max(np.linalg.norm(direction), 1e-9)
                # Aim just under the surface (a touch, not a push), plus the skill's push.
                depth = min(radius, TOUCH_DEPTH_M) - radius + self.skill.push_m
                task['aim'] = goal + depth * direction
                task['goal'] = goal
            if step.get('energy_pedal'):
                wrong = [p for p in ENERGY_PEDALS if p != step['energy_pedal']]
                mistaken = task['retries'] == 0 and \
                    self.rng.random() < self.skill.pedal_mistake_rate
                task['energy'] = wrong[self.rng.integers(len(wrong))] if mistaken else \
                    step['energy_pedal']
        elif kind == 'grasp' and step['body'] in obs.props:
            pre, at = grasp_points(obs.props[step['body']], obs.tip)
            up = tip.copy()
            up[2] = max(up[2], pre[2])
            task['moves'] = [up, pre]
            task['aim'] = at
            self.trigger = 0.0
        elif kind == 'place' and step['body'] in obs.props and step['onto'] in obs.props:
            offset = np.asarray(obs.props[step['body']]['position_m'], float) - tip
            task['moves'], threaded = carry_path(obs.props, step['body'], step['onto'], offset)
            task['aim'] = task['moves'].pop()
            if threaded:           # along a wire every via point counts, corners too
                task['tolerance'] = min(self.skill.approach_tolerance_m, WIRE_TOLERANCE_M)
        self.task = task
        self.step_id = obs.step_id
        if step.get('clutch_required') and task['retries'] == 0:
            self.recentring = 'press'

    def _touch_goal(self, obs: Observation, step: dict) -> tuple[np.ndarray | None, float]:
        """The centre (world) of the prop the touch step wants, and its radius (m; 0 when
        not round)."""
        names = [step['body']] if step.get('body') else \
            [n for n, p in obs.props.items() if p['role'] == step.get('role')]
        if not names or names[0] not in obs.props:
            return None, 0.0
        prop = obs.props[names[0]]
        radius = prop['radius_m'] if prop['shape'] == 'sphere' else 0.0
        return np.asarray(prop['position_m'], float), float(radius or 0.0)

    def _work(self, obs: Observation) -> tuple[str | None, str | None]:
        """Advance the task; the pedals wanted (left foot, right foot)."""
        task = self.task
        kind = task['kind']
        if self.t_s < task['start_s']:
            return None, None
        if kind == 'scope':
            return self._press_once(SCOPE_PEDAL, obs), None
        if kind == 'centre':
            return self._centre_camera(obs), None
        tip = obs.tip[:3, 3]
        energy = task['energy'] if task['energy'] and (
            not task['moves'] or np.linalg.norm(task['goal'] - tip) < self.skill.energy_early_m) \
            else None
        if task['moves']:
            if self._follow(obs, task['moves'][0],
                            task.get('tolerance', self.skill.approach_tolerance_m)):
                task['moves'].pop(0)
                task['segment'] = None
            return None, energy
        if task['aim'] is None or (energy is not None and energy not in obs.pedals):
            return None, energy                  # the energy pedal first, then the touch
        if task.get('final_s') is None:
            task['final_s'] = self.t_s
            task['budget_s'] = RETRY_AFTER_S + 2.0 * float(
                np.linalg.norm(task['aim'] - tip)) / self.skill.tip_speed_m_s
        near = self._follow(obs, task['aim'], self.skill.grasp_tolerance_m)
        settled = near or self._stalled(tip)
        if kind == 'grasp' and settled and self.trigger < 1.0:
            task['budget_s'] = self.t_s - task['final_s'] + RETRY_AFTER_S
            self.trigger = 1.0
        if kind == 'place' and settled:
            self.trigger = 0.0
        if self.t_s - task['final_s'] > task['budget_s']:
            if kind == 'grasp':
                self.trigger = 0.0
            self._new_task(obs)                  # it did not take: again from a via point
        return None, energy

    def _stalled(self, tip: np.ndarray) -> bool:
        """The tip has moved less than 0.3 mm over the last 0.3 s of working (it is held
        by contact); time spent clutching does not count."""
        history = self.task.setdefault('history', [])
        if history and self.t_s - history[-1][0] > 2.0 * self._dt:
            history.clear()                      # the hands were busy elsewhere
        history.append((self.t_s, tip.copy()))
        while len(history) > 1 and history[1][0] <= self.t_s - 0.3:
            history.pop(0)
        return self.t_s - history[0][0] >= 0.3 and \
            float(np.linalg.norm(history[-1][1] - history[0][1])) < 0.0003

    def _press_once(self, pedal: str, obs: Observation) -> str | None:
        """Press ``pedal`` until it shows pressed, then let go; again after a while."""
        task = self.task
        if pedal in obs.pedals:
            task['pressed_s'] = self.t_s
        pressed = task.get('pressed_s')
        if pressed is None:
            return pedal
        return pedal if self.t_s - pressed > 2.0 * RETRY_AFTER_S else None

    def _centre_camera(self, obs: Observation) -> str | None:
        """Hold the camera pedal and move both hands to bring the prop to the centre."""
        prop = obs.props.get(self.task.get('body') or obs.step.get('body'))
        if prop is None or obs.view is None:
            return None
        if CAMERA_PEDAL in obs.pedals:
            seen = obs.view[:3, :3].T @ (np.asarray(prop['position_m']) - obs.view[:3, 3])
            error = np.array([0.0, seen[1], seen[2]]) / max(seen[0], 1e-3)
            velocity = -CAMERA_HAND_GAIN * error
            speed = np.linalg.norm(velocity)
            if speed > CAMERA_HAND_SPEED_M_S:
                velocity *= CAMERA_HAND_SPEED_M_S / speed
            self.right[:3, 3] += velocity * self._dt
            self.left[:3, 3] += velocity * self._dt
        return CAMERA_PEDAL

    # -- hands --------------------------------------------------------------------------
    def _follow(self, obs: Observation, goal: np.ndarray, tolerance: float) -> bool:
        """Move the tip towards ``goal`` (world) with the skill's speed, overshoot and
        bowed path; True once within ``tolerance``."""
        tip = obs.tip[:3, 3]
        task = self.task
        if task.get('segment') is None or not np.array_equal(task['segment'][0], goal):
            length = float(np.linalg.norm(goal - tip))
            side = np.cross(goal - tip, self.rng.normal(size=3))
            side /= max(np.linalg.norm(side), 1e-9)
            task['segment'] = (goal.copy(), tip.copy(), length, side, False)
        goal0, start, length, side, passed = task['segment']
        error = goal - tip
        distance = float(np.linalg.norm(error))
        if distance < tolerance:
            return True
        aim = goal.copy()
        if length > 0.01:
            along = float((tip - start) @ (goal - start)) / length ** 2
            if not passed and along >= 1.0:
                passed = True
                task['segment'] = (goal0, start, length, side, True)
            if not passed:
                aim = aim + (goal - start) * self.skill.overshoot + \
                    side * (self.skill.path_inefficiency * length * np.sin(np.pi * min(
                        max(along, 0.0), 1.0)))
        self._drive_hand(obs, aim)
        return False

    def _drive_hand(self, obs: Observation, aim: np.ndarray) -> None:
        error = aim - obs.tip[:3, 3]
        distance = float(np.linalg.norm(error))
        if distance < 1e-6 or obs.view is None:
            return
        speed = min(self.skill.tip_speed_m_s, self.skill.approach_gain_per_s * distance)
        velocity_view = obs.view[:3, :3].T @ (error / distance * speed)
        self.right[:3, 3] += velocity_view / self.skill.perceived_scale * self._dt
        strayed = np.linalg.norm(self.right[:3, 3] - self.right_home[:3, 3])
        if strayed > self.skill.hand_radius_m and distance > 0.005 and \
                self.recentring is None:
            self.recentring = 'press'

    def _recentre(self, obs: Observation) -> str | None:
        """The clutch routine: press, bring both hands home, release."""
        if self.recentring == 'press':
            if CLUTCH_PEDAL in obs.pedals:
                self.clutch_presses += 1
                self.recentring = 'moving'
            return CLUTCH_PEDAL
        if self.recentring == 'moving':
            home = True
            for hand, target in ((self.right, self.right_home), (self.left, self.left_home)):
                offset = target[:3, 3] - hand[:3, 3]
                distance = float(np.linalg.norm(offset))
                step = self.skill.recentre_speed_m_s * self._dt
                if distance <= step:
                    hand[:3, 3] = target[:3, 3]
                else:
                    hand[:3, 3] += offset * (step / distance)
                    home = False
            if home:
                self.recentring = 'release'
            return CLUTCH_PEDAL
        if CLUTCH_PEDAL in obs.pedals:
            return None
        self.recentring = None
        if self.task.get('final_s') is not None:
            self.task['final_s'] = self.t_s        # the pause was the clutch, not a miss
        return None

    def step(self, dt: float, obs: Observation) -> Devices:
        """Advance the person by ``dt`` seconds given what they see now."""
        self._dt = dt
        self.t_s += dt
        left_wanted = right_wanted = None
        if self.recentring is not None:
            left_wanted = self._recentre(obs)
        elif obs.state == 'running' and obs.step and obs.tip is not None:
            if obs.step_id != self.step_id:
                self._new_task(obs)
            if self.recentring is None:
                left_wanted, right_wanted = self._work(obs)
            aim = self.task['moves'][0] if self.task['moves'] else self.task['aim']
            off = 0.0 if aim is None else float(np.linalg.norm(aim - obs.tip[:3, 3]))
            self.phase = f"{self.task['kind']}/{len(self.task['moves'])}/" \
                f"{'closed' if self.trigger else 'open'}/{1000 * off:.0f}mm"
        elif obs.state == 'resetting' and obs.withdraw is not None and obs.tip is not None:
            self.task = {'moves': [], 'segment': None}
            self.step_id = ()
            self._follow(obs, obs.withdraw, self.skill.approach_tolerance_m)
            self.phase = 'withdraw'
        for side, wanted in (('left', left_wanted), ('right', right_wanted)):
            self.pedal_feet[side].step(wanted, not self.scripted[side].busy)
            self.scripted[side].step(self.t_s, not self.pedal_feet[side].busy)
        self.left_foot.step(dt)
        self.right_foot.step(dt)
        right = self.right.copy()
        right[:3, 3] += self.rng.normal(0.0, self.skill.tremor_m, 3)
        left = self.left.copy()
        left[:3, 3] += self.rng.normal(0.0, self.skill.tremor_m, 3)
        noise = self.skill.tracker_noise_m
        phase = self.phase if self.recentring is None else f'clutch/{self.recentring}'
        return Devices(right, left, self.trigger, 1.0,
                       transform(None, self.left_foot.position + self.rng.normal(0, noise, 3)),
                       transform(None, self.right_foot.position + self.rng.normal(0, noise, 3)),
                       phase)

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
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from isle_academy_ros.geometry import transform
from isle_academy_ros.pedals.layout import PedalLayout

__all__ = ['Skill', 'Observation', 'Devices', 'FootMotion', 'Trainee']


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


class FootMotion:
    """A sole moving through waypoints (console frame, m) at a steady speed."""

    def __init__(self, rest: np.ndarray, speed_m_s: float) -> None:
        self.position = np.array(rest, dtype=float)
        self.speed = speed_m_s
        self._waypoints: list[np.ndarray] = []

    def go(self, *waypoints) -> None:
        self._waypoints = [np.array(w, dtype=float) for w in waypoints]

    @property
    def arrived(self) -> bool:
        return not self._waypoints

    def step(self, dt: float) -> None:
        budget = self.speed * dt
        while self._waypoints and budget > 0.0:
            delta = self._waypoints[0] - self.position
            distance = float(np.linalg.norm(delta))
            if distance <= budget:
                self.position = self._waypoints.pop(0)
                budget -= distance
            else:
                self.position = self.position + delta * (budget / distance)
                budget = 0.0


class Trainee:
    """The person. Call :meth:`step` at the device rate."""

    def __init__(self, skill: Skill, layout: PedalLayout, right_home: np.ndarray,
                 left_home: np.ndarray) -> None:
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

    # -- feet ---------------------------------------------------------------------------
    def _clutch_step(self, obs: Observation) -> None:
        pedal = self.layout.pedal('clutch')
        above = (*pedal.centre, pedal.top_height_m + 0.03)
        if self.clutch_phase == 'to_pedal' and self.left_foot.arrived:
            self.left_foot.go(pedal.press_point(0.01))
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

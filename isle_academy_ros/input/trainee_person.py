"""The trainee as a whole: :class:`Trainee` holds the person's state and steps their
task plans (:mod:`~isle_academy_ros.input.trainee_plans`), hands
(:mod:`~isle_academy_ros.input.trainee_hands`) and feet
(:mod:`~isle_academy_ros.input.trainee_feet`) at the device rate.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from isle_academy_ros.geometry import transform
from isle_academy_ros.input.skill import Skill
from isle_academy_ros.input.trainee_feet import FootMotion, PedalFoot, ScriptedPress, \
    _ScriptedFoot
from isle_academy_ros.input.trainee_hands import TraineeHands
from isle_academy_ros.input.trainee_io import CLUTCH_PEDAL, Devices, Observation
from isle_academy_ros.input.trainee_plans import TraineePlans
from isle_academy_ros.pedals.layout import PedalLayout

__all__ = ['Trainee']


class Trainee(TraineePlans, TraineeHands):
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
        self.hands = {'right': self.right, 'left': self.left}     # the same arrays
        #: the hand that drives the instrument judged now (its master drives that PSM)
        self.hand = 'right'
        #: each hand's grip: 0 released (jaws open) .. 1 squeezed (closed)
        self.triggers = {'right': 1.0, 'left': 1.0}
        self.holding = {'right': None, 'left': None}   # what each hand's jaws took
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
        self.step_id: tuple = ()
        self.approached = None       # the repetition whose fixture the tip has gone into
        self.switch_pressed_s = None  # when the arm switch was last shown pressed
        self.task: dict = {}
        self.phase = 'idle'

    @property
    def trigger(self) -> float:
        """The grip of the hand that drives the instrument judged now."""
        return self.triggers[self.hand]

    @trigger.setter
    def trigger(self, value: float) -> None:
        self.triggers[self.hand] = value

    def step(self, dt: float, obs: Observation) -> Devices:
        """Advance the person by ``dt`` seconds given what they see now."""
        self._dt = dt
        self.t_s += dt
        left_wanted = right_wanted = None
        if obs.state != 'running':
            self.approached = None
        # The instrument judged now is driven by the master of one hand: the right hand's
        # (MTMR) follows ``drives``, the left hand's the other PSM. Where the step asks for
        # the arm switch, the right hand takes the instrument by it.
        other = None not in (obs.instrument, obs.drives) and obs.drives != obs.instrument
        switching = obs.state == 'running' and other and bool(
            obs.step and obs.step.get('arm_switch_required'))
        if obs.state == 'running' and not switching:
            self.hand = 'left' if other else 'right'
        if not switching:
            self.switch_pressed_s = None
        if self.recentring is not None:
            left_wanted = self._recentre(obs)
        elif switching:            # the right hand drives the other instrument: swap them
            left_wanted = self._switch_arms(obs)
            self.phase = 'arm_switch'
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
        return Devices(right, left, self.triggers['right'], self.triggers['left'],
                       transform(None, self.left_foot.position + self.rng.normal(0, noise, 3)),
                       transform(None, self.right_foot.position + self.rng.normal(0, noise, 3)),
                       phase)

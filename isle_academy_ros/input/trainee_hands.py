"""The trainee's hands: where they rest, driving the instrument tip towards a goal with
the skill's speed, overshoot and bowed path, turning the wrist so the jaws point where a
step asks, and the clutch routine that re-centres them (press the clutch, bring both
hands home and upright, release).
"""
from __future__ import annotations

import numpy as np

from isle_academy_ros.geometry import so3_exp, so3_log, transform
from isle_academy_ros.input.trainee_io import CLUTCH_PEDAL, Observation

__all__ = ['TraineeHands', 'HAND_HOMES_M', 'hand_homes_from_parameters']

#: Where the person's hands rest (m, ``HRSV``) unless ``<side>_hand_home_m`` says otherwise.
HAND_HOMES_M = {'right': (0.35, -0.12, -0.25), 'left': (0.35, 0.12, -0.25)}

#: Turning the jaws towards a direction: the turn rate (rad/s) per rad still to turn (the
#: skill's ``wrist_speed_rad_s`` caps it), and how fast (rad/s) a clutched hand turns back
#: upright.
WRIST_GAIN_PER_S = 3.0
RECENTRE_TURN_RAD_S = 1.5


def hand_homes_from_parameters(get) -> dict[str, np.ndarray]:
    """T_HRSV_hand (4×4) of each hand at rest, from ``<side>_hand_home_m``."""
    return {side: transform(None, get(f'{side}_hand_home_m', list(home)))
            for side, home in HAND_HOMES_M.items()}


class TraineeHands:
    """The hand motions of :class:`~isle_academy_ros.input.trainee_person.Trainee` (a
    mixin: the state is the trainee's)."""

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
        hand = self.hands[self.hand]
        hand[:3, 3] += velocity_view / self.skill.perceived_scale * self._dt
        home = self.right_home if self.hand == 'right' else self.left_home
        strayed = np.linalg.norm(hand[:3, 3] - home[:3, 3])
        if strayed > self.skill.hand_radius_m and distance > 0.005 and \
                self.recentring is None:
            self.recentring = 'press'

    def _turn_wrist(self, obs: Observation, axis: np.ndarray) -> float:
        """Turn the hand driving the instrument so that the jaws (the tip's z axis) come to
        point along ``axis`` (world, unit): the master's rotation in ``HRSV`` turns the
        instrument by the same rotation in the view (docs/interfaces.md, the teleop
        mapping), so the turn seen in the view is made with the hand, by the shortest way
        (the roll about the jaws is left as it is). Returns the angle (rad) still to
        turn."""
        jaws = obs.tip[:3, 2]
        across = np.cross(jaws, axis)
        angle = float(np.arctan2(np.linalg.norm(across), float(jaws @ axis)))
        if angle < 1e-3 or obs.view is None:
            return angle
        if np.linalg.norm(across) < 1e-9:          # opposite: any axis across the jaws
            across = np.cross(jaws, obs.tip[:3, 0])
        rate = min(self.skill.wrist_speed_rad_s, WRIST_GAIN_PER_S * angle)
        turn = across / np.linalg.norm(across) * rate * self._dt
        hand = self.hands[self.hand]
        hand[:3, :3] = so3_exp(obs.view[:3, :3].T @ turn) @ hand[:3, :3]
        return angle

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
                back = so3_log(target[:3, :3] @ hand[:3, :3].T)
                turn = RECENTRE_TURN_RAD_S * self._dt
                if np.linalg.norm(back) <= turn:
                    hand[:3, :3] = target[:3, :3]
                else:
                    hand[:3, :3] = so3_exp(back * (turn / np.linalg.norm(back))) @ hand[:3, :3]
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

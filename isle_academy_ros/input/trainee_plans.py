"""The trainee's task planning: the plan of each awaited step (via points, aim, the
direction to turn the jaws to, energy pedal, retries) and working through it, the camera
centring and the scope press.
"""
from __future__ import annotations

import numpy as np

from isle_academy_ros.geometry import so3_exp
from isle_academy_ros.input.trainee_io import ARM_SWITCH_PEDAL, CAMERA_PEDAL, SCOPE_PEDAL, \
    Observation
from isle_academy_ros.input.trainee_tasks import carry_path, grasp_points, touch_path
from isle_academy_ros.pedals.layout import ENERGY_PEDALS

__all__ = ['TraineePlans', 'RETRY_AFTER_S', 'TOUCH_DEPTH_M', 'WIRE_TOLERANCE_M',
           'LET_GO_LIFT_M', 'LET_GO_SPEED_M_S', 'CAMERA_HAND_GAIN', 'CAMERA_HAND_SPEED_M_S']

#: A step that has not completed this long (s) after the trainee's last move is retried.
RETRY_AFTER_S = 1.5

#: How far (m) past a round target's surface the tip aims to touch it.
TOUCH_DEPTH_M = 0.002

#: How close (m) a carried ring must pass each via point along a wire it is threaded on.
WIRE_TOLERANCE_M = 0.0012

#: A handover: how far (m, in world, straight up) the instrument that let go of the object
#: draws back before the other carries it off, and how fast (m/s at the tip).
LET_GO_LIFT_M = 0.03
LET_GO_SPEED_M_S = 0.03

#: Camera centring: hand speed (m/s) per unit of tan(angle off the view axis), and cap.
CAMERA_HAND_GAIN = 0.3
CAMERA_HAND_SPEED_M_S = 0.06


#: The steps that move the tip (the others move only the camera).
_TIP_STEPS = ('touch', 'grasp', 'place', 'reach')
#: The props a step of each kind needs to be planned (the keys of the step naming them).
_OBJECTS_OF = {'grasp': ('body',), 'place': ('body', 'onto')}


class TraineePlans:
    """The step plans of :class:`~isle_academy_ros.input.trainee_person.Trainee` (a mixin:
    the state is the trainee's)."""

    def _new_task(self, obs: Observation) -> None:
        """Plan the awaited step (a new one, or a retry of the same)."""
        step, tip = obs.step, obs.tip[:3, 3]
        kind = step['kind']
        same_step = self.step_id == obs.step_id
        # A step planned before its object could be seen (the status of a repetition
        # arrived before its scene: between repetitions the scene is empty) is planned
        # again once it can: that is no retry, and the step's start is not repeated.
        replan = same_step and self.task.get('unseen', False)
        retries = self.task.get('retries', 0) if replan else \
            self.task.get('retries', -1) + 1 if same_step else 0
        task = {'kind': kind, 'start_s': self.task['start_s'] if replan else
                self.t_s + self.skill.hesitation_s, 'moves': [], 'aim': None,
                'retries': retries, 'energy': None, 'axis': None}
        # The way into the fixture (the scenario's approach) is taken by the repetition's
        # first step that moves the tip; steps of the camera alone (centre, scope) do not.
        first = self.approached != obs.step_id[0] and task['retries'] == 0
        if step.get('tool_axis_within_deg') is not None and obs.approach_axis is not None:
            task['axis'] = self._aimed_axis(obs.approach_axis)
        if kind in ('touch', 'reach'):
            goal, radius = self._touch_goal(obs, step)
            task['unseen'] = goal is None
            # From a marker just reached (the instrument placed) the tip goes straight on.
            placed = not same_step and self.task.get('kind') == 'reach' and \
                self.step_id[:1] == obs.step_id[:1]
            if goal is not None:
                task['moves'] = [] if placed else touch_path(obs.tip, goal, obs.approach, first)
                direction = goal - (task['moves'][-1] if task['moves'] else tip)
                direction /= max(np.linalg.norm(direction), 1e-9)
                # Aim just under the surface (a touch, not a push), plus the skill's push;
                # a marker is reached at its centre.
                depth = min(radius, TOUCH_DEPTH_M) - radius + self.skill.push_m
                task['aim'] = goal + (0.0 if kind == 'reach' else depth) * direction
                task['goal'] = goal
            if step.get('energy_pedal') and goal is not None:
                wrong = [p for p in ENERGY_PEDALS if p != step['energy_pedal']]
                mistaken = task['retries'] == 0 and \
                    self.rng.random() < self.skill.pedal_mistake_rate
                task['energy'] = wrong[self.rng.integers(len(wrong))] if mistaken else \
                    step['energy_pedal']
        elif any(step[key] not in obs.props for key in _OBJECTS_OF.get(kind, ())):
            task['unseen'] = True
        elif kind == 'grasp':
            # the other hand's instrument holds it (a handover): taken as it is turned now
            other = 'left' if self.hand == 'right' else 'right'
            pre, at = grasp_points(obs.props[step['body']], obs.tip,
                                   tilted=self.holding[other] == step['body'])
            up = tip.copy()
            up[2] = max(up[2], pre[2])
            task['moves'] = [up, pre]
            task['aim'] = at
            self.trigger = 0.0
            self.holding[self.hand] = None
        elif kind == 'place':
            offset = np.asarray(obs.props[step['body']]['position_m'], float) - tip
            task['moves'], threaded = carry_path(obs.props, step['body'], step['onto'], offset)
            task['aim'] = task['moves'].pop()
            if threaded:           # along a wire every via point counts, corners too
                task['tolerance'] = min(self.skill.approach_tolerance_m, WIRE_TOLERANCE_M)
        if kind in _TIP_STEPS and not task.get('unseen', False):
            self.approached = obs.step_id[0]
        self.task = task
        self.step_id = obs.step_id
        if step.get('clutch_required') and task['retries'] == 0 and not replan:
            self.recentring = 'press'

    def _aimed_axis(self, axis: np.ndarray) -> np.ndarray:
        """Where the person means the jaws to point for ``axis``: off it by the skill's
        aiming error (a new one each try), about a random direction across it."""
        across = np.cross(axis, self.rng.normal(size=3))
        across /= max(np.linalg.norm(across), 1e-9)
        error = np.radians(abs(self.rng.normal(0.0, self.skill.wrist_error_deg)))
        return so3_exp(across * error) @ np.asarray(axis, float)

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
        if self.task.get('unseen'):
            self._new_task(obs)                  # look again for the step's object
            if self.task.get('unseen'):
                return None, None
        task = self.task
        kind = task['kind']
        if self.t_s < task['start_s']:
            return None, None
        if kind == 'scope':
            return self._press_once(SCOPE_PEDAL, obs), None
        if kind == 'centre':
            return self._centre_camera(obs), None
        if kind == 'place' and not self._let_go(obs):
            return None, None
        tip = obs.tip[:3, 3]
        if task['axis'] is not None:
            self._turn_wrist(obs, task['axis'])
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
            self.holding[self.hand] = obs.step['body']
        if kind == 'place' and settled:
            self.trigger = 0.0
            self.holding[self.hand] = None
        if self.t_s - task['final_s'] > task['budget_s']:
            if kind == 'grasp':
                self.trigger = 0.0
                self.holding[self.hand] = None
            self._new_task(obs)                  # it did not take: again from a via point
        return None, energy

    def _let_go(self, obs: Observation) -> bool:
        """A handover: before the instrument judged now carries the object off, the other
        hand, whose instrument still holds it, opens its grip and draws its instrument
        straight up (through the view, as the person sees it) by :data:`LET_GO_LIFT_M`;
        True once it has (at once when the other hand holds nothing of the step's)."""
        other = 'left' if self.hand == 'right' else 'right'
        task = self.task
        if self.holding[other] == obs.step['body']:
            self.triggers[other], self.holding[other] = 0.0, None
            task['let_go'] = LET_GO_LIFT_M
        remaining = task.get('let_go', 0.0)
        if remaining <= 0.0 or obs.view is None:
            return remaining <= 0.0
        rise = min(remaining, LET_GO_SPEED_M_S * self._dt)
        up_view = obs.view[:3, :3].T @ np.array([0.0, 0.0, rise])
        self.hands[other][:3, 3] += up_view / self.skill.perceived_scale
        task['let_go'] = remaining - rise
        return False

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

    def _switch_arms(self, obs: Observation) -> str | None:
        """The right hand drives another instrument than the scenario's: press the arm
        switch until it shows pressed and let go; press again if the right hand is still
        not shown following the scenario's instrument a while later."""
        if ARM_SWITCH_PEDAL in obs.pedals:
            self.switch_pressed_s = self.t_s
        pressed = self.switch_pressed_s
        return ARM_SWITCH_PEDAL if pressed is None or \
            self.t_s - pressed > 2.0 * RETRY_AFTER_S else None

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

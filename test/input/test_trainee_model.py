"""The scripted trainee: drives the tip through each step's via points with its hands,
re-centres with the clutch, works the energy pedals, and its skill model and practice."""
from pathlib import Path

import numpy as np
import pytest

from isle_academy_ros.geometry import transform
from isle_academy_ros.input.skill import TRAITS, Skill, practised_level, skill_for_level
from isle_academy_ros.input.trainee import FootMotion, Observation, Trainee
from isle_academy_ros.pedals.layout import load_pedal_layout

LAYOUT = load_pedal_layout(Path(__file__).resolve().parents[2] / 'config' / 'pedals.yaml')
DT = 1.0 / 90.0
QUIET = Skill(tremor_m=0.0, tracker_noise_m=0.0)


def make(skill=QUIET):
    return Trainee(skill, LAYOUT, transform(None, [0.35, -0.12, -0.25]),
                   transform(None, [0.35, 0.12, -0.25]))


class PerfectConsole:
    """A perfect teleop loop with the camera view axes equal to world's: the tip moves by
    scale × the hand's motion unless clutched; a pedal is down while a sole is below its
    press height over it; a touch (or reach) step completes when the tip is within
    ``reach_m`` of its target with the energy pedal it names (if any) down. With an
    ``instrument``, the right hand drives ``drives`` and the left hand the other one (the
    arm switch swaps them); the tip is the instrument's."""

    def __init__(self, trainee, props, steps, scale=0.2, reach_m=0.007, floor_z=None,
                 approach=(0.0, 0.0, 0.03), instrument=None, drives=None):
        self.trainee, self.props, self.steps = trainee, props, steps
        self.instrument, self.drives = instrument, drives
        self.approach = np.array(approach, float)
        self.floor_z = floor_z           # the tip cannot go below it (a table)
        self.scale, self.reach = scale, reach_m
        self.tip = np.zeros(3)
        self.hand = trainee.right[:3, 3].copy()
        self.left = trainee.left[:3, 3].copy()
        self.pressed, self.history, self.index = frozenset(), [], 0

    def observation(self):
        if self.index >= len(self.steps):
            return Observation('passed', pedals=self.pressed)
        return Observation('running', self.steps[self.index], (1, self.index + 1),
                           transform(None, self.tip), np.eye(4), self.props,
                           self.approach, pedals=self.pressed, instrument=self.instrument,
                           drives=self.drives)

    def run(self, seconds):
        for _ in range(int(seconds / DT)):
            devices = self.trainee.step(DT, self.observation())
            new_hand, new_left = devices.right_hand[:3, 3], devices.left_hand[:3, 3]
            moved = new_hand - self.hand if self.drives == self.instrument else \
                new_left - self.left
            if 'clutch' not in self.pressed:
                self.tip = self.tip + self.scale * moved
                if self.floor_z is not None:
                    self.tip[2] = max(self.tip[2], self.floor_z)
            self.hand, self.left = new_hand.copy(), new_left.copy()
            down = set()
            for sole in (devices.left_sole, devices.right_sole):
                x, y, z = sole[:3, 3]
                pedal = LAYOUT.pedal_containing(x, y)
                if pedal is not None and z < pedal.press_height_m:
                    down.add(pedal.name)
            if 'arm_switch' in down - self.pressed:      # swaps the masters' arms
                self.drives = 'PSM1' if self.drives == 'PSM2' else 'PSM2'
            self.pressed = frozenset(down)
            self.history.append((self.index, self.tip.copy(), self.pressed))
            if self.index < len(self.steps):
                step = self.steps[self.index]
                if step['kind'] == 'centre':       # the view is centred at once
                    self.index += 1
                    continue
                name = step['body'] or next((n for n, p in self.props.items()
                                             if p['role'] == step.get('role')), None)
                if name not in self.props:
                    continue                       # nothing to touch in the scene yet
                goal = np.asarray(self.props[name]['position_m'])
                energy = step.get('energy_pedal')
                if np.linalg.norm(self.tip - goal) < self.reach and \
                        (energy is None or energy in self.pressed):
                    self.index += 1
        return self


def ball(x, y, z):
    return {'role': 'target', 'shape': 'sphere', 'radius_m': 0.006, 'position_m': [x, y, z]}


def touch(body, **extra):
    return {'kind': 'touch', 'body': body, 'role': None, **extra}


def test_the_trainee_touches_each_target_in_turn_and_clutches_when_the_hand_strays():
    props = {'a': ball(0.02, 0.0, 0.0), 'b': ball(0.06, 0.03, 0.0)}
    console = PerfectConsole(make(Skill(tremor_m=0.0, tracker_noise_m=0.0,
                                        hand_radius_m=0.08)),
                             props, [touch('a'), touch('b')]).run(40.0)
    assert console.index == 2, 'both targets touched'
    assert console.trainee.clutch_presses >= 1
    first = [tip for index, tip, _ in console.history if index == 0]
    assert max(np.linalg.norm(tip - [0.0, 0.0, 0.03]) for tip in first[:1]) < 0.04
    assert any(np.linalg.norm(tip - [0.0, 0.0, 0.03]) < 0.004 for tip in first), \
        'the first step goes through the approach point'


def test_the_way_in_is_taken_by_the_first_step_that_moves_the_tip_not_by_a_camera_step():
    # Wrist Articulation 2: centre the view on the ball, then touch it; the touch is the
    # repetition's second step, yet the first to move the tip, so it goes in by the
    # approach (here off to the side, where the way up and across would not pass).
    approach = (0.03, -0.03, 0.04)
    centre = {'kind': 'centre', 'body': 'a', 'role': None, 'within_deg': 8.0}
    console = PerfectConsole(make(), {'a': ball(0.02, 0.0, 0.0)}, [centre, touch('a')],
                             approach=approach).run(20.0)
    assert console.index == 2
    assert any(np.linalg.norm(tip - approach) < 0.004 for _, tip, _ in console.history)
    # a second touch in the same repetition goes up and across, not by the way in again
    again = PerfectConsole(make(), {'a': ball(0.02, 0.0, 0.0), 'b': ball(0.0, 0.02, 0.0)},
                           [touch('a'), touch('b')], approach=approach).run(30.0)
    assert again.index == 2
    second = [tip for index, tip, _ in again.history if index == 1]
    assert second and min(np.linalg.norm(tip - approach) for tip in second) > 0.01


def test_an_energy_touch_waits_for_its_pedal_and_the_pedal_is_let_go_afterwards():
    props = {'a': ball(0.02, 0.0, 0.0)}
    console = PerfectConsole(make(), props, [touch('a', energy_pedal='bicoag')]).run(20.0)
    assert console.index == 1
    near = [pressed for _, tip, pressed in console.history
            if np.linalg.norm(tip - [0.02, 0.0, 0.0]) < 0.007]
    assert near and 'bicoag' in near[0], 'the pedal is down before the tip reaches the target'
    assert 'bicoag' not in console.history[-1][2], 'released after the step'


def test_a_trainee_who_mistakes_the_pedal_corrects_it_on_the_retry():
    props = {'a': ball(0.02, 0.0, 0.0)}
    skill = Skill(tremor_m=0.0, tracker_noise_m=0.0, pedal_mistake_rate=1.0)
    console = PerfectConsole(make(skill), props, [touch('a', energy_pedal='coag')]).run(30.0)
    pressed = [p for _, _, p in console.history if p]
    assert pressed[0] and 'coag' not in pressed[0], 'the wrong energy pedal first'
    assert console.index == 1, 'then the right one, and the touch counts'


def test_a_step_asking_for_the_arm_switch_has_it_pressed_first_and_the_right_hand_drives():
    console = PerfectConsole(make(), {'a': ball(0.02, 0.0, 0.0)},
                             [touch('a', arm_switch_required=True)],
                             instrument='PSM2', drives='PSM1').run(20.0)
    assert console.index == 1 and console.drives == 'PSM2'
    presses = [k for k, (_, _, pressed) in enumerate(console.history) if 'arm_switch' in pressed]
    assert presses and presses[-1] - presses[0] < len(presses) + 1, 'pressed once'
    before = [tip for _, tip, _ in console.history[:presses[0]]]
    assert before and max(np.linalg.norm(tip) for tip in before) == 0.0, \
        'the hands hold still while it drives the other instrument'


def test_a_step_on_the_other_instrument_is_done_by_the_left_hand_without_the_arm_switch():
    """The right master drives PSM1, the step is judged on PSM2: the left hand, whose
    master drives PSM2, does it; the right hand stays and no arm switch is pressed."""
    trainee = make()
    right = trainee.right[:3, 3].copy()
    console = PerfectConsole(trainee, {'a': ball(0.02, 0.0, 0.0)}, [touch('a')],
                             instrument='PSM2', drives='PSM1').run(20.0)
    assert console.index == 1 and console.drives == 'PSM1'
    assert not [p for _, _, p in console.history if 'arm_switch' in p]
    np.testing.assert_allclose(trainee.right[:3, 3], right)
    assert np.linalg.norm(trainee.left[:3, 3] - trainee.left_home[:3, 3]) > 0.05


def test_after_a_reach_the_next_touch_goes_straight_on_from_the_marker():
    marker = {'role': 'marker', 'shape': 'sphere', 'radius_m': 0.005,
              'position_m': [0.02, 0.0, 0.02]}
    reach = {'kind': 'reach', 'body': 'spot', 'role': None, 'within_m': 0.006}
    console = PerfectConsole(make(), {'spot': marker, 'a': ball(0.02, 0.0, 0.0)},
                             [reach, touch('a')]).run(20.0)
    assert console.index == 2
    second = [tip for index, tip, _ in console.history if index == 1]
    assert second and max(tip[2] for tip in second) < second[0][2] + 0.001, \
        'not up and across: on down from where the marker was reached'


def test_the_trainee_keeps_still_while_nothing_runs():
    trainee = make()
    before = trainee.right.copy()
    devices = trainee.step(DT, Observation('waiting'))
    np.testing.assert_allclose(devices.right_hand, before)


def test_a_foot_moves_through_its_waypoints_at_its_speed():
    foot = FootMotion(np.zeros(3), speed_m_s=1.0)
    foot.go((0.1, 0.0, 0.0), (0.1, 0.1, 0.0))
    foot.step(0.15)
    np.testing.assert_allclose(foot.position, [0.1, 0.05, 0.0], atol=1e-12)
    foot.step(1.0)
    assert foot.arrived


def test_the_skill_level_moves_every_trait_from_novice_to_expert():
    novice, expert = skill_for_level(0.0), skill_for_level(1.0)
    for name, (at_novice, at_expert) in TRAITS.items():
        assert getattr(novice, name) == pytest.approx(at_novice)
        assert getattr(expert, name) == pytest.approx(at_expert)
    assert expert.tremor_m < novice.tremor_m and expert.tip_speed_m_s > novice.tip_speed_m_s
    assert expert.hesitation_s == 0.0 and expert.pedal_mistake_rate == 0.0
    with pytest.raises(ValueError, match='skill level'):
        skill_for_level(1.5)


def test_practice_closes_the_gap_to_expert_run_by_run():
    levels = [practised_level(0.2, run, 0.35) for run in (1, 2, 3, 4)]
    assert levels[0] == pytest.approx(0.2)
    assert all(a < b for a, b in zip(levels, levels[1:]))
    assert 1.0 - levels[2] == pytest.approx(0.8 * np.exp(-0.7))
    assert practised_level(1.0, 5, 0.35) == 1.0
    with pytest.raises(ValueError, match='practice run'):
        practised_level(0.5, 0, 0.35)


def test_a_novice_takes_longer_and_wanders_more_than_an_expert():
    props = {'a': ball(0.03, 0.02, 0.0)}
    steps = {}
    for level in (0.0, 1.0):
        skill = skill_for_level(level, Skill(tracker_noise_m=0.0, seed=3))
        console = PerfectConsole(make(skill), props, [touch('a')]).run(40.0)
        done = next(i for i, (index, _, _) in enumerate(console.history) if index == 1)
        path = sum(np.linalg.norm(b[1] - a[1]) for a, b in zip(console.history[:done],
                                                              console.history[1:done + 1]))
        steps[level] = (done * DT, path)
    assert steps[0.0][0] > steps[1.0][0] and steps[0.0][1] > steps[1.0][1]


def test_a_late_tick_advances_the_person_by_the_time_that_passed_up_to_a_limit():
    from isle_academy_ros.input.trainee_io import MAX_TICK_S, tick_seconds
    nominal = 1.0 / 90.0
    assert tick_seconds(None, 5_000_000, nominal) == nominal          # the first tick
    assert tick_seconds(0, 33_000_000, nominal) == pytest.approx(0.033)   # two ticks missed
    assert tick_seconds(0, 2_000_000_000, nominal) == MAX_TICK_S      # a 2 s stall
    assert tick_seconds(7, 7, nominal) == nominal                    # the clock stood still
    assert tick_seconds(9_000_000, 1_000, nominal) == nominal        # the simulation restarted



def test_a_step_announced_before_its_scene_is_planned_once_the_target_can_be_seen():
    # Between repetitions the scene is empty; under load the next repetition's status
    # reached the trainee before its scene, and the trainee waited for ever (seen in CI).
    props = {'a': ball(0.02, 0.0, 0.0)}
    trainee = make()
    for step in (touch('a'), touch(None, role='target')):
        console = PerfectConsole(trainee, {}, [step])
        console.run(1.0)
        assert console.index == 0
        console.props = props                     # the scene arrives
        console.run(20.0)
        assert console.index == 1, f'{step} was never touched'
        assert trainee.task['retries'] == 0, 'seeing the target late is no retry'
        trainee = make()


def test_grasp_and_place_steps_wait_for_their_objects_too():
    trainee = make()
    tip = transform(None, [0.0, 0.0, 0.03])
    grasp = {'kind': 'grasp', 'body': 'ring', 'role': None}
    trainee.step(DT, Observation('running', grasp, (1, 1), tip, np.eye(4), {}))
    assert trainee.task['aim'] is None
    ring = {'role': 'object', 'shape': 'ring', 'radius_m': 0.01, 'thickness_m': 0.003,
            'position_m': [0.02, 0.0, 0.0]}
    for _ in range(int(trainee.skill.hesitation_s / DT) + 3):
        trainee.step(DT, Observation('running', grasp, (1, 1), tip, np.eye(4), {'ring': ring}))
    assert trainee.task['aim'] is not None, 'the grasp is planned once the ring is seen'


def test_the_trainee_turns_the_jaws_to_the_way_in_through_the_view_at_its_wrist_speed():
    """A perfect orientation loop, the view turned against world: the instrument turns by
    the hand's rotation as seen in the view (R_tip = R_view R_hand R_hand0ᵀ R_viewᵀ
    R_tip0). A touch that judges the tool axis turns the jaws towards the way in, never
    faster than the skill's wrist speed, and stops within its aiming error; one that does
    not judge it leaves the wrist alone."""
    from isle_academy_ros.geometry import rot_x, rot_y, rot_z, rotation_angle

    def run(step, seconds=4.0):
        trainee = make()
        view = transform(rot_z(0.7) @ rot_x(0.3), [0.0, 0.0, 0.1])
        tip0 = rot_x(np.pi)                              # jaws straight down
        axis = rot_y(np.radians(40.0)) @ np.array([0.0, 0.0, -1.0])
        hand0, jaws = trainee.right[:3, :3].copy(), []
        tip = tip0
        for _ in range(int(seconds / DT)):
            obs = Observation('running', step, (1, 1), transform(tip, [0.0, 0.0, 0.05]), view,
                              {'a': ball(0.0, 0.0, -0.1)}, None, pedals=frozenset(),
                              approach_axis=axis)
            devices = trainee.step(DT, obs)
            turn = devices.right_hand[:3, :3] @ hand0.T
            tip = view[:3, :3] @ turn @ view[:3, :3].T @ tip0
            jaws.append(tip[:, 2].copy())
        return np.array(jaws), axis, trainee

    jaws, axis, trainee = run(touch('a', tool_axis_within_deg=15.0))
    rates = np.degrees(np.arccos(np.clip(np.sum(jaws[1:] * jaws[:-1], axis=1), -1, 1))) / DT
    assert rates.max() <= np.degrees(trainee.skill.wrist_speed_rad_s) + 1e-6
    off = np.degrees(np.arccos(np.clip(jaws[-1] @ axis, -1, 1)))
    assert off < 3.0 * trainee.skill.wrist_error_deg + 0.5, off
    start = np.degrees(np.arccos(jaws[0] @ axis))
    assert start > 35.0
    # the shortest way: the jaws' path is no longer than the angle they closed
    assert rates.sum() * DT < 1.02 * (start - off), (rates.sum() * DT, start - off)

    still, _, trainee = run(touch('a'))
    assert np.allclose(still, still[0]) and rotation_angle(trainee.right[:3, :3]) == 0.0


def test_a_clutched_trainee_turns_its_hands_back_upright_with_them_home():
    from isle_academy_ros.geometry import rot_y, rotation_angle
    trainee = make()
    trainee.right[:3, :3] = rot_y(0.8)
    trainee.right[:3, 3] += [0.05, 0.0, 0.0]
    trainee.recentring = 'press'
    home = trainee.right_home
    for _ in range(int(3.0 / DT)):
        trainee.step(DT, Observation('running', touch('a'), (1, 1), np.eye(4), np.eye(4),
                                     {'a': ball(0.0, 0.0, 0.0)}, pedals=frozenset({'clutch'})))
    assert trainee.recentring == 'release'
    assert rotation_angle(trainee.right[:3, :3] @ home[:3, :3].T) < 1e-9
    assert np.allclose(trainee.right[:3, 3], home[:3, 3])


def test_a_ring_held_tilted_is_taken_at_its_rim_in_its_own_plane():
    """The rim the jaws aim at lies in the ring's plane: flat, at the centre's height on
    the side the jaws point away from; taken as it is turned (a ring held tilted in the
    other instrument's jaws), on the tilted circle, not at the centre's height."""
    from isle_academy_ros.geometry import rot_x, rotation_to_quaternion
    from isle_academy_ros.input.trainee_tasks import GRASP_DEPTH_M, grasp_points
    tip = transform(None, (0.0, -0.05, 0.05))
    tip[:3, :3] = rot_x(np.radians(135.0))       # the jaws point down and towards -y
    jaws = tip[:3, 2]
    tilt = rot_x(np.radians(30.0))               # its +y side (the one taken) 30° up
    ring = {'position_m': [0.0, 0.0, 0.0], 'radius_m': 0.015,
            'orientation_xyzw': list(rotation_to_quaternion(tilt))}
    _, flat = grasp_points(ring, tip)
    np.testing.assert_allclose(flat - GRASP_DEPTH_M * jaws, [0.0, 0.015, 0.0], atol=1e-12)
    pre, held = grasp_points(ring, tip, tilted=True)
    rim = held - GRASP_DEPTH_M * jaws
    assert abs(float(rim @ tilt[:, 2])) < 1e-12, 'in the ring plane'
    assert np.linalg.norm(rim) == pytest.approx(0.015)
    assert rim[2] == pytest.approx(0.015 * np.sin(np.radians(30.0)))
    np.testing.assert_allclose(held - pre, 0.025 * jaws, atol=1e-12)

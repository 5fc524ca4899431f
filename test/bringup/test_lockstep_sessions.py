"""Headless lockstep sessions (the graph's cores in one process): the expert passes, the
expert outscores the novice on every scenario, and the session is the graph's session
(same scenario events, same scoring rules)."""
import os

import pytest

from isle_academy_ros.scenarios.definition import list_scenarios, load_scenario
from isle_academy_ros.scenarios.placement import scene_for_repetition
from isle_academy_ros.bringup.lockstep import SessionSetup, run_session
from isle_academy_ros.input.trainee import Trainee
from isle_academy_ros.study.session_pool import run_all
from ros_harness import REPO
from wrist import closest_tip_approach_m, farthest_tip_m, jaws_turn_deg

pytestmark = pytest.mark.slow

SCENARIOS = list_scenarios(REPO / 'config' / 'scenarios')
NOVICE_LEVEL = 0.1
#: The novice's time limit here (s, simulated): a novice who has not finished by then fails
#: and scores 0, which the expert still has to beat. Without it the three novices who get
#: stuck (a ring knocked off its stand or wedged on the wire) would run to their files'
#: 240-360 s, slower than real time in their costly contacts, for most of this test's time.
NOVICE_TIME_LIMIT_S = 100.0
#: As through the graph: an expert loses only a few points.
EXPERT_MINIMUM_TOTAL = 70.0


def test_a_headless_expert_session_passes_with_every_metric_scored():
    final = run_session(SessionSetup('wrist_articulation_1', level=1.0))
    assert final['state'] == 'passed' and final['repetitions_completed'] == 3
    assert final['total'] >= 70.0
    assert {m['name'] for m in final['metrics']} >= {'time', 'economy_of_motion',
                                                     'tip_path_length'}
    assert {p['name'] for p in final['penalties']} >= {
        'instrument_collisions', 'excessive_force', 'instruments_out_of_view',
        'master_workspace_range', 'drops', 'missed_targets', 'misapplied_energy'}
    assert 10.0 < final['session_s'] < 120.0


@pytest.fixture(scope='module')
def expert_and_novice():
    """Final breakdowns of an expert and a novice on every scenario, two at a time."""
    setups = [SessionSetup(name, level=level, seed=11,
                           time_limit_s=None if level == 1.0 else NOVICE_TIME_LIMIT_S)
              for name in SCENARIOS for level in (1.0, NOVICE_LEVEL)]
    finals = list(run_all(run_session, setups, jobs=max(1, min(2, os.cpu_count() or 1))))
    return {(s.scenario, s.level): f for s, f in zip(setups, finals)}


@pytest.mark.timeout(3600)
@pytest.mark.parametrize('scenario', SCENARIOS)
def test_the_expert_outscores_the_novice(expert_and_novice, scenario):
    expert = expert_and_novice[scenario, 1.0]
    novice = expert_and_novice[scenario, NOVICE_LEVEL]
    print(f"{scenario}: expert {expert['total']:.1f} ({expert['state']}), "
          f"novice {novice['total']:.1f} ({novice['state']})")
    # the assertions the graph test makes of its experts, here for every scenario
    assert expert['state'] == 'passed'
    assert expert['repetitions_completed'] == expert['repetitions']
    assert expert['total'] >= EXPERT_MINIMUM_TOTAL
    assert expert['total'] > novice['total']


@pytest.mark.parametrize('scenario', ['wrist_articulation_1', 'wrist_articulation_2'])
def test_wrist_articulation_is_done_with_the_wrist(monkeypatch, scenario):
    """Each repetition tilts the cube another way and its touches count only with the jaws
    within 15° of the way in: the expert's jaws turn by 45° and more over the run, and a
    trainee whose hand never turns does not finish."""
    joints = []
    final = run_session(SessionSetup(scenario, level=1.0),
                        on_joints=lambda arm, q, t: joints.append(q) if arm == 'PSM1' else None)
    assert final['state'] == 'passed' and final['total'] >= EXPERT_MINIMUM_TOTAL
    turned = jaws_turn_deg(joints)
    print(f"{scenario}: the expert's jaws turned through {turned:.1f}°")
    assert turned >= 45.0
    if scenario == 'wrist_articulation_2':
        ball = far_ball()
        assert closest_tip_approach_m(joints, ball.position_m) < ball.radius_m + 0.003

    monkeypatch.setattr(Trainee, '_turn_wrist', lambda self, obs, axis: 0.0)
    stiff = run_session(SessionSetup(scenario, level=1.0, time_limit_s=30.0))
    assert stiff['state'] == 'failed' and stiff['repetitions_completed'] == 0
    assert stiff['reason'] == 'time limit exceeded'


def far_ball():
    """Wrist Articulation 2's ball in its first repetition (placed far off to the side)."""
    definition = load_scenario(REPO / 'config' / 'scenarios' / 'wrist_articulation_2.yaml')
    return scene_for_repetition(definition, 0).prop('low_ball')


def never_clutches(self, obs):
    self.recentring = None
    return None


def test_on_wrist_articulation_2_the_ball_is_found_with_the_camera_and_reached_with_the_clutch(
        monkeypatch):
    """The first cube stands far off to the side: a trainee that never presses the camera
    pedal does not finish, and one that never clutches does not get its tip within 4 cm of
    the ball (the masters' workspace ends first), so neither completes a repetition."""
    with monkeypatch.context() as patch:
        patch.setattr(Trainee, '_centre_camera', lambda self, obs: None)
        blind = run_session(SessionSetup('wrist_articulation_2', level=1.0, time_limit_s=30.0))
    assert blind['state'] == 'failed' and blind['repetitions_completed'] == 0
    assert blind['reason'] == 'time limit exceeded'

    monkeypatch.setattr(Trainee, '_recentre', never_clutches)
    joints = []
    stuck = run_session(SessionSetup('wrist_articulation_2', level=1.0, time_limit_s=30.0),
                        on_joints=lambda arm, q, t: joints.append(q) if arm == 'PSM1' else None)
    assert stuck['state'] == 'failed' and stuck['repetitions_completed'] == 0
    closest = closest_tip_approach_m(joints, far_ball().position_m)
    print(f'without the clutch the tip came no closer to the ball than {100 * closest:.1f} cm')
    assert closest > 0.04


@pytest.mark.parametrize('scenario', ['roller_coaster_2', 'sea_spikes_2'])
def test_the_ring_goes_on_only_after_the_camera_and_the_clutch(scenario, monkeypatch):
    """With the ring held, the view is centred on where it goes (the wire's top marker, a
    spike; off the view axis when the step starts), then the hands re-centred by the
    clutch: a trainee that never presses the camera pedal, or never clutches, takes the ring
    and completes no repetition, and the one that never clutches runs its masters out past
    the range the exercise allows."""
    def session(**patches):
        with monkeypatch.context() as patch:
            for name, fn in patches.items():
                patch.setattr(Trainee, name, fn)
            return run_session(SessionSetup(scenario, level=1.0, time_limit_s=40.0))

    def workspace(final):
        return next(p for p in final['penalties'] if p['name'] == 'master_workspace_range')

    for final in (session(_centre_camera=lambda self, obs: None),
                  session(_recentre=never_clutches)):
        assert final['state'] == 'failed' and final['repetitions_completed'] == 0
        assert final['reason'] == 'time limit exceeded'
    assert workspace(final)['value'] > workspace(final)['threshold']


def test_arm_switch_is_done_with_psm2_taken_by_the_right_hand(monkeypatch):
    """Arm Switch is judged on PSM2, its first touch only after an arm-switch press: the
    expert presses it, and its right hand then drives PSM2 to the targets while PSM1 (the
    still left hand's now) stays; a trainee that never presses it drives PSM1 and
    completes nothing."""
    joints = {'PSM1': [], 'PSM2': []}
    final = run_session(SessionSetup('arm_switch_1', level=1.0),
                        on_joints=lambda arm, q, t: joints[arm].append(q))
    assert final['state'] == 'passed' and final['total'] >= EXPERT_MINIMUM_TOTAL
    reach = {arm: farthest_tip_m(qs) for arm, qs in joints.items()}
    print(f"arm switch: the tips went at most {reach['PSM1'] * 1e3:.1f} mm (PSM1) and "
          f"{reach['PSM2'] * 1e3:.1f} mm (PSM2) from where they stood")
    assert reach['PSM2'] > 0.02 and reach['PSM1'] < 0.005

    monkeypatch.setattr(Trainee, '_switch_arms', lambda self, obs: None)
    joints = {'PSM1': [], 'PSM2': []}
    stuck = run_session(SessionSetup('arm_switch_1', level=1.0, time_limit_s=30.0),
                        on_joints=lambda arm, q, t: joints[arm].append(q))
    assert stuck['state'] == 'failed' and stuck['repetitions_completed'] == 0
    assert stuck['reason'] == 'time limit exceeded'
    assert farthest_tip_m(joints['PSM2']) < 0.005


def test_the_ring_is_handed_from_psm1_to_psm2_with_both_hands():
    """Ring Handover: the right hand's PSM1 takes the ring and brings it between the
    instruments, the left hand's PSM2 takes it and places it; both tips travel, nothing
    is dropped, and the run passes."""
    joints = {'PSM1': [], 'PSM2': []}
    final = run_session(SessionSetup('ring_handover_1', level=1.0),
                        on_joints=lambda arm, q, t: joints[arm].append(q))
    assert final['state'] == 'passed' and final['total'] >= EXPERT_MINIMUM_TOTAL
    reach = {arm: farthest_tip_m(qs) for arm, qs in joints.items()}
    drops = next(p for p in final['penalties'] if p['name'] == 'drops')
    print(f"ring handover: {final['total']:.2f} in {final['session_s']:.1f} s, the tips went "
          f"at most {reach['PSM1'] * 1e3:.1f} mm (PSM1) and {reach['PSM2'] * 1e3:.1f} mm "
          f"(PSM2), {drops['count']} drops")
    assert reach['PSM1'] > 0.02 and reach['PSM2'] > 0.02
    assert drops['count'] == 0

"""The scenario state machine: steps complete on simulated contacts, repetitions need the
tip withdrawn, and the time limit fails a run."""
from pathlib import Path

import dataclasses
import math

import numpy as np
import pytest

from isle_academy_ros.geometry import rot_x, rot_y, transform
from isle_academy_ros.scenarios.definition import Step, load_scenario
from isle_academy_ros.scenarios.session import FAILED, PASSED, RESETTING, RUNNING, WAITING, \
    ScenarioSession
from corridors import sim_event as typed_sim_event

SCENARIO = Path(__file__).resolve().parents[2] / 'config/scenarios/wrist_articulation_1.yaml'
S = 1_000_000_000


@pytest.fixture
def session():
    """Wrist Articulation 1's touch alone, judged on the contact alone (the placing step
    before it and the tool axis have their own tests below)."""
    definition = load_scenario(SCENARIO)
    steps = tuple(dataclasses.replace(s, tool_axis_within_deg=None) for s in definition.steps
                  if s.kind == 'touch')
    return ScenarioSession(dataclasses.replace(definition, steps=steps))


def touch(role, repetition, instrument='PSM1', kind='contact_begin'):
    return typed_sim_event(kind, instrument=instrument, role=role, body=role,
                           repetition=repetition)


def high_tip():
    return transform(None, (0.0, 0.0, 0.5))


def test_a_run_waits_until_started(session):
    assert session.state == WAITING
    assert session.on_contact(touch('target', 0), 1) == []
    events = session.start(10 * S)
    assert [e.type for e in events] == ['started', 'repetition_started']
    assert session.state == RUNNING


def test_touching_glass_does_not_complete_the_step(session):
    session.start(0)
    assert session.on_contact(touch('glass', 0), S) == []
    assert session.on_contact(touch('target', 0, instrument='PSM2'), S) == []
    assert session.on_contact(touch('target', 0, kind='contact_end'), S) == []
    assert session.state == RUNNING


def test_every_repetition_needs_a_touch_and_a_withdrawal_then_the_run_passes(session):
    session.start(0)
    repetitions = session.definition.repetitions
    for k in range(repetitions):
        events = session.on_contact(touch('target', k), (k + 1) * S)
        assert 'repetition_completed' in [e.type for e in events]
        if k + 1 < repetitions:
            assert session.state == RESETTING and session.scene().props == ()
            assert session.on_tip_pose(transform(None, (0.0, 0.0, 0.01)), (k + 1) * S) == []
            started = session.on_tip_pose(high_tip(), (k + 1) * S)
            assert [e.type for e in started] == ['repetition_started']
            assert session.scene().repetition == k + 1
    assert session.state == PASSED
    assert session.elapsed_s(100 * S) == pytest.approx(repetitions)


def test_a_late_contact_with_the_previous_scene_is_ignored(session):
    session.start(0)
    session.on_contact(touch('target', 0), S)
    session.on_tip_pose(high_tip(), S)
    assert session.on_contact(touch('target', 0), 2 * S) == []
    assert session.status(2 * S)['repetition'] == 2


def test_the_time_limit_fails_the_run(session):
    session.start(0)
    limit = session.definition.time_limit_s
    assert session.tick(int(limit * S)) == []
    events = session.tick(int((limit + 1) * S))
    assert events[0].type == FAILED and events[0].reason == 'time limit exceeded'
    assert session.state == FAILED and session.tick(int((limit + 9) * S)) == []


def test_a_time_limit_noticed_late_ends_the_run_at_the_limit(session):
    session.start(2 * S)
    limit = session.definition.time_limit_s
    (event,) = session.tick(int((limit + 3.7) * S))
    assert event.stamp_ns == 2 * S + round(limit * S)
    assert event.elapsed_s == pytest.approx(limit)
    assert session.elapsed_s(int((limit + 9) * S)) == pytest.approx(limit)


def test_abort_ends_a_running_session_once(session):
    session.start(0)
    assert session.abort(S)[0].type == 'aborted'
    assert session.abort(2 * S) == []


# -- the step kinds of the other scenarios -------------------------------------------------
SCENARIOS = SCENARIO.parent


def load(name):
    return ScenarioSession(load_scenario(SCENARIOS / f'{name}.yaml'))


def sim(kind, body, repetition=0, instrument='PSM1', role='target', **extra):
    return typed_sim_event(kind, instrument=instrument, role=role, body=body,
                           repetition=repetition, **extra)


def types(events):
    return [e.type for e in events]


def test_the_status_names_the_awaited_step_its_targets_and_repetition_k_of_x():
    session = load('energy_switching_1')
    assert session.status(0)['label'] == 'waiting' and session.status(0)['current_step'] is None
    session.start(0)
    status = session.status(S)
    assert status['label'] == 'repetition 1 of 2'
    assert status['current_step']['kind'] == 'touch'
    assert status['current_step']['energy_pedal'] == 'coag'
    assert status['active_targets'] == ['mono_a']


def test_an_energy_touch_counts_only_with_its_pedal_and_the_wrong_pedal_is_a_missed_target():
    session = load('energy_switching_1')
    session.start(0)
    assert session.on_contact(sim('contact_begin', 'mono_a'), S) == []       # no energy
    session.on_pedal('bicoag', True, S)
    missed = session.on_contact(sim('contact_begin', 'mono_a'), 2 * S)
    assert types(missed) == ['missed_target'] and 'bicoag' in missed[0].reason
    session.on_pedal('bicoag', False, 3 * S)
    session.on_pedal('coag', True, 3 * S)
    assert types(session.on_contact(sim('contact_begin', 'bi_b'), 4 * S)) == ['missed_target']
    assert types(session.on_contact(sim('contact_begin', 'mono_a'), 5 * S)) == ['step_completed']
    assert session.status(5 * S)['current_step']['body'] == 'bi_b'


def test_a_clutch_step_needs_the_clutch_pressed_during_it():
    session = load('clutch_1')
    session.start(0)
    assert types(session.on_contact(sim('contact_begin', 'target_1'), S)) == ['step_completed']
    assert session.on_contact(sim('contact_begin', 'target_2'), 2 * S) == []
    session.on_pedal('clutch', True, 3 * S)
    session.on_pedal('clutch', False, 3 * S)
    assert types(session.on_contact(sim('contact_begin', 'target_2'), 4 * S)) == \
        ['step_completed']
    assert session.on_contact(sim('contact_begin', 'target_3'), 5 * S) == [], \
        'the clutch press of the previous step does not count for this one'


def test_arm_switch_is_judged_on_psm2_and_its_first_touch_needs_the_arm_switch():
    session = load('arm_switch_1')
    session.start(0)
    assert session.status(0)['instrument'] == 'PSM2'
    assert session.on_contact(sim('contact_begin', 'target_1', instrument='PSM1'), S) == []
    assert session.on_contact(sim('contact_begin', 'target_1', instrument='PSM2'), S) == [], \
        'touched before the arm switch was pressed'
    session.on_pedal('clutch', True, 2 * S)
    assert session.on_contact(sim('contact_begin', 'target_1', instrument='PSM2'), 3 * S) == []
    session.on_pedal('arm_switch', True, 4 * S)
    session.on_pedal('arm_switch', False, 4 * S)
    assert types(session.on_contact(sim('contact_begin', 'target_1', instrument='PSM2'),
                                    5 * S)) == ['step_completed']
    assert types(session.on_contact(sim('contact_begin', 'target_2', instrument='PSM2'),
                                    6 * S)) == ['step_completed'], 'only the first needs it'


def handover():
    """Sea Spikes 1 as a handover: PSM1 takes the ring, PSM2 takes it from PSM1 and
    places it (each step names its instrument, the scenario's is PSM1)."""
    definition = load_scenario(SCENARIOS / 'sea_spikes_1.yaml')
    grasp, place = definition.steps
    steps = (grasp, dataclasses.replace(grasp, instrument='PSM2'),
             dataclasses.replace(place, instrument='PSM2'))
    return ScenarioSession(dataclasses.replace(definition, steps=steps))


def test_a_step_naming_another_instrument_is_judged_on_it_and_the_status_names_it():
    session = handover()
    assert session.definition.instruments == ('PSM1', 'PSM2')
    session.start(0)
    assert session.instrument == 'PSM1' and session.status(0)['instrument'] == 'PSM1'
    assert session.on_contact(sim('grasp', 'ring', role='ring', instrument='PSM2'), S) == []
    assert types(session.on_contact(sim('grasp', 'ring', role='ring'), S)) == \
        ['step_completed']
    assert session.status(S)['instrument'] == 'PSM2'
    assert session.on_contact(sim('grasp', 'ring', role='ring'), 2 * S) == [], \
        "PSM1's grasp does not count for PSM2's step"
    assert types(session.on_contact(sim('grasp', 'ring', role='ring', instrument='PSM2'),
                                    3 * S)) == ['step_completed']
    assert session.on_contact(sim('placed', 'ring', role='ring', onto='spike'), 4 * S) == []
    # a drop of the carried ring goes back to the grasp whichever instrument let it go
    assert types(session.on_contact(sim('drop', 'ring', role='ring'), 5 * S)) == \
        ['step_reverted']
    assert session.step.instrument == 'PSM2' and session.step.kind == 'grasp'
    session.on_contact(sim('grasp', 'ring', role='ring', instrument='PSM2'), 6 * S)
    events = session.on_contact(sim('placed', 'ring', role='ring', onto='spike',
                                    instrument='PSM2'), 7 * S)
    assert types(events) == ['step_completed', 'repetition_completed']
    assert session.instrument == 'PSM1', 'between repetitions: the scenario\'s again'


def test_a_reach_step_completes_once_the_tip_is_near_the_marker_and_needs_the_tip():
    session = load('wrist_articulation_1')
    session.start(0)
    assert session.step.kind == 'reach' and session.needs_tip
    spot = np.asarray(session.scene().prop('start_spot').position_m, float)
    assert session.status(0)['active_targets'] == ['start_spot']
    assert session.on_tip_pose(transform(None, spot + [0.0, 0.0, 0.0065]), S) == []
    assert types(session.on_tip_pose(transform(None, spot + [0.004, 0.0, 0.004]), 2 * S)) \
        == ['step_completed']
    assert session.step.kind == 'touch' and session.step.role == 'target'


def test_grasp_then_place_onto_the_named_prop_and_a_drop_goes_back_to_the_grasp():
    session = load('sea_spikes_1')
    session.start(0)
    assert session.on_contact(sim('placed', 'ring', role='ring', onto='spike'), S) == []
    assert types(session.on_contact(sim('grasp', 'ring', role='ring'), S)) == ['step_completed']
    assert types(session.on_contact(sim('drop', 'ring', role='ring'), 2 * S)) == \
        ['step_reverted']
    assert session.status(2 * S)['current_step']['kind'] == 'grasp'
    session.on_contact(sim('grasp', 'ring', role='ring'), 3 * S)
    assert session.on_contact(sim('placed', 'ring', role='ring', onto='pin_a'), 4 * S) == []
    events = session.on_contact(sim('placed', 'ring', role='ring', onto='spike'), 5 * S)
    assert types(events) == ['step_completed', 'repetition_completed']
    assert session.state == RESETTING


def test_a_tower_detach_fails_the_exercise_at_once():
    session = load('ring_tower_transfer_1')
    session.start(0)
    session.on_contact(sim('grasp', 'ring', role='ring'), S)
    events = session.on_contact(sim('tower_detached', 'start_tower', role='tower',
                                    instrument=None), 2 * S)
    assert types(events) == [FAILED] and events[0].reason == 'tower_detached: start_tower'
    assert session.state == FAILED
    assert session.on_contact(sim('placed', 'ring', role='ring', onto='goal_tower'), 3 * S) == []


def test_a_scope_step_completes_on_the_scope_and_a_centre_step_on_the_view_angle():
    from isle_academy_ros.robot.kinematics import ECM_SCOPE_TIPS
    session = load('camera_targeting_1')
    session.start(0)
    assert session.status(0)['current_step']['kind'] == 'scope'
    assert session.on_scope(0, S) == []
    assert types(session.on_scope(30, S)) == ['step_completed']
    marker = np.array(session.scene().prop('marker').position_m)

    def camera_looking_at(point, off_deg):
        """An ECM tip 20 cm from ``point`` whose 30° scope's view axis is ``off_deg`` off
        the direction to it."""
        view = np.eye(4)
        a = np.radians(off_deg)
        axis = np.array([np.sin(a), 0.0, -np.cos(a)])     # view axis, tilted about y
        x = np.array([0.0, 1.0, 0.0])
        view[:3, :3] = np.column_stack([x, np.cross(axis, x), axis])
        view[:3, 3] = point + np.array([0.0, 0.0, 0.2])
        return view @ np.linalg.inv(ECM_SCOPE_TIPS[30])
    assert session.on_camera_pose(camera_looking_at(marker, 20.0), 2 * S) == []
    assert session.view_angle_deg(camera_looking_at(marker, 20.0), 'marker') == \
        pytest.approx(20.0, abs=0.01)
    done = session.on_camera_pose(camera_looking_at(marker, 1.0), 3 * S)
    assert types(done) == ['step_completed'] and done[0].angle_deg < 5.0


def test_one_touch_that_begins_several_contacts_is_one_step_and_no_missed_target():
    session = load('clutch_1')
    session.start(0)
    first = sim('contact_begin', 'target_1', part='jaw_1')
    assert types(session.on_contact(first, S)) == ['step_completed']
    assert session.on_contact(dataclasses.replace(first, part='shaft'), S + 1000) == [], \
        'the other parts touching the target just completed are no missed target'
    assert types(session.on_contact(sim('contact_begin', 'target_3'), 3 * S)) == \
        ['missed_target']
    assert session.on_contact(sim('contact_begin', 'target_3', part='jaw_2'), 3 * S + 10) == []
    assert types(session.on_contact(sim('contact_begin', 'target_3'), 5 * S)) == \
        ['missed_target'], 'a second touch later is another miss'


# -- steps that judge the tool axis or where the tip is --------------------------------
def jaws_off_down(angle_deg, xyz=(0.0, 0.0, 0.2)):
    """A tip pose (world) whose jaws (z axis) point ``angle_deg`` off straight down, the
    way in of repetition 1 (an upright fixture)."""
    a = math.radians(angle_deg)
    return transform(rot_x(math.pi) @ rot_y(a), xyz)


def with_steps(*steps):
    return ScenarioSession(dataclasses.replace(load_scenario(SCENARIO), steps=steps))


def test_a_touch_that_judges_the_tool_axis_counts_once_the_jaws_point_into_the_fixture():
    session = with_steps(Step('Touch it pointing in.', 'touch', role='target',
                              tool_axis_within_deg=15.0))
    assert not session.needs_tip
    session.start(0)
    assert session.needs_tip
    assert session.on_tip_pose(jaws_off_down(30.0), S) == []
    assert session.on_contact(touch('target', 0), S) == []          # touched at 30°
    assert session.on_tip_pose(jaws_off_down(20.0), S + 1) == []
    events = session.on_tip_pose(jaws_off_down(10.0), S + 2)         # the wrist turned
    assert [e.type for e in events][:2] == ['step_completed', 'repetition_completed']
    assert events[0].body == 'target' and events[0].angle_deg == pytest.approx(10.0)


def test_a_touch_at_a_wrong_angle_that_ended_is_not_completed_by_a_later_turn():
    session = with_steps(Step('Touch it pointing in.', 'touch', role='target',
                              tool_axis_within_deg=15.0))
    session.start(0)
    session.on_tip_pose(jaws_off_down(40.0), S)
    assert session.on_contact(touch('target', 0), S) == []
    assert session.on_contact(touch('target', 0, kind='contact_end'), S + 1) == []
    assert session.on_tip_pose(jaws_off_down(3.0), S + 2) == []
    assert session.on_contact(touch('target', 0), 2 * S)[0].type == 'step_completed'


def test_a_touch_without_a_tool_axis_ignores_the_jaws():
    session = with_steps(Step('Touch it.', 'touch', role='target'))
    session.start(0)
    assert not session.needs_tip
    assert session.on_contact(touch('target', 0), S)[0].type == 'step_completed'

"""scenario_manager + analytics as processes, fed simulated contacts by an outside node:
a run goes through its repetitions, is scored live, and the final breakdown reaches a
dashboard that joins late."""
import json

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped, Vector3Stamped
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from isle_academy_ros.geometry import transform
from isle_academy_ros.scenarios.definition import load_scenario
from isle_academy_ros.scenarios.placement import scene_for_repetition
from isle_academy_ros.shell.messages import joint_state, pose_stamped
from isle_academy_ros.shell.qos import EVENTS, EVENT_LOG, LATCHED
from ros_harness import REPO, wait_until

pytestmark = pytest.mark.graph


def latest(messages):
    return json.loads(messages[-1][1].data) if messages else {}


def jaws_along(axis) -> np.ndarray:
    """A rotation whose z axis (the way the jaws point) is ``axis``."""
    z = np.asarray(axis, float) / np.linalg.norm(axis)
    x = np.cross([0.0, 1.0, 0.0], z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def test_a_run_is_judged_from_contacts_and_scored_for_late_joiners(launcher, observer):
    definition = load_scenario(REPO / 'config' / 'scenarios' / 'wrist_articulation_1.yaml')
    launcher.start('scenario_manager', params=['autostart:=false'])
    launcher.start('analytics')
    status = observer.collect(String, '/scenario/status', LATCHED)
    scenario_events = observer.collect(String, '/scenario/events', EVENT_LOG)
    totals = observer.collect(Vector3Stamped, '/score/total')
    penalties = observer.collect(String, '/score/penalty_events', EVENTS)
    command = observer.publisher(String, '/scenario/command', EVENTS)
    sim_events = observer.publisher(String, '/sim/events', EVENTS)
    ecm = observer.publisher(PoseStamped, '/ECM/measured_cp')
    tip = observer.publisher(PoseStamped, '/PSM1/measured_cp')
    joints = observer.publisher(JointState, '/PSM1/measured_js')
    assert observer.wait_for(lambda: latest(status).get('state') == 'waiting', 20.0)
    assert observer.wait_for(lambda: command.get_subscription_count() > 0 and
                             sim_events.get_subscription_count() >= 2, 20.0)
    now = observer.node.get_clock().now

    def contact(role, repetition):
        sim_events.publish(String(data=json.dumps({
            'type': 'contact_begin', 'instrument': 'PSM1', 'part': 'jaw_1', 'body': role,
            'role': role, 'repetition': repetition, 'force_n': 0.5,
            'position_m': [0, 0, 0], 'stamp_ns': now().nanoseconds})))

    assert observer.command_until(command, String(data='start wrist_articulation_1'),
                                  lambda: latest(status).get('state') == 'running', 10.0)
    assert observer.wait_for(lambda: totals and totals[-1][1].vector.x > 0, 10.0)
    contact('glass', 0)
    assert observer.wait_for(lambda: len(penalties) == 1, 10.0)
    repetitions = latest(status)['repetitions']
    insertion = 0.10
    for k in range(repetitions):
        insertion += 0.01
        joints.publish(joint_state(['j'] * 6, now().to_msg(), [0, 0, insertion, 0, 0, 0]))
        # first the instrument placed at the start spot (judged from the tip pose), then
        # the touch counts with the jaws pointing into the cube, as this repetition has it
        scene = scene_for_repetition(definition, k)
        axis, spot = scene.approach_axis, scene.prop('start_spot').position_m

        def placed():
            ecm.publish(pose_stamped(transform(None, [0, 0, 0]), 'world', now().to_msg()))
            tip.publish(pose_stamped(transform(jaws_along(axis), spot), 'ECM_tip',
                                     now().to_msg()))
            return latest(status).get('step') == 2
        assert wait_until(placed, 10.0, interval_s=0.1), 'the reach of the start spot'
        contact('target', k)
        if k + 1 < repetitions:
            assert observer.wait_for(lambda: latest(status).get('state') == 'resetting', 10.0)
            ecm.publish(pose_stamped(transform(None, [0, 0, 0]), 'world', now().to_msg()))
            tip.publish(pose_stamped(transform(None, [0, 0, 0.5]), 'ECM_tip', now().to_msg()))
            assert observer.wait_for(
                lambda k=k: latest(status).get('repetition') == k + 2 and
                latest(status).get('state') == 'running', 10.0)
    assert observer.wait_for(lambda: latest(status).get('state') == 'passed', 10.0)
    kinds = [json.loads(m.data)['type'] for _, m in scenario_events]
    assert kinds.count('repetition_completed') == repetitions and kinds[-1] == 'passed'

    late = observer.collect(String, '/score/final', LATCHED)   # a dashboard joining now
    assert observer.wait_for(lambda: late, 10.0), 'the final breakdown is not latched'
    final = latest(late)
    assert final['state'] == 'passed' and final['repetitions_completed'] == repetitions
    glass = next(p for p in final['penalties'] if p['name'] == 'glass_contact')
    assert glass['count'] == 1
    economy = next(m for m in final['metrics'] if m['name'] == 'economy_of_motion')
    assert economy['value'] > 0
    assert final['total'] == pytest.approx(final['efficiency_points'] - final['penalty_points'])


def test_the_menu_lists_every_scenario_and_a_broken_file_with_its_error(launcher, observer,
                                                                      tmp_path):
    import shutil
    from ros_harness import REPO
    shipped = REPO / 'config' / 'scenarios'
    shutil.copytree(shipped, tmp_path / 'scenarios')
    (tmp_path / 'scenarios' / 'broken_one.yaml').write_text(
        (shipped / 'clutch_1.yaml').read_text().replace('time_limit_s: 240.0',
                                                        'time_limit_s: soon'))
    launcher.start('scenario_manager', params=['autostart:=false',
                                               f"scenario_dir:={tmp_path / 'scenarios'}"])
    menu = observer.collect(String, '/scenario/list', LATCHED)
    status = observer.collect(String, '/scenario/status', LATCHED)
    command = observer.publisher(String, '/scenario/command', EVENTS)
    assert observer.wait_for(lambda: menu and command.get_subscription_count() > 0, 20.0)
    entries = {e['name']: e for e in latest(menu)}
    assert len(entries) == len(list(shipped.glob('*.yaml'))) + 1 == 15
    assert entries['camera_targeting_1']['title'] == 'Camera Targeting 1'
    assert entries['camera_targeting_1']['scope_deg'] == 30
    assert "broken_one.yaml: field 'time_limit_s': expected float" in \
        entries['broken_one']['error']
    command.publish(String(data='start broken_one'))
    command.publish(String(data='start clutch_1'))
    assert observer.wait_for(lambda: latest(status).get('scenario') == 'clutch_1' and
                             latest(status).get('label') == 'repetition 1 of 2', 10.0), \
        'the broken file is refused and the next start works'
    assert latest(status)['current_step'] == {
        'instruction': 'Touch the first target.', 'kind': 'touch', 'role': None,
        'body': 'target_1', 'onto': None, 'scope_deg': None, 'within_deg': None,
        'energy_pedal': None, 'clutch_required': False, 'tool_axis_within_deg': None,
        'arm_switch_required': False, 'within_m': None, 'instrument': None}
    assert latest(status)['active_targets'] == ['target_1']

"""arm_sim as a process: drives track servo_jp, contacts come from the physics, bad
commands are ignored."""
import json
import math

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from isle_academy_ros.shell.messages import joint_state, pose_to_matrix
from isle_academy_ros.shell.qos import EVENTS, LATCHED
from ros_harness import CONFIG

pytestmark = pytest.mark.graph
JOINTS = ('outer_yaw', 'outer_pitch', 'outer_insertion', 'outer_roll', 'outer_wrist_pitch',
          'outer_wrist_yaw')


@pytest.fixture
def sim(launcher, observer):
    launcher.start('arm_sim', param_files=[CONFIG / 'cart.yaml', CONFIG / 'arm_sim.yaml'])
    states = observer.collect(JointState, '/PSM1/measured_js')
    assert observer.wait_for(lambda: len(states) > 5, 30.0), 'arm_sim publishes no state'
    return states


def command(observer, publisher, q):
    publisher.publish(joint_state(JOINTS, observer.node.get_clock().now().to_msg(), q))


def test_the_drives_track_a_joint_command_and_ignore_invalid_ones(observer, sim):
    servo = observer.publisher(JointState, '/PSM1/servo_jp')
    target = [0.2, -0.1, 0.15, 0.3, 0.2, -0.2]

    def at(q, tol=2e-3):
        return np.abs(np.array(sim[-1][1].position) - q).max() < tol
    assert observer.wait_for(lambda: (command(observer, servo, target), at(target))[1], 10.0)
    command(observer, servo, [0.0] * 5)                       # wrong length
    command(observer, servo, [math.nan] * 6)                  # NaN
    count = len(sim)
    assert observer.wait_for(lambda: len(sim) > count + 30, 5.0)
    assert at(target)


def test_touching_a_prop_is_reported_with_its_role(observer, sim):
    tips = observer.collect(PoseStamped, '/PSM1/local/measured_cp')
    events = observer.collect(String, '/sim/events', EVENTS)
    assert observer.wait_for(lambda: len(tips) > 0, 10.0)
    scene_pub = observer.publisher(String, '/scenario/scene', LATCHED)
    # Put a fixed ball 2 cm beyond the tip along the shaft, then insert 4 cm into it.
    ecm = observer.collect(PoseStamped, '/ECM/measured_cp')
    world_tips = observer.collect(PoseStamped, '/PSM1/measured_cp')
    assert observer.wait_for(lambda: ecm and world_tips, 10.0)
    T_world_tip = pose_to_matrix(ecm[-1][1].pose) @ pose_to_matrix(world_tips[-1][1].pose)
    ball = T_world_tip[:3, 3] + 0.02 * T_world_tip[:3, 2]
    scene = {'scenario': 'test', 'repetition': 0, 'approach_position_m': None, 'props': [
        {'name': 'probe_ball', 'role': 'target', 'shape': 'sphere', 'size_m': None,
         'radius_m': 0.006, 'length_m': None, 'mass_kg': 0.0, 'position_m': ball.tolist(),
         'orientation_xyzw': [0, 0, 0, 1]}]}
    scene_pub.publish(String(data=json.dumps(scene)))
    servo = observer.publisher(JointState, '/PSM1/servo_jp')

    def touched():
        command(observer, servo, [0.0, 0.0, 0.16, 0.0, 0.0, 0.0])
        return any(json.loads(m.data)['type'] == 'contact_begin' for _, m in events)
    assert observer.wait_for(touched, 15.0), 'no contact event'
    begin = next(json.loads(m.data) for _, m in events
                 if json.loads(m.data)['type'] == 'contact_begin')
    assert begin['body'] == 'probe_ball' and begin['role'] == 'target'
    assert begin['instrument'] == 'PSM1' and begin['repetition'] == 0
    assert begin['stamp_ns'] > 0 and len(begin['position_m']) == 3

"""arm_sim as a process: drives track servo_jp, contacts come from the physics, bad
commands are ignored; an outside process breaks the glass of Wrist Articulation 1 and
touches its ball gently; the scene, the endoscope image and the clock are published."""
import json
import math
import time

import numpy as np
import pytest
import yaml
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Bool
from visualization_msgs.msg import MarkerArray

from corridors import scene_of
from isle_academy_ros.interfaces.codec import to_text
from isle_academy_ros.scenarios.definition import load_scenario, scene_for_repetition
from isle_academy_ros.shell.messages import joint_state, pose_to_matrix, stamp_to_ns
from isle_academy_ros.shell.qos import EVENTS, LATCHED
from ros_harness import CONFIG

pytestmark = pytest.mark.graph
JOINTS = ('outer_yaw', 'outer_pitch', 'outer_insertion', 'outer_roll', 'outer_wrist_pitch',
          'outer_wrist_yaw')


#: PSM1 joint limits (rad, m) and velocity limits (rad/s, m/s) of urdf/psm.urdf.
LOWER = np.array([-1.588, -0.925, 0.0, -4.538, -1.396, -1.396])
UPPER = -LOWER
UPPER[2] = 0.24
MAX_VELOCITY = np.array([3.0, 3.0, 0.5, 6.0, 6.0, 6.0])
BALL_SURFACE_INSERTION_M = 0.1773   # PSM1 straight in: the jaws reach the ball
INTO_GLASS = [0.0, 0.11, 0.23, 0.0, 0.0, 0.0]  # tilted past the ball into the bottom pane
_SIM = yaml.safe_load((CONFIG / 'arm_sim.yaml').read_text())['/**']['ros__parameters']
#: The rates config/arm_sim.yaml sets (Hz of simulated time), and the states in 20 ms.
PHYSICS_RATE_HZ, STATE_RATE_HZ = _SIM['physics_rate_hz'], _SIM['publish_rate_hz']
STATES_PER_20_MS = max(1, round(0.02 * STATE_RATE_HZ))


def start_sim(launcher, observer, *params):
    launcher.start('arm_sim', param_files=[CONFIG / 'cart.yaml', CONFIG / 'arm_sim.yaml'],
                   params=list(params))
    states = observer.collect(JointState, '/PSM1/measured_js')
    assert observer.wait_for(lambda: len(states) > 5, 30.0), 'arm_sim publishes no state'
    return states


@pytest.fixture
def sim(launcher, observer):
    return start_sim(launcher, observer, 'endoscope.enabled:=false')


def command(observer, publisher, q):
    publisher.publish(joint_state(JOINTS, observer.node.get_clock().now().to_msg(), q))


def assert_within_limits(states):
    """Every measured joint position and velocity of PSM1 within the URDF limits."""
    q = np.array([m.position for _, m in states])
    v = np.array([m.velocity for _, m in states])
    assert np.all(q >= LOWER - 1e-3) and np.all(q <= UPPER + 1e-3), 'joint limit exceeded'
    assert np.all(np.abs(v) <= MAX_VELOCITY * 1.05 + 1e-3), 'velocity limit exceeded'


def ramp(observer, servo, states, start, goal, speed_m_s, extra_s=0.5):
    """Stream servo_jp from ``start`` to ``goal`` at ~``speed_m_s`` of insertion-equivalent
    joint motion, pacing on the sim's own state messages (a step every 20 ms of its
    simulated time), then hold."""
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    count = max(1, int(np.abs(goal - start).max() / speed_m_s * 50))
    for k in range(1, count + 1 + int(extra_s * 50)):
        q = start + (goal - start) * min(1.0, k / count)
        seen = len(states)
        command(observer, servo, q)
        assert observer.wait_for(lambda n=seen: len(states) >= n + STATES_PER_20_MS, 5.0)


def wrist_scene(observer):
    scene = scene_for_repetition(load_scenario(CONFIG / 'scenarios' / 'wrist_articulation_1.yaml'),
                                 0)
    observer.publisher(String, '/scenario/scene', LATCHED).publish(String(data=to_text(scene)))
    return scene


def sim_events(events, kind=None):
    out = [json.loads(m.data) for _, m in list(events)]
    return [e for e in out if kind is None or e['type'] == kind]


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
    assert_within_limits(sim)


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
    scene_pub.publish(String(data=to_text(scene_of(scene))))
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


def test_an_outside_process_pushing_psm1_into_the_glass_breaks_it(observer, sim):
    events = observer.collect(String, '/sim/events', EVENTS)
    counters = observer.collect(String, '/sim/counters', LATCHED)
    wrist_scene(observer)
    servo = observer.publisher(JointState, '/PSM1/servo_jp')
    start = [0.0, 0.0, 0.12, 0.0, 0.0, 0.0]
    ramp(observer, servo, sim, start, [0.0, 0.11, 0.12, 0.0, 0.0, 0.0], 0.1)
    ramp(observer, servo, sim, [0.0, 0.11, 0.12, 0.0, 0.0, 0.0], INTO_GLASS, 0.05)
    assert observer.wait_for(lambda: sim_events(events, 'glass_broken'), 10.0), \
        f'no glass_broken among {[e["type"] for e in sim_events(events)]}'
    broken = sim_events(events, 'glass_broken')[0]
    assert broken['role'] == 'glass' and broken['instrument'] == 'PSM1'
    assert broken['force_n'] > 10.0 and broken['sim_time_ns'] > 0
    assert observer.wait_for(
        lambda: counters and json.loads(counters[-1][1].data).get('glass_broken') == 1, 5.0)
    assert_within_limits(sim)


def test_an_outside_process_touching_the_ball_gently_gets_no_excessive_force(observer, sim):
    events = observer.collect(String, '/sim/events', EVENTS)
    wrist_scene(observer)
    servo = observer.publisher(JointState, '/PSM1/servo_jp')
    touch = [0.0, 0.0, BALL_SURFACE_INSERTION_M + 0.001, 0.0, 0.0, 0.0]
    ramp(observer, servo, sim, [0.0, 0.0, 0.12, 0.0, 0.0, 0.0], touch, 0.02, extra_s=1.0)
    begins = sim_events(events, 'contact_begin')
    assert begins and {e['body'] for e in begins} == {'ball'}
    assert begins[0]['role'] == 'target' and begins[0]['repetition'] == 0
    assert sim_events(events, 'excessive_force') == []
    assert_within_limits(sim)


def test_the_scene_the_endoscope_image_and_the_tips_in_view_are_published(launcher, observer):
    images = observer.collect(Image, '/endoscope/image_raw')
    infos = observer.collect(CameraInfo, '/endoscope/camera_info')
    markers = observer.collect(MarkerArray, '/sim/scene_markers')
    in_view = observer.collect(Bool, '/PSM1/in_view', EVENTS)
    start_sim(launcher, observer, 'endoscope.enabled:=true', 'endoscope.width:=64',
              'endoscope.height:=48')
    wrist_scene(observer)
    assert observer.wait_for(lambda: images and infos and in_view, 20.0)
    image, info = images[-1][1], infos[-1][1]
    assert (image.width, image.height, image.encoding) == (64, 48, 'rgb8')
    assert len(image.data) == 64 * 48 * 3 and image.header.frame_id == 'ECM_tip'
    assert info.k[0] > 0 and info.k[2] == 32.0 and info.k[5] == 24.0
    assert in_view[-1][1].data, 'the instrument tip at home is in the endoscope view'
    assert observer.wait_for(lambda: markers and any(
        m.text == 'ball' for m in markers[-1][1].markers), 10.0)
    # Switching to the 30° scope changes what the endoscope sees (the ECM does not move);
    # switching back gives the straight view again (up to the arms' settling).
    def difference(image):
        return float(np.mean(np.abs(np.frombuffer(bytes(image.data), np.uint8).astype(float)
                                    - straight)))
    count = len(images)
    assert observer.wait_for(lambda: len(images) >= count + 2, 10.0)
    straight = np.frombuffer(bytes(images[-1][1].data), np.uint8).astype(float)
    scope = observer.publisher(String, '/ECM/scope', LATCHED)
    scope.publish(String(data='30deg'))
    assert observer.wait_for(lambda: difference(images[-1][1]) > 10.0, 10.0), \
        'the 30° scope renders nearly the same image as the 0° one'
    scope.publish(String(data='0deg'))
    assert observer.wait_for(lambda: difference(images[-1][1]) < 2.0, 10.0), \
        'back on the 0° scope the image is not the straight view again'


def test_a_movable_prop_pose_is_published_as_it_falls(observer, sim):
    poses = observer.collect(PoseStamped, '/sim/props/cube/pose')
    scene = {'repetition': 0, 'props': [
        {'name': 'cube', 'role': 'movable', 'shape': 'box', 'size_m': [0.01] * 3,
         'mass_kg': 0.01, 'position_m': [0.1, 0.1, 0.05], 'orientation_xyzw': [0, 0, 0, 1]}]}
    observer.publisher(String, '/scenario/scene', LATCHED).publish(
        String(data=to_text(scene_of(scene))))
    assert observer.wait_for(lambda: poses and poses[-1][1].pose.position.z < 0.006, 10.0), \
        'the cube falls onto the table'
    assert poses[-1][1].header.frame_id == 'world'


def test_with_publish_clock_the_stamps_are_simulation_time(launcher, observer):
    clock = observer.collect(Clock, '/clock')
    states = start_sim(launcher, observer, 'publish_clock:=true', 'real_time_factor:=0.0',
                       'endoscope.enabled:=false')
    assert observer.wait_for(lambda: len(clock) > 10, 10.0)
    stamps = [stamp_to_ns(m.header.stamp) for _, m in list(states)[-20:]]
    assert all(b > a for a, b in zip(stamps, stamps[1:]))
    period_ns = round(1e9 / STATE_RATE_HZ)
    assert all(s % period_ns == 0 for s in stamps), f'states every {period_ns} ns of simulated time'
    assert stamp_to_ns(clock[-1][1].clock) % 10_000_000 == 0, '/clock every 10 ms (100 Hz)'


def test_the_physics_timing_agrees_with_the_states_an_outside_subscriber_counts(observer, sim):
    timing = observer.collect(String, '/arm_sim/timing')
    assert observer.wait_for(lambda: len(timing) >= 2, 10.0), 'no /arm_sim/timing'
    counted_from, states_before = time.monotonic(), len(sim)
    reports_before = len(timing)
    assert observer.wait_for(lambda: len(timing) >= reports_before + 4, 10.0)
    counted_rate = (len(sim) - states_before) / (time.monotonic() - counted_from)
    reports = [json.loads(m.data) for _, m in list(timing)[reports_before:]]
    assert set(reports[0]) == {'steps_per_s', 'real_time_factor', 'state_rate_hz',
                               'target_state_rate_hz', 'fell_behind', 'held_fraction',
                               'scheduling'}
    # config/arm_sim.yaml asks for SCHED_FIFO 10: granted, or refused with the reason
    priority = _SIM['realtime_priority']
    assert all(r['scheduling'] == f'SCHED_FIFO {priority}' or r['scheduling'].startswith(
        f'normal (SCHED_FIFO {priority} refused: ') for r in reports), reports[0]
    reported_rate = float(np.mean([r['state_rate_hz'] for r in reports]))
    print(f'\nstates: {reported_rate:.1f}/s reported, {counted_rate:.1f}/s counted; real-time '
          f'factor {np.mean([r["real_time_factor"] for r in reports]):.2f}')
    assert reported_rate == pytest.approx(counted_rate, rel=0.25)
    steps_per_state = PHYSICS_RATE_HZ / STATE_RATE_HZ   # 10 steps of 1 ms (100 Hz at 1 kHz)
    for r in reports:
        assert r['target_state_rate_hz'] == STATE_RATE_HZ and r['held_fraction'] == 0.0
        assert r['steps_per_s'] == pytest.approx(steps_per_state * r['state_rate_hz'],
                                                 abs=2 * steps_per_state)
        assert r['real_time_factor'] == pytest.approx(r['steps_per_s'] / 1000.0)
        assert 0.0 < r['real_time_factor'] < 1.1    # paced on wall time: never ahead of it

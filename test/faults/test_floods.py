"""Floods and malformed messages, node by node, for every subscription docs/interfaces.md
lists (the topics come from the doc, and test/system/test_interface_contract.py checks
that every subscription of the running graph is in it): each node, started as
``ros2 run`` would, gets every topic it subscribes to at 10× its documented rate (at
most 1 kHz a topic) for 10 s, cycling through malformed variants (floods.py) beside a
valid stream where it needs one. It must stay up and keep working, not grow its memory
without bound, name each topic it refused in a warning at most about once a second,
and hold: what it publishes does not move, because every malformed variant would move it.
"""
from __future__ import annotations

import json
import re
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState, Joy
from std_msgs.msg import String

from floods import HUGE_TEXT, TYPES, Flood, bad_diagnostics, bad_images, bad_joints, bad_joys, \
    bad_poses, bad_strings, bad_floats, bad_vectors, bools, flood_rate
from interface_doc import documented_subscriptions
from isle_academy_ros.bringup.graph import CONSOLE_NODE, GRAPH
from isle_academy_ros.geometry import transform
from isle_academy_ros.pedals.layout import load_pedal_layout
from isle_academy_ros.pedals.trackers import load_feet_trackers_config
from isle_academy_ros.recording.bag_reader import BagReader
from isle_academy_ros.shell.messages import pose_stamped, pose_to_matrix
from isle_academy_ros.shell.processes import StopTimeouts
from isle_academy_ros.interfaces.events import FOLLOWING
from isle_academy_ros.shell import qos
from isle_academy_ros.shell.qos import EVENTS
from ros_harness import CONFIG, REPO

pytestmark = pytest.mark.graph

FLOOD_S = 10.0
#: RSS a node may gain over the flood (MB; its queues are bounded by their QoS depth, and
#: DDS keeps each history slot's buffer at the largest sample it held: a base and so much
#: per topic), and in the flood's last third over its first two (the huge variants go out
#: in the first 2 s only: a node's own growth would go on).
MAX_RSS_GAIN_MB = 20.0
MAX_RSS_GAIN_PER_TOPIC_MB = 2.5
MAX_LATE_RSS_GAIN_MB = 10.0
#: Warnings naming a topic per second of flood, at most (one a second per check site).
MAX_WARNINGS_PER_S = 4.0
PARAM_FILES = {node.executable: node.param_files for node in (*GRAPH, CONSOLE_NODE)}
SUBSCRIPTIONS = documented_subscriptions()
FEET = load_feet_trackers_config(CONFIG / 'console.yaml')
CLUTCH = next(p for p in load_pedal_layout(CONFIG / 'pedals.yaml').pedals if p.name == 'clutch')
FLAT = {'left': (-0.15, 0.12, 0.0), 'right': (-0.15, -0.12, 0.0)}
MASTER_HOME = (0.35, -0.12, -0.25)


def rss_mb(pid: int) -> float:
    status = Path(f'/proc/{pid}/status').read_text()
    return next(int(line.split()[1]) for line in status.splitlines()
                if line.startswith('VmRSS:')) / 1024.0


class Stream:
    """A valid input published at ``rate_hz`` from a thread (the device beside the flood)."""

    def __init__(self, observer, kind, topic, make, rate_hz=90.0):
        self.pub = observer.publisher(kind, topic)
        self.make, self.period = make, 1.0 / rate_hz
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        while not self.stop.is_set():
            self.pub.publish(self.make())
            time.sleep(self.period)

    def close(self):
        self.stop.set()
        self.thread.join(timeout=2.0)


def now_stamp(observer):
    return observer.node.get_clock().now().to_msg()


# -- per node: the valid streams beside the flood, the variants, what must hold ----------

def variants_for(sub, node, context) -> list:
    """The malformed variants of ``sub`` for ``node``."""
    n = context.observer.node
    kind, topic = sub.ros_type, sub.topic
    if kind == 'geometry_msgs/msg/PoseStamped':
        if topic.startswith('/vr/trackers/'):
            foot = 'left' if 'left' in topic else 'right'
            return bad_poses(n, 'vr_world', context.tracker_xyz[foot])
        if topic.startswith('/feet/'):
            foot = topic.split('/')[2]
            onto = np.array([CLUTCH.centre_x_m, CLUTCH.centre_y_m, 0.03]) - FLAT[foot]
            return bad_poses(n, 'console', FLAT[foot], displaced=onto)
        if topic.startswith('/vr/'):
            return bad_poses(n, 'vr_world', context.controller_xyz)
        if topic.endswith('/measured_cp') and topic.startswith('/MTM'):
            return bad_poses(n, 'HRSV', MASTER_HOME)
        return bad_poses(n, 'ECM_tip', (0.0, 0.0, 0.1))
    if kind == 'sensor_msgs/msg/JointState':
        if topic.endswith('gripper/measured_js'):
            return bad_joints(n, ['gripper'], [0.5])
        if topic.endswith('jaw/servo_jp'):
            return bad_joints(n, ['jaw'], [0.2])
        dof = 4 if topic.startswith('/ECM/') else 6
        home = context.home.get(topic.split('/')[1], [0.0] * dof)
        return bad_joints(n, [f'joint_{i}' for i in range(dof)], home)
    if kind == 'sensor_msgs/msg/Joy':
        return bad_joys(n)
    if kind == 'std_msgs/msg/String':
        if topic == '/scenario/command':
            return bad_strings(['explode', 'start ../../etc/passwd', 'start no_such_scenario',
                                'abort' + HUGE_TEXT[:10]])
        if topic == '/ECM/scope':
            return bad_strings(['45deg', '0deg 30deg'])
        return bad_strings()
    if kind == 'std_msgs/msg/Float64':
        return bad_floats()
    if kind == 'std_msgs/msg/Bool':
        return bools()
    if kind == 'diagnostic_msgs/msg/DiagnosticArray':
        return bad_diagnostics(['feet_trackers: left foot', 'feet_trackers: right foot'])
    if kind == 'sensor_msgs/msg/Image':
        return bad_images()
    if kind == 'geometry_msgs/msg/Vector3Stamped':
        return bad_vectors()
    raise AssertionError(f'no malformed variants for {kind} ({topic})')


#: Subscriptions a node does not read while idle (polled only when a step needs them) or
#: passes on as they are: flooded, no warning asked.
NOT_READ_IDLE = {('scenario_manager', '/ECM/measured_cp'): 'sampled during a centre step'}
#: What the bridge reads itself; every other topic it forwards to browsers as raw CDR,
#: throttled, without reading it.
BRIDGE_READS = {'/scenario/scene', '/MTMR_PSM1/current_state', '/MTML_PSM2/current_state',
                '/MTMR_PSM2/current_state', '/MTML_PSM1/current_state'}
#: Topics whose every variant is well-formed (a Bool is a Bool): flooded, no warning asked.
NO_WARNING_TYPES = {'std_msgs/msg/Bool', 'sensor_msgs/msg/Image'}


class Context:
    def __init__(self, observer):
        self.observer = observer
        self.home: dict[str, list[float]] = {}
        self.controller_xyz = (0.3, -0.15, 1.0)
        self.tracker_xyz = {foot: tuple(FEET.frames(foot).tracker_in_vr(
            transform(np.eye(3), FLAT[foot]))[:3, 3]) for foot in FLAT}
        self.streams: list[Stream] = []

    def stream(self, kind, topic, make, rate_hz=90.0):
        self.streams.append(Stream(self.observer, kind, topic, make, rate_hz))

    def close(self):
        for s in self.streams:
            s.close()


def master_pose(context):
    return lambda: pose_stamped(transform(None, MASTER_HOME), 'HRSV', now_stamp(context.observer))


def stays_put(observer, topic: str, spread_m: float):
    """Wait for ``topic``'s poses; a check that every one from now on is finite and within
    ``spread_m`` of the others (more than 100 of them)."""
    poses = observer.collect(PoseStamped, topic)
    assert observer.wait_for(lambda: len(poses) > 20, 60.0), f'no {topic}'
    start = len(poses) - 1

    def holds():
        p = np.array([pose_to_matrix(m.pose)[:3, 3] for _, m in poses[start:]])
        assert len(p) > 100 and np.all(np.isfinite(p))
        assert float(np.max(np.ptp(p, axis=0))) < spread_m, f'{topic} moved during the flood'
    return holds


def setup_node(node, context, launcher, tmp_path):
    """Start ``node`` (and what it needs beside it) with its valid streams; return a
    check ``holds()`` for after the flood and the process."""
    observer = context.observer
    params = {'recorder': [f'bag_root:={tmp_path}', 'session_name:=flood'],
              'bridge': ['port:=0', f'url_file:={tmp_path / "url"}']}.get(node, [])
    if node == 'bridge' and not (REPO / 'isle_academy_ros' / 'console' / 'web' / 'dist' /
                                 'app.js').is_file():
        pytest.skip('the page is not built (make console-web)')
    extra = {}
    if node == 'ik_controller':          # the real arm beside it: measured and setpoints
        extra['arm_sim'] = launcher.start(
            'arm_sim', param_files=[CONFIG / f for f in PARAM_FILES['arm_sim']])
        context.stream(PoseStamped, '/MTMR/measured_cp', master_pose(context), 100.0)
    process = launcher.start(node, param_files=[CONFIG / f for f in PARAM_FILES[node]],
                             params=params)

    if node == 'ik_controller':
        commands = observer.collect(JointState, '/PSM1/servo_jp')
        state = observer.collect(String, '/MTMR_PSM1/current_state', EVENTS)
        assert observer.wait_for(lambda: state and state[-1][1].data == FOLLOWING, 60.0), \
            'PSM1 never followed the master'

        def steady():    # following the still master: the last 50 commands the same
            q = np.array([m.position for _, m in commands[-50:]])
            return len(q) == 50 and float(np.max(np.ptp(q, axis=0))) < 1e-9
        assert observer.wait_for(steady, 60.0), 'PSM1 never settled on the still master'
        start = len(commands) - 1

        def holds():
            q = np.array([m.position for _, m in commands[start:]])
            assert len(q) > 500 and np.all(np.isfinite(q))
            assert float(np.max(np.ptp(q, axis=0))) < 1e-6, 'PSM1 moved during the flood'
        return process, holds
    if node == 'arm_sim':
        joints = observer.collect(JointState, '/PSM1/measured_js')
        assert observer.wait_for(lambda: len(joints) > 10, 60.0), 'no measured_js'
        context.home['PSM1'] = list(joints[-1][1].position)
        context.home['PSM2'] = context.home['PSM1']
        start = len(joints)

        def holds():
            q = np.array([m.position for _, m in joints[start:]])
            assert len(q) > 100 and np.all(np.isfinite(q))
            assert float(np.max(np.abs(q - q[0]))) < 2e-3, 'PSM1 moved during the flood'
        return process, holds
    if node == 'master_input':
        T = transform(None, context.controller_xyz)
        context.stream(PoseStamped, '/vr/right_controller/pose',
                       lambda: pose_stamped(T, 'vr_world', now_stamp(observer)))
        context.stream(Joy, '/vr/right_controller/joy', lambda: Joy(axes=[0.0], buttons=[]))
        return process, stays_put(observer, '/MTMR/measured_cp', 1e-9)
    if node == 'feet_trackers':
        rng = np.random.default_rng(1)
        for foot in FLAT:
            xyz = np.array(context.tracker_xyz[foot])
            context.stream(PoseStamped, f'/vr/trackers/tracker_{foot}_foot/pose',
                           lambda xyz=xyz: pose_stamped(
                               transform(None, xyz + rng.normal(0, 1e-5, 3)), 'vr_world',
                               now_stamp(observer)))
        return process, stays_put(observer, '/feet/left/pose', 1e-3)   # the trackers' jitter
    if node == 'pedal_detector':
        for foot in FLAT:
            T = transform(None, FLAT[foot])
            context.stream(PoseStamped, f'/feet/{foot}/pose',
                           lambda T=T: pose_stamped(T, 'console', now_stamp(observer)))
        clutch = observer.collect(Joy, '/footpedals/clutch')
        assert observer.wait_for(lambda: len(clutch) > 5, 60.0), 'no /footpedals/clutch'

        def holds():
            pressed = [m.buttons for _, m in clutch if list(m.buttons) != [0]]
            assert pressed == [], 'the clutch was pressed by malformed feet'
        return process, holds
    if node == 'scenario_manager':
        status = observer.collect(String, '/scenario/status')

        def holds():     # it autostarts alone: the run goes on, none of it ended it
            n = len(status)
            assert observer.wait_for(lambda: len(status) > n + 1, 10.0), 'no status after'
            assert json.loads(status[-1][1].data)['state'] == 'running'
        return process, holds
    if node == 'analytics':
        finals = observer.collect(String, '/score/final')

        def holds():
            assert finals == [], 'a final from malformed input'
        return process, holds
    if node == 'trainee':
        hands = observer.collect(PoseStamped, '/vr/right_controller/pose')
        assert observer.wait_for(lambda: len(hands) > 20, 60.0), 'the trainee is not up'

        def holds():
            n = len(hands)
            assert observer.wait_for(lambda: len(hands) > n + 20, 10.0), 'no poses after'
            p = np.array([pose_to_matrix(m.pose)[:3, 3] for _, m in hands])
            assert np.all(np.isfinite(p))
        return process, holds
    if node == 'recorder':
        def holds():
            process.stop(StopTimeouts(sigint_s=15.0))     # the recorder closes its bag
            with BagReader(tmp_path / 'flood') as reader:
                kept = sum(1 for _ in reader.messages(['/PSM1/measured_js']))
            assert kept > 100, 'the flood was not recorded'
        return process, holds
    if node == 'bridge':
        url_file = tmp_path / 'url'
        assert observer.wait_for(url_file.exists, 60.0), 'the bridge printed no URL'

        def holds():     # the page still opens: its HTTP and the executor are not starved
            import urllib.request
            with urllib.request.urlopen(url_file.read_text().strip(), timeout=10) as page:
                assert page.status == 200
        return process, holds
    raise AssertionError(f'no flood set-up for {node}')


FLOODED_NODES = sorted({s.node for s in SUBSCRIPTIONS})


def test_every_node_the_doc_names_as_a_subscriber_is_flooded():
    assert set(FLOODED_NODES) == set(PARAM_FILES)


@pytest.mark.parametrize('node', FLOODED_NODES)
def test_a_node_flooded_with_malformed_messages_stays_up_bounded_and_holds(
        node, launcher, observer, tmp_path):
    context = Context(observer)
    try:
        process, holds = setup_node(node, context, launcher, tmp_path)
        assert observer.wait_for(lambda: node in observer.node_names(), 30.0)
        subscribed = {t for t, _ in observer.node.get_subscriber_names_and_types_by_node(
            node, '/')}
        mine = [s for s in SUBSCRIPTIONS if s.node == node]
        topics = {s.topic: (TYPES[s.ros_type], flood_rate(s.rate_hz),
                            variants_for(s, node, context)) for s in mine}
        flood = Flood(observer.node, topics, {s.topic: getattr(qos, s.qos) for s in mine})
        time.sleep(1.0)       # discovery of the flood's publishers (nothing is asserted on it)
        before = rss_mb(process.pid)
        reached = flood.run(FLOOD_S, sample=lambda: rss_mb(process.pid))
        rss = flood.samples
        third = len(rss) // 3
        print(f'\n{node}: RSS {before:.1f} → {rss[third]:.1f} → {max(rss):.1f} MB; reached '
              + ', '.join(f'{t} {r:.0f}/s' for t, r in reached.items()))
        assert process.running(), f'{node} died under the flood'
        holds()
        # queues bounded by their QoS depth: memory levels off once they are full
        assert max(rss[2 * third:]) - max(rss[:2 * third]) < MAX_LATE_RSS_GAIN_MB, rss
        assert max(rss) - before < MAX_RSS_GAIN_MB + MAX_RSS_GAIN_PER_TOPIC_MB * len(mine), rss
        for s in mine:
            assert reached[s.topic] >= min(3 * s.rate_hz, 0.3 * flood_rate(s.rate_hz)), \
                f'the flood of {s.topic} reached only {reached[s.topic]:.0f}/s'
    finally:
        context.close()
    log = process.log_path.read_text(errors='replace') if process.log_path else ''
    assert 'Traceback' not in log, log[-3000:]
    for s in mine:
        if s.ros_type in NO_WARNING_TYPES or s.topic not in subscribed or node == 'recorder' \
                or (node, s.topic) in NOT_READ_IDLE or \
                (node == 'bridge' and s.topic not in BRIDGE_READS):
            continue
        said = [line for line in log.splitlines()
                if 'WARN' in line and re.search(rf'{re.escape(s.topic)}(?![\w/])', line)]
        assert said, f'{node}: no warning names {s.topic}'
        assert len(said) <= MAX_WARNINGS_PER_S * (FLOOD_S + 2), \
            f'{node}: {len(said)} warnings name {s.topic}: not rate-limited'

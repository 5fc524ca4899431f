"""The whole graph through bringup, as `make demo` runs it: one scored, recorded session.

An outside rclpy node watches the documented score topics while the demo runs and, after
the final breakdown is out, joins late and still gets it. The bag is checked with the
independent `rosbags` reader. Afterwards no process of the session may be left.
"""
import json
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from geometry_msgs.msg import Vector3Stamped
from rosbags.highlevel import AnyReader
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from isle_academy_ros.shell.qos import EVENT_LOG, LATCHED
from ros_harness import REPO, ros_environment

pytestmark = [pytest.mark.graph, pytest.mark.slow]

BRINGUP = Path(sys.prefix) / 'bin' / 'bringup'
MUST_HAVE_TOPICS = ('/MTMR/measured_cp', '/footpedals/clutch', '/PSM1/measured_js',
                    '/PSM1/measured_cp', '/scenario/status', '/scenario/events',
                    '/score/total', '/score/breakdown', '/score/final')


def start_bringup(domain, tmp_path, *extra):
    log = open(tmp_path / 'bringup.out', 'w')  # noqa: SIM115
    process = subprocess.Popen(
        [str(BRINGUP), '--domain-id', str(domain), '--bag-root', str(tmp_path / 'bags'),
         '--log-dir', str(tmp_path / 'logs'), '--session-name', 'demo_session', *extra],
        cwd=REPO, env=ros_environment(domain), stdout=log, stderr=subprocess.STDOUT,
        start_new_session=True)
    return process, tmp_path / 'bringup.out'


def processes_on_domain(domain):
    """PIDs of processes (other than this one) running with our ROS_DOMAIN_ID."""
    found = []
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            environ = (entry / 'environ').read_bytes().split(b'\0')
        except OSError:
            continue
        if f'ROS_DOMAIN_ID={domain}'.encode() in environ:
            found.append(int(entry.name))
    return found


def read_bag(bag):
    counts = {}
    decoded = {}
    with AnyReader([bag]) as reader:
        for connection, _, raw in reader.messages():
            counts[connection.topic] = counts.get(connection.topic, 0) + 1
            decoded.setdefault(connection.topic, reader.deserialize(raw, connection.msgtype))
    return counts, decoded


def test_demo_runs_a_scored_recorded_session_and_leaves_nothing_behind(ros_domain, tmp_path,
                                                                        observer):
    totals = observer.collect(Vector3Stamped, '/score/total')
    breakdowns = observer.collect(JointState, '/score/breakdown')
    early_final = observer.collect(String, '/score/final', LATCHED)
    scenario_events = observer.collect(String, '/scenario/events', EVENT_LOG)
    process, out = start_bringup(ros_domain, tmp_path, '--linger-s', '8')
    try:
        assert observer.wait_for(lambda: len(totals) > 20 and breakdowns, 120.0), \
            'no live score updates'
        assert observer.wait_for(lambda: early_final, 240.0), 'no final breakdown'
        late_final = observer.collect(String, '/score/final', LATCHED)   # joins late
        assert observer.wait_for(lambda: late_final, 6.0), 'a late joiner missed the final'
        assert process.wait(timeout=60) == 0, out.read_text()
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    text = out.read_text()
    final = json.loads(late_final[-1][1].data)
    assert json.loads(early_final[-1][1].data) == final
    assert final['state'] == 'passed' and final['total'] > 0
    assert 'Final score' in text and 'TOTAL' in text
    completed = [json.loads(m.data) for _, m in scenario_events]
    assert sum(e['type'] == 'repetition_completed' for e in completed) == final['repetitions']
    assert re.search(r'repetition 1/\d+ completed', text)

    live_totals = {round(m.vector.x, 3) for _, m in totals}
    assert len(live_totals) > 1 or final['total'] > 0
    assert [pid for pid in processes_on_domain(ros_domain)] == []

    bag = tmp_path / 'bags' / 'demo_session'
    assert (bag / 'metadata.yaml').is_file() and (bag / 'demo_session_0.mcap').is_file()
    counts, decoded = read_bag(bag)
    missing = [t for t in MUST_HAVE_TOPICS if counts.get(t, 0) == 0]
    assert not missing, f'topics missing from the bag: {missing}'
    assert json.loads(decoded['/score/final'].data) == final
    assert len(decoded['/PSM1/measured_js'].position) == 6
    clutch_values = set()
    with AnyReader([bag]) as reader:
        connections = [c for c in reader.connections if c.topic == '/footpedals/clutch']
        for connection, _, raw in reader.messages(connections=connections):
            clutch_values.update(reader.deserialize(raw, connection.msgtype).buttons)
    assert 1 in clutch_values, 'the trainee never pressed the clutch'
    summary = json.loads((bag / 'score.json').read_text())
    assert summary == final


def test_ctrl_c_mid_session_stops_everything_and_keeps_the_recording(ros_domain, tmp_path,
                                                                     observer):
    status = observer.collect(String, '/scenario/status', LATCHED)

    def running_for(seconds):
        if not status:
            return False
        latest = json.loads(status[-1][1].data)
        return latest['state'] == 'running' and latest['elapsed_s'] >= seconds
    process, out = start_bringup(ros_domain, tmp_path)
    try:
        assert observer.wait_for(lambda: running_for(3.0), 120.0), 'the session never ran'
        os.killpg(process.pid, signal.SIGINT)
        assert process.wait(timeout=60) == 130, out.read_text()
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    assert processes_on_domain(ros_domain) == []
    counts, _ = read_bag(tmp_path / 'bags' / 'demo_session')
    assert counts.get('/PSM1/measured_js', 0) > 100
    assert 'received SIGINT' in out.read_text()

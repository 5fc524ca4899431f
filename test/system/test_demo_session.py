"""The whole graph through bringup, as `make demo` runs it: one scored, recorded session.

The demo runs once for the suite (test/demo_run.py; the recording tests read its bag).
An outside rclpy node watches the documented score topics while the demo runs and, after
the final breakdown is out, joins late and still gets it. The bag is checked with the
independent `rosbags` reader. Afterwards no process of the session may be left.
"""
import json
import os
import re
import signal
import subprocess

import pytest
from rosbags.highlevel import AnyReader
from std_msgs.msg import String

from demo_run import SESSION, processes_on_domain, start_bringup
from isle_academy_ros.config import node_parameters
from isle_academy_ros.shell.qos import LATCHED
from ros_harness import REPO, logs_tail

pytestmark = [pytest.mark.graph, pytest.mark.slow]

MUST_HAVE_TOPICS = ('/MTMR/measured_cp', '/footpedals/clutch', '/PSM1/measured_js',
                    '/PSM1/measured_cp', '/scenario/status', '/scenario/events',
                    '/score/total', '/score/breakdown', '/score/final')


def read_bag(bag):
    counts = {}
    decoded = {}
    with AnyReader([bag]) as reader:
        for connection, _, raw in reader.messages():
            counts[connection.topic] = counts.get(connection.topic, 0) + 1
            decoded.setdefault(connection.topic, reader.deserialize(raw, connection.msgtype))
    return counts, decoded


def test_demo_runs_a_scored_recorded_session_and_leaves_nothing_behind(wall_demo):
    demo = wall_demo
    text = demo.text
    final = json.loads(demo.late_final[-1][1].data)
    assert json.loads(demo.early_final[-1][1].data) == final
    assert final['state'] == 'passed' and final['total'] > 0
    assert 'Final score' in text and 'TOTAL' in text
    completed = [json.loads(m.data) for _, m in demo.scenario_events]
    assert sum(e['type'] == 'repetition_completed' for e in completed) == final['repetitions']
    assert re.search(r'repetition 1/\d+ completed', text)

    live_totals = {round(m.vector.x, 3) for _, m in demo.totals}
    assert len(live_totals) > 1 or final['total'] > 0
    assert demo.left_behind == []

    bag = demo.bag
    assert (bag / 'metadata.yaml').is_file() and (bag / f'{SESSION}_0.mcap').is_file()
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
    counts, _ = read_bag(tmp_path / 'bags' / SESSION)
    assert counts.get('/PSM1/measured_js', 0) > 100
    assert 'received SIGINT' in out.read_text()


def run_demo(domain, tmp_path, *extra):
    """One whole demo through bringup; (final breakdown, bag folder, wall seconds)."""
    import time
    tmp_path.mkdir(parents=True, exist_ok=True)
    started = time.monotonic()
    process, out = start_bringup(domain, tmp_path, '--linger-s', '0', *extra)
    try:
        try:
            code = process.wait(timeout=300)
        except subprocess.TimeoutExpired:
            code = 'still running after 300 s'
        assert code == 0, out.read_text() + logs_tail(tmp_path / 'logs')
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    wall_s = time.monotonic() - started
    bag = tmp_path / 'bags' / SESSION
    return json.loads((bag / 'score.json').read_text()), bag, wall_s


def test_on_simulated_time_the_demo_scores_what_it_scores_on_wall_time(wall_demo, ros_domain,
                                                                    tmp_path):
    wall_final = json.loads((wall_demo.bag / 'score.json').read_text())
    wall_s = wall_demo.wall_s
    sim_final, bag, sim_s = run_demo(ros_domain, tmp_path / 'sim', '--sim-time')
    print(f'\ndemo on wall time {wall_s:.1f} s, on simulated time {sim_s:.1f} s '
          f'(ratio {wall_s / sim_s:.2f}); session {wall_final["metrics"][0]["value"]:.1f} s '
          f'and {sim_final["metrics"][0]["value"]:.1f} s of simulated time')
    for final in (wall_final, sim_final):
        assert final['state'] == 'passed'
        assert final['repetitions_completed'] == final['repetitions']
    assert processes_on_domain(ros_domain) == []
    # Everything in the simulated-time bag is stamped with the simulation's clock, which
    # starts at zero, and /clock itself was recorded.
    counts, decoded = read_bag(bag)
    assert counts.get('/clock', 0) > 100
    stamp = decoded['/PSM1/measured_js'].header.stamp
    assert 0 < stamp.sec + stamp.nanosec * 1e-9 < 3600, 'state is not stamped with simulated time'
    # The same score holds while the wall-time graph keeps up. On a machine too slow for
    # it the masters fall silent past ik_controller's input timeout, the arms hold, the
    # trainee takes longer and loses time points (issue 14: a CPU budget for the graph).
    gap_s, timeout_s = longest_master_silence(wall_demo.bag), ik_input_timeout_s()
    if gap_s > timeout_s and sim_final['total'] != wall_final['total']:
        pytest.skip(f'the wall-time graph did not keep up on this machine: the masters fell '
                    f'silent {gap_s:.2f} s (input_timeout_s {timeout_s:g}), the arms held; '
                    f'wall total {wall_final["total"]:.2f}, simulated {sim_final["total"]:.2f}')
    assert sim_final['total'] == wall_final['total']


def ik_input_timeout_s() -> float:
    """ik_controller's input_timeout_s as config/ik_controller.yaml sets it."""
    return float(node_parameters([REPO / 'config' / 'ik_controller.yaml'],
                                 'ik_controller')['input_timeout_s'])


def longest_master_silence(bag) -> float:
    """The longest gap (s, recording time) between two /MTMR/measured_cp messages while
    the bag's run went on (from its started to its end event)."""
    events, times = [], []
    with AnyReader([bag]) as reader:
        wanted = [c for c in reader.connections
                  if c.topic in ('/MTMR/measured_cp', '/scenario/events')]
        for connection, t, raw in reader.messages(wanted):
            if connection.topic == '/scenario/events':
                events.append((t, json.loads(reader.deserialize(raw, connection.msgtype).data)))
            else:
                times.append(t)
    start = next(t for t, e in events if e['type'] == 'started')
    end = next(t for t, e in events if e['type'] in ('passed', 'failed', 'aborted'))
    inside = [t for t in times if start <= t <= end]
    return max((b - a for a, b in zip(inside, inside[1:])), default=0) / 1e9

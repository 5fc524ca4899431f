"""Nodes killed mid-session (kill -9) through bringup, as docs/safety.md says: a dead
recorder does not end the trainee's run (bringup restarts it into the next file of the same
bag, the run goes on to its final, the bag holds everything before the fault and after the
restart); any other node ends the session, aborted with the reason when it still can be,
with the bag kept and readable."""
import json
import os
import signal
import subprocess
from pathlib import Path

import pytest
from rosbags.highlevel import AnyReader
from std_msgs.msg import String

from demo_run import SESSION, processes_on_domain, start_bringup
from isle_academy_ros.analytics.rescore import score_bag
from isle_academy_ros.recording.bag_metadata import read_metadata
from isle_academy_ros.recording.bag_reader import BagReader
from isle_academy_ros.shell.qos import LATCHED
from ros_harness import logs_tail

pytestmark = pytest.mark.graph


def node_pid(domain: int, executable: str) -> int | None:
    for pid in processes_on_domain(domain):
        try:
            argv = Path(f'/proc/{pid}/cmdline').read_bytes().split(b'\0')
        except OSError:
            continue
        if any(a.endswith(f'/{executable}'.encode()) for a in argv[:2]):
            return pid
    return None


def test_a_recorder_killed_mid_session_is_restarted_into_the_same_bag_and_the_run_goes_on(
        ros_domain, tmp_path, observer):
    status = observer.collect(String, '/scenario/status', LATCHED)

    def running_for(seconds):
        if not status:
            return False
        latest = json.loads(status[-1][1].data)
        return latest['state'] == 'running' and latest['elapsed_s'] >= seconds
    process, out = start_bringup(ros_domain, tmp_path, '--sim-time', '--linger-s', '0')
    try:
        assert observer.wait_for(lambda: running_for(3.0), 120.0), out.read_text()
        victim = node_pid(ros_domain, 'recorder')
        assert victim is not None, 'no recorder process on the domain'
        os.kill(victim, signal.SIGKILL)
        try:
            code = process.wait(timeout=300)
        except subprocess.TimeoutExpired:
            code = 'still running after 300 s'
        text = out.read_text()
        assert code == 0, text + logs_tail(tmp_path / 'logs')
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    assert processes_on_domain(ros_domain) == []
    assert 'recorder exited early (code -9); restarting it into the next file' in text
    bag = tmp_path / 'bags' / SESSION
    final = json.loads((bag / 'score.json').read_text())
    assert final['state'] == 'passed'

    information = read_metadata(bag / 'metadata.yaml')
    assert information['relative_file_paths'] == [f'{SESSION}_0.mcap', f'{SESSION}_1.mcap']
    assert information['custom_data'] == {'recorder_restarts': '1'}
    with BagReader(bag) as reader:                     # strict: both files whole
        per_file = {}
        for message in reader.messages(['/PSM1/measured_js', '/score/final']):
            per_file.setdefault(message.topic, []).append(message.log_time_ns)
    killed_file = BagReader(bag / f'{SESSION}_0.mcap')
    with killed_file as first:
        before = sum(1 for _ in first.messages(['/PSM1/measured_js']))
    assert before > 100, 'the bag lost what was recorded before the fault'
    assert len(per_file['/PSM1/measured_js']) > before + 100, 'nothing recorded after it'
    assert per_file['/score/final'], 'the final is not in the bag'
    with AnyReader([bag]) as reader:
        assert sum(1 for _ in reader.messages()) == information['message_count']
    # Scored again from the bag: the same run, repetitions, time and penalties; the motion
    # the recorder missed while it was down is missing from the economy of motion.
    rescored = score_bag(bag).final
    assert rescored is not None
    for field in ('state', 'repetitions_completed', 'repetitions', 'penalties'):
        assert rescored[field] == final[field], field
    metrics = {m['name']: m for m in final['metrics']}
    again = {m['name']: m for m in rescored['metrics']}
    assert again['time'] == metrics['time']
    assert 0 < again['economy_of_motion']['value'] <= metrics['economy_of_motion']['value']
    print(f"\neconomy of motion live {metrics['economy_of_motion']['value']} m, from the "
          f"bag with its gap {again['economy_of_motion']['value']} m")


@pytest.mark.parametrize('victim', ['ik_controller', 'analytics'])
def test_another_node_killed_mid_session_ends_it_aborted_with_the_bag_kept(
        victim, ros_domain, tmp_path, observer):
    """Any other node: bringup says which died, has the run aborted with that reason when
    the scenario manager and the analytics still can (a partial run never scores as a
    pass), stops everything and exits 1; the bag stays readable."""
    status = observer.collect(String, '/scenario/status', LATCHED)

    def running_for(seconds):
        return bool(status) and json.loads(status[-1][1].data)['state'] == 'running' and \
            json.loads(status[-1][1].data)['elapsed_s'] >= seconds
    process, out = start_bringup(ros_domain, tmp_path, '--sim-time', '--linger-s', '0')
    try:
        assert observer.wait_for(lambda: running_for(3.0), 120.0), out.read_text()
        pid = node_pid(ros_domain, victim)
        assert pid is not None, f'no {victim} process on the domain'
        os.kill(pid, signal.SIGKILL)
        code = process.wait(timeout=120)
        text = out.read_text()
        assert code == 1, text
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    assert processes_on_domain(ros_domain) == []
    assert f'{victim} exited early (code -9)' in text
    bag = tmp_path / 'bags' / SESSION
    with BagReader(bag) as reader:
        finals = [m for m in reader.messages(['/score/final'])]
        samples = sum(1 for _ in reader.messages(['/PSM1/measured_js']))
    assert samples > 100
    with AnyReader([bag]) as reader:
        assert sum(1 for _ in reader.messages()) > samples
    if victim == 'analytics':         # nobody left to score: no final, and none claimed
        assert finals == [] and not (bag / 'score.json').exists()
        return
    assert 'aborting the run: ik_controller (exit -9) died' in text
    final = json.loads((bag / 'score.json').read_text())
    assert final['state'] == 'aborted' and final['reason'] == 'ik_controller (exit -9) died'
    assert len(finals) == 1

"""Nodes killed mid-session (kill -9) through bringup, as docs/safety.md says: the
restartable nodes are started again and the run goes on (a dead recorder into the next
file of the same bag, holding everything before the fault and after the restart; the
arm holds and does not jump when its controller comes back); any other node ends the
session, aborted with the reason when it still can be, with the bag kept and readable."""
import json
import os
import signal
import subprocess

import numpy as np
import pytest
import yaml
from rosbags.highlevel import AnyReader
from geometry_msgs.msg import PoseStamped
from jumps import steps_beyond_the_master
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String

from demo_run import SESSION, left_running, start_bringup
from isle_academy_ros.analytics.rescore import score_bag
from isle_academy_ros.bringup.graph import COMPOSED
from isle_academy_ros.config import node_parameters
from isle_academy_ros.recording.bag_metadata import read_metadata
from isle_academy_ros.recording.bag_reader import BagReader
from isle_academy_ros.robot.kinematics import PSM_CHAIN, forward_kinematics
from isle_academy_ros.shell.messages import stamp_to_ns
from isle_academy_ros.shell.qos import LATCHED, SCORED_STREAM
from ros_harness import REPO, logs_tail, ros_environment, wait_until

pytestmark = pytest.mark.graph


FAULTS = REPO / '.venv' / 'bin' / 'faults'


def faults(domain: int, *actions: str, pause_s: float = 0.0) -> str:
    """Run the ``faults`` command on the session's domain, as a user would; its output."""
    done = subprocess.run([str(FAULTS), '--domain-id', str(domain), '--pause-s', str(pause_s),
                           *actions], cwd=REPO, env=ros_environment(domain),
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout


def sent_at(pair):
    """The time of a ``(time, message)`` pair that ``observer.collect`` gives."""
    return pair[0]


def kill_mid_session(domain, tmp_path, observer, victims, *extra, expect=0,
                     while_down=None, sim_time=True) -> str:
    """Run the demo through bringup (simulated time), kill -9 ``victims`` (maybe none) once
    the run has gone 3 s, then call ``while_down(out)`` if given, and wait for bringup to exit with
    ``expect``; bringup's output. Nothing of the session may be left running."""
    status = observer.collect(String, '/scenario/status', LATCHED)

    def running_for(seconds):
        return bool(status) and json.loads(status[-1][1].data)['state'] == 'running' and \
            json.loads(status[-1][1].data)['elapsed_s'] >= seconds
    clock = ('--sim-time',) if sim_time else ()
    process, out = start_bringup(domain, tmp_path, *clock, '--linger-s', '0', *extra)
    try:
        assert observer.wait_for(lambda: running_for(3.0), 120.0), \
            out.read_text() + f'\nlast status heard: {status[-1][1].data if status else None}' + \
            logs_tail(tmp_path / 'logs', lines=40)
        if victims:
            said = faults(domain, *(f'kill:{name}' for name in victims))
            assert said.count('[faults] killed') == len(victims), said
        if while_down is not None:
            while_down(out)
        try:
            code = process.wait(timeout=300)
        except subprocess.TimeoutExpired:
            code = 'still running after 300 s'
        text = out.read_text()
        assert code == expect, text + logs_tail(tmp_path / 'logs')
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    assert left_running(domain) == [], text
    return text


@pytest.mark.parametrize('victim', ['trainee', 'scenario_manager', 'analytics', 'arm_sim'])
def test_another_node_killed_mid_session_ends_it_aborted_with_the_bag_kept(
        victim, ros_domain, tmp_path, observer):
    """Any other node: bringup says which died, has the run aborted with that reason when
    the scenario manager and the analytics still can (a partial run never scores as a
    pass; for a dead scenario manager bringup sends the ``aborted`` event it would have
    sent), stops everything and exits 1; the bag stays readable. On simulated time arm_sim
    is the clock: once it is dead nothing more happens on that clock, so, as without the
    analytics, there is no final, and none is claimed."""
    text = kill_mid_session(ros_domain, tmp_path, observer, [victim], expect=1)
    assert f'{victim} exited early (code -9)' in text
    bag = tmp_path / 'bags' / SESSION
    with BagReader(bag) as reader:
        finals = list(reader.messages(['/score/final']))
        samples = sum(1 for _ in reader.messages(['/PSM1/measured_js']))
    assert samples > 100
    with AnyReader([bag]) as reader:
        assert sum(1 for _ in reader.messages()) > samples
    if victim in ('analytics', 'arm_sim'):     # no final, and none claimed
        assert finals == [] and not (bag / 'score.json').exists()
        return
    assert f'aborting the run: {victim} (exit -9) died' in text
    final = json.loads((bag / 'score.json').read_text())
    assert final['state'] == 'aborted' and final['reason'] == f'{victim} (exit -9) died'
    assert len(finals) == 1
    if victim == 'scenario_manager':   # the stand-in event is in the bag: rescored alike
        rescored = score_bag(bag).final
        assert rescored['state'] == 'aborted' and rescored['reason'] == final['reason']
        assert rescored['total'] == final['total']


def page_status(url: str) -> int | None:
    import urllib.error
    import urllib.request
    try:
        with urllib.request.urlopen(url, timeout=2.0) as answer:
            return answer.status
    except (urllib.error.URLError, OSError):
        return None


RESTARTABLE = ('recorder', 'master_input', 'feet_trackers', 'pedal_detector', 'ik_controller',
               'bridge')


def test_the_restartable_nodes_killed_at_once_are_restarted_and_the_run_goes_on(
        ros_domain, tmp_path, observer):
    """kill -9 of every restartable node together: each is started again, the run passes;
    the recorder goes on in the next file of the same bag (everything before the fault and
    after the restart in it), PSM1 holds and does not jump when its controller is back,
    the printed console URL opens the page again."""
    commands = observer.collect(JointState, '/PSM1/servo_jp', sent=True)
    setpoints = observer.collect(JointState, '/PSM1/setpoint_js', sent=True)
    url_file = tmp_path / 'logs' / SESSION / 'console_url.txt'

    def reopen(out):   # the restarted bridge keeps its port and token: the URL opens again
        url = url_file.read_text().strip()
        assert wait_until(lambda: page_status(url) == 200, 60.0), out.read_text()
    text = kill_mid_session(ros_domain, tmp_path, observer, RESTARTABLE, '--watch',
                            '--console-port', '0', while_down=reopen)
    url = url_file.read_text().strip()
    for name in RESTARTABLE:
        how = 'into the next file' if name == 'recorder' else 'as before (restart 1 of 3)'
        assert f'{name} exited early (code -9); restarting it {how}' in text, name
    assert text.count(f'web console: {url}') == 1

    # ik_controller was down: PSM1's commands stop, then go on. The arm's setpoint (what
    # arm_sim took, published all along) holds, and its first step once the restarted
    # controller takes over is no jump. (The commands themselves can reach this observer
    # seconds after arm_sim, which may discover the new controller sooner: the first
    # command seen is then not the first sent, and the step to it is the motion between.)
    [(_, pause, down_s, up_s)] = steps_across_the_longest_pauses(
        sorted(commands, key=sent_at), 1)
    ordered = sorted(setpoints, key=sent_at)
    steps = setpoint_steps(ordered, down_s, up_s + 5.0)
    assert steps, 'the setpoint never moved on after the restart'
    before = setpoint_steps(ordered, down_s - 3.0, down_s)
    print(f'\ncommands paused {pause:.2f} s; the setpoint\'s first step after it '
          f'{steps[0] * 1e3:.3f} mm (the largest of the {len(steps) - 1} next: '
          f'{max(steps[1:], default=0.0) * 1e3:.3f} mm, of the {len(before)} in the 3 s '
          f'before the fault: {max(before, default=0.0) * 1e3:.3f} mm)')
    # The setpoint is sampled at the state rate, so most of its steps are 0 (no new
    # command yet) and ordinary motion is the largest step of the seconds around the fault
    # (in one CI run: 1.251 mm across it, 1.300 mm among the 373 after it).
    assert no_jump(steps[0], max(steps[1:], default=0.0), max(before, default=0.0)), \
        'the arm jumped when its restarted controller took over'
    assert pause > 0.3, 'no pause in the commands while it was down'

    bag = tmp_path / 'bags' / SESSION
    final = json.loads((bag / 'score.json').read_text())
    assert final['state'] == 'passed'

    information = read_metadata(bag / 'metadata.yaml')
    assert information['relative_file_paths'] == [f'{SESSION}_0.mcap', f'{SESSION}_1.mcap']
    assert information['custom_data'] == {'recorder_restarts': '1'}
    with BagReader(bag) as reader:                     # strict: both files whole
        per_topic = {}
        for message in reader.messages(['/PSM1/measured_js', '/score/final']):
            per_topic.setdefault(message.topic, []).append(message.log_time_ns)
    with BagReader(bag / f'{SESSION}_0.mcap') as first:
        before = sum(1 for _ in first.messages(['/PSM1/measured_js']))
    assert before > 100, 'the bag lost what was recorded before the fault'
    assert len(per_topic['/PSM1/measured_js']) > before + 100, 'nothing recorded after it'
    assert per_topic['/score/final'], 'the final is not in the bag'
    with AnyReader([bag]) as reader:
        assert sum(1 for _ in reader.messages()) == information['message_count']
    # Scored again from the bag: the same run, repetitions and time; penalties counted from
    # events the same; those measured on samples (time out of view, the master workspace,
    # energy time) and the economy of motion miss the gap's samples.
    rescored = score_bag(bag).final
    assert rescored is not None
    for field in ('state', 'repetitions_completed', 'repetitions'):
        assert rescored[field] == final[field], field
    sampled = {'instruments_out_of_view', 'master_workspace_range', 'misapplied_energy'}
    for live, offline in zip(final['penalties'], rescored['penalties'], strict=True):
        assert live['name'] == offline['name']
        if live['name'] in sampled:
            assert offline.get('value', 0) <= live.get('value', 0) + 1e-3, live['name']
        else:
            assert offline == live, live['name']
    metrics = {m['name']: m for m in final['metrics']}
    again = {m['name']: m for m in rescored['metrics']}
    assert again['time'] == metrics['time']
    # the bag misses the gap's samples; the live analytics may miss some too while six
    # nodes start again on two cores (2.824 live vs 2.955 m from the bag in one run)
    live_m, bag_m = (m['economy_of_motion']['value'] for m in (metrics, again))
    print(f'\neconomy of motion live {live_m} m, from the bag with its gap {bag_m} m')
    assert bag_m > 0 and abs(bag_m - live_m) <= 0.1 * live_m


def test_composed_the_inputs_group_killed_is_restarted_and_the_run_goes_on(
        ros_domain, tmp_path, observer):
    """bringup --compose: the light nodes run several to a process, and the demo passes as
    it does with one process per node; the ``inputs`` group (every node of it restartable)
    killed with kill -9 is started again as one and the run goes on; the session ends
    passed."""
    text = kill_mid_session(ros_domain, tmp_path, observer, ['inputs'], '--compose')
    for group, members in COMPOSED.items():
        assert f"started {group} (pid " in text and f"{', '.join(members)})" in text, group
    assert 'inputs exited early (code -9); restarting it as before (restart 1 of 3)' in text
    final = json.loads((tmp_path / 'bags' / SESSION / 'score.json').read_text())
    assert final['state'] == 'passed', text
    logs = tmp_path / 'logs' / SESSION
    assert (logs / 'inputs_restart_1.log').is_file()
    assert not (logs / 'master_input.log').exists(), 'master_input ran alone'


def longest_pause(commands, start_s: float, end_s: float) -> int:
    """Where PSM1's commands (in the order sent) pause longest, of the pauses that began
    while a fault was on (``start_s`` .. ``end_s``, monotonic s as the observer stamps
    them): the index of the last command before it."""
    times = np.array([t for t, _ in commands], dtype=float) / 1e9
    gaps = np.diff(times)
    during = np.flatnonzero((times[:-1] >= start_s - 0.5) & (times[:-1] <= end_s))
    assert len(during), 'no command around the fault'
    return int(during[np.argmax(gaps[during])])


def no_jump(step: float, *ordinary: float) -> bool:
    """A step under 1 mm, or no larger than ordinary motion (``ordinary``: steps of the
    same arm away from the fault, m): a hand moving fast makes ordinary steps of more than
    1 mm (the largest seen 3.95 mm, p99 0.8 mm), as the controller sends one command per
    10-ms step of the simulated clock."""
    return step < 1e-3 or step <= max(ordinary, default=0.0)


def steps_across_the_longest_pauses(commands, count: int
                                    ) -> list[tuple[float, float, float, float]]:
    """PSM1's commands around their ``count`` longest pauses, in time order: for each, the
    tip distance (m) from the last command before it to the first after it, the pause (s),
    and when it began and ended (s, the times of ``commands``)."""
    times = np.array([t for t, _ in commands], dtype=float) / 1e9
    gaps = sorted(np.argsort(np.diff(times))[::-1][:count])
    found = []
    for gap in gaps:
        tips = [forward_kinematics(PSM_CHAIN, np.array(commands[i][1].position))[:3, 3]
                for i in (gap, gap + 1)]
        found.append((float(np.linalg.norm(tips[1] - tips[0])),
                      float(times[gap + 1] - times[gap]), times[gap], times[gap + 1]))
    return found


def setpoint_steps(setpoints, start_s: float, end_s: float) -> list[float]:
    """The tip distances (m) between consecutive ones of PSM1's ``setpoints`` sent within
    ``start_s`` .. ``end_s``, from the first that moved on: while no controller commands
    the arm, its setpoint holds; the first step is where the restarted one took over."""
    tips = [forward_kinematics(PSM_CHAIN, np.array(m.position))[:3, 3]
            for t, m in setpoints if start_s <= t / 1e9 <= end_s]
    steps = [float(np.linalg.norm(b - a)) for a, b in zip(tips, tips[1:], strict=False)]
    moved = next((k for k, step in enumerate(steps) if step > 1e-7), len(steps))
    return steps[moved:]


#: Stalled: the node itself (master_input for less than arm_sim's pace_silence_s, 2 s: on
#: simulated time the physics, and with it the trainee's hand, waits for it all along);
#: dropped: the input of pedal_detector (feet_trackers stopped); each with the topic that
#: shows it.
INJECTED = (('stall', 'ik_controller', 2.0, '/PSM1/servo_jp', JointState),
            ('stall', 'master_input', 1.5, '/MTMR/measured_cp', PoseStamped),
            ('drop', 'pedal_detector', 1.0, '/feet/left/pose', PoseStamped))


#: arm_sim's pace_silence_s: a pace topic silent this long no longer holds the physics.
PACE_SILENCE_S = yaml.safe_load((REPO / 'config' / 'arm_sim.yaml').read_text())[
    '/**']['ros__parameters']['pace_silence_s']

#: ik_controller's input_timeout_s (ns): it follows a master it heard within this, and
#: holds and re-anchors across a longer silence (of the master or of its own periods).
INPUT_TIMEOUT_NS = int(float(node_parameters([REPO / 'config' / 'ik_controller.yaml'],
                                             'ik_controller')['input_timeout_s']) * 1e9)

#: How long after a fault's pause (s of the controller's clock) every step of PSM1 is
#: checked against its master: the arm catches up with what the master did meanwhile.
CATCH_UP_S = 0.5


def silences(received, start_s: float, end_s: float, shortest_s: float = 0.1,
             begun_by_s: float | None = None) -> list[float]:
    """The gaps (s) longer than ``shortest_s`` between two messages of ``received`` that
    overlap ``start_s`` .. ``end_s`` (monotonic s as the observer stamps them); with
    ``begun_by_s``, only those that began from then until ``end_s`` (a fault's own: not
    one still going on from the fault before it, nor one the next fault began)."""
    times = np.sort(np.array([t for t, _ in received], dtype=float)) / 1e9
    gaps = np.diff(times)
    overlap = (times[1:] >= start_s) & (times[:-1] <= end_s) & (gaps > shortest_s)
    if begun_by_s is not None:
        overlap &= (times[:-1] >= begun_by_s) & (times[:-1] <= end_s)
    return [float(g) for g in gaps[overlap]]


def longest_gap(received, start_s: float, end_s: float) -> float:
    """The longest gap (s) between two messages of ``received`` that overlaps a fault
    (``start_s`` .. ``end_s``, monotonic s as the observer stamps them)."""
    return max(silences(received, start_s, end_s, 0.0), default=0.0)


def test_a_node_stalled_or_its_input_dropped_lets_the_arm_hold_and_go_on_without_a_jump(
        ros_domain, tmp_path, observer):
    """Through the ``faults`` command, 1 s apart: ik_controller stalled 2 s, master_input
    1.5 s (SIGSTOP, then SIGCONT), pedal_detector's input dropped 1 s: each shows as a gap
    that long on the topic it stops; the arm holds, and when the input comes back it does
    not jump: from the last command before the pause through the next ``CATCH_UP_S`` of
    its clock, no step of PSM1 goes farther than its master (MTMR) took it (jumps.py:
    α times the master's motion between the samples the two commands can have been
    computed from); the physics, which waits for the graph on simulated time, steps on
    once the node is back; the run goes on and passes."""
    import time
    # the times the nodes sent them: what a stopped node had on its way arrives late
    commands = observer.collect(JointState, '/PSM1/servo_jp', SCORED_STREAM, sent=True)
    states = observer.collect(JointState, '/PSM1/measured_js', sent=True)
    shown = {topic: observer.collect(kind, topic, sent=True) for *_, topic, kind in INJECTED}
    # every master sample (its publisher keeps 4 s of them: none lost to a slow observer)
    # and the motion scale in use, which ik_controller announces latched
    masters = observer.collect(PoseStamped, '/MTMR/measured_cp', SCORED_STREAM)
    scales = observer.collect(Float64, '/console/teleop/scale', LATCHED)
    windows = []

    def stall(out):
        for kind, node, seconds, *_ in INJECTED:
            start = time.monotonic()
            said = faults(ros_domain, f'{kind}:{node}:{seconds:g}')
            windows.append((start, time.monotonic()))
            assert said.startswith('[faults] '), said
            time.sleep(1.0)
    kill_mid_session(ros_domain, tmp_path, observer, [], while_down=stall)   # no kill: stalls
    final = json.loads((tmp_path / 'bags' / SESSION / 'score.json').read_text())
    assert final['state'] == 'passed'
    ordered = sorted(commands, key=sent_at)
    tips = np.array([forward_kinematics(PSM_CHAIN, np.array(m.position))[:3, 3]
                     for _, m in ordered])
    stamps = np.array([stamp_to_ns(m.header.stamp) for _, m in ordered], dtype=np.int64)
    steps = np.linalg.norm(np.diff(tips, axis=0), axis=1)
    assert scales, 'ik_controller never said its motion scale'
    scale = max(m.data for _, m in scales)
    master_stamps = [stamp_to_ns(m.header.stamp) for _, m in masters]
    master_positions = [(m.pose.position.x, m.pose.position.y, m.pose.position.z)
                        for _, m in masters]
    sent = np.array(sorted(t for t, _ in commands), dtype=float)[:-1] / 1e9
    away = np.ones(len(steps), dtype=bool)
    for start, end in windows:
        away &= (sent < start - 1.0) | (sent > end + PACE_SILENCE_S + 1.0)
    ordinary = float(steps[away].max())
    print(f'\nthe steps between two commands of the run: p99 {np.percentile(steps, 99) * 1e3:.3f}'
          f' mm, largest away from the faults {ordinary * 1e3:.3f} mm')
    for (kind, node, seconds, topic, _), window in zip(INJECTED, windows, strict=True):
        gap = longest_gap(list(shown[topic]), *window)
        last = longest_pause(ordered, *window)
        pause = (ordered[last + 1][0] - ordered[last][0]) / 1e9
        stamped = (stamps[last + 1] - stamps[last]) / 1e9
        jump, after = steps[last], float(max(steps[last + 1:last + 4], default=0.0))
        # the step across the pause and the catch-up after it: each within the master's
        # motion (the first command after a stall can take several of the master's
        # samples at once, the newest winning: more than one ordinary step, no jump)
        checked = np.flatnonzero((np.arange(len(steps)) >= last) &
                                 (stamps[1:] <= stamps[last + 1] + int(CATCH_UP_S * 1e9)))
        beyond, closest = steps_beyond_the_master(
            stamps, tips, master_stamps, master_positions, scale, INPUT_TIMEOUT_NS, checked)
        # on simulated time the physics waits for the stalled node, and not much longer:
        # once it is back, every node hears the time again (arm_sim says it again while
        # it holds) and the world steps on; what the stopped node's input lost on the
        # way holds nothing back (LATEST subscriptions: without them, the samples behind
        # a lost one waited for its repair, and the world for them, until the topic
        # counted as silent, PACE_SILENCE_S later; the pacing's usual short holds, under
        # 0.5 s, are not counted)
        # the holds this fault began, while its node was stopped (under load the one
        # before may still be ending, and the next fault's may begin within a second)
        held = silences(list(states), window[0], window[1], shortest_s=0.5,
                        begun_by_s=window[0] - 0.25)
        print(f'\n{kind} {node} {seconds:g} s: {topic} silent {gap:.2f} s, PSM1 held '
              f'{pause:.2f} s ({stamped:.3f} s of its clock); the step across it '
              f'{jump * 1e3:.3f} mm (then {after * 1e3:.3f}); of the {len(checked)} steps '
              f'from it, the nearest to outrunning the master {closest.moved_m * 1e3:.3f} '
              f'of {closest.explained_m * 1e3:.3f} mm; the physics held '
              f'{" + ".join(f"{h:.2f}" for h in held)} s')
        assert gap > 0.8 * seconds, f'{kind} {node}: {topic} never stopped'
        assert not beyond, f'{kind} {node}: PSM1 jumped: ' + ', '.join(
            f'{s.moved_m * 1e3:.3f} mm where its master moved it {s.explained_m * 1e3:.3f} '
            f'(step {s.index - last} from the pause, '
            f'{(stamps[s.index] - stamps[last]) / 1e9:.3f} s after it)' for s in beyond)
        # not much longer than the node was silent (under load a continued process takes
        # a moment to speak again)
        assert sum(held) < max(seconds, gap) + 0.5, \
            f'{kind} {node}: the physics held on after it'

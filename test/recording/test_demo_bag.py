"""The bag of a real demo session (the suite's one demo run, test/demo_run.py): it opens
in the independent readers, scores offline to the live final exactly, makes reports, and
re-simulates: its master and pedal topics replayed into a fresh arm_sim + ik_controller
drive PSM1 along the recorded trajectory."""
import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import ros_harness
from demo_run import SESSION
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader

from isle_academy_ros.analytics.rescore import score_bag
from isle_academy_ros.recording.bag_reader import BagReader
from isle_academy_ros.recording.decoding import decoded_messages
from isle_academy_ros.reports.report_cli import write_reports

pytestmark = [pytest.mark.graph, pytest.mark.slow]

CHROMIUM = Path('/usr/bin/chromium')


@pytest.fixture(scope='module')
def demo_bag(request):
    """The bag of the suite's one demo run (test/demo_run.py); ISLE_DEMO_BAG=<bag folder
    of a demo session named demo_session> reuses one instead (while developing)."""
    if os.environ.get('ISLE_DEMO_BAG'):
        return Path(os.environ['ISLE_DEMO_BAG'])
    return request.getfixturevalue('wall_demo').bag


def live_final(bag):
    with BagReader(bag) as reader:
        finals = [json.loads(m.message.data) for m in decoded_messages(reader, ['/score/final'])]
    assert finals, 'no /score/final in the demo bag'
    return finals[-1]


def scored_samples_report(bag) -> str:
    """The joint samples of the run per arm (count, first and last stamp in ns): those the
    bag holds, and those the live analytics scored (its last ``/analytics/status``)."""
    stamps, events, status = {}, {}, {}
    with BagReader(bag) as reader:
        for m in decoded_messages(reader, ['/scenario/events', '/analytics/status',
                                           '/PSM1/measured_js', '/PSM2/measured_js']):
            if m.topic == '/scenario/events':
                event = json.loads(m.message.data)
                events.setdefault(event['type'], event['stamp_ns'])
            elif m.topic == '/analytics/status':
                status = json.loads(m.message.data)
            else:
                stamp = m.message.header.stamp
                stamps.setdefault(m.topic.split('/')[1], []).append(
                    stamp.sec * 1_000_000_000 + stamp.nanosec)
    start = events.get('started', 0)
    end = next((events[k] for k in ('passed', 'failed', 'aborted') if k in events), 0)
    in_bag = {arm: [s for s in sorted(v) if start <= s <= end] for arm, v in stamps.items()}
    return (f"joint samples of the run {start}..{end}: in the bag "
            f"{ {arm: [len(v), v[0], v[-1]] if v else [0] for arm, v in in_bag.items()} }, "
            f"scored live {status.get('scored')}; taken live {status.get('topics')}")


def test_every_message_of_the_demo_bag_decodes_with_rosbags_and_with_mcap_ros2(demo_bag):
    with BagReader(demo_bag) as reader:
        expected = {name: info.message_count for name, info in reader.topics.items()}
    assert expected['/PSM1/measured_js'] > 100
    for target in (demo_bag, demo_bag / f'{SESSION}_0.mcap'):
        decoded = {}
        with AnyReader([target]) as reader:
            for connection, _, raw in reader.messages():
                reader.deserialize(raw, connection.msgtype)
                decoded[connection.topic] = decoded.get(connection.topic, 0) + 1
        assert decoded == {t: n for t, n in expected.items() if n}, target
    decoded = {}
    with open(demo_bag / f'{SESSION}_0.mcap', 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == 'ros2'
        for _, channel, _, message in reader.iter_decoded_messages(log_time_order=False):
            assert message is not None
            decoded[channel.topic] = decoded.get(channel.topic, 0) + 1
    assert decoded == {t: n for t, n in expected.items() if n}


def test_score_of_the_demo_bag_equals_the_live_final_breakdown_recorded_in_it(demo_bag,
                                                                              tmp_path):
    recorded = live_final(demo_bag)
    assert recorded['state'] == 'passed' and recorded['total'] > 0
    assert score_bag(demo_bag).final == recorded, scored_samples_report(demo_bag)
    result = subprocess.run([str(ros_harness.BIN / 'score'), str(demo_bag), '--json',
                             str(tmp_path / 'final.json')], capture_output=True, text=True,
                            timeout=120, env=ros_harness.ros_environment(0))
    assert result.returncode == 0, result.stderr
    assert 'TOTAL' in result.stdout and '100.0 %' in result.stderr   # table and progress
    assert json.loads((tmp_path / 'final.json').read_text()) == recorded
    assert json.loads((demo_bag / 'score.json').read_text()) == recorded


def test_the_bag_holds_every_scored_stream_from_before_the_run_began(demo_bag):
    # bringup starts the run once the recorder and the analytics hear each of them
    streams = ('/PSM1/measured_js', '/PSM2/measured_js', '/MTMR/measured_cp',
               '/MTML/measured_cp')
    first = {}
    with BagReader(demo_bag) as reader:
        for m in decoded_messages(reader, ['/scenario/events', *streams]):
            if m.topic == '/scenario/events':
                event = json.loads(m.message.data)
                if event['type'] == 'started':
                    break
            else:
                first.setdefault(m.topic, m.log_time_ns)
    assert event['type'] == 'started', 'no started event in the demo bag'
    assert sorted(first) == sorted(streams), f'not recorded before the start: {first}'


def test_score_of_a_bag_without_a_finished_run_says_so_and_exits_1(demo_bag, tmp_path):
    cut = tmp_path / 'cut.mcap'
    data = (demo_bag / f'{SESSION}_0.mcap').read_bytes()
    cut.write_bytes(data[:len(data) // 3])
    result = subprocess.run([str(ros_harness.BIN / 'score'), str(cut), '--quiet'],
                            capture_output=True, text=True, timeout=120,
                            env=ros_harness.ros_environment(0))
    assert result.returncode == 1, result.stderr
    assert 'no run ended in this bag' in result.stderr


def test_report_writes_a_self_contained_session_page_and_a_cohort_page(demo_bag, tmp_path):
    # a second "run" of the same trainee: the same bag under another name
    again = tmp_path / 'bags' / 'second_run'
    shutil.copytree(demo_bag, again)
    (again / f'{SESSION}_0.mcap').rename(again / 'second_run_0.mcap')
    (again / 'metadata.yaml').write_text(
        (again / 'metadata.yaml').read_text().replace(f'{SESSION}_0.mcap', 'second_run_0.mcap'))
    written = write_reports([demo_bag, again], tmp_path / 'out', stream=None)
    assert [p.name for p in written] == [f'{SESSION}.html', f'{SESSION}_.html', 'cohort.html']
    page = written[0].read_text()
    for part in ('Score breakdown', 'economy_of_motion', 'TOTAL', 'Instrument-tip paths',
                 'Pedal timeline', 'clutch', 'Instructions followed', 'Touch the ball',
                 'repetition_completed', 'Recomputed from the bag'):
        assert part in page, part
    assert page.count('<svg') >= 3
    assert '<script' not in page and 'http://' not in page.replace(
        'http://www.w3.org/2000/svg', '') and 'https://' not in page
    cohort = written[-1].read_text()
    assert 'learning curve' in cohort and 'wrist_articulation_1' in cohort
    assert cohort.count(f'href="{SESSION}') == 2


@pytest.mark.skipif(not CHROMIUM.exists(), reason='no /usr/bin/chromium on this machine')
def test_the_session_report_renders_in_headless_chromium(demo_bag, tmp_path):
    page = write_reports([demo_bag], tmp_path, stream=None)[0]
    shot = tmp_path / 'shot.png'
    subprocess.run([str(CHROMIUM), '--headless', '--no-sandbox', '--disable-gpu',
                    f'--screenshot={shot}', '--window-size=1100,1800', page.as_uri()],
                   capture_output=True, timeout=120)
    assert shot.is_file() and shot.stat().st_size > 20_000


RESIM_INPUTS = ('/MTMR/measured_cp', '/MTML/measured_cp', '/MTMR/gripper/measured_js',
                '/MTML/gripper/measured_js', '/footpedals/clutch', '/footpedals/camera',
                '/footpedals/arm_switch', '/footpedals/cam_minus', '/footpedals/cam_plus',
                '/scenario/scene')     # the props of each repetition, so the world is the same


def recorded_joints(bag, topic):
    """(log times s, positions n×6) of a recorded joint-state topic."""
    with BagReader(bag) as reader:
        rows = [(m.log_time_ns, list(m.message.position))
                for m in decoded_messages(reader, [topic])]
    return np.array([t for t, _ in rows]) / 1e9, np.array([q for _, q in rows])


def test_replaying_the_recorded_master_and_pedal_topics_re_drives_psm1_along_its_trajectory(
        demo_bag, launcher, observer):
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import JointState

    from isle_academy_ros.shell.qos import EVENTS
    joints = observer.collect(JointState, '/PSM1/measured_js', EVENTS)
    masters = observer.collect(PoseStamped, '/MTMR/measured_cp', EVENTS, raw=True)
    launcher.start('arm_sim', param_files=[ros_harness.CONFIG / 'cart.yaml',
                                           ros_harness.CONFIG / 'arm_sim.yaml'])
    launcher.start('ik_controller', params=['use_sim_time:=true'],
                   param_files=[ros_harness.CONFIG / 'cart.yaml',
                                ros_harness.CONFIG / 'ik_controller.yaml'])
    assert observer.wait_for(lambda: len(joints) > 10, 60.0), 'arm_sim is not publishing'
    include = json.dumps(list(RESIM_INPUTS))
    replay = launcher.start('replay', params=[f'bag:={demo_bag}', f'include_topics:={include}',
                                              'publish_clock:=true', 'clock_rate_hz:=500.0',
                                              'wait_for_subscribers_s:=20.0'])
    assert ros_harness.wait_until(lambda: not replay.running(), 240.0), 'replay did not end'
    assert replay.returncode() == 0, replay.log_tail()

    # the replayed master payloads are recorded bytes, in order (a loaded machine may drop
    # a few on the way to this observer: keep-last queues)
    with BagReader(demo_bag) as reader:
        recorded = [(m.data, m.log_time_ns) for m in reader.messages(['/MTMR/measured_cp'])]
    index = {data: k for k, (data, _) in enumerate(recorded)}
    got = [index.get(bytes(data)) for _, data in masters]
    assert None not in got and got == sorted(got), 'replayed bytes differ from the recording'
    assert len(got) >= 0.9 * len(recorded), f'only {len(got)} of {len(recorded)} arrived'

    # align the re-simulation with the recording on the master stream, then compare PSM1
    offset_s = float(np.median([t / 1e9 - recorded[k][1] / 1e9
                                for (t, _), k in zip(masters, got)]))
    master_log_s = np.array([t for _, t in recorded]) / 1e9
    t_rec, q_rec = recorded_joints(demo_bag, '/PSM1/measured_js')
    simulated = list(joints)                 # arm_sim keeps publishing: a snapshot
    t_sim = np.array([t for t, _ in simulated]) / 1e9 - offset_s
    q_sim = np.array([list(m.position) for _, m in simulated])
    inside = (t_sim >= master_log_s[0]) & (t_sim <= master_log_s[-1])
    errors = np.abs(np.stack([np.interp(t_sim[inside], t_rec, q_rec[:, j]) - q_sim[inside, j]
                              for j in range(6)], axis=1))
    p95 = np.percentile(errors, 95, axis=0)
    print(f'PSM1 re-simulation error p95 per joint {np.round(p95, 4)}, '
          f'max {np.round(errors.max(axis=0), 4)}')
    # tolerance: see docs/recording.md (re-simulation)
    tolerance = np.array([0.15, 0.15, 0.02, 0.15, 0.15, 0.15])
    assert np.all(p95 <= tolerance), f'p95 {p95} above {tolerance}'
    moved = np.ptp(q_sim[inside], axis=0)
    assert np.all(moved[[0, 1, 2]] >= 0.5 * np.ptp(q_rec, axis=0)[[0, 1, 2]]), \
        f'the re-simulated arm hardly moved: {moved}'

"""The recorder as a process: topics from the graph into a bag rosbags reads back."""
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import ros_harness
from rosbags.highlevel import AnyReader

from isle_academy_ros.recording.bag_metadata import read_metadata
from isle_academy_ros.recording.bag_reader import BagReader
from isle_academy_ros.recording.recorder_core import parse_status

pytestmark = pytest.mark.graph


@pytest.fixture(autouse=True)
def executables_where_setup_cfg_puts_them(monkeypatch):
    """Use <prefix>/lib/isle_academy_ros when the console scripts are only there."""
    ament_lib = Path(sys.prefix) / 'lib' / 'isle_academy_ros'
    if not (ros_harness.BIN / 'recorder').exists() and (ament_lib / 'recorder').exists():
        monkeypatch.setattr(ros_harness, 'BIN', ament_lib)


def delivered(data: bytes) -> bytes:
    """What a raw subscriber gets for published bytes: DDS pads the serialised payload
    with zeros to a multiple of 4 bytes (rosbag2 records that padding too)."""
    return data + b'\0' * (-len(data) % 4)


def latest_status(statuses):
    return parse_status(statuses[-1][1].data) if statuses else None


def recorded_counts(statuses):
    status = latest_status(statuses)
    return status['topics'] if status else {}


def start_recorder(launcher, tmp_path, session, *extra):
    return launcher.start('recorder', params=[f'bag_root:={tmp_path / "bags"}',
                                              f'session_name:={session}', *extra])


def test_the_recorder_records_streams_and_a_latched_topic_published_before_it_started(
        launcher, observer, tmp_path):
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String

    from isle_academy_ros.shell.qos import EVENTS, LATCHED
    latched = serialize_message(String(data='{"scenario": "peg_transfer"}'))
    observer.publisher(String, '/scenario/definition', LATCHED).publish(latched)
    chatter_pub = observer.publisher(String, '/chatter', EVENTS)
    js_pub = observer.publisher(JointState, '/PSM1/measured_js', EVENTS)
    best_effort_pub = observer.publisher(String, '/camera/info',
                                         QoSProfile(depth=5,
                                                    reliability=ReliabilityPolicy.BEST_EFFORT))
    statuses = observer.collect(String, '/recorder/status', LATCHED)

    recorder = start_recorder(launcher, tmp_path, 'graph_session',
                              'session.scenario:=peg_transfer', 'session.trainee_id:=T-042')
    topics = {'/scenario/definition', '/chatter', '/PSM1/measured_js', '/camera/info'}
    assert observer.wait_for(lambda: topics <= set(recorded_counts(statuses))
                             and chatter_pub.get_subscription_count() > 0
                             and js_pub.get_subscription_count() > 0, 20.0), \
        f'recorder did not subscribe: {latest_status(statuses)}'
    # a reliable request would not match a best-effort publisher: the recorder adapted
    assert best_effort_pub.get_subscription_count() == 1

    chatter = [serialize_message(String(data=f'tick {i}')) for i in range(20)]
    joints = [serialize_message(JointState(name=['outer_yaw', 'outer_pitch'],
                                           position=[0.01 * i, 0.02], velocity=[0.0, 0.1],
                                           effort=[0.5, 0.5])) for i in range(15)]
    for data in chatter:
        chatter_pub.publish(data)
    for data in joints:
        js_pub.publish(data)
    expected = {'/chatter': 20, '/PSM1/measured_js': 15, '/scenario/definition': 1}
    assert observer.wait_for(lambda: all(recorded_counts(statuses).get(t) == n
                                         for t, n in expected.items()), 20.0), \
        f'not all recorded: {latest_status(statuses)}'

    code, how = recorder.stop()
    assert (code, how) == (0, 'SIGINT'), recorder.log_tail()

    bag = tmp_path / 'bags' / 'graph_session'
    assert latest_status(statuses)['bag'] == str(bag)
    with AnyReader([bag]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        payloads = {}
        for connection, _, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            payloads.setdefault(connection.topic, []).append(bytes(raw))
    assert counts == {**expected, '/camera/info': 0}
    assert '/recorder/status' not in counts and '/rosout' not in counts
    assert payloads['/chatter'] == [delivered(d) for d in chatter]
    assert payloads['/PSM1/measured_js'] == [delivered(d) for d in joints]
    assert payloads['/scenario/definition'] == [delivered(latched)]
    with BagReader(bag) as reader:
        assert reader.session['scenario'] == 'peg_transfer'
        assert reader.session['trainee_id'] == 'T-042'
        qos = reader.topics['/scenario/definition'].offered_qos_profiles
        assert [q.durability for q in qos] == ['transient_local']
        assert all(m.publish_time_ns <= m.log_time_ns for m in reader.messages())


def test_a_recorder_refuses_to_overwrite_an_existing_session(launcher, tmp_path):
    (tmp_path / 'bags' / 'taken').mkdir(parents=True)
    recorder = start_recorder(launcher, tmp_path, 'taken')
    assert ros_harness.wait_until(lambda: not recorder.running(), 20.0)
    assert recorder.returncode() == 2
    assert 'already exists' in recorder.log_tail()
    assert list((tmp_path / 'bags' / 'taken').iterdir()) == []


class TickPublisher:
    """Publishes serialised String messages at ``rate_hz`` from a thread, remembering them."""

    def __init__(self, publisher, rate_hz):
        from rclpy.serialization import serialize_message
        from std_msgs.msg import String
        self._make = lambda i: serialize_message(String(data=f'tick {i:05d}'))
        self._publisher = publisher
        self._period_s = 1.0 / rate_hz
        self.sent = []
        self._running = True
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self):
        start = time.monotonic()
        while self._running:
            data = self._make(len(self.sent))
            self._publisher.publish(data)
            self.sent.append(data)
            delay = start + len(self.sent) * self._period_s - time.monotonic()
            if delay > 0:
                time.sleep(delay)

    def stop(self):
        self._running = False
        self._thread.join(timeout=2.0)


def test_a_killed_recorder_leaves_every_flushed_message_readable_and_repair_finishes_it(
        launcher, observer, tmp_path):
    from std_msgs.msg import String

    from isle_academy_ros.shell.qos import EVENTS, LATCHED
    rate_hz = 100.0
    publisher = observer.publisher(String, '/ticks', EVENTS)
    statuses = observer.collect(String, '/recorder/status', LATCHED)
    recorder = start_recorder(launcher, tmp_path, 'killed')
    assert observer.wait_for(lambda: '/ticks' in recorded_counts(statuses)
                             and publisher.get_subscription_count() > 0, 20.0)
    ticks = TickPublisher(publisher, rate_hz)
    assert observer.wait_for(lambda: (latest_status(statuses) or {}).get('flushed', 0) >= 150,
                             20.0), f'nothing flushed: {latest_status(statuses)}'
    flushed = latest_status(statuses)['flushed']

    os.killpg(recorder.pid, signal.SIGKILL)
    assert ros_harness.wait_until(lambda: not recorder.running(), 5.0)
    ticks.stop()
    sent_before_kill = len(ticks.sent)

    with BagReader(tmp_path / 'bags' / 'killed', strict=False) as reader:
        got = [m.data for m in reader.messages()]
        assert reader.problems, 'a killed recording has no summary: the reader must say so'
    assert len(got) >= flushed
    assert got == [delivered(d) for d in ticks.sent[:len(got)]]
    lost = sent_before_kill - len(got)
    assert lost <= 3.0 * rate_hz, f'{lost} messages lost: more than about the last second'

    # rosbags refuses the unfinished file; `repair` rebuilds summary and metadata.yaml
    bag = tmp_path / 'bags' / 'killed'
    with pytest.raises(Exception, match='magic|summary|footer|EOF|end'):
        with AnyReader([bag]) as reader:
            list(reader.messages())
    result = subprocess.run([str(ros_harness.BIN / 'repair'), str(bag)], capture_output=True,
                            text=True, timeout=60, env=ros_harness.ros_environment(0))
    assert result.returncode == 0, result.stderr
    assert f'rewritten with {len(got)} messages' in result.stdout
    for target in (bag, bag / 'killed_0.mcap'):
        with AnyReader([target]) as reader:
            repaired = [bytes(raw) for _, _, raw in reader.messages()]
        assert repaired == got, target
    information = read_metadata(bag / 'metadata.yaml')
    assert information['message_count'] == len(got)
    assert (bag / 'killed_0.mcap.orig').is_file()


def test_the_recorder_splits_its_bag_by_recorded_duration(launcher, observer, tmp_path):
    from std_msgs.msg import String

    from isle_academy_ros.shell.qos import EVENTS, LATCHED
    statuses = observer.collect(String, '/recorder/status', LATCHED)
    ticks = observer.publisher(String, '/ticks', EVENTS)
    sent = []
    observer.node.create_timer(0.02, lambda: (ticks.publish(String(data=str(len(sent)))),
                                              sent.append(1)))
    recorder = start_recorder(launcher, tmp_path, 'split_session',
                              'max_bagfile_duration_s:=0.5')
    assert observer.wait_for(lambda: recorded_counts(statuses).get('/ticks', 0) >= 100, 30.0)
    code, how = recorder.stop()
    assert (code, how) == (0, 'SIGINT'), recorder.log_tail()
    bag = tmp_path / 'bags' / 'split_session'
    files = read_metadata(bag / 'metadata.yaml')['relative_file_paths']
    assert len(files) >= 3 and all((bag / f).is_file() for f in files)
    with AnyReader([bag]) as reader:
        recorded = [int(reader.deserialize(raw, c.msgtype).data)
                    for c, _, raw in reader.messages() if c.topic == '/ticks']
    assert recorded == sorted(recorded) and len(recorded) >= 100
    assert len(set(recorded)) == len(recorded)


def mcap_records_parse_end_to_end(path):
    """Read ``path`` record by record from the magic to the footer (no index used): a
    record cut or written out of turn ends in an error here."""
    from mcap.records import Footer, Message
    from mcap.stream_reader import StreamReader
    messages, footer = 0, False
    with open(path, 'rb') as stream:
        for record in StreamReader(stream).records:
            messages += isinstance(record, Message)
            footer = footer or isinstance(record, Footer)
    return messages, footer


def test_a_recorder_stopped_with_ctrl_c_while_it_writes_finishes_an_intact_bag(
        launcher, observer, tmp_path):
    from std_msgs.msg import String

    from isle_academy_ros.shell.qos import EVENTS, LATCHED
    publisher = observer.publisher(String, '/ticks', EVENTS)
    statuses = observer.collect(String, '/recorder/status', LATCHED)
    # a Ctrl-C lands wherever the recorder is: with a stream this busy, often inside the
    # MCAP writer (a KeyboardInterrupt there once left a half-written record in the file)
    for attempt in range(3):
        session = f'stopped_{attempt}'
        recorder = start_recorder(launcher, tmp_path, session, 'chunk_size_kib:=4',
                                  'flush_period_s:=0.05')
        assert observer.wait_for(lambda: recorded_counts(statuses).get('/ticks') is not None
                                 and latest_status(statuses)['bag'].endswith(session)
                                 and publisher.get_subscription_count() > 0, 20.0)
        ticks = TickPublisher(publisher, 2000.0)
        assert observer.wait_for(lambda: recorded_counts(statuses).get('/ticks', 0) >= 500,
                                 20.0), latest_status(statuses)
        code, how = recorder.stop()
        ticks.stop()
        assert (code, how) == (0, 'SIGINT'), recorder.log_tail()
        bag = tmp_path / 'bags' / session
        messages, footer = mcap_records_parse_end_to_end(bag / f'{session}_0.mcap')
        assert footer, f'{session}: no footer'
        assert messages == read_metadata(bag / 'metadata.yaml')['message_count']
        with BagReader(bag) as reader:
            got = [m.data for m in reader.messages(['/ticks'])]
            assert not reader.problems, reader.problems
        assert got == [delivered(d) for d in ticks.sent[:len(got)]]

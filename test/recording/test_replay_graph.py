"""The replay node as a process: a bag played back onto the graph, byte for byte."""
import sys
import time
from pathlib import Path

import pytest
import ros_harness

from isle_academy_ros.environment import prepare_ros_environment
from isle_academy_ros.recording.bag_qos import OfferedQos
from isle_academy_ros.recording.bag_writer import BagWriter
from isle_academy_ros.recording.definitions import DefinitionCache

pytestmark = pytest.mark.graph

prepare_ros_environment()

MS = 1_000_000


@pytest.fixture(autouse=True)
def executables_where_setup_cfg_puts_them(monkeypatch):
    """Use <prefix>/lib/isle_academy_ros when the console scripts are only there."""
    ament_lib = Path(sys.prefix) / 'lib' / 'isle_academy_ros'
    if not (ros_harness.BIN / 'replay').exists() and (ament_lib / 'replay').exists():
        monkeypatch.setattr(ros_harness, 'BIN', ament_lib)


def make_bag(path):
    """A bag of three topics, 4-byte-padded payloads as DDS delivers them; returns
    {topic: [payload, ...]} and the first and last log times (ns)."""
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String

    def padded(data):
        return data + b'\0' * (-len(data) % 4)

    definitions = DefinitionCache()
    t0 = time.time_ns()
    recorded = {
        '/chatter': [padded(serialize_message(String(data=f'tick {i}'))) for i in range(12)],
        '/PSM1/measured_js': [padded(serialize_message(JointState(
            name=['outer_yaw'], position=[0.1 * i], velocity=[0.0], effort=[0.0])))
            for i in range(8)],
        '/scenario/definition': [padded(serialize_message(String(data='{"name": "peg"}')))],
    }
    offered = {'/scenario/definition': [OfferedQos(durability='transient_local')]}
    types = {'/PSM1/measured_js': 'sensor_msgs/msg/JointState'}
    with BagWriter(path) as bag:
        for topic in recorded:
            bag.add_topic(topic, definitions.definition(types.get(topic, 'std_msgs/msg/String')),
                          offered.get(topic, [OfferedQos()]))
        rows = sorted((t0 + 10 * MS * i + k * MS, topic, data)
                      for k, (topic, payloads) in enumerate(recorded.items())
                      for i, data in enumerate(payloads))
        for log_ns, topic, data in rows:
            bag.write(topic, data, log_ns)
    return recorded, rows[0][0], rows[-1][0]


def test_replay_republishes_the_recorded_bytes_on_the_same_topics_then_exits(
        launcher, observer, tmp_path):
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String

    from isle_academy_ros.shell.messages import stamp_to_ns
    from isle_academy_ros.shell.qos import EVENTS, LATCHED
    recorded, first_ns, last_ns = make_bag(tmp_path / 'played')
    received = {
        '/chatter': observer.collect(String, '/chatter', EVENTS, raw=True),
        '/PSM1/measured_js': observer.collect(JointState, '/PSM1/measured_js', EVENTS, raw=True),
        # a transient_local request matches only a transient_local offer: stays latched
        '/scenario/definition': observer.collect(String, '/scenario/definition', LATCHED,
                                                 raw=True),
    }
    clock = observer.collect(Clock, '/clock', EVENTS)

    replay = launcher.start('replay', params=[f'bag:={tmp_path / "played"}', 'rate:=2.0',
                                              'wait_for_subscribers_s:=15.0',
                                              'publish_clock:=true'])
    assert ros_harness.wait_until(lambda: not replay.running(), 30.0), 'replay did not end'
    assert replay.returncode() == 0, replay.log_tail()
    assert observer.wait_for(lambda: all(len(received[t]) == len(p)
                                         for t, p in recorded.items()), 5.0), \
        {t: len(r) for t, r in received.items()}
    for topic, payloads in recorded.items():
        assert [bytes(data) for _, data in received[topic]] == payloads, topic
    times = [stamp_to_ns(msg.clock) for _, msg in clock]
    assert times and times == sorted(times)
    assert first_ns <= times[0] and times[-1] <= last_ns


def test_replay_of_a_missing_bag_ends_with_a_configuration_error(launcher, tmp_path):
    replay = launcher.start('replay', params=[f'bag:={tmp_path / "nothing"}'])
    assert ros_harness.wait_until(lambda: not replay.running(), 20.0)
    assert replay.returncode() == 2
    assert 'no such bag folder or file' in replay.log_tail()


def make_ticks_bag(path, count, spacing_ms):
    """``count`` String messages on /chatter, ``spacing_ms`` apart; returns the payloads."""
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String
    t0 = time.time_ns()
    payloads = [serialize_message(String(data=f'tick {i:03d}')) for i in range(count)]
    payloads = [p + b'\0' * (-len(p) % 4) for p in payloads]
    with BagWriter(path) as bag:
        bag.add_topic('/chatter', DefinitionCache().definition('std_msgs/msg/String'),
                      [OfferedQos()])
        for i, data in enumerate(payloads):
            bag.write('/chatter', data, t0 + i * spacing_ms * MS)
    return payloads


def call(observer, client, timeout_s=10.0):
    from std_srvs.srv import Trigger
    assert client.wait_for_service(timeout_sec=timeout_s), client.srv_name
    future = client.call_async(Trigger.Request())
    assert observer.wait_for(future.done, timeout_s), f'{client.srv_name} did not answer'
    return future.result()


def answered(observer, client, timeout_s=2.0) -> bool:
    """Whether ``client``'s service answers a call within ``timeout_s``."""
    from std_srvs.srv import Trigger
    return observer.wait_for(client.call_async(Trigger.Request()).done, timeout_s)


def test_a_paused_replay_steps_one_message_at_a_time_then_resumes_on_a_remapped_topic(
        launcher, observer, tmp_path):
    from std_msgs.msg import String
    from std_srvs.srv import Trigger

    from isle_academy_ros.shell.qos import EVENTS
    payloads = make_ticks_bag(tmp_path / 'ticks', 12, 50)
    received = observer.collect(String, '/talk', EVENTS, raw=True)
    original = observer.collect(String, '/chatter', EVENTS, raw=True)
    replay = launcher.start('replay', params=[f'bag:={tmp_path / "ticks"}', 'start_paused:=true',
                                              'remap:=["/chatter:=/talk"]',
                                              'wait_for_subscribers_s:=15.0'])
    # A server answers a client only once it has matched the client's reply reader, and
    # Fast DDS waits 100 ms for that (then "failed to send response (timeout)": the answer
    # is lost), though the client already sees the service. So the step client comes
    # first, and pause (already paused: it changes nothing) is asked until it answers: the
    # server has then matched the readers announced before its, the step client's too.
    clients = {name: observer.node.create_client(Trigger, f'/replay/{name}')
               for name in ('step', 'resume', 'pause')}
    assert observer.wait_for(lambda: all(c.service_is_ready() for c in clients.values()), 15.0)
    assert ros_harness.wait_until(lambda: answered(observer, clients['pause']), 30.0), \
        '/replay/pause never answered'
    for k in range(1, 4):
        answer = call(observer, clients['step'])
        assert answer.success, answer.message
        assert observer.wait_for(lambda k=k: len(received) >= k, 10.0), f'step {k} sent nothing'
        assert [bytes(d) for _, d in received] == payloads[:k]
    assert call(observer, clients['pause']).success is False    # already paused
    assert call(observer, clients['resume']).success
    assert ros_harness.wait_until(lambda: not replay.running(), 30.0), 'replay did not end'
    assert replay.returncode() == 0, replay.log_tail()
    assert observer.wait_for(lambda: len(received) == len(payloads), 5.0), len(received)
    assert [bytes(d) for _, d in received] == payloads
    assert original == []


def test_rate_two_plays_a_bag_in_half_its_recorded_duration(launcher, observer, tmp_path):
    from std_msgs.msg import String

    from isle_academy_ros.shell.qos import EVENTS
    payloads = make_ticks_bag(tmp_path / 'ticks', 31, 100)     # 3.0 s of bag time
    # stamped when the replay sent each (DDS source time): a reader that matched the
    # writer late gets the first messages at once, which would shorten the span received
    received = observer.collect(String, '/chatter', EVENTS, raw=True, sent=True)
    replay = launcher.start('replay', params=[f'bag:={tmp_path / "ticks"}', 'rate:=2.0',
                                              'wait_for_subscribers_s:=15.0'])
    assert ros_harness.wait_until(lambda: not replay.running(), 30.0), 'replay did not end'
    assert observer.wait_for(lambda: len(received) == len(payloads), 5.0), len(received)
    span_s = (received[-1][0] - received[0][0]) / 1e9
    # 1.5 s expected; a late send can only stretch it, and only by a scheduling delay
    assert 1.4 <= span_s <= 2.1, f'rate 2.0 played 3.0 s of bag in {span_s:.3f} s'

"""BagWriter: rosbag2 v9 MCAP bags that rosbags and mcap read back unchanged."""
import errno
import io
import os
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from isle_academy_ros.environment import prepare_ros_environment
from isle_academy_ros.recording.bag_qos import OfferedQos
from isle_academy_ros.recording.bag_reader import BagReader
from isle_academy_ros.recording.bag_writer import BagWriter
from isle_academy_ros.recording.definitions import DefinitionCache
from isle_academy_ros.recording.errors import BagExistsError, BagStateError, BagWriteError

prepare_ros_environment()

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import String  # noqa: E402

DEFINITIONS = DefinitionCache()
STREAM = [OfferedQos(history='keep_last', depth=10)]
LATCHED = [OfferedQos(durability='transient_local')]
T0 = 1_700_000_000_000_000_000
SESSION = {'scenario': 'peg_transfer', 'trainee_id': 'T-042', 'package_version': '0.1.0'}


def joint_state(i):
    # full-length vectors as CRTK wants; rosbags 0.11.9 refuses the 4 padding bytes Fast-CDR
    # writes for an empty float64[] ("CDR message size mismatch"), mcap_ros2 does not
    return JointState(name=['outer_yaw', 'outer_pitch'], position=[0.01 * i, -0.02 * i],
                      velocity=[0.1, 0.2], effort=[1.0, float(i)])


def sample_messages():
    """(topic, type, payload, log_ns, publish_ns) in write order."""
    out = []
    for i in range(7):
        log_ns = T0 + i * 1_000_000
        out.append(('/PSM1/measured_js', 'sensor_msgs/msg/JointState',
                    serialize_message(joint_state(i)), log_ns, log_ns - 50))
    for i in range(5):
        out.append(('/chatter', 'std_msgs/msg/String', serialize_message(String(data=f'hi {i}')),
                    T0 + 500_000 + i * 2_000_000, T0 + 400_000 + i * 2_000_000))
    out.append(('/scenario/definition', 'std_msgs/msg/String',
                serialize_message(String(data='{"name": "peg"}')), T0 + 100, T0 + 90))
    status = DiagnosticStatus(name='arm_sim', message='ok', values=[KeyValue(key='k', value='v')])
    out.append(('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray',
                serialize_message(DiagnosticArray(status=[status])), T0 + 200, T0 + 200))
    return out


def write_bag(path, messages=None, **kwargs):
    messages = sample_messages() if messages is None else messages
    with BagWriter(path, session=SESSION, **kwargs) as bag:
        for topic, type_name, *_ in messages:
            if not bag.has_topic(topic):
                qos = LATCHED if topic.startswith('/scenario') else STREAM
                bag.add_topic(topic, DEFINITIONS.definition(type_name), qos)
        for topic, _, data, log_ns, publish_ns in messages:
            bag.write(topic, data, log_ns, publish_ns)
    return messages


@pytest.fixture
def bag(tmp_path):
    path = tmp_path / 'session_a'
    return path, write_bag(path)


def expected_counts(messages):
    counts = {}
    for topic, *_ in messages:
        counts[topic] = counts.get(topic, 0) + 1
    return counts


def test_the_bag_is_a_folder_with_one_mcap_file_and_metadata(bag):
    path, _ = bag
    assert sorted(p.name for p in path.iterdir()) == ['metadata.yaml', 'session_a_0.mcap']


@pytest.mark.parametrize('target', ['folder', 'mcap'])
def test_rosbags_reads_every_message_of_every_topic_back(bag, target):
    path, messages = bag
    source = path if target == 'folder' else path / 'session_a_0.mcap'
    with AnyReader([source]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        payloads = {}
        for connection, log_ns, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            payloads.setdefault(connection.topic, []).append((log_ns, bytes(raw)))
    assert counts == expected_counts(messages)
    for topic in counts:
        assert payloads[topic] == [(m[3], m[2]) for m in messages if m[0] == topic]


def test_rosbags_decodes_the_fields_with_the_stored_definitions(bag):
    path, _ = bag
    with AnyReader([path]) as reader:
        connection = next(c for c in reader.connections if c.topic == '/PSM1/measured_js')
        last = [reader.deserialize(raw, connection.msgtype)
                for _, _, raw in reader.messages(connections=[connection])][-1]
    assert list(last.name) == ['outer_yaw', 'outer_pitch']
    assert list(last.effort) == [1.0, 6.0]


def test_metadata_yaml_has_the_version_9_layout(bag):
    path, messages = bag
    info = yaml.safe_load((path / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    assert info['ros_distro'] == 'jazzy'
    assert info['relative_file_paths'] == ['session_a_0.mcap']
    assert info['message_count'] == len(messages)
    first = min(m[3] for m in messages)
    last = max(m[3] for m in messages)
    assert info['starting_time'] == {'nanoseconds_since_epoch': first}
    assert info['duration'] == {'nanoseconds': last - first}
    assert info['files'] == [{'path': 'session_a_0.mcap',
                              'starting_time': {'nanoseconds_since_epoch': first},
                              'duration': {'nanoseconds': last - first},
                              'message_count': len(messages)}]
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    assert {n: t['message_count'] for n, t in topics.items()} == expected_counts(messages)
    latched = topics['/scenario/definition']['topic_metadata']
    assert latched['type'] == 'std_msgs/msg/String'
    assert latched['serialization_format'] == 'cdr'
    assert latched['offered_qos_profiles'][0]['durability'] == 'transient_local'
    assert latched['type_description_hash'] == DEFINITIONS.type_hash('std_msgs/msg/String')
    assert (info['compression_format'], info['compression_mode'], info['custom_data']) == \
        ('', '', None)


def test_the_mcap_file_has_the_ros2_profile_schemas_channels_and_both_records(bag):
    path, _ = bag
    with open(path / 'session_a_0.mcap', 'rb') as stream:
        reader = make_reader(stream)
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
        records = {m.name: m.metadata for m in reader.iter_metadata()}
    schemas = {s.name: s for s in summary.schemas.values()}
    assert len(schemas) == 3  # String is shared by two topics
    assert schemas['sensor_msgs/msg/JointState'].encoding == 'ros2msg'
    assert schemas['sensor_msgs/msg/JointState'].data.decode() == \
        DEFINITIONS.full_text('sensor_msgs/msg/JointState')
    channel = next(c for c in summary.channels.values() if c.topic == '/chatter')
    assert channel.message_encoding == 'cdr'
    assert set(channel.metadata) == {'offered_qos_profiles', 'topic_type_hash'}
    assert all(c.compression == 'zstd' for c in summary.chunk_indexes)
    assert records['isle_academy_session'] == SESSION
    serialized = yaml.safe_load(records['rosbag2']['serialized_metadata'])
    on_disk = yaml.safe_load((path / 'metadata.yaml').read_text())
    assert serialized == on_disk['rosbag2_bagfile_information']


def test_an_existing_bag_is_never_overwritten(bag):
    path, _ = bag
    before = (path / 'session_a_0.mcap').read_bytes()
    with pytest.raises(BagExistsError, match='already exists'):
        BagWriter(path).open()
    assert (path / 'session_a_0.mcap').read_bytes() == before


def test_an_unusable_bag_root_is_a_write_error_naming_the_path(tmp_path):
    blocker = tmp_path / 'bags'
    blocker.write_text('a file where the bag root should be')
    with pytest.raises(BagWriteError, match=r'bags/s1: cannot create bag folder'):
        BagWriter(blocker / 's1').open()


def test_writing_to_a_topic_that_was_not_added_is_a_state_error(tmp_path):
    with BagWriter(tmp_path / 's1') as bag:
        with pytest.raises(BagStateError, match='/nowhere was not added'):
            bag.write('/nowhere', b'\x00\x01\x00\x00', 1)


def test_writing_after_close_is_a_state_error(tmp_path):
    bag = BagWriter(tmp_path / 's1').open()
    bag.add_topic('/chatter', DEFINITIONS.definition('std_msgs/msg/String'), STREAM)
    bag.close()
    bag.close()  # idempotent
    with pytest.raises(BagStateError, match='closed'):
        bag.write('/chatter', serialize_message(String()), 1)


def test_a_topic_cannot_change_its_type(tmp_path):
    with BagWriter(tmp_path / 's1') as bag:
        bag.add_topic('/x', DEFINITIONS.definition('std_msgs/msg/String'), STREAM)
        with pytest.raises(BagStateError, match='is std_msgs/msg/String'):
            bag.add_topic('/x', DEFINITIONS.definition('sensor_msgs/msg/JointState'), STREAM)


def test_timestamps_must_be_integer_nanoseconds(tmp_path):
    with BagWriter(tmp_path / 's1') as bag:
        bag.add_topic('/x', DEFINITIONS.definition('std_msgs/msg/String'), STREAM)
        with pytest.raises(ValueError, match='log_time_ns must be a non-negative int'):
            bag.write('/x', serialize_message(String()), 1.5)


class FakeMonotonic:
    def __init__(self):
        self.now_s = 100.0

    def __call__(self):
        return self.now_s


def readable_count(path: Path) -> int:
    with BagReader(path, strict=False) as reader:
        return sum(1 for _ in reader.messages())


def test_messages_reach_the_disk_once_the_flush_period_has_passed(tmp_path):
    clock = FakeMonotonic()
    bag = BagWriter(tmp_path / 's1', flush_period_s=1.0, monotonic=clock).open()
    bag.add_topic('/x', DEFINITIONS.definition('std_msgs/msg/String'), STREAM)
    for i in range(3):
        bag.write('/x', serialize_message(String(data=str(i))), T0 + i)
    assert not bag.flush_if_due()
    assert (bag.flushed_count, readable_count(bag.mcap_path)) == (0, 0)
    clock.now_s += 1.0
    assert bag.flush_if_due()
    assert (bag.flushed_count, readable_count(bag.mcap_path)) == (3, 3)
    bag.close()


def test_a_full_chunk_is_flushed_without_waiting_for_the_period(tmp_path):
    bag = BagWriter(tmp_path / 's1', chunk_size_bytes=1024, monotonic=FakeMonotonic()).open()
    bag.add_topic('/x', DEFINITIONS.definition('std_msgs/msg/String'), STREAM)
    for i in range(40):
        bag.write('/x', serialize_message(String(data='x' * 100)), T0 + i)
    assert bag.flushed_count >= 32
    assert readable_count(bag.mcap_path) == bag.flushed_count
    bag.close()



class FillingDisk(io.RawIOBase):
    """A file that takes ``room`` bytes, then fails like a full disk."""

    def __init__(self, room):
        self.room = room
        self.size = 0

    def writable(self):
        return True

    def write(self, data):
        if self.size + len(data) > self.room:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        self.size += len(data)
        return len(data)

    def tell(self):
        return self.size


def test_a_full_disk_during_recording_is_a_write_error_naming_the_file(tmp_path, monkeypatch):
    import isle_academy_ros.recording.bag_writer as bag_writer
    monkeypatch.setattr(bag_writer, 'open', lambda path, mode: FillingDisk(4096),
                        raising=False)
    bag = BagWriter(tmp_path / 's1', chunk_size_bytes=1024).open()
    bag.add_topic('/x', DEFINITIONS.definition('std_msgs/msg/String'), STREAM)
    with pytest.raises(BagWriteError, match=r's1_0\.mcap: cannot write: No space left'):
        for i in range(1000):
            bag.write('/x', serialize_message(String(data='x' * 100)), T0 + i)


def long_session(seconds=6, rate_hz=50):
    """JointStates and Strings over ``seconds`` of log time."""
    messages = []
    for k in range(seconds * rate_hz):
        t_ns = 1_700_000_000_000_000_000 + k * 1_000_000_000 // rate_hz
        messages.append(('/PSM1/measured_js', 'sensor_msgs/msg/JointState',
                         serialize_message(joint_state(k)), t_ns, t_ns))
        if k % 10 == 0:
            messages.append(('/scenario/status', 'std_msgs/msg/String',
                             serialize_message(String(data=f'status {k}')), t_ns, t_ns))
    return messages


@pytest.mark.parametrize('limit', [{'max_file_duration_ns': 2_000_000_000},
                                   {'max_file_size_bytes': 4096, 'chunk_size_bytes': 1024}])
def test_a_split_bag_lists_every_file_and_reads_back_whole(tmp_path, limit):
    path = tmp_path / 'split'
    messages = write_bag(path, long_session(), **limit)
    metadata = yaml.safe_load((path / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    files = metadata['relative_file_paths']
    assert len(files) >= 3 and files == [f'split_{k}.mcap' for k in range(len(files))]
    assert sum(f['message_count'] for f in metadata['files']) == len(messages)
    for entry in metadata['files']:                     # every file stands alone
        with open(path / entry['path'], 'rb') as stream:
            reader = make_reader(stream)
            summary = reader.get_summary()
            assert {c.topic for c in summary.channels.values()} == {'/PSM1/measured_js',
                                                                    '/scenario/status'}
            assert sum(summary.statistics.channel_message_counts.values()) == \
                entry['message_count']
    with AnyReader([path]) as reader:
        got = [(c.topic, bytes(raw)) for c, _, raw in reader.messages()]
    assert sorted(got) == sorted((m[0], m[2]) for m in messages)
    with BagReader(path) as reader:
        assert sum(1 for _ in reader.messages()) == len(messages)


def test_split_limits_must_not_be_negative(tmp_path):
    with pytest.raises(ValueError, match='max_file_size_bytes and max_file_duration_ns'):
        BagWriter(tmp_path / 'bad', max_file_size_bytes=-1)

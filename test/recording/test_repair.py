"""repair: an MCAP file cut short (the recorder was killed) made whole from what is on disk."""
import pytest
from rosbags.highlevel import AnyReader

from isle_academy_ros.environment import prepare_ros_environment
from isle_academy_ros.recording.bag_metadata import read_metadata
from isle_academy_ros.recording.bag_qos import OfferedQos
from isle_academy_ros.recording.bag_reader import BagReader
from isle_academy_ros.recording.bag_writer import BagWriter
from isle_academy_ros.recording.definitions import DefinitionCache
from isle_academy_ros.recording.errors import BagReadError
from isle_academy_ros.recording.repair import is_finished, repair_bag

prepare_ros_environment()
T0 = 1_800_000_000_000_000_000


def string_cdr(text):
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String
    data = serialize_message(String(data=text))
    return data + b'\0' * (-len(data) % 4)


def write_bag(path, count=400):
    """A finished bag of ``count`` messages on two topics, small chunks; the payloads."""
    payloads = [string_cdr(f'message {i:04d} ' + 'x' * 100) for i in range(count)]
    definition = DefinitionCache().definition('std_msgs/msg/String')
    with BagWriter(path, session={'trainee_id': 'T-7'}, chunk_size_bytes=4096) as bag:
        bag.add_topic('/a', definition, [OfferedQos()])
        bag.add_topic('/b', definition, [OfferedQos(durability='transient_local')])
        for i, data in enumerate(payloads):
            bag.write('/a' if i % 3 else '/b', data, T0 + i * 1_000_000, T0 + i * 1_000_000 - 5)
    return payloads


def cut(path, keep_fraction):
    data = path.read_bytes()
    path.write_bytes(data[:int(len(data) * keep_fraction)])


def test_a_cut_bag_is_rewritten_finished_and_opens_in_rosbags_with_every_readable_message(
        tmp_path):
    bag = tmp_path / 'killed'
    payloads = write_bag(bag)
    mcap = bag / 'killed_0.mcap'
    cut(mcap, 0.6)
    with BagReader(bag, strict=False) as reader:
        readable = [(m.topic, m.data, m.log_time_ns, m.publish_time_ns) for m in reader.messages()]
    assert 0 < len(readable) < len(payloads) and not is_finished(mcap)

    result = repair_bag(bag)
    assert result.files[0].rewritten and result.files[0].damage
    assert result.message_count == len(readable)
    assert is_finished(mcap) and (bag / 'killed_0.mcap.orig').is_file()
    with BagReader(bag) as reader:        # strict: no damage left
        assert [(m.topic, m.data, m.log_time_ns, m.publish_time_ns)
                for m in reader.messages()] == readable
        assert reader.session == {'trainee_id': 'T-7'}
        assert [q.durability for q in reader.topics['/b'].offered_qos_profiles] == \
            ['transient_local']
    for target in (bag, mcap):
        with AnyReader([target]) as reader:
            assert [bytes(raw) for _, _, raw in reader.messages()] == [r[1] for r in readable]
    information = read_metadata(bag / 'metadata.yaml')
    assert information['message_count'] == len(readable)
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in information['topics_with_message_count']}
    assert counts == {'/a': sum(r[0] == '/a' for r in readable),
                      '/b': sum(r[0] == '/b' for r in readable)}
    assert information['starting_time']['nanoseconds_since_epoch'] == T0


def test_a_finished_bag_is_left_alone_and_its_metadata_rebuilt_the_same(tmp_path):
    bag = tmp_path / 'fine'
    payloads = write_bag(bag, 50)
    before = (bag / 'fine_0.mcap').read_bytes()
    original = read_metadata(bag / 'metadata.yaml')
    result = repair_bag(bag, backup=False)
    assert not result.files[0].rewritten and result.message_count == len(payloads)
    assert (bag / 'fine_0.mcap').read_bytes() == before
    assert read_metadata(bag / 'metadata.yaml') == original


def test_repair_of_a_file_that_is_not_mcap_is_refused_naming_it(tmp_path):
    bag = tmp_path / 'junk'
    bag.mkdir()
    (bag / 'junk_0.mcap').write_bytes(b'this is not an mcap file at all')
    with pytest.raises(BagReadError, match=r'junk_0\.mcap: not an MCAP file'):
        repair_bag(bag)


def test_a_writer_resuming_a_killed_bag_repairs_it_and_records_on_in_its_next_file(tmp_path):
    bag = tmp_path / 'resumed'
    write_bag(bag)
    cut(bag / 'resumed_0.mcap', 0.6)                 # the first recorder was killed
    with BagReader(bag, strict=False) as reader:
        before = [(m.topic, m.data) for m in reader.messages()]
    definition = DefinitionCache().definition('std_msgs/msg/String')
    later = [string_cdr(f'after the restart {i}') for i in range(30)]
    for restart in (1, 2):                           # killed again: a third file
        if restart == 2:
            cut(bag / 'resumed_1.mcap', 0.5)
            with BagReader(bag, strict=False) as reader:
                before = [(m.topic, m.data) for m in reader.messages()]
        with BagWriter(bag, session={'trainee_id': 'T-7'}, resume=True) as writer:
            # a second publisher on /a now: the bag keeps the QoS it had for /a
            writer.add_topic('/a', definition, [OfferedQos(), OfferedQos(depth=5)])
            writer.add_topic('/c', definition, [OfferedQos()])
            for i, data in enumerate(later):
                writer.write('/a' if i % 2 else '/c', data, T0 + 10**9 * restart + i * 1000)
        information = read_metadata(bag / 'metadata.yaml')
        assert information['relative_file_paths'] == [f'resumed_{i}.mcap'
                                                      for i in range(restart + 1)]
        assert information['custom_data'] == {'recorder_restarts': str(restart)}
        with BagReader(bag) as reader:               # strict: every file whole
            messages = [(m.topic, m.data) for m in reader.messages()]
        assert messages == before + [('/a' if i % 2 else '/c', d) for i, d in enumerate(later)]
        assert information['message_count'] == len(messages)
        counts = {t['topic_metadata']['name']: t['message_count']
                  for t in information['topics_with_message_count']}
        assert counts == {t: sum(m[0] == t for m in messages) for t in ('/a', '/b', '/c')}
        with AnyReader([bag]) as reader:      # rosbags matches channels by QoS too
            assert len(list(reader.messages())) == len(messages)
        with BagReader(bag) as reader:
            assert len(reader.topics['/a'].offered_qos_profiles) == 1


def test_without_resume_an_existing_bag_is_still_never_written_into(tmp_path):
    from isle_academy_ros.recording.errors import BagExistsError
    bag = tmp_path / 'kept'
    write_bag(bag, 10)
    with pytest.raises(BagExistsError):
        BagWriter(bag).open()

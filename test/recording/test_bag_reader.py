"""BagReader: folder or bare .mcap, log-time order, and what is left of a damaged file."""
import shutil

import pytest

from isle_academy_ros.environment import prepare_ros_environment
from isle_academy_ros.recording.bag_qos import OfferedQos
from isle_academy_ros.recording.bag_reader import BagReader
from isle_academy_ros.recording.bag_writer import BagWriter
from isle_academy_ros.recording.definitions import DefinitionCache
from isle_academy_ros.recording.errors import BagCorruptError, BagReadError

prepare_ros_environment()

from rclpy.serialization import serialize_message  # noqa: E402
from std_msgs.msg import String  # noqa: E402

STRING = DefinitionCache().definition('std_msgs/msg/String')
LATCHED = [OfferedQos(durability='transient_local')]
T0 = 1_700_000_000_000_000_000


def payload(text):
    return serialize_message(String(data=text))


def write(path, rows, flush_every=None, **kwargs):
    """rows: (topic, text, log_ns); flush after every ``flush_every`` rows."""
    bag = BagWriter(path, session={'scenario': 'peg'}, **kwargs).open()
    for topic, *_ in rows:
        if not bag.has_topic(topic):
            bag.add_topic(topic, STRING, LATCHED)
    for i, (topic, text, log_ns) in enumerate(rows, start=1):
        bag.write(topic, payload(text), log_ns, log_ns - 7)
        if flush_every and i % flush_every == 0:
            bag.flush()
    return bag


def test_messages_come_in_log_time_order_whatever_the_write_order(tmp_path):
    rows = [('/b', 'b2', T0 + 20), ('/a', 'a1', T0 + 10), ('/a', 'a3', T0 + 30),
            ('/b', 'b0', T0)]
    write(tmp_path / 's', rows).close()
    with BagReader(tmp_path / 's') as reader:
        got = [(m.topic, m.log_time_ns, m.publish_time_ns, m.data) for m in reader.messages()]
    assert got == sorted(((t, ns, ns - 7, payload(x)) for t, x, ns in rows), key=lambda r: r[1])


def test_the_folder_and_the_bare_mcap_give_the_same_messages_and_topics(tmp_path):
    rows = [('/a', f'a{i}', T0 + i) for i in range(5)] + [('/b', 'b', T0 + 2)]
    write(tmp_path / 's', rows).close()
    with BagReader(tmp_path / 's') as folder, BagReader(tmp_path / 's' / 's_0.mcap') as bare:
        assert list(folder.messages()) == list(bare.messages())
        assert folder.topics == bare.topics
        info = folder.topics['/a']
    assert (info.type_name, info.message_count, info.message_encoding) == \
        ('std_msgs/msg/String', 5, 'cdr')
    assert info.offered_qos_profiles == tuple(LATCHED)
    assert info.type_hash == STRING.type_hash


def test_the_session_record_is_read_back(tmp_path):
    write(tmp_path / 's', [('/a', 'x', T0)]).close()
    with BagReader(tmp_path / 's') as reader:
        assert reader.session == {'scenario': 'peg'}


def test_a_topic_filter_selects_messages(tmp_path):
    write(tmp_path / 's', [('/a', 'x', T0), ('/b', 'y', T0 + 1)]).close()
    with BagReader(tmp_path / 's') as reader:
        assert [m.topic for m in reader.messages(['/b'])] == ['/b']


def test_a_folder_without_metadata_yaml_is_read_from_its_mcap_file(tmp_path):
    write(tmp_path / 's', [('/a', 'x', T0)]).close()
    (tmp_path / 's' / 'metadata.yaml').unlink()
    with BagReader(tmp_path / 's') as reader:
        assert [m.data for m in reader.messages()] == [payload('x')]


def killed_bag(tmp_path):
    """An unclosed bag: 30 messages flushed in three chunks, 5 more still in memory, and
    the file copied as it is on disk (what a kill -9 leaves)."""
    rows = [('/a', f'm{i}', T0 + i * 1_000_000) for i in range(35)]
    bag = write(tmp_path / 'live', rows[:30], flush_every=10)
    for topic, text, log_ns in rows[30:]:
        bag.write(topic, payload(text), log_ns)
    copy = tmp_path / 'killed.mcap'
    shutil.copyfile(bag.mcap_path, copy)
    bag.close()
    return copy, rows


def test_a_killed_recording_keeps_everything_flushed_and_reports_the_damage(tmp_path):
    copy, rows = killed_bag(tmp_path)
    reader = BagReader(copy, strict=False)
    got = [m.data for m in reader.messages()]
    assert got == [payload(text) for _, text, _ in rows[:30]]
    assert reader.topics['/a'].message_count == 30
    assert reader.session == {'scenario': 'peg'}
    assert len(reader.problems) == 1 and 'killed.mcap' in reader.problems[0]
    reader.close()


def test_strict_reading_yields_the_readable_part_then_raises_naming_the_file(tmp_path):
    copy, rows = killed_bag(tmp_path)
    got = []
    with BagReader(copy) as reader:
        with pytest.raises(BagCorruptError, match=r'killed\.mcap: truncated or corrupt MCAP'):
            for message in reader.messages():
                got.append(message.data)
    assert got == [payload(text) for _, text, _ in rows[:30]]


@pytest.mark.parametrize('keep', [0.85, 0.6, 0.3])
def test_a_file_cut_anywhere_yields_a_prefix_of_its_messages(tmp_path, keep):
    rows = [('/a', f'm{i:03d}', T0 + i) for i in range(300)]
    bag = write(tmp_path / 's', rows, flush_every=20)
    data = bag.mcap_path.read_bytes()  # header, records and 15 chunks, no summary yet
    bag.close()
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(data[:int(len(data) * keep)])
    with BagReader(cut, strict=False) as reader:
        got = [m.data for m in reader.messages()]
        assert reader.problems
    assert 0 < len(got) < len(rows)
    assert got == [payload(text) for _, text, _ in rows[:len(got)]]


def test_a_file_that_is_not_mcap_is_refused_by_name(tmp_path):
    bogus = tmp_path / 'notes.mcap'
    bogus.write_text('certainly not an MCAP file')
    with pytest.raises(BagReadError, match=r'notes\.mcap: not an MCAP file'):
        BagReader(bogus)


def test_a_missing_bag_is_refused_by_name(tmp_path):
    with pytest.raises(BagReadError, match=r'nothing_here: no such bag folder or file'):
        BagReader(tmp_path / 'nothing_here')


def test_a_folder_without_mcap_files_is_refused(tmp_path):
    (tmp_path / 'empty').mkdir()
    with pytest.raises(BagReadError, match=r'empty: no \.mcap file'):
        BagReader(tmp_path / 'empty')

"""Fuzzing the bag reader, read_metadata and repair with damaged MCAP files and
metadata.yaml: truncated, bit-flipped and zero-filled copies of a small real bag.

The outcomes allowed: the messages (and topics), or a RecordingError naming the file.
repair in addition never leaves a half-written file: refused, the bag is as it was;
done, every rewritten file is finished and reads back whole, its original kept as
``<file>.orig`` when asked, and no ``.repairing`` file is left.
"""
import errno
import functools
import os
import shutil
import tempfile
from pathlib import Path

import pytest
import yaml
from fault_inputs import damaged_bytes, damaged_tree, damaged_yaml_text, dump, fuzz, \
    parsed_or_refused, time_limit
from hypothesis import given
from hypothesis import strategies as st
from mcap.writer import Writer

from isle_academy_ros.recording import repair as repair_module
from isle_academy_ros.recording.bag_metadata import METADATA_FILE, read_metadata
from isle_academy_ros.recording.bag_qos import OfferedQos
from isle_academy_ros.recording.bag_reader import BagReader
from isle_academy_ros.recording.bag_writer import BagWriter
from isle_academy_ros.recording.definitions import DefinitionCache
from isle_academy_ros.recording.errors import BagReadError, BagWriteError
from isle_academy_ros.recording.repair import is_finished, repair_bag, repair_file

T0 = 1_800_000_000_000_000_000
#: A refusal of bag data says what is wrong with the file; no YAML field to name.
ANYWHERE = ()


def build_bag(folder: Path, *, kill: bool) -> Path:
    """A bag of 60 messages on two topics in small zstd chunks (the payload bytes need
    not be CDR for reading and repairing). ``kill``: the bag as a kill -9 leaves it (40
    messages flushed, no summary, no footer)."""
    definition = DefinitionCache().definition('std_msgs/msg/String')
    bag = BagWriter(folder, session={'trainee_id': 'T-1'}, chunk_size_bytes=600).open()
    bag.add_topic('/a', definition, [OfferedQos()])
    bag.add_topic('/b', definition, [OfferedQos(durability='transient_local')])
    for i in range(60):
        bag.write('/a' if i % 3 else '/b', b'\0\1\0\0' + f'message {i:03d}'.encode() * 4,
                  T0 + i * 1_000_000, T0 + i * 1_000_000 - 5)
        if kill and i == 39:
            bag.flush()
            shutil.copyfile(bag.mcap_path, folder / 'killed.mcap')
    bag.close()
    if kill:
        os.replace(folder / 'killed.mcap', bag.mcap_path)
    return folder


@functools.cache
def shipped() -> dict[str, bytes | str]:
    """The bytes of the finished and the killed bag's .mcap, and the finished one's
    metadata.yaml text (built once, in a few tenths of a second)."""
    with tempfile.TemporaryDirectory(prefix='fuzz-bags-') as root:
        finished = build_bag(Path(root) / 'finished', kill=False)
        killed = build_bag(Path(root) / 'killed', kill=True)
        return {'finished': (finished / 'finished_0.mcap').read_bytes(),
                'killed': (killed / 'killed_0.mcap').read_bytes(),
                'metadata': (finished / METADATA_FILE).read_text(encoding='utf-8')}


def bag_folder(files: dict[str, bytes | str]) -> tempfile.TemporaryDirectory:
    """A fresh bag folder ``<tmp>/bag`` holding ``files``."""
    holder = tempfile.TemporaryDirectory(prefix='fuzzed-bag-')
    folder = Path(holder.name) / 'bag'
    folder.mkdir()
    for name, data in files.items():
        (folder / name).write_bytes(data.encode('utf-8') if isinstance(data, str) else data)
    return holder


def read_everything(path: Path, *, strict: bool):
    """Open ``path`` and read all its messages, within the time limit."""
    with BagReader(path, strict=strict) as reader:
        messages = list(reader.messages())
        assert all(m.topic in reader.topics for m in messages)
        return messages, list(reader.problems)


def test_the_undamaged_bags_read():
    for kind, count in (('finished', 60), ('killed', 40)):
        with bag_folder({'x.mcap': shipped()[kind]}) as holder:
            messages, problems = read_everything(Path(holder) / 'bag' / 'x.mcap', strict=False)
            assert len(messages) == count and bool(problems) == (kind == 'killed')


def check_reader(mcap: bytes):
    with bag_folder({'bag_0.mcap': mcap}) as holder:
        path = Path(holder) / 'bag' / 'bag_0.mcap'
        lenient = parsed_or_refused(lambda: read_everything(path, strict=False), path,
                                    places=ANYWHERE)
        if lenient is not None:
            assert all(str(path) in problem for problem in lenient[1])
        strict = parsed_or_refused(lambda: read_everything(path, strict=True), path,
                                   places=ANYWHERE)
        if lenient is not None and strict is not None:
            assert strict[0] == lenient[0] and not lenient[1]


@fuzz(120)
@given(data=st.data())
def test_the_reader_on_damaged_mcap_files(data):
    kind = data.draw(st.sampled_from(['finished', 'killed']))
    check_reader(data.draw(damaged_bytes(shipped()[kind], max_flips=4)))


def check_repair(mcap: bytes, *, backup: bool):
    """repair_file on one damaged file: refused and untouched, or rewritten whole."""
    with bag_folder({'bag_0.mcap': mcap}) as holder:
        folder = Path(holder) / 'bag'
        path = folder / 'bag_0.mcap'
        result = parsed_or_refused(lambda: repair_file(path, backup=backup), path,
                                   places=ANYWHERE)
        left = sorted(p.name for p in folder.iterdir())
        if result is None or not result.rewritten:
            assert path.read_bytes() == mcap, 'a refused or finished file was changed'
            assert left == ['bag_0.mcap'], f'files left behind: {left}'
            return
        assert left == (['bag_0.mcap', 'bag_0.mcap.orig'] if backup else ['bag_0.mcap'])
        if backup:
            assert (folder / 'bag_0.mcap.orig').read_bytes() == mcap
        assert is_finished(path)
        with time_limit():
            messages, problems = read_everything(path, strict=False)
        assert len(messages) == result.messages
        # A damaged QoS string in a channel record is copied as it was (the channel is
        # kept, its metadata.yaml entry has no profiles): the only problem left.
        assert all(f'{path}: topic ' in p for p in problems), problems


@fuzz(120)
@given(data=st.data(), backup=st.booleans())
def test_repair_of_damaged_mcap_files(data, backup):
    kind = data.draw(st.sampled_from(['finished', 'killed']))
    check_repair(data.draw(damaged_bytes(shipped()[kind], max_flips=4)), backup=backup)


@fuzz(60)
@given(data=st.data())
def test_repair_bag_of_a_damaged_folder(data):
    """A damaged .mcap and a damaged metadata.yaml: repaired (metadata rebuilt and
    readable) or refused with the files as they were."""
    kind = data.draw(st.sampled_from(['finished', 'killed']))
    mcap = data.draw(damaged_bytes(shipped()[kind], max_flips=4))
    metadata = data.draw(st.one_of(st.just(shipped()['metadata'].encode()),
                                   damaged_bytes(shipped()['metadata'].encode())))
    with bag_folder({'bag_0.mcap': mcap, METADATA_FILE: metadata}) as holder:
        folder = Path(holder) / 'bag'
        result = parsed_or_refused(lambda: repair_bag(folder, backup=True),
                                   folder / 'bag_0.mcap', places=ANYWHERE)
        left = sorted(p.name for p in folder.iterdir())
        if result is None:
            assert (folder / 'bag_0.mcap').read_bytes() == mcap
            assert (folder / METADATA_FILE).read_bytes() == metadata
            assert left == ['bag_0.mcap', METADATA_FILE], f'files left behind: {left}'
            return
        assert not any(name.endswith(('.repairing', '.tmp')) for name in left), left
        assert read_metadata(folder / METADATA_FILE)['message_count'] == result.message_count
        with time_limit():
            messages, _ = read_everything(folder, strict=False)
        if result.files[0].rewritten:
            assert len(messages) == result.message_count


@fuzz(100)
@given(data=st.data())
def test_read_metadata_and_the_reader_on_a_damaged_metadata_yaml(data):
    text = shipped()['metadata']
    metadata = data.draw(st.one_of(
        damaged_bytes(text.encode()), damaged_yaml_text(text).map(str.encode),
        damaged_tree(yaml.safe_load(text)).map(lambda tree: dump(tree).encode())))
    with bag_folder({'bag_0.mcap': shipped()['finished'], METADATA_FILE: metadata}) as holder:
        folder = Path(holder) / 'bag'
        path = folder / METADATA_FILE
        parsed_or_refused(lambda: read_metadata(path), path, places=ANYWHERE)
        parsed_or_refused(lambda: read_everything(folder, strict=True), folder,
                          places=ANYWHERE)


# Inputs the fuzzer found tracebacks for, now BagReadErrors naming the file.
@pytest.mark.parametrize('data', [b'', b'\x89', b'\x89MCAP0'])
def test_a_file_shorter_than_the_mcap_magic_is_refused_naming_it(data):
    """SeekingReader raised struct.error for a file shorter than the magic."""
    with bag_folder({'bag_0.mcap': data}) as holder:
        path = Path(holder) / 'bag' / 'bag_0.mcap'
        with pytest.raises(BagReadError, match=f'{path}: not an MCAP file'):
            BagReader(path)
        with pytest.raises(BagReadError, match=f'{path}: not an MCAP file'):
            repair_file(path)
        assert path.read_bytes() == data and len(list(path.parent.iterdir())) == 1


def metadata_with(old: str, new: str) -> bytes:
    text = shipped()['metadata']
    assert old in text
    return text.replace(old, new, 1).encode()


@pytest.mark.parametrize('metadata, problem', [
    (lambda: b'\xf2' + shipped()['metadata'].encode()[1:], 'not UTF-8 text'),
    (lambda: metadata_with('storage_identifier: mcap', 'storage_identifier: 2001-13-45'),
     'malformed YAML: month must be in 1..12'),
    (lambda: metadata_with('relative_file_paths:\n', 'relative_file_paths: 5\n  x:\n'),
     "field 'relative_file_paths': expected a list of file names"),
    (lambda: metadata_with('- finished_0.mcap', '- [1, 2]'),
     "field 'relative_file_paths': expected a list of file names"),
    (lambda: metadata_with('- finished_0.mcap', '- "a\\0.mcap"'), 'lists missing files'),
    (lambda: metadata_with('- finished_0.mcap', '- ' + 'n' * 300),
     "field 'relative_file_paths': not a usable file name"),
], ids=['not-utf8', 'bad-date', 'int', 'list-in-list', 'nul-byte', 'name-too-long'])
def test_a_damaged_metadata_yaml_is_refused_naming_it(metadata, problem):
    """read_metadata let UnicodeDecodeError and the loader's ValueError through;
    mcap_files iterated any value of relative_file_paths and stat'ed what it found."""
    with bag_folder({'bag_0.mcap': shipped()['finished'], METADATA_FILE: metadata()}) \
            as holder:
        folder = Path(holder) / 'bag'
        with pytest.raises(BagReadError) as refused:
            BagReader(folder)
        assert str(refused.value).startswith(f'{folder / METADATA_FILE}: ')
        assert problem in str(refused.value)


class _FailingWriter(Writer):
    """An MCAP writer on a disk that fills up: OSError(ENOSPC) after ``budget`` messages
    (or at finish)."""
    budget = 10

    def add_message(self, *args, **kwargs):
        type(self).budget -= 1
        if type(self).budget < 0:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return super().add_message(*args, **kwargs)

    def finish(self):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


@pytest.mark.parametrize('budget', [10, 10_000], ids=['while-copying', 'at-finish'])
def test_a_repair_that_cannot_write_leaves_the_bag_as_it_was(monkeypatch, tmp_path, budget):
    """Found by reading repair.py: a write error while copying was taken for damage of
    the source (the repair went on, dropping the rest), one at finish escaped as an
    OSError leaving ``<file>.repairing`` behind. Now: BagWriteError, nothing changed."""
    monkeypatch.setattr(_FailingWriter, 'budget', budget)
    monkeypatch.setattr(repair_module, 'Writer', _FailingWriter)
    killed = shipped()['killed']
    with bag_folder({'bag_0.mcap': killed}) as holder:
        folder = Path(holder) / 'bag'
        with pytest.raises(BagWriteError, match=r'bag_0\.mcap\.repairing: cannot write the '
                           r'repaired file \(No space left on device\); .*bag_0\.mcap is '
                           r'unchanged'):
            repair_bag(folder)
        assert sorted(p.name for p in folder.iterdir()) == ['bag_0.mcap']
        assert (folder / 'bag_0.mcap').read_bytes() == killed

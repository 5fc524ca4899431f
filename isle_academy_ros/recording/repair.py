"""``repair``: make a bag whose recorder died (``kill -9``, power loss) whole again.

Like ``ros2 bag reindex``, from what is on disk: every MCAP file of the bag that lacks
its summary (no footer: the writer never finished) is rewritten record by record up to
the last readable one — header, schemas, channels, messages (log time, publish time,
sequence and bytes unchanged), our ``isle_academy_session`` record — then finished with
a fresh ``rosbag2`` metadata record, chunk indexes, statistics and footer. Finished files
are left alone. ``metadata.yaml`` is then rebuilt from all files (topics, QoS, type
hashes, counts, times). The original of a rewritten file is kept as ``<file>.orig``
unless ``backup=False``.

    repair BAG [--no-backup]     # BAG: a bag folder or one bare .mcap file

Exit 0 when the bag is readable afterwards, 2 when it cannot be repaired (not an MCAP
file, no readable header).
"""
from __future__ import annotations

import argparse
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path

from mcap.exceptions import McapError
from mcap.reader import SeekingReader
from mcap.records import Channel, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from isle_academy_ros.files import write_atomically
from isle_academy_ros.recording.bag_metadata import (METADATA_FILE, FileEntry, TopicEntry,
                                                     bag_information, dump_metadata,
                                                     dump_yaml, merge_topics)
from isle_academy_ros.recording.bag_qos import load_qos_profiles
from isle_academy_ros.recording.bag_reader import _CUT, _DAMAGE, mcap_files
from isle_academy_ros.recording.bag_writer import DEFAULT_CHUNK_SIZE_BYTES, ROSBAG2_RECORD
from isle_academy_ros.recording.errors import BagReadError, BagWriteError, QosFormatError, \
    RecordingError

__all__ = ['FileRepair', 'RepairResult', 'is_finished', 'repair_file', 'repair_bag', 'main']

_MAGIC = b'\x89MCAP0\r\n'


@dataclass
class FileRepair:
    """What was found in (and done to) one MCAP file."""
    path: Path
    rewritten: bool
    messages: int = 0
    damage: str = ''
    backup: Path | None = None
    topics: dict[str, TopicEntry] = field(default_factory=dict)
    entry: FileEntry | None = None


@dataclass
class RepairResult:
    """The files of the bag, its topics with their counts over all files, and the rebuilt
    ``rosbag2_bagfile_information``."""
    files: list[FileRepair]
    information: dict
    topics: dict[str, TopicEntry] = field(default_factory=dict)

    @property
    def message_count(self) -> int:
        return sum(f.messages for f in self.files)


def is_finished(path: Path) -> bool:
    """True if the MCAP file ends with a footer and a summary with chunk indexes (or no
    chunks at all) that the mcap library can read."""
    try:
        with open(path, 'rb') as stream:
            stream.seek(0, os.SEEK_END)
            if stream.tell() < 2 * len(_MAGIC):
                return False
            stream.seek(-len(_MAGIC), os.SEEK_END)
            if stream.read(len(_MAGIC)) != _MAGIC:
                return False
            stream.seek(0)
            return SeekingReader(stream).get_summary() is not None
    except _DAMAGE:
        return False


def _topic(channel: Channel, schema: Schema | None, path: Path) -> TopicEntry:
    try:
        qos = load_qos_profiles(channel.metadata.get('offered_qos_profiles'))
    except QosFormatError:
        qos = []
    return TopicEntry(channel.topic, schema.name if schema else '', qos,
                      channel.metadata.get('topic_type_hash', ''), channel.message_encoding)


def _survey(path: Path) -> FileRepair:
    """Counts and times of a finished file, from its summary."""
    result = FileRepair(path, rewritten=False, entry=FileEntry(path.name))
    with open(path, 'rb') as stream:
        summary = SeekingReader(stream).get_summary()
    stats = summary.statistics
    for channel_id, channel in summary.channels.items():
        entry = _topic(channel, summary.schemas.get(channel.schema_id), path)
        entry.message_count = stats.channel_message_counts.get(channel_id, 0) if stats else 0
        result.topics[channel.topic] = entry
    if stats is not None and stats.message_count:
        result.messages = stats.message_count
        result.entry = FileEntry(path.name, stats.message_start_time,
                                 stats.message_end_time - stats.message_start_time,
                                 stats.message_count)
    return result


def repair_file(path: str | Path, *, backup: bool = True,
                chunk_size_bytes: int = 4 * DEFAULT_CHUNK_SIZE_BYTES) -> FileRepair:
    """Rewrite one unfinished MCAP file (see module docstring); a finished one is only
    surveyed. BagReadError naming the file if not even its header can be read,
    BagWriteError if the repaired copy cannot be written (disk full): either way the
    file is left as it was and no partial copy stays behind."""
    path = Path(path)
    if is_finished(path):
        return _survey(path)
    temporary = path.with_name(path.name + '.repairing')
    result = FileRepair(path, rewritten=True)
    schemas: dict[int, Schema] = {}
    schema_ids: dict[int, int] = {}
    channel_ids: dict[int, int] = {}
    channels: dict[int, Channel] = {}
    first = last = None
    try:
        source = open(path, 'rb')  # noqa: SIM115
    except OSError as err:
        raise BagReadError(f'{path}: cannot open: {err.strerror or err}') from err
    try:
        with source, open(temporary, 'wb') as target:
            writer = None
            records = StreamReader(source, skip_magic=False).records
            while True:
                # Only reading the damaged file may fail here; a write error (disk full)
                # is no damage of the source and refuses the repair below.
                try:
                    record = next(records, None)
                except _DAMAGE as err:
                    result.damage = ('the file ends inside a record' if isinstance(err, _CUT)
                                     else f'{type(err).__name__}: {err}')
                    break
                if isinstance(record, Header):
                    writer = Writer(target, chunk_size=chunk_size_bytes,
                                    compression=CompressionType.ZSTD)
                    writer.start(profile=record.profile, library=record.library)
                elif record is None or writer is None:
                    break
                elif isinstance(record, Schema) and record.id not in schema_ids:
                    schemas[record.id] = record
                    schema_ids[record.id] = writer.register_schema(
                        record.name, record.encoding, record.data)
                elif isinstance(record, Channel) and record.id not in channel_ids:
                    channels[record.id] = record
                    channel_ids[record.id] = writer.register_channel(
                        record.topic, record.message_encoding,
                        schema_ids.get(record.schema_id, 0), dict(record.metadata))
                    entry = _topic(record, schemas.get(record.schema_id), path)
                    result.topics.setdefault(record.topic, entry)
                elif isinstance(record, Message) and record.channel_id in channel_ids:
                    writer.add_message(channel_ids[record.channel_id], record.log_time,
                                       record.data, record.publish_time, record.sequence)
                    result.topics[channels[record.channel_id].topic].message_count += 1
                    result.messages += 1
                    first = record.log_time if first is None else min(first, record.log_time)
                    last = record.log_time if last is None else max(last, record.log_time)
                elif isinstance(record, Metadata) and record.name != ROSBAG2_RECORD:
                    writer.add_metadata(record.name, dict(record.metadata))
            if writer is None:
                raise BagReadError(f'{path}: not an MCAP file (no readable header); '
                                   'nothing to repair')
            result.entry = FileEntry(path.name, first or 0,
                                     0 if first is None else last - first, result.messages)
            information = bag_information(list(result.topics.values()), [result.entry])
            writer.add_metadata(ROSBAG2_RECORD, {'serialized_metadata': dump_yaml(information)})
            writer.finish()
            target.flush()
            os.fsync(target.fileno())
    except BaseException as err:
        # Refused: no half-written output is left, the original is untouched.
        temporary.unlink(missing_ok=True)
        if isinstance(err, OSError):
            raise BagWriteError(f'{temporary}: cannot write the repaired file '
                                f'({err.strerror or err}); {path} is unchanged') from err
        raise
    if backup:
        result.backup = path.with_name(path.name + '.orig')
        os.replace(path, result.backup)
    os.replace(temporary, path)
    return result


def repair_bag(path: str | Path, *, backup: bool = True) -> RepairResult:
    """Repair every file of bag folder ``path`` and rewrite its metadata.yaml, or repair
    one bare ``.mcap`` file (no metadata.yaml is written next to a bare file)."""
    path = Path(path)
    files = [repair_file(f, backup=backup) for f in mcap_files_on_disk(path)]
    topics = merge_topics(*(file.topics for file in files))
    information = bag_information(list(topics.values()), [f.entry for f in files])
    if path.is_dir():
        target = path / METADATA_FILE
        write_atomically(target, dump_metadata(information))
    return RepairResult(files, information, topics)


def mcap_files_on_disk(path: Path) -> list[Path]:
    """The ``.mcap`` files of a bag folder as found on disk (metadata.yaml may be stale
    or missing after a crash), or ``[path]`` for a file."""
    if path.is_dir():
        found = sorted(path.glob('*.mcap'), key=_split_index)
        if found:
            return found
    return mcap_files(path)


def _split_index(path: Path) -> tuple[int, str]:
    stem = path.stem
    number = stem.rsplit('_', 1)[-1]
    return (int(number) if number.isdigit() else 0, path.name)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog='repair', description=__doc__.split('\n')[0])
    parser.add_argument('bag', type=Path, help='bag folder or .mcap file')
    parser.add_argument('--no-backup', action='store_true',
                        help='do not keep the original of a rewritten file as <file>.orig')
    args = parser.parse_args(argv)
    try:
        result = repair_bag(args.bag, backup=not args.no_backup)
    except (RecordingError, McapError, OSError) as err:
        print(f'repair: {err}', file=sys.stderr)
        sys.exit(2)
    for file in result.files:
        if file.rewritten:
            note = f'; damage at the end: {file.damage}' if file.damage else ''
            kept = f'; original kept as {file.backup.name}' if file.backup else ''
            print(f'repair: {file.path}: rewritten with {file.messages} messages{note}{kept}')
        else:
            print(f'repair: {file.path}: already finished ({file.messages} messages)')
    if args.bag.is_dir():
        topics = len(result.information['topics_with_message_count'])
        print(f'repair: {args.bag / METADATA_FILE}: rebuilt '
              f'({result.message_count} messages, {topics} topics)')
    sys.exit(0)


if __name__ == '__main__':
    main()

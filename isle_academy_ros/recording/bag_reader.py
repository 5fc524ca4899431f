"""Reading bags back for replay: a bag folder or a bare ``.mcap``, in log-time order.

A complete MCAP file is read through its summary (chunk indexes). A file without a usable
summary (the recorder was killed, or the file was cut) is scanned record by record: every
chunk that can be read is yielded, in log-time order as long as chunks start in order
(which is how :class:`~isle_academy_ros.recording.bag_writer.BagWriter` writes them), and
the damage is reported as :class:`BagCorruptError` naming the file — raised after the
readable messages in strict mode, listed in :attr:`BagReader.problems` otherwise.
Timestamps are int nanoseconds.
"""
from __future__ import annotations

import heapq
import itertools
import struct
from collections.abc import Collection, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import zstandard
from mcap.exceptions import EndOfFile, McapError
from mcap.reader import SeekingReader
from mcap.records import Channel, Chunk, Message, Metadata, Schema
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.stream_reader import StreamReader, breakup_chunk, get_chunk_data_stream

from isle_academy_ros.recording.bag_metadata import METADATA_FILE, read_metadata
from isle_academy_ros.recording.bag_qos import OfferedQos, load_qos_profiles
from isle_academy_ros.recording.bag_writer import SESSION_RECORD
from isle_academy_ros.recording.errors import BagCorruptError, BagReadError, QosFormatError

__all__ = ['BagMessage', 'TopicInfo', 'BagReader', 'mcap_files']

# What a damaged file raises inside the mcap library.
_DAMAGE = (McapError, EOFError, struct.error, ValueError, KeyError, IndexError, MemoryError,
           OverflowError, RuntimeError, OSError, zstandard.ZstdError)
_CUT = (EndOfFile, EOFError, struct.error)


class BagMessage(NamedTuple):
    """One recorded message: CDR bytes as received, receive and source times (ns)."""
    topic: str
    type_name: str
    data: bytes
    log_time_ns: int
    publish_time_ns: int


@dataclass(frozen=True)
class TopicInfo:
    """A recorded topic: type ``pkg/msg/Type``, encoding, the QoS its publishers offered,
    type hash (may be ``''``) and message count (of the readable part)."""
    name: str
    type_name: str
    message_encoding: str
    offered_qos_profiles: tuple[OfferedQos, ...]
    type_hash: str
    message_count: int


def mcap_files(path: str | Path) -> list[Path]:
    """The MCAP files of a bag folder (from metadata.yaml, else ``*.mcap`` sorted) or
    ``[path]`` for a file; BagReadError if there are none."""
    path = Path(path)
    if path.is_file():
        return [path]
    if not path.is_dir():
        raise BagReadError(f'{path}: no such bag folder or file')
    if (path / METADATA_FILE).is_file():
        information = read_metadata(path / METADATA_FILE)
        names = information.get('relative_file_paths') or []
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
            raise BagReadError(f"{path / METADATA_FILE}: field 'relative_file_paths': "
                               f'expected a list of file names, got {names!r:.200}')
        files = [path / Path(name).name for name in names]
        try:
            missing = [str(f) for f in files if not f.is_file()]
        except (OSError, ValueError) as err:  # a NUL byte, a name too long for the OS
            raise BagReadError(f"{path / METADATA_FILE}: field 'relative_file_paths': "
                               f'not a usable file name '
                               f'({getattr(err, "strerror", None) or err})') from err
        if missing:
            raise BagReadError(f'{path / METADATA_FILE}: lists missing files {missing}')
        if files:
            return files
    files = sorted(path.glob('*.mcap'))
    if not files:
        raise BagReadError(f'{path}: no .mcap file in the bag folder')
    return files


class _File:
    """One MCAP file: its schemas, channels and metadata, found once on open."""

    def __init__(self, path: Path, problems: list[str]) -> None:
        self.path = path
        self.problems = problems
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.counts: dict[int, int] = {}
        self.metadata: list[Metadata] = []
        self.indexed = False
        try:
            self.stream = open(path, 'rb')  # noqa: SIM115
        except OSError as err:
            raise BagReadError(f'{path}: cannot open: {err.strerror or err}') from err
        try:
            self._load()
        except BaseException:
            self.stream.close()
            raise

    def _load(self) -> None:
        try:
            reader = SeekingReader(self.stream)
        except _DAMAGE as err:  # no magic, or a file shorter than it
            raise BagReadError(f'{self.path}: not an MCAP file '
                               f'({err or type(err).__name__})') from err
        try:
            summary = reader.get_summary()
            if summary is not None and summary.chunk_indexes:
                self.schemas, self.channels = dict(summary.schemas), dict(summary.channels)
                if summary.statistics is not None:
                    self.counts = dict(summary.statistics.channel_message_counts)
                self.metadata = list(reader.iter_metadata())
                self.indexed = True
                return
        except _DAMAGE:
            pass
        for _ in self.scan(collect=True):
            pass

    def scan(self, collect: bool = False) -> Iterator[tuple[int, int, Message]]:
        """Read records from the start; yield ``(log_time, order, message)`` in log-time
        order (heap merge at chunk starts); note the damage in ``problems``."""
        self.stream.seek(0)
        heap: list[tuple[int, int, Message]] = []
        order = itertools.count()
        error = None
        try:
            for record in StreamReader(self.stream, emit_chunks=True).records:
                if isinstance(record, Chunk):
                    while heap and heap[0][0] <= record.message_start_time:
                        yield heapq.heappop(heap)
                    inner = breakup_chunk(record)
                elif isinstance(record, Message):
                    while heap and heap[0][0] <= record.log_time:
                        yield heapq.heappop(heap)
                    inner = [record]
                else:
                    inner = [record]
                for item in inner:
                    if isinstance(item, Message):
                        heapq.heappush(heap, (item.log_time, next(order), item))
                        if collect:
                            self.counts[item.channel_id] = self.counts.get(item.channel_id, 0) + 1
                    elif collect and isinstance(item, Schema):
                        self.schemas[item.id] = item
                    elif collect and isinstance(item, Channel):
                        self.channels[item.id] = item
                    elif collect and isinstance(item, Metadata):
                        self.metadata.append(item)
        except _DAMAGE as err:
            error = err
        while heap:
            yield heapq.heappop(heap)
        if error is not None and collect:
            detail = ('the file ends inside a record' if isinstance(error, _CUT)
                      else f'{type(error).__name__}: {error}')
            self.problems.append(f'{self.path}: truncated or corrupt MCAP ({detail}); '
                                 f'read {sum(self.counts.values())} messages before the damage')

    def messages(self, channel_ids: Collection[int]) -> Iterator[tuple[int, int, Message]]:
        if self.indexed:
            try:
                yield from self._indexed_messages(set(channel_ids))
            except _DAMAGE as err:
                self.problems.append(f'{self.path}: corrupt chunk ({type(err).__name__}: '
                                     f'{err}); the messages after it are not read')
        else:
            for item in self.scan():
                if item[2].channel_id in channel_ids:
                    yield item

    def _indexed_messages(self, wanted: set[int]) -> Iterator[tuple[int, int, Message]]:
        """Through the chunk index: only chunks holding a wanted channel are read and
        only wanted messages are built; heap-merged into log-time order."""
        self.stream.seek(0)
        summary = SeekingReader(self.stream).get_summary()
        chunks = sorted((c for c in summary.chunk_indexes
                         if wanted.intersection(c.message_index_offsets)),
                        key=lambda c: (c.message_start_time, c.chunk_start_offset))
        heap: list[tuple[int, int, Message]] = []
        order = itertools.count()
        for index in chunks:
            while heap and heap[0][0] <= index.message_start_time:
                yield heapq.heappop(heap)
            self.stream.seek(index.chunk_start_offset + 1 + 8)
            for message in _chunk_messages(Chunk.read(ReadDataStream(self.stream)), wanted):
                heapq.heappush(heap, (message.log_time, next(order), message))
        while heap:
            yield heapq.heappop(heap)

    def close(self) -> None:
        self.stream.close()


def _ranked(rank: int, file, ids: set[int]):
    """The messages of one file tagged with its rank and the file itself (bound here: a
    generator expression in the loop would see only the last file, and every file's
    channel ids would be read as the last file's)."""
    for log_time, order, message in file.messages(ids):
        yield log_time, rank, order, message, file


_MESSAGE_HEADER = struct.Struct('<HIQQ')  # channel id, sequence, log time, publish time
_RECORD_HEADER = struct.Struct('<BQ')     # opcode, length


def _chunk_messages(chunk: Chunk, wanted: set[int]) -> Iterator[Message]:
    """The messages of ``chunk`` on ``wanted`` channels, in file order."""
    if chunk.compression == 'zstd':
        records = zstandard.ZstdDecompressor().decompress(
            chunk.data, max_output_size=chunk.uncompressed_size)
    elif chunk.compression == '':
        records = chunk.data
    else:  # lz4: let the mcap library pick its codec
        stream, length = get_chunk_data_stream(chunk)
        records = stream.read(length)
    position, end = 0, len(records)
    while position < end:
        opcode, length = _RECORD_HEADER.unpack_from(records, position)
        body = position + _RECORD_HEADER.size
        position = body + length
        if position > end:
            raise EOFError('chunk ends inside a record')
        if opcode == Opcode.MESSAGE:
            channel, sequence, log_time, publish_time = _MESSAGE_HEADER.unpack_from(records, body)
            if channel in wanted:
                yield Message(channel_id=channel, log_time=log_time,
                              data=records[body + _MESSAGE_HEADER.size:position],
                              publish_time=publish_time, sequence=sequence)


class BagReader:
    """Reads a bag folder or a bare ``.mcap``. ``strict``: a damaged file raises
    :class:`BagCorruptError` (after the readable messages were yielded); otherwise the
    damage is only listed in :attr:`problems`. Not an MCAP / missing → BagReadError."""

    def __init__(self, path: str | Path, *, strict: bool = True) -> None:
        self.path = Path(path)
        self.strict = strict
        self.problems: list[str] = []
        self._files: list[_File] = []
        try:
            for file in mcap_files(self.path):
                self._files.append(_File(file, self.problems))
        except BaseException:
            self.close()
            raise
        self.topics: dict[str, TopicInfo] = self._topics()
        self._open_problems = len(self.problems)
        self.session: dict[str, str] = {}
        for file in self._files:
            for record in file.metadata:
                if record.name == SESSION_RECORD:
                    self.session.update(record.metadata)

    def __enter__(self) -> BagReader:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def files(self) -> list[Path]:
        return [f.path for f in self._files]

    def _topics(self) -> dict[str, TopicInfo]:
        topics: dict[str, TopicInfo] = {}
        for file in self._files:
            for channel_id, channel in sorted(file.channels.items()):
                schema = file.schemas.get(channel.schema_id)
                try:
                    qos = tuple(load_qos_profiles(channel.metadata.get('offered_qos_profiles')))
                except QosFormatError as err:
                    self.problems.append(f'{file.path}: topic {channel.topic}: {err}')
                    qos = ()
                count = file.counts.get(channel_id, 0)
                known = topics.get(channel.topic)
                if known is not None:
                    count += known.message_count
                topics[channel.topic] = TopicInfo(
                    channel.topic, schema.name if schema else '', channel.message_encoding,
                    qos, channel.metadata.get('topic_type_hash', ''), count)
        return topics

    def messages(self, topics: Collection[str] | None = None) -> Iterator[BagMessage]:
        """All messages (of ``topics``, default all) in log-time order across files."""
        del self.problems[self._open_problems:]
        wanted = set(self.topics) if topics is None else set(topics)
        streams = []
        for rank, file in enumerate(self._files):
            ids = {cid for cid, ch in file.channels.items() if ch.topic in wanted}
            streams.append(_ranked(rank, file, ids))
        for _, _, _, message, file in heapq.merge(*streams, key=lambda item: item[:3]):
            channel = file.channels[message.channel_id]
            schema = file.schemas.get(channel.schema_id)
            yield BagMessage(channel.topic, schema.name if schema else '', message.data,
                             message.log_time, message.publish_time)
        if self.strict and self.problems:
            raise BagCorruptError('; '.join(self.problems))

    def close(self) -> None:
        for file in self._files:
            file.close()
        self._files = []

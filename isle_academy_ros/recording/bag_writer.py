"""A rosbag2 (v9) bag writer on the ``mcap`` library: ``<bag>/<bag>_0.mcap`` + metadata.yaml.

Layout, as ``ros2 bag record -s mcap`` writes it: MCAP profile ``ros2``; one ``ros2msg``
schema per type; one ``cdr`` channel per topic with metadata ``offered_qos_profiles`` and
``topic_type_hash``; zstd-compressed chunks; a ``rosbag2`` metadata record (written on
close) with ``serialized_metadata``. Ours in addition: an ``isle_academy_session``
metadata record, written first, with the caller's session facts.

Crash safety: a chunk is closed and flushed to the OS when it reaches ``chunk_size_bytes``
or when ``flush_period_s`` has passed since the last flush (checked on every write and by
:meth:`BagWriter.flush_if_due`, which a recorder calls from a timer). After a ``kill -9``
the file is cut after the last flushed chunk. ``metadata.yaml`` is written when the bag is
opened, rewritten (atomically) on a flush at most every ``metadata_period_s`` (0: every
flush), and finalised on close; ``repair`` rebuilds it after a crash. A writer opened with
``resume`` on the folder of a recorder that died repairs it and goes on in the next file
of the same bag (metadata.yaml then lists every file, and its ``custom_data`` counts the
``recorder_restarts``: the bag has a gap at each).

All timestamps are int nanoseconds since the Unix epoch.
"""
from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

from mcap.writer import CompressionType, Writer

from isle_academy_ros import __version__
from isle_academy_ros.files import write_atomically
from isle_academy_ros.recording.bag_metadata import (
    METADATA_FILE, FileEntry, TopicEntry, bag_information, dump_metadata, dump_yaml,
    merge_topics)
from isle_academy_ros.recording.bag_qos import OfferedQos, dump_qos_profiles
from isle_academy_ros.recording.definitions import MessageDefinition
from isle_academy_ros.recording.errors import BagExistsError, BagStateError, BagWriteError, \
    RecordingError

__all__ = ['BagWriter', 'SESSION_RECORD', 'ROSBAG2_RECORD', 'DEFAULT_CHUNK_SIZE_BYTES']

SESSION_RECORD = 'isle_academy_session'
ROSBAG2_RECORD = 'rosbag2'
DEFAULT_CHUNK_SIZE_BYTES = 256 * 1024
_MESSAGE_OVERHEAD_BYTES = 31  # opcode, length, channel id, sequence, two timestamps


class BagWriter:
    """Writes one bag folder ``path`` (created; never overwritten: BagExistsError).

    Use as a context manager, or call :meth:`open` and :meth:`close`. ``session`` is the
    string→string map of the ``isle_academy_session`` record; ``monotonic`` (s) is the
    clock of the time-based flush, injectable for tests. With ``max_file_size_bytes`` or
    ``max_file_duration_ns`` (0: no limit) the bag is split like rosbag2 splits it:
    ``<name>_0.mcap``, ``<name>_1.mcap`` ..., each a complete MCAP file with every schema
    and channel, all listed in metadata.yaml. OS errors become
    :class:`BagWriteError` naming the file. Safe to call from several threads.
    """

    def __init__(self, path: str | Path, *, session: Mapping[str, str] | None = None,
                 chunk_size_bytes: int = DEFAULT_CHUNK_SIZE_BYTES,
                 flush_period_s: float = 1.0, metadata_period_s: float = 0.0,
                 max_file_size_bytes: int = 0, max_file_duration_ns: int = 0,
                 monotonic: Callable[[], float] = time.monotonic,
                 resume: bool = False) -> None:
        self.path = Path(path)
        if not self.path.name:
            raise ValueError(f'bag path {path!r} has no folder name')
        self.mcap_path = self.path / f'{self.path.name}_0.mcap'
        self.session = dict(session or {})
        for key, value in self.session.items():
            if not isinstance(key, str) or not isinstance(value, str):
                raise ValueError(f'session fact {key!r}: keys and values must be str, '
                                 f'got {type(value).__name__}')
        if chunk_size_bytes <= 0 or flush_period_s <= 0:
            raise ValueError('chunk_size_bytes and flush_period_s must be positive')
        if max_file_size_bytes < 0 or max_file_duration_ns < 0:
            raise ValueError('max_file_size_bytes and max_file_duration_ns must be >= 0')
        self._max_file_size = int(max_file_size_bytes)
        self._max_file_duration_ns = int(max_file_duration_ns)
        self._chunk_size = int(chunk_size_bytes)
        self._flush_period_s = float(flush_period_s)
        self._metadata_period_s = max(0.0, float(metadata_period_s))
        self._last_metadata_s = -float('inf')
        self._monotonic = monotonic
        self._lock = threading.RLock()
        self._stream = None
        self._writer: Writer | None = None
        self._closed = False
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._topics: dict[str, TopicEntry] = {}
        self._definitions: dict[str, MessageDefinition] = {}
        self._file = FileEntry(self.mcap_path.name)
        self._files: list[FileEntry] = [self._file]
        self._resume = resume
        self._prior_files: list[FileEntry] = []        # a resumed bag's earlier files
        self._prior_topics: dict[str, TopicEntry] = {}
        self._custom: dict[str, str] = {}
        self._file_first_ns: int | None = None
        self._message_count = 0
        self._first_ns: int | None = None
        self._last_ns = 0
        self._pending_bytes = 0
        self._flushed_count = 0
        self._metadata_count = -1
        self._last_flush_s = 0.0

    # ----------------------------------------------------------------- lifecycle
    def __enter__(self) -> BagWriter:
        return self.open()

    def __exit__(self, *exc) -> None:
        self.close()

    def open(self) -> BagWriter:
        """Create the folder and the MCAP file, write the header and the session record."""
        with self._lock:
            if self._writer is not None or self._closed:
                raise BagStateError(f'{self.path}: already opened')
            try:
                self.path.parent.mkdir(parents=True, exist_ok=True)
            except OSError as err:
                raise BagWriteError(f'{self.path}: cannot create bag folder: '
                                    f'{err.strerror or err}') from err
            try:
                self.path.mkdir()
            except FileExistsError as err:
                if not self._resume:
                    raise BagExistsError(f'{self.path}: bag already exists; '
                                         'bags are never overwritten') from err
                self._take_over()
            except OSError as err:
                raise BagWriteError(f'{self.path}: cannot create bag folder: '
                                    f'{err.strerror or err}') from err
            self._start_file()
            self._last_flush_s = self._monotonic()
            self._write_metadata_yaml()
        return self

    def _take_over(self) -> None:
        """Resume: repair the bag's files (the dead writer's last one lacks its summary)
        and go on in a new file after them."""
        from isle_academy_ros.recording.bag_metadata import read_metadata
        from isle_academy_ros.recording.repair import repair_bag
        try:
            restarts = int(((read_metadata(self.path / METADATA_FILE).get('custom_data') or {})
                            .get('recorder_restarts', 0)))
        except (RecordingError, ValueError, TypeError, AttributeError):
            restarts = 0
        repaired = repair_bag(self.path)
        self._prior_files = [f.entry for f in repaired.files if f.entry is not None]
        self._prior_topics = repaired.topics
        self._custom = {'recorder_restarts': str(restarts + 1)}
        self.mcap_path = self._file_path(0)
        self._file = FileEntry(self.mcap_path.name)
        self._files = [self._file]

    def _file_path(self, index: int) -> Path:
        """The ``index``-th file this writer starts (after a resumed bag's files)."""
        return self.path / f'{self.path.name}_{len(self._prior_files) + index}.mcap'

    def _start_file(self) -> None:
        """Create ``self.mcap_path``: header, session record, every known schema and
        channel (a split file must be readable on its own)."""
        try:
            self._stream = open(self.mcap_path, 'xb')  # noqa: SIM115
            self._writer = Writer(self._stream, chunk_size=4 * self._chunk_size,
                                  compression=CompressionType.ZSTD)
            self._writer.start(profile='ros2', library=f'isle_academy_ros {__version__}')
            self._writer.add_metadata(SESSION_RECORD, self.session)
            self._schemas, self._channels = {}, {}
            for entry in self._topics.values():
                self._register(entry.name, self._definitions[entry.type_name],
                               entry.offered_qos_profiles, entry.serialization_format)
            self._writer.flush()
        except OSError as err:
            raise self._error('cannot create', err) from err

    def _split(self) -> None:
        """Finish the current file and go on in the next one."""
        try:
            self._writer.finish()
            self._stream.flush()
            os.fsync(self._stream.fileno())
            self._stream.close()
        except OSError as err:
            raise self._error('cannot finish', err) from err
        self._flushed_count = self._message_count
        self.mcap_path = self._file_path(len(self._files))
        self._file = FileEntry(self.mcap_path.name)
        self._files.append(self._file)
        self._file_first_ns = None
        self._pending_bytes = 0
        self._start_file()
        self._write_metadata_yaml()

    def _split_due(self) -> bool:
        if self._file.message_count == 0:
            return False
        if self._max_file_size and self._stream.tell() >= self._max_file_size:
            return True
        return bool(self._max_file_duration_ns) and self._file_first_ns is not None and \
            self._last_ns - self._file_first_ns >= self._max_file_duration_ns

    def close(self) -> None:
        """Write the rosbag2 record, the summary and the final metadata.yaml. Idempotent."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            if self._writer is None:
                return
            try:
                self._writer.add_metadata(
                    ROSBAG2_RECORD, {'serialized_metadata': dump_yaml(self.information())})
                self._writer.finish()
                self._stream.flush()
                os.fsync(self._stream.fileno())
            except OSError as err:
                raise self._error('cannot finish', err) from err
            finally:
                try:
                    self._stream.close()
                except OSError:
                    pass
            self._flushed_count = self._message_count
            self._write_metadata_yaml()

    # ----------------------------------------------------------------- writing
    def add_topic(self, name: str, definition: MessageDefinition,
                  offered_qos_profiles: Sequence[OfferedQos],
                  serialization_format: str = 'cdr') -> None:
        """Register topic ``name`` (one channel) of ``definition.type_name``; the schema is
        shared by all topics of a type. Re-adding a topic with another type is an error."""
        with self._lock:
            self._require_open()
            known = self._topics.get(name)
            if known is not None:
                if known.type_name != definition.type_name:
                    raise BagStateError(f'{self.path}: topic {name} is {known.type_name}, '
                                        f'not {definition.type_name}')
                return
            profiles = list(offered_qos_profiles)
            prior = self._prior_topics.get(name)
            if prior is not None:
                if prior.type_name != definition.type_name:
                    raise BagStateError(f'{self.path}: topic {name} is {prior.type_name} in '
                                        f'the earlier files, not {definition.type_name}')
                # one QoS per topic for the whole bag, as rosbag2 keeps it (readers match
                # each file's channels to metadata.yaml by it), whoever publishes now
                profiles = list(prior.offered_qos_profiles)
            try:
                self._register(name, definition, profiles, serialization_format)
            except OSError as err:
                raise self._error('cannot write', err) from err
            self._definitions[definition.type_name] = definition
            self._topics[name] = TopicEntry(name, definition.type_name, profiles,
                                            definition.type_hash, serialization_format)

    def _register(self, name: str, definition: MessageDefinition, profiles,
                  serialization_format: str) -> None:
        """Schema (once per type) and channel of ``name`` in the current file."""
        schema_id = self._schemas.get(definition.type_name)
        if schema_id is None:
            schema_id = self._writer.register_schema(definition.type_name, definition.encoding,
                                                     definition.text.encode('utf-8'))
            self._schemas[definition.type_name] = schema_id
        self._channels[name] = self._writer.register_channel(
            name, serialization_format, schema_id,
            {'offered_qos_profiles': dump_qos_profiles(profiles),
             'topic_type_hash': definition.type_hash})

    def has_topic(self, name: str) -> bool:
        with self._lock:
            return name in self._topics

    def write(self, topic: str, data: bytes, log_time_ns: int,
              publish_time_ns: int | None = None) -> None:
        """Append one serialised message; ``log_time_ns`` is the receive time,
        ``publish_time_ns`` the publisher's source time (default: the receive time)."""
        publish_time_ns = log_time_ns if publish_time_ns is None else publish_time_ns
        for label, value in (('log_time_ns', log_time_ns), ('publish_time_ns', publish_time_ns)):
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ValueError(f'{label} must be a non-negative int, got {value!r}')
        with self._lock:
            writer = self._require_open()
            channel = self._channels.get(topic)
            if channel is None:
                raise BagStateError(f'{self.path}: topic {topic} was not added')
            try:
                writer.add_message(channel, log_time_ns, bytes(data), publish_time_ns)
            except OSError as err:
                raise self._error('cannot write', err) from err
            self._topics[topic].message_count += 1
            self._file.message_count += 1
            self._message_count += 1
            self._first_ns = log_time_ns if self._first_ns is None \
                else min(self._first_ns, log_time_ns)
            self._file_first_ns = log_time_ns if self._file_first_ns is None \
                else min(self._file_first_ns, log_time_ns)
            self._file.starting_time_ns = self._file_first_ns
            self._file.duration_ns = max(self._file.duration_ns,
                                         log_time_ns - self._file_first_ns)
            self._last_ns = max(self._last_ns, log_time_ns)
            self._pending_bytes += len(data) + _MESSAGE_OVERHEAD_BYTES
            if self._pending_bytes >= self._chunk_size:
                self.flush()
            else:
                self.flush_if_due()
            if self._split_due():
                self._split()

    def flush_if_due(self) -> bool:
        """Flush if messages are pending and ``flush_period_s`` has passed; True if it did."""
        with self._lock:
            if self._writer is None or self._closed or self._pending_bytes == 0:
                return False
            if self._monotonic() - self._last_flush_s < self._flush_period_s:
                return False
            self.flush()
            return True

    def flush(self) -> None:
        """Close the open chunk, hand every byte to the OS, rewrite metadata.yaml."""
        with self._lock:
            writer = self._require_open()
            try:
                writer.flush()
            except OSError as err:
                raise self._error('cannot write', err) from err
            self._pending_bytes = 0
            self._flushed_count = self._message_count
            self._last_flush_s = self._monotonic()
            if self._metadata_count != self._message_count and \
                    self._last_flush_s - self._last_metadata_s >= self._metadata_period_s:
                self._write_metadata_yaml()

    # ----------------------------------------------------------------- state
    @property
    def message_count(self) -> int:
        """Messages written so far (all files)."""
        return self._message_count

    @property
    def flushed_count(self) -> int:
        """Messages handed to the OS (these survive a crash of this process)."""
        return self._flushed_count

    def topic_counts(self) -> dict[str, int]:
        """Messages written per topic (registered topics with none included)."""
        with self._lock:
            return {name: entry.message_count for name, entry in self._topics.items()}

    def information(self) -> dict:
        """The ``rosbag2_bagfile_information`` mapping of the bag as written so far."""
        with self._lock:
            topics = merge_topics(self._prior_topics, self._topics)
            return bag_information(list(topics.values()), self._prior_files + self._files,
                                   self._custom or None)

    # ----------------------------------------------------------------- helpers
    def _require_open(self) -> Writer:
        if self._closed:
            raise BagStateError(f'{self.path}: bag is closed')
        if self._writer is None:
            raise BagStateError(f'{self.path}: bag is not open')
        return self._writer

    def _error(self, what: str, err: OSError) -> BagWriteError:
        return BagWriteError(f'{self.mcap_path}: {what}: {err.strerror or err}')

    def _write_metadata_yaml(self) -> None:
        target = self.path / METADATA_FILE
        try:
            write_atomically(target, dump_metadata(self.information()))
        except OSError as err:
            raise BagWriteError(f'{target}: cannot write: {err.strerror or err}') from err
        self._metadata_count = self._message_count
        self._last_metadata_s = self._monotonic()

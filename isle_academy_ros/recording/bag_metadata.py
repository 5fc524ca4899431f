"""``metadata.yaml`` of a rosbag2 bag, version 9 (ROS 2 Jazzy), without rclpy.

The same mapping, without its top-level ``rosbag2_bagfile_information`` key, is what the
MCAP ``rosbag2`` metadata record holds under ``serialized_metadata``. Times are int
nanoseconds since the Unix epoch; durations int nanoseconds.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import yaml

from isle_academy_ros.recording.bag_qos import OfferedQos
from isle_academy_ros.recording.errors import BagReadError

__all__ = ['SAFE_LOADER', 'METADATA_VERSION', 'METADATA_FILE', 'ROOT_KEY', 'TopicEntry',
           'merge_topics', 'FileEntry', 'recorded_span_ns',
           'bag_information', 'dump_metadata', 'dump_yaml', 'read_metadata']

METADATA_VERSION = 9
METADATA_FILE = 'metadata.yaml'
ROOT_KEY = 'rosbag2_bagfile_information'
ROS_DISTRO = 'jazzy'
#: libyaml's safe loader when PyYAML has it (10x faster on large metadata), else PyYAML's.
SAFE_LOADER = getattr(yaml, 'CSafeLoader', yaml.SafeLoader)


@dataclass
class TopicEntry:
    """One topic of the bag and how many messages it has so far."""
    name: str
    type_name: str
    offered_qos_profiles: Sequence[OfferedQos]
    type_description_hash: str
    serialization_format: str = 'cdr'
    message_count: int = 0

    def as_dict(self) -> dict:
        return {
            'topic_metadata': {
                'name': self.name,
                'type': self.type_name,
                'serialization_format': self.serialization_format,
                'offered_qos_profiles': [q.as_dict() for q in self.offered_qos_profiles],
                'type_description_hash': self.type_description_hash,
            },
            'message_count': self.message_count,
        }


def merge_topics(*files: Mapping[str, TopicEntry]) -> dict[str, TopicEntry]:
    """The topics of a bag made of ``files`` (each a mapping of name to its entry there),
    in order: each topic's first entry (its type and QoS as first recorded) with the
    message counts summed; the entries given are not changed."""
    merged: dict[str, TopicEntry] = {}
    for topics in files:
        for name, entry in topics.items():
            if name in merged:
                merged[name].message_count += entry.message_count
            else:
                merged[name] = TopicEntry(entry.name, entry.type_name,
                                          entry.offered_qos_profiles,
                                          entry.type_description_hash,
                                          entry.serialization_format, entry.message_count)
    return merged


@dataclass
class FileEntry:
    """One storage file: relative path, first log time, log-time span, message count."""
    path: str
    starting_time_ns: int = 0
    duration_ns: int = 0
    message_count: int = 0

    def as_dict(self) -> dict:
        return {'path': self.path,
                'starting_time': {'nanoseconds_since_epoch': self.starting_time_ns},
                'duration': {'nanoseconds': self.duration_ns},
                'message_count': self.message_count}


def bag_information(topics: Sequence[TopicEntry], files: Sequence[FileEntry],
                    custom_data: dict[str, str] | None = None) -> dict:
    """The ``rosbag2_bagfile_information`` mapping (v9) for these topics and files."""
    counted = [f for f in files if f.message_count]
    start = min((f.starting_time_ns for f in counted), default=0)
    end = max((f.starting_time_ns + f.duration_ns for f in counted), default=0)
    return {
        'version': METADATA_VERSION,
        'storage_identifier': 'mcap',
        'duration': {'nanoseconds': end - start},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': sum(f.message_count for f in files),
        'topics_with_message_count': [t.as_dict() for t in topics],
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': [f.path for f in files],
        'files': [f.as_dict() for f in files],
        'custom_data': dict(custom_data) if custom_data else None,
        'ros_distro': ROS_DISTRO,
    }


class _Dumper(yaml.SafeDumper):
    """Block style like yaml-cpp: indented sequences, ``~`` for null."""

    def increase_indent(self, flow: bool = False, indentless: bool = False):
        return super().increase_indent(flow, False)


_Dumper.add_representer(type(None), lambda d, _: d.represent_scalar('tag:yaml.org,2002:null', '~'))


def dump_yaml(mapping: dict) -> str:
    """YAML text of ``mapping`` in key order, block style."""
    return yaml.dump(mapping, Dumper=_Dumper, sort_keys=False, default_flow_style=False,
                     allow_unicode=True, width=1_000_000)


def dump_metadata(information: dict) -> str:
    """The text of ``metadata.yaml`` for a ``rosbag2_bagfile_information`` mapping."""
    return dump_yaml({ROOT_KEY: information})


def read_metadata(path: str | Path) -> dict:
    """The ``rosbag2_bagfile_information`` mapping of a ``metadata.yaml``; BagReadError
    naming the file if it is unreadable or not rosbag2 metadata."""
    path = Path(path)
    try:
        document = yaml.load(path.read_text(encoding='utf-8'), Loader=SAFE_LOADER)
    except OSError as err:
        raise BagReadError(f'{path}: cannot read: {err.strerror or err}') from err
    except UnicodeDecodeError as err:
        raise BagReadError(f'{path}: not UTF-8 text (byte {err.start})') from err
    except (yaml.YAMLError, ValueError, RecursionError) as err:
        # ValueError: a scalar the loader resolves but cannot build (a date 2001-13-45)
        raise BagReadError(f'{path}: malformed YAML: {err}') from err
    if not isinstance(document, dict) or not isinstance(document.get(ROOT_KEY), dict):
        raise BagReadError(f"{path}: no '{ROOT_KEY}' mapping")
    return document[ROOT_KEY]


def recorded_span_ns(bag: str | Path) -> int:
    """The duration (ns) metadata.yaml of bag folder ``bag`` states, 0 if there is none
    (a bare file, no or unreadable metadata): for progress displays."""
    try:
        return int(read_metadata(Path(bag) / METADATA_FILE)['duration']['nanoseconds'])
    except (BagReadError, KeyError, TypeError, ValueError):
        return 0

"""Message definitions as rosbag2 stores them: ``ros2msg`` schema text and RIHS01 type hashes.

The schema of a type is its own ``.msg`` text verbatim, then every dependency not written
yet, depth-first with each message's dependencies in sorted order, each preceded by a line
of 80 ``=`` and a ``MSG: <name>`` line. ``<name>`` is the field type as written in the
``.msg`` (``std_msgs/Header``); a relative type (``Point`` inside geometry_msgs) is
qualified with the package of the message that uses it (``geometry_msgs/Point``). This is
the layout rosbag2's MCAP storage plugin writes and ``mcap_ros2`` / ``rosbags`` parse.

Files are found through the ament index: ``<share of pkg>/msg/<Type>.msg`` and, for the
hash, ``<share of pkg>/msg/<Type>.json`` (``type_hashes``). No rclpy import here.
"""
from __future__ import annotations

import json
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from isle_academy_ros.recording.errors import DefinitionNotFoundError

__all__ = ['MSG_SEPARATOR', 'PRIMITIVE_TYPES', 'MessageDefinition', 'DefinitionCache',
           'split_type_name', 'msg_dependencies', 'ament_share_directory']

#: The line between definitions in a ``ros2msg`` schema.
MSG_SEPARATOR = '=' * 80

#: Field types that are not messages (``string<=N`` and arrays are matched on the base name).
PRIMITIVE_TYPES = frozenset({
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
    'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring'})

_MAX_DEPTH = 50

# "pkg/Type" or "pkg/msg/Type" (rosbag2 accepts both and so do we).
_TYPE_NAME = re.compile(r'^([a-zA-Z][a-zA-Z0-9_]*)/(?:(msg)/)?([a-zA-Z][a-zA-Z0-9_]*)$')

# The type of a field line: at the start of a line, optional array suffix, then a blank.
# A bounded string (``string<=10 name``) never matches, which is right: it is primitive.
_FIELD_TYPE = re.compile(r'(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+')


def ament_share_directory(package: str) -> Path:
    """The share directory of ``package`` from the ament index (needs AMENT_PREFIX_PATH)."""
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
    try:
        return Path(get_package_share_directory(package))
    except (PackageNotFoundError, ValueError) as err:
        raise DefinitionNotFoundError(
            f"package '{package}' is not in the ament index ({err}); is AMENT_PREFIX_PATH set?"
        ) from err


def split_type_name(type_name: str) -> tuple[str, str]:
    """``(package, Type)`` of ``pkg/msg/Type`` or ``pkg/Type``; DefinitionNotFoundError if
    the name is neither."""
    match = _TYPE_NAME.match(type_name)
    if match is None:
        raise DefinitionNotFoundError(f"'{type_name}' is not a message type name "
                                      '(expected pkg/msg/Type)')
    return match.group(1), match.group(3)


def msg_dependencies(text: str, package: str) -> list[str]:
    """The message types a ``.msg`` text uses, sorted, relative ones qualified with
    ``package``; primitives (also bounded strings and arrays of primitives) left out."""
    found = set()
    for match in _FIELD_TYPE.finditer(text):
        name = match.group(1)
        if name in PRIMITIVE_TYPES:
            continue
        found.add(name if '/' in name else f'{package}/{name}')
    return sorted(found)


@dataclass(frozen=True)
class MessageDefinition:
    """What a bag stores about a type: name ``pkg/msg/Type``, schema encoding
    (``ros2msg``, or ``''`` when no definition was found), schema text, type hash
    (``RIHS01_<hex>`` or ``''`` when unknown)."""
    type_name: str
    encoding: str
    text: str
    type_hash: str


class DefinitionCache:
    """Builds and caches full definitions. ``share_directory(package) -> Path`` finds a
    package's share folder (default: the ament index); tests inject a fake one."""

    def __init__(self, share_directory: Callable[[str], Path] | None = None) -> None:
        self._share = share_directory or ament_share_directory
        self._texts: dict[tuple[str, str], str] = {}

    def msg_text(self, type_name: str) -> str:
        """The verbatim ``.msg`` text of ``type_name``."""
        package, name = split_type_name(type_name)
        key = (package, name)
        if key not in self._texts:
            path = self._share(package) / 'msg' / f'{name}.msg'
            try:
                self._texts[key] = path.read_text(encoding='utf-8')
            except OSError as err:
                raise DefinitionNotFoundError(
                    f'no definition for {type_name}: cannot read {path} '
                    f'({err.strerror or err})') from err
        return self._texts[key]

    def full_text(self, type_name: str) -> str:
        """The complete ``ros2msg`` schema text of ``type_name`` (see module docstring)."""
        seen: set[str] = set()

        def expand(name: str, depth: int) -> str:
            if depth <= 0:
                raise DefinitionNotFoundError(
                    f'definition of {type_name} nests deeper than {_MAX_DEPTH} levels')
            text = self.msg_text(name)
            parts = [text]
            for dependency in msg_dependencies(text, split_type_name(name)[0]):
                if dependency in seen:
                    continue
                seen.add(dependency)
                parts.append(f'\n{MSG_SEPARATOR}\nMSG: {dependency}\n')
                parts.append(expand(dependency, depth - 1))
            return ''.join(parts)

        return expand(type_name, _MAX_DEPTH)

    def type_hash(self, type_name: str, fallback: str = '') -> str:
        """``RIHS01_...`` of ``type_name`` from its ``.json`` description; ``fallback``
        (e.g. what a publisher advertises) when that file is missing or lacks the entry.
        Returns ``''`` when neither is known (``INVALID`` counts as unknown)."""
        package, name = split_type_name(type_name)
        canonical = f'{package}/msg/{name}'
        try:
            path = self._share(package) / 'msg' / f'{name}.json'
            hashes = json.loads(path.read_text(encoding='utf-8')).get('type_hashes', [])
            for entry in hashes:
                if entry.get('type_name') == canonical and entry.get('hash_string'):
                    return str(entry['hash_string'])
        except (OSError, ValueError, AttributeError, DefinitionNotFoundError):
            pass
        return fallback if fallback.startswith('RIHS') else ''

    def definition(self, type_name: str, fallback_hash: str = '') -> MessageDefinition:
        """Schema text and hash of ``type_name``; DefinitionNotFoundError if the ``.msg``
        files cannot be resolved."""
        return MessageDefinition(type_name, 'ros2msg', self.full_text(type_name),
                                 self.type_hash(type_name, fallback_hash))

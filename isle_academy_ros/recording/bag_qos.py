"""QoS profiles as rosbag2 (Jazzy, metadata version 9) records them, without rclpy.

A profile is stored with its enums as strings (``reliability: reliable``) and its
durations as ``{sec, nsec}``. The MCAP channel metadata ``offered_qos_profiles`` holds the
list as one YAML string in yaml-cpp's block layout; metadata.yaml holds the same list as a
YAML sequence. Readers such as ``rosbags`` compare the two after parsing, so both are made
from the same :class:`OfferedQos` values.

Also here: rosbag2's rules for the QoS a recorder requests from what publishers offer,
and for the QoS a player offers from what was recorded.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass

import yaml

from isle_academy_ros.recording.errors import QosFormatError

__all__ = ['INFINITE_NS', 'HISTORY', 'RELIABILITY', 'DURABILITY', 'LIVELINESS', 'OfferedQos',
           'dump_qos_profiles', 'load_qos_profiles', 'request_for_offers', 'offer_for_replay',
           'REPLAY_DEFAULT_DEPTH']

#: RMW_DURATION_INFINITE in nanoseconds ({sec: 9223372036, nsec: 854775807}).
INFINITE_NS = 2**63 - 1

# Enum strings in the order of their rmw integer values (used to read version <= 8 bags).
HISTORY = ('system_default', 'keep_last', 'keep_all', 'unknown')
RELIABILITY = ('system_default', 'reliable', 'best_effort', 'unknown', 'best_available')
DURABILITY = ('system_default', 'transient_local', 'volatile', 'unknown', 'best_available')
LIVELINESS = ('system_default', 'automatic', 'manual_by_node', 'manual_by_topic', 'unknown',
              'best_available')

#: The history depth a player offers when the recorded history is unknown (as rosbag2).
REPLAY_DEFAULT_DEPTH = 10

_DURATIONS = ('deadline_ns', 'lifespan_ns', 'liveliness_lease_duration_ns')
_ENUMS = {'history': HISTORY, 'reliability': RELIABILITY, 'durability': DURABILITY,
          'liveliness': LIVELINESS}


@dataclass(frozen=True)
class OfferedQos:
    """One QoS profile. Enums are rosbag2's strings; durations are int nanoseconds
    (``INFINITE_NS`` = infinite, 0 = unspecified). The defaults are what Fast-DDS reports
    for a discovered publisher except reliability/durability."""
    history: str = 'unknown'
    depth: int = 0
    reliability: str = 'reliable'
    durability: str = 'volatile'
    deadline_ns: int = INFINITE_NS
    lifespan_ns: int = INFINITE_NS
    liveliness: str = 'automatic'
    liveliness_lease_duration_ns: int = INFINITE_NS
    avoid_ros_namespace_conventions: bool = False

    def __post_init__(self) -> None:
        for name, allowed in _ENUMS.items():
            if getattr(self, name) not in allowed:
                raise QosFormatError(f'{name}: {getattr(self, name)!r} is not one of '
                                     f'{", ".join(allowed)}')
        for name in ('depth', *_DURATIONS):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise QosFormatError(f'{name}: expected a non-negative int, got {value!r}')

    def as_dict(self) -> dict:
        """The rosbag2 mapping, keys in rosbag2's order."""
        def duration(ns: int) -> dict:
            return {'sec': ns // 1_000_000_000, 'nsec': ns % 1_000_000_000}
        return {
            'history': self.history, 'depth': self.depth,
            'reliability': self.reliability, 'durability': self.durability,
            'deadline': duration(self.deadline_ns), 'lifespan': duration(self.lifespan_ns),
            'liveliness': self.liveliness,
            'liveliness_lease_duration': duration(self.liveliness_lease_duration_ns),
            'avoid_ros_namespace_conventions': self.avoid_ros_namespace_conventions,
        }

    @classmethod
    def from_dict(cls, item: Mapping) -> OfferedQos:
        """Parse one rosbag2 mapping (enum strings, or the integers of bags before v9)."""
        if not isinstance(item, Mapping):
            raise QosFormatError(f'expected a QoS mapping, got {type(item).__name__}')
        try:
            values = {}
            for name, allowed in _ENUMS.items():
                raw = item[name]
                if isinstance(raw, int) and not isinstance(raw, bool):
                    raw = allowed[raw] if 0 <= raw < len(allowed) else 'unknown'
                values[name] = str(raw).lower()
            for name in _DURATIONS:
                node = item[name.removesuffix('_ns')]
                values[name] = int(node['sec']) * 1_000_000_000 + int(node['nsec'])
            values['depth'] = int(item['depth'])
            values['avoid_ros_namespace_conventions'] = bool(
                item['avoid_ros_namespace_conventions'])
        except (KeyError, TypeError, ValueError) as err:
            raise QosFormatError(f'malformed QoS profile {dict(item)!r}: {err!r}') from err
        return cls(**values)


def _scalar(value) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    return str(value)


def dump_qos_profiles(profiles: Sequence[OfferedQos]) -> str:
    """The YAML string rosbag2 puts into the ``offered_qos_profiles`` channel metadata
    (yaml-cpp block style, no trailing newline; ``[]`` for no profile)."""
    if not profiles:
        return '[]'
    lines: list[str] = []
    for profile in profiles:
        first = True
        for key, value in profile.as_dict().items():
            lead = '- ' if first else '  '
            first = False
            if isinstance(value, dict):
                lines.append(f'{lead}{key}:')
                lines.extend(f'    {k}: {_scalar(v)}' for k, v in value.items())
            else:
                lines.append(f'{lead}{key}: {_scalar(value)}')
    return '\n'.join(lines)


def load_qos_profiles(profiles: str | Sequence | None) -> list[OfferedQos]:
    """Parse ``offered_qos_profiles`` given as the YAML string (channel metadata, bags up
    to v8) or as the already-parsed list (metadata.yaml v9). Empty → ``[]``."""
    if not profiles:
        return []
    if isinstance(profiles, str):
        try:
            profiles = yaml.load(profiles, Loader=getattr(yaml, 'CSafeLoader', yaml.SafeLoader))
        except yaml.YAMLError as err:
            raise QosFormatError(f'offered_qos_profiles is not YAML: {err}') from err
        if not profiles:
            return []
    if not isinstance(profiles, Sequence) or isinstance(profiles, (str, bytes)):
        raise QosFormatError(f'offered_qos_profiles: expected a list, got {profiles!r}')
    return [OfferedQos.from_dict(item) for item in profiles]


def request_for_offers(offers: Sequence[OfferedQos]) -> tuple[str, str]:
    """``(reliability, durability)`` a recorder subscribes with: reliable only if every
    publisher is reliable, transient_local only if every publisher is (so latched
    messages arrive); otherwise best_effort / volatile, which match any publisher."""
    if not offers:
        return 'reliable', 'volatile'
    reliability = ('reliable' if all(o.reliability == 'reliable' for o in offers)
                   else 'best_effort')
    durability = ('transient_local' if all(o.durability == 'transient_local' for o in offers)
                  else 'volatile')
    return reliability, durability


def offer_for_replay(recorded: Sequence[OfferedQos]) -> OfferedQos:
    """The profile a player publishes with: the recorded one when all recorded publishers
    agree on the policies that decide compatibility (reliability, durability, deadline,
    liveliness, lease), with keep_last history (recorded depth, else 10); otherwise
    rosbag2's default offer (reliable, volatile, keep_last 10)."""
    default = OfferedQos(history='keep_last', depth=REPLAY_DEFAULT_DEPTH)
    if not recorded:
        return default
    first = recorded[0]

    def compat(p: OfferedQos) -> tuple:
        return (p.reliability, p.durability, p.deadline_ns, p.liveliness,
                p.liveliness_lease_duration_ns)

    if any(compat(p) != compat(first) for p in recorded[1:]):
        return default
    values = asdict(first)
    values['history'] = 'keep_last'
    values['depth'] = first.depth if first.history == 'keep_last' and first.depth > 0 \
        else REPLAY_DEFAULT_DEPTH
    for name in ('reliability', 'durability', 'liveliness'):
        if values[name] in ('unknown', 'system_default'):
            values[name] = getattr(default, name)
    return OfferedQos(**values)

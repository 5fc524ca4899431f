"""The rclpy side of recording (imported by the two nodes only): QoS conversion between
rclpy and :class:`~isle_academy_ros.recording.bag_qos.OfferedQos`, message classes by
type name, and string-list parameters.
"""
from __future__ import annotations

import importlib

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                       ReliabilityPolicy)

from isle_academy_ros.config import ConfigError
from isle_academy_ros.recording.bag_qos import OfferedQos
from isle_academy_ros.recording.definitions import split_type_name
from isle_academy_ros.recording.errors import DefinitionNotFoundError

__all__ = ['offered_from_rclpy', 'rclpy_from_offered', 'message_class',
           'declare_string_list', 'string_list']

_POLICIES = {'history': HistoryPolicy, 'reliability': ReliabilityPolicy,
             'durability': DurabilityPolicy, 'liveliness': LivelinessPolicy}
_DYNAMIC = ParameterDescriptor(dynamic_typing=True)


def _enum_name(value) -> str:
    return value.name.lower()


def offered_from_rclpy(profile: QoSProfile) -> OfferedQos:
    """The rosbag2 view of a QoS profile (e.g. a discovered publisher's)."""
    def ns(duration: Duration) -> int:
        return max(0, int(duration.nanoseconds))
    return OfferedQos(
        history=_enum_name(profile.history), depth=int(profile.depth),
        reliability=_enum_name(profile.reliability),
        durability=_enum_name(profile.durability),
        deadline_ns=ns(profile.deadline), lifespan_ns=ns(profile.lifespan),
        liveliness=_enum_name(profile.liveliness),
        liveliness_lease_duration_ns=ns(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions))


def rclpy_from_offered(qos: OfferedQos) -> QoSProfile:
    """An rclpy profile to publish or subscribe with; unknown policies become the
    system default, unknown history keep_last."""
    def policy(kind: str, name: str):
        enum = _POLICIES[kind]
        member = name.upper()
        if member not in enum.__members__ or member == 'UNKNOWN':
            return enum.SYSTEM_DEFAULT
        return enum[member]
    history = policy('history', qos.history)
    if history == HistoryPolicy.SYSTEM_DEFAULT:
        history = HistoryPolicy.KEEP_LAST
    return QoSProfile(
        history=history, depth=max(1, qos.depth),
        reliability=policy('reliability', qos.reliability),
        durability=policy('durability', qos.durability),
        deadline=Duration(nanoseconds=qos.deadline_ns),
        lifespan=Duration(nanoseconds=qos.lifespan_ns),
        liveliness=policy('liveliness', qos.liveliness),
        liveliness_lease_duration=Duration(nanoseconds=qos.liveliness_lease_duration_ns),
        avoid_ros_namespace_conventions=qos.avoid_ros_namespace_conventions)


def message_class(type_name: str) -> type:
    """The Python class of ``pkg/msg/Type``; DefinitionNotFoundError if not installed."""
    package, name = split_type_name(type_name)
    try:
        return getattr(importlib.import_module(f'{package}.msg'), name)
    except (ImportError, AttributeError) as err:
        raise DefinitionNotFoundError(f'message type {type_name} is not installed: {err}') \
            from err


def declare_string_list(node: Node, name: str, default: list[str]) -> None:
    """Declare a string-list parameter that also accepts ``[]`` from YAML or ``-p``
    (rclpy turns an empty list into an unset value; :func:`string_list` reads it back)."""
    node.declare_parameter(name, list(default) if default else None, _DYNAMIC)


def string_list(node: Node, name: str) -> list[str]:
    """The value of a parameter declared with :func:`declare_string_list`; ConfigError
    naming the parameter if it is not a list of strings."""
    value = node.get_parameter(name).value
    if value is None:
        return []
    if isinstance(value, str) or not all(isinstance(v, str) for v in value):
        raise ConfigError(f"parameter '{name}': expected a list of strings, got {value!r}")
    return list(value)

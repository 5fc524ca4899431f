"""Recorded CDR bytes → ROS message objects, for the offline tools (score, report).

Uses rclpy's C deserialiser (no rclpy.init, no node), so it decodes every message the
graph publishes, whatever rosbags' CDR reader thinks of empty ``float64[]`` fields.
"""
from __future__ import annotations

from collections.abc import Collection, Iterator
from typing import NamedTuple

from rclpy.serialization import deserialize_message

from isle_academy_ros.recording.bag_reader import BagReader
from isle_academy_ros.recording.errors import DefinitionNotFoundError
from isle_academy_ros.recording.rclpy_bridge import message_class

__all__ = ['DecodedMessage', 'decoded_messages']


class DecodedMessage(NamedTuple):
    """One recorded message, decoded; times are the bag's int ns (receive, source)."""
    topic: str
    message: object
    log_time_ns: int
    publish_time_ns: int


def decoded_messages(reader: BagReader, topics: Collection[str] | None = None
                     ) -> Iterator[DecodedMessage]:
    """The messages of ``topics`` (default all) in log-time order, decoded. Topics of a
    type that is not installed are skipped."""
    wanted = [t for t in (reader.topics if topics is None else topics) if t in reader.topics]
    classes = {}
    for topic in wanted:
        try:
            classes[topic] = message_class(reader.topics[topic].type_name)
        except DefinitionNotFoundError:
            continue
    for message in reader.messages(classes):
        yield DecodedMessage(message.topic, deserialize_message(message.data,
                                                                classes[message.topic]),
                             message.log_time_ns, message.publish_time_ns)

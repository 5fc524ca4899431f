"""recording: rosbag2-compatible MCAP recording and replay of the node graph.

Plain-Python cores (no rclpy):

- ``definitions``   ``ros2msg`` schema text and RIHS01 hashes from the ament index
- ``bag_qos``       QoS profiles as rosbag2 (Jazzy, v9) stores them; record/replay QoS rules
- ``bag_metadata``  ``metadata.yaml`` version 9
- ``bag_writer``    :class:`BagWriter`: ``<bag>/<bag>_0.mcap`` + metadata.yaml, crash-safe
- ``bag_reader``    :class:`BagReader`: folder or bare ``.mcap``, log-time order, damage report
- ``recorder_core`` topic selection, session facts, the status JSON
- ``replay_core``   the replay schedule against a monotonic clock

ROS shell: ``rclpy_bridge`` (QoS and type conversions), ``recorder_node`` (``recorder``)
and ``replay_node`` (``replay``). Errors derive from :class:`RecordingError`.
"""
from isle_academy_ros.recording.bag_qos import OfferedQos
from isle_academy_ros.recording.bag_reader import BagMessage, BagReader, TopicInfo
from isle_academy_ros.recording.bag_writer import BagWriter
from isle_academy_ros.recording.definitions import DefinitionCache, MessageDefinition
from isle_academy_ros.recording.errors import (BagCorruptError, BagExistsError, BagReadError,
                                               BagStateError, BagWriteError,
                                               DefinitionNotFoundError, QosFormatError,
                                               RecordingError)

__all__ = ['OfferedQos', 'BagMessage', 'BagReader', 'TopicInfo', 'BagWriter',
           'DefinitionCache', 'MessageDefinition', 'RecordingError', 'DefinitionNotFoundError',
           'QosFormatError', 'BagWriteError', 'BagExistsError', 'BagStateError', 'BagReadError',
           'BagCorruptError']

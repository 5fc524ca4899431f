"""The ``recorder`` node: records every topic of the graph into a rosbag2 MCAP bag.

Every ``discovery_period_s`` it lists the graph's topics and subscribes (raw CDR bytes)
to each new one that passes the include/exclude lists and has a publisher, with the QoS
the publishers offer: reliable if all are, transient_local if all are (so latched
messages recorded before the recorder started are caught). Receive time → MCAP
log_time, the publisher's source time → publish_time (int ns, system clock).

The subscriptions are polled every ``drain_period_s`` (``shell.polled``) rather than
dispatched by the executor: a session streams ~5,000 messages/s into the recorder.
Messages wait in each subscription's keep-last queue (``subscription_depth``) between
polls and keep their receive time. A poll takes a few messages of each topic in turn
(``drain_in_turn``), so a message on a quiet topic, such as the final score, is written
promptly even when a starved recorder is far behind on the busy streams.

Publishes ``~/status`` (``/recorder/status``, std_msgs/String, LATCHED, 2 Hz) with JSON
``{"bag", "messages", "flushed", "topics": {name: count}}``; its own status topic is never
recorded. On shutdown ``close()`` finalises the MCAP file and metadata.yaml without ROS.
"""
from __future__ import annotations

import sys
import time
from datetime import datetime
from pathlib import Path

from std_msgs.msg import String

from isle_academy_ros.config import ConfigError
from isle_academy_ros.recording.bag_qos import OfferedQos, request_for_offers
from isle_academy_ros.recording.bag_writer import BagWriter
from isle_academy_ros.recording.definitions import DefinitionCache, MessageDefinition
from isle_academy_ros.recording.errors import (BagExistsError, BagReadError, BagWriteError,
                                               DefinitionNotFoundError, RecordingError)
from isle_academy_ros.recording.rclpy_bridge import (message_class, offered_from_rclpy,
                                                     rclpy_from_offered)
from isle_academy_ros.recording.recorder_core import (DEFAULT_EXCLUDE, TopicSelection,
                                                      default_session_name, drain_in_turn,
                                                      session_facts, status_json)
from isle_academy_ros.shell.graph_node import GraphNode
from isle_academy_ros.shell.node_main import run_node
from isle_academy_ros.shell.parameters import Parameter, declare_parameters, non_negative, \
    positive
from isle_academy_ros.shell.polled import Polled, never_called, take_all
from isle_academy_ros.shell.qos import LATCHED

__all__ = ['RecorderNode', 'PARAMETERS', 'main']

STATUS_PERIOD_S = 0.5
#: Most messages taken from one subscription in one round of a poll (``drain_in_turn``).
DRAIN_BATCH = 20
#: A poll begins no new round after this long (the status timer runs between polls).
DRAIN_BUDGET_S = 0.1

PARAMETERS = (
    Parameter('bag_root', 'bags'),
    Parameter('session_name', ''),
    Parameter('include_topics', []),
    Parameter('exclude_topics', list(DEFAULT_EXCLUDE)),
    Parameter('session.scenario', ''),
    Parameter('session.trainee_id', ''),
    Parameter('discovery_period_s', 0.5, positive),
    Parameter('flush_period_s', 0.5, positive),
    Parameter('chunk_size_kib', 256, positive),
    Parameter('subscription_depth', 1000, positive),
    Parameter('metadata_period_s', 5.0, positive),
    Parameter('max_bagfile_size_mib', 0.0, non_negative),     # 0: no split
    Parameter('max_bagfile_duration_s', 0.0, non_negative),   # 0: no split
    Parameter('drain_period_s', 0.02, positive),
    # true: a bag of this session_name left by a recorder that died is repaired and
    # recorded on in its next file (bringup restarts a dead recorder so)
    Parameter('resume', False),
)


class RecorderNode(GraphNode):
    """Discovers topics, subscribes raw, writes them to one bag (see module docstring)."""

    def __init__(self, **options) -> None:
        super().__init__('recorder', **options)
        params = declare_parameters(self, PARAMETERS)
        self._depth = params['subscription_depth']
        self._polled = Polled()
        self._status_pub = self.create_publisher(String, '~/status', LATCHED)
        try:
            self._selection = TopicSelection.of(
                list(params['include_topics']), list(params['exclude_topics']),
                always_exclude=[self._status_pub.topic_name])
        except ValueError as err:
            raise ConfigError(f'recorder parameters: {err}') from err

        self._bag = self._open_bag(time.time_ns(), params)
        self._definitions = DefinitionCache()
        self._recording_subs: dict[str, object] = {}
        self._skipped: set[str] = set()
        self._failed = False
        self.get_logger().info(f'recording into {self._bag.path}')
        self._discover()
        self.create_timer(params['discovery_period_s'], self._discover)
        self.create_timer(STATUS_PERIOD_S, self._on_status_timer)
        self.create_timer(params['drain_period_s'], self._drain)

    def _open_bag(self, start_ns: int, params) -> BagWriter:
        root = Path(params['bag_root']).expanduser().absolute()
        chosen = params['session_name'].strip()
        name = chosen or default_session_name(datetime.fromtimestamp(start_ns / 1e9))
        path = root / name
        if not chosen:  # an automatic name gets a suffix rather than failing
            suffix = 1
            while path.exists():
                suffix += 1
                path = root / f'{name}_{suffix}'
        # As given (not as checked): the bag's session record keeps what rcl passed on.
        given = {p.name: self.get_parameter(p.name).value for p in PARAMETERS}
        facts = session_facts(
            session_name=path.name, start_time_ns=start_ns,
            scenario=params['session.scenario'], trainee_id=params['session.trainee_id'],
            parameters=given)
        writer = BagWriter(path, session=facts,
                           chunk_size_bytes=int(params['chunk_size_kib'] * 1024),
                           flush_period_s=params['flush_period_s'],
                           metadata_period_s=params['metadata_period_s'],
                           max_file_size_bytes=int(params['max_bagfile_size_mib']
                                                   * 1024 * 1024),
                           max_file_duration_ns=int(params['max_bagfile_duration_s'] * 1e9),
                           resume=params['resume'] and bool(chosen))
        try:
            return writer.open()
        except (BagExistsError, BagWriteError, BagReadError) as err:
            raise ConfigError(str(err)) from err

    # ------------------------------------------------------------------ discovery
    def _discover(self) -> None:
        if self._failed:
            return
        for topic, types in self.get_topic_names_and_types():
            if topic in self._recording_subs or topic in self._skipped:
                continue
            if not self._selection.accepts(topic):
                self._skipped.add(topic)
                continue
            publishers = self.get_publishers_info_by_topic(topic)
            if not publishers:
                continue  # only subscribers so far: no QoS to match yet
            if len(types) != 1:
                self.get_logger().warning(f'{topic} has several types {types}; '
                                          f'recording it as {types[0]}')
            self._subscribe(topic, types[0], publishers)

    def _subscribe(self, topic: str, type_name: str, publishers) -> None:
        offers = [offered_from_rclpy(info.qos_profile) for info in publishers]
        advertised = str(publishers[0].topic_type_hash)
        try:
            msg_type = message_class(type_name)
        except DefinitionNotFoundError as err:
            self.get_logger().warning(f'not recording {topic}: {err}')
            self._skipped.add(topic)
            return
        try:
            definition = self._definitions.definition(type_name, advertised)
        except DefinitionNotFoundError as err:
            self.get_logger().warning(f'{topic}: recording without a definition: {err}')
            definition = MessageDefinition(
                type_name, '', '', self._definitions.type_hash(type_name, advertised))
        reliability, durability = request_for_offers(offers)
        qos = rclpy_from_offered(OfferedQos(history='keep_last', depth=self._depth,
                                            reliability=reliability, durability=durability))
        try:
            self._bag.add_topic(topic, definition, offers)
        except RecordingError as err:
            self._fail(err)
            return
        self._recording_subs[topic] = self.create_subscription(
            msg_type, topic, never_called, qos, raw=True, callback_group=self._polled)
        self.get_logger().info(f'recording {topic} [{type_name}] '
                               f'({reliability}, {durability})')

    # ------------------------------------------------------------------ data
    def _drain(self) -> None:
        """Write the messages waiting on the recorded topics, a few of each topic in turn."""
        takers = [(topic, lambda n, sub=subscription: take_all(sub, n))
                  for topic, subscription in self._recording_subs.items()]
        for topic, (data, info) in drain_in_turn(takers, DRAIN_BATCH, DRAIN_BUDGET_S):
            if self._failed:
                return
            self._write(topic, data, info)

    def _write(self, topic: str, data: bytes, info: dict) -> None:
        if self._failed:
            return
        log_ns = int(info.get('received_timestamp') or 0) or time.time_ns()
        publish_ns = int(info.get('source_timestamp') or 0) or log_ns
        try:
            self._bag.write(topic, data, log_ns, publish_ns)
        except RecordingError as err:
            self._fail(err)

    def _on_status_timer(self) -> None:
        if not self._failed:
            try:
                self._bag.flush_if_due()
            except RecordingError as err:
                self._fail(err)
        text = status_json(self._bag.path, self._bag.topic_counts(), self._bag.flushed_count)
        self._status_pub.publish(String(data=text))

    def _fail(self, err: Exception) -> None:
        """A disk or state error: stop recording (once), keep the node up to report it."""
        if not self._failed:
            self._failed = True
            self.get_logger().error(f'recording stopped: {err}')

    def close(self) -> None:
        """Finalise the bag (needs no ROS: the context may already be shut down), after
        taking what is still queued if the subscriptions allow it."""
        self._drain()
        try:
            self._bag.close()
        except RecordingError as err:
            print(f'recorder: cannot finalise {self._bag.path}: {err}', file=sys.stderr)
            return
        print(f'recorder: closed {self._bag.path} with {self._bag.message_count} messages',
              file=sys.stderr)


def main(args=None):
    # Ctrl-C ends the spin between two writes, never inside one
    sys.exit(run_node(RecorderNode, args, interruptible=False))


if __name__ == '__main__':
    main()

"""The ``replay`` node: plays a recorded bag back onto the graph.

Republishes the recorded CDR bytes on their topics with the recorded inter-message
timing divided by ``rate``, scheduled against the monotonic clock. Each publisher offers
the recorded QoS (transient_local kept, so latched topics stay latched). With
``publish_clock`` it also publishes the bag time on ``/clock`` (rosgraph_msgs/Clock).
The process exits (code 0) when the bag is done, unless ``loop`` is set. A truncated bag
(recorder killed) is played up to where it is readable, with a warning.

Topics are published under their recorded names unless ``remap`` (``["/old:=/new"]``)
says otherwise; include/exclude lists name recorded topics. Services (std_srvs/Trigger):
``~/pause``, ``~/resume``, ``~/step`` (while paused: publish the next message);
``start_paused`` starts paused. The clock of the replay stands still while paused.
"""
from __future__ import annotations

import sys
import threading
import time
from pathlib import Path

import rclpy
from rclpy.duration import Duration
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from isle_academy_ros.config import ConfigError, ParameterError
from isle_academy_ros.recording.bag_qos import offer_for_replay
from isle_academy_ros.recording.bag_reader import BagMessage, BagReader
from isle_academy_ros.recording.errors import BagReadError, DefinitionNotFoundError
from isle_academy_ros.recording.rclpy_bridge import message_class, rclpy_from_offered
from isle_academy_ros.recording.recorder_core import TopicSelection
from isle_academy_ros.recording.replay_core import (PlaybackClock, parse_remaps, remapped,
                                                    run_replay)
from isle_academy_ros.shell.graph_node import GraphNode
from isle_academy_ros.shell.messages import ns_to_stamp
from isle_academy_ros.shell.node_main import run_node
from isle_academy_ros.shell.parameters import Parameter, declare_parameters, non_negative, \
    positive, required
from isle_academy_ros.shell.qos import STREAM

__all__ = ['ReplayNode', 'PARAMETERS', 'main']


def _bag_path(value: str) -> str:
    """A bag folder or ``.mcap`` file that is there (required)."""
    path = Path(required(value)).expanduser()
    if not path.exists():
        raise ValueError(f'no such bag folder or file: {path}')
    return str(path)


PARAMETERS = (
    Parameter('bag', '', _bag_path),
    Parameter('rate', 1.0, positive),
    Parameter('start_offset_s', 0.0, non_negative),
    Parameter('duration_s', 0.0, non_negative),               # 0: all
    Parameter('loop', False),
    Parameter('include_topics', []),
    Parameter('exclude_topics', []),
    Parameter('remap', [], parse_remaps),                     # -> {"/old": "/new"}
    Parameter('start_paused', False),
    Parameter('publish_clock', False),
    Parameter('clock_rate_hz', 100.0, positive),
    Parameter('wait_for_subscribers_s', 0.0, non_negative),
    Parameter('start_delay_s', 0.0, non_negative),
)


class ReplayNode(GraphNode):
    """Plays one bag on a worker thread (see module docstring)."""

    def __init__(self) -> None:
        super().__init__('replay')
        params = declare_parameters(self, PARAMETERS)
        bag = params['bag']
        self._rate = params['rate']
        self._offset_ns = _ns(params['start_offset_s'])
        self._duration_ns = _ns(params['duration_s'])
        self._wait_subscribers_ns = _ns(params['wait_for_subscribers_s'])
        self._delay_ns = _ns(params['start_delay_s'])
        self._clock_period_ns = int(1e9 / params['clock_rate_hz'])
        self._loop = params['loop']
        try:
            selection = TopicSelection.of(list(params['include_topics']),
                                          list(params['exclude_topics']))
        except ValueError as err:
            raise ConfigError(f'replay parameters: {err}') from err
        try:
            self._reader = BagReader(bag, strict=False)
        except BagReadError as err:
            raise ParameterError(self.get_name(), 'bag', str(err)) from err
        for problem in self._reader.problems:
            self.get_logger().warning(problem)
        self._create_publishers(selection, params['remap'], params['publish_clock'])
        self._stop = threading.Event()
        self._clock = PlaybackClock(paused=params['start_paused'])
        self.create_service(Trigger, '~/pause', self._on_pause)
        self.create_service(Trigger, '~/resume', self._on_resume)
        self.create_service(Trigger, '~/step', self._on_step)
        self._thread = threading.Thread(target=self._run, name='replay', daemon=True)
        self.get_logger().info(f'replaying {bag}: {len(self._topic_pubs)} topics '
                               f'at rate {self._rate}{" (loop)" if self._loop else ""}')
        self._thread.start()

    def _create_publishers(self, selection, remaps, publish_clock) -> None:
        selected = [name for name in self._reader.topics if selection.accepts(name)]
        try:
            targets = remapped(selected, remaps)
        except ValueError as err:
            raise ParameterError(self.get_name(), 'remap', str(err)) from err
        self._topic_pubs = {}
        for name in selected:
            info = self._reader.topics[name]
            try:
                msg_type = message_class(info.type_name)
            except DefinitionNotFoundError as err:
                self.get_logger().warning(f'not replaying {name}: {err}')
                continue
            qos = rclpy_from_offered(offer_for_replay(info.offered_qos_profiles))
            self._topic_pubs[name] = self.create_publisher(msg_type, targets[name], qos)
        self._clock_pub = (self.create_publisher(Clock, '/clock', STREAM)
                           if publish_clock else None)

    # ------------------------------------------------------------------ worker thread
    def _run(self) -> None:
        try:
            self._wait_for_subscribers()
            if self._delay_ns and not self._wait_until(time.monotonic_ns() + self._delay_ns):
                return
            result = run_replay(
                lambda: self._reader.messages(self._topic_pubs), self._publish,
                now_ns=self._clock.now_ns, wait_until=self._clock.wait_until,
                rate=self._rate, start_offset_ns=self._offset_ns,
                duration_ns=self._duration_ns, loop=self._loop,
                on_clock=self._publish_clock if self._clock_pub else None,
                clock_period_ns=self._clock_period_ns)
            for publisher in self._topic_pubs.values():
                publisher.wait_for_all_acked(Duration(seconds=1.0))
        except Exception as err:  # noqa: BLE001 - the thread must end the process either way
            if self._stop.is_set():
                return
            self.get_logger().error(f'replay failed: {err}')
        else:
            if result.stopped:
                return
            for problem in self._reader.problems:
                self.get_logger().warning(problem)
            self.get_logger().info(f'replay done: {result.published} messages')
        rclpy.try_shutdown(context=self.context)  # ends spin; run_node returns 0

    def _wait_for_subscribers(self) -> None:
        if not self._wait_subscribers_ns:
            return
        deadline = time.monotonic_ns() + self._wait_subscribers_ns
        while any(p.get_subscription_count() == 0 for p in self._topic_pubs.values()):
            if time.monotonic_ns() >= deadline:
                missing = sorted(n for n, p in self._topic_pubs.items()
                                 if p.get_subscription_count() == 0)
                self.get_logger().warning(f'starting without subscribers on {missing}')
                return
            if self._stop.wait(0.02):
                return

    def _wait_until(self, deadline_ns: int) -> bool:
        remaining_s = (deadline_ns - time.monotonic_ns()) / 1e9
        if remaining_s > 0:
            return not self._stop.wait(remaining_s)
        return not self._stop.is_set()

    def _publish(self, message: BagMessage) -> None:
        self._topic_pubs[message.topic].publish(message.data)
        self._clock.published()

    def _on_pause(self, _request, response):
        response.success = self._clock.pause()
        response.message = 'paused' if response.success else 'already paused'
        return response

    def _on_resume(self, _request, response):
        response.success = self._clock.resume()
        response.message = 'resumed' if response.success else 'not paused'
        return response

    def _on_step(self, _request, response):
        response.success = self._clock.step()
        response.message = 'stepping one message' if response.success else \
            'not paused: pause first'
        return response

    def _publish_clock(self, bag_time_ns: int) -> None:
        self._clock_pub.publish(Clock(clock=ns_to_stamp(bag_time_ns)))

    def close(self) -> None:
        """Stop the worker and close the bag (needs no ROS)."""
        self._stop.set()
        self._clock.stop()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout=5.0)
        self._reader.close()


def _ns(seconds: float) -> int:
    return int(seconds * 1e9)


def main(args=None):
    sys.exit(run_node(ReplayNode, args))


if __name__ == '__main__':
    main()

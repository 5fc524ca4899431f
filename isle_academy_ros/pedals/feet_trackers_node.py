"""Node ``feet_trackers``: VR foot-tracker poses (vr_world) to sole poses (console) and health.

Subscribes ``/vr/trackers/<left_tracker_id>/pose`` and ``/vr/trackers/<right_tracker_id>/pose``
(geometry_msgs/PoseStamped, frame ``vr_world``, ~90 Hz, best-effort so that it matches
either kind of VR bridge publisher). Publishes, per accepted sample, ``/feet/left/pose`` and
``/feet/right/pose`` (PoseStamped, frame ``console``, the sole point's pose, the tracker's
stamp; STREAM QoS) and ``/diagnostics`` (diagnostic_msgs/DiagnosticArray, one status per
foot named ``feet_trackers: <foot> foot``, every ``diagnostics_period_s`` and on every
change of state or level; EVENTS QoS). Parameters: see ``trackers.PARAMETER_DEFAULTS``;
they are read once at start (read-only).
"""
from __future__ import annotations

import sys
from functools import partial

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
from rclpy.clock import Clock, ClockType

from isle_academy_ros.pedals.layout import CONSOLE_FRAME, FOOT_NAMES
from isle_academy_ros.pedals.trackers import (PARAMETER_DEFAULTS, RejectedSample, TrackerHealth,
                                              TrackerMonitor, feet_trackers_config, foot_topic,
                                              status_name, tracker_topic)
from isle_academy_ros.shell.graph_node import GraphNode
from isle_academy_ros.shell.messages import pose_stamped
from isle_academy_ros.shell.node_main import run_node
from isle_academy_ros.shell.parameters import Parameter, declare_parameters, length, positive
from isle_academy_ros.shell.qos import EVENTS, LATEST, STREAM
from isle_academy_ros.shell.refusals import refusal_log

__all__ = ['FeetTrackersNode', 'PARAMETERS', 'main']

#: Tracker input: best effort matches both reliable and best-effort publishers.


_CHECKS = {'timeout_s': positive, 'stuck_timeout_s': positive, 'check_rate_hz': positive,
           'diagnostics_period_s': positive}

#: Read once (read-only); vectors have their defaults' lengths. The upper limits, the
#: tracker id syntax and the two different ids are checked by ``feet_trackers_config``.
PARAMETERS = tuple(
    Parameter(name, default,
              length(len(default)) if isinstance(default, list) else _CHECKS.get(name),
              read_only=True)
    for name, default in PARAMETER_DEFAULTS.items())


class FeetTrackersNode(GraphNode):
    """Checks both foot trackers and republishes their sole poses in the console frame."""

    def __init__(self, **options) -> None:
        super().__init__('feet_trackers', **options)
        params = declare_parameters(self, PARAMETERS)
        config = feet_trackers_config(params, source=f'{self.get_name()} parameters')
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._monitors = {foot: TrackerMonitor.for_foot(config, foot) for foot in FOOT_NAMES}
        self._frames = {foot: config.frames(foot) for foot in FOOT_NAMES}
        self._reported: dict[str, tuple] = {}
        self._create_endpoints(config)
        self._publish_diagnostics()
        self.get_logger().info(
            f'feet trackers: left {config.left_tracker_id!r}, right {config.right_tracker_id!r}')

    def _create_endpoints(self, config) -> None:
        self._pose_pubs = {foot: self.create_publisher(PoseStamped, foot_topic(foot), STREAM)
                           for foot in FOOT_NAMES}
        self._diagnostics = self.create_publisher(DiagnosticArray, '/diagnostics', EVENTS)
        self._topics = {foot: tracker_topic(config.tracker_id(foot)) for foot in FOOT_NAMES}
        for foot in FOOT_NAMES:
            self.create_subscription(PoseStamped, self._topics[foot],
                                     partial(self._on_tracker, foot), LATEST)
        self.create_timer(1.0 / config.check_rate_hz, self._check)
        self.create_timer(config.diagnostics_period_s, self._publish_diagnostics)

    def _now_s(self) -> float:
        return self._steady.now().nanoseconds * 1e-9

    def _on_tracker(self, foot: str, msg: PoseStamped) -> None:
        p, o = msg.pose.position, msg.pose.orientation
        try:
            T_vr_tracker = self._monitors[foot].update(
                self._now_s(), msg.header.frame_id, (p.x, p.y, p.z), (o.x, o.y, o.z, o.w))
        except RejectedSample as err:
            refusal_log(self).refused(self._topics[foot], f'{foot} foot tracker sample: {err}')
        else:
            T_console_sole = self._frames[foot].sole_in_console(T_vr_tracker)
            self._pose_pubs[foot].publish(
                pose_stamped(T_console_sole, CONSOLE_FRAME, msg.header.stamp))
        self._check()

    def _check(self) -> None:
        """Publish the diagnostics at once when a foot's state or level changed."""
        now = self._now_s()
        healths = [self._monitors[foot].health(now) for foot in FOOT_NAMES]
        changed = False
        for h in healths:
            key = (h.state, h.level)
            if self._reported.get(h.foot) != key:
                changed = True
                said = h.reason if h.reason.startswith(h.state.value) else \
                    f'{h.state.value}: {h.reason}'
                text = f'{h.foot} foot tracker {h.tracker_id!r}: {said}'
                if h.usable:
                    self.get_logger().info(text)
                else:
                    self.get_logger().warn(text)
        if changed:
            self._publish_diagnostics(healths)

    def _publish_diagnostics(self, healths: list[TrackerHealth] | None = None) -> None:
        if healths is None:
            now = self._now_s()
            healths = [self._monitors[foot].health(now) for foot in FOOT_NAMES]
        msg = DiagnosticArray()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.status = [_status(h) for h in healths]
        self._diagnostics.publish(msg)
        self._reported = {h.foot: (h.state, h.level) for h in healths}


def _status(h: TrackerHealth) -> DiagnosticStatus:
    age = 'never' if h.last_seen_age_s is None else f'{h.last_seen_age_s:.3f}'
    values = {'foot': h.foot, 'tracker_id': h.tracker_id, 'state': h.state.value,
              'last_seen_age_s': age, 'accepted': str(h.accepted), 'rejected': str(h.rejected)}
    return DiagnosticStatus(level=bytes([int(h.level)]), name=status_name(h.foot),
                            message=h.reason, hardware_id=h.tracker_id,
                            values=[KeyValue(key=k, value=v) for k, v in values.items()])


def main(args=None):
    sys.exit(run_node(FeetTrackersNode, args))


if __name__ == '__main__':
    main()

"""Node ``pedal_detector``: foot sole poses to dVRK-style foot-pedal messages.

Subscribes ``/feet/left/pose`` and ``/feet/right/pose`` (geometry_msgs/PoseStamped, frame
``console``, STREAM QoS) and ``/diagnostics`` (the ``feet_trackers: <foot> foot`` statuses:
ERROR or STALE releases that foot's pedal at once and ignores its poses until OK or WARN
again). A foot without a pose for ``foot_timeout_s`` releases its pedal too, so a tracker
that goes silent or stuck can never hold a pedal down.

Publishes ``/footpedals/<pedal>`` (sensor_msgs/Joy, ``axes=[]``, ``buttons=[v]``: 0
released, 1 pressed, 2 quick tap then 0) for every pedal of the layout, on every change
and every ``1/rate_hz`` s, with EVENTS QoS. Service ``~/calibrate_floor``
(std_srvs/Trigger) takes both feet's current sole heights as the floor.

The pedal mini-map (:mod:`isle_academy_ros.pedals.minimap`), drawn from the detector's own
state so it shows exactly what it decides: ``/footpedals/minimap/image`` (sensor_msgs/Image
``rgb8``) and ``/footpedals/minimap/markers`` (visualization_msgs/MarkerArray, frame
``console``) every ``1/minimap.rate_hz`` s (STREAM QoS), and ``/footpedals/click``
(std_msgs/String, the pedal name) on each press (EVENTS QoS), for a front end to play
``share/isle_academy_ros/sounds/click.wav``.

Parameters: ``layout_file`` ('' = the package's ``config/pedals.yaml``) and ``rate_hz``
(read-only), ``minimap.rate_hz`` (0 = no mini-map) and ``minimap.pixels_per_m``
(read-only); ``pedal_block_offset`` ([x, y, z] m in the console frame), ``debounce_s``,
``tap_window_s``, ``foot_timeout_s``, ``max_floor_offset_m`` (changeable at run time).
"""
from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from dataclasses import fields
from functools import partial

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from sensor_msgs.msg import Image, Joy
from std_msgs.msg import String
from std_srvs.srv import Trigger
from visualization_msgs.msg import MarkerArray

from isle_academy_ros.config import ConfigError, share_path
from isle_academy_ros.pedals.detection import (MAX_BLOCK_OFFSET_M, CalibrationError,
                                               DetectorConfig, PedalDetector, PedalEvent,
                                               PedalValue, detector_config)
from isle_academy_ros.pedals.layout import pedal_topic, CONSOLE_FRAME, FOOT_NAMES, load_pedal_layout
from isle_academy_ros.pedals.minimap import Minimap, minimap_style
from isle_academy_ros.pedals.minimap_messages import marker_array
from isle_academy_ros.pedals.trackers import foot_topic, status_name
from isle_academy_ros.shell.graph_node import GraphNode
from isle_academy_ros.shell.messages import pose_in_frame, rgb_image
from isle_academy_ros.shell.node_main import run_node
from isle_academy_ros.shell.parameters import Parameter, declare_parameters, existing_file, \
    in_range, length, non_negative, optional, positive
from isle_academy_ros.shell.qos import EVENTS, LATEST, STREAM
from isle_academy_ros.shell.refusals import refusal_log

__all__ = ['PedalDetectorNode', 'PARAMETERS', 'main', 'parse_block_offset', 'CLICK_TOPIC',
           'MINIMAP_IMAGE_TOPIC', 'MINIMAP_MARKERS_TOPIC']

CLICK_TOPIC = '/footpedals/click'
MINIMAP_IMAGE_TOPIC = '/footpedals/minimap/image'
MINIMAP_MARKERS_TOPIC = '/footpedals/minimap/markers'

#: How often (s) the foot timeouts are checked.
WATCHDOG_PERIOD_S = 0.02

#: Parameters that configure the core (the fields of DetectorConfig), run-time settable.
_CORE_PARAMS = tuple(f.name for f in fields(DetectorConfig))
_USABLE_LEVELS = (DiagnosticStatus.OK, DiagnosticStatus.WARN)
#: Every level a DiagnosticStatus may have; another is refused (and changes nothing).
_KNOWN_LEVELS = (DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR,
                 DiagnosticStatus.STALE)

#: The layout and the rates are read once (read-only); the block offset and the core's
#: timing are settable at run time (checked again by ``_validate_parameters``).
PARAMETERS = (
    Parameter('layout_file', '', optional(existing_file), read_only=True),
    Parameter('rate_hz', 10.0, in_range(0.1, 1000.0), read_only=True),
    Parameter('minimap.rate_hz', 10.0, in_range(0.0, 60.0), read_only=True),
    Parameter('minimap.pixels_per_m', 300.0, positive, read_only=True),
    Parameter('pedal_block_offset', [0.0, 0.0, 0.0], length(3)),
    *(Parameter(name, float(getattr(DetectorConfig(), name)), non_negative)
      for name in _CORE_PARAMS),
)


def parse_block_offset(value, *, source: str = 'parameters') -> tuple[float, float, float]:
    """``[x, y, z]`` (m, console frame), each finite and within ±MAX_BLOCK_OFFSET_M."""
    values = list(value) if isinstance(value, Sequence) and not isinstance(value, str) else []
    if len(values) != 3 or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                   and math.isfinite(v)
                                   and abs(v) <= MAX_BLOCK_OFFSET_M for v in values):
        raise ConfigError(f"{source}: field 'pedal_block_offset': expected [x, y, z], each "
                          f'finite and within ±{MAX_BLOCK_OFFSET_M} m, got {value!r}')
    return tuple(float(v) for v in values)


class PedalDetectorNode(GraphNode):
    """Detects pedal presses of the two feet and publishes them like the dVRK console."""

    def __init__(self, **options) -> None:
        super().__init__('pedal_detector', **options)
        params = declare_parameters(self, PARAMETERS)
        source = f'{self.get_name()} parameters'
        layout = load_pedal_layout(params['layout_file'] or share_path('config', 'pedals.yaml'))
        self._core = PedalDetector(
            layout, self._core_config({}, source),
            parse_block_offset(params['pedal_block_offset'], source=source))
        self._minimap = Minimap(layout, minimap_style(
            {'pixels_per_m': params['minimap.pixels_per_m']}, source=f'{source} minimap'))
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._create_endpoints(layout)
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        self.create_timer(1.0 / params['rate_hz'], self._publish_all)
        self.create_timer(WATCHDOG_PERIOD_S, self._watchdog)
        if params['minimap.rate_hz'] > 0.0:
            self.create_timer(1.0 / params['minimap.rate_hz'], self._publish_minimap)
        self.get_logger().info(f'pedal layout {layout.source}: {", ".join(layout.names)}')

    def _create_endpoints(self, layout) -> None:
        self._pubs = {name: self.create_publisher(Joy, pedal_topic(name), EVENTS)
                      for name in layout.names}
        for foot in FOOT_NAMES:
            self.create_subscription(PoseStamped, foot_topic(foot),
                                     partial(self._on_foot, foot), LATEST)
        self._status_feet = {status_name(foot): foot for foot in FOOT_NAMES}
        self._click = self.create_publisher(String, CLICK_TOPIC, EVENTS)
        self._image = self.create_publisher(Image, MINIMAP_IMAGE_TOPIC, STREAM)
        self._markers = self.create_publisher(MarkerArray, MINIMAP_MARKERS_TOPIC, STREAM)
        self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, EVENTS)
        self.create_service(Trigger, '~/calibrate_floor', self._on_calibrate)

    # ----- inputs -------------------------------------------------------------------
    def _now_s(self) -> float:
        return self._steady.now().nanoseconds * 1e-9

    def _on_foot(self, foot: str, msg: PoseStamped) -> None:
        try:
            x, y, z = pose_in_frame(msg, CONSOLE_FRAME)[:3, 3]
            events = self._core.update_foot(foot, self._now_s(), x, y, z)
        except ValueError as err:
            refusal_log(self).refused(foot_topic(foot), str(err))
            return
        self._publish_events(events)

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            foot = self._status_feet.get(status.name)
            if foot is not None and status.level not in _KNOWN_LEVELS:
                refusal_log(self).refused('/diagnostics', f'{status.name!r}: level '
                                          f'{status.level!r} is not OK, WARN, ERROR or STALE')
            elif foot is not None:
                usable = status.level in _USABLE_LEVELS
                self._publish_events(
                    self._core.set_foot_health(foot, self._now_s(), usable, status.message))

    def _watchdog(self) -> None:
        self._publish_events(self._core.tick(self._now_s()))

    def _on_calibrate(self, request: Trigger.Request, response: Trigger.Response):
        try:
            floors = self._core.calibrate_floor(self._now_s())
        except CalibrationError as err:
            response.success, response.message = False, str(err)
            self.get_logger().warn(str(err))
            return response
        response.success = True
        response.message = 'floor at ' + ', '.join(
            f'{foot} z = {z:.4f} m' for foot, z in floors.items())
        self.get_logger().info(f'calibrated: {response.message}')
        return response

    # ----- parameters ---------------------------------------------------------------
    def _core_config(self, changes: dict, source: str) -> DetectorConfig:
        params = {name: self.get_parameter(name).value for name in _CORE_PARAMS}
        params.update({k: v for k, v in changes.items() if k in _CORE_PARAMS})
        return detector_config(params, source=source)

    def _validate_parameters(self, parameters) -> SetParametersResult:
        changes = {p.name: p.value for p in parameters}
        try:
            if 'pedal_block_offset' in changes:
                parse_block_offset(changes['pedal_block_offset'])
            self._core_config(changes, 'parameter update')
        except ConfigError as err:
            return SetParametersResult(successful=False, reason=str(err))
        return SetParametersResult(successful=True)

    def _apply_parameters(self, parameters) -> None:
        names = {p.name for p in parameters}
        if 'pedal_block_offset' in names:
            offset = parse_block_offset(self.get_parameter('pedal_block_offset').value)
            self._core.set_block_offset(*offset)
            self.get_logger().info(f'pedal block offset now {offset} m')
        if names & set(_CORE_PARAMS):
            self._core.configure(self._core_config({}, 'parameters'))

    # ----- outputs ------------------------------------------------------------------
    def _publish_events(self, events: list[PedalEvent]) -> None:
        for event in events:
            self.get_logger().info(f'{event.pedal} = {int(event.value)} '
                                   f'({event.foot} foot: {event.reason})')
            self._publish(event.pedal, int(event.value))
            if event.value is PedalValue.PRESSED:
                self._click.publish(String(data=event.pedal))

    def _publish_all(self) -> None:
        for name, value in self._core.values().items():
            self._publish(name, value)

    def _publish_minimap(self) -> None:
        pressed = self._core.values()
        feet = {foot: self._core.foot_view(foot) for foot in FOOT_NAMES}
        stamp = self.get_clock().now().to_msg()
        self._image.publish(rgb_image(self._minimap.render(pressed, feet), stamp, CONSOLE_FRAME))
        scene = self._minimap.scene(pressed, feet, self._core.block_offset_m,
                                    self._core.floors())
        self._markers.publish(marker_array(scene, stamp))

    def _publish(self, name: str, value: int) -> None:
        msg = Joy()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.buttons = [value]
        self._pubs[name].publish(msg)


def main(args=None):
    sys.exit(run_node(PedalDetectorNode, args))


if __name__ == '__main__':
    main()

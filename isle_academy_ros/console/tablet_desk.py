"""The bridge's side of the console tablet: carries its commands out on the nodes
(parameter updates of master_input and pedal_detector, the floor calibration service) and
publishes what they confirmed, read back every second, on ``/console/tablet/state``. The
decisions are :mod:`.tablet`'s; this is their wiring to rclpy.
"""
from __future__ import annotations

import time
from functools import partial

from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.node import Node
from rclpy.parameter import Parameter, parameter_value_to_python
from std_msgs.msg import String
from std_srvs.srv import Trigger

from isle_academy_ros.console.tablet import (BLOCK_PARAMETER, FLOOR_SERVICE, PEDAL_NODE,
                                             TABLET_STATE_TOPIC, VIEWER_NODE, VIEWER_PARAMETER,
                                             SetParameter, Tablet, TabletRefused)
from isle_academy_ros.console.validation import TabletInput
from isle_academy_ros.interfaces.events import TELEOP_STATES
from isle_academy_ros.robot.arms import MASTERS, PSM_ARMS
from isle_academy_ros.shell import qos as qos_profiles
from isle_academy_ros.shell.refusals import refusal_log

__all__ = ['TabletDesk', 'TABLET_ANSWER_S']

#: A tablet command not answered within this is reported as failed (s).
TABLET_ANSWER_S = 5.0


class TabletDesk:
    """Carries the tablet's commands out and publishes what the nodes confirmed (read back
    from them every second) on ``/console/tablet/state``."""

    def __init__(self, node: Node, pedals_from_feet: bool) -> None:
        self.node = node
        self.tablet = Tablet(pedals_from_feet)
        self.teleop: dict[str, str] = {}
        self.pending: tuple[float, str] | None = None
        self.reading: set[str] = set()
        self.pub = node.create_publisher(String, TABLET_STATE_TOPIC, qos_profiles.LATCHED)
        for pair in (f'{mtm}_{psm}' for mtm in MASTERS for psm in PSM_ARMS):
            node.create_subscription(String, f'/{pair}/current_state',
                                     partial(self._on_teleop, pair), qos_profiles.LATCHED)
        names = (VIEWER_NODE, PEDAL_NODE) if pedals_from_feet else (VIEWER_NODE,)
        self.setters = {n: node.create_client(SetParameters, f'/{n}/set_parameters')
                        for n in names}
        self.getters = {n: node.create_client(GetParameters, f'/{n}/get_parameters')
                        for n in names}
        self.floor = node.create_client(Trigger, FLOOR_SERVICE)
        node.create_timer(1.0, self._tick)
        self._publish()

    def _on_teleop(self, pair: str, msg: String) -> None:
        if msg.data not in TELEOP_STATES:
            refusal_log(self.node).refused(f'/{pair}/current_state', f'{msg.data[:40]!r} is '
                                           f'not one of {", ".join(TELEOP_STATES)}')
            return
        self.teleop[pair] = msg.data
        before, self.tablet = self.tablet, self.tablet.teleop(self.teleop)
        if self.tablet.following != before.following:
            self._publish()

    def _publish(self) -> None:
        self.pub.publish(String(data=self.tablet.to_json()))

    def _tick(self) -> None:
        if self.pending is not None and time.monotonic() - self.pending[0] > TABLET_ANSWER_S:
            self._done(self.pending[1], False, 'no answer within '
                       f'{TABLET_ANSWER_S:g} s', None)
        wanted = {VIEWER_NODE: VIEWER_PARAMETER, PEDAL_NODE: BLOCK_PARAMETER}
        for name, client in self.getters.items():
            if name not in self.reading and client.service_is_ready():
                self.reading.add(name)
                client.call_async(GetParameters.Request(names=[wanted[name]])) \
                    .add_done_callback(partial(self._on_read, name, wanted[name]))

    def _on_read(self, node_name: str, name: str, future) -> None:
        self.reading.discard(node_name)
        response = future.result()
        if response is None or len(response.values) != 1:
            return
        value = parameter_value_to_python(response.values[0])
        if isinstance(value, (list, tuple)) and len(value) == 3:
            before = self.tablet
            self.tablet = self.tablet.reported(node_name, name, value)
            if self.tablet != before:
                self._publish()

    def command(self, value: TabletInput) -> None:
        if self.pending is not None:
            return self._refused(value.text, 'busy: the last tablet command has no answer yet')
        try:
            request = self.tablet.request(value.command, self.teleop)
        except TabletRefused as err:
            return self._refused(value.text, str(err))
        if isinstance(request, SetParameter):
            client = self.setters[request.node]
            message = SetParameters.Request(parameters=[Parameter(
                request.name, Parameter.Type.DOUBLE_ARRAY, list(request.value)
            ).to_parameter_msg()])
            server = request.node
        else:
            client, message, server = self.floor, Trigger.Request(), request.service
        if not client.service_is_ready():
            return self._refused(value.text, f'{server} is not running')
        self.pending = (time.monotonic(), value.text)
        client.call_async(message).add_done_callback(
            partial(self._on_answer, value.text, request))

    def _on_answer(self, text: str, request, future) -> None:
        response = future.result()
        if isinstance(request, SetParameter):
            result = response.results[0] if response and response.results else None
            ok = bool(result and result.successful)
            message = (f'{request.node} {request.name} = {list(request.value)}' if ok
                       else (result.reason if result else 'no result'))
        else:
            ok, message = bool(response and response.success), (response.message
                                                                if response else 'no result')
        self._done(text, ok, message, request)

    def _done(self, text: str, ok: bool, message: str, request) -> None:
        if self.pending is None or self.pending[1] != text:
            return
        self.pending = None
        if request is None:
            self.tablet = self.tablet.refused(text, message)
        else:
            self.tablet = self.tablet.confirmed(request, ok, message, text)
        log = self.node.get_logger()
        (log.info if ok else log.warning)(f'tablet {text!r}: {message}')
        self._publish()

    def _refused(self, text: str, reason: str) -> None:
        self.node.get_logger().warning(f'tablet {text!r} refused: {reason}',
                                       throttle_duration_sec=1.0)
        self.tablet = self.tablet.refused(text, reason)
        self._publish()

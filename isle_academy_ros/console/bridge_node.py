"""bridge: browsers ↔ the graph over the Foxglove WebSocket protocol (foxglove-sdk).

Display topics are forwarded as CDR (``ros2msg`` schemas) at most at their rate in
``policy.DISPLAY_TOPICS``; browser input on the allow-list of ``policy.input_topics`` is
checked by ``core.BridgeCore`` and published stamped with this node's clock. The page,
its files and the WebSocket sit behind ``front.FrontDoor`` and the per-run token. The
tablet's commands (``console.tablet``) are carried out here, as parameter updates of
master_input and pedal_detector and the floor calibration service.
"""
from __future__ import annotations

import json
import os
import subprocess
import threading
import time
from functools import partial
from pathlib import Path

import foxglove
from foxglove.websocket import Capability
from geometry_msgs.msg import PoseStamped
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.node import Node
from rclpy.parameter import Parameter, parameter_value_to_python
from sensor_msgs.msg import JointState, Joy
from std_msgs.msg import Float64, String
from std_srvs.srv import Trigger

from isle_academy_ros.interfaces.events import TELEOP_STATES
from isle_academy_ros.interfaces.scene import Scene
from isle_academy_ros.config import ConfigError, share_path
from isle_academy_ros.console.access import new_token
from isle_academy_ros.console.core import Accepted, BridgeCore, Refused
from isle_academy_ros.console.front import FrontConfig, FrontDoor
from isle_academy_ros.console.limits import LatestSlots, Throttle
from isle_academy_ros.console.policy import (DISPLAY_TOPICS, PROP_POSE_RATE_HZ,
                                             DisplayTopic, InputKind, prop_pose_topic)
from isle_academy_ros.console.setup_data import console_setup
from isle_academy_ros.console.tablet import (BLOCK_PARAMETER, FLOOR_SERVICE, PEDAL_NODE,
                                             TABLET_STATE_TOPIC, VIEWER_NODE, VIEWER_PARAMETER,
                                             SetParameter, Tablet, TabletRefused)
from isle_academy_ros.console.validation import (CommandInput, GripperInput, JoyInput,
                                                 PedalInput, PoseInput, ScaleInput, TabletInput)
from isle_academy_ros.pedals.trackers import PARAMETER_DEFAULTS as TRACKER_DEFAULTS
from isle_academy_ros.robot.arms import MASTERS, PSM_ARMS
from isle_academy_ros.recording.definitions import DefinitionCache
from isle_academy_ros.shell import qos as qos_profiles
from isle_academy_ros.shell.corridor_edge import received
from isle_academy_ros.shell.node_main import run_node
from isle_academy_ros.shell.refusals import refusal_log

__all__ = ['BridgeNode', 'main']

def _web_dir() -> Path:
    """The page: beside this module in a checkout, else under share/ (colcon install)."""
    here = Path(__file__).resolve().parent / 'web'
    return here if (here / 'dist' / 'app.js').is_file() else share_path('web')


WEB_DIR = _web_dir()
REFUSALS_TOPIC = '/console/bridge/refusals'
STREAM_MIN_INTERVAL_S = 0.005
_STREAMED = (InputKind.VR_POSE, InputKind.VR_JOY, InputKind.MASTER_POSE, InputKind.GRIPPER,
             InputKind.TRACKER_POSE)
#: A tablet command not answered within this is reported as failed (s).
TABLET_ANSWER_S = 5.0


_INPUT_TYPES = {
    InputKind.VR_POSE: (PoseStamped, qos_profiles.STREAM),
    InputKind.MASTER_POSE: (PoseStamped, qos_profiles.STREAM),
    InputKind.VR_JOY: (Joy, qos_profiles.STREAM),
    InputKind.GRIPPER: (JointState, qos_profiles.STREAM),
    InputKind.PEDAL: (Joy, qos_profiles.EVENTS),
    InputKind.COMMAND: (String, qos_profiles.EVENTS),
    InputKind.SCALE: (Float64, qos_profiles.EVENTS),
    InputKind.TRACKER_POSE: (PoseStamped, qos_profiles.STREAM),
}


class _TabletDesk:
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
                                     partial(self._on_teleop, pair), qos_profiles.EVENTS)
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


class _Listener(foxglove.websocket.ServerListener):
    def __init__(self, node: 'BridgeNode') -> None:
        self.node = node

    def on_subscribe(self, client, channel) -> None:
        self.node.on_subscribe(channel.topic)

    def on_unsubscribe(self, client, channel) -> None:
        self.node.on_unsubscribe(client.id)

    def on_client_advertise(self, client, channel) -> None:
        self.node.on_advertise(client.id, channel)

    def on_client_unadvertise(self, client, client_channel_id) -> None:
        self.node.on_unadvertise(client.id, client_channel_id)

    def on_message_data(self, client, client_channel_id, data) -> None:
        self.node.on_client_message(client.id, client_channel_id, bytes(data))


class _Forward:
    """One display topic: its Foxglove channel, throttle and (when latched) last message."""

    def __init__(self, topic: DisplayTopic, definitions: DefinitionCache) -> None:
        self.topic = topic
        schema = foxglove.Schema(name=topic.ros_type, encoding='ros2msg',
                                 data=definitions.full_text(topic.ros_type).encode())
        self.channel = foxglove.Channel(topic.topic, message_encoding='cdr', schema=schema)
        self.throttle = Throttle(topic.max_rate_hz)
        self.latched = topic.qos in ('LATCHED', 'EVENT_LOG')
        self.last: bytes | None = None
        self.lock = threading.Lock()
        self.forwarded = 0

    def offer(self, data: bytes) -> None:
        now = time.monotonic()
        with self.lock:
            if self.latched:
                self.last = data
            if not self.throttle.allow(now):
                return
            self.forwarded += 1
        self.channel.log(data, log_time=time.time_ns())

    def replay_last(self) -> None:
        with self.lock:
            data = self.last if self.topic.qos == 'LATCHED' else None
        if data is not None:
            self.channel.log(data, log_time=time.time_ns())


class BridgeNode(Node):
    def __init__(self) -> None:
        super().__init__('bridge')
        self.declare_parameter('host', '127.0.0.1')
        self.declare_parameter('port', 8780)
        self.declare_parameter('token', '')
        self.declare_parameter('https', False)
        self.declare_parameter('cert_dir', '')
        self.declare_parameter('url_file', '')
        self.declare_parameter('pedals_from', 'page')
        for foot in ('left', 'right'):
            self.declare_parameter(f'{foot}_tracker_id', TRACKER_DEFAULTS[f'{foot}_tracker_id'])
        host = str(self.get_parameter('host').value)
        port = int(self.get_parameter('port').value)
        token = str(self.get_parameter('token').value) or new_token()
        dist = WEB_DIR / 'dist'
        if not (dist / 'app.js').is_file():
            raise ConfigError(f'{dist}/app.js is missing: build the page with `make console-web`')
        pedals_from = str(self.get_parameter('pedals_from').value)
        if pedals_from not in ('page', 'feet'):
            raise ConfigError(f"bridge: parameter 'pedals_from': 'page' or 'feet', got "
                              f'{pedals_from!r}')
        trackers = [str(self.get_parameter(f'{f}_tracker_id').value) for f in ('left', 'right')]
        self._core = BridgeCore.for_console(trackers, pedals_from == 'feet')
        self._core_lock = threading.Lock()
        self._refusal_log: dict[tuple[str, str], float] = {}
        self._input_pubs: dict[str, object] = {}
        self._forwards: dict[str, _Forward] = {}
        self._definitions = DefinitionCache()
        # Streamed input (poses, triggers, grippers) at most every 5 ms per topic, latest
        # wins; pedals and commands pass one by one.
        self._slots = LatestSlots(STREAM_MIN_INTERVAL_S)
        self.create_timer(0.01, self._flush_slots)
        self._refusal_pub = self.create_publisher(String, REFUSALS_TOPIC, qos_profiles.EVENTS)
        # Every input publisher up front: one made at a browser's first message would lose
        # it (and the menu's start command) while DDS matches it with the subscribers.
        for entry in self._core.inputs.values():
            if entry.kind in _INPUT_TYPES:
                msg_type, profile = _INPUT_TYPES[entry.kind]
                self._publisher(entry.topic, msg_type, profile)
        self._tablet = _TabletDesk(self, pedals_from == 'feet')
        self._publisher('/footpedals/click', String, qos_profiles.EVENTS)
        for topic in DISPLAY_TOPICS:
            self._forward(topic)
        self.create_subscription(String, '/scenario/scene', self._on_scene, qos_profiles.LATCHED)
        self._server = foxglove.start_server(
            name='isle_academy_ros console', host='127.0.0.1', port=0,
            capabilities=[Capability.ClientPublish], supported_encodings=['json'],
            server_listener=_Listener(self))
        tls = self._tls_context() if self.get_parameter('https').value else None
        setup = console_setup(share_path('config', 'cart.yaml'),
                              share_path('config', 'pedals.yaml'), pedals_from == 'feet')
        self._front = FrontDoor(FrontConfig(
            host=host, port=port, token=token, upstream_port=self._server.port,
            index_html=WEB_DIR / 'index.html',
            roots={'/static/': dist, '/urdf/': share_path('urdf'),
                   '/sounds/': share_path('sounds'),
                   '/meshes/': share_path('config', 'scenarios', 'meshes')},
            documents={'/console/setup.json': lambda: setup}, tls=tls),
            log=lambda text: self.get_logger().warning(text))
        self._front.start()
        scheme = 'https' if tls else 'http'
        self.url = f'{scheme}://{host}:{self._front.port}/?token={token}'
        self.get_logger().info(f'web console at {self.url} (Foxglove protocol on '
                               f'{scheme.replace("http", "ws")}://{host}:{self._front.port}'
                               f'/ws?token=...; foxglove-sdk itself on loopback port '
                               f'{self._server.port}, unauthenticated, never given out)')
        print(f'[bridge] open the console: {self.url}', flush=True)
        url_file = str(self.get_parameter('url_file').value)
        if url_file:
            fd = os.open(url_file, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
            with os.fdopen(fd, 'w', encoding='utf-8') as out:
                out.write(self.url + '\n')

    # ---- display streams ----
    def _forward(self, topic: DisplayTopic) -> None:
        if topic.topic in self._forwards:
            return
        forward = _Forward(topic, self._definitions)
        self._forwards[topic.topic] = forward
        msg_type = _message_class(topic.ros_type)
        self.create_subscription(msg_type, topic.topic, forward.offer,
                                 getattr(qos_profiles, topic.qos), raw=True)

    def _on_scene(self, msg: String) -> None:
        scene = received(self, Scene, msg, '/scenario/scene')
        if scene is None:
            return
        for prop in scene.props:
            if prop.movable:
                self._forward(DisplayTopic(prop_pose_topic(prop.name),
                                           'geometry_msgs/msg/PoseStamped', 'STREAM',
                                           PROP_POSE_RATE_HZ))

    def on_subscribe(self, topic: str) -> None:
        forward = self._forwards.get(topic)
        if forward is not None:
            forward.replay_last()

    def on_unsubscribe(self, client_id: int) -> None:
        pass   # a client that leaves is seen by its channels going away

    # ---- browser input ----
    def on_advertise(self, client_id: int, channel) -> None:
        with self._core_lock:
            refused = self._core.advertise(client_id, channel.id, channel.topic,
                                           channel.encoding, channel.schema_name)
        if refused is not None:
            self._refuse(refused)

    def on_unadvertise(self, client_id: int, channel_id: int) -> None:
        with self._core_lock:
            self._core.unadvertise(client_id, channel_id)
            if not any(k[0] == client_id for k in self._core._channels):
                self._core.client_left(client_id)

    def on_client_message(self, client_id: int, channel_id: int, data: bytes) -> None:
        with self._core_lock:
            decision = self._core.message(client_id, channel_id, data, time.monotonic())
        if isinstance(decision, Refused):
            self._refuse(decision)
            return
        if decision.entry.kind in _STREAMED:
            with self._core_lock:
                decision = self._slots.offer(decision.entry.topic, decision, time.monotonic())
            if decision is None:
                return
        self._publish(decision)

    def _flush_slots(self) -> None:
        with self._core_lock:
            due = self._slots.due(time.monotonic())
        for decision in due:
            self._publish(decision)

    def _refuse(self, refused: Refused) -> None:
        now = time.monotonic()
        key = (refused.topic, refused.reason.split(' (')[0][:60])
        self._refusal_pub.publish(String(data=json.dumps(
            {'client': refused.client_id, 'topic': refused.topic, 'reason': refused.reason})))
        if now - self._refusal_log.get(key, -10.0) >= 1.0:
            self._refusal_log[key] = now
            self.get_logger().warning(f'refused from browser {refused.client_id} on '
                                      f'{refused.topic}: {refused.reason}')

    def _publisher(self, topic: str, msg_type, profile):
        pub = self._input_pubs.get(topic)
        if pub is None:
            pub = self._input_pubs[topic] = self.create_publisher(msg_type, topic, profile)
        return pub

    def _publish(self, accepted: Accepted) -> None:
        entry, value = accepted.entry, accepted.value
        stamp = self.get_clock().now().to_msg()
        if isinstance(value, PoseInput):
            msg = PoseStamped()
            msg.header.stamp, msg.header.frame_id = stamp, entry.frame_id
            p, q = value.position_m, value.orientation_xyzw
            msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = p
            (msg.pose.orientation.x, msg.pose.orientation.y, msg.pose.orientation.z,
             msg.pose.orientation.w) = q
            self._publisher(entry.topic, PoseStamped, qos_profiles.STREAM).publish(msg)
        elif isinstance(value, GripperInput):
            msg = JointState(name=['gripper'], position=[value.opening_rad])
            msg.header.stamp = stamp
            self._publisher(entry.topic, JointState, qos_profiles.STREAM).publish(msg)
        elif isinstance(value, PedalInput):
            msg = Joy(axes=[], buttons=[value.value])
            msg.header.stamp = stamp
            self._publisher(entry.topic, Joy, qos_profiles.EVENTS).publish(msg)
            if accepted.click:
                self._publisher('/footpedals/click', String, qos_profiles.EVENTS).publish(
                    String(data=accepted.click))
        elif isinstance(value, JoyInput) and entry.kind is InputKind.VR_JOY:
            msg = Joy(axes=list(value.axes), buttons=list(value.buttons))
            msg.header.stamp = stamp
            self._publisher(entry.topic, Joy, qos_profiles.STREAM).publish(msg)
        elif isinstance(value, ScaleInput):
            self._publisher(entry.topic, Float64, qos_profiles.EVENTS).publish(
                Float64(data=value.scale))
        elif isinstance(value, TabletInput):
            self._tablet.command(value)
        elif isinstance(value, CommandInput):
            self._publisher(entry.topic, String, qos_profiles.EVENTS).publish(
                String(data=f'start {value.scenario}'))

    def _tls_context(self):
        import ssl
        folder = Path(str(self.get_parameter('cert_dir').value)
                      or Path.home() / '.cache' / 'isle_academy_ros' / 'console_tls')
        cert, key = ensure_self_signed(folder)
        context = ssl.SSLContext(ssl.PROTOCOL_TLS_SERVER)
        context.load_cert_chain(cert, key)
        return context

    def close(self) -> None:
        self._front.stop()
        self._server.stop()


def ensure_self_signed(folder: Path) -> tuple[Path, Path]:
    """A self-signed certificate for this machine in ``folder`` (made with openssl on first
    use, kept after): ``(cert.pem, key.pem)``."""
    cert, key = folder / 'cert.pem', folder / 'key.pem'
    if cert.is_file() and key.is_file():
        return cert, key
    folder.mkdir(parents=True, exist_ok=True)
    os.chmod(folder, 0o700)
    try:
        subprocess.run(['openssl', 'req', '-x509', '-newkey', 'rsa:2048', '-nodes', '-days',
                        '825', '-subj', '/CN=isle-academy-console', '-addext',
                        'subjectAltName=DNS:localhost,IP:127.0.0.1', '-keyout', str(key),
                        '-out', str(cert)], check=True, capture_output=True)
    except FileNotFoundError as err:
        raise ConfigError(f'could not make a self-signed certificate in {folder}: no '
                          f'openssl command (Debian package openssl; `make system-deps`)') \
            from err
    except (OSError, subprocess.CalledProcessError) as err:
        raise ConfigError(f'could not make a self-signed certificate in {folder}: {err}') \
            from err
    return cert, key


def _message_class(ros_type: str):
    import importlib
    package, _, name = ros_type.split('/')
    return getattr(importlib.import_module(f'{package}.msg'), name)


def main(args=None) -> None:
    raise SystemExit(run_node(BridgeNode, args))


if __name__ == '__main__':
    main()

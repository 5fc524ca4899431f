"""bridge: browsers ↔ the graph over the Foxglove WebSocket protocol (foxglove-sdk).

Display topics are forwarded as CDR (``ros2msg`` schemas) at most at their rate in
``policy.DISPLAY_TOPICS``; browser input on the allow-list of ``policy.input_topics`` is
checked by ``core.BridgeCore`` and published stamped with this node's clock. The page,
its files and the WebSocket sit behind ``front.FrontDoor`` and the per-run token. The
tablet's commands (``console.tablet``) are carried out by ``console.tablet_desk``, as
parameter updates of master_input and pedal_detector and the floor calibration service.
"""
from __future__ import annotations

import json
import sys
import threading
import time
from pathlib import Path

import foxglove
from foxglove.websocket import Capability
from geometry_msgs.msg import PoseStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState, Joy
from std_msgs.msg import Float64, String

from isle_academy_ros.interfaces.scene import Scene
from isle_academy_ros.config import ConfigError, share_path
from isle_academy_ros.console.access import new_token
from isle_academy_ros.console.core import Accepted, BridgeCore, Refused
from isle_academy_ros.console.front import FrontConfig, FrontDoor
from isle_academy_ros.console.limits import LatestSlots, Throttle
from isle_academy_ros.console.policy import (DISPLAY_TOPICS, PROP_POSE_RATE_HZ,
                                             DisplayTopic, InputKind, prop_pose_topic)
from isle_academy_ros.console.setup_data import console_setup
from isle_academy_ros.console.tablet_desk import TabletDesk
from isle_academy_ros.console.tls import DEFAULT_CERT_DIR, server_context
from isle_academy_ros.console.validation import (CommandInput, GripperInput, JoyInput,
                                                 PedalInput, PoseInput, ScaleInput, TabletInput)
from isle_academy_ros.files import write_atomically
from isle_academy_ros.pedals.trackers import PARAMETER_DEFAULTS as TRACKER_DEFAULTS
from isle_academy_ros.recording.definitions import DefinitionCache
from isle_academy_ros.shell import qos as qos_profiles
from isle_academy_ros.shell.corridor_edge import received
from isle_academy_ros.shell.node_main import run_node

__all__ = ['BridgeNode', 'INPUT_PUBLISHERS', 'main']

def _web_dir() -> Path:
    """The page: beside this module in a checkout, else under share/ (colcon install)."""
    here = Path(__file__).resolve().parent / 'web'
    return here if (here / 'dist' / 'app.js').is_file() else share_path('web')


WEB_DIR = _web_dir()
REFUSALS_TOPIC = '/console/bridge/refusals'
STREAM_MIN_INTERVAL_S = 0.005
#: Every latched display topic's last message is sent again this often (s). A browser that
#: falls behind loses the oldest messages queued for it (foxglove-sdk's per-client
#: backlog), a one-off state change among them; the refresh makes it catch up.
STATE_REFRESH_S = 2.0
_STREAMED = (InputKind.VR_POSE, InputKind.VR_JOY, InputKind.MASTER_POSE, InputKind.GRIPPER,
             InputKind.TRACKER_POSE)


#: (message class, QoS) of the publisher of each kind of browser input. The masters are
#: scored streams and keep SCORED_STREAM's history: with STREAM's 10, a busy recorder or
#: analytics loses samples the other one got, and the live score and the bag's differ
#: (seen in CI: 5 mm of master path).
INPUT_PUBLISHERS = {
    InputKind.VR_POSE: (PoseStamped, qos_profiles.STREAM),
    InputKind.MASTER_POSE: (PoseStamped, qos_profiles.SCORED_STREAM),
    InputKind.VR_JOY: (Joy, qos_profiles.STREAM),
    InputKind.GRIPPER: (JointState, qos_profiles.STREAM),
    InputKind.PEDAL: (Joy, qos_profiles.EVENTS),
    InputKind.COMMAND: (String, qos_profiles.EVENTS),
    InputKind.SCALE: (Float64, qos_profiles.EVENTS),
    InputKind.TRACKER_POSE: (PoseStamped, qos_profiles.STREAM),
}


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
    def __init__(self, **options) -> None:
        super().__init__('bridge', **options)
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
        self._replays: set[str] = set()     # topics a browser subscribed to, to replay
        self.create_timer(0.01, self._flush_slots)
        self._refusal_pub = self.create_publisher(String, REFUSALS_TOPIC, qos_profiles.EVENTS)
        # Every input publisher up front: one made at a browser's first message would lose
        # it (and the menu's start command) while DDS matches it with the subscribers.
        for entry in self._core.inputs.values():
            if entry.kind in INPUT_PUBLISHERS:
                self._publisher(entry.topic, *INPUT_PUBLISHERS[entry.kind])
        self._tablet = TabletDesk(self, pedals_from == 'feet')
        self._publisher('/footpedals/click', String, qos_profiles.EVENTS)
        for topic in DISPLAY_TOPICS:
            self._forward(topic)
        self.create_timer(STATE_REFRESH_S, self._refresh_state)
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
            # In one step: bringup and the tests read the file as soon as it exists.
            write_atomically(url_file, self.url + '\n', mode=0o600)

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
        # Replayed from the executor, not here: logging on a channel from inside
        # foxglove-sdk's subscribe callback can stall that client's connection for good
        # (seen: a page got its first 75 messages, then nothing).
        with self._core_lock:
            self._replays.add(topic)

    def _refresh_state(self) -> None:
        for forward in list(self._forwards.values()):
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
        if not self.context.ok():
            return      # stopping: a browser still sending has nobody to publish to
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
            replays, self._replays = self._replays, set()
        for topic in replays:
            forward = self._forwards.get(topic)
            if forward is not None:
                forward.replay_last()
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
        pub = self._input_pubs.get(entry.topic)  # made up front (see __init__); the
        # tablet's commands have none: the tablet desk answers them
        stamp = self.get_clock().now().to_msg()
        if isinstance(value, PoseInput):
            msg = PoseStamped()
            msg.header.stamp, msg.header.frame_id = stamp, entry.frame_id
            p, q = value.position_m, value.orientation_xyzw
            msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = p
            (msg.pose.orientation.x, msg.pose.orientation.y, msg.pose.orientation.z,
             msg.pose.orientation.w) = q
            pub.publish(msg)
        elif isinstance(value, GripperInput):
            msg = JointState(name=['gripper'], position=[value.opening_rad])
            msg.header.stamp = stamp
            pub.publish(msg)
        elif isinstance(value, PedalInput):
            msg = Joy(axes=[], buttons=[value.value])
            msg.header.stamp = stamp
            pub.publish(msg)
            if accepted.click:
                self._input_pubs['/footpedals/click'].publish(String(data=accepted.click))
        elif isinstance(value, JoyInput) and entry.kind is InputKind.VR_JOY:
            msg = Joy(axes=list(value.axes), buttons=list(value.buttons))
            msg.header.stamp = stamp
            pub.publish(msg)
        elif isinstance(value, ScaleInput):
            pub.publish(Float64(data=value.scale))
        elif isinstance(value, TabletInput):
            self._tablet.command(value)
        elif isinstance(value, CommandInput):
            pub.publish(String(data=f'start {value.scenario}'))

    def _tls_context(self):
        return server_context(Path(str(self.get_parameter('cert_dir').value)
                                   or DEFAULT_CERT_DIR))

    def close(self) -> None:
        self._front.stop()
        self._server.stop()


def _message_class(ros_type: str):
    import importlib
    package, _, name = ros_type.split('/')
    return getattr(importlib.import_module(f'{package}.msg'), name)


#: How often (s) a thread holding the GIL hands it to one waiting. foxglove-sdk calls
#: ``on_message_data`` once per browser message from its own threads, each call waiting
#: for the GIL while the executor forwards the display streams; at Python's 5 ms default
#: the page's input messages (330 a second then, about 140 since) could wait longer than
#: they arrive apart, and its stream backed up for seconds (a clutch press seen 60 s late
#: in a fresh-clone run).
GIL_SWITCH_INTERVAL_S = 0.0005


def main(args=None) -> None:
    sys.setswitchinterval(GIL_SWITCH_INTERVAL_S)
    raise SystemExit(run_node(BridgeNode, args))


if __name__ == '__main__':
    main()

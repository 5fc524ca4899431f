"""scenario_manager: runs a scenario from its YAML and judges it from simulated contacts.

Publishes (latched unless noted): ``/scenario/list`` (the menu: every scenario file with
its title, or the error that keeps it from loading), ``/scenario/definition``
(the whole scenario as JSON, so a bag alone can be re-scored), ``/scenario/scene`` (props
in ``world`` for arm_sim), ``/scenario/status`` (JSON, also at ``status_rate_hz``),
``/scenario/instruction`` (text), ``/scenario/events`` (JSON, the run's event log: kept
for late subscribers).
Subscribes ``/scenario/command`` (``start [name]`` | ``abort [reason]``), ``/sim/events``, the
pedals it judges (``/footpedals/<name>`` for the clutch, the arm switch and the energy
pedals), the scope in use (``/ECM/scope``) and,
only while the run needs it (between repetitions, when the next one waits for the tip to
clear it; during a step that judges which way the jaws point), the
instrument's tip pose (``/<PSM>/measured_cp`` in ECM_tip with ``/ECM/measured_cp``): two
250 Hz streams the rest of the run has no use for. While a step asks to centre the
camera on a prop, ``/ECM/measured_cp`` is sampled at ``camera_check_rate_hz``.
"""
import json
import sys
from dataclasses import replace
from pathlib import Path

from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import Joy
from std_msgs.msg import String

from isle_academy_ros.config import ConfigError, ParameterError, share_path
from isle_academy_ros.geometry.frames import ECM_TIP, WORLD
from isle_academy_ros.pedals.layout import pedal_topic
from isle_academy_ros.interfaces.codec import to_text
from isle_academy_ros.interfaces.events import SimEvent
from isle_academy_ros.scenarios.definition import definition_to_json, list_scenarios, \
    load_scenario, scenario_menu, scenario_path
from isle_academy_ros.scenarios.session import CAMERA_CHECK_RATE_HZ, JUDGED_PEDALS, \
    STATUS_RATE_HZ, TERMINAL_STATES, WAITING, ScenarioSession
from isle_academy_ros.shell.graph_node import GraphNode
from isle_academy_ros.shell.messages import pedal_value, pose_in_frame
from isle_academy_ros.shell.node_main import run_node
from isle_academy_ros.shell.parameters import Parameter, declare_parameters, \
    existing_directory, non_negative, optional, positive, required
from isle_academy_ros.shell.polled import Polled, never_called, take_latest
from isle_academy_ros.shell.corridor_edge import received
from isle_academy_ros.shell.qos import EVENTS, EVENT_LOG, LATCHED, LATEST, STREAM
from isle_academy_ros.shell.refusals import refusal_log

__all__ = ['ScenarioManager', 'PARAMETERS', 'main']

#: An abort's reason (the run's final says it) is cut to this length.
MAX_ABORT_REASON_CHARS = 200

PARAMETERS = (
    Parameter('scenario_dir', '', optional(existing_directory)),
    Parameter('autostart', True),
    Parameter('status_rate_hz', STATUS_RATE_HZ, positive),
    Parameter('scenario', 'wrist_articulation_1', required),
    Parameter('camera_check_rate_hz', CAMERA_CHECK_RATE_HZ, positive),
    # > 0: overrides every scenario's own time limit (s on the node's clock)
    Parameter('time_limit_s', 0.0, non_negative),
)


class ScenarioManager(GraphNode):
    def __init__(self, **options):
        super().__init__('scenario_manager', **options)
        params = declare_parameters(self, PARAMETERS)
        self.directory = params['scenario_dir'] or str(share_path('config', 'scenarios'))
        self.autostart = params['autostart']
        self.time_limit_s = params['time_limit_s']
        self.session = self._first_session(params['scenario'])
        self._create_endpoints()
        self.create_timer(1.0 / params['camera_check_rate_hz'], self.check_camera)
        self.ecm_tip, self.tip_subs, self.tip_of = None, [], None
        self.published = {}
        self.definition_text = (None, '')
        self.pubs['list'].publish(String(data=json.dumps(scenario_menu(self.directory))))
        self.publish_all()
        self.create_timer(1.0 / params['status_rate_hz'], self.on_timer)
        self.started_by_autostart = False

    def _first_session(self, name):
        """The session of the ``scenario`` parameter; a scenario that is not in
        ``scenario_dir`` is a bad parameter (a file that does not load names the file)."""
        if not (Path(self.directory) / f'{name}.yaml').is_file():
            known = ', '.join(list_scenarios(self.directory)) or 'none'
            raise ParameterError(self.get_name(), 'scenario',
                                 f'no such scenario {name!r} in {self.directory} '
                                 f'(known: {known})')
        return self._load(name)

    def _create_endpoints(self):
        self.pubs = {topic: self.create_publisher(String, f'/scenario/{topic}', LATCHED)
                     for topic in ('list', 'definition', 'scene', 'status', 'instruction')}
        self.events_pub = self.create_publisher(String, '/scenario/events', EVENT_LOG)
        self.create_subscription(String, '/scenario/command', self.on_command, EVENTS)
        self.create_subscription(String, '/sim/events', self.on_sim_event, EVENTS)
        for pedal in JUDGED_PEDALS:
            self.create_subscription(Joy, pedal_topic(pedal),
                                     lambda m, name=pedal: self.on_pedal(name, m), EVENTS)
        self.create_subscription(String, '/ECM/scope', self.on_scope, LATCHED)
        self.camera_sub = self.create_subscription(
            PoseStamped, '/ECM/measured_cp', never_called, STREAM, callback_group=Polled())

    def _load(self, name):
        definition = load_scenario(scenario_path(name, self.directory))
        if self.time_limit_s > 0:
            definition = replace(definition, time_limit_s=float(self.time_limit_s))
        return ScenarioSession(definition)

    def now_ns(self):
        return self.get_clock().now().nanoseconds

    def emit(self, events):
        for event in events:
            self.events_pub.publish(String(data=to_text(event)))
            self.get_logger().info(f'{event.type} (repetition {event.repetition}/'
                                   f'{event.repetitions}, {event.elapsed_s:.1f} s)')
        if events:
            self.publish_all()
        self.follow_tip(self.session.needs_tip)

    def follow_tip(self, wanted):
        """Subscribe to the tip pose of the instrument judged now while it matters, and
        only then."""
        instrument = self.session.instrument
        if self.tip_subs and (not wanted or instrument != self.tip_of):
            for sub in self.tip_subs:
                self.destroy_subscription(sub)
            self.tip_subs, self.ecm_tip, self.tip_of = [], None, None
        if wanted and not self.tip_subs:
            self.tip_of = instrument
            self.tip_subs = [
                self.create_subscription(PoseStamped, '/ECM/measured_cp', self.on_ecm, LATEST),
                self.create_subscription(PoseStamped, f'/{instrument}/measured_cp',
                                         self.on_tip, LATEST)]

    def publish_all(self):
        """The latched topics, each only when it changed: arm_sim rebuilds the props on
        every scene it receives, so an unchanged scene must not be sent again."""
        definition = self.session.definition
        if self.definition_text[0] is not definition:   # frozen: encoded once per load
            self.definition_text = (definition, json.dumps(definition_to_json(definition)))
        for topic, text in (
                ('definition', self.definition_text[1]),
                ('scene', to_text(self.session.scene())),
                ('instruction', self.session.instruction())):
            if self.published.get(topic) != text:
                self.published[topic] = text
                self.pubs[topic].publish(String(data=text))
        self.publish_status()

    def publish_status(self):
        self.pubs['status'].publish(String(data=json.dumps(self.session.status(self.now_ns()))))

    def on_command(self, msg):
        words = msg.data.split()
        if not words:
            return
        if words[0] == 'start':
            if len(words) > 1 and words[1] != self.session.definition.name:
                if self.session.state not in (WAITING, *TERMINAL_STATES):
                    self.refuse('/scenario/command', 'a scenario is running; abort it first')
                    return
                try:
                    self.session = self._load(words[1])
                except ConfigError as err:
                    self.refuse('/scenario/command', str(err))
                    return
            elif self.session.state in TERMINAL_STATES:
                self.session = self._load(self.session.definition.name)
            self.emit(self.session.start(self.now_ns()))
        elif words[0] == 'abort':
            reason = ' '.join(words[1:])[:MAX_ABORT_REASON_CHARS] or 'aborted by command'
            self.emit(self.session.abort(self.now_ns(), reason))
        else:
            self.refuse('/scenario/command', f'unknown command {msg.data[:80]!r} '
                        '(start [name] | abort [reason])')

    def on_sim_event(self, msg):
        event = received(self, SimEvent, msg, '/sim/events')
        if event is None:
            return
        self.emit(self.session.on_contact(event, self.now_ns()))

    def refuse(self, topic, why):
        refusal_log(self).refused(topic, why)

    def pose(self, msg, topic, frame):
        """The 4×4 of a pose in ``frame``, or None (refused: NaN, not unit, other frame)."""
        try:
            return pose_in_frame(msg, frame)
        except ValueError as err:
            self.refuse(topic, str(err))
            return None

    def on_pedal(self, name, msg):
        try:
            value = pedal_value(msg)
        except ValueError as err:
            self.refuse(pedal_topic(name), str(err))
            return
        self.emit(self.session.on_pedal(name, value == 1, self.now_ns()))

    def on_scope(self, msg):
        try:
            degrees = int(msg.data.removesuffix('deg'))
        except ValueError:
            self.refuse('/ECM/scope', f'{msg.data[:40]!r} is not <degrees>deg')
            return
        self.emit(self.session.on_scope(degrees, self.now_ns()))

    def check_camera(self):
        msg = take_latest(self.camera_sub)
        step = self.session.step
        if msg is None or step is None or step.kind != 'centre':
            return
        camera = self.pose(msg, '/ECM/measured_cp', WORLD)
        if camera is not None:
            self.emit(self.session.on_camera_pose(camera, self.now_ns()))

    def on_ecm(self, msg):
        self.ecm_tip = self.pose(msg, '/ECM/measured_cp', WORLD)

    def on_tip(self, msg):
        tip = self.pose(msg, f'/{self.tip_of}/measured_cp', ECM_TIP)
        if self.ecm_tip is None or tip is None:
            return
        tip_world = self.ecm_tip @ tip
        self.emit(self.session.on_tip_pose(tip_world, self.now_ns()))

    def on_timer(self):
        if self.autostart and self.session.state == WAITING and not self.started_by_autostart:
            self.started_by_autostart = True
            self.emit(self.session.start(self.now_ns()))
        self.emit(self.session.tick(self.now_ns()))
        self.publish_status()


def main(args=None):
    sys.exit(run_node(ScenarioManager, args))

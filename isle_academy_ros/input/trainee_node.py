"""trainee: the emulated person and their VR devices.

Reads what a trainee would see (``/scenario/status`` with the awaited step and the
instrument it judges, ``/scenario/scene``, the live poses of movable props
``/sim/props/<name>/pose``, that instrument's tip ``/<PSM>/measured_cp`` and the camera
``/ECM/measured_cp`` with the scope in use ``/ECM/scope``, which instrument the right hand
drives ``/MTMR_<PSM>/following``, the pedals the mini-map shows pressed
``/footpedals/<name>``) and
publishes what their devices report, at ``rate_hz``: ``/vr/<side>_controller/pose``
(PoseStamped, vr_world), ``/vr/<side>_controller/joy`` (Joy, ``axes[0]`` trigger) and
``/vr/trackers/<id>/pose`` (PoseStamped, vr_world) for both feet.

Skill: ``skill.level`` (0 novice .. 1 expert) sets every trait of
:data:`~isle_academy_ros.input.skill.TRAITS`; ``practice.run`` (1 = first time) and
``practice.learning_rate`` raise it with practice (see
:func:`~isle_academy_ros.input.skill.practised_level`); ``trait_level.<trait>`` (0..1,
default -1: from ``skill.level``) sets one trait's own level, as a trainee learning from
feedback has it (:mod:`isle_academy_ros.input.learning`); the other ``skill.*`` parameters
are the body and devices (scale learnt, foot speed, tracker noise, seed).

Feet on demand (strings, empty = none): ``feet.pedal_script`` makes the trainee press
pedals at given times (``'<pedal> <start_s> <hold_s>; ...'``, see
:func:`~isle_academy_ros.input.trainee.parse_pedal_script`) and ``faults.episodes``
replays tracker faults (``'<foot> dropout|frozen|no_position|wrong_id <start_s>
<duration_s>; ...'``, see :mod:`isle_academy_ros.input.tracker_faults`); times are
seconds since the trainee started.
"""
import sys

from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import Joy
from std_msgs.msg import Bool, String

from isle_academy_ros.config import share_path
from isle_academy_ros.geometry.frames import ECM_TIP, VR_WORLD, WORLD
from isle_academy_ros.input.observation import SceneView
from isle_academy_ros.interfaces.scene import Scene
from isle_academy_ros.input.skill import FROM_LEVEL, PRACTICE_DEFAULTS, TRAIT_LEVEL_PREFIX, \
    TRAITS, Skill, skill_from_parameters
from isle_academy_ros.input.tracker_faults import FaultyTracker, parse_fault_episodes
from isle_academy_ros.input.trainee import DEVICE_RATE_HZ, HAND_HOMES_M, Trainee, \
    hand_homes_from_parameters, parse_pedal_script
from isle_academy_ros.input.trainee_io import ARM_SWITCH_PEDAL, CAMERA_PEDAL, CLUTCH_PEDAL, \
    SCOPE_PEDAL, tick_seconds
from isle_academy_ros.input.vr_mapping import ViewerPlacement, controller_from_master
from isle_academy_ros.pedals.layout import ENERGY_PEDALS, load_pedal_layout, pedal_topic
from isle_academy_ros.pedals.trackers import PARAMETER_DEFAULTS, feet_trackers_config
from isle_academy_ros.shell.graph_node import GraphNode
from isle_academy_ros.robot.arms import PSM_ARMS
from isle_academy_ros.shell.messages import json_object, pedal_value, pose_in_frame, pose_stamped
from isle_academy_ros.shell.node_main import run_node
from isle_academy_ros.shell.parameters import Parameter, at_least, declare_parameters, \
    existing_file, length, non_negative, optional, positive, unit_interval
from isle_academy_ros.shell.polled import Polled, never_called, take_latest
from isle_academy_ros.shell.corridor_edge import received
from isle_academy_ros.shell.qos import EVENTS, LATCHED, LATEST, STREAM
from isle_academy_ros.shell.refusals import refusal_log

__all__ = ['TraineeNode', 'PARAMETERS', 'WATCHED_PEDALS', 'main']

SHARED_PARAMETERS = ('console_pose_xyz_yaw', 'left_tracker_id', 'right_tracker_id',
                     'left_sole_offset_xyz', 'left_sole_offset_rpy', 'right_sole_offset_xyz',
                     'right_sole_offset_rpy')

#: The pedals the trainee watches on the mini-map (the ones its steps use).
WATCHED_PEDALS = (CLUTCH_PEDAL, CAMERA_PEDAL, SCOPE_PEDAL, ARM_SWITCH_PEDAL, *ENERGY_PEDALS)

_SKILL = Skill()
#: The body and devices: every field of Skill that the level does not set.
_BODY = tuple(name for name in _SKILL.__dataclass_fields__ if name not in TRAITS)
_BODY_CHECKS = {'tracker_noise_m': non_negative, 'seed': None}  # the others: > 0


def _trait_level(value: float) -> float:
    """A trait's own level: in [0, 1], or FROM_LEVEL (the practised ``skill.level``)."""
    if value != FROM_LEVEL and not 0.0 <= value <= 1.0:
        raise ValueError(f'must be in [0, 1] or {FROM_LEVEL:g} (skill.level), got {value}')
    return value


def _shared_check(name):
    default = PARAMETER_DEFAULTS[name]
    return length(len(default)) if isinstance(default, list) else None


PARAMETERS = (
    Parameter('rate_hz', DEVICE_RATE_HZ, positive),
    Parameter('viewer_position_m', ViewerPlacement.position_m, length(3)),
    Parameter('viewer_yaw_rad', ViewerPlacement.yaw_rad),
    # The console and foot-tracker geometry: the same parameters (config/console.yaml)
    # and defaults as feet_trackers, so the emulated feet land where it expects them.
    *(Parameter(name, PARAMETER_DEFAULTS[name], _shared_check(name))
      for name in SHARED_PARAMETERS),
    Parameter('layout_file', '', optional(existing_file)),
    *(Parameter(f'skill.{name}', getattr(_SKILL, name), _BODY_CHECKS.get(name, positive))
      for name in _BODY),
    Parameter('skill.level', PRACTICE_DEFAULTS['skill.level'], unit_interval),
    Parameter('practice.run', PRACTICE_DEFAULTS['practice.run'], at_least(1)),
    Parameter('practice.learning_rate', PRACTICE_DEFAULTS['practice.learning_rate'],
              non_negative),
    *(Parameter(f'{TRAIT_LEVEL_PREFIX}{name}', FROM_LEVEL, _trait_level) for name in TRAITS),
    *(Parameter(f'{side}_hand_home_m', list(home), length(3))
      for side, home in HAND_HOMES_M.items()),
    Parameter('feet.pedal_script', ''),
    Parameter('faults.episodes', ''),
)


class TraineeNode(GraphNode):
    def __init__(self, **options):
        super().__init__('trainee', **options)
        params = declare_parameters(self, PARAMETERS)
        self.dt = 1.0 / params['rate_hz']
        self.viewer = ViewerPlacement(params['viewer_position_m'], params['viewer_yaw_rad'])
        self._build_person(params)
        self.status, self.ecm_tip, self.tips, self.drives = {}, None, {}, None
        self.view, self.prop_subs = SceneView(), {}
        self.pedals_down, self.scope_deg = set(), 0
        self._create_endpoints()
        self.last_phase = None
        self.last_tick_ns = None
        self.create_timer(self.dt, self.on_tick)

    def _build_person(self, params):
        """The feet, the trackers and the person, from the checked parameters (the
        cross-field checks of the tracker geometry, the script and the fault episodes
        raise ConfigError naming the field)."""
        source = f'{self.get_name()} parameters'
        trackers = feet_trackers_config({name: params[name] for name in SHARED_PARAMETERS},
                                        source=source)
        self.feet = {side: trackers.frames(side) for side in ('left', 'right')}
        self.tracker_ids = {side: trackers.tracker_id(side) for side in ('left', 'right')}
        layout = load_pedal_layout(params['layout_file'] or share_path('config', 'pedals.yaml'))
        script = parse_pedal_script(params['feet.pedal_script'], layout, source=source)
        episodes = parse_fault_episodes(params['faults.episodes'], source=source)
        skill, level = skill_from_parameters(params.get)
        self.get_logger().info(f'skill level {level:.2f}')
        homes = hand_homes_from_parameters(params.get)
        self.trackers = {side: FaultyTracker(side, self.tracker_ids[side], episodes)
                         for side in ('left', 'right')}
        self.active_faults = {side: None for side in ('left', 'right')}
        self.person = Trainee(skill, layout, homes['right'], homes['left'], script)

    def _create_endpoints(self):
        self.create_subscription(String, '/scenario/status', self.on_status, LATCHED)
        self.create_subscription(String, '/scenario/scene', self.on_scene, LATCHED)
        self.create_subscription(String, '/ECM/scope', self.on_scope, LATCHED)
        # What the person sees on the screen, sampled at each tick (newest wins) rather
        # than dispatched at the arms' 250 Hz.
        self.polled = Polled()
        self.seen = [(self.create_subscription(PoseStamped, '/ECM/measured_cp', never_called,
                                               LATEST, callback_group=self.polled),
                      self.on_ecm, '/ECM/measured_cp', WORLD)]
        for psm in PSM_ARMS:       # both: the status says which one the scenario judges
            self.seen.append((self.create_subscription(
                PoseStamped, f'/{psm}/measured_cp', never_called, LATEST,
                callback_group=self.polled),
                lambda T, psm=psm: self.on_tip(psm, T), f'/{psm}/measured_cp', ECM_TIP))
            self.create_subscription(Bool, f'/MTMR_{psm}/following',
                                     lambda m, psm=psm: self.on_following(psm, m), LATCHED)
        for pedal in WATCHED_PEDALS:
            self.create_subscription(Joy, pedal_topic(pedal),
                                     lambda m, name=pedal: self.on_pedal(name, m), EVENTS)
        self.pubs = {
            'right_pose': self.create_publisher(PoseStamped, '/vr/right_controller/pose', STREAM),
            'left_pose': self.create_publisher(PoseStamped, '/vr/left_controller/pose', STREAM),
            'right_joy': self.create_publisher(Joy, '/vr/right_controller/joy', STREAM),
            'left_joy': self.create_publisher(Joy, '/vr/left_controller/joy', STREAM),
            'phase': self.create_publisher(String, '/trainee/phase', EVENTS),
        }
        self.tracker_pubs = {}
        for tracker in self.tracker_ids.values():
            self.tracker_publisher(tracker)

    def tracker_publisher(self, tracker_id):
        if tracker_id not in self.tracker_pubs:
            self.tracker_pubs[tracker_id] = self.create_publisher(
                PoseStamped, f'/vr/trackers/{tracker_id}/pose', STREAM)
        return self.tracker_pubs[tracker_id]

    def publish_foot(self, side, sole, stamp):
        tracker = self.trackers[side]
        episode = tracker.active(self.person.t_s)
        if episode != self.active_faults[side]:
            self.active_faults[side] = episode
            self.get_logger().info(f'{side} foot tracker fault: {episode}' if episode else
                                   f'{side} foot tracker fault over')
        report = tracker.report(self.person.t_s, self.feet[side].tracker_in_vr(sole))
        if report is not None:
            tracker_id, T = report
            self.tracker_publisher(tracker_id).publish(pose_stamped(T, VR_WORLD, stamp))

    def on_status(self, msg):
        try:
            status = json_object(msg.data)
        except ValueError as err:
            refusal_log(self).refused('/scenario/status', str(err))
            return
        if not isinstance(status.get('state', ''), str) or \
                not isinstance(status.get('current_step') or {}, dict) or \
                status.get('instrument', PSM_ARMS[0]) not in PSM_ARMS:
            refusal_log(self).refused('/scenario/status', 'not a status object')
            return
        self.status = status

    def on_scene(self, msg):
        scene = received(self, Scene, msg, '/scenario/scene')
        if scene is None:
            return
        for name in self.view.set_scene(scene):
            if name not in self.prop_subs:
                self.prop_subs[name] = self.create_subscription(
                    PoseStamped, f'/sim/props/{name}/pose', never_called, LATEST,
                    callback_group=self.polled)

    def on_scope(self, msg):
        try:
            self.scope_deg = int(msg.data.removesuffix('deg'))
        except ValueError:
            refusal_log(self).refused('/ECM/scope', f'{msg.data[:40]!r} is not <degrees>deg')

    def seen_pose(self, msg, topic, frame):
        """The 4×4 of a pose the person sees, or None (refused: NaN, not unit, other
        frame); the last good one then stays."""
        try:
            return pose_in_frame(msg, frame)
        except ValueError as err:
            refusal_log(self).refused(topic, str(err))
            return None

    def on_ecm(self, T):
        self.ecm_tip = T

    def on_tip(self, psm, T):
        self.tips[psm] = T

    def on_following(self, psm, msg):
        """The right master follows ``psm`` (the HUD shows it); while it follows none
        (clutched, switching) the last one shown stays."""
        if msg.data:
            self.drives = psm

    def on_pedal(self, name, msg):
        try:
            value = pedal_value(msg)
        except ValueError as err:
            refusal_log(self).refused(pedal_topic(name), str(err))
            return
        if value == 1:
            self.pedals_down.add(name)
        else:
            self.pedals_down.discard(name)

    def sample_props(self):
        """The live positions of the movable props (where the person sees them now)."""
        for name, subscription in self.prop_subs.items():
            msg = take_latest(subscription)
            T = None if msg is None else \
                self.seen_pose(msg, f'/sim/props/{name}/pose', WORLD)
            if T is not None:
                self.view.move_prop(name, tuple(T[:3, 3]), T[:3, :3])

    def tick_s(self):
        now_ns = self.get_clock().now().nanoseconds
        last, self.last_tick_ns = self.last_tick_ns, now_ns
        return tick_seconds(last, now_ns, self.dt)

    def on_tick(self):
        for subscription, handler, topic, frame in self.seen:
            msg = take_latest(subscription)
            T = None if msg is None else self.seen_pose(msg, topic, frame)
            if T is not None:
                handler(T)
        self.sample_props()
        tip = self.tips.get(self.status.get('instrument', PSM_ARMS[0]))
        devices = self.person.step(self.tick_s(), self.view.observe(
            self.status, self.ecm_tip, tip, self.scope_deg, self.pedals_down, self.drives))
        stamp = self.get_clock().now().to_msg()
        for side, hand, trigger in (('right', devices.right_hand, devices.right_trigger),
                                    ('left', devices.left_hand, devices.left_trigger)):
            controller = controller_from_master(hand, self.viewer)
            self.pubs[f'{side}_pose'].publish(pose_stamped(controller, VR_WORLD, stamp))
            joy = Joy(axes=[float(trigger)], buttons=[])
            joy.header.stamp = stamp
            self.pubs[f'{side}_joy'].publish(joy)
        for side, sole in (('left', devices.left_sole), ('right', devices.right_sole)):
            self.publish_foot(side, sole, stamp)
        if devices.phase != self.last_phase:
            self.last_phase = devices.phase
            self.pubs['phase'].publish(String(data=devices.phase))
            self.get_logger().debug(f'phase {devices.phase}')


def main(args=None):
    sys.exit(run_node(TraineeNode, args))

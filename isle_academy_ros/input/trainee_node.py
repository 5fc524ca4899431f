"""trainee: the emulated person and their VR devices.

Reads what a trainee would see (``/scenario/status``, ``/scenario/scene``, the instrument
tip ``/<PSM>/measured_cp`` and the camera ``/ECM/measured_cp``, the clutch state on the
pedal mini-map ``/footpedals/clutch``) and publishes what their devices report, at
``rate_hz``: ``/vr/<side>_controller/pose`` (PoseStamped, vr_world),
``/vr/<side>_controller/joy`` (Joy, ``axes[0]`` trigger) and
``/vr/trackers/<id>/pose`` (PoseStamped, vr_world) for both feet.

Feet on demand (strings, empty = none): ``feet.pedal_script`` makes the trainee press
pedals at given times (``'<pedal> <start_s> <hold_s>; ...'``, see
:func:`~isle_academy_ros.input.trainee.parse_pedal_script`) and ``faults.episodes``
replays tracker faults (``'<foot> dropout|frozen|no_position|wrong_id <start_s>
<duration_s>; ...'``, see :mod:`isle_academy_ros.input.tracker_faults`); times are
seconds since the trainee started.
"""
import json
import sys

import numpy as np
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import Joy
from std_msgs.msg import String

from isle_academy_ros.config import share_path
from isle_academy_ros.geometry import inverse, transform
from isle_academy_ros.geometry.frames import T_TIP_VIEW, VR_WORLD
from isle_academy_ros.input.tracker_faults import FaultyTracker, parse_fault_episodes
from isle_academy_ros.input.trainee import Observation, Skill, Trainee, parse_pedal_script
from isle_academy_ros.input.vr_mapping import ViewerPlacement, controller_from_master
from isle_academy_ros.pedals.layout import load_pedal_layout
from isle_academy_ros.pedals.trackers import PARAMETER_DEFAULTS, feet_trackers_config
from isle_academy_ros.shell.graph_node import GraphNode
from isle_academy_ros.shell.messages import pose_stamped, pose_to_matrix
from isle_academy_ros.shell.node_main import run_node
from isle_academy_ros.shell.polled import Polled, never_called, take_latest
from isle_academy_ros.shell.qos import EVENTS, LATCHED, STREAM

SHARED_PARAMETERS = ('console_pose_xyz_yaw', 'left_tracker_id', 'right_tracker_id',
                     'left_sole_offset_xyz', 'left_sole_offset_rpy', 'right_sole_offset_xyz',
                     'right_sole_offset_rpy')

#: How far (m) above the last approach point the trainee withdraws between repetitions.
WITHDRAW_HEIGHT_M = 0.03


class TraineeNode(GraphNode):
    def __init__(self):
        super().__init__('trainee')
        p = self.declare_parameter
        self.instrument = p('instrument', 'PSM1').value
        rate_hz = p('rate_hz', 90.0).value
        self.dt = 1.0 / rate_hz
        viewer = ViewerPlacement()
        self.viewer = ViewerPlacement(tuple(p('viewer_position_m', list(viewer.position_m)).value),
                                      p('viewer_yaw_rad', viewer.yaw_rad).value)
        # The console and foot-tracker geometry: the same parameters (config/console.yaml)
        # and defaults as feet_trackers, so the emulated feet land where it expects them.
        shared = {name: p(name, PARAMETER_DEFAULTS[name]).value for name in SHARED_PARAMETERS}
        trackers = feet_trackers_config(shared, source='trainee parameters')
        self.feet = {side: trackers.frames(side) for side in ('left', 'right')}
        self.tracker_ids = {side: trackers.tracker_id(side) for side in ('left', 'right')}
        layout_file = p('layout_file', '').value or str(share_path('config', 'pedals.yaml'))
        defaults = Skill()
        skill = Skill(**{name: type(getattr(defaults, name))(
            p(f'skill.{name}', getattr(defaults, name)).value)
            for name in defaults.__dataclass_fields__})
        homes = {side: transform(None, p(f'{side}_hand_home_m', default).value)
                 for side, default in (('right', [0.35, -0.12, -0.25]),
                                       ('left', [0.35, 0.12, -0.25]))}
        layout = load_pedal_layout(layout_file)
        script = parse_pedal_script(p('feet.pedal_script', '').value, layout)
        episodes = parse_fault_episodes(p('faults.episodes', '').value)
        self.trackers = {side: FaultyTracker(side, self.tracker_ids[side], episodes)
                         for side in ('left', 'right')}
        self.active_faults = {side: None for side in ('left', 'right')}
        self.person = Trainee(skill, layout, homes['right'], homes['left'], script)
        self.status, self.scene, self.ecm_tip, self.tip = {}, {}, None, None
        self.last_approach_world = None
        self.clutch_pressed = False
        self.create_subscription(String, '/scenario/status', self.on_status, LATCHED)
        self.create_subscription(String, '/scenario/scene', self.on_scene, LATCHED)
        # What the person sees on the screen, sampled at each tick (newest wins) rather
        # than dispatched at the arms' 250 Hz.
        polled = Polled()
        self.seen = [(self.create_subscription(PoseStamped, '/ECM/measured_cp', never_called,
                                               STREAM, callback_group=polled), self.on_ecm),
                     (self.create_subscription(PoseStamped, f'/{self.instrument}/measured_cp',
                                               never_called, STREAM, callback_group=polled),
                      self.on_tip)]
        self.create_subscription(Joy, '/footpedals/clutch', self.on_clutch, EVENTS)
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
        self.last_phase = None
        self.create_timer(self.dt, self.on_tick)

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
        self.status = json.loads(msg.data)

    def on_scene(self, msg):
        self.scene = json.loads(msg.data)
        if self.scene.get('approach_position_m') is not None:
            self.last_approach_world = np.array(self.scene['approach_position_m'])

    def on_ecm(self, msg):
        self.ecm_tip = pose_to_matrix(msg.pose)

    def on_tip(self, msg):
        self.tip = pose_to_matrix(msg.pose)

    def on_clutch(self, msg):
        self.clutch_pressed = bool(msg.buttons) and msg.buttons[0] == 1

    def observe(self) -> Observation:
        state = self.status.get('state', 'waiting')
        if self.ecm_tip is None or self.tip is None:
            return Observation(state, None, None, None, None, self.clutch_pressed)
        view_from_world = inverse(self.ecm_tip @ T_TIP_VIEW)

        def seen(point_world):
            if point_world is None:
                return None
            return (view_from_world @ np.append(np.asarray(point_world, dtype=float), 1.0))[:3]
        tip = (inverse(T_TIP_VIEW) @ self.tip)[:3, 3]
        targets = [p['position_m'] for p in self.scene.get('props', []) if p['role'] == 'target']
        withdraw = None
        if self.last_approach_world is not None:
            withdraw = seen(self.last_approach_world + [0.0, 0.0, WITHDRAW_HEIGHT_M])
        return Observation(state, tip, seen(self.scene.get('approach_position_m')),
                           seen(targets[0]) if targets else None, withdraw, self.clutch_pressed)

    def on_tick(self):
        for subscription, handler in self.seen:
            msg = take_latest(subscription)
            try:
                if msg is not None:
                    handler(msg)
            except ValueError:                  # a NaN pose: the last good one stays
                pass
        devices = self.person.step(self.dt, self.observe())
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


def main(args=None):
    sys.exit(run_node(TraineeNode, args))

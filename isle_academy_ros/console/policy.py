"""What the bridge lets a browser publish and what it forwards to browsers.

Client publishing is closed by default: a topic is accepted only if it is on the table
of ``input_topics`` (``INPUT_TOPICS`` with the defaults), with the schema named there, at
most at its rate. The arms' command topics (``/PSM*/servo_*``, ``/ECM/servo_jp``) and every
``/scenario/*`` topic but the menu command are never on it. When the pedals come from
tracked feet (pedal_detector), the pedal topics are off it too.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum

from isle_academy_ros.console.tablet import TABLET_COMMAND_TOPIC, TABLET_STATE_TOPIC
from isle_academy_ros.pedals.layout import FOOT_NAMES
from isle_academy_ros.pedals.trackers import PARAMETER_DEFAULTS as TRACKER_DEFAULTS, \
    foot_topic, tracker_topic

__all__ = ['InputKind', 'InputTopic', 'DisplayTopic', 'INPUT_TOPICS', 'DISPLAY_TOPICS',
           'PEDALS', 'MAX_MESSAGE_BYTES', 'input_topic', 'input_topics', 'PROP_POSE_RATE_HZ',
           'prop_pose_topic', 'DEFAULT_TRACKER_IDS', 'PEDALS_FROM_FEET']

#: The pedals of the dVRK console (``/footpedals/<name>``), as pedal_detector names them.
PEDALS = ('clutch', 'camera', 'cam_minus', 'cam_plus', 'arm_switch', 'coag', 'bicoag',
          'coag_left', 'bicoag_left')

#: A browser message larger than this (bytes of JSON) is refused unread.
MAX_MESSAGE_BYTES = 4096


class InputKind(Enum):
    VR_POSE = 'vr_pose'            # /vr/<hand>_controller/pose, PoseStamped in vr_world
    VR_JOY = 'vr_joy'              # /vr/<hand>_controller/joy, Joy (axes[0] trigger)
    MASTER_POSE = 'master_pose'    # /MTM?/measured_cp, PoseStamped in HRSV
    GRIPPER = 'gripper'            # /MTM?/gripper/measured_js, JointState 'gripper'
    PEDAL = 'pedal'                # /footpedals/<name>, Joy buttons=[0|1|2]
    COMMAND = 'command'            # /scenario/command, String 'start <name>' only
    SCALE = 'scale'                # /console/teleop/set_scale, Float64 α (the tablet's presets)
    TRACKER_POSE = 'tracker_pose'  # /vr/trackers/<id>/pose, PoseStamped in vr_world (feet)
    TABLET = 'tablet'              # /console/tablet/command, String (console.tablet)


@dataclass(frozen=True)
class InputTopic:
    """A topic a browser may publish: its kind, ROS type, frame stamped on it by the
    bridge, and the sustained rate (Hz) and burst (messages) it is allowed."""
    topic: str
    kind: InputKind
    ros_type: str
    frame_id: str
    rate_hz: float
    burst: int


#: The foot trackers' ids (config/console.yaml), left then right.
DEFAULT_TRACKER_IDS: tuple[str, ...] = tuple(TRACKER_DEFAULTS[f'{foot}_tracker_id']
                                             for foot in FOOT_NAMES)

#: Why a browser may not press pedals when they come from tracked feet.
PEDALS_FROM_FEET = 'the pedals come from the tracked feet (pedal_detector), not the page'


def input_topics(tracker_ids: Sequence[str] = DEFAULT_TRACKER_IDS,
                 pedals_from_page: bool = True) -> dict[str, InputTopic]:
    """Every topic a browser may publish, by name: the controllers, the masters, the foot
    trackers ``tracker_ids``, the tablet, the menu, and the pedals when
    ``pedals_from_page``."""
    table: dict[str, InputTopic] = {}
    for hand in ('left', 'right'):
        table[f'/vr/{hand}_controller/pose'] = InputTopic(
            f'/vr/{hand}_controller/pose', InputKind.VR_POSE, 'geometry_msgs/msg/PoseStamped',
            'vr_world', 120.0, 30)
        table[f'/vr/{hand}_controller/joy'] = InputTopic(
            f'/vr/{hand}_controller/joy', InputKind.VR_JOY, 'sensor_msgs/msg/Joy', '',
            120.0, 30)
    for master in ('MTMR', 'MTML'):
        table[f'/{master}/measured_cp'] = InputTopic(
            f'/{master}/measured_cp', InputKind.MASTER_POSE, 'geometry_msgs/msg/PoseStamped',
            'HRSV', 120.0, 30)
        table[f'/{master}/gripper/measured_js'] = InputTopic(
            f'/{master}/gripper/measured_js', InputKind.GRIPPER, 'sensor_msgs/msg/JointState',
            '', 120.0, 30)
    for tracker_id in tracker_ids:
        topic = tracker_topic(tracker_id)
        table[topic] = InputTopic(topic, InputKind.TRACKER_POSE,
                                  'geometry_msgs/msg/PoseStamped', 'vr_world', 120.0, 30)
    if pedals_from_page:
        for pedal in PEDALS:
            table[f'/footpedals/{pedal}'] = InputTopic(
                f'/footpedals/{pedal}', InputKind.PEDAL, 'sensor_msgs/msg/Joy', '', 30.0, 10)
    table['/console/teleop/set_scale'] = InputTopic(
        '/console/teleop/set_scale', InputKind.SCALE, 'std_msgs/msg/Float64', '', 2.0, 3)
    table[TABLET_COMMAND_TOPIC] = InputTopic(
        TABLET_COMMAND_TOPIC, InputKind.TABLET, 'std_msgs/msg/String', '', 5.0, 5)
    table['/scenario/command'] = InputTopic(
        '/scenario/command', InputKind.COMMAND, 'std_msgs/msg/String', '', 1.0, 2)
    return table


#: Every topic a browser may publish with the defaults (the page is the pedal box).
INPUT_TOPICS: dict[str, InputTopic] = input_topics()


def input_topic(topic: str) -> InputTopic | None:
    """The default allow-list entry of ``topic``, or None when a browser may not publish it."""
    return INPUT_TOPICS.get(topic)


@dataclass(frozen=True)
class DisplayTopic:
    """A topic forwarded to browsers: ROS type, QoS profile name (shell.qos) and the
    highest rate it is forwarded at (0: every message, for events and latched state)."""
    topic: str
    ros_type: str
    qos: str
    max_rate_hz: float


#: Prop poses (``/sim/props/<name>/pose``, 250 Hz in DDS) are forwarded at this rate.
PROP_POSE_RATE_HZ = 30.0


def prop_pose_topic(name: str) -> str:
    return f'/sim/props/{name}/pose'


def _display() -> tuple[DisplayTopic, ...]:
    rows = [
        ('/PSM1/measured_js', 'sensor_msgs/msg/JointState', 'STREAM', 60.0),
        ('/PSM2/measured_js', 'sensor_msgs/msg/JointState', 'STREAM', 60.0),
        ('/ECM/measured_js', 'sensor_msgs/msg/JointState', 'STREAM', 60.0),
        ('/PSM1/jaw/measured_js', 'sensor_msgs/msg/JointState', 'STREAM', 30.0),
        ('/PSM2/jaw/measured_js', 'sensor_msgs/msg/JointState', 'STREAM', 30.0),
        ('/PSM1/measured_cp', 'geometry_msgs/msg/PoseStamped', 'STREAM', 60.0),
        # the master as the graph has it (the bench's echo floor, the HUD's workspace view)
        ('/MTMR/measured_cp', 'geometry_msgs/msg/PoseStamped', 'STREAM', 60.0),
        ('/ECM/scope', 'std_msgs/msg/String', 'LATCHED', 0.0),
        ('/console/teleop/scale', 'std_msgs/msg/Float64', 'LATCHED', 0.0),
        ('/MTMR/workspace_limited', 'std_msgs/msg/Bool', 'LATCHED', 0.0),
        ('/MTML/workspace_limited', 'std_msgs/msg/Bool', 'LATCHED', 0.0),
        ('/MTMR_PSM1/current_state', 'std_msgs/msg/String', 'LATCHED', 0.0),
        ('/MTML_PSM2/current_state', 'std_msgs/msg/String', 'LATCHED', 0.0),
        ('/sim/events', 'std_msgs/msg/String', 'EVENTS', 0.0),
        ('/scenario/scene', 'std_msgs/msg/String', 'LATCHED', 0.0),
        ('/scenario/status', 'std_msgs/msg/String', 'LATCHED', 0.0),
        ('/scenario/list', 'std_msgs/msg/String', 'LATCHED', 0.0),
        ('/scenario/events', 'std_msgs/msg/String', 'EVENT_LOG', 0.0),
        ('/score/total', 'geometry_msgs/msg/Vector3Stamped', 'STREAM', 10.0),
        ('/score/breakdown', 'sensor_msgs/msg/JointState', 'STREAM', 2.0),
        ('/score/final', 'std_msgs/msg/String', 'LATCHED', 0.0),
        ('/footpedals/click', 'std_msgs/msg/String', 'EVENTS', 0.0),
        ('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray', 'EVENTS', 2.0),
        ('/console/bridge/refusals', 'std_msgs/msg/String', 'EVENTS', 0.0),
        (TABLET_STATE_TOPIC, 'std_msgs/msg/String', 'LATCHED', 0.0),
    ]
    # the sole points pedal_detector sees (console frame), for the page's mini-map
    rows += [(foot_topic(f), 'geometry_msgs/msg/PoseStamped', 'STREAM', 30.0)
             for f in FOOT_NAMES]
    rows += [(f'/footpedals/{p}', 'sensor_msgs/msg/Joy', 'EVENTS', 0.0) for p in PEDALS]
    return tuple(DisplayTopic(*row) for row in rows)


#: Every topic forwarded to browsers (prop poses are added per scene).
DISPLAY_TOPICS: tuple[DisplayTopic, ...] = _display()

"""master_input: VR controller poses and triggers → MTM poses and grippers.

Subscribes ``/vr/<side>_controller/pose`` (PoseStamped, vr_world) and
``/vr/<side>_controller/joy`` (Joy, ``axes[0]`` = trigger 0..1); publishes
``/MTMR|MTML/measured_cp`` (PoseStamped, HRSV) and ``/MTMR|MTML/gripper/measured_js``
(JointState ``gripper``, rad) on every input. Invalid poses are dropped with a warning.
``viewer_position_m`` and ``viewer_yaw_rad`` may be changed at run time (the console
tablet's head height): checked like at start, used from the next pose on.
"""
import sys

from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState, Joy
from std_msgs.msg import Bool

from isle_academy_ros.geometry.frames import HRSV, VR_WORLD
from isle_academy_ros.input.vr_mapping import ViewerPlacement, gripper_from_trigger, \
    master_from_controller
from isle_academy_ros.robot.arms import GRIPPER_JOINTS, MTM_GRIPPER_CLOSED_RAD, \
    MTM_GRIPPER_OPEN_RAD
from isle_academy_ros.shell.graph_node import GraphNode
from isle_academy_ros.shell.messages import joint_state, pose_stamped, pose_in_frame
from isle_academy_ros.shell.node_main import run_node
from isle_academy_ros.shell.parameters import Parameter, declare_parameters, length, positive
from isle_academy_ros.shell.qos import LATCHED, LATEST, SCORED_STREAM, STREAM
from isle_academy_ros.shell.refusals import refusal_log

__all__ = ['MasterInput', 'PARAMETERS', 'MASTERS', 'main']

#: Controller side → master arm name (dVRK: MTMR is the right hand).
MASTERS = {'right': 'MTMR', 'left': 'MTML'}

PARAMETERS = (
    Parameter('viewer_position_m', ViewerPlacement.position_m, length(3)),
    Parameter('viewer_yaw_rad', ViewerPlacement.yaw_rad),
    Parameter('gripper_open_rad', MTM_GRIPPER_OPEN_RAD, positive),
)


class MasterInput(GraphNode):
    def __init__(self, **options):
        super().__init__('master_input', **options)
        params = declare_parameters(self, PARAMETERS)
        self.gripper_open_rad = params['gripper_open_rad']
        self.viewer = ViewerPlacement(tuple(params['viewer_position_m']),
                                      params['viewer_yaw_rad'])
        self.add_post_set_parameters_callback(self._on_parameters)
        self._create_endpoints()

    def _on_parameters(self, parameters) -> None:
        names = {p.name for p in parameters}
        if names & {'viewer_position_m', 'viewer_yaw_rad'}:
            self.viewer = ViewerPlacement(
                tuple(float(v) for v in self.get_parameter('viewer_position_m').value),
                float(self.get_parameter('viewer_yaw_rad').value))
            self.get_logger().info(f'viewer (HRSV) now at {self.viewer.position_m} m, '
                                   f'yaw {self.viewer.yaw_rad:g} rad')

    def _create_endpoints(self):
        self.pose_pubs, self.gripper_pubs, self.closed_pubs = {}, {}, {}
        self.closed: dict[str, bool] = {}     # each gripper's last published closed state
        for side, arm in MASTERS.items():
            self.pose_pubs[side] = self.create_publisher(PoseStamped, f'/{arm}/measured_cp',
                                                         SCORED_STREAM)   # scored: kept
            self.gripper_pubs[side] = self.create_publisher(
                JointState, f'/{arm}/gripper/measured_js', STREAM)
            # an event, as on the dVRK: published when it changes, latched for late joiners
            self.closed_pubs[side] = self.create_publisher(Bool, f'/{arm}/gripper/closed',
                                                           LATCHED)
            self.create_subscription(PoseStamped, f'/vr/{side}_controller/pose',
                                     lambda msg, s=side: self.on_pose(s, msg), LATEST)
            self.create_subscription(Joy, f'/vr/{side}_controller/joy',
                                     lambda msg, s=side: self.on_joy(s, msg), LATEST)

    def on_pose(self, side, msg):
        topic = f'/vr/{side}_controller/pose'
        try:
            T = pose_in_frame(msg, VR_WORLD)
        except ValueError as err:
            refusal_log(self).refused(topic, str(err))
            return
        master = master_from_controller(T, self.viewer)
        self.pose_pubs[side].publish(pose_stamped(master, HRSV, msg.header.stamp))

    def on_joy(self, side, msg):
        topic = f'/vr/{side}_controller/joy'
        if not msg.axes:
            refusal_log(self).refused(topic, 'no trigger axis (axes[0])')
            return
        try:
            opening = gripper_from_trigger(msg.axes[0], self.gripper_open_rad)
        except ValueError as err:
            refusal_log(self).refused(topic, str(err))
            return
        self.gripper_pubs[side].publish(joint_state(GRIPPER_JOINTS, msg.header.stamp, [opening]))
        closed = opening < MTM_GRIPPER_CLOSED_RAD
        if self.closed.get(side) != closed:
            self.closed[side] = closed
            self.closed_pubs[side].publish(Bool(data=closed))


def main(args=None):
    sys.exit(run_node(MasterInput, args))

"""ik_controller: teleoperation (MTM → instrument pose) and Newton-Raphson IK → servo_jp.

Each cycle, for each master/instrument pair (MTMR→PSM1, MTML→PSM2): the master pose
(HRSV) gives the desired instrument pose in the camera view; that pose is taken into
the arm's base frame through the ECM tip pose and the cart mount, solved by IK from the
last command (warm start, step bounded by ``max_joint_velocity``), and sent as
``/<PSM>/servo_jp``. The clutch or camera pedal, or a master that went silent, makes the
arm hold; following resumes with fresh anchors so nothing jumps.
"""
import sys

import numpy as np
from geometry_msgs.msg import PoseStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState, Joy
from std_msgs.msg import Bool, String

from isle_academy_ros.control.cart import CART_PARAMETER_DEFAULTS, cart_from_parameters
from isle_academy_ros.control.ik import IKSolver
from isle_academy_ros.control.kinematics import PSM_CHAIN, forward_kinematics
from isle_academy_ros.control.teleop import DISABLED, FOLLOWING, TeleopConfig, TeleopPair
from isle_academy_ros.geometry import inverse
from isle_academy_ros.geometry.frames import ECM_TIP, T_TIP_VIEW
from isle_academy_ros.shell.messages import joint_positions, joint_state, pose_stamped, \
    pose_to_matrix
from isle_academy_ros.shell.node_main import run_node
from isle_academy_ros.shell.qos import EVENTS, STREAM

PAIRS = (('MTMR', 'PSM1'), ('MTML', 'PSM2'))


class Latest:
    """The last valid value of an input and when (ns) it arrived."""
    __slots__ = ('value', 'stamp_ns')

    def __init__(self):
        self.value, self.stamp_ns = None, None

    def set(self, value, now_ns):
        self.value, self.stamp_ns = value, now_ns

    def fresh(self, now_ns, timeout_ns):
        return self.value is not None and now_ns - self.stamp_ns <= timeout_ns


class IKController(Node):
    def __init__(self):
        super().__init__('ik_controller')
        for name, default in CART_PARAMETER_DEFAULTS.items():
            self.declare_parameter(name, default)
        self.rate_hz = self.declare_parameter('rate_hz', 200.0).value
        scale = self.declare_parameter('scale', 0.2).value
        self.timeout_ns = int(self.declare_parameter('master_timeout_s', 0.25).value * 1e9)
        max_velocity = self.declare_parameter('max_joint_velocity',
                                              [1.5, 1.5, 0.15, 3.0, 3.0, 3.0]).value
        self.max_step = np.asarray(max_velocity, dtype=float) / self.rate_hz
        self.bases = cart_from_parameters(lambda n: self.get_parameter(n).value).bases
        self.solver = IKSolver(PSM_CHAIN, max_iterations=20, position_tolerance_m=1e-5,
                               orientation_tolerance_rad=1e-4)
        self.pairs = {psm: TeleopPair(TeleopConfig(scale=scale)) for _, psm in PAIRS}
        self.masters = {mtm: Latest() for mtm, _ in PAIRS}
        self.grippers = {mtm: Latest() for mtm, _ in PAIRS}
        self.measured = {psm: Latest() for _, psm in PAIRS}
        self.commanded = {psm: None for _, psm in PAIRS}
        self.held_by_silence = {psm: False for _, psm in PAIRS}
        self.ecm_tip = Latest()
        self.pedals = {'clutch': False, 'camera': False}
        self.pubs = {}
        for mtm, psm in PAIRS:
            self.create_subscription(PoseStamped, f'/{mtm}/measured_cp',
                                     lambda m, a=mtm: self.on_master(a, m), STREAM)
            self.create_subscription(JointState, f'/{mtm}/gripper/measured_js',
                                     lambda m, a=mtm: self.on_gripper(a, m), STREAM)
            self.create_subscription(JointState, f'/{psm}/measured_js',
                                     lambda m, a=psm: self.on_measured(a, m), STREAM)
            self.pubs[psm] = {
                'servo_jp': self.create_publisher(JointState, f'/{psm}/servo_jp', STREAM),
                'servo_cp': self.create_publisher(PoseStamped, f'/{psm}/servo_cp', STREAM),
                'jaw': self.create_publisher(JointState, f'/{psm}/jaw/servo_jp', STREAM),
                'state': self.create_publisher(String, f'/{mtm}_{psm}/current_state', EVENTS),
                'following': self.create_publisher(Bool, f'/{mtm}_{psm}/following', EVENTS),
            }
        self.create_subscription(PoseStamped, '/ECM/measured_cp', self.on_ecm, STREAM)
        for pedal in self.pedals:
            self.create_subscription(Joy, f'/footpedals/{pedal}',
                                     lambda m, p=pedal: self.on_pedal(p, m), EVENTS)
        self.last_states = {}
        self.create_timer(1.0 / self.rate_hz, self.on_cycle)

    def now_ns(self):
        return self.get_clock().now().nanoseconds

    def _pose(self, msg, what):
        try:
            return pose_to_matrix(msg.pose)
        except ValueError as err:
            self.get_logger().warn(f'{what} ignored: {err}', throttle_duration_sec=1.0)
            return None

    def on_master(self, mtm, msg):
        T = self._pose(msg, f'/{mtm}/measured_cp')
        if T is not None:
            self.masters[mtm].set(T, self.now_ns())

    def on_gripper(self, mtm, msg):
        try:
            (opening,) = joint_positions(msg, 1)
        except ValueError as err:
            self.get_logger().warn(f'/{mtm}/gripper ignored: {err}', throttle_duration_sec=1.0)
            return
        self.grippers[mtm].set(float(opening), self.now_ns())

    def on_measured(self, psm, msg):
        try:
            self.measured[psm].set(joint_positions(msg, PSM_CHAIN.dof), self.now_ns())
        except ValueError as err:
            self.get_logger().warn(f'/{psm}/measured_js ignored: {err}', throttle_duration_sec=1.0)

    def on_ecm(self, msg):
        T = self._pose(msg, '/ECM/measured_cp')
        if T is not None:
            self.ecm_tip.set(T, self.now_ns())

    def on_pedal(self, pedal, msg):
        if len(msg.buttons) != 1:
            self.get_logger().warn(f'/footpedals/{pedal} needs buttons=[v]; ignored')
            return
        self.pedals[pedal] = msg.buttons[0] == 1  # 2 is a quick tap, not a hold

    def on_cycle(self):
        now = self.now_ns()
        if self.ecm_tip.value is None:
            return
        world_view = self.ecm_tip.value @ T_TIP_VIEW
        hold = self.pedals['clutch'] or self.pedals['camera']
        for mtm, psm in PAIRS:
            self.cycle_pair(mtm, psm, world_view, hold, now)

    def cycle_pair(self, mtm, psm, world_view, hold, now):
        pair = self.pairs[psm]
        master = self.masters[mtm]
        fresh = master.fresh(now, self.timeout_ns)
        base = self.bases[psm]
        if pair.state == DISABLED:
            if not (fresh and self.measured[psm].value is not None):
                return
            self.commanded[psm] = self.measured[psm].value.copy()
            instrument = inverse(world_view) @ base @ forward_kinematics(PSM_CHAIN,
                                                                         self.commanded[psm])
            pair.engage(master.value, instrument)
        pair.set_clutch(hold or not fresh, master.value if fresh else None)
        self.publish_state(mtm, psm, pair.state)
        desired = pair.update(master.value) if fresh else None
        if desired is not None:
            target = inverse(base) @ world_view @ desired
            result = self.solver.solve(target, self.commanded[psm], max_joint_step=self.max_step)
            if not result.reachable:
                self.get_logger().warn(f'{psm}: target out of reach, holding the closest pose '
                                       f'({result.position_error_m * 1000:.1f} mm off)',
                                       throttle_duration_sec=2.0)
            self.commanded[psm] = result.q
        stamp = self.get_clock().now().to_msg()
        self.pubs[psm]['servo_jp'].publish(
            joint_state(PSM_CHAIN.joint_names, stamp, self.commanded[psm]))
        if pair.desired is not None:
            self.pubs[psm]['servo_cp'].publish(
                pose_stamped(inverse(T_TIP_VIEW) @ pair.desired, ECM_TIP, stamp))
        gripper = self.grippers[mtm]
        if gripper.value is not None:
            jaw = pair.jaw(gripper.value, 1.0 / self.rate_hz)
            self.pubs[psm]['jaw'].publish(joint_state(['jaw'], stamp, [jaw]))

    def publish_state(self, mtm, psm, state):
        if self.last_states.get(psm) == state:
            return
        self.last_states[psm] = state
        self.pubs[psm]['state'].publish(String(data=state))
        self.pubs[psm]['following'].publish(Bool(data=state == FOLLOWING))
        self.get_logger().info(f'{mtm}_{psm}: {state}')


def main(args=None):
    sys.exit(run_node(IKController, args))

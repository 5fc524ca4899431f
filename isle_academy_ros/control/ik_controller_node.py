"""ik_controller: the console (masters, pedals) → Newton-Raphson IK → ``servo_jp`` for
PSM1, PSM2, their jaws and the ECM; dVRK-style ``/<PSM>/servo_cp`` from any publisher.

The control law is :class:`isle_academy_ros.control.console.Console`; this node turns
messages into its inputs (refusing NaN/inf and non-unit quaternions with a throttled
warning) and runs it at ``rate_hz`` of the node's clock on a
:class:`~isle_academy_ros.shell.fixed_rate.FixedRateLoop`, publishing the newest commands
after each wake-up and the loop's timing on ``/ik_controller/timing`` every second.
The streamed inputs (master poses, grippers, measured joints) are sampled by the loop at
each wake-up (``shell.polled``: newest value wins), so the executor thread only handles
the pedals, the scale and ``servo_cp``, and does not hold the GIL while the loop is due.
"""
import json
import math
import sys
import threading
import time

from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState, Joy
from std_msgs.msg import Bool, Float64, String

from isle_academy_ros.config import ConfigError, ParameterError
from isle_academy_ros.control.console import MASTERS, PEDALS, PSMS, Console, ConsoleConfig, \
    console_config, latest_commands
from isle_academy_ros.control.teleop import FOLLOWING, SCALE_PRESETS, WorkspaceLimits, \
    resolve_scale
from isle_academy_ros.robot.arms import GRIPPER_JOINTS, JAW_JOINTS
from isle_academy_ros.robot.kinematics import ECM_CHAIN, ECM_SCOPE_TIPS, PSM_CHAIN
from isle_academy_ros.geometry.frames import ECM_TIP, HRSV
from isle_academy_ros.shell.fixed_rate import FixedRateLoop
from isle_academy_ros.shell.graph_node import GraphNode
from isle_academy_ros.shell.messages import joint_positions, joint_state, ns_to_stamp, \
    pedal_value, pose_in_frame, pose_stamped, pose_to_matrix, stamp_to_ns
from isle_academy_ros.shell.cart_parameters import CART_PARAMETERS, cart_from_values
from isle_academy_ros.shell.node_main import run_node
from isle_academy_ros.shell.parameters import Parameter, all_of, declare_parameters, each, \
    in_range, length, one_of, optional, positive
from isle_academy_ros.shell.polled import Polled, never_called, take_latest
from isle_academy_ros.shell.realtime import MAX_PRIORITY
from isle_academy_ros.shell.refusals import refusal_log
from isle_academy_ros.shell.qos import EVENTS, LATCHED, LATEST, STREAM

__all__ = ['IKController', 'PARAMETERS', 'main']


_DEFAULTS = ConsoleConfig

PARAMETERS = (
    *CART_PARAMETERS,
    Parameter('scale_preset', '', optional(one_of(*SCALE_PRESETS))),
    Parameter('scale', _DEFAULTS.scale, in_range(0.0, 1.0, low_open=True)),
    Parameter('rate_hz', _DEFAULTS.rate_hz, positive),
    Parameter('realtime_priority', 0, in_range(0, MAX_PRIORITY)),
    Parameter('input_timeout_s', _DEFAULTS.input_timeout_s, positive),
    Parameter('max_stamp_age_s', _DEFAULTS.max_stamp_age_s, positive),
    Parameter('max_joint_velocity', list(_DEFAULTS.max_joint_velocity),
              all_of(length(PSM_CHAIN.dof), each(positive))),
    Parameter('hold_publish_rate_hz', _DEFAULTS.hold_publish_rate_hz, positive),
    Parameter('mtmr_drives', _DEFAULTS.mtmr_drives, one_of(*PSMS)),
    Parameter('scope_angle_deg', _DEFAULTS.scope_angle_deg, one_of(*sorted(ECM_SCOPE_TIPS))),
    Parameter('workspace_lower_m', list(WorkspaceLimits.lower_m), length(3)),
    Parameter('workspace_upper_m', list(WorkspaceLimits.upper_m), length(3)),
    Parameter('camera_gain', _DEFAULTS.camera_gain, positive),
)


class IKController(GraphNode):
    def __init__(self, **options):
        super().__init__('ik_controller', **options)
        self.lock = threading.Lock()        # the console is shared by callbacks and the loop
        self.last_wake_ns = None            # the loop's last wake-up (node clock, ns)
        self.console = Console(self._console_config(declare_parameters(self, PARAMETERS)))
        self._create_endpoints()
        self.send(self.console.announcements())
        self.create_timer(0.5, self.drop_measured_subscriptions)
        # A short GIL switch interval lets the loop thread in soon after it wakes, rather
        # than up to 5 ms later while the executor thread deserialises messages.
        sys.setswitchinterval(1e-3)
        self.loop = FixedRateLoop(self.get_clock(), self.console.config.rate_hz, self.on_periods,
                                  self.on_loop_error, name='ik_cycle',
                                  priority=self.get_parameter('realtime_priority').value)
        self.last_report, self.solves_reported = time.monotonic(), 0
        self.scheduling_said = False   # the loop thread's scheduling is logged once
        self.loop.start()

    def _console_config(self, params):
        name = self.get_name()
        try:
            WorkspaceLimits(params['workspace_lower_m'], params['workspace_upper_m'])  # named here
        except ValueError as err:
            raise ParameterError(name, 'workspace_upper_m', str(err)) from None
        try:
            return console_config(params.get, cart_from_values(name, params).bases)
        except ParameterError:
            raise
        except ValueError as err:
            raise ConfigError(f'ik_controller: {err}') from None

    def _create_endpoints(self):
        self.pubs = {}
        polled = Polled()
        self.sampled = []                   # (subscription, handler, key), read by the loop

        def sample(kind, topic, handler, key):
            sub = self.create_subscription(kind, topic, never_called, LATEST,
                                           callback_group=polled)
            self.sampled.append((sub, handler, key))
            return sub
        self.measured_subs = {}
        for mtm in MASTERS:
            sample(PoseStamped, f'/{mtm}/measured_cp', self.on_master, mtm)
            sample(JointState, f'/{mtm}/gripper/measured_js', self.on_gripper, mtm)
            self.pubs['workspace_limited', mtm] = self.create_publisher(
                Bool, f'/{mtm}/workspace_limited', LATCHED)
            for psm in PSMS:
                self.pubs['state', (mtm, psm)] = (
                    self.create_publisher(String, f'/{mtm}_{psm}/current_state', LATCHED),
                    self.create_publisher(Bool, f'/{mtm}_{psm}/following', LATCHED))
        for psm in PSMS:
            # Only needed until the first command: the arm's setpoint, the last command it
            # took (a restarted controller goes on from there, not from a lagging pose).
            self.measured_subs[psm] = sample(JointState, f'/{psm}/setpoint_js',
                                             self.on_measured, psm)
            self.create_subscription(PoseStamped, f'/{psm}/servo_cp',
                                     self.locked(self.on_servo_cp, psm), LATEST)
            self.pubs['servo_jp', psm] = self.create_publisher(JointState, f'/{psm}/servo_jp',
                                                               STREAM)
            self.pubs['setpoint_cp', psm] = self.create_publisher(
                PoseStamped, f'/{psm}/setpoint_cp', STREAM)
            self.pubs['jaw', psm] = self.create_publisher(JointState, f'/{psm}/jaw/servo_jp',
                                                          STREAM)
        sample(JointState, '/ECM/setpoint_js', self.on_measured, 'ECM')
        self.pubs['ecm_servo_jp', 'ECM'] = self.create_publisher(JointState, '/ECM/servo_jp',
                                                                 STREAM)
        self.pubs['scope', None] = self.create_publisher(String, '/ECM/scope', LATCHED)
        self.pubs['scale', None] = self.create_publisher(Float64, '/console/teleop/scale',
                                                         LATCHED)
        self.timing_pub = self.create_publisher(String, '/ik_controller/timing', STREAM)
        self.create_subscription(Float64, '/console/teleop/set_scale',
                                 self.locked(self.on_set_scale), EVENTS)
        for pedal in PEDALS:
            self.create_subscription(Joy, f'/footpedals/{pedal}',
                                     self.locked(self.on_pedal, pedal), EVENTS)

    def close(self):
        self.loop.stop()

    # -- inputs (executor thread) -------------------------------------------------------
    def locked(self, callback, *first):
        """A subscription callback that runs ``callback(*first, msg)`` under the lock."""
        def call(msg):
            with self.lock:
                callback(*first, msg)
        return call

    def now_ns(self):
        return self.get_clock().now().nanoseconds

    def refuse(self, topic, why):
        refusal_log(self).refused(topic, why)

    def pose(self, msg, topic):
        """A PoseStamped's pose as 4×4, or None (and a warning) if NaN or not unit."""
        try:
            return pose_to_matrix(msg.pose)
        except ValueError as err:
            self.refuse(topic, str(err))
            return None

    def on_master(self, mtm, msg):
        try:
            T = pose_in_frame(msg, HRSV)
        except ValueError as err:
            self.refuse(f'/{mtm}/measured_cp', str(err))
        else:
            self.send(self.console.master(mtm, T, stamp_to_ns(msg.header.stamp), self.now_ns()))

    def on_gripper(self, mtm, msg):
        try:
            (opening,) = joint_positions(msg, 1, GRIPPER_JOINTS)
        except ValueError as err:
            self.refuse(f'/{mtm}/gripper/measured_js', str(err))
            return
        self.console.gripper(mtm, opening, self.now_ns())

    def on_measured(self, arm, msg):
        chain = ECM_CHAIN if arm == 'ECM' else PSM_CHAIN
        topic = f'/{arm}/setpoint_js'
        try:
            q = joint_positions(msg, chain.dof, chain.joint_names)
        except ValueError as err:
            self.refuse(topic, str(err))
            return
        self.send(self.console.measured_joints(arm, q, self.now_ns(),
                                               stamp_to_ns(msg.header.stamp), topic))

    def drop_measured_subscriptions(self):
        """Stop sampling a PSM's setpoint_js once commanding has started from it."""
        with self.lock:
            done = [self.measured_subs.pop(psm) for psm in list(self.measured_subs)
                    if not self.console.needs_measured(psm)]
            self.sampled = [entry for entry in self.sampled if entry[0] not in done]
        for sub in done:
            self.destroy_subscription(sub)

    def on_servo_cp(self, psm, msg):
        T = self.pose(msg, f'/{psm}/servo_cp')
        if T is not None:
            self.send(self.console.servo_cp(psm, T, msg.header.frame_id or ECM_TIP,
                                            stamp_to_ns(msg.header.stamp), self.now_ns()))

    def on_set_scale(self, msg):
        try:
            scale = resolve_scale(msg.data)
        except ValueError as err:
            self.refuse('/console/teleop/set_scale', str(err))
            return
        self.send(self.console.set_scale(scale))

    def on_pedal(self, pedal, msg):
        try:
            value = pedal_value(msg)
        except ValueError as err:
            self.refuse(f'/footpedals/{pedal}', str(err))
            return
        self.send(self.console.pedal(pedal, value))

    # -- the loop (its own thread) ------------------------------------------------------
    def on_periods(self, now_ns, periods):
        period = self.console.period_ns
        with self.lock:
            # A gap since the last wake-up (the process stalled): hold and re-anchor,
            # rather than jump to where the master went meanwhile.
            if self.last_wake_ns is not None:
                self.send(self.console.after_gap(now_ns - self.last_wake_ns))
            self.last_wake_ns = now_ns
            for sub, handler, key in self.sampled:
                msg = take_latest(sub)
                if msg is not None:
                    handler(key, msg)
            outputs = []
            for k in range(periods):
                outputs += self.console.cycle(now_ns - (periods - 1 - k) * period)
            self.send(latest_commands(outputs), now_ns)
        if time.monotonic() - self.last_report >= 1.0:
            self.report()

    def on_loop_error(self, err):
        if self.context.ok():
            self.get_logger().error(f'cycle failed: {err!r}', throttle_duration_sec=1.0)

    def send(self, outputs, now_ns=None):
        """Publish or log the console's outputs."""
        stamp = ns_to_stamp(now_ns if now_ns is not None else self.now_ns())
        for kind, arm, value in outputs:
            if kind == 'servo_jp':
                self.pubs['servo_jp', arm].publish(joint_state(PSM_CHAIN.joint_names, stamp,
                                                               value))
                T_tip = self.console.tip_in_ecm(arm, value)
                if T_tip is not None:
                    self.pubs['setpoint_cp', arm].publish(pose_stamped(T_tip, ECM_TIP, stamp))
            elif kind == 'jaw':
                self.pubs['jaw', arm].publish(joint_state(JAW_JOINTS, stamp, [value]))
            elif kind == 'ecm_servo_jp':
                self.pubs[kind, arm].publish(joint_state(ECM_CHAIN.joint_names, stamp, value))
            elif kind == 'state':
                state_pub, following_pub = self.pubs['state', arm]
                state_pub.publish(String(data=value))
                following_pub.publish(Bool(data=value == FOLLOWING))
                self.get_logger().info(f'{arm[0]}_{arm[1]}: {value}')
            elif kind == 'workspace_limited':
                self.pubs[kind, arm].publish(Bool(data=value))
            elif kind == 'scope':
                self.pubs['scope', None].publish(String(data=f'{value}deg'))
            elif kind == 'scale':
                self.pubs['scale', None].publish(Float64(data=value))
            elif kind == 'warning':     # "<topic> ignored: ..." or about a master
                refusal_log(self).warn(value.split(' ignored: ', 1)[0], value)
            else:
                self.get_logger().info(value)

    def report(self):
        """The loop's timing over the last second, as JSON on /ik_controller/timing."""
        now = time.monotonic()
        elapsed, self.last_report = now - self.last_report, now
        stats = self.loop.timing.report(time.perf_counter(), self.now_ns())
        solves, before = self.console.solves, self.solves_reported
        self.solves_reported = solves
        if stats is None:
            return
        stats['ik_solves_per_s'] = (solves - before) / elapsed
        if self.loop.scheduling is not None and not self.scheduling_said:
            self.scheduling_said = True
            self.get_logger().info(f'control loop thread: {self.loop.scheduling}')
        if all(math.isfinite(v) for v in stats.values()):
            stats['scheduling'] = self.loop.scheduling
            self.timing_pub.publish(String(data=json.dumps(stats)))


def main(args=None):
    sys.exit(run_node(IKController, args))

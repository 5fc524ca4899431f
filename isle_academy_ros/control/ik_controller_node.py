"""ik_controller: teleoperation (MTM → instrument pose), Newton-Raphson IK → servo_jp,
the camera pedal (masters → ECM), and dVRK-style ``servo_cp`` for external publishers.

Each cycle (``rate_hz``, 1 kHz by default), for each master/instrument pair (MTMR drives
``mtmr_drives``, MTML the other PSM; ``/footpedals/arm_switch`` swaps them): the master
pose (HRSV, clamped into the console workspace) gives the desired instrument pose in the
camera view; that pose is taken into the arm's base frame through the ECM tip pose
(with the selected scope) and the cart mount, solved by IK from the last command
(warm start, step bounded by ``max_joint_velocity``) and sent as ``/<PSM>/servo_jp``.
IK runs only when an input changed or the last solve had not arrived yet; an unchanged
command is republished at ``hold_publish_rate_hz``. A fresh ``/<PSM>/servo_cp`` from any
publisher takes precedence over teleop for that arm. Clutch or camera pedal, a stale or
invalid input (NaN/inf, non-unit quaternion, older than ``input_timeout_s``) make the arm
hold; following resumes with every anchor re-taken so nothing jumps.
"""
import collections
import json
import math
import sys
import threading
import time

import numpy as np
from geometry_msgs.msg import PoseStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState, Joy
from std_msgs.msg import Bool, Float64, String

from isle_academy_ros.config import ConfigError
from isle_academy_ros.control.cart import CART_PARAMETER_DEFAULTS, cart_from_parameters
from isle_academy_ros.control.ik import IKSolver
from isle_academy_ros.control.kinematics import ECM_CHAIN, ECM_SCOPE_TIPS, PSM_CHAIN, \
    forward_kinematics
from isle_academy_ros.control.teleop import CLUTCHED, DISABLED, FOLLOWING, CameraControl, \
    TeleopConfig, TeleopPair, WorkspaceLimits, resolve_scale
from isle_academy_ros.geometry import inverse
from isle_academy_ros.geometry.frames import ECM_TIP, R_TIP_VIEW, T_TIP_VIEW, WORLD, base_frame
from isle_academy_ros.shell.messages import joint_positions, joint_state, pose_stamped, \
    pose_to_matrix, stamp_to_ns
from isle_academy_ros.shell.node_main import run_node
from isle_academy_ros.shell.qos import EVENTS, LATCHED, STREAM

MASTERS = ('MTMR', 'MTML')
PSMS = ('PSM1', 'PSM2')
PEDALS = ('clutch', 'camera', 'cam_minus', 'arm_switch')


class Latest:
    """The last valid value of an input, when (ns) it arrived and a sequence number."""
    __slots__ = ('value', 'stamp_ns', 'seq')

    def __init__(self):
        self.value, self.stamp_ns, self.seq = None, None, 0

    def set(self, value, now_ns):
        self.value, self.stamp_ns, self.seq = value, now_ns, self.seq + 1

    def fresh(self, now_ns, timeout_ns):
        return self.value is not None and now_ns - self.stamp_ns <= timeout_ns


class IKController(Node):
    def __init__(self):
        super().__init__('ik_controller')
        self.lock = threading.Lock()
        self.stop = threading.Event()
        for name, default in CART_PARAMETER_DEFAULTS.items():
            self.declare_parameter(name, default)
        p = lambda name, default: self.declare_parameter(name, default).value  # noqa: E731
        self.rate_hz = float(p('rate_hz', 1000.0))
        preset, number = p('scale_preset', ''), p('scale', 0.2)
        try:
            scale = resolve_scale(preset if preset else number)
        except ValueError as err:
            raise ConfigError(f'ik_controller: scale / scale_preset: {err}') from None
        self.timeout_ns = int(p('input_timeout_s', 0.1) * 1e9)
        self.max_age_ns = int(p('max_stamp_age_s', 0.5) * 1e9)
        self.max_step = np.asarray(p('max_joint_velocity', [1.5, 1.5, 0.15, 3.0, 3.0, 3.0]),
                                   dtype=float) / self.rate_hz
        self.hold_period_ns = int(1e9 / p('hold_publish_rate_hz', 100.0))
        self.mtmr_drives = p('mtmr_drives', 'PSM1')
        if self.mtmr_drives not in PSMS:
            raise ConfigError(f'ik_controller: mtmr_drives must be one of {PSMS}, '
                             f'got {self.mtmr_drives!r}')
        self.scope_deg = int(p('scope_angle_deg', 0))
        if self.scope_deg not in ECM_SCOPE_TIPS:
            raise ConfigError(f'ik_controller: scope_angle_deg must be one of '
                             f'{sorted(ECM_SCOPE_TIPS)}, got {self.scope_deg}')
        self.workspace = WorkspaceLimits(tuple(p('workspace_lower_m', [0.15, -0.35, -0.45])),
                                         tuple(p('workspace_upper_m', [0.60, 0.35, 0.10])))
        self.bases = cart_from_parameters(lambda n: self.get_parameter(n).value).bases
        self.solver = IKSolver(PSM_CHAIN, max_iterations=20, position_tolerance_m=1e-5,
                               orientation_tolerance_rad=1e-4)
        ecm_solver = IKSolver(ECM_CHAIN)
        self.camera = CameraControl(ECM_CHAIN, ecm_solver.lower, ecm_solver.upper,
                                    float(p('camera_gain', 0.5)))
        self.pairs = {psm: TeleopPair(TeleopConfig(scale=scale)) for psm in PSMS}
        self.masters = {m: Latest() for m in MASTERS}
        self.grippers = {m: Latest() for m in MASTERS}
        self.limited = {m: False for m in MASTERS}
        self.measured = {a: Latest() for a in PSMS + ('ECM',)}
        self.external = {a: Latest() for a in PSMS}
        self.commanded = {a: None for a in PSMS}
        self.solved = {a: (None, True) for a in PSMS}    # (input seq, converged)
        self.last_publish = {a: 0 for a in PSMS}
        self.last_states = {}
        self.ecm_tip = Latest()
        self.view_key, self.world_view = None, None
        self.pedals = {name: 0 for name in PEDALS}
        self.pubs = {}
        for mtm in MASTERS:
            self.create_subscription(PoseStamped, f'/{mtm}/measured_cp',
                                     self.locked(self.on_master, mtm), STREAM)
            self.create_subscription(JointState, f'/{mtm}/gripper/measured_js',
                                     self.locked(self.on_gripper, mtm), STREAM)
            self.pubs[mtm] = self.create_publisher(Bool, f'/{mtm}/workspace_limited', EVENTS)
            for psm in PSMS:
                self.pubs[mtm, psm] = (
                    self.create_publisher(String, f'/{mtm}_{psm}/current_state', EVENTS),
                    self.create_publisher(Bool, f'/{mtm}_{psm}/following', EVENTS))
        for psm in PSMS:
            self.create_subscription(JointState, f'/{psm}/measured_js',
                                     self.locked(self.on_measured, psm), STREAM)
            self.create_subscription(PoseStamped, f'/{psm}/servo_cp',
                                     self.locked(self.on_servo_cp, psm), STREAM)
            self.pubs[psm] = {
                'servo_jp': self.create_publisher(JointState, f'/{psm}/servo_jp', STREAM),
                'setpoint_cp': self.create_publisher(PoseStamped, f'/{psm}/setpoint_cp', STREAM),
                'jaw': self.create_publisher(JointState, f'/{psm}/jaw/servo_jp', STREAM),
            }
        self.create_subscription(JointState, '/ECM/measured_js',
                                 self.locked(self.on_measured, 'ECM'), STREAM)
        self.create_subscription(PoseStamped, '/ECM/measured_cp', self.locked(self.on_ecm),
                                 STREAM)
        self.ecm_pub = self.create_publisher(JointState, '/ECM/servo_jp', STREAM)
        self.scope_pub = self.create_publisher(String, '/ECM/scope', LATCHED)
        self.scale_pub = self.create_publisher(Float64, '/console/teleop/scale', LATCHED)
        self.timing_pub = self.create_publisher(String, '/ik_controller/timing', STREAM)
        self.create_subscription(Float64, '/console/teleop/set_scale',
                                 self.locked(self.on_set_scale), EVENTS)
        for pedal in PEDALS:
            self.create_subscription(Joy, f'/footpedals/{pedal}',
                                     self.locked(self.on_pedal, pedal), EVENTS)
        self.scope_pub.publish(String(data=f'{self.scope_deg}deg'))
        self.scale_pub.publish(Float64(data=scale))
        self.periods = collections.deque(maxlen=int(self.rate_hz) * 2)
        self.busy_s, self.solves, self.last_cycle = 0.0, 0, None
        self.last_report = time.monotonic()
        # The cycle runs on its own thread with absolute deadlines: an rclpy timer at 1 kHz
        # costs more in executor overhead than the work itself. Callbacks and the cycle
        # share ``self.lock``.
        # A short GIL switch interval lets the cycle thread in soon after it wakes, rather
        # than up to 5 ms later while the executor thread deserialises messages.
        sys.setswitchinterval(1e-3)
        self.thread = threading.Thread(target=self.run_cycles, name='ik_cycle', daemon=True)
        self.thread.start()

    def run_cycles(self):
        period = 1.0 / self.rate_hz
        deadline = time.perf_counter()
        while not self.stop.is_set():
            deadline += period
            delay = deadline - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            elif delay < -period:
                deadline = time.perf_counter()        # overrun: start again from now
            try:
                with self.lock:
                    self.on_cycle()
            except Exception as err:  # noqa: BLE001  (a shut-down context at exit)
                if self.stop.is_set() or not self.context.ok():
                    return                            # shutting down
                self.get_logger().error(f'cycle failed: {err!r}', throttle_duration_sec=1.0)

    def close(self):
        self.stop.set()
        self.thread.join(timeout=2.0)

    # -- inputs ---------------------------------------------------------------------------
    def locked(self, callback, *first):
        """A subscription callback that runs ``callback(*first, msg)`` under the lock."""
        def call(msg):
            with self.lock:
                callback(*first, msg)
        return call

    def now_ns(self):
        return self.get_clock().now().nanoseconds

    def warn(self, text):
        self.get_logger().warn(text, throttle_duration_sec=1.0)

    def _pose(self, msg, what, now, check_age=True):
        """The pose of a command input as 4×4, or None (and a warning) when it is not
        finite, its quaternion is not unit, or (``check_age``) its stamp is too old."""
        try:
            T = pose_to_matrix(msg.pose)
        except ValueError as err:
            self.warn(f'{what} ignored: {err}')
            return None
        stamp = stamp_to_ns(msg.header.stamp)
        if check_age and stamp and now - stamp > self.max_age_ns:
            self.warn(f'{what} ignored: stamped {(now - stamp) / 1e6:.0f} ms ago '
                      f'(max_stamp_age_s {self.max_age_ns / 1e9:g})')
            return None
        return T

    def on_master(self, mtm, msg):
        now = self.now_ns()
        T = self._pose(msg, f'/{mtm}/measured_cp', now)
        if T is not None:
            self.masters[mtm].set(T, now)

    def on_gripper(self, mtm, msg):
        try:
            (opening,) = joint_positions(msg, 1)
        except ValueError as err:
            self.warn(f'/{mtm}/gripper ignored: {err}')
            return
        self.grippers[mtm].set(float(opening), self.now_ns())

    def on_measured(self, arm, msg):
        dof = ECM_CHAIN.dof if arm == 'ECM' else PSM_CHAIN.dof
        try:
            self.measured[arm].set(joint_positions(msg, dof), self.now_ns())
        except ValueError as err:
            self.warn(f'/{arm}/measured_js ignored: {err}')

    def on_ecm(self, msg):
        # Measured state is stamped with the simulation's time: no age check.
        T = self._pose(msg, '/ECM/measured_cp', self.now_ns(), check_age=False)
        if T is not None:
            self.ecm_tip.set(T, self.now_ns())

    def on_servo_cp(self, psm, msg):
        now = self.now_ns()
        T = self._pose(msg, f'/{psm}/servo_cp', now)
        if T is None:
            return
        frame = msg.header.frame_id or ECM_TIP
        if frame == ECM_TIP and self.ecm_tip.value is not None:
            T = inverse(self.bases[psm]) @ self.ecm_tip.value @ T
        elif frame == WORLD:
            T = inverse(self.bases[psm]) @ T
        elif frame != base_frame(psm):
            self.warn(f'/{psm}/servo_cp ignored: frame {frame!r} is not {ECM_TIP}, {WORLD} '
                      f'or {base_frame(psm)} (or the ECM pose is not known yet)')
            return
        self.external[psm].set(T, now)

    def on_set_scale(self, msg):
        try:
            scale = resolve_scale(msg.data)
        except ValueError as err:
            self.warn(f'/console/teleop/set_scale ignored: {err}')
            return
        for mtm, psm in self.assignment():
            master = self.masters[mtm]
            self.pairs[psm].set_scale(scale, master.value)
        self.scale_pub.publish(Float64(data=scale))

    def on_pedal(self, pedal, msg):
        if len(msg.buttons) != 1:
            self.warn(f'/footpedals/{pedal} needs buttons=[v]; ignored')
            return
        value, before = msg.buttons[0], self.pedals[pedal]
        self.pedals[pedal] = value
        if value and not before:                 # pressed or tapped: a rising edge
            if pedal == 'cam_minus':
                self.scope_deg = 30 if self.scope_deg == 0 else 0
                self.scope_pub.publish(String(data=f'{self.scope_deg}deg'))
                self.get_logger().info(f'scope switched to {self.scope_deg}°')
            elif pedal == 'arm_switch':
                self.mtmr_drives = PSMS[1] if self.mtmr_drives == PSMS[0] else PSMS[0]
                for mtm in MASTERS:
                    for psm in PSMS:
                        self.publish_state(mtm, psm, DISABLED)
                for pair in self.pairs.values():
                    pair.disable()
                self.get_logger().info(f'MTMR now drives {self.mtmr_drives}')

    def assignment(self):
        other = PSMS[1] if self.mtmr_drives == PSMS[0] else PSMS[0]
        return (('MTMR', self.mtmr_drives), ('MTML', other))

    # -- the cycle --------------------------------------------------------------------------
    def on_cycle(self):
        started = time.perf_counter()
        if self.last_cycle is not None:
            self.periods.append(started - self.last_cycle)
        self.last_cycle = started
        now = self.now_ns()
        if self.ecm_tip.value is not None:
            key = (self.ecm_tip.seq, self.scope_deg)
            if self.view_key != key:
                self.view_key = key
                self.world_view = self.ecm_tip.value @ ECM_SCOPE_TIPS[self.scope_deg] @ T_TIP_VIEW
            world_view = self.world_view
            camera = self.pedals['camera'] == 1
            self.cycle_camera(camera, now)
            hold = camera or self.pedals['clutch'] == 1
            for mtm, psm in self.assignment():
                self.cycle_arm(mtm, psm, world_view, hold, now)
        self.busy_s += time.perf_counter() - started
        if started - self.last_report >= 1.0:
            self.report(started)

    def master_pose(self, mtm):
        T, limited = self.workspace.clamp(self.masters[mtm].value)
        if limited != self.limited[mtm]:
            self.limited[mtm] = limited
            self.pubs[mtm].publish(Bool(data=limited))
        if limited:
            self.warn(f'{mtm} is outside the console workspace: the instrument stops at its '
                      'edge')
        return T

    def cycle_camera(self, pressed, now):
        fresh = all(self.masters[m].fresh(now, self.timeout_ns) for m in MASTERS)
        if not (pressed and fresh and self.measured['ECM'].value is not None):
            self.camera.release()
            return
        right, left = (self.master_pose(m)[:3, 3] for m in MASTERS)
        if not self.camera.engaged:
            q = self.measured['ECM'].value
            R_b_view = forward_kinematics(ECM_CHAIN, q)[:3, :3] @ \
                ECM_SCOPE_TIPS[self.scope_deg][:3, :3] @ R_TIP_VIEW
            self.camera.engage((right + left) / 2, right - left, q, R_b_view)
        q_ecm = self.camera.update((right + left) / 2, right - left)
        self.ecm_pub.publish(joint_state(ECM_CHAIN.joint_names,
                                         self.get_clock().now().to_msg(), q_ecm))

    def instrument_in_view(self, psm, world_view):
        return inverse(world_view) @ self.bases[psm] @ forward_kinematics(PSM_CHAIN,
                                                                          self.commanded[psm])

    def cycle_arm(self, mtm, psm, world_view, hold, now):
        pair, master, external = self.pairs[psm], self.masters[mtm], self.external[psm]
        if self.commanded[psm] is None:
            if self.measured[psm].value is None:
                return
            self.commanded[psm] = self.measured[psm].value.copy()
        changed = False
        if external.fresh(now, self.timeout_ns):
            if pair.state != DISABLED:
                pair.disable()
                self.publish_state(mtm, psm, DISABLED)
            changed = self.solve(psm, external.value, external.seq, hold_unreachable=True)
        elif master.fresh(now, self.timeout_ns):
            seq = (master.seq, self.view_key)
            if pair.state == DISABLED or (pair.state == CLUTCHED and not hold):
                pair.engage(self.master_pose(mtm), self.instrument_in_view(psm, world_view))
                self.solved[psm] = (None, True)
            if hold:
                pair.set_clutch(True, None)
            self.publish_state(mtm, psm, pair.state)
            if pair.state == FOLLOWING and self.solved[psm] != (seq, True):
                desired = pair.update(self.master_pose(mtm))
                target = inverse(self.bases[psm]) @ world_view @ desired
                changed = self.solve(psm, target, seq)
        elif pair.state == FOLLOWING:
            pair.set_clutch(True, None)          # a silent master: hold
            self.publish_state(mtm, psm, pair.state)
        if changed or now - self.last_publish[psm] >= self.hold_period_ns:
            self.publish_command(psm, now)
        self.cycle_jaw(mtm, psm)

    def solve(self, psm, target, seq, hold_unreachable=False):
        """IK toward ``target`` (4×4 in the PSM base) unless this input was already solved
        and reached; True when the command changed."""
        last_seq, converged = self.solved[psm]
        if seq == last_seq and converged:
            return False
        result = self.solver.solve(target, self.commanded[psm], max_joint_step=self.max_step)
        self.solves += 1
        if not result.reachable:
            self.warn(f'{psm}: target out of reach, '
                      + ('holding' if hold_unreachable else 'holding the closest pose')
                      + f' ({result.position_error_m * 1000:.1f} mm off)')
            self.solved[psm] = (seq, True)
            if hold_unreachable:
                return False
        else:
            self.solved[psm] = (seq, result.success)
        changed = not np.array_equal(result.q, self.commanded[psm])
        self.commanded[psm] = result.q
        return changed

    def publish_command(self, psm, now):
        self.last_publish[psm] = now
        stamp = self.get_clock().now().to_msg()
        q = self.commanded[psm]
        self.pubs[psm]['servo_jp'].publish(joint_state(PSM_CHAIN.joint_names, stamp, q))
        if self.ecm_tip.value is not None:
            T_base_tip = forward_kinematics(PSM_CHAIN, q)
            T_tip = inverse(self.ecm_tip.value) @ self.bases[psm] @ T_base_tip
            self.pubs[psm]['setpoint_cp'].publish(pose_stamped(T_tip, ECM_TIP, stamp))

    def cycle_jaw(self, mtm, psm):
        gripper = self.grippers[mtm]
        if gripper.value is None:
            return
        pair = self.pairs[psm]
        before = pair._jaw
        jaw = pair.jaw(gripper.value, 1.0 / self.rate_hz)
        if before is None or jaw != before or gripper.seq != getattr(pair, 'jaw_seq', None):
            pair.jaw_seq = gripper.seq
            self.pubs[psm]['jaw'].publish(joint_state(['jaw'], self.get_clock().now().to_msg(),
                                                      [jaw]))

    def publish_state(self, mtm, psm, state):
        if self.last_states.get((mtm, psm)) == state:
            return
        self.last_states[mtm, psm] = state
        state_pub, following_pub = self.pubs[mtm, psm]
        state_pub.publish(String(data=state))
        following_pub.publish(Bool(data=state == FOLLOWING))
        self.get_logger().info(f'{mtm}_{psm}: {state}')

    def report(self, now_s):
        """Achieved cycle rate and jitter over the last ~2 s, as JSON on /ik_controller/timing."""
        elapsed = now_s - self.last_report
        periods = np.array(self.periods) if self.periods else np.zeros(1)
        stats = {'rate_hz': len(self.periods) / max(float(periods.sum()), 1e-9),
                 'target_rate_hz': self.rate_hz,
                 'period_p50_ms': float(np.percentile(periods, 50)) * 1e3,
                 'period_p99_ms': float(np.percentile(periods, 99)) * 1e3,
                 'period_max_ms': float(periods.max()) * 1e3,
                 'busy_fraction': self.busy_s / elapsed, 'ik_solves_per_s': self.solves / elapsed}
        self.busy_s, self.solves, self.last_report = 0.0, 0, now_s
        if not all(math.isfinite(v) for v in stats.values()):
            return
        self.timing_pub.publish(String(data=json.dumps(stats)))


def main(args=None):
    sys.exit(run_node(IKController, args))

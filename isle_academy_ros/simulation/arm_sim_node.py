"""arm_sim: the PyBullet patient side as a node.

One thread owns the PyBullet world and steps it at ``physics_rate_hz``, paced to wall
time; ROS callbacks only validate commands and leave them in latest-wins slots, and a
timer publishes the last state snapshot at ``publish_rate_hz`` in CRTK form.
"""
import collections
import json
import sys
import threading
import time

from geometry_msgs.msg import PoseStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from isle_academy_ros.config import share_path
from isle_academy_ros.control.cart import CART_PARAMETER_DEFAULTS, cart_from_parameters
from isle_academy_ros.geometry import inverse
from isle_academy_ros.geometry.frames import ECM_TIP, WORLD, base_frame
from isle_academy_ros.shell.messages import joint_positions, joint_state, ns_to_stamp, \
    pose_stamped
from isle_academy_ros.shell.node_main import run_node
from isle_academy_ros.shell.qos import EVENTS, LATCHED, STREAM
from isle_academy_ros.simulation.world import PSM_ARMS, World, WorldConfig


class SimLoop(threading.Thread):
    """Steps the world in real time; the only thread that touches PyBullet."""

    def __init__(self, world: World, clock_ns, snapshot_every: int):
        super().__init__(name='pybullet', daemon=True)
        self.world = world
        self.clock_ns = clock_ns
        self.snapshot_every = max(1, snapshot_every)
        self.commands = {}
        self.lock = threading.Lock()
        self.events = collections.deque(maxlen=10000)
        self.snapshot = None
        self.stop_requested = threading.Event()
        self.error = None

    def command(self, key, value):
        with self.lock:
            self.commands[key] = value

    def run(self):
        try:
            self._loop()
        except Exception as err:  # noqa: BLE001 — reported by the node, which then exits
            self.error = err

    def _loop(self):
        period_s = self.world.step_ns / 1e9
        next_step = time.monotonic()
        steps = 0
        while not self.stop_requested.is_set():
            with self.lock:
                commands, self.commands = self.commands, {}
            for (kind, arm), value in commands.items():
                if kind == 'joints':
                    self.world.set_joint_setpoint(arm, value)
                elif kind == 'jaw':
                    self.world.set_jaw_setpoint(arm, value)
                elif kind == 'scene':
                    self.world.set_scene(value)
            for event in self.world.step():
                event['sim_time_ns'] = event['stamp_ns']
                event['stamp_ns'] = self.clock_ns()
                self.events.append(event)
            steps += 1
            if steps % self.snapshot_every == 0:
                states = {arm: self.world.arm_state(arm) for arm in self.world.arms}
                with self.lock:
                    self.snapshot = (self.clock_ns(), states)
            next_step += period_s
            delay = next_step - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            elif delay < -0.1:  # far behind (machine busy): drop the debt, do not sprint
                next_step = time.monotonic()


class ArmSim(Node):
    def __init__(self):
        super().__init__('arm_sim')
        for name, default in CART_PARAMETER_DEFAULTS.items():
            self.declare_parameter(name, default)
        physics_hz = self.declare_parameter('physics_rate_hz', 1000.0).value
        publish_hz = self.declare_parameter('publish_rate_hz', 100.0).value
        gui = self.declare_parameter('gui', False).value
        home = self.declare_parameter('psm_home_joint_positions',
                                      [0.0, 0.0, 0.12, 0.0, 0.0, 0.0]).value
        cart = cart_from_parameters(lambda n: self.get_parameter(n).value)
        self.bases = cart.bases
        config = WorldConfig(psm_urdf=share_path('urdf', 'psm.urdf'),
                             ecm_urdf=share_path('urdf', 'ecm.urdf'), bases=cart.bases,
                             psm_home=tuple(home), ecm_joint_positions=cart.ecm_joint_positions,
                             physics_rate_hz=physics_hz)
        self.world = World(config, gui=gui)
        self.loop = SimLoop(self.world, lambda: self.get_clock().now().nanoseconds,
                            int(physics_hz / publish_hz))
        self.pubs = {}
        for arm in self.world.arms:
            for topic, kind in (('measured_js', JointState), ('setpoint_js', JointState),
                                ('measured_cp', PoseStamped), ('local/measured_cp', PoseStamped)):
                self.pubs[arm, topic] = self.create_publisher(kind, f'/{arm}/{topic}', STREAM)
            self.create_subscription(JointState, f'/{arm}/servo_jp',
                                     lambda msg, a=arm: self.on_servo_jp(a, msg), STREAM)
        for arm in PSM_ARMS:
            self.pubs[arm, 'jaw'] = self.create_publisher(JointState, f'/{arm}/jaw/measured_js',
                                                          STREAM)
            self.create_subscription(JointState, f'/{arm}/jaw/servo_jp',
                                     lambda msg, a=arm: self.on_jaw(a, msg), STREAM)
        self.events_pub = self.create_publisher(String, '/sim/events', EVENTS)
        self.create_subscription(String, '/scenario/scene', self.on_scene, LATCHED)
        self.create_timer(1.0 / publish_hz, self.publish_state)
        self.loop.start()

    def on_servo_jp(self, arm, msg):
        try:
            q = joint_positions(msg, len(self.world.arms[arm].joints))
        except ValueError as err:
            self.get_logger().warn(f'/{arm}/servo_jp ignored: {err}', throttle_duration_sec=1.0)
            return
        self.loop.command(('joints', arm), q)

    def on_jaw(self, arm, msg):
        try:
            (jaw,) = joint_positions(msg, 1)
        except ValueError as err:
            self.get_logger().warn(f'/{arm}/jaw/servo_jp ignored: {err}', throttle_duration_sec=1.0)
            return
        self.loop.command(('jaw', arm), float(jaw))

    def on_scene(self, msg):
        try:
            scene = json.loads(msg.data)
            props = scene['props']
            if not isinstance(props, list):
                raise ValueError('props is not a list')
        except (ValueError, KeyError, TypeError) as err:
            self.get_logger().warn(f'/scenario/scene ignored: {err}')
            return
        self.loop.command(('scene', None), scene)

    def publish_state(self):
        if self.loop.error is not None:
            self.get_logger().fatal(f'physics thread failed: {self.loop.error!r}')
            raise SystemExit(1)
        while self.loop.events:
            self.events_pub.publish(String(data=json.dumps(self.loop.events.popleft())))
        with self.loop.lock:
            snapshot = self.loop.snapshot
        if snapshot is None:
            return
        now_ns, states = snapshot
        stamp = ns_to_stamp(now_ns)
        ecm_tip_world = states['ECM'].tip_world
        world_to_camera = inverse(ecm_tip_world)
        for arm, state in states.items():
            self.pubs[arm, 'measured_js'].publish(joint_state(
                state.names, stamp, state.position, state.velocity, state.effort))
            self.pubs[arm, 'setpoint_js'].publish(joint_state(state.names, stamp, state.setpoint))
            local = inverse(self.bases[arm]) @ state.tip_world
            self.pubs[arm, 'local/measured_cp'].publish(pose_stamped(local, base_frame(arm), stamp))
            if arm == 'ECM':
                self.pubs[arm, 'measured_cp'].publish(pose_stamped(state.tip_world, WORLD, stamp))
            else:
                self.pubs[arm, 'measured_cp'].publish(
                    pose_stamped(world_to_camera @ state.tip_world, ECM_TIP, stamp))
                self.pubs[arm, 'jaw'].publish(joint_state(['jaw'], stamp, [state.jaw_position]))

    def close(self):
        self.loop.stop_requested.set()
        self.loop.join(timeout=2.0)
        self.world.close()


def main(args=None):
    sys.exit(run_node(ArmSim, args))

"""arm_sim: the PyBullet patient side as a node.

One thread owns the PyBullet world and steps it at ``physics_rate_hz``: paced to wall
time × ``real_time_factor`` (0: as fast as possible), publishing ``/clock`` from the
simulation when ``publish_clock`` (then every stamp is simulation time). ROS callbacks
only validate commands and leave them in latest-wins slots; the physics thread publishes
CRTK state every ``1/publish_rate_hz`` of simulated time, events as they happen, the
scene (markers, instruments in view) at ``scene_rate_hz`` and the endoscope image at
``endoscope.rate_hz``.

On simulated time the physics can outrun the rest of the graph on a small machine; with
``publish_clock`` the loop therefore holds while the newest stamp on any of
``pace_topics`` (heard within the last ``pace_silence_s`` of wall time) lags the simulation by more
than ``pace_max_lead_s``, so every node keeps up and a session plays out as on wall time.
While it holds, ``/clock`` is said again every ``CLOCK_REPEAT_S``: a node that missed the
last one (stopped or starved meanwhile) would otherwise wait for a time that never comes,
and hold the physics with it until its topic counts as silent.

The PyBullet world module is imported only once the parameters have passed their checks:
importing pybullet prints its build time on stderr, which would spoil the one-line error
of a bad parameter.
"""
from __future__ import annotations

import json
import sys
import threading
import time
from dataclasses import replace
from typing import TYPE_CHECKING

from geometry_msgs.msg import PoseStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_msgs.msg import Bool, String
from visualization_msgs.msg import MarkerArray

from isle_academy_ros.config import ConfigError, ParameterError, share_path
from isle_academy_ros.robot.kinematics import ECM_SCOPE_TIPS
from isle_academy_ros.geometry import inverse
from isle_academy_ros.interfaces.codec import to_text
from isle_academy_ros.interfaces.scene import Scene
from isle_academy_ros.geometry.frames import ECM_TIP, WORLD, base_frame
from isle_academy_ros.shell.cart_parameters import CART_PARAMETERS, cart_from_values
from isle_academy_ros.shell.graph_node import GraphNode
from isle_academy_ros.shell.messages import joint_positions, joint_state, ns_to_stamp, \
    pose_stamped, rgb_image, stamp_to_ns
from isle_academy_ros.shell.node_main import run_node
from isle_academy_ros.shell.parameters import Parameter, declare_parameters, in_range, length, \
    non_negative, positive
from isle_academy_ros.shell.corridor_edge import received
from isle_academy_ros.shell.refusals import refusal_log
from isle_academy_ros.shell.qos import EVENTS, LATCHED, LATEST, SCORED_STREAM, STREAM
from isle_academy_ros.shell.realtime import MAX_PRIORITY, schedule_this_thread
from isle_academy_ros.simulation.camera import CameraModel, camera_from_parameters
from isle_academy_ros.simulation.markers import camera_info, marker_array
from isle_academy_ros.simulation.pacing import Pacer, PhysicsCounts, physics_timing
from isle_academy_ros.simulation.world_config import SCENE_RATE_HZ, STATE_RATE_HZ, WorldConfig, \
    world_config
from isle_academy_ros.robot.arms import JAW_JOINTS, PSM_HOME_JOINTS

if TYPE_CHECKING:
    from isle_academy_ros.simulation.world import World

__all__ = ['ArmSim', 'SimLoop', 'PARAMETERS', 'main']


#: While the physics is held (simulated time), ``/clock`` is published again this often
#: (wall s), unchanged.
CLOCK_REPEAT_S = 0.05


class SimLoop(threading.Thread):
    """Steps the world; the only thread that touches PyBullet. ``every``: steps between
    state, scene and image outputs (0: never); ``sink``: the node's publishing side;
    ``priority``: SCHED_FIFO for this thread when it is paced (``real_time_factor`` > 0:
    it sleeps between steps; unpaced it never does and keeps the normal scheduler)."""

    def __init__(self, world: World, sink, every: dict, real_time_factor: float,
                 may_advance=None, priority: int = 0):
        super().__init__(name='pybullet', daemon=True)
        self.priority = priority if real_time_factor > 0 else 0
        self.scheduling: str | None = None
        self.may_advance = may_advance
        self.world = world
        self.sink = sink
        self.every = every
        self.real_time_factor = real_time_factor
        self.commands = {}
        self.lock = threading.Lock()
        self.stop_requested = threading.Event()
        self.error = None
        # counted by the physics thread, read once a second by the node (counts())
        self.steps = self.states = self.behind = 0
        self.held_s = 0.0

    def command(self, key, value):
        with self.lock:
            self.commands[key] = value

    def run(self):
        self.scheduling = schedule_this_thread(self.priority)
        try:
            self._loop()
        except Exception as err:  # noqa: BLE001 — reported by the node, which then exits
            self.error = err

    def counts(self) -> PhysicsCounts:
        return PhysicsCounts(self.steps, self.states, self.behind, self.held_s)

    def _due(self, what, steps):
        return self.every[what] and steps % self.every[what] == 0

    def _loop(self):
        world, sink = self.world, self.sink
        period_s = world.step_ns / 1e9 / self.real_time_factor if self.real_time_factor else 0.0
        next_step = time.monotonic()
        steps = 0
        clock_told = time.monotonic()
        while not self.stop_requested.is_set():
            if self.may_advance is not None and not self.may_advance(world.time_ns):
                # Held: say the time again now and then, so a node that missed the last
                # /clock (stopped, or starved, while it went out) catches up and lets go.
                if self.every['clock'] and time.monotonic() - clock_told >= CLOCK_REPEAT_S:
                    sink.publish_clock(world.time_ns)
                    clock_told = time.monotonic()
                held = time.monotonic()
                time.sleep(0.001)
                self.held_s += time.monotonic() - held
                continue
            with self.lock:
                commands, self.commands = self.commands, {}
            for (kind, arm), value in commands.items():
                if kind == 'joints':
                    world.set_joint_setpoint(arm, value)
                elif kind == 'jaw':
                    world.set_jaw_setpoint(arm, value)
                elif kind == 'scene':
                    world.set_scene(value)
            events = world.step()
            steps += 1
            if self._due('clock', steps):
                sink.publish_clock(world.time_ns)
                clock_told = time.monotonic()
            self.steps = steps
            if self._due('state', steps):
                sink.publish_state(world.time_ns, {a: world.arm_state(a) for a in world.arms},
                                   world.prop_poses())
                self.states += 1
            if events:
                sink.publish_events(world.time_ns, events)
            if self._due('scene', steps):
                sink.publish_scene(world.time_ns, world.scene_markers(), dict(world.counters))
            if self._due('image', steps):
                sink.publish_image(world.time_ns, world.render(sink.camera, sink.scope_tip))
            if period_s:
                next_step += period_s
                delay = next_step - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
                elif delay < -0.1:  # far behind (machine busy): drop the debt, do not sprint
                    next_step = time.monotonic()
                    self.behind += 1
            elif steps % 50 == 0:
                time.sleep(0)  # let the executor thread take the commands


PARAMETERS = (
    *CART_PARAMETERS,
    Parameter('physics_rate_hz', WorldConfig.physics_rate_hz, positive),
    Parameter('publish_rate_hz', STATE_RATE_HZ, positive),
    Parameter('scene_rate_hz', SCENE_RATE_HZ, positive),
    Parameter('real_time_factor', 1.0, non_negative),
    Parameter('realtime_priority', 0, in_range(0, MAX_PRIORITY)),
    Parameter('publish_clock', False),
    Parameter('clock_rate_hz', 100.0, positive),
    Parameter('gui', False),
    Parameter('psm_home_joint_positions', list(PSM_HOME_JOINTS), length(6)),
    Parameter('grasp_release_force_n', WorldConfig.grasp_release_force_n, positive),
    # off by default: the CPU renderer costs ~45 % of a core at 15 Hz
    Parameter('endoscope.enabled', False),
    Parameter('endoscope.width', CameraModel.width, positive),
    Parameter('endoscope.height', CameraModel.height, positive),
    Parameter('endoscope.rate_hz', 15.0, positive),
    Parameter('endoscope.fov_y_deg', CameraModel.fov_y_deg,
              in_range(0.0, 180.0, low_open=True, high_open=True)),
    Parameter('endoscope.near_m', CameraModel.near_m, positive),
    Parameter('endoscope.far_m', CameraModel.far_m, positive),
    Parameter('pace_topics', ['/PSM1/servo_jp', '/MTMR/measured_cp', '/feet/left/pose']),
    Parameter('pace_max_lead_s', 0.05, positive),
    Parameter('pace_silence_s', 2.0, positive),
)


def _urdf(name):
    """A URDF of the package's share directory, which must be there."""
    path = share_path('urdf', name)
    if not path.is_file():
        raise ConfigError(f'{path}: no such URDF file (is the package installed? '
                          'run `make venv`)')
    return path


class ArmSim(GraphNode):
    def __init__(self, **options):
        super().__init__('arm_sim', **options)
        p = declare_parameters(self, PARAMETERS)
        if not p['endoscope.far_m'] > p['endoscope.near_m']:
            raise ParameterError(self.get_name(), 'endoscope.far_m',
                                 f"must be > endoscope.near_m ({p['endoscope.near_m']}), "
                                 f"got {p['endoscope.far_m']}")
        cart = cart_from_values(self.get_name(), p)
        self.bases = cart.bases
        get = p.get
        self.camera = camera_from_parameters(get)
        self.sim_clock = p['publish_clock']
        from isle_academy_ros.simulation import world as physics  # see the module docstring
        self.psm_arms = physics.PSM_ARMS
        config = world_config(get, psm_urdf=_urdf('psm.urdf'), ecm_urdf=_urdf('ecm.urdf'),
                              bases=cart.bases, ecm_joint_positions=cart.ecm_joint_positions)
        self.world = physics.World(config, gui=p['gui'])
        self.joint_names = {arm: self.world.arm_state(arm).names for arm in self.world.arms}

        def steps(rate_hz):
            return max(1, int(round(p['physics_rate_hz'] / rate_hz)))
        every = {'state': steps(p['publish_rate_hz']), 'scene': steps(p['scene_rate_hz']),
                 'clock': steps(p['clock_rate_hz']) if p['publish_clock'] else 0,
                 'image': steps(p['endoscope.rate_hz']) if p['endoscope.enabled'] else 0}
        self._pace_subscriptions(p)
        self.loop = SimLoop(self.world, self, every, p['real_time_factor'],
                            self.may_advance if self.sim_clock else None,
                            priority=p['realtime_priority'])
        self._create_endpoints(every)
        self.create_timer(0.5, self.check_loop)
        self.state_rate_hz = p['physics_rate_hz'] / every['state']
        self.timing_pub = self.create_publisher(String, '/arm_sim/timing', STREAM)
        self.timing_since = (time.monotonic(), self.loop.counts())
        self.scheduling_said = False   # the physics thread's scheduling is logged once
        self.create_timer(1.0, self.report_timing)
        self.loop.start()

    def _pace_subscriptions(self, p):
        self.pacer = Pacer(int(p['pace_max_lead_s'] * 1e9), p['pace_silence_s'])
        # A pace topic this node takes anyway (a servo_jp) is timed in its own callback.
        self.pace_topics = set(p['pace_topics']) if self.sim_clock else set()
        own = {f'/{arm}/servo_jp' for arm in self.world.arms}
        for topic in self.pace_topics - own:
            kind = JointState if topic.endswith(('servo_jp', '_js')) else PoseStamped
            self.create_subscription(kind, topic, lambda m, t=topic: self.on_pace(t, m), LATEST)

    def _create_endpoints(self, every):
        self.pubs = {}
        for arm in self.world.arms:
            # the arm states are scored: every sample is kept for a reader to repair
            for topic, kind, qos in (('measured_js', JointState, SCORED_STREAM),
                                     ('setpoint_js', JointState, STREAM),
                                     ('measured_cp', PoseStamped, STREAM),
                                     ('local/measured_cp', PoseStamped, STREAM)):
                self.pubs[arm, topic] = self.create_publisher(kind, f'/{arm}/{topic}', qos)
            self.create_subscription(JointState, f'/{arm}/servo_jp',
                                     lambda msg, a=arm: self.on_servo_jp(a, msg), LATEST)
        for arm in self.psm_arms:
            self.pubs[arm, 'jaw'] = self.create_publisher(JointState, f'/{arm}/jaw/measured_js',
                                                          STREAM)
            self.pubs[arm, 'in_view'] = self.create_publisher(Bool, f'/{arm}/in_view', EVENTS)
            self.create_subscription(JointState, f'/{arm}/jaw/servo_jp',
                                     lambda msg, a=arm: self.on_jaw(a, msg), LATEST)
        self.events_pub = self.create_publisher(String, '/sim/events', EVENTS)
        self.counters_pub = self.create_publisher(String, '/sim/counters', LATCHED)
        self.markers_pub = self.create_publisher(MarkerArray, '/sim/scene_markers', STREAM)
        self.prop_pubs = {}
        if every['image']:
            self.image_pub = self.create_publisher(Image, '/endoscope/image_raw', STREAM)
            self.info_pub = self.create_publisher(CameraInfo, '/endoscope/camera_info', STREAM)
        if self.sim_clock:
            self.clock_pub = self.create_publisher(Clock, '/clock', STREAM)
        self.in_view = {}
        self.last_tips = None
        self.scope_tip = ECM_SCOPE_TIPS[0]
        self.create_subscription(String, '/scenario/scene', self.on_scene, LATCHED)
        self.create_subscription(String, '/ECM/scope', self.on_scope, LATCHED)

    # -- commands (executor thread) ---------------------------------------------------
    def on_servo_jp(self, arm, msg):
        if f'/{arm}/servo_jp' in self.pace_topics:
            self.on_pace(f'/{arm}/servo_jp', msg)
        try:
            q = joint_positions(msg, len(self.world.arms[arm].joints), self.joint_names[arm])
        except ValueError as err:
            refusal_log(self).refused(f'/{arm}/servo_jp', str(err))
            return
        self.loop.command(('joints', arm), q)

    def on_jaw(self, arm, msg):
        try:
            (jaw,) = joint_positions(msg, 1, JAW_JOINTS)
        except ValueError as err:
            refusal_log(self).refused(f'/{arm}/jaw/servo_jp', str(err))
            return
        self.loop.command(('jaw', arm), float(jaw))

    def on_scene(self, msg):
        scene = received(self, Scene, msg, '/scenario/scene')
        if scene is None:
            return
        for prop in scene.props:
            if prop.movable and prop.name not in self.prop_pubs:
                self.prop_pubs[prop.name] = self.create_publisher(
                    PoseStamped, f'/sim/props/{prop.name}/pose', STREAM)
        self.loop.command(('scene', None), scene)

    def on_scope(self, msg):
        """The endoscope in use ('0deg' or '30deg', from ik_controller): the image and the
        instruments-in-view test look through it."""
        try:
            angle = int(msg.data.removesuffix('deg'))
            self.scope_tip = ECM_SCOPE_TIPS[angle]
        except (ValueError, KeyError):
            refusal_log(self).refused('/ECM/scope', f'{msg.data[:40]!r} is not one of '
                                      f'{[f"{a}deg" for a in sorted(ECM_SCOPE_TIPS)]}')

    def on_pace(self, topic, msg):
        self.pacer.heard(topic, stamp_to_ns(msg.header.stamp), time.monotonic())

    def may_advance(self, sim_ns):
        """Whether the physics may step on: no live pace topic lags too far behind."""
        return self.pacer.may_advance(sim_ns, time.monotonic())

    def report_timing(self):
        """How the physics kept up over the last second (wall), JSON on /arm_sim/timing."""
        now, counts = time.monotonic(), self.loop.counts()
        (since, before), self.timing_since = self.timing_since, (now, counts)
        if now > since:
            timing = physics_timing(before, counts, now - since, self.world.step_ns / 1e9,
                                    self.state_rate_hz)
            timing['scheduling'] = self.loop.scheduling
            if self.loop.scheduling is not None and not self.scheduling_said:
                self.scheduling_said = True
                self.get_logger().info(f'physics thread: {self.loop.scheduling}')
            self.timing_pub.publish(String(data=json.dumps(timing)))

    def check_loop(self):
        if self.loop.error is not None:
            self.get_logger().fatal(f'physics thread failed: {self.loop.error!r}')
            raise SystemExit(1)

    # -- outputs (physics thread) -------------------------------------------------------
    def stamp_ns(self, sim_ns):
        return sim_ns if self.sim_clock else self.get_clock().now().nanoseconds

    def publish_state(self, sim_ns, states, props):
        stamp = ns_to_stamp(self.stamp_ns(sim_ns))
        world_to_camera = inverse(states['ECM'].tip_world)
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
                self.pubs[arm, 'jaw'].publish(joint_state(JAW_JOINTS, stamp, [state.jaw_position]))
        for name, T in props.items():
            if name in self.prop_pubs:
                self.prop_pubs[name].publish(pose_stamped(T, WORLD, stamp))
        self.last_tips = (states['ECM'].tip_world, {a: states[a].tip_world for a in self.psm_arms})

    def publish_clock(self, sim_ns):
        self.clock_pub.publish(Clock(clock=ns_to_stamp(sim_ns)))

    def publish_events(self, sim_ns, events):
        now_ns = self.stamp_ns(sim_ns)
        for event in events:
            event = replace(event, stamp_ns=now_ns, sim_time_ns=event.stamp_ns)
            self.events_pub.publish(String(data=to_text(event)))

    def publish_scene(self, sim_ns, markers, counters):
        stamp = ns_to_stamp(self.stamp_ns(sim_ns))
        self.markers_pub.publish(marker_array(markers, stamp, WORLD, self.last_tips))
        self.counters_pub.publish(String(data=json.dumps(counters, sort_keys=True)))
        if self.last_tips is None:
            return
        ecm, tips = self.last_tips
        for arm, tip in tips.items():
            seen = self.camera.in_view(ecm @ self.scope_tip, tip[:3, 3])
            self.pubs[arm, 'in_view'].publish(Bool(data=seen))

    def publish_image(self, sim_ns, rgb):
        stamp = ns_to_stamp(self.stamp_ns(sim_ns))
        self.image_pub.publish(rgb_image(rgb, stamp, ECM_TIP))
        self.info_pub.publish(camera_info(self.camera, stamp, ECM_TIP))

    def close(self):
        self.loop.stop_requested.set()
        self.loop.join(timeout=2.0)
        self.world.close()


def main(args=None):
    sys.exit(run_node(ArmSim, args))

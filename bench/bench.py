"""make bench: the hot paths of the graph, each as a ratio to a baseline timed in the
same run on the same machine (absolute numbers drift with load; ratios much less).

- physics: stepping the busiest scene (both arms moving, the Wrist Articulation props
  with contacts, plus movable rings hanging on detachable towers; contact, grasp,
  attachment and fall monitoring) against stepping the bare arms with PyBullet alone; the
  real-time factor at 1 kHz without and with the endoscope image (320×240, 15 Hz).
- IK: one warm-started Newton-Raphson solve against one FK + Jacobian evaluation; and
  random reachable targets from near and far starts, ours against
  ``pybullet.calculateInverseKinematics`` (at its default-like and at its most accurate
  settings) and ikpy on the same URDF, as ratios (``--full`` or ``ISLE_BENCH_FULL=1``:
  10,000 targets for every solver, several minutes; default: a few hundred).
- teleop latency: master pose → ``servo_jp`` in another process (arm_sim + ik_controller)
  against a bare rclpy relay, p50 / p99; and ik_controller's achieved cycle rate.
- scoring: the final recompute per joint sample against one link-frames evaluation.
- offline score: `score` on a synthetic 40 s two-arm session bag, as × real time, against
  only reading the same messages from the bag.
- replay timing: inter-message timing error (p50, p99, max) of the replay loop at rate
  1.0 publishing raw bytes with rclpy, 5 s of a 1.2 kHz topic mix, against a naive
  sleep-until-deadline loop.
- console latency (bench/console_latency.py): in headless Chromium, a key event → the
  right master → PSM1's pose back in the page, p50 / p99, against the bare WebSocket +
  bridge echo of the master pose in the same run; the page's frame time; the bridge's and
  Chromium's CPU.
- simulated-time demo: the whole demo through bringup on wall time and with
  ``--sim-time``, wall seconds of each as a ratio (>1: faster than real time), and both
  final totals.
- graph budget (bench/graph_budget.py): the whole demo graph on wall time, measured from
  outside: each node's CPU share and the sum, resident memory, how soon it is ready,
  ik_controller's wake-up gaps, arm_sim's real-time factor and state rate, the busiest
  topics' message rates (issue 14's goals beside them).
- pedal latency (bench/pedal_latency.py): a tracked foot pushes the clutch; first tracker
  sample below the press height → ``/footpedals/clutch`` pressed, p50 / p99, with the two
  pedal nodes alone and beside the running demo graph (issue 14's goal: p50 ≤ debounce +
  10 ms).
- portal: the trainee dashboard of a real ``portal`` process over 10,000 stored sessions
  in pages/s against a static file of the same server, and ingest throughput in
  sessions/s against scoring the same bags alone (``bench/portal_bench.py``).

``bench.py NAME ...`` runs only the entries whose name starts with one of the NAMEs.
"""
import json
import math
import os
import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
os.environ.setdefault('AMENT_PREFIX_PATH', sys.prefix)

from isle_academy_ros.analytics.scoring import SessionScorer  # noqa: E402
from isle_academy_ros.robot.cart import CART_PARAMETER_DEFAULTS, cart_from_parameters  # noqa: E402
from isle_academy_ros.control.ik import IKSolver  # noqa: E402
from isle_academy_ros.robot.kinematics import PSM_CHAIN, forward_kinematics, \
    forward_kinematics_and_body_jacobian, link_frames  # noqa: E402
from isle_academy_ros.geometry.se3 import rotation_angle, rotation_to_quaternion  # noqa: E402
from isle_academy_ros.scenarios.definition import load_scenario, scene_for_repetition  # noqa: E402
from isle_academy_ros.simulation.camera import CameraModel  # noqa: E402
from isle_academy_ros.simulation.world import World, WorldConfig  # noqa: E402

SCENARIO = REPO / 'config' / 'scenarios' / 'wrist_articulation_1.yaml'
RESULTS = REPO / 'bench' / 'results'
FULL = '--full' in sys.argv or os.environ.get('ISLE_BENCH_FULL') == '1'


def best_of(function, repeats=5):
    """The fastest of ``repeats`` timings (s) of ``function()``."""
    timings = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        timings.append(time.perf_counter() - start)
    return min(timings)


def physics(steps=3000):
    cart = cart_from_parameters(CART_PARAMETER_DEFAULTS.__getitem__)
    config = WorldConfig(REPO / 'urdf' / 'psm.urdf', REPO / 'urdf' / 'ecm.urdf', cart.bases)
    busy = World(config)
    scene = scene_for_repetition(load_scenario(SCENARIO), 0)
    for k, y in enumerate((-0.15, -0.1, 0.1, 0.15)):  # rings hanging on towers
        scene['props'] += [
            {'name': f'tower_{k}', 'role': 'tower', 'shape': 'cylinder', 'radius_m': 0.002,
             'length_m': 0.03, 'mass_kg': 0.01, 'attach_force_n': 2.0,
             'position_m': [0.1, y, 0.05], 'orientation_xyzw': [0.7071068, 0, 0, 0.7071068]},
            {'name': f'ring_{k}', 'role': 'ring', 'shape': 'ring', 'radius_m': 0.01,
             'thickness_m': 0.002, 'mass_kg': 0.003, 'position_m': [0.1, y, 0.0419],
             'orientation_xyzw': [0.7071068, 0, 0, 0.7071068]}]
    busy.set_scene(scene)
    bare = World(config)
    contacts = []
    camera = CameraModel()

    def run_busy():
        for k in range(steps):
            t = k / 1000.0
            for arm, sign in (('PSM1', 1.0), ('PSM2', -1.0)):
                if k % 5 == 0:  # 200 Hz commands, as ik_controller sends them
                    busy.set_joint_setpoint(arm, [0.15 * math.sin(t) * sign,
                                                  0.1 * math.sin(2 * t), 0.16 + 0.03 *
                                                  math.sin(3 * t), 0.5 * t, 0.2, -0.2])
            contacts.extend(busy.step())

    def run_bare():
        for _ in range(steps):
            bare.client.stepSimulation()
    busy_s, bare_s = best_of(run_busy, 3), best_of(run_bare, 3)
    render_s = best_of(lambda: busy.render(camera), 5)
    with_image_s = busy_s + render_s * 15.0 * steps / 1000.0  # 15 images per simulated s
    busy.close()
    bare.close()
    return {'busy scene steps/s': steps / busy_s, 'bare arms steps/s': steps / bare_s,
            'ratio busy/bare time': busy_s / bare_s,
            'real-time factor at 1 kHz': steps / busy_s / 1000.0,
            'endoscope ms per 320x240 image': render_s * 1e3,
            'RTF at 1 kHz + endoscope 15 Hz': steps / with_image_s / 1000.0,
            'events seen': len(contacts)}


def inverse_kinematics(cycles=1000, rate_hz=200.0):
    solver = IKSolver(PSM_CHAIN, max_iterations=20, position_tolerance_m=1e-5,
                      orientation_tolerance_rad=1e-4)
    times = np.arange(cycles) / rate_hz
    path = np.array([[0.3 * math.sin(0.5 * t), 0.2 * math.sin(0.3 * t),
                      0.15 + 0.05 * math.sin(0.7 * t), math.sin(0.2 * t),
                      0.4 * math.sin(0.9 * t), 0.3 * math.sin(1.1 * t)] for t in times])
    targets = [forward_kinematics(PSM_CHAIN, q) for q in path]
    step = np.array([1.5, 1.5, 0.15, 3.0, 3.0, 3.0]) / rate_hz
    durations = []
    q = path[0]
    for target in targets:
        start = time.perf_counter()
        q = solver.solve(target, q, max_joint_step=step).q
        durations.append(time.perf_counter() - start)
    baseline = best_of(lambda: [forward_kinematics_and_body_jacobian(PSM_CHAIN, p)
                                for p in path]) / cycles
    mean = statistics.fmean(durations)
    return {'IK solve µs (mean)': mean * 1e6,
            'IK solve µs (p99)': float(np.percentile(durations, 99)) * 1e6,
            'FK+Jacobian µs (baseline)': baseline * 1e6, 'ratio IK/FK+J': mean / baseline,
            'share of a 200 Hz cycle': mean * rate_hz}


def _write(name, data):
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / f'{name}.json').write_text(json.dumps(data, indent=2) + '\n')


def _errors(T, q):
    reached = forward_kinematics(PSM_CHAIN, q)
    return (float(np.linalg.norm(reached[:3, 3] - T[:3, 3])),
            rotation_angle(reached[:3, :3].T @ T[:3, :3]))


class _PyBulletIK:
    """pybullet.calculateInverseKinematics on urdf/psm.urdf, started from ``q_start``."""

    def __init__(self, iterations, threshold):
        import pybullet
        self.p, self.iterations, self.threshold = pybullet, iterations, threshold
        self.client = pybullet.connect(pybullet.DIRECT)
        self.body = pybullet.loadURDF(str(REPO / 'urdf' / 'psm.urdf'), useFixedBase=True,
                                      physicsClientId=self.client)
        links = {pybullet.getJointInfo(self.body, i, physicsClientId=self.client)[12].decode(): i
                 for i in range(pybullet.getNumJoints(self.body, physicsClientId=self.client))}
        self.tip = links['tool_tip']
        self.joints = [links[f'{n}_link'] for n in PSM_CHAIN.joint_names]

    def __call__(self, T, q_start):
        p = self.p
        for index, value in zip(self.joints, q_start):
            p.resetJointState(self.body, index, float(value), physicsClientId=self.client)
        q = p.calculateInverseKinematics(
            self.body, self.tip, T[:3, 3].tolist(), rotation_to_quaternion(T[:3, :3]).tolist(),
            maxNumIterations=self.iterations, residualThreshold=self.threshold,
            physicsClientId=self.client)
        return np.array(q[:6]), None


class _IkpyIK:
    """ikpy's inverse_kinematics_frame (scipy least squares) on urdf/psm.urdf."""

    def __init__(self):
        import ikpy.chain
        elements = ['base']
        for name in PSM_CHAIN.joint_names:
            elements += [name, f'{name}_link']
        with warnings.catch_warnings():
            warnings.simplefilter('ignore')
            self.chain = ikpy.chain.Chain.from_urdf_file(
                str(REPO / 'urdf' / 'psm.urdf'), base_elements=elements + ['tool_tip_joint',
                                                                        'tool_tip'],
                active_links_mask=[False] + [True] * 6 + [False])

    def __call__(self, T, q_start):
        full = self.chain.inverse_kinematics_frame(
            T, initial_position=np.concatenate([[0.0], q_start, [0.0]]), orientation_mode='all')
        return np.array(full[1:7]), None


def ik_comparison():
    """Random reachable targets (FK of random joints within our limits, insertion at the
    minimum depth or more) from near (N(0, 0.05) per joint) and far (uniform) starts."""
    ours = IKSolver(PSM_CHAIN)

    def our_solve(T, q_start):
        result = ours.solve(T, q_start)
        return result.q, result.iterations
    # The slow solvers take 10-100 ms a target: ISLE_BENCH_SLOW_TARGETS caps their count.
    slow = int(os.environ.get('ISLE_BENCH_SLOW_TARGETS', 10_000)) if FULL else 30
    solvers = {'ours': (our_solve, 10_000 if FULL else 400)}
    try:
        solvers['pybullet default-like (100 it, 1e-6)'] = (_PyBulletIK(100, 1e-6),
                                                           10_000 if FULL else 100)
        solvers['pybullet best (10000 it, 1e-15)'] = (_PyBulletIK(10_000, 1e-15), slow)
    except ImportError as err:
        print(f'  pybullet unavailable: {err}')
    try:
        solvers['ikpy 4.2.1'] = (_IkpyIK(), slow)
    except ImportError as err:
        print(f'  ikpy unavailable ({err}); pip install -r requirements.txt')
    rng = np.random.default_rng(7)
    n = max(count for _, count in solvers.values())
    q_true = rng.uniform(ours.lower, ours.upper, (n, 6))
    starts = {'near': np.clip(q_true + rng.normal(0.0, 0.05, (n, 6)), ours.lower, ours.upper),
              'far': rng.uniform(ours.lower, ours.upper, (n, 6))}
    targets = [forward_kinematics(PSM_CHAIN, q) for q in q_true]
    report, flat = {'targets': n, 'tolerance': {'position_m': 1e-6, 'orientation_rad': 1e-5}}, {}
    for mode, q_starts in starts.items():
        for name, (solve, count) in solvers.items():
            times, pos, ori, its = [], [], [], []
            for k in range(count):
                started = time.perf_counter()
                q, iterations = solve(targets[k], q_starts[k])
                times.append(time.perf_counter() - started)
                e_p, e_o = _errors(targets[k], np.clip(q, PSM_CHAIN.lower, PSM_CHAIN.upper))
                pos.append(e_p)
                ori.append(e_o)
                if iterations is not None:
                    its.append(iterations)
            pos, ori, times = np.array(pos), np.array(ori), np.array(times)
            ok = (pos <= 1e-6) & (ori <= 1e-5)
            report[f'{mode}/{name}'] = entry = {
                'targets': count, 'converged': float(ok.mean()),
                'position_error_m': {'median': float(np.median(pos)), 'max': float(pos.max())},
                'orientation_error_rad': {'median': float(np.median(ori)),
                                          'max': float(ori.max())},
                'iterations_mean': float(np.mean(its)) if its else None,
                'time_us': {'median': float(np.median(times) * 1e6),
                            'p99': float(np.percentile(times, 99) * 1e6),
                            'median_converged': float(np.median(times[ok]) * 1e6)
                            if ok.any() else None}}
            flat[f'{mode} {name[:24]} conv %'] = entry['converged'] * 100
            flat[f'{mode} {name[:24]} median µs'] = entry['time_us']['median']
            flat[f'{mode} {name[:24]} p99 µs'] = entry['time_us']['p99']
        base = report[f'{mode}/ours']['time_us']['median']
        for name in solvers:
            if name != 'ours':
                ratio = report[f'{mode}/{name}']['time_us']['median'] / base
                report[f'{mode}/{name}']['median_time_ratio_to_ours'] = ratio
                flat[f'{mode} ratio {name[:18]}/ours'] = ratio
    _write('ik_comparison_full' if FULL else 'ik_comparison_quick', report)
    return flat


def teleop_latency(steps=60):
    """arm_sim + ik_controller as processes; this process plays the console."""
    sys.path.insert(0, str(REPO / 'test'))
    import tempfile

    from geometry_msgs.msg import PoseStamped
    from ros_harness import CONFIG, DomainLease, NodeLauncher, Observer, ros_environment
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String

    from isle_academy_ros.geometry import transform
    from isle_academy_ros.shell.processes import start_process
    from isle_academy_ros.shell.messages import pose_stamped
    lease = DomainLease()
    launcher = NodeLauncher(lease.domain_id, Path(tempfile.mkdtemp(prefix='bench_teleop_')))
    observer = Observer(lease.domain_id, 'bench_console')
    try:
        launcher.start('arm_sim', param_files=[CONFIG / 'cart.yaml', CONFIG / 'arm_sim.yaml'])
        launcher.start('ik_controller', param_files=[CONFIG / 'cart.yaml',
                                                     CONFIG / 'ik_controller.yaml'])
        launcher.processes.append(start_process(
            'relay', [sys.executable, str(REPO / 'bench' / 'relay.py')],
            env=ros_environment(lease.domain_id), log_path=launcher.log_dir / 'relay.log'))
        commands = observer.collect(JointState, '/PSM1/servo_jp')
        relayed = observer.collect(JointState, '/relay/out')
        timing = observer.collect(String, '/ik_controller/timing')
        master = observer.publisher(PoseStamped, '/MTMR/measured_cp')
        relay_in = observer.publisher(PoseStamped, '/relay/in')
        home = np.array([0.35, -0.12, -0.25])

        offset = [np.zeros(3)]

        def stream():                          # the console: 100 Hz master poses
            master.publish(pose_stamped(transform(None, home + offset[0]), 'HRSV',
                                        observer.node.get_clock().now().to_msg()))
        observer.node.create_timer(0.01, stream)

        def wait(predicate, timeout_s):
            deadline = time.monotonic() + timeout_s
            while time.monotonic() < deadline and not predicate():
                time.sleep(0.0005)
            return predicate()

        def moved(q0, count):
            return next((t for t, m in commands[count:]
                         if np.max(np.abs(np.array(m.position) - q0)) > 2e-5), None)
        latencies, floor = [], []
        if not wait(lambda: len(commands) > 20 and relay_in.get_subscription_count() > 0, 60.0):
            return {'error: teleop never engaged': 1.0}
        time.sleep(0.5)
        for k in range(steps):
            q0, count = np.array(commands[-1][1].position), len(commands)
            offset[0] = np.array([0.0, 0.002 * (k % 2), 0.0])
            sent = time.monotonic_ns()
            stream()                            # the step goes out now, not at the next tick
            if wait(lambda: moved(q0, count) is not None, 1.0):
                latencies.append((moved(q0, count) - sent) / 1e6)
            time.sleep(0.1)                     # let the arm settle before the next step
            count = len(relayed)
            sent = time.monotonic_ns()
            relay_in.publish(pose_stamped(transform(None, home), 'HRSV',
                                          observer.node.get_clock().now().to_msg()))
            if wait(lambda: len(relayed) > count, 1.0):
                floor.append((relayed[count][0] - sent) / 1e6)
        wait(lambda: len(timing) > 0, 3.0)
        stats = json.loads(timing[-1][1].data) if timing else {}
        result = {'latency p50 ms': float(np.percentile(latencies, 50)),
                  'latency p99 ms': float(np.percentile(latencies, 99)),
                  'relay floor p50 ms': float(np.percentile(floor, 50)),
                  'relay floor p99 ms': float(np.percentile(floor, 99)),
                  'ratio p99 latency/floor': float(np.percentile(latencies, 99)
                                                   / np.percentile(floor, 99)),
                  'ik_controller periods/s': stats.get('rate_hz', math.nan),
                  'ik_controller wake-ups/s': stats.get('wakeups_per_s', math.nan),
                  'ik_controller wake-up gap p50 ms': stats.get('wakeup_gap_p50_ms', math.nan),
                  'ik_controller wake-up gap p99 ms': stats.get('wakeup_gap_p99_ms', math.nan),
                  'ik_controller dropped periods/s': stats.get('dropped_periods', math.nan),
                  'ik_controller busy fraction': stats.get('busy_fraction', math.nan)}
        _write('teleop_latency', {**result, 'steps': len(latencies), 'timing': stats})
        return result
    finally:
        observer.close()
        launcher.stop_all()
        lease.release()


def scoring(samples=2000):
    definition = load_scenario(SCENARIO)
    rng = np.random.default_rng(0)
    qs = [np.array([0.1, 0.1, 0.15, 0.0, 0.0, 0.0]) + rng.normal(0, 0.01, 6)
          for _ in range(samples)]

    def final():
        scorer = SessionScorer(definition, lambda q: link_frames(PSM_CHAIN, q))
        scorer.on_scenario_event({'type': 'started', 'stamp_ns': 0})
        for k, q in enumerate(qs):
            scorer.on_joint_positions('PSM1', q, k * 10_000_000)
        scorer.on_scenario_event({'type': 'passed', 'stamp_ns': samples * 10_000_000})
    total = best_of(final, 3)
    baseline = best_of(lambda: [link_frames(PSM_CHAIN, q) for q in qs], 3)
    return {'score µs per sample (live + final)': total / samples * 1e6,
            'link frames µs (baseline)': baseline / samples * 1e6,
            'ratio score/link frames': total / baseline}


def _session_bag(path, seconds=40.0, rate_hz=100.0):
    """A bag of a scored session as the demo records it (definition, events, both arms)."""
    import json
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String

    from isle_academy_ros.recording.bag_qos import OfferedQos
    from isle_academy_ros.recording.bag_writer import BagWriter
    from isle_academy_ros.recording.definitions import DefinitionCache
    from isle_academy_ros.scenarios.definition import definition_to_json
    from isle_academy_ros.shell.messages import ns_to_stamp
    definitions = DefinitionCache()
    t0 = 1_800_000_000_000_000_000
    end = t0 + int(seconds * 1e9)
    rows = [(t0 - 10**9, '/scenario/definition',
             String(data=json.dumps(definition_to_json(load_scenario(SCENARIO))))),
            (t0, '/scenario/events', String(data=json.dumps({'type': 'started', 'stamp_ns': t0}))),
            (end, '/scenario/events', String(data=json.dumps({'type': 'passed', 'stamp_ns': end})))]
    for k in range(int(seconds * rate_hz)):
        stamp = t0 + int(k * 1e9 / rate_hz)
        for arm, sign in (('PSM1', 1.0), ('PSM2', -1.0)):
            t = k / rate_hz
            q = [0.15 * math.sin(t) * sign, 0.1 * math.sin(2 * t), 0.16, 0.5 * t, 0.2, -0.2]
            rows.append((stamp + 1000, f'/{arm}/measured_js',
                         JointState(name=list(PSM_CHAIN.joint_names), position=q,
                                    velocity=[0.0] * 6, effort=[0.0] * 6)))
            rows[-1][2].header.stamp = ns_to_stamp(stamp)
    types = {'/PSM1/measured_js': 'sensor_msgs/msg/JointState',
             '/PSM2/measured_js': 'sensor_msgs/msg/JointState'}
    with BagWriter(path) as bag:
        for topic in ('/scenario/definition', '/scenario/events', '/PSM1/measured_js',
                      '/PSM2/measured_js'):
            bag.add_topic(topic, definitions.definition(types.get(topic, 'std_msgs/msg/String')),
                          [OfferedQos()])
        for log_ns, topic, msg in sorted(rows, key=lambda r: r[0]):
            bag.write(topic, serialize_message(msg), log_ns)
    return seconds


def offline_score():
    import tempfile

    from isle_academy_ros.analytics.score_keeper import SCORED_TOPICS
    from isle_academy_ros.analytics.rescore import score_bag
    from isle_academy_ros.recording.bag_reader import BagReader
    with tempfile.TemporaryDirectory() as folder:
        bag = Path(folder) / 'session'
        seconds = _session_bag(bag)
        finals = []
        score_s = best_of(lambda: finals.append(score_bag(bag).final), 3)

        def read():
            with BagReader(bag) as reader:
                for _ in reader.messages(SCORED_TOPICS):
                    pass
        read_s = best_of(read, 3)
    assert finals[-1]['state'] == 'passed'
    return {'score × real time': seconds / score_s, 'score s per session': score_s,
            'read only × real time (baseline)': seconds / read_s,
            'ratio score/read time': score_s / read_s}


def replay_timing(seconds=5.0):
    import rclpy
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    from isle_academy_ros.recording.bag_reader import BagMessage
    from isle_academy_ros.recording.replay_core import PlaybackClock, run_replay
    rng = np.random.default_rng(1)
    t0 = 1_800_000_000_000_000_000
    data = serialize_message(String(data='x' * 200))
    times = sorted({t0 + int(k * 1e9 / rate) + int(rng.integers(0, 200_000))
                    for rate in (100.0, 100.0, 200.0, 200.0, 600.0)
                    for k in range(int(seconds * rate))})
    messages = [BagMessage('/bench/replay', 'std_msgs/msg/String', data, t, t) for t in times]
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('bench_replay', context=context)
    publisher = node.create_publisher(String, '/bench/replay', 10)

    def errors_ms(sent):
        start, first = sent[0], times[0]
        return np.abs(np.array([(s - start) - (t - first) for s, t in zip(sent, times)])) / 1e6

    sent = []
    clock = PlaybackClock()

    def publish(message):
        publisher.publish(message.data)
        sent.append(time.monotonic_ns())
        clock.published()
    run_replay(lambda: messages, publish, now_ns=clock.now_ns, wait_until=clock.wait_until)
    ours = errors_ms(sent)
    naive = []
    start = time.monotonic_ns()
    for t in times:
        remaining = start + (t - times[0]) - time.monotonic_ns()
        if remaining > 0:
            time.sleep(remaining / 1e9)
        publisher.publish(data)
        naive.append(time.monotonic_ns())
    naive = errors_ms(naive)
    node.destroy_node()
    rclpy.shutdown(context=context)
    return {'messages': float(len(times)),
            'timing error p50 ms': float(np.percentile(ours, 50)),
            'timing error p99 ms': float(np.percentile(ours, 99)),
            'timing error max ms': float(ours.max()),
            'naive sleep p99 ms (baseline)': float(np.percentile(naive, 99)),
            'ratio p99 ours/naive': float(np.percentile(ours, 99) / max(np.percentile(naive, 99), 1e-9))}



def simulated_time_demo():
    """The whole demo (all nodes, recording, scoring) through bringup, once on wall time
    and once with --sim-time, in this run: wall seconds of each, their ratio, the
    simulated session length and both final totals (they must agree)."""
    import subprocess
    import tempfile
    sys.path.insert(0, str(REPO / 'test'))
    from ros_harness import DomainLease, ros_environment
    lease = DomainLease()
    root = Path(tempfile.mkdtemp(prefix='bench_demo_'))
    runs = {}
    try:
        for mode, extra in (('wall', []), ('simulated', ['--sim-time'])):
            started = time.monotonic()
            subprocess.run([str(Path(sys.prefix) / 'bin' / 'bringup'), '--domain-id',
                            str(lease.domain_id), '--bag-root', str(root / mode), '--log-dir',
                            str(root / mode / 'logs'), '--session-name', 'demo',
                            '--linger-s', '0', *extra], cwd=REPO, check=True, timeout=600,
                           env=ros_environment(lease.domain_id), stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL)
            final = json.loads((root / mode / 'demo' / 'score.json').read_text())
            runs[mode] = (time.monotonic() - started, final)
    finally:
        lease.release()
    (wall_s, wall_final), (sim_s, sim_final) = runs['wall'], runs['simulated']
    result = {'demo on wall time s': wall_s, 'demo on simulated time s': sim_s,
              'ratio wall/simulated (>1: faster than real time)': wall_s / sim_s,
              'simulated session s': sim_final['metrics'][0]['value'],
              'wall-time session s': wall_final['metrics'][0]['value'],
              'total on wall time': wall_final['total'],
              'total on simulated time': sim_final['total'],
              'totals agree (1 = yes)': float(wall_final['total'] == sim_final['total'])}
    _write('simulated_time_demo', result)
    return result

def headless_session(scenario='wrist_articulation_1'):
    """One expert session of ``scenario`` headless (the cores in lockstep, as ``cohort``
    runs it) against the same session through the whole graph on simulated time
    (bringup --sim-time --no-record), in this run: wall seconds of each, the simulated
    session lengths, and the ratios simulated/wall (> 1: faster than real time)."""
    import subprocess
    import tempfile
    from isle_academy_ros.bringup.lockstep import SessionSetup, run_session
    sys.path.insert(0, str(REPO / 'test'))
    from ros_harness import DomainLease, ros_environment
    started = time.monotonic()
    headless = run_session(SessionSetup(scenario))
    headless_wall = time.monotonic() - started
    lease = DomainLease()
    root = Path(tempfile.mkdtemp(prefix='bench_headless_'))
    try:
        started = time.monotonic()
        subprocess.run([str(Path(sys.prefix) / 'bin' / 'bringup'), '--scenario', scenario,
                        '--domain-id', str(lease.domain_id), '--sim-time', '--no-record',
                        '--log-dir', str(root / 'logs'), '--linger-s', '0',
                        '--summary-json', str(root / 'final.json')], cwd=REPO, check=True,
                       timeout=900, env=ros_environment(lease.domain_id),
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        graph_wall = time.monotonic() - started
        graph = json.loads((root / 'final.json').read_text())
    finally:
        lease.release()
    result = {'headless wall s': headless_wall,
              'headless simulated session s': headless['session_s'],
              'headless ratio simulated/wall': headless['session_s'] / headless_wall,
              'graph (bringup --sim-time) wall s': graph_wall,
              'graph simulated session s': graph['metrics'][0]['value'],
              'graph ratio simulated/wall': graph['metrics'][0]['value'] / graph_wall,
              'headless speed-up over the graph (wall)': graph_wall / headless_wall,
              'headless total': headless['total'], 'graph total': graph['total']}
    _write('headless_session', result)
    return result


def portal():
    from portal_bench import portal as run
    result = run()
    _write('portal', result)
    return result


def _graph_budget():
    sys.path.insert(0, str(REPO / 'bench'))
    from graph_budget import graph_budget
    result = graph_budget()
    _write('graph_budget', result)
    return result


def _pedal_latency():
    sys.path.insert(0, str(REPO / 'bench'))
    from pedal_latency import pedal_latency
    result = pedal_latency()
    _write('pedal_latency', result)
    return result


def _console_latency():
    sys.path.insert(0, str(REPO / 'bench'))
    from console_latency import console_latency
    result = console_latency()
    if result:
        _write('console_latency', result)
    return result


def main():
    only = [a for a in sys.argv[1:] if not a.startswith('-')]
    for name, bench in (('physics', physics), ('inverse kinematics', inverse_kinematics),
                        ('IK vs pybullet and ikpy', ik_comparison),
                        ('teleop latency', teleop_latency),
                        ('scoring', scoring), ('offline score', offline_score),
                        ('replay timing', replay_timing),
                        ('graph budget', _graph_budget),
                        ('pedal latency', _pedal_latency),
                        ('simulated-time demo', simulated_time_demo),
                        ('headless session (cohort engine)', headless_session),
                        ('portal', portal),
                        ('console latency', _console_latency)):
        if only and not any(name.startswith(o) for o in only):
            continue
        print(f'== {name}')
        for key, value in bench().items():
            print(f'  {key:<56} {value:12.3f}')


if __name__ == '__main__':
    main()

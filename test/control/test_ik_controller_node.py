"""ik_controller + arm_sim as processes, alone and through bringup: master motion moves
the simulated instrument by α in the camera view; the clutch holds it; bad input is
refused and the arm holds; latency against a bare relay and the cycle rate are printed."""
import json
import math
import os
import sys
import time

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState, Joy
from std_msgs.msg import Bool, String

from isle_academy_ros.geometry import inverse, transform
from isle_academy_ros.geometry.frames import T_TIP_VIEW
from isle_academy_ros.shell.processes import StopTimeouts, start_process
from isle_academy_ros.shell.messages import ns_to_stamp, pose_stamped, pose_to_matrix
from isle_academy_ros.shell.qos import EVENTS, LATCHED
from ros_harness import CONFIG, REPO, ros_environment

pytestmark = pytest.mark.graph

MASTER_HOME = np.array([0.35, -0.12, -0.25])
HOME_JOINTS = np.array([0.0, 0.0, 0.12, 0.0, 0.0, 0.0])   # PSM joints (rad, m)


class Console:
    """Streams a master pose at 100 Hz from the observer, like master_input would."""

    def __init__(self, observer):
        self.observer = observer
        self.position = MASTER_HOME.copy()
        self.valid = True
        self.pub = observer.publisher(PoseStamped, '/MTMR/measured_cp')
        self.clutch = observer.publisher(Joy, '/footpedals/clutch', EVENTS)
        observer.node.create_timer(0.01, self.tick)

    def tick(self):
        msg = pose_stamped(transform(None, self.position), 'HRSV',
                           self.observer.node.get_clock().now().to_msg())
        if not self.valid:
            msg.pose.orientation.w = math.nan
        self.pub.publish(msg)

    def press_clutch(self, pressed):
        self.clutch.publish(Joy(axes=[], buttons=[1 if pressed else 0]))


def start_sim_and_controller(launcher):
    launcher.start('arm_sim', param_files=[CONFIG / 'arm_sim.yaml', CONFIG / 'cart.yaml'])
    launcher.start('ik_controller', param_files=[CONFIG / 'ik_controller.yaml',
                                                 CONFIG / 'cart.yaml'])


def tip_in_view(messages):
    return (inverse(T_TIP_VIEW) @ pose_to_matrix(messages[-1][1].pose))[:3, 3]


def reaches(observer, tips, expected, tolerance_m=1.5e-3, timeout_s=40.0):
    """Wait until the tip (camera view, m) is within ``tolerance_m`` of ``expected``; on a
    timeout, print how far it still was."""
    ok = observer.wait_for(
        lambda: bool(tips) and np.linalg.norm(tip_in_view(tips) - expected) < tolerance_m,
        timeout_s)
    if not ok and tips:
        print(f'tip {tip_in_view(tips)} is {np.linalg.norm(tip_in_view(tips) - expected):.4f} m '
              f'from {expected}')
    return ok


def follows_by_the_scale(observer, console, tips, states, move, scale=0.2, attempts=3):
    """Move the master by ``move`` (m, HRSV) and wait until the tip has moved by ``scale``
    × ``move`` in the camera view. A hold the test did not ask for (a state other than
    ENABLED: the master stream or the controller stalled past ``input_timeout_s`` on a
    loaded machine) stops the arm where it is and re-anchors there, by design, so the rest
    of that move is lost: the move is then made again from where the arm stopped, back
    the other way, up to ``attempts`` times."""
    for attempt in range(attempts):
        seen, start = len(states), tip_in_view(tips)
        expected = start + scale * np.asarray(move)
        held = lambda: any(m.data != 'ENABLED' for _, m in states[seen:])  # noqa: E731
        console.position = console.position + move
        observer.wait_for(lambda: np.linalg.norm(tip_in_view(tips) - expected) < 1.5e-3 or
                          held(), 40.0)
        if np.linalg.norm(tip_in_view(tips) - expected) < 1.5e-3 and not held():
            return True
        if not held():
            return reaches(observer, tips, expected, timeout_s=0.0)   # says how far it was
        print(f'attempt {attempt + 1}: the pair held mid-move '
              f'({[m.data for _, m in states[seen:]]}); again from where the arm stopped')
        assert observer.wait_for(lambda: states[-1][1].data == 'ENABLED', 20.0)
        assert settled(observer, tips)
        move = -np.asarray(move)
    return False


def settled(observer, tips, count=20, spread_m=2e-4, timeout_s=30.0):
    """Wait until the last ``count`` tip samples lie within ``spread_m`` of each other."""
    def still():
        if len(tips) < count:
            return False
        recent = np.array([pose_to_matrix(m.pose)[:3, 3] for _, m in tips[-count:]])
        return float(np.max(np.ptp(recent, axis=0))) < spread_m
    return observer.wait_for(still, timeout_s)


def after_commands(observer, commands, count=60):
    """Wait until the controller has sent ``count`` more commands (0.3 s at 200 Hz)."""
    target = len(commands) + count
    return observer.wait_for(lambda: len(commands) >= target, 10.0)


def test_master_motion_moves_the_instrument_by_the_scale_and_clutch_holds_it(launcher, observer):
    start_sim_and_controller(launcher)
    tips = observer.collect(PoseStamped, '/PSM1/measured_cp')
    commands = observer.collect(JointState, '/PSM1/servo_jp')
    states = observer.collect(String, '/MTMR_PSM1/current_state', EVENTS)
    console = Console(observer)
    assert observer.wait_for(lambda: len(commands) > 10 and len(tips) > 10, 30.0), \
        'teleop never engaged'
    assert after_commands(observer, commands)

    assert follows_by_the_scale(observer, console, tips, states, np.array([0.05, -0.03, 0.02]))

    console.press_clutch(True)
    assert observer.wait_for(lambda: states and states[-1][1].data == 'CLUTCHED', 20.0)
    # A late joiner (a tablet, a dashboard) is told the current state, sent once on change.
    late_state = observer.collect(String, '/MTMR_PSM1/current_state', LATCHED)
    late_following = observer.collect(Bool, '/MTMR_PSM1/following', LATCHED)
    assert observer.wait_for(lambda: late_state and late_following, 20.0), \
        'a late subscriber was not told the teleop state'
    assert (late_state[-1][1].data, late_following[-1][1].data) == ('CLUTCHED', False)
    assert settled(observer, tips)
    held = tip_in_view(tips)
    console.position = MASTER_HOME                      # re-centre the hand while clutched
    assert after_commands(observer, commands)
    np.testing.assert_allclose(tip_in_view(tips), held, atol=1e-3)

    console.press_clutch(False)
    assert observer.wait_for(lambda: states[-1][1].data == 'ENABLED', 20.0)
    np.testing.assert_allclose(tip_in_view(tips), held, atol=1e-3)   # no jump on release
    assert follows_by_the_scale(observer, console, tips, states, np.array([0.0, 0.05, 0.0]))

    assert settled(observer, tips)
    before = tip_in_view(tips)
    console.valid = False                    # NaN quaternions: dropped, the arm holds
    console.position = MASTER_HOME + [0.1, 0.1, 0.1]
    assert observer.wait_for(lambda: states[-1][1].data == 'CLUTCHED', 20.0)
    assert after_commands(observer, commands)
    np.testing.assert_allclose(tip_in_view(tips), before, atol=1e-3)


# ---------------------------------------------------------------------------------------
# The whole graph from bringup, with the input nodes replaced by this test (a console).

def child_cpu_seconds(pid):
    """CPU seconds (user + system) of every descendant of ``pid``, by command name."""
    tick = os.sysconf('SC_CLK_TCK')
    out, stack = {}, [pid]
    while stack:
        parent = stack.pop()
        try:
            for task in os.listdir(f'/proc/{parent}/task'):
                with open(f'/proc/{parent}/task/{task}/children') as handle:
                    stack += [int(c) for c in handle.read().split()]
            if parent != pid:
                with open(f'/proc/{parent}/stat') as handle:
                    fields = handle.read().rsplit(')', 1)[1].split()
                with open(f'/proc/{parent}/cmdline') as handle:
                    argv = handle.read().split('\0')
                    script = argv[1] if 'python' in argv[0] and len(argv) > 1 else argv[0]
                    name = os.path.basename(script)
                out[name] = out.get(name, 0.0) + (int(fields[11]) + int(fields[12])) / tick
        except (FileNotFoundError, ProcessLookupError):
            continue
    return out


def step_latencies(steps, commands, threshold=2e-5):
    """For each master step (monotonic ns of its first publish), the delay to the first
    servo_jp that moved by more than ``threshold`` from the command before the step."""
    latencies = []
    for t_step in steps:
        before = [m for t, m in commands if t < t_step]
        after = [(t, m) for t, m in commands if t >= t_step]
        if not before or not after:
            continue
        q0 = np.array(before[-1].position)
        for t, m in after:
            if np.max(np.abs(np.array(m.position) - q0)) > threshold:
                latencies.append((t - t_step) / 1e6)
                break
    return latencies


def relay_floor(launcher, observer, ros_domain, samples=150):
    """p50/p99 (ms) of a bare rclpy subscribe-and-republish relay in another process."""
    process = start_process('relay', [sys.executable, str(REPO / 'bench' / 'relay.py')],
                            env=ros_environment(ros_domain),
                            log_path=launcher.log_dir / 'relay.log', cwd=REPO)
    launcher.processes.append(process)
    replies = observer.collect(JointState, '/relay/out')
    pub = observer.publisher(PoseStamped, '/relay/in')
    assert observer.wait_for(lambda: pub.get_subscription_count() > 0, 20.0)
    sent = []
    for k in range(samples):
        count = len(replies)
        sent.append(time.monotonic_ns())
        pub.publish(pose_stamped(transform(None, [k * 1e-3, 0.0, 0.0]), 'HRSV',
                                 observer.node.get_clock().now().to_msg()))
        observer.wait_for(lambda: len(replies) > count, 1.0)
    delays = [(t - s) / 1e6 for s, (t, _) in zip(sent, replies)]
    return np.percentile(delays, 50), np.percentile(delays, 99)


def test_bringup_without_inputs_follows_a_dvrk_console_by_the_scale_and_holds_on_clutch(
        launcher, observer, ros_domain):
    bringup = launcher.start(
        'bringup', '--without', 'trainee,master_input,feet_trackers,pedal_detector',
        '--no-record', '--domain-id', str(ros_domain), '--timeout-s', '600', '--log-dir',
        str(launcher.log_dir / 'bringup'), param_files=[])
    try:
        drive_the_graph_like_a_console(launcher, observer, ros_domain, bringup)
    finally:
        # bringup waits for the session to end: Ctrl-C it, as a user would (exit 130).
        code, how = bringup.stop(StopTimeouts(sigint_s=60.0, sigterm_s=5.0, sigkill_s=2.0))
        for log in sorted((launcher.log_dir / 'bringup').rglob('*.log')):
            print(f'----- {log.name} -----\n' + '\n'.join(log.read_text().splitlines()[-8:]))
    assert (code, how) == (130, 'SIGINT')


def drive_the_graph_like_a_console(launcher, observer, ros_domain, bringup):
    tips = observer.collect(PoseStamped, '/PSM1/measured_cp')
    commands = observer.collect(JointState, '/PSM1/servo_jp')
    states = observer.collect(String, '/MTMR_PSM1/current_state', EVENTS)
    timing = observer.collect(String, '/ik_controller/timing')
    console = Console(observer)
    assert observer.wait_for(lambda: len(commands) > 10 and len(tips) > 10, 90.0), \
        'teleop never engaged through bringup'
    assert after_commands(observer, commands)

    # α × the master displacement, in the directions seen from the endoscope.
    assert follows_by_the_scale(observer, console, tips, states, np.array([0.04, -0.05, 0.03]))

    console.press_clutch(True)
    assert observer.wait_for(lambda: states and states[-1][1].data == 'CLUTCHED', 20.0)
    assert settled(observer, tips)
    held = tip_in_view(tips)
    console.position = MASTER_HOME
    assert after_commands(observer, commands)
    np.testing.assert_allclose(tip_in_view(tips), held, atol=1e-3)

    console.press_clutch(False)
    assert observer.wait_for(lambda: states[-1][1].data == 'ENABLED', 20.0)
    release = len(tips)
    assert after_commands(observer, commands)
    track = np.array([tip_in_view(tips[:k]) for k in range(release, len(tips) + 1)])
    assert np.max(np.linalg.norm(track - held, axis=1)) < 1e-3       # no jump on release
    assert follows_by_the_scale(observer, console, tips, states, np.array([0.0, 0.05, 0.0]))

    # Latency: master step → servo_jp in another process, against a bare relay.
    steps = []
    for k in range(40):
        console.position = MASTER_HOME + [0.0, 0.05 + 0.002 * (k % 2), 0.0]
        steps.append(time.monotonic_ns())
        count = len(commands)
        observer.wait_for(lambda: len(commands) > count + 20, 2.0)
    latencies = step_latencies(steps, list(commands))
    cpu_before = child_cpu_seconds(bringup.pid)
    wall = time.monotonic()
    observer.wait_for(lambda: False, 3.0)                     # let the graph run 3 s
    cpu_after = child_cpu_seconds(bringup.pid)
    elapsed = time.monotonic() - wall
    cpu = {name: (cpu_after[name] - cpu_before.get(name, 0.0)) / elapsed * 100
           for name in cpu_after}
    floor_p50, floor_p99 = relay_floor(launcher, observer, ros_domain)
    assert latencies and timing
    stats = json.loads(timing[-1][1].data)
    # config/ik_controller.yaml asks for SCHED_FIFO 20: granted, or refused with the reason
    assert stats['scheduling'] == 'SCHED_FIFO 20' or \
        stats['scheduling'].startswith('normal (SCHED_FIFO 20 refused: '), stats['scheduling']
    print(f'\nteleop latency master → servo_jp: p50 {np.percentile(latencies, 50):.2f} ms, '
          f'p99 {np.percentile(latencies, 99):.2f} ms ({len(latencies)} steps); bare relay '
          f'floor p50 {floor_p50:.2f} ms, p99 {floor_p99:.2f} ms')
    print(f'ik_controller: {stats["rate_hz"]:.0f} periods/s of {stats["target_rate_hz"]:.0f}, '
          f'{stats["wakeups_per_s"]:.0f} wake-ups/s, gap p50 {stats["wakeup_gap_p50_ms"]:.3f} '
          f'ms, p99 {stats["wakeup_gap_p99_ms"]:.3f} ms, max {stats["wakeup_gap_max_ms"]:.2f} '
          f'ms, dropped {stats["dropped_periods"]}, busy {stats["busy_fraction"]:.1%}')
    print('CPU % per process: ' + ', '.join(f'{k} {v:.0f}' for k, v in sorted(cpu.items())))


def test_bad_inputs_are_refused_and_the_arm_holds(launcher, observer):
    start_sim_and_controller(launcher)
    tips = observer.collect(PoseStamped, '/PSM1/measured_cp')
    commands = observer.collect(JointState, '/PSM1/servo_jp')
    goal = observer.publisher(PoseStamped, '/PSM1/servo_cp')
    assert observer.wait_for(lambda: len(tips) > 10 and goal.get_subscription_count() > 0, 30.0)
    start = pose_to_matrix(tips[-1][1].pose)              # ECM_tip

    def send(T, *, stamp_age_s=0.0, spoil=None, repeat=30):
        for _ in range(repeat):
            stamp = observer.node.get_clock().now().nanoseconds - int(stamp_age_s * 1e9)
            msg = pose_stamped(T, 'ECM_tip', ns_to_stamp(stamp))
            if spoil:
                spoil(msg)
            goal.publish(msg)
            count = len(commands)
            observer.wait_for(lambda: len(commands) > count, 1.0)

    def holds():
        q = np.array(commands[-1][1].position)
        assert after_commands(observer, commands, 30)
        np.testing.assert_allclose(np.array(commands[-1][1].position), q, atol=1e-9)

    # An external servo_cp is followed, like a dVRK arm.
    moved = start.copy()
    moved[:3, 3] += [0.01, 0.0, 0.0]
    send(moved)
    assert reaches_pose(observer, tips, moved[:3, 3])
    held = np.array(commands[-1][1].position)
    bad = {
        'NaN position': lambda m: setattr(m.pose.position, 'x', math.nan),
        'inf orientation': lambda m: setattr(m.pose.orientation, 'w', math.inf),
        'non-unit quaternion': lambda m: setattr(m.pose.orientation, 'w',
                                                 m.pose.orientation.w * 1.5 + 0.5),
    }
    far = start.copy()
    far[:3, 3] += [0.02, 0.02, 0.0]
    for name, spoil in bad.items():
        send(far, spoil=spoil)
        holds()
        np.testing.assert_allclose(np.array(commands[-1][1].position), held, atol=1e-9,
                                   err_msg=name)
    send(far, stamp_age_s=2.0)                              # stale: stamped 2 s ago
    holds()
    np.testing.assert_allclose(np.array(commands[-1][1].position), held, atol=1e-9)
    unreachable = start.copy()
    unreachable[:3, 3] += [0.0, 0.0, 1.0]                   # a metre beyond the reach
    send(unreachable)
    holds()
    np.testing.assert_allclose(np.array(commands[-1][1].position), held, atol=1e-9)


def reaches_pose(observer, tips, position, tolerance_m=1.5e-3, timeout_s=15.0):
    return observer.wait_for(lambda: np.linalg.norm(
        pose_to_matrix(tips[-1][1].pose)[:3, 3] - position) < tolerance_m, timeout_s)


def test_console_features_scale_topic_scope_toggle_arm_switch_and_camera_pedal(launcher,
                                                                               observer):
    from std_msgs.msg import Float64

    launcher.start('arm_sim', param_files=[CONFIG / 'cart.yaml', CONFIG / 'arm_sim.yaml'])
    launcher.start('ik_controller', param_files=[CONFIG / 'cart.yaml',
                                                 CONFIG / 'ik_controller.yaml'],
                   params=['scale_preset:=fine'])
    scale = observer.collect(Float64, '/console/teleop/scale', LATCHED)
    scope = observer.collect(String, '/ECM/scope', LATCHED)
    swapped = observer.collect(String, '/MTMR_PSM2/current_state', EVENTS)
    ecm = observer.collect(JointState, '/ECM/servo_jp')
    console = Console(observer)
    left = observer.publisher(PoseStamped, '/MTML/measured_cp')
    observer.node.create_timer(0.01, lambda: left.publish(pose_stamped(
        transform(None, MASTER_HOME * [1, -1, 1]), 'HRSV',
        observer.node.get_clock().now().to_msg())))
    assert observer.wait_for(lambda: scale and scope, 30.0)
    assert scale[-1][1].data == pytest.approx(0.1) and scope[-1][1].data == '0deg'

    set_scale = observer.publisher(Float64, '/console/teleop/set_scale', EVENTS)
    assert observer.wait_for(lambda: set_scale.get_subscription_count() > 0, 10.0)
    set_scale.publish(Float64(data=0.4))
    assert observer.wait_for(lambda: scale[-1][1].data == pytest.approx(0.4), 5.0)

    pedals = {name: observer.publisher(Joy, f'/footpedals/{name}', EVENTS)
              for name in ('cam_minus', 'arm_switch', 'camera')}
    for name in ('cam_minus', 'arm_switch'):
        pedals[name].publish(Joy(axes=[], buttons=[1]))
        pedals[name].publish(Joy(axes=[], buttons=[0]))
    assert observer.wait_for(lambda: scope[-1][1].data == '30deg', 5.0)
    assert observer.wait_for(lambda: swapped and swapped[-1][1].data == 'ENABLED', 10.0)

    pedals['camera'].publish(Joy(axes=[], buttons=[1]))     # camera pedal: masters → ECM
    assert observer.wait_for(lambda: len(ecm) > 5, 10.0)
    first = np.array(ecm[-1][1].position)
    console.position = MASTER_HOME + [0.0, 0.0, 0.04]
    assert observer.wait_for(lambda: np.max(np.abs(np.array(ecm[-1][1].position) - first))
                             > 0.01, 10.0)
    pedals['camera'].publish(Joy(axes=[], buttons=[0]))
    assert observer.wait_for(lambda: swapped[-1][1].data == 'ENABLED', 10.0)


def test_the_masters_map_into_the_view_the_ecm_was_commanded_to_not_the_settling_one(
        launcher, observer):
    """The view comes from /ECM/setpoint_js: with the master still, an ECM whose measured
    joints still swing (a camera settling after a move) leaves the instrument where it is;
    a new ECM setpoint (the camera moved) carries the instrument along with the view."""
    from isle_academy_ros.robot.cart import CART_PARAMETER_DEFAULTS, cart_from_parameters
    from isle_academy_ros.robot.kinematics import ECM_CHAIN, PSM_CHAIN
    from isle_academy_ros.shell.messages import joint_state

    launcher.start('ik_controller', param_files=[CONFIG / 'ik_controller.yaml',
                                                 CONFIG / 'cart.yaml'])
    commands = observer.collect(JointState, '/PSM1/servo_jp')
    states = observer.collect(String, '/MTMR_PSM1/current_state', LATCHED)
    cart = cart_from_parameters(lambda n: CART_PARAMETER_DEFAULTS[n])
    ecm = {'setpoint': np.array(cart.ecm_joint_positions, dtype=float)}
    publishers = {topic: observer.publisher(JointState, topic)
                  for topic in ('/PSM1/setpoint_js', '/ECM/setpoint_js', '/ECM/measured_js')}
    t0 = time.monotonic()

    def arms():                  # the arms as arm_sim would report them, at 100 Hz
        stamp = observer.node.get_clock().now().to_msg()
        swing = np.zeros(ECM_CHAIN.dof)
        swing[0] = 0.05 * math.sin(2 * math.pi * 2.0 * (time.monotonic() - t0))
        for topic, names, q in (('/PSM1/setpoint_js', PSM_CHAIN.joint_names, HOME_JOINTS),
                                ('/ECM/setpoint_js', ECM_CHAIN.joint_names, ecm['setpoint']),
                                ('/ECM/measured_js', ECM_CHAIN.joint_names,
                                 ecm['setpoint'] + swing)):
            publishers[topic].publish(joint_state(names, stamp, q))
    observer.node.create_timer(0.01, arms)
    Console(observer)
    assert observer.wait_for(lambda: states and states[-1][1].data == 'ENABLED'
                             and len(commands) > 20, 30.0), 'teleop never engaged'

    mark = len(commands)
    assert observer.wait_for(lambda: len(commands) >= mark + 100, 10.0)   # ≥ 1 s, two swings
    held = np.array([m.position for _, m in list(commands)[mark:]])
    assert float(np.max(np.ptp(held, axis=0))) < 1e-9, 'the instrument swung with the camera'

    ecm['setpoint'] = ecm['setpoint'] + [0.05, 0.0, 0.0, 0.0]     # the camera moved: 0.05 rad
    assert observer.wait_for(lambda: float(np.max(np.abs(
        np.array(commands[-1][1].position) - held[-1]))) > 1e-3, 10.0), \
        'the instrument did not stay in the moved view'

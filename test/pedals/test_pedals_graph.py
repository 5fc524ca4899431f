"""feet_trackers + pedal_detector as processes: VR tracker poses in, /footpedals/* out."""
import random
import threading
import time
from pathlib import Path
from types import SimpleNamespace

import pytest

from isle_academy_ros.geometry import transform
from isle_academy_ros.pedals import load_feet_trackers_config, load_pedal_layout
from isle_academy_ros.shell.messages import ns_to_stamp, pose_stamped

pytestmark = pytest.mark.graph

CONFIG = Path(__file__).resolve().parents[2] / 'config'
LAYOUT = load_pedal_layout(CONFIG / 'pedals.yaml')
TRACKERS = load_feet_trackers_config(CONFIG / 'feet_trackers.yaml')
CLUTCH = LAYOUT.pedal('clutch')
RIGHT_FOOT_REST = (0.05, -0.40, 0.0)        # on the floor, right of the pedal block
HOVER_Z = 0.12


class FeetDriver:
    """Publishes both trackers at ~90 Hz from a thread; each foot follows straight-line
    segments between sole targets (console frame, m), converted to tracker poses in
    vr_world with the feet_trackers configuration. Positions carry 50 µm of noise like a
    real tracker, except while frozen (bit-identical, a stuck tracker)."""

    PERIOD_S = 1.0 / 90.0

    def __init__(self, observer):
        from geometry_msgs.msg import PoseStamped
        self._pubs = {foot: observer.publisher(PoseStamped, f'/vr/trackers/'
                                               f'{TRACKERS.tracker_id(foot)}/pose')
                      for foot in ('left', 'right')}
        self._lock = threading.Lock()
        self._segments = {'left': [], 'right': []}
        self._position = {'left': (*CLUTCH.centre, HOVER_Z), 'right': RIGHT_FOOT_REST}
        self.frozen = False
        self.first_below_ns = None          # first publication of a left sole below press
        self._rng = random.Random(3)
        self._running = True
        self._thread = threading.Thread(target=self._run, daemon=True)

    def start(self):
        self._thread.start()

    def subscribed(self):
        return all(pub.get_subscription_count() > 0 for pub in self._pubs.values())

    def move(self, foot, target, duration_s):
        """Queue a straight move of ``foot``'s sole to ``target`` over ``duration_s``."""
        with self._lock:
            self._segments[foot].append((tuple(target), duration_s, None))

    def idle(self, foot):
        with self._lock:
            return not self._segments[foot]

    def _advance(self, foot, now):
        segments = self._segments[foot]
        if not segments:
            return self._position[foot]
        target, duration_s, start = segments[0]
        if start is None:
            start = (now, self._position[foot])
            segments[0] = (target, duration_s, start)
        t0, origin = start
        s = min(1.0, (now - t0) / duration_s)
        position = tuple(a + s * (b - a) for a, b in zip(origin, target))
        if s >= 1.0:
            segments.pop(0)
            self._position[foot] = target
        return position

    def _run(self):
        last = {}
        while self._running:
            now = time.monotonic()
            with self._lock:
                for foot, pub in self._pubs.items():
                    if self.frozen and foot == 'left' and foot in last:
                        pub.publish(last[foot])
                        continue
                    x, y, z = self._advance(foot, now)
                    sole = [v + self._rng.gauss(0.0, 5e-5) for v in (x, y, z)]
                    T_vr_tracker = TRACKERS.frames(foot).tracker_in_vr(transform(None, sole))
                    msg = pose_stamped(T_vr_tracker, 'vr_world', ns_to_stamp(time.time_ns()))
                    pub.publish(msg)
                    last[foot] = msg
                    if foot == 'left' and z < CLUTCH.press_height_m and not self.first_below_ns:
                        self.first_below_ns = time.monotonic_ns()
            time.sleep(max(0.0, self.PERIOD_S - (time.monotonic() - now)))

    def stop(self):
        self._running = False
        self._thread.join(timeout=2.0)


@pytest.fixture
def pedal_graph(launcher, observer):
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import Joy

    from isle_academy_ros.shell.qos import EVENTS
    clutch = observer.collect(Joy, '/footpedals/clutch', qos=EVENTS)
    diagnostics = observer.collect(DiagnosticArray, '/diagnostics', qos=EVENTS)
    left_poses = observer.collect(PoseStamped, '/feet/left/pose')
    launcher.start('feet_trackers')
    launcher.start('pedal_detector')
    driver = FeetDriver(observer)
    assert observer.wait_for(lambda: driver.subscribed() and clutch and diagnostics, 20.0), \
        'the pedal nodes did not come up'
    driver.start()
    assert observer.wait_for(lambda: len(left_poses) > 10, 5.0), 'no /feet/left/pose'
    yield SimpleNamespace(driver=driver, clutch=clutch, diagnostics=diagnostics,
                          left_poses=left_poses)
    driver.stop()


def changes(received, after_ns=0):
    """The values of a /footpedals topic with repeats (the steady republish) removed."""
    values = []
    for recv_ns, msg in list(received):
        if recv_ns >= after_ns and (not values or values[-1] != msg.buttons[0]):
            values.append(msg.buttons[0])
    return values


def first_time(received, value, after_ns=0):
    return next((ns for ns, msg in list(received)
                 if ns >= after_ns and msg.buttons[0] == value), None)


def press_clutch(driver, clutch, observer):
    x, y = CLUTCH.centre
    driver.move('left', (x, y, CLUTCH.top_height_m), 0.3)   # lower onto the pedal top
    driver.move('left', (x, y, CLUTCH.top_height_m), 0.3)   # rest on it
    driver.move('left', (x, y, CLUTCH.press_height_m - 0.015), 0.1)   # push ~3 cm down
    assert observer.wait_for(lambda: first_time(clutch, 1) is not None, 5.0), \
        f'clutch never pressed: {changes(clutch)}'


def left_status(diagnostics):
    return [(ns, s) for ns, msg in list(diagnostics) for s in msg.status
            if s.name == 'feet_trackers: left foot']


def test_lowering_the_left_foot_onto_the_clutch_presses_it_and_lifting_releases_it(
        pedal_graph, observer):
    driver, clutch = pedal_graph.driver, pedal_graph.clutch
    start_ns = time.monotonic_ns()
    press_clutch(driver, clutch, observer)
    pressed_ns = first_time(clutch, 1, start_ns)
    print(f'\npress-to-message latency: {(pressed_ns - driver.first_below_ns) / 1e6:.1f} ms '
          '(first tracker sample below the press height to /footpedals/clutch = 1, '
          'including the debounce)')
    driver.move('left', (*CLUTCH.centre, CLUTCH.press_height_m - 0.015), 0.6)   # hold
    driver.move('left', (*CLUTCH.centre, HOVER_Z), 0.1)                           # lift
    assert observer.wait_for(lambda: first_time(clutch, 0, pressed_ns) is not None, 5.0), \
        f'clutch never released: {changes(clutch)}'
    assert changes(clutch, start_ns) == [0, 1, 0]


def test_a_frozen_tracker_reports_an_error_and_releases_the_clutch(pedal_graph, observer):
    driver, clutch, diagnostics = pedal_graph.driver, pedal_graph.clutch, pedal_graph.diagnostics
    press_clutch(driver, clutch, observer)
    assert observer.wait_for(lambda: driver.idle('left'), 2.0)
    frozen_ns = time.monotonic_ns()
    driver.frozen = True
    assert observer.wait_for(lambda: first_time(clutch, 0, frozen_ns) is not None, 5.0), \
        f'clutch not released by a frozen tracker: {changes(clutch)}'
    released_ns = first_time(clutch, 0, frozen_ns)
    assert observer.wait_for(lambda: any(
        ns >= frozen_ns and s.level[0] >= 1 and 'stuck' in s.message
        for ns, s in left_status(diagnostics)), 3.0), \
        f'no WARN/ERROR about a stuck tracker: {[s.message for _, s in left_status(diagnostics)]}'
    print(f'\nfrozen tracker to clutch release: {(released_ns - frozen_ns) / 1e6:.0f} ms')
    assert 2 not in changes(clutch, frozen_ns)
    driver.frozen = False                       # the tracker moves again: healthy
    assert observer.wait_for(lambda: left_status(diagnostics)[-1][1].level[0] == 0, 3.0)


def call(observer, srv_type, name, request, timeout_s=5.0):
    client = observer.node.create_client(srv_type, name)
    assert client.wait_for_service(timeout_sec=timeout_s), f'no service {name}'
    future = client.call_async(request)
    assert observer.wait_for(future.done, timeout_s), f'{name} did not answer'
    return future.result()


def set_block_offset(observer, offset):
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter
    request = SetParameters.Request(
        parameters=[Parameter('pedal_block_offset', value=offset).to_parameter_msg()])
    return call(observer, SetParameters, '/pedal_detector/set_parameters', request).results[0]


def test_the_floor_is_calibrated_and_the_block_moved_at_run_time(pedal_graph, observer):
    from std_srvs.srv import Trigger
    driver, clutch, poses = pedal_graph.driver, pedal_graph.clutch, pedal_graph.left_poses
    driver.move('left', (-0.10, 0.2, 0.01), 0.2)            # both feet flat on the floor,
    driver.move('right', (-0.10, -0.2, 0.01), 0.2)          # 1 cm above the configured one
    assert observer.wait_for(lambda: abs(poses[-1][1].pose.position.z - 0.01) < 1e-3, 3.0)
    answers = []

    def calibrated():     # a loaded machine may delay the poses past foot_timeout_s: retry
        answers.append(call(observer, Trigger, '/pedal_detector/calibrate_floor',
                            Trigger.Request()))
        return answers[-1].success
    assert observer.wait_for(calibrated, 5.0), answers[-1].message
    answer = answers[-1]
    assert 'left z = 0.01' in answer.message

    refused = set_block_offset(observer, [0.0, 0.0, 2.0])
    assert not refused.successful
    assert 'pedal_block_offset' in refused.reason
    assert set_block_offset(observer, [0.0, 0.1, 0.0]).successful

    x, y = CLUTCH.centre
    driver.move('left', (x, y + 0.1, 0.01 + CLUTCH.top_height_m), 0.3)
    driver.move('left', (x, y + 0.1, 0.01 + CLUTCH.press_height_m - 0.01), 0.1)
    assert observer.wait_for(lambda: first_time(clutch, 1) is not None, 5.0), \
        f'the moved clutch was not pressed: {changes(clutch)}'


def test_a_missing_layout_file_stops_the_detector_with_a_message(launcher, observer):
    process = launcher.start('pedal_detector', params=['layout_file:=/nowhere/pedals.yaml'])
    assert observer.wait_for(lambda: not process.running(), 15.0)
    assert process.returncode() == 2
    assert '/nowhere/pedals.yaml: cannot read' in process.log_tail()

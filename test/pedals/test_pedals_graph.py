"""feet_trackers + pedal_detector as processes: VR tracker poses in, /footpedals/* and
the mini-map out."""
import random
import re
import threading
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from isle_academy_ros.geometry import transform
from isle_academy_ros.pedals import load_feet_trackers_config, load_pedal_layout
from isle_academy_ros.pedals.minimap import PEDAL_RGB, PRESSED_RGB, Minimap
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

    def arm(self):
        """Measure the next press: forget when the sole last went below the press height."""
        self.first_below_ns = None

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
                    if foot == 'left' and z < CLUTCH.press_height_m and not self.first_below_ns:
                        self.first_below_ns = time.monotonic_ns()
                    pub.publish(msg)
                    last[foot] = msg
            time.sleep(max(0.0, self.PERIOD_S - (time.monotonic() - now)))

    def stop(self):
        self._running = False
        self._thread.join(timeout=2.0)


#: Foot and tracker timeouts of 1 s instead of 0.2 / 0.25 s, for tests about presses on a
#: machine so loaded that the pose stream can stall for a few hundred ms (which would
#: rightly release the pedal and add a press / release the test does not expect).
PATIENT_DETECTOR, PATIENT_TRACKERS = ['foot_timeout_s:=1.0'], ['timeout_s:=1.0']


def start_pedal_graph(launcher, observer, detector_params=(), tracker_params=()):
    """Start feet_trackers and pedal_detector, subscribe the outputs, start a FeetDriver."""
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import Image, Joy
    from std_msgs.msg import String
    from visualization_msgs.msg import MarkerArray

    from isle_academy_ros.shell.qos import EVENTS
    graph = SimpleNamespace(
        clutch=observer.collect(Joy, '/footpedals/clutch', qos=EVENTS),
        diagnostics=observer.collect(DiagnosticArray, '/diagnostics', qos=EVENTS),
        left_poses=observer.collect(PoseStamped, '/feet/left/pose'),
        clicks=observer.collect(String, '/footpedals/click', qos=EVENTS),
        images=observer.collect(Image, '/footpedals/minimap/image'),
        markers=observer.collect(MarkerArray, '/footpedals/minimap/markers'))
    launcher.start('feet_trackers', params=list(tracker_params))
    launcher.start('pedal_detector', params=list(detector_params))
    graph.driver = driver = FeetDriver(observer)
    assert observer.wait_for(lambda: driver.subscribed() and graph.clutch and graph.diagnostics,
                             20.0), 'the pedal nodes did not come up'
    driver.start()
    assert observer.wait_for(lambda: len(graph.left_poses) > 10, 5.0), 'no /feet/left/pose'
    return graph


@pytest.fixture
def pedal_graph(launcher, observer):
    graph = start_pedal_graph(launcher, observer)
    yield graph
    graph.driver.stop()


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


PRESSES = 10
MINIMAP = Minimap(LAYOUT)


def minimap_colour(image_msg, pedal):
    """The RGB at the centre of ``pedal``'s tile in a received mini-map image."""
    image = np.frombuffer(bytes(image_msg.data), np.uint8).reshape(
        image_msg.height, image_msg.width, 3)
    row, col = MINIMAP.pixel_of(*LAYOUT.pedal(pedal).centre)
    return tuple(int(v) for v in image[int(row), int(col)])


def marker_colour(marker_msg, pedal):
    marker = next(m for m in marker_msg.markers if m.ns == 'pedals' and m.text == pedal)
    return round(marker.color.r * 255), round(marker.color.g * 255), round(marker.color.b * 255)


@pytest.fixture
def patient_pedal_graph(launcher, observer):
    graph = start_pedal_graph(launcher, observer, PATIENT_DETECTOR, PATIENT_TRACKERS)
    yield graph
    graph.driver.stop()


def test_pressing_the_clutch_again_and_again_reports_each_press_and_its_latency(
        patient_pedal_graph, observer):
    """Ten pushes from just above the pedal top: each gives 1 then 0 (no taps: held 0.4 s),
    a click and a black clutch tile on the mini-map; the press-to-message latency (first
    tracker sample below the press height → /footpedals/clutch = 1, debounce included) is
    printed as p50 / p99 / max. No assertion on the numbers."""
    g = patient_pedal_graph
    driver, clutch = g.driver, g.clutch
    x, y = CLUTCH.centre
    above, down = (x, y, CLUTCH.top_height_m + 0.01), (x, y, CLUTCH.press_height_m - 0.015)
    driver.move('left', above, 0.3)
    assert observer.wait_for(lambda: driver.idle('left'), 3.0)
    start_ns, latencies_ms = time.monotonic_ns(), []
    # the released state first (the steady republish), so the sequence below starts at 0
    assert observer.wait_for(lambda: first_time(clutch, 0, start_ns) is not None, 3.0)
    for i in range(PRESSES):
        push_ns = time.monotonic_ns()
        driver.arm()
        driver.move('left', down, 0.05)                                   # push
        assert observer.wait_for(lambda: first_time(clutch, 1, push_ns) is not None, 5.0), \
            f'press {i}: clutch never pressed: {changes(clutch, start_ns)}'
        pressed_ns = first_time(clutch, 1, push_ns)
        latencies_ms.append((pressed_ns - driver.first_below_ns) / 1e6)
        if i == 0:       # the mini-map shows the pressed clutch black, the others grey
            assert observer.wait_for(lambda: any(
                ns > pressed_ns and minimap_colour(m, 'clutch') == PRESSED_RGB
                for ns, m in list(g.images)), 3.0), 'mini-map image never showed the press'
            _, image = g.images[-1]
            assert (image.encoding, image.header.frame_id) == ('rgb8', 'console')
            assert minimap_colour(image, 'camera') == PEDAL_RGB
            assert observer.wait_for(lambda: any(
                ns > pressed_ns and marker_colour(m, 'clutch') == PRESSED_RGB
                for ns, m in list(g.markers)), 3.0), 'markers never showed the press'
        driver.move('left', down, 0.4)                                    # hold
        driver.move('left', above, 0.05)                                  # lift
        assert observer.wait_for(lambda: first_time(clutch, 0, pressed_ns) is not None, 5.0), \
            f'press {i}: clutch never released: {changes(clutch, start_ns)}'
        assert observer.wait_for(lambda: driver.idle('left'), 3.0)
    assert changes(clutch, start_ns) == [0] + [1, 0] * PRESSES
    assert observer.wait_for(lambda: len(g.clicks) >= PRESSES, 3.0)
    assert [m.data for _, m in g.clicks] == ['clutch'] * PRESSES
    p50, p99 = np.percentile(latencies_ms, [50, 99])
    print(f'\npress-to-message latency over {PRESSES} presses: p50 {p50:.1f} ms, '
          f'p99 {p99:.1f} ms, max {max(latencies_ms):.1f} ms (debounce 30 ms included; '
          f'each: {", ".join(f"{v:.0f}" for v in latencies_ms)})')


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


def calibrate(observer):
    """Call ~/calibrate_floor until it succeeds (a loaded machine may delay the poses past
    foot_timeout_s); return the answer."""
    from std_srvs.srv import Trigger
    answers = []

    def calibrated():
        answers.append(call(observer, Trigger, '/pedal_detector/calibrate_floor',
                            Trigger.Request()))
        return answers[-1].success
    assert observer.wait_for(calibrated, 5.0), answers[-1].message
    return answers[-1]


RAISE_M = 0.05


def test_after_raising_the_floor_5_cm_and_calibrating_presses_work_at_the_new_height(
        launcher, observer):
    """A 5 cm platform under the feet and the pedals (max_floor_offset_m raised to 6 cm to
    allow it; the default 5 cm is the most a calibration may shift). Before calibrating, a
    full push on the raised clutch stays released (its sole never gets below 4.7 cm);
    after, the same push presses it."""
    graph = start_pedal_graph(launcher, observer, ['max_floor_offset_m:=0.06', *PATIENT_DETECTOR],
                              PATIENT_TRACKERS)
    driver, clutch, poses = graph.driver, graph.clutch, graph.left_poses
    try:
        x, y = CLUTCH.centre
        floor = {'left': (-0.10, 0.2, RAISE_M), 'right': (-0.10, -0.2, RAISE_M)}

        def push_raised_clutch():
            driver.move('left', (x, y, RAISE_M + CLUTCH.top_height_m + 0.03), 0.2)
            driver.move('left', (x, y, RAISE_M + CLUTCH.top_height_m), 0.1)
            driver.move('left', (x, y, RAISE_M + CLUTCH.press_height_m - 0.015), 0.1)
            assert observer.wait_for(lambda: driver.idle('left'), 3.0)

        for foot, target in floor.items():
            driver.move(foot, target, 0.2)
        assert observer.wait_for(lambda: abs(poses[-1][1].pose.position.z - RAISE_M) < 1e-3, 3.0)
        start_ns = time.monotonic_ns()
        push_raised_clutch()
        down_ns = time.monotonic_ns()       # held down: wait for 3 steady republishes (10 Hz)
        assert observer.wait_for(lambda: sum(ns > down_ns for ns, _ in list(clutch)) >= 3, 3.0)
        assert changes(clutch, start_ns) == [0], 'pressed before calibrating'
        driver.move('left', floor['left'], 0.2)

        assert observer.wait_for(lambda: driver.idle('left'), 3.0)
        answer = calibrate(observer)
        floors = dict(re.findall(r'(left|right) z = (-?[0-9.]+) m', answer.message))
        assert {foot: float(z) for foot, z in floors.items()} == {
            'left': pytest.approx(RAISE_M, abs=1e-3), 'right': pytest.approx(RAISE_M, abs=1e-3)}

        calibrated_ns = time.monotonic_ns()
        push_raised_clutch()
        assert observer.wait_for(lambda: first_time(clutch, 1, calibrated_ns) is not None, 5.0), \
            f'no press at the new height: {changes(clutch, calibrated_ns)}'
        driver.move('left', (x, y, RAISE_M + CLUTCH.press_height_m - 0.015), 0.4)  # hold
        driver.move('left', (x, y, RAISE_M + CLUTCH.top_height_m + 0.03), 0.1)      # lift
        assert observer.wait_for(lambda: changes(clutch, calibrated_ns)[-1:] == [0], 5.0)
        assert changes(clutch, calibrated_ns)[-2:] == [1, 0]
    finally:
        driver.stop()


def test_the_pedal_block_is_moved_at_run_time(pedal_graph, observer):
    driver, clutch = pedal_graph.driver, pedal_graph.clutch
    refused = set_block_offset(observer, [0.0, 0.0, 2.0])
    assert not refused.successful
    assert 'pedal_block_offset' in refused.reason
    assert set_block_offset(observer, [0.0, 0.1, 0.0]).successful

    x, y = CLUTCH.centre
    driver.move('left', (x, y + 0.1, CLUTCH.top_height_m), 0.3)
    driver.move('left', (x, y + 0.1, CLUTCH.press_height_m - 0.01), 0.1)
    assert observer.wait_for(lambda: first_time(clutch, 1) is not None, 5.0), \
        f'the moved clutch was not pressed: {changes(clutch)}'


def test_a_missing_layout_file_stops_the_detector_with_a_message(launcher, observer):
    process = launcher.start('pedal_detector', params=['layout_file:=/nowhere/pedals.yaml'])
    assert observer.wait_for(lambda: not process.running(), 15.0)
    assert process.returncode() == 2
    assert "parameter 'layout_file': no such file: /nowhere/pedals.yaml" in process.log_tail()

"""The console tablet and tracked feet at the web console (``bringup --console
--tracked-feet``), in headless Chromium against a real graph: foot-tracker poses (a browser's through the
bridge, then a tracker node's) press the pedals through feet_trackers and pedal_detector
(the page's pedal keys send nothing); the tablet recalibrates the floor, moves the pedal block and sets the head height
on the nodes themselves, and refuses the head height while a master drives its arm."""
import json
import time

import numpy as np
import pytest
from rcl_interfaces.srv import GetParameters
from rclpy.parameter import parameter_value_to_python
from sensor_msgs.msg import Joy

from browser import Browser, BrowserError, browser_available
from console_graph import WAIT_S, ConsoleGraph, open_page
from isle_academy_ros.console.policy import INPUT_TOPICS
from isle_academy_ros.console.tablet import TABLET_COMMAND_TOPIC
from isle_academy_ros.geometry import transform
from isle_academy_ros.pedals.layout import load_pedal_layout
from isle_academy_ros.pedals.trackers import load_feet_trackers_config
from isle_academy_ros.shell.qos import EVENTS
from ros_harness import CONFIG, wait_until
from test_console_browser import teleop_state

pytestmark = [pytest.mark.graph, pytest.mark.browser]

FEET = load_feet_trackers_config(CONFIG / 'console.yaml')
CLUTCH = next(p for p in load_pedal_layout(CONFIG / 'pedals.yaml').pedals if p.name == 'clutch')
FLAT = {'left': (-0.15, 0.12, 0.0), 'right': (-0.15, -0.12, 0.0)}   # off the block, on the floor


def tracker_position(foot: str, sole_xyz) -> list[float]:
    """Where the foot's tracker is (vr_world, m) when its sole point is at ``sole_xyz``
    (console frame), the foot level and pointing forward."""
    T = FEET.frames(foot).tracker_in_vr(transform(np.eye(3), sole_xyz))
    return [float(v) for v in T[:3, 3]]


@pytest.fixture(scope='module')
def feet_graph(tmp_path_factory):
    why = browser_available()
    if why:
        pytest.skip(why)
    graph = ConsoleGraph(tmp_path_factory.mktemp('tablet_graph'), tracked_feet=True)
    graph.pedals = graph.observer.collect(Joy, '/footpedals/clutch', EVENTS)
    yield graph
    graph.close()


def parameter(graph, node: str, name: str):
    client = graph.observer.node.create_client(GetParameters, f'/{node}/get_parameters')
    try:
        assert client.wait_for_service(timeout_sec=10.0), f'{node} has no parameter service'
        future = client.call_async(GetParameters.Request(names=[name]))
        assert wait_until(future.done, 10.0), f'{node} did not answer'
        return parameter_value_to_python(future.result().values[0])
    finally:
        graph.observer.node.destroy_client(client)


def stream_feet_from_page(page) -> None:
    """The page publishes both trackers at 60 Hz (as a headset page may), with 0.1 mm of
    jitter so they never look frozen; ``stop_page_feet`` ends it."""
    feet = {foot: tracker_position(foot, FLAT[foot]) for foot in FLAT}
    page.evaluate(f"""(() => {{ const feet = {json.dumps(feet)};
      window.feetTimer = setInterval(() => {{ for (const [foot, p] of Object.entries(feet)) {{
        const j = () => (Math.random() - 0.5) * 2e-4;
        consoleApp.connection.publish(`/vr/trackers/tracker_${{foot}}_foot/pose`,
          'geometry_msgs/msg/PoseStamped', {{header: {{stamp: {{sec: 0, nanosec: 0}},
          frame_id: ''}}, pose: {{position: {{x: p[0] + j(), y: p[1] + j(), z: p[2]}},
          orientation: {{x: 0, y: 0, z: 0, w: 1}}}}}}); }} }}, 16); }})()""")


def stop_page_feet(page) -> None:
    page.evaluate("clearInterval(window.feetTimer)")


class TrackerRelay:
    """Both trackers at 60 Hz on DDS, as a tracker driver node would publish them (frame
    vr_world, stamped now, 0.1 mm of jitter): steadier than the page's timers, which wait
    while its main thread renders, on a loaded machine longer than the pedals' foot
    timeout (0.2 s). ``put`` moves a foot's sole, ``drop`` silences its tracker."""

    def __init__(self, observer) -> None:
        from geometry_msgs.msg import PoseStamped
        self.node = observer.node
        self.feet = {foot: tracker_position(foot, FLAT[foot]) for foot in FLAT}
        self.pubs = {foot: observer.publisher(PoseStamped, f'/vr/trackers/tracker_{foot}_foot/pose')
                     for foot in FLAT}
        self.rng = np.random.default_rng(7)
        self.timer = self.node.create_timer(1 / 60, self._publish)

    def _publish(self) -> None:
        from isle_academy_ros.shell.messages import pose_stamped
        stamp = self.node.get_clock().now().to_msg()
        for foot, p in list(self.feet.items()):
            jitter = np.append(self.rng.uniform(-1e-4, 1e-4, 2), 0.0)
            self.pubs[foot].publish(pose_stamped(transform(np.eye(3), np.array(p) + jitter),
                                                 'vr_world', stamp))

    def put(self, foot: str, sole_xyz) -> None:
        self.feet = {**self.feet, foot: tracker_position(foot, sole_xyz)}

    def drop(self, foot: str) -> None:
        self.feet = {f: p for f, p in self.feet.items() if f != foot}

    def close(self) -> None:
        self.node.destroy_timer(self.timer)


def tablet_says(page, fragment: str, timeout_s: float = WAIT_S) -> None:
    status = "document.getElementById('tablet-status').textContent"
    try:
        page.wait_for(f"{status}.includes({json.dumps(fragment)})", timeout_s)
    except BrowserError as err:
        raise AssertionError(f'the tablet says {page.evaluate(status)!r}, not {fragment!r}') \
            from err


def calibrate_floor(page, timeout_s: float = WAIT_S) -> None:
    """Press "calibrate floor" as a person would: again while the answer is that a foot has
    no current pose (a sample older than foot_timeout_s, 0.2 s: a stutter of a loaded
    machine between page and pedal_detector), until it says ✓; any other answer fails.
    Not faster than a person, nor than the bridge lets tablet commands through (a click
    over its rate limit is refused and never answered)."""
    status = "document.getElementById('tablet-status')"
    deadline = time.monotonic() + timeout_s
    pause_s = 2.0 / INPUT_TOPICS[TABLET_COMMAND_TOPIC].rate_hz
    clicks = 0
    while True:
        page.evaluate(f"{status}.textContent = ''")
        page.click('#calibrate-floor')
        clicks += 1
        try:
            page.wait_for(f"{status}.textContent.includes('calibrate_floor')", WAIT_S)
        except BrowserError as err:
            raise AssertionError(f'no answer to click {clicks} on calibrate floor') from err
        said = page.evaluate(f"{status}.textContent")
        if said.startswith('✓ calibrate_floor: floor at'):
            return
        assert 'no current pose' in said and time.monotonic() < deadline, \
            f'the tablet says {said!r}'
        time.sleep(pause_s)


def clutch_pixel_black(page) -> bool:
    return page.evaluate("(() => { const [u, v] = consoleApp.minimap.centre('clutch');"
                         " const d = consoleApp.minimap.context.getImageData(u, v, 1, 1).data;"
                         " return d[0] === 0 && d[1] === 0 && d[2] === 0; })()")


def test_tracked_feet_press_the_pedals_and_the_tablet_sets_floor_block_and_head_height(
        feet_graph):
    graph = feet_graph
    page, relay = Browser(), None
    try:
        open_page(page, graph)
        page.wait_for("consoleApp.tablet.state.viewer_position_m !== null && "
                      "consoleApp.tablet.state.pedal_block_m !== null", WAIT_S)
        assert page.evaluate("document.getElementById('head-now').textContent") == '1.20 m'
        assert page.evaluate("document.getElementById('block').hidden") is False

        # feet flat on the floor beside the block, their trackers published by the page
        # through the bridge: both shown, nothing pressed; then by a tracker node on DDS
        stream_feet_from_page(page)
        page.wait_for("consoleApp.minimap.feet.left && consoleApp.minimap.feet.right", WAIT_S)
        relay = TrackerRelay(graph.observer)
        stop_page_feet(page)
        calibrate_floor(page)

        # the pedal keys send nothing, and a pedal message from the page is refused. Each
        # refusal is an event (volatile): the message is sent again every 0.5 s until the
        # observer hears one (a fresh run's observer, matched late, once missed the only one
        # while the bridge's log showed it refused)
        assert page.evaluate("consoleApp.masters.pedalsFromPage") is False

        def refused_once_more():
            page.evaluate("consoleApp.connection.publish('/footpedals/clutch', "
                          "'sensor_msgs/msg/Joy', {header: {stamp: {sec: 0, nanosec: 0}, "
                          "frame_id: ''}, axes: [], buttons: [1]})")
            return bool(graph.refused('/footpedals/clutch', 'tracked feet'))
        assert wait_until(refused_once_more, WAIT_S, interval_s=0.5), \
            f'refused on /footpedals/clutch: {graph.refused("/footpedals/clutch")}'

        # the head height is refused while PSM1 follows the master
        assert wait_until(lambda: teleop_state(graph) == 'ENABLED', WAIT_S)
        page.wait_for("consoleApp.tablet.state.following.length === 2", WAIT_S)
        page.click('[data-head="1"]')
        tablet_says(page, '✗ viewer_height 1.210: MTML_PSM2, MTMR_PSM1 following: hold the clutch')
        assert parameter(graph, 'master_input', 'viewer_position_m')[2] == pytest.approx(1.2)

        # the left foot presses the clutch: black on the mini-map, PSM1 clutched
        relay.put('left', (CLUTCH.centre_x_m, CLUTCH.centre_y_m, 0.03))
        assert wait_until(lambda: graph.pedals and graph.pedals[-1][1].buttons[0] == 1, WAIT_S)
        assert wait_until(lambda: teleop_state(graph) == 'CLUTCHED', WAIT_S)
        assert wait_until(lambda: clutch_pixel_black(page), WAIT_S)

        # with the clutch held (as the bridge has it too) the head height goes to
        # master_input and to the page's eyes
        page.wait_for("consoleApp.tablet.state.following.length === 0", WAIT_S)
        page.click('[data-head="1"]')
        tablet_says(page, '✓ viewer_height 1.210')
        assert parameter(graph, 'master_input', 'viewer_position_m') == \
            pytest.approx([0.0, 0.0, 1.21])
        assert page.evaluate("consoleApp.scene.eyeHeight") == pytest.approx(1.21)
        assert page.evaluate("document.getElementById('head-now').textContent") == '1.21 m'

        # lift the foot: released, following again
        relay.put('left', FLAT['left'])
        assert wait_until(lambda: graph.pedals[-1][1].buttons[0] == 0, WAIT_S)
        assert wait_until(lambda: teleop_state(graph) == 'ENABLED', WAIT_S)

        # the pedal block 1 cm away from the trainee: pedal_detector and the mini-map
        before = page.evaluate("consoleApp.minimap.centre('clutch')")
        page.click('[data-block="1,0"]')
        tablet_says(page, '✓ pedal_block 0.010 0.000')
        assert parameter(graph, 'pedal_detector', 'pedal_block_offset') == \
            pytest.approx([0.01, 0.0, 0.0])
        after = page.evaluate("consoleApp.minimap.centre('clutch')")
        assert after[1] == before[1] - 3 and after[0] == before[0]   # 300 px/m, x up the map

        # a tracker that goes silent: its foot leaves the mini-map
        relay.drop('right')
        page.wait_for("(() => { const f = consoleApp.minimap.feet.right;"
                      " return performance.now() - f.t > 500; })()", WAIT_S)
    except BaseException:
        print(graph.logs())
        raise
    finally:
        if relay is not None:
            relay.close()
        page.close()
        time.sleep(0.2)

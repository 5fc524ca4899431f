"""The web console in headless Chromium against the real graph on its own domain: the
token, the 3D view, keyboard teleoperation by α, the clutch, the menu, the HUD, the
mini-map, refusals (servo_jp, NaN) and a closed page (the arms hold)."""
import json
import time

import numpy as np
import pytest

from browser import Browser
from console_graph import WAIT_S, open_page
from isle_academy_ros.geometry import inverse
from isle_academy_ros.geometry.frames import T_TIP_VIEW
from isle_academy_ros.shell.messages import pose_to_matrix
from ros_harness import wait_until

pytestmark = [pytest.mark.graph, pytest.mark.browser]

ALPHA = 0.2
STEP_M = 0.005   # desktop.js STEP_M: one arrow key press


def tip_view(graph) -> np.ndarray:
    """PSM1's tool tip in camera_view axes (those of HRSV), m."""
    return (inverse(T_TIP_VIEW) @ pose_to_matrix(graph.tips[-1][1].pose))[:3, 3]


def settle(graph, spread_m=1e-4, window_s=0.6, timeout_s=30.0) -> np.ndarray:
    """The tip once it has stayed within ``spread_m`` for ``window_s``, counting only
    samples from 0.3 s after the call on (input sent just before has reached the arm)."""
    since = time.monotonic_ns() + int(0.3e9)

    def still():
        now = time.monotonic_ns()
        if now - since < window_s * 1e9:
            return False
        recent = [pose_to_matrix(m.pose)[:3, 3] for t, m in list(graph.tips)[-400:]
                  if now - t < window_s * 1e9 and t >= since]
        return len(recent) > 10 and float(np.max(np.ptp(np.array(recent), axis=0))) < spread_m
    assert wait_until(still, timeout_s), 'PSM1 did not settle'
    return tip_view(graph)


def press(page, key, times=1):
    for _ in range(times):
        page.call('press', key=key)


def ensure_running(page, graph) -> None:
    """Clutch 1 running (started from the page when it is not)."""
    def state():
        return json.loads(graph.status[-1][1].data).get('state') if graph.status else None
    if state() != 'running':
        page.evaluate("consoleApp.startScenario('clutch_1')")
    assert wait_until(lambda: state() == 'running', WAIT_S)


def move(page, graph, presses: list[tuple[str, int]], attempts: int = 8) -> np.ndarray:
    """Press the keys and return how far the tip moved (camera view, m), when PSM1
    followed until the graph had the page's final master pose. On a loaded machine the
    page's stream can stall for longer than ik_controller's input_timeout_s: the arm then
    holds and re-anchors (by design), losing the presses made meanwhile; such an attempt is
    made again."""
    for _ in range(attempts):
        assert wait_until(lambda: following(graph) is True, WAIT_S), \
            f'PSM1 is not following (states heard: {teleop_states(graph)})\n{graph.logs()}'
        start = settle(graph)
        mark = len(graph.following)
        for key, times in presses:
            press(page, key, times)
        target = np.array(page.evaluate('consoleApp.masters.masters.MTMR.position'))

        def arrived():
            if not graph.masters:
                return False
            p = graph.masters[-1][1].pose.position
            return np.linalg.norm(np.array([p.x, p.y, p.z]) - target) < 1e-6
        assert wait_until(arrived, WAIT_S), 'the master pose never reached the graph'
        time.sleep(0.05)
        held = len(graph.following) != mark
        end = settle(graph)
        if not held:
            return end - start
        print('PSM1 held while the keys were pressed (stalled input); trying again')
    raise AssertionError(f'PSM1 was held in each of {attempts} attempts')


def teleop_states(graph) -> list[str]:
    return [m.data for _, m in list(graph.states)]


def teleop_state(graph) -> str | None:
    """The last teleop state heard, if any."""
    return (teleop_states(graph) or [None])[-1]


def following(graph) -> bool | None:
    return graph.following[-1][1].data if graph.following else None


def test_a_page_only_watches_until_its_user_gives_input(console_graph):
    browser = Browser()
    try:
        open_page(browser, console_graph, drive=False)
        time.sleep(1.0)
        assert browser.evaluate('consoleApp.masters.sent') == 0
        assert browser.evaluate('consoleApp.connection.outgoing.size') == 0
        browser.call('press', key='ArrowUp')
        browser.wait_for('consoleApp.masters.sent > 5', WAIT_S)
    finally:
        browser.close()


def test_the_page_is_refused_without_the_token_and_loads_with_it(console_graph):
    browser = Browser()
    try:
        assert browser.goto(console_graph.base + '/')['status'] == 403
        assert browser.goto(console_graph.base + '/?token=wrong')['status'] == 403
        assert browser.goto(console_graph.base + '/static/app.js')['status'] == 403
        # The WebSocket without the token never opens.
        outcome = browser.evaluate(f"""new Promise((done) => {{
            const ws = new WebSocket('{console_graph.base.replace('http', 'ws')}/ws',
                                     ['foxglove.sdk.v1']);
            ws.onopen = () => done('open'); ws.onerror = () => done('refused');
            setTimeout(() => done('timeout'), 5000); }})""")
        assert outcome == 'refused'
        open_page(browser, console_graph)
        assert browser.evaluate('consoleApp.connection.channels.size') >= 20
    finally:
        browser.close()


def test_choosing_clutch_1_in_the_menu_starts_it_and_the_hud_shows_instruction_avoid_and_score(
        console_graph, page):
    page.wait_for("document.querySelector('[data-scenario=clutch_1]') !== null", WAIT_S)
    tooltip = page.evaluate("document.querySelector('[data-scenario=clutch_1]').title")
    page.click('[data-scenario=clutch_1]')

    def running():
        return any(json.loads(m.data).get('state') == 'running' and
                   json.loads(m.data).get('scenario') == 'clutch_1'
                   for _, m in list(console_graph.status))
    assert wait_until(running, WAIT_S), 'clutch_1 did not start from the menu'
    status = json.loads(console_graph.status[-1][1].data)
    # the HUD follows the throttled status stream: it shows the instruction once the
    # running status has reached the page (a stalled page may still show 'waiting')
    expected = json.dumps(status['instruction'])
    page.wait_for(f"document.getElementById('instruction').textContent === {expected}", WAIT_S)
    assert page.evaluate("document.getElementById('instruction').textContent") == \
        status['instruction']
    # and what to avoid in this exercise, from the same status
    avoid = 'Avoid: ' + ' · '.join(status['avoid'])
    assert status['avoid'] and tooltip == avoid
    assert page.evaluate("document.getElementById('avoid').textContent") == avoid
    # the run's own total first (it starts near 100: no time over, no penalty yet), not the
    # 0.0 shown before it began (a fresh run once read that, then took the run's first
    # total for the energy penalty)
    page.wait_for("parseFloat(document.getElementById('score-total').textContent) > 0", WAIT_S)
    first = page.evaluate("document.getElementById('score-total').textContent")
    # The coag pedal (key 1) held away from any target is Misapplied Energy: the live
    # score drops once it passes the scenario's 1.5 s threshold.
    page.call('keyDown', key='1')
    try:
        page.wait_for(f"document.getElementById('score-total').textContent !== '{first}'", WAIT_S)
    finally:
        page.call('keyUp', key='1')
    assert float(page.evaluate("document.getElementById('score-total').textContent")) < \
        float(first)


PIXELS = """(() => {
  const s = consoleApp.scene; const r = s.renderer; const gl = r.getContext();
  const grab = () => { r.render(s.scene, s.camera());
    const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
    const px = new Uint8Array(w * h * 4); gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
    return px; };
  const diff = (a, b) => { let n = 0; for (let i = 0; i < a.length; i += 4) {
    if (Math.abs(a[i] - b[i]) + Math.abs(a[i + 1] - b[i + 1]) + Math.abs(a[i + 2] - b[i + 2]) > 30) n++; }
    return n; };
  const all = grab();
  const arms = Object.values(s.arms); arms.forEach((a) => { a.visible = false; });
  const noArms = grab(); arms.forEach((a) => { a.visible = true; });
  s.propGroup.visible = false; const noProps = grab(); s.propGroup.visible = true;
  const bg = new Uint8Array(all.length);
  return { arms: diff(all, noArms), props: diff(all, noProps), props_count: s.props.size,
           total: all.length / 4 };
})()"""


def test_the_3d_view_shows_the_arms_and_the_scenario_props(console_graph, page, tmp_path):
    page.wait_for("consoleApp.latest['/scenario/status'] !== undefined", WAIT_S)
    if page.evaluate('consoleApp.scene.props.size') == 0:   # waiting: no scene yet
        page.evaluate("consoleApp.startScenario('clutch_1')")
    page.wait_for('consoleApp.scene.props.size > 0', WAIT_S)
    page.wait_for("consoleApp.latest['/PSM1/measured_js'] !== undefined", WAIT_S)
    page.wait_for("consoleApp.latest['/ECM/measured_js'] !== undefined", WAIT_S)
    # the endoscope rides the ECM tip, placed by the animation loop: wait for two frames
    # drawn after the arms' joints arrived (a software renderer draws a frame in ~1 s)
    drawn = page.evaluate('consoleApp.scene.frames')
    page.wait_for(f'consoleApp.scene.frames >= {drawn + 2}', WAIT_S)
    page.call('screenshot', path=str(tmp_path / 'endoscope.png'))
    endoscope = page.evaluate(PIXELS)
    page.evaluate('consoleApp.toggleView()')
    third = page.evaluate(PIXELS)
    page.call('screenshot', path=str(tmp_path / 'third_person.png'))
    print('pixels (endoscope, third person):', endoscope, third)
    assert endoscope['props'] > 200 and endoscope['arms'] > 50, endoscope
    assert third['props'] > 50 and third['arms'] > 200, third


def test_a_slow_renderer_leaves_the_main_thread_to_the_input(console_graph, page):
    """Each frame's cost is measured up to the first task after it (a software renderer
    spends most of a frame after the render call returns); the next frame waits until
    cost / 0.25 has passed, so at least three quarters of the main thread is the input's."""
    page.wait_for('consoleApp.scene.frameLog.length >= 12', WAIT_S)
    log = page.evaluate('consoleApp.scene.frameLog.slice(-12)')
    for (begin, cost), (after, _) in zip(log, log[1:]):
        assert cost > 0 and after - begin >= cost / 0.25 - 1.0, log


def test_the_masters_stream_on_while_the_main_thread_is_held(console_graph, page):
    """The masters stream from the outbox's worker, not from the main thread: while a
    script holds the main thread for 1.5 s (a software renderer's frame can hold it 50 ms
    and more), the graph still gets the masters without a gap past the arm's input timeout
    and PSM1 keeps following."""
    assert wait_until(lambda: following(console_graph) is True, WAIT_S)
    # the HUD tells the page's two connections apart when only one is ready
    assert page.evaluate("document.getElementById('connection').textContent") == 'bridge: ready'
    page.evaluate("consoleApp.hud.connection('ready', 'closed')")
    assert page.evaluate("document.getElementById('connection').textContent") == \
        'bridge: ready (input: closed)'
    page.evaluate("consoleApp.hud.connection('ready', 'ready')")
    begin = time.monotonic_ns()
    held_ms = page.evaluate("(() => { const t = performance.now(); "
                            "while (performance.now() - t < 1500) {} "
                            "return performance.now() - t; })()")
    end = time.monotonic_ns()
    assert held_ms >= 1500
    stamps = [t for t, _ in list(console_graph.masters) if begin <= t <= end]
    gaps_s = np.diff([begin, *stamps, end]) / 1e9
    print(f'main thread held {held_ms:.0f} ms: {len(stamps)} master poses on DDS, '
          f'largest gap {gaps_s.max() * 1e3:.0f} ms')
    assert len(stamps) > 10 and gaps_s.max() < 0.5, (len(stamps), gaps_s.max())
    assert not [m for t, m in list(console_graph.following) if begin <= t and not m.data]


def test_keys_move_psm1_by_alpha_times_the_master_and_the_clutch_holds_it_without_a_jump(
        console_graph, page):
    page.wait_for("consoleApp.latest['/PSM1/measured_cp'] !== undefined", WAIT_S)
    ensure_running(page, console_graph)
    # master +40 mm up (HRSV z), +20 mm left (HRSV y)
    moved = move(page, console_graph, [('ArrowUp', 8), ('ArrowLeft', 4)])
    expected = ALPHA * np.array([0.0, 4 * STEP_M, 8 * STEP_M])
    print('tip moved', moved, 'expected', expected)
    gaps = sorted(page.evaluate('consoleApp.masters.gaps'))
    print(f'page stream gaps: p50 {gaps[len(gaps) // 2]:.1f} ms, max {gaps[-1]:.1f} ms')
    assert np.linalg.norm(moved - expected) < 1.5e-3

    held_from = settle(console_graph)
    page.call('keyDown', key='f')
    assert wait_until(lambda: console_graph.clutch and
                      console_graph.clutch[-1][1].buttons[0] == 1, WAIT_S)
    centre = page.evaluate("consoleApp.minimap.centre('clutch')")
    page.wait_for("(() => { const [u, v] = consoleApp.minimap.centre('clutch');"
                  " const d = consoleApp.minimap.context.getImageData(u, v, 1, 1).data;"
                  " return d[0] === 0 && d[1] === 0 && d[2] === 0; })()", WAIT_S)
    # ik_controller has taken the clutch (the observer's copy of the pedal can arrive
    # first) before the hand comes back
    assert wait_until(lambda: teleop_state(console_graph) == 'CLUTCHED', WAIT_S)
    press(page, 'ArrowDown', 8)    # the hand comes back while clutched
    time.sleep(0.5)
    held = settle(console_graph)
    assert np.linalg.norm(held - held_from) < 5e-4, 'the clutch did not hold PSM1'
    page.call('keyUp', key='f')
    assert wait_until(lambda: console_graph.clutch[-1][1].buttons[0] == 0, WAIT_S)
    assert wait_until(lambda: teleop_state(console_graph) == 'ENABLED', WAIT_S)
    page.wait_for("(() => { const [u, v] = consoleApp.minimap.centre('clutch');"
                  " return consoleApp.minimap.context.getImageData(u, v, 1, 1).data[0] > 150; })()",
                  WAIT_S)
    released = settle(console_graph)
    assert np.linalg.norm(released - held) < 5e-4, 'PSM1 jumped after the clutch'
    assert centre is not None
    after = move(page, console_graph, [('ArrowDown', 4)])   # following from the new anchor
    assert np.linalg.norm(after - ALPHA * np.array([0.0, 0.0, -4 * STEP_M])) < 1.5e-3


def test_the_browser_cannot_publish_servo_jp_and_nan_is_refused_while_the_arm_holds(
        console_graph, page):
    assert wait_until(lambda: following(console_graph) is True, WAIT_S)
    before = settle(console_graph)
    page.evaluate("""(() => { for (let i = 0; i < 20; i++) consoleApp.connection.publish(
        '/PSM1/servo_jp', 'sensor_msgs/msg/JointState', {header: {stamp: {sec: 0, nanosec: 0},
        frame_id: ''}, name: ['outer_yaw', 'outer_pitch', 'outer_insertion', 'outer_roll',
        'outer_wrist_pitch', 'outer_wrist_yaw'], position: [0.8, 0.5, 0.2, 1, 1, 1],
        velocity: [], effort: []}); })()""")
    assert wait_until(lambda: console_graph.refused('/PSM1/servo_jp'), WAIT_S)
    publishers = console_graph.observer.node.get_publishers_info_by_topic('/PSM1/servo_jp')
    assert {p.node_name for p in publishers} == {'ik_controller'}
    # NaN from the page instead of the master stream: refused, and the arm holds.
    page.evaluate("consoleApp.masters.streaming = false")
    page.evaluate("""new Promise((done) => { let n = 0; const t = setInterval(() => {
        consoleApp.connection.publishText('/MTMR/measured_cp', 'geometry_msgs/msg/PoseStamped',
          '{"pose": {"position": {"x": NaN, "y": 0, "z": 0}, ' +
          '"orientation": {"x": 0, "y": 0, "z": 0, "w": 1}}}');
        if (++n === 60) { clearInterval(t); done(n); } }, 16); })""")
    assert console_graph.refused('/MTMR/measured_cp', 'not finite')
    assert wait_until(lambda: following(console_graph) is False, WAIT_S)
    assert np.linalg.norm(settle(console_graph) - before) < 5e-4
    page.evaluate("consoleApp.masters.streaming = true")
    assert wait_until(lambda: following(console_graph) is True, WAIT_S)


def test_closing_the_page_makes_the_arm_hold(console_graph, page):
    assert wait_until(lambda: following(console_graph) is True, WAIT_S)
    press(page, 'ArrowRight', 4)
    page.call('closePage')
    assert wait_until(lambda: following(console_graph) is False, WAIT_S), \
        'PSM1 kept following a closed page'
    held = settle(console_graph)
    time.sleep(1.0)
    assert np.linalg.norm(tip_view(console_graph) - held) < 3e-4


def test_the_tablet_sets_the_motion_scale(console_graph, page):
    from std_msgs.msg import Float64

    from isle_academy_ros.shell.qos import LATCHED
    scales = console_graph.observer.collect(Float64, '/console/teleop/scale', LATCHED)
    assert wait_until(lambda: bool(scales), WAIT_S)
    try:
        page.click('[data-scale="0.4"]')
        assert wait_until(lambda: scales[-1][1].data == pytest.approx(0.4), WAIT_S)
        page.wait_for("document.getElementById('scale-now').textContent === 'α = 0.40'", WAIT_S)
    finally:
        page.click('[data-scale="0.2"]')
        assert wait_until(lambda: scales[-1][1].data == pytest.approx(0.2), WAIT_S)


def test_a_page_that_lost_a_state_change_catches_up(console_graph, page):
    """A page that falls behind loses the oldest messages queued for it (foxglove-sdk's
    per-client backlog), a one-off change of latched state among them: the bridge sends
    latched state again every 2 s. The page here ignores /console/teleop/scale while the
    tablet changes it, as if that message had been dropped."""
    from std_msgs.msg import Float64

    from isle_academy_ros.shell.qos import LATCHED
    scales = console_graph.observer.collect(Float64, '/console/teleop/scale', LATCHED)
    shown = "document.getElementById('scale-now').textContent"
    page.wait_for(f"{shown} === 'α = 0.20'", WAIT_S)
    handlers = "consoleApp.connection.handlers"
    page.evaluate(f"window.kept = {handlers}.get('/console/teleop/scale'); "
                  f"{handlers}.set('/console/teleop/scale', [])")
    try:
        page.click('[data-scale="0.4"]')
        assert wait_until(lambda: scales and scales[-1][1].data == pytest.approx(0.4), WAIT_S)
        time.sleep(0.5)        # the change itself went by while the page ignored it
        assert page.evaluate(shown) == 'α = 0.20'
        page.evaluate(f"{handlers}.set('/console/teleop/scale', window.kept)")
        page.wait_for(f"{shown} === 'α = 0.40'", WAIT_S)
    finally:
        page.evaluate(f"if (window.kept) {handlers}.set('/console/teleop/scale', window.kept)")
        page.click('[data-scale="0.2"]')
        assert wait_until(lambda: scales[-1][1].data == pytest.approx(0.2), WAIT_S)

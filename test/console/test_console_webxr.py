"""The console's WebXR path with an emulated headset (iwer, injected by the test before the
page's scripts): the right controller moves PSM1 by α through master_input, its trigger
closes the jaw; a tracked hand's pinch closes it; the hand lost makes PSM1 hold."""
import time

import numpy as np
import pytest

from browser import WEB, Browser
from console_graph import WAIT_S, open_page
from ros_harness import wait_until
from test_console_browser import ALPHA, ensure_running, following, settle, teleop_states, \
    tip_view

pytestmark = [pytest.mark.graph, pytest.mark.browser]

GRIP = 'consoleApp.xr.lastTrigger.right'


def jaw(graph) -> float:
    return float(graph.jaw[-1][1].position[0])


def xr_move(page, graph, expression: str, attempts: int = 8) -> np.ndarray:
    """Run ``expression`` (moves an emulated device) and return the tip's motion in the
    camera view, from an attempt in which PSM1 kept following (see test_console_browser)."""
    for attempt in range(attempts):
        assert wait_until(lambda: following(graph) is True, WAIT_S), \
            f'PSM1 is not following (states heard: {teleop_states(graph)})\n{graph.logs()}'
        start = settle(graph)
        mark = len(graph.following)
        page.evaluate(expression)
        time.sleep(0.3)
        end = settle(graph)
        if len(graph.following) == mark:
            return end - start
        page.evaluate(expression.replace('+=', '-='))   # undo, then try again
        time.sleep(0.5)
    raise AssertionError(f'PSM1 was held in each of {attempts} attempts')


def test_an_emulated_headset_drives_psm1_with_controllers_and_hands(console_graph, tmp_path):
    browser = Browser()
    try:
        browser.call('initScript', path=str(WEB / 'dist' / 'xr_emulator.js'))
        open_page(browser, console_graph)
        ensure_running(browser, console_graph)
        browser.evaluate("""(() => { const d = window.__iwerDevice;
            d.controllers.right.position.set(0.2, 1.0, -0.35);
            d.controllers.left.position.set(-0.2, 1.0, -0.35); })()""")
        browser.wait_for("!document.getElementById('xr-enter').hidden", WAIT_S)
        browser.click('#xr-enter')
        browser.wait_for('consoleApp.xr.session !== null && consoleApp.xr.published.right > 20',
                         WAIT_S)
        assert browser.evaluate('consoleApp.masters.streaming') is False

        # Right controller 5 cm up (WebXR +y = vr_world +z = HRSV +z): PSM1 α × 5 cm up.
        moved = xr_move(browser, console_graph,
                        '__iwerDevice.controllers.right.position.y += 0.05')
        print('tip moved', moved)
        assert np.linalg.norm(moved - ALPHA * np.array([0.0, 0.0, 0.05])) < 1.5e-3

        assert wait_until(lambda: bool(console_graph.jaw), WAIT_S)
        opened = jaw(console_graph)
        browser.evaluate("__iwerDevice.controllers.right.updateButtonValue('trigger', 1)")
        assert wait_until(lambda: jaw(console_graph) < opened - 0.3, WAIT_S), \
            f'the trigger did not close the jaw ({opened:.2f} → {jaw(console_graph):.2f})'
        browser.evaluate("__iwerDevice.controllers.right.updateButtonValue('trigger', 0)")
        assert wait_until(lambda: jaw(console_graph) > opened - 0.05, WAIT_S)

        # Hands instead of controllers: the right hand where the controller was.
        browser.evaluate("""(() => { const d = window.__iwerDevice;
            const c = d.controllers.right.position;
            d.primaryInputMode = 'hand';
            d.hands.right.position.set(c.x, c.y, c.z);
            d.hands.left.position.set(-0.2, 1.0, -0.35); })()""")
        browser.wait_for('consoleApp.xr.lastTrigger.right !== null && '
                         'consoleApp.xr.lastTrigger.right < 0.5', WAIT_S)
        assert wait_until(lambda: jaw(console_graph) > opened - 0.05, WAIT_S)
        browser.evaluate('__iwerDevice.hands.right.updatePinchValue(1)')
        browser.wait_for(f'{GRIP} > 0.9', WAIT_S)
        assert wait_until(lambda: jaw(console_graph) < opened - 0.3, WAIT_S), \
            'the pinch did not close the jaw'
        browser.evaluate('__iwerDevice.hands.right.updatePinchValue(0)')
        assert wait_until(lambda: jaw(console_graph) > opened - 0.05, WAIT_S)

        # The hand leaves the tracking field: PSM1 holds, it does not jump.
        assert wait_until(lambda: following(console_graph) is True, WAIT_S)
        before = settle(console_graph)
        browser.evaluate('__iwerDevice.hands.right.connected = false')
        assert wait_until(lambda: following(console_graph) is False, WAIT_S), \
            'PSM1 kept following a lost hand'
        held = settle(console_graph)
        assert np.linalg.norm(held - before) < 5e-4
        time.sleep(1.0)
        assert np.linalg.norm(tip_view(console_graph) - held) < 3e-4
        browser.call('screenshot', path=str(tmp_path / 'webxr.png'))
    finally:
        browser.close()

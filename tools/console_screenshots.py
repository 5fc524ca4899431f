"""Regenerate the screenshots of docs/console.md in headless Chromium against a real graph:
`.venv/bin/python tools/console_screenshots.py` (needs `make console-web chromium`)."""
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(REPO / 'test' / 'console'), str(REPO / 'test')]

from isle_academy_ros.environment import prepare_ros_environment  # noqa: E402

prepare_ros_environment()

from browser import Browser  # noqa: E402
from console_graph import ConsoleGraph  # noqa: E402

SIZE = (960, 600)


def main(scenario: str = 'wrist_articulation_1') -> None:
    graph = ConsoleGraph(Path(tempfile.mkdtemp(prefix='console_shots_')))
    browser = Browser(viewport=SIZE)
    try:
        browser.goto(f'{graph.url}&width={SIZE[0]}&height={SIZE[1]}')
        browser.wait_for("window.consoleApp && consoleApp.ready && "
                         "consoleApp.connection.state === 'ready'", 60.0)
        browser.evaluate(f"consoleApp.startScenario('{scenario}')")
        browser.wait_for('consoleApp.scene.props.size > 0', 30.0)
        browser.wait_for("document.getElementById('score-total').textContent !== '–'", 30.0)
        browser.call('keyDown', key='f')       # the clutch held: black on the mini-map
        time.sleep(1.0)
        browser.call('screenshot', path=str(REPO / 'docs' / 'console_endoscope.png'))
        browser.call('keyUp', key='f')
        browser.evaluate('consoleApp.toggleView()')
        time.sleep(1.0)
        browser.call('screenshot', path=str(REPO / 'docs' / 'console_third_person.png'))
    finally:
        browser.close()
        graph.close()


if __name__ == '__main__':
    main(*sys.argv[1:])

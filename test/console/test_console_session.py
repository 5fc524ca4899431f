"""A person's session through `bringup --console` (what `make console` runs): keys scripted
by the browser, the exercise chosen in the menu; it is recorded and scored like the
emulated trainee's — the bag opens in rosbags and `score` on it equals the live final."""
import json
import time

import pytest
from std_msgs.msg import String

from browser import Browser, browser_available
from console_graph import open_page
from isle_academy_ros.analytics.rescore import score_bag
from isle_academy_ros.shell.processes import StopTimeouts, start_process
from isle_academy_ros.shell.qos import EVENTS, LATCHED
from ros_harness import BIN, REPO, DomainLease, Observer, ros_environment, wait_until

pytestmark = [pytest.mark.graph, pytest.mark.browser, pytest.mark.slow]


class _Session:
    """What the page needs of a graph fixture: its URL."""
    def __init__(self, url: str) -> None:
        self.url = url


def test_a_person_at_the_console_is_recorded_and_scored_like_the_trainee(tmp_path):
    why = browser_available()
    if why:
        pytest.skip(why)
    lease = DomainLease()
    observer = Observer(lease.domain_id, 'instructor')
    statuses = observer.collect(String, '/scenario/status', LATCHED)
    abort = observer.publisher(String, '/scenario/command', EVENTS)
    bringup = start_process('bringup', [
        str(BIN / 'bringup'), '--console', '--console-port', '0', '--domain-id',
        str(lease.domain_id), '--bag-root', str(tmp_path / 'bags'), '--session-name', 'person',
        '--log-dir', str(tmp_path / 'log'), '--linger-s', '0', '--timeout-s', '240',
        '--summary-json', str(tmp_path / 'live_final.json')],
        env=ros_environment(lease.domain_id), log_path=tmp_path / 'bringup.log', cwd=REPO)
    browser = Browser()
    try:
        url_file = tmp_path / 'log' / 'person' / 'console_url.txt'
        assert wait_until(url_file.is_file, 120.0), (tmp_path / 'bringup.log').read_text()
        assert wait_until(lambda: 'web console: ' in (tmp_path / 'bringup.log').read_text(),
                          60.0)
        open_page(browser, _Session(url_file.read_text().strip()))
        browser.wait_for("document.querySelector('[data-scenario=clutch_1]') !== null", 30.0)
        browser.call('click', selector='[data-scenario=clutch_1]')
        assert wait_until(lambda: statuses and
                          json.loads(statuses[-1][1].data).get('state') == 'running', 30.0)
        for key, times in (('ArrowDown', 3), ('ArrowLeft', 4), ('PageUp', 2)):
            for _ in range(times):
                browser.call('press', key=key)
        browser.call('keyDown', key='1')          # coag, away from any target
        time.sleep(3.0)
        browser.call('keyUp', key='1')
        browser.call('keyDown', key='f')          # a clutch press
        time.sleep(0.5)
        browser.call('keyUp', key='f')
        time.sleep(1.0)
        abort.publish(String(data='abort'))       # the instructor ends the run
        assert wait_until(lambda: not bringup.running(), 120.0), 'bringup did not finish'
        assert bringup.returncode() == 0, (tmp_path / 'bringup.log').read_text()[-3000:]
    finally:
        browser.close()
        if bringup.running():
            bringup.stop(StopTimeouts())
        observer.close()
        lease.release()

    bag = tmp_path / 'bags' / 'person'
    live = json.loads((tmp_path / 'live_final.json').read_text())
    assert live['scenario'] == 'clutch_1' and live['state'] == 'aborted'
    assert json.loads((bag / 'score.json').read_text()) == live
    assert score_bag(bag).final == live
    from rosbags.highlevel import AnyReader
    with AnyReader([bag]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts.get('/MTMR/measured_cp', 0) > 100       # the page's master stream
    assert counts.get('/footpedals/coag', 0) >= 2          # pressed and released
    assert counts.get('/footpedals/click', 0) >= 2         # coag and clutch presses
    misapplied = [p for p in live['penalties'] if p['name'] == 'misapplied_energy']
    assert misapplied and misapplied[0]['value'] >= 1.0, live['penalties']

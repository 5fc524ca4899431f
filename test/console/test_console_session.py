"""A person's session through `bringup --console` (what `make console` runs): keys scripted
by the browser, the exercise chosen in the menu; it is recorded and scored like the
emulated trainee's — the bag opens in rosbags and `score` on it gives the live final (to a
stream sample or two where a measure is taken from samples, see ``differences``)."""
import json
import time

import pytest
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import Joy
from std_msgs.msg import String

from browser import Browser, browser_available
from console_graph import open_page
from isle_academy_ros.analytics.rescore import score_bag
from isle_academy_ros.shell.processes import StopTimeouts, start_process
from isle_academy_ros.shell.qos import EVENTS, LATCHED, SCORED_STREAM
from ros_harness import BIN, REPO, DomainLease, Observer, ros_environment, wait_until

pytestmark = [pytest.mark.graph, pytest.mark.browser, pytest.mark.slow]


class _Session:
    """What the page needs of a graph fixture: its URL."""
    def __init__(self, url: str) -> None:
        self.url = url


#: The measures taken from stream samples, and how far the bag's may lie from the live one:
#: a recorder or an analytics node short of CPU on wall time can miss a sample or two of a
#: stream (the master box hangs on a few extreme ones), never an event.
SAMPLED = {'master_workspace_range': 0.002, 'instruments_out_of_view': 0.05,
           'economy_of_motion': 0.01}


def differences(live: dict, offline: dict) -> list[str]:
    """How the bag's final differs from the live one beyond what ``SAMPLED`` allows: every
    field but the sampled measures and the points and total that follow from them equal."""
    said = [f'{key}: live {live.get(key)!r}, bag {offline.get(key)!r}' for key in
            ('scenario', 'state', 'reason', 'repetitions_completed', 'repetitions')
            if live.get(key) != offline.get(key)]
    moved = 0.0
    for part in ('metrics', 'penalties'):
        bag = {entry['name']: entry for entry in offline.get(part, [])}
        for entry in live[part]:
            other = bag.get(entry['name'])
            if entry['name'] in SAMPLED and other is not None:
                off = abs(other.get('value', 0.0) - entry.get('value', 0.0))
                moved += abs(other['points'] - entry['points'])
                if off <= SAMPLED[entry['name']] + 1e-9:
                    continue
            if other != entry:
                said.append(f"{part} {entry['name']}: live {entry}, bag {other}")
    if abs(offline['total'] - live['total']) > moved + 1e-6:
        said.append(f"total: live {live['total']}, bag {offline['total']}, of which "
                    f'{moved:.3f} points come from the sampled measures')
    return said


def _xyz(pose: PoseStamped) -> list[float]:
    p = pose.pose.position
    return [p.x, p.y, p.z]


def _pressed(received: list) -> int | None:
    """The latest state of a pedal on DDS (1 pressed, 0 up), None before any."""
    return int(received[-1][1].buttons[0]) if received else None


def test_a_person_at_the_console_is_recorded_and_scored_like_the_trainee(tmp_path):
    why = browser_available()
    if why:
        pytest.skip(why)
    lease = DomainLease()
    observer = Observer(lease.domain_id, 'instructor')
    statuses = observer.collect(String, '/scenario/status', LATCHED)
    abort = observer.publisher(String, '/scenario/command', EVENTS)
    masters = observer.collect(PoseStamped, '/MTMR/measured_cp', SCORED_STREAM)
    coag = observer.collect(Joy, '/footpedals/coag', EVENTS)
    clutch = observer.collect(Joy, '/footpedals/clutch', EVENTS)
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
        browser.click('[data-scenario=clutch_1]')
        assert wait_until(lambda: statuses and
                          json.loads(statuses[-1][1].data).get('state') == 'running', 30.0)
        # Like a person, each action waits to be seen before the next: a page starved of
        # CPU handles keys seconds late (seen: its moves came after the abort).
        start = browser.evaluate('consoleApp.masters.masters.MTMR.position')
        for key, times in (('ArrowDown', 3), ('ArrowLeft', 4), ('PageUp', 2)):
            for _ in range(times):
                browser.call('press', key=key)
        moved = browser.evaluate('consoleApp.masters.masters.MTMR.position')
        assert moved != start
        assert wait_until(lambda: masters and _xyz(masters[-1][1]) == pytest.approx(
            moved, abs=1e-6), 60.0), 'the moved master never reached the graph'
        browser.call('keyDown', key='1')          # coag, away from any target
        assert wait_until(lambda: _pressed(coag) == 1, 60.0), 'coag was not pressed'
        time.sleep(3.0)                            # held for 3 s
        browser.call('keyUp', key='1')
        assert wait_until(lambda: _pressed(coag) == 0, 60.0), 'coag was not released'
        browser.call('keyDown', key='f')          # a clutch press
        assert wait_until(lambda: _pressed(clutch) == 1, 60.0), 'clutch was not pressed'
        browser.call('keyUp', key='f')
        assert wait_until(lambda: _pressed(clutch) == 0, 60.0), 'clutch was not released'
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
    assert not differences(live, score_bag(bag).final)
    from rosbags.highlevel import AnyReader
    with AnyReader([bag]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts.get('/MTMR/measured_cp', 0) > 100       # the page's master stream
    assert counts.get('/footpedals/coag', 0) >= 2          # pressed and released
    assert counts.get('/footpedals/click', 0) >= 2         # coag and clutch presses
    misapplied = [p for p in live['penalties'] if p['name'] == 'misapplied_energy']
    assert misapplied and misapplied[0]['value'] >= 1.0, live['penalties']

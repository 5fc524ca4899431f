"""The console's graph for browser tests and tools: the patient side, the scenario manager,
analytics, the controller, master_input and the bridge on a domain of their own; with
``tracked_feet``, feet_trackers and pedal_detector too (``bringup --console --tracked-feet``)."""
import json
from pathlib import Path

from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState, Joy
from std_msgs.msg import Bool, String

from browser import Browser
from isle_academy_ros.shell.qos import EVENTS, LATCHED
from ros_harness import CONFIG, DomainLease, NodeLauncher, Observer, wait_until

#: How long (s) a browser test waits for what the page or the graph should show next. A
#: condition met returns at once; a slow machine (a page rendering in software beside a
#: whole graph on 2 cores) has taken over 15 s for one update, so the limit is generous.
WAIT_S = 60.0

__all__ = ['ConsoleGraph', 'open_page']


class ConsoleGraph:
    def __init__(self, tmp: Path, tracked_feet: bool = False) -> None:
        self.lease = DomainLease()
        # The observer listens before any node starts, so it hears every teleop state
        # change; the states are latched too, so the current one arrives however late the
        # match (a fresh run's observer once missed the ENABLED sent ~2 s after start).
        self.observer = Observer(self.lease.domain_id, 'console_test_observer')
        obs = self.observer
        self.tips = obs.collect(PoseStamped, '/PSM1/measured_cp')
        self.masters = obs.collect(PoseStamped, '/MTMR/measured_cp')
        self.status = obs.collect(String, '/scenario/status', LATCHED)
        self.refusals = obs.collect(String, '/console/bridge/refusals', EVENTS)
        self.clutch = obs.collect(Joy, '/footpedals/clutch', EVENTS)
        self.following = obs.collect(Bool, '/MTMR_PSM1/following', LATCHED)
        self.states = obs.collect(String, '/MTMR_PSM1/current_state', LATCHED)
        self.jaw = obs.collect(JointState, '/PSM1/jaw/measured_js')
        self.launcher = NodeLauncher(self.lease.domain_id, tmp)
        url_file = tmp / 'console_url.txt'
        self.launcher.start('arm_sim', param_files=[CONFIG / 'arm_sim.yaml', CONFIG / 'cart.yaml'])
        self.launcher.start('scenario_manager', params=['scenario:=clutch_1', 'autostart:=false'])
        self.launcher.start('analytics')
        # The page streams the masters at 30 Hz (from a worker), but on a shared 2-core
        # machine under load the browser and the bridge stall for several 100 ms; past
        # input_timeout_s (0.1 s) the arm holds and re-anchors, as designed. The tests give
        # the stream 0.5 s, so they measure the mapping rather than the machine's load;
        # holding on a silent page is still tested (test_closing_the_page_makes_the_arm_hold).
        self.launcher.start('ik_controller', param_files=[CONFIG / 'ik_controller.yaml',
                                                          CONFIG / 'cart.yaml'],
                            params=['input_timeout_s:=0.5'])
        self.launcher.start('master_input', param_files=[CONFIG / 'master_input.yaml',
                                                         CONFIG / 'console.yaml'])
        bridge_params = ['port:=0', f'url_file:={url_file}']
        if tracked_feet:
            self.launcher.start('pedal_detector')
            self.launcher.start('feet_trackers', param_files=[CONFIG / 'feet_trackers.yaml',
                                                              CONFIG / 'console.yaml'])
            bridge_params.append('pedals_from:=feet')
        self.launcher.start('bridge', param_files=[CONFIG / 'bridge.yaml', CONFIG / 'console.yaml'],
                            params=bridge_params)
        assert wait_until(url_file.is_file, 60.0), 'the bridge did not start'
        self.url = url_file.read_text().strip()
        self.base = self.url.split('/?')[0]
        assert wait_until(lambda: bool(self.tips), 60.0), 'arm_sim is not publishing'

    def refused(self, topic: str, fragment: str = '') -> list[dict]:
        found = [json.loads(m.data) for _, m in list(self.refusals)]
        return [r for r in found if r['topic'] == topic and fragment in r['reason']]

    def logs(self) -> str:
        """The last lines of every node's log, to print when a test fails."""
        return '\n'.join(f'----- {process.name} (last lines) -----\n{process.log_tail()}'
                          for process in self.launcher.processes)

    def close(self) -> list:
        self.observer.close()
        results = self.launcher.stop_all()
        self.lease.release()
        return results


def open_page(browser: Browser, graph: ConsoleGraph, size=(320, 240), drive=True) -> None:
    """Load the page; with ``drive`` press H (home the hand), the user's first input,
    after which the page streams its masters (a page only watches until then)."""
    answer = browser.goto(f'{graph.url}&width={size[0]}&height={size[1]}')
    assert answer['status'] == 200, answer
    browser.wait_for("window.consoleApp && consoleApp.ready && "
                     "consoleApp.connection.state === 'ready'", WAIT_S)
    if drive:
        browser.call('press', key='h')
        browser.wait_for('consoleApp.masters.sent > 5', WAIT_S)

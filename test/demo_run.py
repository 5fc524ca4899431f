"""The demo as `make demo` runs it (bringup on wall time, recorded), run once per test
session and shared: the system tests read what an outside user saw of it, the recording
tests read its bag (a demo costs a minute; every test that needs one uses this one).

``ISLE_DEMO_BAG=<bag folder of a demo session named demo_session>`` makes the bag tests
reuse one instead while developing.
"""
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from geometry_msgs.msg import Vector3Stamped
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from isle_academy_ros.shell.processes import running_processes
from isle_academy_ros.shell.qos import EVENT_LOG, LATCHED
from ros_harness import REPO, DomainLease, Observer, logs_tail, ros_environment

BRINGUP = Path(sys.prefix) / 'bin' / 'bringup'
#: The demo's session (and bag folder) name.
SESSION = 'demo_session'


def start_bringup(domain, tmp_path, *extra):
    """bringup as the demo runs it, on ``domain``, writing under ``tmp_path``."""
    log = open(tmp_path / 'bringup.out', 'w')  # noqa: SIM115
    process = subprocess.Popen(
        [str(BRINGUP), '--domain-id', str(domain), '--bag-root', str(tmp_path / 'bags'),
         '--log-dir', str(tmp_path / 'logs'), '--session-name', SESSION, *extra],
        cwd=REPO, env=ros_environment(domain), stdout=log, stderr=subprocess.STDOUT,
        start_new_session=True)
    return process, tmp_path / 'bringup.out'


def processes_on_domain(domain):
    """PIDs of processes (other than this one) running with our ROS_DOMAIN_ID."""
    return [p.pid for p in running_processes() if p.domain_id == domain]


def left_running(domain, timeout_s: float = 10.0) -> list[str]:
    """What still runs with our ROS_DOMAIN_ID once nothing has left for ``timeout_s``
    (a process killed with SIGKILL takes a moment to leave /proc), as ``name (pid,
    parent)``; empty as soon as nothing does."""
    deadline = time.monotonic() + timeout_s
    while True:
        left = [p for p in running_processes() if p.domain_id == domain]
        if not left or time.monotonic() > deadline:
            return [f'{p.name} (pid {p.pid}, parent {p.parent})' for p in left]
        time.sleep(0.1)


@dataclass
class WallDemo:
    """The demo on wall time as an outside user saw it: what the observer received, what
    bringup printed, where the bag went, how long it took (wall s)."""
    domain: int
    totals: list
    breakdowns: list
    early_final: list
    late_final: list
    scenario_events: list
    text: str
    bag: Path
    wall_s: float
    left_behind: list


def run_wall_demo(tmp_path_factory):
    """The demo on wall time, watched by an outside node from start to end."""
    lease = DomainLease()
    observer = Observer(lease.domain_id, name='demo_observer')
    tmp_path = tmp_path_factory.mktemp('wall_demo')
    try:
        totals = observer.collect(Vector3Stamped, '/score/total')
        breakdowns = observer.collect(JointState, '/score/breakdown')
        early_final = observer.collect(String, '/score/final', LATCHED)
        scenario_events = observer.collect(String, '/scenario/events', EVENT_LOG)
        started = time.monotonic()
        process, out = start_bringup(lease.domain_id, tmp_path, '--linger-s', '8')
        late_final = []
        try:
            assert observer.wait_for(lambda: len(totals) > 20 and breakdowns, 120.0), \
                'no live score updates' + logs_tail(tmp_path / 'logs')
            assert observer.wait_for(lambda: early_final, 240.0), \
                'no final breakdown' + logs_tail(tmp_path / 'logs')
            late_final = observer.collect(String, '/score/final', LATCHED)   # joins late
            assert observer.wait_for(lambda: late_final, 6.0), 'a late joiner missed the final'
            assert process.wait(timeout=60) == 0, out.read_text()
        finally:
            if process.poll() is None:
                os.killpg(process.pid, signal.SIGKILL)
        return WallDemo(lease.domain_id, totals, breakdowns, early_final, late_final,
                        scenario_events, out.read_text(), tmp_path / 'bags' / SESSION,
                        time.monotonic() - started, processes_on_domain(lease.domain_id))
    finally:
        observer.close()
        lease.release()

"""Test harness: isolated DDS domains, node processes, and an outside observer node.

Every test that touches DDS takes a domain id of its own, reserved with a lock file so
that concurrent test runs on one machine never share one.
"""
from __future__ import annotations

import fcntl
import os
import sys
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from isle_academy_ros.environment import prepare_ros_environment
from isle_academy_ros.shell.processes import ManagedProcess, StopTimeouts, start_process, wait_until
from isle_academy_ros.shell.background import BackgroundNode

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / 'config'
BIN = Path(sys.prefix) / 'bin'
LOCK_DIR = Path('/tmp/isle_academy_ros_domains')

__all__ = ['REPO', 'CONFIG', 'DomainLease', 'ros_environment', 'NodeLauncher', 'Observer',
           'wait_until']


class DomainLease:
    """An exclusive ROS_DOMAIN_ID (1..101) for as long as the lease is held; never the one
    the tests themselves run with (a developer's shell often sets ROS_DOMAIN_ID: leased,
    the test run's own processes would count as the session's, and its nodes would meet
    whatever else runs there)."""

    def __init__(self) -> None:
        LOCK_DIR.mkdir(parents=True, exist_ok=True)
        start = (os.getpid() * 7919 + time.monotonic_ns()) % 101
        own = os.environ.get('ROS_DOMAIN_ID', '')
        for offset in range(101):
            domain = 1 + (start + offset) % 101
            if str(domain) == own.strip():
                continue
            handle = open(LOCK_DIR / f'{domain}.lock', 'w')  # noqa: SIM115
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                handle.close()
                continue
            self.domain_id = domain
            self._handle = handle
            return
        raise RuntimeError('no free ROS_DOMAIN_ID in 1..101')

    def release(self) -> None:
        fcntl.flock(self._handle, fcntl.LOCK_UN)
        self._handle.close()


def ros_environment(domain_id: int, **extra: str) -> dict[str, str]:
    """The environment of a node process on ``domain_id``, discovery on loopback."""
    env = dict(os.environ)
    env.pop('ROS_LOCALHOST_ONLY', None)
    env['ROS_DOMAIN_ID'] = str(domain_id)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['PYTHONUNBUFFERED'] = '1'
    env['RCUTILS_COLORIZED_OUTPUT'] = '0'
    prepare_ros_environment(env)
    env.update(extra)
    return env


class NodeLauncher:
    """Starts executables of the package as separate processes; stops all at teardown."""

    def __init__(self, domain_id: int, log_dir: Path) -> None:
        self.domain_id = domain_id
        self.log_dir = log_dir
        self.processes: list[ManagedProcess] = []

    def start(self, executable: str, *args: str, params: Sequence[str] = (),
              param_files: Sequence[str | Path] | None = None, env: dict | None = None,
              name: str | None = None) -> ManagedProcess:
        """Start ``executable`` with ``config/<executable>.yaml`` (unless ``param_files``
        is given) plus ``-p`` overrides in ``params``."""
        files = [CONFIG / f'{executable}.yaml'] if param_files is None else param_files
        ros_args: list[str] = []
        for path in files:
            ros_args += ['--params-file', str(path)]
        for assignment in params:
            ros_args += ['-p', assignment]
        argv = [str(BIN / executable), *args]
        if ros_args:
            argv += ['--ros-args', *ros_args]
        label = name or executable
        process = start_process(label, argv, env=env or ros_environment(self.domain_id),
                                log_path=self.log_dir / f'{label}.log', cwd=REPO)
        self.processes.append(process)
        return process

    def stop_all(self) -> list[tuple[str, int, str]]:
        results = []
        for process in reversed(self.processes):
            code, how = process.stop(StopTimeouts(sigint_s=8.0, sigterm_s=3.0, sigkill_s=2.0))
            results.append((process.name, code, how))
        return results


class Observer:
    """An rclpy node in its own context on the test's domain, spun in a thread: the
    "external user" of graph tests."""

    def __init__(self, domain_id: int, name: str = 'test_observer') -> None:
        self.background = BackgroundNode(name, domain_id)
        self.node = self.background.node
        self._lock = threading.Lock()

    def collect(self, msg_type, topic: str, qos=None, raw: bool = False,
                sent: bool = False) -> list:
        """Subscribe and return the list that received messages are appended to, each as
        ``(receive_monotonic_ns, message)``; with ``sent``, the time is when the publisher
        sent it (DDS source timestamp, on the monotonic clock): a sample that a stopped
        publisher left on its way arrives late but keeps its time."""
        from isle_academy_ros.shell.qos import STREAM
        received: list = []

        def on_message(msg):
            with self._lock:
                received.append((time.monotonic_ns(), msg))

        def on_sent(msg, info):
            to_monotonic = time.monotonic_ns() - time.time_ns()
            with self._lock:
                received.append((info['source_timestamp'] + to_monotonic, msg))
        self.node.create_subscription(msg_type, topic, on_sent if sent else on_message,
                                      qos or STREAM, raw=raw)
        return received

    def publisher(self, msg_type, topic: str, qos=None):
        from isle_academy_ros.shell.qos import STREAM
        return self.node.create_publisher(msg_type, topic, qos or STREAM)

    def node_names(self) -> list[str]:
        return [name for name, _ in self.node.get_node_names_and_namespaces()]

    def wait_for(self, predicate: Callable[[], bool], timeout_s: float) -> bool:
        return wait_until(predicate, timeout_s)

    def command_until(self, publisher, message, predicate: Callable[[], bool],
                      timeout_s: float = 20.0, every_s: float = 1.0) -> bool:
        """Publish a command that is safe to repeat (a start) every ``every_s`` until
        ``predicate`` holds: one published as soon as the subscription matched can be lost
        while discovery completes on the subscriber's side (as bringup does)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            publisher.publish(message)
            if wait_until(predicate, min(every_s, max(0.0, deadline - time.monotonic()))):
                return True
        return predicate()

    def close(self) -> None:
        self.background.close()


def logs_tail(log_dir, lines=15):
    """The last lines of every node's log under ``log_dir``, for a failure message."""
    parts = []
    for log in sorted(Path(log_dir).rglob('*.log')):
        tail = log.read_text(errors='replace').splitlines()[-lines:]
        parts.append(f'\n--- {log.name}\n' + '\n'.join(tail))
    return ''.join(parts)

"""Starting node processes and stopping them the way ``ros2 launch`` does, and finding
the ones running (``/proc``: which node, on which ROS domain, whose child).

Each child gets its own process group and dies with its parent (Linux
``PR_SET_PDEATHSIG``), so a killed bring-up leaves no orphans. Stopping escalates
SIGINT, then SIGTERM, then SIGKILL, each with a timeout, to the whole group.
"""
from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

__all__ = ['COMPOSED_EXECUTABLE', 'ManagedProcess', 'ProcessUsage', 'RunningProcess',
           'StopTimeouts', 'process_state', 'process_usage', 'running_processes',
           'start_process', 'wait_until']

#: The executable of several nodes in one process, ``composed GROUP --node ...``: such a
#: process is known by its group's name.
COMPOSED_EXECUTABLE = 'composed'

#: Clock ticks per second of /proc's CPU times, and the size of a memory page (bytes).
_TICKS_PER_S = os.sysconf('SC_CLK_TCK')
_PAGE_BYTES = os.sysconf('SC_PAGE_SIZE')

_PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    os.setpgid(0, 0)
    # A shell without job control starts background jobs with SIGINT ignored, and an
    # ignored signal is inherited: the child must hear the SIGINT that stops it politely.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@dataclass(frozen=True)
class StopTimeouts:
    """How long (s) to wait after each signal before escalating."""
    sigint_s: float = 8.0
    sigterm_s: float = 3.0
    sigkill_s: float = 2.0


class ManagedProcess:
    """A child process in its own group, with its output in a log file."""

    def __init__(self, name: str, popen: subprocess.Popen, log_path: Path | None):
        self.name = name
        self.popen = popen
        self.log_path = log_path

    @property
    def pid(self) -> int:
        return self.popen.pid

    def running(self) -> bool:
        return self.popen.poll() is None

    def returncode(self) -> int | None:
        return self.popen.poll()

    def _signal_group(self, sig: int) -> None:
        try:
            os.killpg(self.popen.pid, sig)
        except ProcessLookupError:
            pass

    def send_interrupt(self) -> None:
        """Ask the whole group to stop (SIGINT) without waiting."""
        if self.running():
            self._signal_group(signal.SIGINT)

    def stop(self, timeouts: StopTimeouts = StopTimeouts()) -> tuple[int, str]:
        """Stop the group, escalating; return (exit code, the signal that ended it)."""
        steps = [(signal.SIGINT, timeouts.sigint_s, 'SIGINT'),
                 (signal.SIGTERM, timeouts.sigterm_s, 'SIGTERM'),
                 (signal.SIGKILL, timeouts.sigkill_s, 'SIGKILL')]
        for sig, wait_s, label in steps:
            if not self.running():
                break
            self._signal_group(sig)
            try:
                self.popen.wait(timeout=wait_s)
                self._signal_group(signal.SIGKILL)  # leftovers in the group, if any
                return self.popen.returncode, label
            except subprocess.TimeoutExpired:
                continue
        code = self.popen.wait(timeout=timeouts.sigkill_s)
        self._signal_group(signal.SIGKILL)
        return code, 'exited'

    def log_tail(self, lines: int = 40) -> str:
        if self.log_path is None or not self.log_path.exists():
            return ''
        text = self.log_path.read_text(errors='replace').splitlines()
        return '\n'.join(text[-lines:])


def start_process(name: str, argv: Sequence[str], *, env: Mapping[str, str] | None = None,
                  log_path: Path | None = None, cwd: Path | None = None) -> ManagedProcess:
    """Start ``argv`` as a managed child; stdout and stderr go to ``log_path`` (or inherit)."""
    out = open(log_path, 'wb') if log_path is not None else None  # noqa: SIM115
    try:
        popen = subprocess.Popen(list(argv), env=dict(env) if env is not None else None,
                                 cwd=cwd, stdin=subprocess.DEVNULL, stdout=out,
                                 stderr=subprocess.STDOUT if out else None,
                                 preexec_fn=_die_with_parent)
    finally:
        if out is not None:
            out.close()
    return ManagedProcess(name, popen, log_path)


def wait_until(predicate, timeout_s: float, interval_s: float = 0.05) -> bool:
    """Poll ``predicate`` until it is true or ``timeout_s`` passes; return its last value."""
    deadline = time.monotonic() + timeout_s
    while True:
        if predicate():
            return True
        if time.monotonic() >= deadline:
            return False
        time.sleep(interval_s)


@dataclass(frozen=True)
class RunningProcess:
    """A process as ``/proc`` shows it: ``name`` is its executable's (``ik_controller``
    for ``python …/bin/ik_controller``; the group's for ``composed GROUP …``), ``domain_id`` its ``ROS_DOMAIN_ID`` (None
    without one)."""
    pid: int
    parent: int
    name: str
    domain_id: int | None


def _stat_fields(pid: int | str) -> list[str]:
    """The fields of ``/proc/<pid>/stat`` after the command name: [0] the state, [1] the
    parent, [11] and [12] user and system CPU (ticks), [21] resident pages (proc(5));
    OSError when the process is gone."""
    return Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()


def process_state(pid: int) -> str:
    """The state letter of ``pid`` (``R``, ``S``, ``T`` stopped, ``Z``…), or ``gone``."""
    try:
        return _stat_fields(pid)[0]
    except OSError:
        return 'gone'


@dataclass(frozen=True)
class ProcessUsage:
    """What a process has used so far: CPU seconds (user + system, all its threads) and
    its resident memory now (bytes)."""
    cpu_s: float
    rss_bytes: int


def process_usage(pid: int) -> ProcessUsage | None:
    """``pid``'s CPU time and resident memory, from ``/proc``; None when it is gone."""
    try:
        fields = _stat_fields(pid)
    except OSError:
        return None
    return ProcessUsage((int(fields[11]) + int(fields[12])) / _TICKS_PER_S,
                        int(fields[21]) * _PAGE_BYTES)


def running_processes() -> Iterator[RunningProcess]:
    """Every process this user may read, but this one."""
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            parent = int(_stat_fields(entry.name)[1])
            argv = [a for a in (entry / 'cmdline').read_bytes().split(b'\0') if a]
            environ = (entry / 'environ').read_bytes().split(b'\0')
        except (OSError, ValueError, IndexError):
            continue
        if not argv:
            continue
        names = [Path(a.decode(errors='replace')).name for a in argv[:3]]
        if len(names) > 1 and 'python' in names[0]:
            names = names[1:]
        name = names[1] if names[0] == COMPOSED_EXECUTABLE and len(names) > 1 else names[0]
        domain = next((v[len(b'ROS_DOMAIN_ID='):] for v in environ
                       if v.startswith(b'ROS_DOMAIN_ID=')), None)
        yield RunningProcess(int(entry.name), parent, name,
                             int(domain) if domain and domain.isdigit() else None)

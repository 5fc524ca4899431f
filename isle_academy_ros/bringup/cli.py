"""bringup: start the whole graph as separate processes, run one session, shut down.

Works like ``ros2 launch``: every node is its own process with its YAML parameters
(with ``--compose``, the light nodes share a process per group of :data:`~.graph.COMPOSED`);
progress (repetitions, the final score) is printed, and with ``--summary-json`` the final
breakdown is also written as received on ``/score/final``; on Ctrl-C or when the session has
ended and been recorded, the nodes are stopped in reverse start order with SIGINT, then
SIGTERM, then SIGKILL, each after a timeout. Children die with bringup even if it is
killed, so nothing is left running.
"""
from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
import time
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from urllib.parse import parse_qs, urlsplit

from std_msgs.msg import String

from isle_academy_ros.files import write_atomically
from isle_academy_ros.analytics.breakdown import format_breakdown
from isle_academy_ros.analytics.score_keeper import INSTRUMENTS, MASTER_TOPICS, PEDAL_TOPICS, \
    SCORED_STREAMS
from isle_academy_ros.config import ConfigError, share_path
from isle_academy_ros.environment import prepare_ros_environment
from isle_academy_ros.interfaces.breakdown import FinalBreakdown
from isle_academy_ros.interfaces.codec import CorridorError, decode, from_text, to_text
from isle_academy_ros.interfaces.events import RunState, ScenarioEvent, ScenarioEventType
from isle_academy_ros.bringup.graph import BY_EXECUTABLE, COMPOSED, CONSOLE_NODE, \
    CONSOLE_REPLACES, GRAPH, INPUT_NODES, TRACKED_FEET_NODES, node_names, resolve_executable
from isle_academy_ros.shell.processes import COMPOSED_EXECUTABLE, ManagedProcess, StopTimeouts, \
    start_process
from isle_academy_ros.shell.background import BackgroundNode
from isle_academy_ros.shell.exit_codes import EXIT_CONFIG, EXIT_FAILURE, EXIT_INTERRUPTED, \
    EXIT_OK, EXIT_SESSION_TIMEOUT
from isle_academy_ros.shell.messages import json_object
from isle_academy_ros.shell.qos import EVENTS, EVENT_LOG, LATCHED

__all__ = ['main', 'parse_args', 'Bringup']

DEFAULT_SCENARIO = 'wrist_articulation_1'
#: The nodes that read the pedal layout (``layout_file``: '' = the package's pedals.yaml).
LAYOUT_USERS = ('trainee', 'pedal_detector')
#: A restartable node that dies is started again at most this often per session.
MAX_RESTARTS = 3
#: How long bringup waits for the aborted run's final when a node died (s, wall time).
ABORT_WAIT_S = 10.0
#: A start that ``/scenario/status`` does not show taken yet is sent again this often (s,
#: wall time). A command published as soon as the publisher has matched the scenario
#: manager's subscription can still be lost: the manager's side of that discovery may not
#: be complete, and a volatile reader does not ask for what was sent before it matched
#: (once, a whole CI session waited for a start that never arrived). A second start of
#: the scenario already running is ignored by the manager, so sending it again is safe.
START_RESEND_S = 1.0


@dataclass(frozen=True)
class StageWaits:
    """How long (s, wall time) bringup waits for each stage of a session's start and
    end before it gives up and says which one it was."""
    nodes_s: float = 60.0                 # every node in the graph
    recorder_sees_scenario_s: float = 30.0
    scenario_manager_s: float = 30.0      # subscribed to /scenario/command
    scored_streams_s: float = 30.0        # the recorder and the analytics hear them
    run_started_s: float = 30.0           # /scenario/status shows the start taken
    console_s: float = 30.0               # the bridge wrote the console's URL
    final_recorded_s: float = 15.0        # the recorder has /score/final


STAGE_WAITS = StageWaits()



def _parameter_override(text: str) -> str:
    """``NAME:=VALUE`` as ``--ros-args -p`` takes it, unchanged; anything else is a usage
    error."""
    name, sep, _ = text.partition(':=')
    if not sep or not name or any(c.isspace() for c in name):
        raise argparse.ArgumentTypeError(f'expected NAME:=VALUE, got {text!r}')
    return text


def parse_args(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog='bringup', description='Run one training session through the whole node graph.')
    parser.add_argument('--scenario', default=DEFAULT_SCENARIO,
                        help=f'scenario name under config/scenarios (default {DEFAULT_SCENARIO})')
    parser.add_argument('--without', default='', metavar='NODE[,NODE...]',
                        help='nodes not to start, so external publishers can replace them '
                             f'(typically {",".join(INPUT_NODES)})')
    parser.add_argument('--no-record', action='store_true', help='do not start the recorder')
    parser.add_argument('--domain-id', type=int, default=None, help='ROS_DOMAIN_ID (0-101)')
    parser.add_argument('--bag-root', default='bags', help='where recordings go (default bags/)')
    parser.add_argument('--session-name', default='', help='bag folder name (default: dated)')
    parser.add_argument('--timeout-s', type=float, default=600.0,
                        help="give up if the session has not ended after this long on the "
                             "session's own clock (simulated seconds with --sim-time); the "
                             "scenario's time limit normally ends it first")
    parser.add_argument('--wall-timeout-s', type=float, default=None,
                        help='last guard in wall seconds, for a graph that stalls (default: '
                             '--timeout-s on wall time; 20 × --timeout-s with --sim-time)')
    parser.add_argument('--time-limit-s', type=float, default=None,
                        help="override the scenario's time limit (s on the session's clock): "
                             'the run then ends as "failed: time limit exceeded"')
    parser.add_argument('--log-dir', default='log/bringup', help='node logs (default log/bringup)')
    parser.add_argument('--config-dir', type=Path, default=None, metavar='DIR',
                        help="the nodes' parameter files, scenarios/ and pedals.yaml (default: "
                             "the package's config/); cohort and headless runs take the same")
    parser.add_argument('--linger-s', type=float, default=2.0,
                        help='keep the graph up this long after the session, so dashboards '
                             'that join late still get the final breakdown (default 2)')
    parser.add_argument('--sim-time', nargs='?', type=float, const=0.0, default=None,
                        metavar='FACTOR',
                        help='run on simulated time: arm_sim publishes /clock, every node '
                             'uses it; FACTOR paces the physics at FACTOR × wall time '
                             '(default: as fast as possible)')
    parser.add_argument('--trainee-param', type=_parameter_override, action='append',
                        default=[], metavar='NAME:=VALUE',
                        help='a parameter for the trainee node, passed on as `-p NAME:=VALUE` '
                             'after its parameter files (so it wins); repeatable, e.g. '
                             '--trainee-param skill.level:=0.2')
    parser.add_argument('--summary-json', type=Path, default=None, metavar='PATH',
                        help='write the final breakdown to PATH exactly as received on '
                             '/score/final (JSON), also with --no-record')
    parser.add_argument('--sim-state-rate', type=float, default=None, metavar='HZ',
                        help="with --sim-time: arm_sim's state topics at HZ of simulated time "
                             "instead of its publish_rate_hz (100). Every state message "
                             'costs each of its subscribers, so on a small machine the batch '
                             'rate decides how fast the graph outruns wall time')
    parser.add_argument('--trainee', default='', metavar='ID',
                        help='the trainee id recorded with the session; the finished session '
                             'is then registered in the portal store (see --store)')
    parser.add_argument('--store', default=None, metavar='URL',
                        help='with --trainee: database URL of the portal store (default '
                             '$ISLE_PORTAL_DB or sqlite:///data/portal.db)')
    parser.add_argument('--console', action='store_true',
                        help='a person trains at the web console: start the bridge instead '
                             'of the emulated trainee and its feet (implies --without '
                             f'{",".join(CONSOLE_REPLACES)}), print its URL and wait for the '
                             'person to start an exercise from the menu')
    parser.add_argument('--tracked-feet', action='store_true',
                        help='with --console: the pedals come from VR foot trackers on '
                             '/vr/trackers/<id>/pose (feet_trackers and pedal_detector run; '
                             'the page sends no pedals, its tablet moves the pedal block and '
                             'recalibrates the floor)')
    parser.add_argument('--watch', action='store_true',
                        help='also start the bridge, so a browser can watch the session live')
    parser.add_argument('--compose', action='store_true',
                        help='run the light, callback-driven nodes several to a process '
                             f"({'; '.join(f'{g}: ' + ', '.join(m) for g, m in COMPOSED.items())}"
                             '): less memory; a group is restarted only if all its nodes are '
                             'restartable')
    parser.add_argument('--console-port', type=int, default=8780, metavar='PORT',
                        help='the web console port on 127.0.0.1 (default 8780; 0: any free one)')
    parser.add_argument('--console-https', action='store_true',
                        help='serve the console over HTTPS/WSS with a self-signed certificate '
                             'made on first use, on every interface (a headset on the LAN)')
    args = parser.parse_args(argv)
    if args.tracked_feet and not args.console:
        parser.error('--tracked-feet goes with --console')
    if args.console:
        replaced = [n for n in CONSOLE_REPLACES
                    if not (args.tracked_feet and n in TRACKED_FEET_NODES)]
        args.without = ','.join(n for n in [args.without, *replaced] if n)
    if args.trainee:
        from isle_academy_ros.store.accounts import valid_username
        if not valid_username(args.trainee):
            parser.error('--trainee: 1-64 letters, digits, _ . - (starting with a letter or '
                         'digit)')
        if args.no_record:
            parser.error('--trainee: a session is registered from its bag; drop --no-record')
    if args.sim_state_rate is not None and not args.sim_state_rate > 0:
        parser.error('--sim-state-rate must be > 0')
    for name in ('timeout_s', 'wall_timeout_s', 'time_limit_s'):
        value = getattr(args, name)
        if value is not None and not value > 0:
            parser.error(f"--{name.replace('_', '-')} must be > 0")
    if args.wall_timeout_s is None:
        args.wall_timeout_s = args.timeout_s * (20.0 if args.sim_time is not None else 1.0)
    args.without = [n for n in args.without.split(',') if n]
    unknown = sorted(set(args.without) - set(node_names()))
    if unknown:
        parser.error(f'--without: unknown node(s) {unknown}; known: {node_names()}')
    if args.trainee_param and 'trainee' in args.without:
        parser.error('--trainee-param: the trainee is not started (--without trainee)')
    if args.domain_id is not None and not 0 <= args.domain_id <= 101:
        parser.error('--domain-id must be in 0..101')
    return args


def unheard_streams(expected: list[str], heard_by: dict[str, dict]) -> list[str]:
    """``topic (listener)`` for each topic of ``expected`` that a listener of ``heard_by``
    (its name → the message count per topic from its status) has not heard yet: a
    session starts once this is empty, so that no listener misses the run's first samples
    (the recorder's bag and the live score then hold the same ones)."""
    return [f'{topic} ({name})' for topic in expected
            for name, heard in heard_by.items() if not heard.get(topic, 0)]


def flowing_streams(nodes: set[str]) -> set[str]:
    """The scored streams that flow before anybody moves, given the graph's ``nodes``:
    the arms' states from arm_sim, the pedals from pedal_detector (it publishes all of
    them at its rate) and the masters from master_input while the emulated trainee drives
    them. A person's masters and pedals (the console, a device) publish nothing until
    touched, so a session cannot wait for them."""
    flowing = set()
    if 'arm_sim' in nodes:
        flowing |= {f'/{arm}/measured_js' for arm in INSTRUMENTS}
    if 'pedal_detector' in nodes:
        flowing |= set(PEDAL_TOPICS)
    if {'master_input', 'trainee'} <= nodes:
        flowing |= set(MASTER_TOPICS)
    return flowing


class SessionMonitor:
    """The bring-up's own node: watches scenario events, the final score and the
    recorder, and sends the start command."""

    def __init__(self, sim_time: bool = False) -> None:
        # On simulated time its clock is /clock: an event it sends for a dead scenario
        # manager is stamped on the session's clock.
        self.background = BackgroundNode('bringup', sim_time=sim_time)
        self.node = self.background.node
        self.final: dict | None = None
        self.final_text: str | None = None   # the /score/final message as received
        self.status: dict = {}
        self.recorder_topics: dict = {}
        self.analytics_topics: dict = {}
        self._lock = threading.Lock()
        self.command_pub = self.node.create_publisher(String, '/scenario/command', EVENTS)
        self.events_pub = self.node.create_publisher(String, '/scenario/events', EVENT_LOG)
        self.node.create_subscription(String, '/scenario/events', self._on_event, EVENT_LOG)
        self.node.create_subscription(String, '/scenario/status', self._on_status, LATCHED)
        self.node.create_subscription(String, '/score/final', self._on_final, LATCHED)
        self.node.create_subscription(String, '/recorder/status', self._on_recorder, LATCHED)
        self.node.create_subscription(String, '/analytics/status', self._on_analytics, LATCHED)

    def _say(self, text: str) -> None:
        print(f'[bringup] {text}', flush=True)

    def _on_event(self, msg) -> None:
        try:
            event = from_text(ScenarioEvent, msg.data)
        except CorridorError as err:
            self._say(f'a malformed /scenario/events message: {err}')
            return
        if event.type == ScenarioEventType.REPETITION_COMPLETED:
            self._say(f'repetition {event.repetition}/{event.repetitions} completed '
                      f'at {event.elapsed_s:.1f} s')
        elif event.type == ScenarioEventType.STARTED or event.type.ends_run:
            self._say(f'scenario {event.scenario}: {event.type}'
                      + (f' ({event.reason})' if event.reason else ''))

    def _json_object(self, topic: str, msg) -> dict | None:
        """``msg.data`` as a JSON object, or None with a warning (at most one a second)."""
        try:
            return json_object(msg.data)
        except ValueError as err:
            self.node.get_logger().warn(f'{topic} ignored: {err}', throttle_duration_sec=1.0)
            return None

    def _on_status(self, msg) -> None:
        status = self._json_object('/scenario/status', msg)
        if status is not None:
            with self._lock:
                self.status = status

    def _on_final(self, msg) -> None:
        final = self._json_object('/score/final', msg)
        if final is None or 'state' not in final:
            return
        with self._lock:
            # The text first: the main thread polls ``final`` without the lock.
            self.final_text = msg.data
            self.final = final

    def _on_recorder(self, msg) -> None:
        topics = self._status_topics('/recorder/status', msg)
        if topics is not None:
            with self._lock:
                self.recorder_topics = topics

    def _on_analytics(self, msg) -> None:
        topics = self._status_topics('/analytics/status', msg)
        if topics is not None:
            with self._lock:
                self.analytics_topics = topics

    def _status_topics(self, topic: str, msg) -> dict | None:
        status = self._json_object(topic, msg)
        topics = status.get('topics') if status is not None else None
        return topics if isinstance(topics, dict) else None

    def unheard_streams(self, listeners: dict[str, bool], flowing: set[str]) -> list[str]:
        """:func:`unheard_streams` for the running listeners among ``listeners``
        (``recorder``, ``analytics``: True when it runs) of the scored streams that flow:
        those in ``flowing`` (:func:`flowing_streams`), and each stream one listener has
        heard (a person's masters and pedals, once touched)."""
        with self._lock:
            heard = {'recorder': self.recorder_topics, 'analytics': self.analytics_topics}
        running = {name: heard[name] for name, runs in listeners.items() if runs}
        expected = [t for t in SCORED_STREAMS
                    if t in flowing or any(counts.get(t, 0) for counts in running.values())]
        return unheard_streams(expected, running)

    def graph_nodes(self) -> set[str]:
        return {name for name, _ in self.node.get_node_names_and_namespaces()}

    def session_overrun(self, limit_s: float):
        """A check for :meth:`Bringup.wait`: a reason once the running session is older
        than ``limit_s`` on its own clock (``elapsed_s`` of ``/scenario/status``, simulated
        seconds on simulated time), else None."""
        def expired() -> str | None:
            with self._lock:
                elapsed = self.status.get('elapsed_s', 0.0)
            if elapsed > limit_s:
                return f'the session ran {elapsed:.1f} s on its clock (--timeout-s {limit_s:g})'
            return None
        return expired

    def send_start(self, scenario: str) -> None:
        self.command_pub.publish(String(data=f'start {scenario}'))

    def run_begun(self, scenario: str) -> bool:
        """Whether the scenario manager's latest status shows a run of ``scenario`` taken
        (any state but waiting: running, resetting, or already over)."""
        with self._lock:
            status = dict(self.status)
        return status.get('scenario') == scenario and \
            status.get('state') not in (None, RunState.WAITING)

    def send_abort(self, reason: str) -> None:
        self.command_pub.publish(String(data=f'abort {reason}'))

    def send_aborted_event(self, reason: str) -> bool:
        """For a scenario manager that died mid-run: the ``aborted`` event it would have
        sent, from its last status, stamped now on the session's clock, so that the
        analytics end the run aborted. False when no run was going on."""
        with self._lock:
            status = dict(self.status)
        if status.get('state') not in ('running', 'resetting'):
            return False
        try:
            event = ScenarioEvent(
                ScenarioEventType.ABORTED, str(status['scenario']), int(status['repetition']),
                int(status['repetitions']), int(status['step']),
                self.node.get_clock().now().nanoseconds, float(status['elapsed_s']),
                reason=reason)
        except (KeyError, TypeError, ValueError):
            return False
        self.events_pub.publish(String(data=to_text(event)))
        return True

    def close(self) -> None:
        self.background.close()


class Bringup:
    def __init__(self, args: argparse.Namespace) -> None:
        self.args = args
        stamp = datetime.now().strftime('%Y%m%d_%H%M%S')
        self.session = args.session_name or f'session_{stamp}_{args.scenario}'
        self.log_dir = Path(args.log_dir) / self.session
        self.processes: list[ManagedProcess] = []
        #: The nodes each process runs, by the process's name (a node's own, or a group's).
        self.members: dict[str, tuple[str, ...]] = {}
        self.restarts: dict[str, int] = {}
        self.monitor: SessionMonitor | None = None
        self.env: dict = {}
        self.config_dir = Path(args.config_dir) if args.config_dir else share_path('config')
        self.stopping = threading.Event()

    def say(self, text: str) -> None:
        print(f'[bringup] {text}', flush=True)

    def node_argv(self, node) -> list[str]:
        argv = [resolve_executable(node.executable), '--ros-args']
        for name in node.param_files:
            path = self.config_dir / name
            if not path.is_file():
                raise ConfigError(f'{path}: parameter file of {node.executable} is missing')
            argv += ['--params-file', str(path)]
        if self.args.config_dir is not None:   # the files beside them come from there too
            if node.executable == 'scenario_manager':
                argv += ['-p', f"scenario_dir:={self.config_dir / 'scenarios'}"]
            if node.executable in LAYOUT_USERS:
                argv += ['-p', f"layout_file:={self.config_dir / 'pedals.yaml'}"]
        if node.executable == 'scenario_manager':
            argv += ['-p', f'scenario:={self.args.scenario}']
        if node.executable == 'scenario_manager':
            argv += ['-p', 'autostart:=false']
            if self.args.time_limit_s is not None:
                argv += ['-p', f'time_limit_s:={float(self.args.time_limit_s)}']
        if node.executable == 'recorder':
            argv += ['-p', f'bag_root:={self.args.bag_root}', '-p',
                     f'session_name:={self.session}', '-p',
                     f'session.scenario:={self.args.scenario}']
            if self.args.trainee:   # quoted: an id of digits stays a string
                argv += ['-p', f"session.trainee_id:='{self.args.trainee}'"]
        # The recorder keeps wall time: its bag times are DDS receive times either way.
        if self.args.sim_time is not None and node.executable != 'recorder':
            argv += ['-p', 'use_sim_time:=true']
            if node.executable == 'arm_sim':
                argv += ['-p', 'publish_clock:=true', '-p',
                         f'real_time_factor:={float(self.args.sim_time)}']
                if self.args.sim_state_rate is not None:
                    argv += ['-p', f'publish_rate_hz:={float(self.args.sim_state_rate)}']
        if node.executable == 'analytics' and not self.args.no_record:
            summary = Path(self.args.bag_root) / self.session / 'score.json'
            argv += ['-p', f'summary_path:={summary}']
        if node.executable == 'trainee':
            for override in self.args.trainee_param:
                argv += ['-p', override]
        if node.executable == CONSOLE_NODE.executable:
            argv += ['-p', f'port:={self.args.console_port}', '-p',
                     f'url_file:={self.console_url_file}']
            if self.args.console_https:
                argv += ['-p', 'https:=true', '-p', 'host:=0.0.0.0']
            if self.args.tracked_feet:
                argv += ['-p', 'pedals_from:=feet']
        return argv

    @property
    def console_url_file(self) -> Path:
        return self.log_dir / 'console_url.txt'

    def with_console(self) -> bool:
        return self.args.console or self.args.watch

    def process_argv(self, name: str, restart: bool = False) -> list[str]:
        """The command line of process ``name`` (see :attr:`members`), with each node's
        restart arguments when ``restart``."""
        def argv(member: str) -> list[str]:
            node = BY_EXECUTABLE[member]
            return self.node_argv(node) + (self.restart_arguments(node) if restart else [])
        members = self.members[name]
        if members == (name,):
            return argv(name)
        composed = [resolve_executable(COMPOSED_EXECUTABLE), name]
        for member in members:
            composed += ['--node', member, *argv(member)[1:]]
        return composed

    def plan(self) -> dict[str, tuple[str, ...]]:
        """The processes to start, in start order, each with its nodes: one a node, or
        with ``--compose`` one per group of :data:`COMPOSED` (where it starts its first
        node; a group left with one node is that node's own process)."""
        nodes = GRAPH + ((CONSOLE_NODE,) if self.with_console() else ())
        starting = [n.executable for n in nodes if n.executable not in self.args.without
                    and not (n.executable == 'recorder' and self.args.no_record)]
        groups = COMPOSED if self.args.compose else {}
        plan: dict[str, tuple[str, ...]] = {}
        for name in starting:
            group = next((g for g, members in groups.items() if name in members), None)
            members = tuple(m for m in groups.get(group, ()) if m in starting)
            if len(members) < 2:
                plan[name] = (name,)
            elif group not in plan:
                plan[group] = members
        return plan

    def start_all(self, env: dict) -> None:
        self.env = env
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.console_url_file.unlink(missing_ok=True)
        self.members = self.plan()
        for name, members in self.members.items():
            process = start_process(name, self.process_argv(name), env=env,
                                    log_path=self.log_dir / f'{name}.log')
            self.processes.append(process)
            nodes = '' if members == (name,) else f": {', '.join(members)}"
            self.say(f'started {name} (pid {process.pid}{nodes})')

    def nodes_of(self, processes) -> set[str]:
        """The nodes that ``processes`` run."""
        return {m for p in processes for m in self.members.get(p.name, (p.name,))}

    def dead_processes(self) -> list[ManagedProcess]:
        return [p for p in self.processes if not p.running()]

    def revive(self, dead: list[ManagedProcess]) -> list[ManagedProcess]:
        """Start the restartable nodes among ``dead`` again (each at most
        ``MAX_RESTARTS`` times a session, never after a configuration error): the session
        goes on. The others stay dead."""
        still = []
        for process in dead:
            members = [BY_EXECUTABLE.get(m) for m in self.members.get(process.name, (process.name,))]
            count = self.restarts.get(process.name, 0)
            # a node that refused its configuration (exit 2) would only refuse it again
            if not all(node is not None and node.restartable for node in members) or \
                    self.stopping.is_set() or count >= MAX_RESTARTS or \
                    process.returncode() == EXIT_CONFIG:
                still.append(process)
                continue
            self.restarts[process.name] = count + 1
            how = ('into the next file of bag ' + self.session if process.name == 'recorder'
                   else 'as before')
            self.say(f'{process.name} exited early (code {process.returncode()}); restarting '
                     f'it {how} (restart {count + 1} of {MAX_RESTARTS}); the session goes on. '
                     f'Last lines of {process.log_path}:\n{process.log_tail()}')
            replacement = start_process(
                process.name, self.process_argv(process.name, restart=True),
                env=self.env, log_path=self.log_dir / f'{process.name}_restart_{count + 1}.log')
            self.processes[self.processes.index(process)] = replacement
        return still

    def restart_arguments(self, node) -> list[str]:
        """What a restarted node is told besides its usual arguments: the recorder resumes
        its bag; the bridge keeps its port and access token (the page reconnects)."""
        if node.executable == 'recorder':
            return ['-p', 'resume:=true']
        if node.executable == CONSOLE_NODE.executable and self.console_url_file.is_file():
            url = urlsplit(self.console_url_file.read_text(encoding='utf-8').strip())
            token = parse_qs(url.query).get('token', [''])[0]
            return ['-p', f'port:={url.port}', '-p', f'token:={token}']
        return []

    def stop_all(self) -> None:
        for process in reversed(self.processes):
            code, how = process.stop(StopTimeouts())
            self.say(f'stopped {process.name} ({how}, exit {code})')

    def wait(self, predicate, timeout_s: float, what: str, expired=None, unmet=None) -> bool:
        """Poll ``predicate`` until it holds (True); False when a node died, after
        ``timeout_s`` wall seconds (saying what ``unmet()`` lists, if given), once
        ``expired()`` returns a reason, or on Ctrl-C."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and not self.stopping.is_set():
            if predicate():
                return True
            reason = expired() if expired is not None else None
            if reason:
                self.say(f'gave up waiting for {what}: {reason}')
                return False
            dead = self.revive(self.dead_processes())
            if dead:
                for process in dead:
                    self.say(f'{process.name} exited early (code {process.returncode()}); '
                             f'last lines of {process.log_path}:\n{process.log_tail()}')
                self.abort_for(dead)
                return False
            time.sleep(0.05)
        if not self.stopping.is_set():
            missing = f": {', '.join(unmet())}" if unmet is not None else ''
            self.say(f'timed out after {timeout_s:g} s waiting for {what}{missing}')
        return False

    def start_run(self, monitor, scenario: str) -> bool:
        """Send the start of ``scenario`` and wait until ``monitor.run_begun`` shows it
        taken, sending it again every ``START_RESEND_S`` until then; False (said) when
        it is not taken within ``STAGE_WAITS.run_started_s`` or a node died."""
        monitor.send_start(scenario)
        self.say(f'sent start {scenario}')
        last_sent = [time.monotonic()]

        def taken() -> bool:
            if monitor.run_begun(scenario):
                return True
            if time.monotonic() - last_sent[0] >= START_RESEND_S:
                monitor.send_start(scenario)
                last_sent[0] = time.monotonic()
                self.say(f'the start of {scenario} is not shown taken yet; sent it again')
            return False
        return self.wait(taken, STAGE_WAITS.run_started_s,
                         f'the scenario manager to start {scenario}')

    def abort_for(self, dead: list[ManagedProcess]) -> None:
        """A node died: have the scenario manager abort the run, so that the analytics
        publish a final marked ``aborted`` with the reason (kept by the recorder) rather
        than no final or a partial run scored as a pass; then the session is stopped."""
        monitor = self.monitor
        alive = self.nodes_of(p for p in self.processes if p.running())
        if monitor is None or monitor.final is not None or 'analytics' not in alive:
            return
        names = ', '.join(f'{p.name} (exit {p.returncode()})' for p in dead)
        if 'scenario_manager' in alive:
            monitor.send_abort(f'{names} died')
        elif not monitor.send_aborted_event(f'{names} died'):
            return
        self.say(f'aborting the run: {names} died')
        deadline = time.monotonic() + ABORT_WAIT_S
        while monitor.final is None and time.monotonic() < deadline:
            time.sleep(0.05)
        if monitor.final is None:
            self.say('no final breakdown after the abort')
            return
        print(format_breakdown(decode(FinalBreakdown, monitor.final)), flush=True)
        if 'recorder' in alive:
            while monitor.recorder_topics.get('/score/final', 0) == 0 and \
                    time.monotonic() < deadline + ABORT_WAIT_S:
                time.sleep(0.05)

    def run(self) -> int:
        """Run the session; the exit code: 0 when it ended and was recorded, 130 after
        Ctrl-C or SIGTERM, 2 on a configuration error, 3 (``EXIT_SESSION_TIMEOUT``) when
        it did not end within ``--timeout-s``, 1 otherwise."""
        code = self._run_session()
        if self.stopping.is_set():
            return EXIT_INTERRUPTED
        if code == EXIT_OK and self.args.trainee:
            code = self.register_session()
        return code

    def register_session(self) -> int:
        """The finished bag into the portal store for ``--trainee`` (0, or 1 if it was
        refused)."""
        from isle_academy_ros.store.register import register_bag
        stored, line = register_bag(Path(self.args.bag_root) / self.session, self.args.trainee,
                                    self.args.store)
        self.say(line)
        return EXIT_OK if stored else EXIT_FAILURE

    def _run_session(self) -> int:
        env = prepare_ros_environment(dict(os.environ))
        if self.args.domain_id is not None:
            env['ROS_DOMAIN_ID'] = str(self.args.domain_id)
            os.environ['ROS_DOMAIN_ID'] = str(self.args.domain_id)
        prepare_ros_environment()
        self.say(f"session {self.session}: scenario {self.args.scenario}, domain "
                 f"{env.get('ROS_DOMAIN_ID', '0')}, logs in {self.log_dir}")
        monitor = self.monitor = SessionMonitor(sim_time=self.args.sim_time is not None)
        code = EXIT_FAILURE
        try:
            self.start_all(env)
            wanted = self.nodes_of(self.processes)
            if not self.wait(lambda: wanted <= monitor.graph_nodes(), STAGE_WAITS.nodes_s,
                             'all nodes'):
                return EXIT_FAILURE
            self.say('all nodes are up')
            recording = 'recorder' in wanted
            if recording and not self.wait(lambda: '/scenario/status' in monitor.recorder_topics,
                                           STAGE_WAITS.recorder_sees_scenario_s,
                                           'the recorder to see the scenario'):
                return EXIT_FAILURE
            if not self.wait(lambda: monitor.command_pub.get_subscription_count() > 0,
                             STAGE_WAITS.scenario_manager_s, 'the scenario manager'):
                return EXIT_FAILURE
            listeners = {'recorder': recording, 'analytics': 'analytics' in wanted}
            flowing = flowing_streams(wanted)
            if not self.wait(lambda: not monitor.unheard_streams(listeners, flowing),
                             STAGE_WAITS.scored_streams_s,
                             'the recorder and the analytics to hear the scored streams',
                             unmet=lambda: monitor.unheard_streams(listeners, flowing)):
                return EXIT_FAILURE
            if self.with_console():
                if not self.wait(self.console_url_file.is_file, STAGE_WAITS.console_s,
                                 'the web console'):
                    return EXIT_FAILURE
                url = self.console_url_file.read_text(encoding='utf-8').strip()
                self.say(f'web console: {url}')
            if self.args.console:
                self.say('choose an exercise in the console menu (Ctrl-C to stop)')
            elif not self.start_run(monitor, self.args.scenario):
                return EXIT_FAILURE
            if not self.wait(lambda: monitor.final is not None, self.args.wall_timeout_s,
                             'the end of the session', expired=monitor.session_overrun(
                                 self.args.timeout_s)):
                # wait() gave up with every node alive: the session itself ran too long.
                return EXIT_FAILURE if self.dead_processes() else EXIT_SESSION_TIMEOUT
            if self.args.summary_json is not None:
                self.args.summary_json.parent.mkdir(parents=True, exist_ok=True)
                write_atomically(self.args.summary_json, monitor.final_text)
                self.say(f'final breakdown written to {self.args.summary_json}')
            print(format_breakdown(decode(FinalBreakdown, monitor.final)), flush=True)
            if recording:
                if self.wait(lambda: monitor.recorder_topics.get('/score/final', 0) > 0,
                             STAGE_WAITS.final_recorded_s,
                             'the recorder to store the final score'):
                    self.say(f'recorded to {Path(self.args.bag_root) / self.session}')
                else:
                    return EXIT_FAILURE
            if self.args.linger_s > 0:
                self.say(f'session over; the graph stays up {self.args.linger_s:g} s more')
                self.stopping.wait(self.args.linger_s)
            code = EXIT_OK
        except ConfigError as err:
            print(f'error: {err}', file=sys.stderr)
            code = EXIT_CONFIG
        except OSError as err:   # e.g. --summary-json or a log cannot be written
            print(f'error: {err}', file=sys.stderr)
            code = EXIT_FAILURE
        finally:
            self.stop_all()
            monitor.close()
        return code


def main(argv: list[str] | None = None) -> None:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    bringup = Bringup(args)

    def on_signal(signum, _frame):
        bringup.say(f'received {signal.Signals(signum).name}, shutting down')
        bringup.stopping.set()
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    sys.exit(bringup.run())


if __name__ == '__main__':
    main()

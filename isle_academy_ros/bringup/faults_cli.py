"""The ``faults`` command: the faults of docs/safety.md, injected into a running session
(for a demo, or a test): kill a node (SIGKILL), stall it (SIGSTOP, SIGCONT after S
seconds), or drop its input for S seconds (the nodes that feed it stopped as long).

    faults --domain-id 0 kill:recorder             # bringup starts it again
    faults --domain-id 0 stall:ik_controller:2 drop:pedal_detector:1 --pause-s 1

The nodes are found by their executable among the processes on the ROS domain (the
session bringup started there); with ``bringup --compose`` a group (``kill:inputs``) by
its name. Actions run in order, ``--pause-s`` apart. Exit 0 when
every action was carried out, 2 for a bad action or a node not found.
"""
from __future__ import annotations

import argparse
import os
import signal
import sys
import time
from dataclasses import dataclass

from isle_academy_ros.bringup.graph import COMPOSED, CONSOLE_NODE, GRAPH
from isle_academy_ros.shell.exit_codes import EXIT_CONFIG
from isle_academy_ros.shell.processes import process_state, running_processes

__all__ = ['Action', 'UPSTREAM', 'parse_action', 'node_pids', 'main']

#: Whose messages a node's input is, for ``drop``: stopping these drops it.
UPSTREAM = {'master_input': ('trainee',), 'feet_trackers': ('trainee',),
            'pedal_detector': ('feet_trackers',), 'ik_controller': ('master_input',)}
#: What can be named: a node, or with ``bringup --compose`` a group's process.
NODES = tuple(node.executable for node in GRAPH) + (CONSOLE_NODE.executable, *COMPOSED)


@dataclass(frozen=True)
class Action:
    kind: str           # kill, stall or drop
    node: str
    seconds: float = 0.0


def parse_action(text: str) -> Action:
    """``kill:NODE``, ``stall:NODE:S`` or ``drop:NODE:S`` (ValueError saying why not)."""
    parts = text.split(':')
    kind, node = parts[0], parts[1] if len(parts) > 1 else ''
    if kind not in ('kill', 'stall', 'drop') or len(parts) != (2 if kind == 'kill' else 3):
        raise ValueError(f'{text!r}: an action is kill:NODE, stall:NODE:S or drop:NODE:S')
    if node not in NODES:
        raise ValueError(f'{text!r}: no node {node!r} (the graph: {", ".join(NODES)})')
    if kind == 'drop' and node not in UPSTREAM:
        raise ValueError(f'{text!r}: drop is for {", ".join(UPSTREAM)} (their input comes '
                         'from one node of the graph)')
    seconds = 0.0
    if kind != 'kill':
        try:
            seconds = float(parts[2])
        except ValueError:
            seconds = -1.0
        if not 0 < seconds <= 60:
            raise ValueError(f'{text!r}: S must be a number of seconds in (0, 60]')
    return Action(kind, node, seconds)


def node_pids(domain_id: int, executable: str) -> list[int]:
    """The processes on ``domain_id`` (their ROS_DOMAIN_ID) running ``executable``."""
    return [p.pid for p in running_processes()
            if p.domain_id == domain_id and p.name == executable]


def _signal_all(pids: list[int], sig: int) -> None:
    for pid in pids:
        try:
            os.kill(pid, sig)
        except ProcessLookupError:
            pass


def _stopped(pids: list[int], timeout_s: float = 1.0) -> list[str]:
    """Wait until every one of ``pids`` shows as stopped; each pid with its state."""
    deadline = time.monotonic() + timeout_s
    while True:
        states = {pid: process_state(pid) for pid in pids}
        if all(s in ('T', 'gone') for s in states.values()) or time.monotonic() > deadline:
            return [f'{pid} {s}' for pid, s in states.items()]
        time.sleep(0.01)


def run(action: Action, domain_id: int) -> str:
    """Carry out ``action``; what was done. LookupError when a node is not running."""
    targets = UPSTREAM[action.node] if action.kind == 'drop' else (action.node,)
    pids = {name: node_pids(domain_id, name) for name in targets}
    missing = [name for name, found in pids.items() if not found]
    if missing:
        raise LookupError(f'{", ".join(missing)} not running on domain {domain_id}')
    every = [pid for found in pids.values() for pid in found]
    if action.kind == 'kill':
        _signal_all(every, signal.SIGKILL)
        return f'killed {action.node} (pid {", ".join(map(str, every))})'
    _signal_all(every, signal.SIGSTOP)
    try:
        states = _stopped(every)
        time.sleep(action.seconds)
    finally:
        _signal_all(every, signal.SIGCONT)
    seen = f'(pid {", ".join(states)})'
    if action.kind == 'stall':
        return f'stalled {action.node} for {action.seconds:g} s {seen}'
    return (f'dropped the input of {action.node} for {action.seconds:g} s '
            f'({", ".join(targets)} stopped) {seen}')


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog='faults', description=__doc__.split('\n\n')[0])
    parser.add_argument('actions', nargs='+', metavar='ACTION',
                        help='kill:NODE, stall:NODE:S or drop:NODE:S, in order')
    parser.add_argument('--domain-id', type=int, default=int(os.environ.get(
        'ROS_DOMAIN_ID', '0') or 0), help='the session\'s ROS_DOMAIN_ID')
    parser.add_argument('--pause-s', type=float, default=1.0,
                        help='seconds between two actions (default 1)')
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        actions = [parse_action(text) for text in args.actions]
        if args.pause_s < 0:
            raise ValueError('--pause-s must not be negative')
    except ValueError as err:
        parser.exit(EXIT_CONFIG, f'faults: error: {err}\n')
    for k, action in enumerate(actions):
        if k:
            time.sleep(args.pause_s)
        try:
            print(f'[faults] {run(action, args.domain_id)}', flush=True)
        except LookupError as err:
            parser.exit(EXIT_CONFIG, f'faults: error: {err}\n')


if __name__ == '__main__':
    main()

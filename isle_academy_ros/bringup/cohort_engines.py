"""The ``cohort`` command's session engines: the study core (:mod:`isle_academy_ros.study`)
plans sessions and tabulates them; these run them, headless in lockstep or through
``bringup`` (every node a process, on simulated time)."""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from collections.abc import Iterator, Sequence
from functools import partial
from pathlib import Path

from isle_academy_ros.bringup.graph import resolve_executable
from isle_academy_ros.bringup.lockstep import SessionSetup, run_session as run_headless
from isle_academy_ros.environment import prepare_ros_environment
from isle_academy_ros.shell.exit_codes import EXIT_SESSION_TIMEOUT
from isle_academy_ros.shell.processes import StopTimeouts, start_process
from isle_academy_ros.study import cohort_cli
from isle_academy_ros.study.cohort import PlannedSession, session_record, trainee_parameters
from isle_academy_ros.study.session_pool import run_all

__all__ = ['graph_engine', 'lockstep_engine', 'graph_records', 'lockstep_records', 'main']

#: bringup's own waits before and after the session (nodes up 60 s, recorder and
#: scenario manager 30 s each, stopping nine nodes) on top of its wall guard: past that
#: the cohort stops bringup itself.
BRINGUP_OVERHEAD_S = 240.0
#: bringup's wall guard on simulated time is this many times its --timeout-s.
WALL_GUARD_FACTOR = 20.0
#: How long bringup gets to stop its nodes after SIGINT before it is escalated.
BRINGUP_STOP_S = 120.0


def _bringup_argv(command: Sequence[str], session: PlannedSession, name: str,
                  args: argparse.Namespace, summary: Path) -> list[str]:
    argv = [*command, '--scenario', session.scenario, '--sim-time',
            '--no-record', '--session-name', name, '--domain-id', str(args.domain_id),
            '--timeout-s', f'{args.timeout_s:g}', '--linger-s', '0',
            '--log-dir', str(args.out / 'logs'), '--summary-json', str(summary)]
    for override in trainee_parameters(session):
        argv += ['--trainee-param', override]
    return argv


def run_session(session: PlannedSession, name: str, args: argparse.Namespace,
                command: Sequence[str]) -> dict:
    """One session through ``command`` (bringup); its :func:`session_record`. Raises
    KeyboardInterrupt after stopping bringup when the user presses Ctrl-C."""
    summary = args.out / 'logs' / f'{name}.score.json'
    started = time.monotonic()
    process = start_process('bringup', _bringup_argv(command, session, name, args, summary),
                            log_path=args.out / 'logs' / f'{name}.out')
    stop = StopTimeouts(sigint_s=BRINGUP_STOP_S)
    try:
        code = process.popen.wait(
            timeout=WALL_GUARD_FACTOR * args.timeout_s + BRINGUP_OVERHEAD_S)
    except subprocess.TimeoutExpired:   # bringup itself is stuck
        process.stop(stop)
        code = EXIT_SESSION_TIMEOUT
    except KeyboardInterrupt:
        process.stop(stop)
        raise
    wall_s = time.monotonic() - started
    final = json.loads(summary.read_text(encoding='utf-8')) if summary.is_file() else None
    return session_record(session, name=name, final=final, exit_code=code, wall_s=wall_s,
                          outcome='timeout' if code == EXIT_SESSION_TIMEOUT else 'error')


def run_lockstep_session(session: PlannedSession, name: str) -> dict:
    """One session headless (in a worker process); its :func:`session_record`. A session
    that raises is kept as ``error`` with the message, so the study goes on."""
    prepare_ros_environment()
    started = time.monotonic()
    try:
        final = run_headless(SessionSetup(session.scenario, level=session.level,
                                          run=session.practice_run, seed=session.seed,
                                          trait_levels=session.trait_levels))
    except Exception as err:  # noqa: BLE001 - one broken session must not end the study
        record = session_record(session, name=name, final=None, outcome='error',
                                wall_s=time.monotonic() - started)
        record['error'] = f'{type(err).__name__}: {err}'
        return record
    return session_record(session, name=name, final=final, wall_s=time.monotonic() - started)


def lockstep_records(plan: list[PlannedSession], names: list[str], jobs: int = 1,
                     scheduler: str | None = None) -> Iterator[dict]:
    """The records of ``plan`` run headless, ``jobs`` at a time or on the Dask cluster of
    ``scheduler``, yielded in plan order."""
    yield from run_all(run_lockstep_session, plan, names, jobs=jobs, scheduler=scheduler)


def graph_records(plan: list[PlannedSession], names: list[str], *,
                  args: argparse.Namespace, command: Sequence[str]) -> Iterator[dict]:
    """The records of ``plan`` run one after the other through ``command`` (bringup)."""
    for session, name in zip(plan, names):
        yield run_session(session, name, args, command)


def lockstep_engine(args: argparse.Namespace) -> cohort_cli.Engine:
    return partial(lockstep_records, jobs=args.jobs, scheduler=args.scheduler)


def graph_engine(args: argparse.Namespace, command: Sequence[str] | None = None
                 ) -> cohort_cli.Engine:
    """``command``: what runs one session (default: the installed ``bringup``, resolved
    as ``ros2 run`` would; tests pass a fake)."""
    return partial(graph_records, args=args,
                   command=list(command or [resolve_executable('bringup')]))


def main(argv: list[str] | None = None) -> None:
    cohort_cli.main({'lockstep': lockstep_engine, 'graph': graph_engine},
                    sys.argv[1:] if argv is None else argv)


if __name__ == '__main__':
    main()

"""The ``soak`` command: sessions of the whole graph back to back for a given duration,
with the emulated trainee, every node's resident memory and open file descriptors
sampled from /proc; a JSON report, RSS over time as a PNG and a verdict on growth
(:mod:`isle_academy_ros.study.soak`). Exit 0 when nothing grew beyond the bounds, every
session ended with a final, no node died and no node log holds a traceback; 1
otherwise, 2 for bad arguments, 130 after Ctrl-C (the sessions so far are reported).

    soak --duration-s 3600 --out soak/        # the scenarios in turn, wall time
    soak --duration-s 180 --scenario wrist_articulation_1 --out /tmp/soak
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

from isle_academy_ros.bringup.graph import resolve_executable
from isle_academy_ros.config import share_path
from isle_academy_ros.scenarios.loader import list_scenarios
from isle_academy_ros.shell.exit_codes import EXIT_CONFIG, EXIT_INTERRUPTED
from isle_academy_ros.shell.processes import StopTimeouts, running_processes, start_process
from isle_academy_ros.study.soak import Sample, SessionRecord, SoakBounds, node_trends, report, \
    rss_plot_png, verdict

__all__ = ['main', 'node_processes', 'sample_processes']

#: bringup's own waits (nodes up, recorder, stopping them) on top of a session's time limit.
SESSION_GUARD_S = 900.0
#: What bringup prints once every node is up and the run has started, and when it starts
#: a node again that died.
RUN_STARTED = '[bringup] scenario {}: started'
RESTARTED = 'exited early'


def node_processes(parent: int) -> dict[int, str]:
    """The children of ``parent`` by pid, each named by its executable."""
    return {p.pid: p.name for p in running_processes() if p.parent == parent}


def sample_processes(processes: dict[int, str], t_s: float, session: int) -> list[Sample]:
    """One :class:`Sample` per process still alive."""
    samples = []
    for pid, name in processes.items():
        try:
            status = Path(f'/proc/{pid}/status').read_text()
            rss_kb = next(int(line.split()[1]) for line in status.splitlines()
                          if line.startswith('VmRSS:'))
            fds = len(os.listdir(f'/proc/{pid}/fd'))
        except (OSError, StopIteration, ValueError):
            continue                     # it ended between the listing and the read
        samples.append(Sample(t_s, session, name, rss_kb * 1024, fds))
    return samples


def _folder_bytes(folder: Path) -> int:
    return sum(p.stat().st_size for p in folder.rglob('*') if p.is_file()) \
        if folder.is_dir() else 0


def _log_findings(log_dir: Path) -> tuple[int, list[str]]:
    """Warning and error lines in the node logs under ``log_dir``, and the logs that hold
    a Python traceback."""
    count, tracebacks = 0, []
    for log in sorted(log_dir.rglob('*.log')):
        text = log.read_text(errors='replace')
        count += sum(1 for line in text.splitlines() if '[WARN]' in line or '[ERROR]' in line)
        if 'Traceback (most recent call last)' in text:
            tracebacks.append(log.name)
    return count, tracebacks


def parse_args(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog='soak', description=__doc__.split('\n\n')[0])
    parser.add_argument('--duration-s', type=float, required=True,
                        help='start sessions until this long has gone by (wall s); the '
                             'session running then is finished')
    parser.add_argument('--out', type=Path, required=True,
                        help='report folder: soak.json, rss.png, bags/ and logs/')
    parser.add_argument('--scenario', action='append', default=None,
                        help='a scenario to run (repeatable; default: all of them in turn)')
    parser.add_argument('--sample-period-s', type=float, default=1.0)
    parser.add_argument('--domain-id', type=int, default=int(os.environ.get(
        'ROS_DOMAIN_ID', '0') or 0))
    parser.add_argument('--warmup-s', type=float, default=SoakBounds.warmup_s,
                        help='samples this soon after a run started are not in its trend')
    parser.add_argument('--max-rss-slope', type=float,
                        default=SoakBounds.max_rss_slope_mb_per_min,
                        help='MB per minute a node may grow within a session (median)')
    parser.add_argument('--max-fd-growth', type=int, default=SoakBounds.max_fd_growth)
    parser.add_argument('--bringup-arg', action='append', default=[],
                        help='passed on to bringup (repeatable), e.g. --bringup-arg=--sim-time')
    args = parser.parse_args(argv)
    if args.duration_s <= 0 or args.sample_period_s <= 0:
        parser.error('--duration-s and --sample-period-s must be positive')
    if not 0 <= args.domain_id <= 101:
        parser.error('--domain-id must be in 0..101')
    names = list_scenarios(share_path('config', 'scenarios'))
    unknown = [s for s in args.scenario or [] if s not in names]
    if unknown:
        parser.error(f'unknown scenario(s) {", ".join(unknown)}; known: {", ".join(names)}')
    args.scenarios = args.scenario or names
    return args


def run_session(args, index: int, scenario: str, started: float,
                samples: list[Sample]) -> SessionRecord:
    name = f'soak_{index:03d}'
    logs = args.out / 'logs' / name
    logs.mkdir(parents=True, exist_ok=True)
    summary = logs / 'score.json'
    argv = [resolve_executable('bringup'), '--scenario', scenario, '--session-name', name,
            '--bag-root', str(args.out / 'bags'), '--log-dir', str(logs),
            '--domain-id', str(args.domain_id), '--linger-s', '0',
            '--summary-json', str(summary), *args.bringup_arg]
    start_s, run_start_s = time.monotonic() - started, None
    out = logs / 'bringup.out'
    process = start_process('bringup', argv, log_path=out)
    guard = time.monotonic() + SESSION_GUARD_S
    try:
        while process.running() and time.monotonic() < guard:
            now = time.monotonic() - started
            samples += sample_processes(node_processes(process.pid), now, index)
            if run_start_s is None and RUN_STARTED.format(scenario) in out.read_text(
                    errors='replace'):
                run_start_s = now            # the graph is up and the run goes on
            time.sleep(args.sample_period_s)
    except KeyboardInterrupt:
        process.stop(StopTimeouts(sigint_s=120.0))    # its session ends with it
        raise
    code, _ = process.stop(StopTimeouts(sigint_s=120.0))
    final = json.loads(summary.read_text()) if summary.is_file() else None
    warnings, tracebacks = _log_findings(logs)
    died = tuple(line.split('] ', 1)[-1] for line in out.read_text(
        errors='replace').splitlines() if RESTARTED in line)
    return SessionRecord(index, scenario, round(start_s, 2),
                         None if run_start_s is None else round(run_start_s, 2),
                         round(time.monotonic() - started, 2), code,
                         final['state'] if final else None,
                         _folder_bytes(args.out / 'bags' / name), warnings, tuple(tracebacks),
                         died)


def main(argv: list[str] | None = None) -> None:
    try:
        args = parse_args(sys.argv[1:] if argv is None else argv)
    except SystemExit as stop:
        sys.exit(EXIT_CONFIG if stop.code not in (0, None) else 0)
    args.out.mkdir(parents=True, exist_ok=True)
    bounds = SoakBounds(args.warmup_s, SoakBounds.tail_s, args.max_rss_slope,
                        args.max_fd_growth)
    started = time.monotonic()
    samples: list[Sample] = []
    sessions: list[SessionRecord] = []
    interrupted = False
    try:
        while time.monotonic() - started < args.duration_s:
            scenario = args.scenarios[len(sessions) % len(args.scenarios)]
            record = run_session(args, len(sessions), scenario, started, samples)
            sessions.append(record)
            print(f'[soak] session {record.index} {scenario}: {record.state or "no final"} '
                  f'(exit {record.exit_code}) after {record.end_s - record.start_s:.0f} s, '
                  f'bag {record.bag_bytes / 1e6:.1f} MB, {record.warnings} warnings'
                  + (f', tracebacks in {", ".join(record.tracebacks)}' if record.tracebacks
                     else ''),
                  flush=True)
    except KeyboardInterrupt:
        interrupted = True
        print('[soak] interrupted: reporting the sessions so far', flush=True)
    duration = time.monotonic() - started
    trends = node_trends(samples, {s.index: (s.run_start_s, s.end_s) for s in sessions
                                   if s.run_start_s is not None}, bounds)
    result = report(trends, sessions, bounds, duration)
    (args.out / 'soak.json').write_text(json.dumps(result, indent=2) + '\n')
    (args.out / 'samples.json').write_text(json.dumps(
        [[s.t_s, s.session, s.node, s.rss_bytes, s.fds] for s in samples]) + '\n')
    rss_plot_png(samples, sessions, args.out / 'rss.png',
                 f'soak: {len(sessions)} sessions in {duration / 60:.0f} min')
    for t in trends:
        print(f'[soak] {t.node:16s} peak {t.peak_rss_mb:6.1f} MB, slope '
              f'{t.rss_slope_mb_per_min:+.3f} MB/min (worst {t.worst_rss_slope_mb_per_min:+.3f}), '
              f'fds +{t.fd_growth} (peak {t.peak_fds})', flush=True)
    problems = verdict(trends, bounds) + [
        f'session {s.index} ({s.scenario}) ended without a final (exit {s.exit_code})'
        for s in sessions if s.state is None] + [
        f'session {s.index} ({s.scenario}): a traceback in {", ".join(s.tracebacks)}'
        for s in sessions if s.tracebacks] + [
        f'session {s.index} ({s.scenario}): {line}' for s in sessions for line in s.died]
    for line in problems:
        print(f'[soak] {line}', flush=True)
    print(f'[soak] report: {args.out / "soak.json"}, plot: {args.out / "rss.png"}', flush=True)
    sys.exit(1 if problems or not sessions else EXIT_INTERRUPTED if interrupted else 0)


if __name__ == '__main__':
    main()

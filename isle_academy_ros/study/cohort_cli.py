"""``cohort``: a cohort study — virtual trainees practising scenarios, run after run.

    cohort --trainees N --runs R --scenarios A[,B...] [--skill novice|expert|mixed |
           --levels L1,L2,...] [--learning feedback|practice|none] [--out DIR]
           [--engine lockstep|graph] [--jobs J] [--scheduler tcp://HOST:PORT]
           [--domain-id K] [--seed S] [--timeout-s T]

Runs N trainees × R runs × the scenarios (run 1 of every trainee first), each with the
trainee's skill level and seed. Between runs a trainee learns from feedback (the default:
run k + 1 of a scenario has the trait levels run k's final breakdown taught,
:mod:`isle_academy_ros.input.learning`), by the practice formula on the run index
(``--learning practice``) or not at all (``none``). ``--engine lockstep`` (the default) runs
each session headless in one process with the graph's cores stepped on one simulated
clock (:mod:`isle_academy_ros.bringup.lockstep`; the engines are wired in
:mod:`isle_academy_ros.bringup.cohort_engines`), ``--jobs`` at a time: several times
faster than real time, or on a Dask distributed cluster (``--scheduler``, see
:mod:`isle_academy_ros.study.session_pool`) with the same results. ``--engine graph`` runs each through ``bringup`` on simulated
time (every node a process, the trainee's ``skill.level``, ``trait_level.*``,
``practice.run`` and ``skill.seed`` passed as parameters), one after the other. After every session it rewrites
``DIR/cohort.json`` (every session so far: plan, state, total, the whole final breakdown),
``cohort.csv``, ``cohort.md`` (trainee × run by scenario, with per-run averages) and one
``<scenario>.png`` (learning curves). A session that fails or times out is kept, with its
state and total 0. Session output goes to ``DIR/logs/``. Exit 0 when every session ended
with a final breakdown, 1 when one did not, 2 on a usage or configuration error, 130 after
Ctrl-C (the files then hold the sessions that ended).
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import sys
from collections.abc import Callable, Iterator, Mapping
from datetime import datetime
from pathlib import Path

from isle_academy_ros.files import write_atomically
from isle_academy_ros.input.learning import Learning
from isle_academy_ros.study.cohort import (SKILLS, CohortError, Learnt, PlannedSession,
                                             cohort_csv, cohort_markdown, cohort_table,
                                             learnt_after, plan_sessions, scenario_plot_png,
                                             skill_levels, taught)

__all__ = ['ENGINES', 'Engine', 'parse_args', 'run_study', 'write_outputs', 'main']

ENGINES = ('lockstep', 'graph')


def _comma_list(text: str) -> list[str]:
    return [item.strip() for item in text.split(',') if item.strip()]


def _levels(text: str) -> list[float]:
    try:
        return [float(item) for item in _comma_list(text)]
    except ValueError as err:
        raise argparse.ArgumentTypeError(f'expected numbers like 0.2,0.4: {err}') from None


def parse_args(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog='cohort', description=__doc__.split('\n')[0])
    parser.add_argument('--trainees', type=int, required=True, metavar='N')
    parser.add_argument('--runs', type=int, required=True, metavar='R',
                        help='practice runs of each trainee on each scenario')
    parser.add_argument('--scenarios', type=_comma_list, required=True, metavar='A[,B...]',
                        help='scenario names under config/scenarios')
    skill = parser.add_mutually_exclusive_group()
    skill.add_argument('--skill', choices=SKILLS, default='novice',
                       help='novice: levels drawn in 0.1..0.3 (default); expert: 1.0; '
                            'mixed: spread over 0.1..1.0')
    skill.add_argument('--levels', type=_levels, default=None, metavar='L1,L2,...',
                       help='one skill level (0 novice .. 1 expert) per trainee')
    parser.add_argument('--out', type=Path, default=None, metavar='DIR',
                        help='output folder (default cohorts/<date_time>); must not hold a '
                             'cohort.json yet')
    parser.add_argument('--domain-id', type=int, default=None, metavar='K',
                        help='ROS_DOMAIN_ID of every session (default: $ROS_DOMAIN_ID or 0)')
    parser.add_argument('--seed', type=int, default=0, metavar='S',
                        help='seeds the novice levels and every session\'s skill.seed')
    parser.add_argument('--timeout-s', type=float, default=300.0, metavar='T',
                        help='graph engine: a session that has not ended after T s of '
                             'simulated time is recorded as timed out (default 300; bringup\'s '
                             '--timeout-s); a session normally ends at its scenario\'s time '
                             'limit')
    parser.add_argument('--learning', choices=[m.value for m in Learning],
                        default=Learning.FEEDBACK.value,
                        help='how a trainee changes between runs: feedback (default): from '
                             'its last run\'s final breakdown; practice: the practice '
                             'formula on the run index; none: not at all')
    parser.add_argument('--engine', choices=ENGINES, default='lockstep',
                        help='lockstep: headless, the cores in one process (default); '
                             'graph: every session through bringup')
    parser.add_argument('--jobs', type=int, default=os.cpu_count() or 1, metavar='J',
                        help='lockstep sessions run at once (default: the CPU count)')
    parser.add_argument('--scheduler', default=None, metavar='tcp://HOST:PORT',
                        help='lockstep: run the sessions on the Dask distributed cluster of '
                             'this scheduler instead of local processes (same results)')
    args = parser.parse_args(argv)
    if args.domain_id is None:
        args.domain_id = int(os.environ.get('ROS_DOMAIN_ID') or 0)
    if not 0 <= args.domain_id <= 101:
        parser.error('--domain-id must be in 0..101')
    if not args.timeout_s > 0:
        parser.error('--timeout-s must be > 0')
    if args.jobs < 1:
        parser.error('--jobs must be >= 1')
    if args.scheduler is not None and args.engine != 'lockstep':
        parser.error('--scheduler runs lockstep sessions: not with --engine graph')
    if args.levels is not None and len(args.levels) != args.trainees:
        parser.error(f'--levels gives {len(args.levels)} level(s) for {args.trainees} trainees')
    if args.out is None:
        args.out = Path('cohorts') / datetime.now().strftime('%Y%m%d_%H%M%S')
    return args


def write_outputs(out: Path, study: dict, records: list[dict]) -> list[Path]:
    """Write cohort.json, cohort.csv, cohort.md and a PNG per scenario into ``out`` from
    the sessions so far; returns the files (cohort.json first)."""
    table = cohort_table(records, study['scenarios'], study['levels'], study['runs'])
    files = {'cohort.json': json.dumps({'study': study, 'sessions': records}, indent=2) + '\n',
             'cohort.csv': cohort_csv(table),
             'cohort.md': cohort_markdown(table, study['titles'])}
    written = []
    for name, text in files.items():
        write_atomically(out / name, text.encode('utf-8'))
        written.append(out / name)
    for scenario in study['scenarios']:
        path = out / f'{scenario}.png'
        write_atomically(path, scenario_plot_png(table, scenario, study['titles'][scenario]))
        written.append(path)
    return written


#: An engine runs the planned sessions (each with its name) and yields their
#: :func:`session_record` in plan order (``isle_academy_ros.bringup.cohort_engines``).
Engine = Callable[[list[PlannedSession], list[str]], Iterator[dict]]


def run_study(args: argparse.Namespace, titles: dict[str, str], levels: list[float],
              plan: list[PlannedSession], engine: Engine) -> int:
    """Run every planned session through ``engine``, rewriting the outputs after each;
    the exit code."""
    stamp = datetime.now().strftime('%Y%m%d_%H%M%S')
    study = {'trainees': args.trainees, 'runs': args.runs, 'scenarios': args.scenarios,
             'titles': titles, 'skill': 'levels' if args.levels is not None else args.skill,
             'levels': levels, 'seed': args.seed, 'domain_id': args.domain_id,
             'timeout_s': args.timeout_s, 'started': datetime.now().isoformat(timespec='seconds')}
    (args.out / 'logs').mkdir(parents=True, exist_ok=True)
    study['engine'] = getattr(args, 'engine', 'graph')
    study['learning'] = str(plan[0].learning) if plan else None
    records: list[dict] = []
    write_outputs(args.out, study, records)
    code = 0
    learnt: Learnt = {}
    try:
        # Run by run: a trainee learning from feedback needs its last run's final first.
        for run in sorted({s.run for s in plan}):
            batch = [taught(s, learnt) for s in plan if s.run == run]
            names = [f'cohort_{stamp}_t{s.trainee:03d}_r{s.run:03d}_{s.scenario}'
                     for s in batch]
            results = engine(batch, names)
            for session, name in zip(batch, names):
                print(f'[cohort] {len(records) + 1}/{len(plan)} trainee {session.trainee} '
                      f'(level {session.level:.3f}) run {session.run} {session.scenario} ...',
                      flush=True)
                record = next(results)
                records.append(record)
                learnt_after(session, record['final'], learnt)
                write_outputs(args.out, study, records)
                print(f"[cohort]   {record['state']}, total {record['total']:.2f} "
                      f"({record['wall_s']:.1f} s)", flush=True)
                if record['final'] is None:
                    code = 1
                    print(f'[cohort]   see {args.out / "logs" / (name + ".out")}', flush=True)
    except KeyboardInterrupt:
        print(f'[cohort] interrupted; {len(records)} of {len(plan)} sessions kept',
              flush=True)
        code = 130
    for path in write_outputs(args.out, study, records):
        print(f'[cohort] wrote {path}')
    return code


def main(engines: Mapping[str, Callable[[argparse.Namespace], Engine]],
         argv: list[str] | None = None) -> None:
    """The ``cohort`` command; ``engines``: for each ``--engine`` name, the engine made
    from the parsed arguments."""
    from isle_academy_ros.config import ConfigError, share_path
    from isle_academy_ros.environment import prepare_ros_environment
    from isle_academy_ros.scenarios.definition import load_scenario, scenario_path
    from isle_academy_ros.study.session_pool import SessionPoolError
    args = parse_args(sys.argv[1:] if argv is None else argv)
    prepare_ros_environment()
    # SIGTERM like Ctrl-C: stop the running bringup and keep what has been done (and
    # Ctrl-C itself, even when started with SIGINT ignored, as a background job is).
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        if (args.out / 'cohort.json').exists():
            raise FileExistsError(f'{args.out / "cohort.json"} exists: a study is there '
                                  'already; choose another --out')
        directory = share_path('config', 'scenarios')
        titles = {name: load_scenario(scenario_path(name, directory)).title
                  for name in args.scenarios}
        levels = list(args.levels if args.levels is not None else
                      skill_levels(args.trainees, args.skill, seed=args.seed))
        plan = plan_sessions(levels, args.runs, args.scenarios, seed=args.seed,
                             learning=Learning(args.learning))
        code = run_study(args, titles, levels, plan, engines[args.engine](args))
    except (ConfigError, CohortError, SessionPoolError, OSError) as err:
        print(f'cohort: {err}', file=sys.stderr)
        code = 2
    sys.exit(code)


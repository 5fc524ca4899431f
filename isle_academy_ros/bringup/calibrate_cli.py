"""``calibrate``: set each exercise's scoring thresholds from the emulated expert's
sessions (headless, in lockstep) by the rule of :mod:`isle_academy_ros.study.calibration`,
and write them into the scenario files with a comment saying how.

    calibrate [--scenarios A,B,...] [--runs N] [--seed S] [--jobs J]
              [--scheduler tcp://HOST:PORT] [--config-dir DIR] [--dry-run]

Session k of an exercise runs with seed S + k, so the same seed writes the same
thresholds, wherever it runs (``--scheduler``: on a Dask distributed cluster, see
:mod:`isle_academy_ros.study.session_pool`). The recorded metric values do not depend on the thresholds, so calibrating
again changes nothing. Exit codes: 0 written (or, with ``--dry-run``, shown), 1 an
exercise whose expert never passed, 2 bad arguments or a file the rule cannot write.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

from isle_academy_ros.files import write_atomically
from isle_academy_ros.bringup.lockstep import SessionSetup, run_session
from isle_academy_ros.config import ConfigError, share_path
from isle_academy_ros.environment import prepare_ros_environment
from isle_academy_ros.scenarios.definition import list_scenarios, load_scenario, scenario_path
from isle_academy_ros.shell.exit_codes import EXIT_CONFIG, EXIT_FAILURE, EXIT_OK
from isle_academy_ros.study.calibration import CalibrationError, CalibrationRule, \
    NoExpertPassed, Thresholds, expert_thresholds, with_thresholds
from isle_academy_ros.study.session_pool import SessionPoolError, run_all

__all__ = ['calibrate', 'main', 'EXPERT_LEVEL']

#: The emulated expert's skill level.
EXPERT_LEVEL = 1.0


def _check_written(text: str, path: Path, thresholds: Thresholds) -> None:
    """Load the new text as the scenario manager would and check it says what was meant."""
    with tempfile.TemporaryDirectory() as tmp:
        copy = Path(tmp) / path.name
        copy.write_text(text)
        if (path.parent / 'meshes').is_dir():
            (Path(tmp) / 'meshes').symlink_to((path.parent / 'meshes').resolve())
        definition = load_scenario(copy)
    workspace = next(m.threshold for m in definition.metrics
                     if m.name == 'master_workspace_range')
    got = (definition.time_scoring.threshold_s, definition.economy_scoring.threshold,
           workspace)
    if got != (thresholds.time_s, thresholds.economy_m, thresholds.workspace_m):
        raise CalibrationError(f'{path}: written {got}, meant {thresholds}')


def expert_session(setup: SessionSetup) -> dict:
    """One expert session headless (here, in a local worker or on a Dask worker)."""
    prepare_ros_environment()
    return run_session(setup)


def calibrate(scenarios: list[str], config_dir: Path, runs: int, seed: int, jobs: int,
              rule: CalibrationRule = CalibrationRule(),
              scheduler: str | None = None) -> dict[str, tuple[Thresholds, str]]:
    """Each scenario's thresholds and its file's new text (nothing written here), from
    sessions with the parameter files of ``config_dir`` (its scenarios under
    ``scenarios/``), ``jobs`` at a time or on the Dask cluster of ``scheduler``."""
    directory = config_dir / 'scenarios'
    setups = [SessionSetup(name, level=EXPERT_LEVEL, seed=seed + k, config_dir=str(config_dir))
              for name in scenarios for k in range(runs)]
    finals = list(run_all(expert_session, setups, jobs=jobs, scheduler=scheduler))
    out = {}
    for i, name in enumerate(scenarios):
        path = scenario_path(name, directory)
        thresholds = expert_thresholds(finals[i * runs:(i + 1) * runs], rule)
        provenance = (
            f'`calibrate --runs {runs} --seed {seed}`, expert (level {EXPERT_LEVEL:g}) '
            f'medians of {thresholds.sessions} passed sessions: time '
            f'{thresholds.median_time_s:g} s × {rule.time_factor:g}, economy '
            f'{thresholds.median_economy_m:g} m × {rule.factor:g}, master workspace '
            f'{thresholds.median_workspace_m:g} m × {rule.factor:g}, each rounded up')
        text = with_thresholds(path.read_text(), thresholds, provenance, str(path))
        _check_written(text, path, thresholds)
        out[name] = (thresholds, text)
    return out


def _parse(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog='calibrate', description=__doc__.split('\n\n')[0])
    parser.add_argument('--scenarios', default=None, metavar='A[,B...]',
                        help='the exercises to calibrate (default: every scenario file)')
    parser.add_argument('--runs', type=int, default=3, metavar='N',
                        help='expert sessions per exercise (default 3)')
    parser.add_argument('--seed', type=int, default=1, metavar='S',
                        help='session k of an exercise runs with seed S + k (default 1)')
    parser.add_argument('--jobs', type=int, default=os.cpu_count() or 1, metavar='J',
                        help='sessions at a time (default: one per core)')
    parser.add_argument('--scheduler', default=None, metavar='tcp://HOST:PORT',
                        help='run the sessions on the Dask distributed cluster of this '
                             'scheduler instead of local processes (same thresholds)')
    parser.add_argument('--config-dir', type=Path, default=None, metavar='DIR',
                        help="the parameter files, the scenarios under DIR/scenarios "
                             "(default: the package's config/)")
    parser.add_argument('--dry-run', action='store_true',
                        help='show the thresholds, write nothing')
    args = parser.parse_args(argv)
    if args.runs < 1 or args.jobs < 1:
        parser.error('--runs and --jobs must be >= 1')
    return args


def main(argv: list[str] | None = None) -> None:
    args = _parse(sys.argv[1:] if argv is None else argv)
    prepare_ros_environment()
    config_dir = Path(args.config_dir or share_path('config'))
    directory = config_dir / 'scenarios'
    known = list_scenarios(directory)
    scenarios = known if args.scenarios is None else \
        [s for s in args.scenarios.split(',') if s]
    unknown = sorted(set(scenarios) - set(known))
    if unknown or not scenarios:
        print(f'error: calibrate: unknown scenarios {unknown} in {directory} '
              f'(known: {", ".join(known)})', file=sys.stderr)
        sys.exit(EXIT_CONFIG)
    try:
        results = calibrate(scenarios, config_dir, args.runs, args.seed, args.jobs,
                            scheduler=args.scheduler)
    except CalibrationError as err:
        print(f'error: calibrate: {err}', file=sys.stderr)
        sys.exit(EXIT_FAILURE if isinstance(err, NoExpertPassed) else EXIT_CONFIG)
    except (ConfigError, SessionPoolError) as err:
        print(f'error: calibrate: {err}', file=sys.stderr)
        sys.exit(EXIT_CONFIG)
    print(f"{'exercise':24} {'time s':>8} {'economy m':>10} {'workspace m':>12}  (expert medians)")
    for name, (t, text) in results.items():
        print(f'{name:24} {t.time_s:8.1f} {t.economy_m:10.1f} {t.workspace_m:12.2f}  '
              f'({t.median_time_s:g} s, {t.median_economy_m:g} m, {t.median_workspace_m:g} m)')
        if not args.dry_run:
            write_atomically(scenario_path(name, directory), text)
    sys.exit(EXIT_OK)


if __name__ == '__main__':
    main()

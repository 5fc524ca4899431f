"""``report``: HTML reports of recorded sessions.

    report BAG [BAG ...] [--out DIR] [--cohort-title TEXT]

Each BAG is a bag folder, a bare ``.mcap`` file, or a folder of bag folders (e.g.
``bags/``). Writes ``DIR/<session>.html`` per session (default DIR: ``reports``) and,
over all of them, ``DIR/cohort.html`` (learning curves: total per run per trainee per
scenario). Progress goes to stderr. Exit 0; 2 if a bag cannot be read or none is found.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from isle_academy_ros.recording.bag_metadata import METADATA_FILE
from isle_academy_ros.recording.errors import RecordingError
from isle_academy_ros.recording.progress import Progress

__all__ = ['find_bags', 'write_reports', 'main']


def _is_bag(path: Path) -> bool:
    return path.is_file() and path.suffix == '.mcap' or path.is_dir() and (
        (path / METADATA_FILE).is_file() or any(path.glob('*.mcap')))


def find_bags(paths: list[Path]) -> list[Path]:
    """The bags named, a folder of bags expanded to its bag sub-folders (sorted)."""
    bags = []
    for path in paths:
        if _is_bag(path):
            bags.append(path)
        elif path.is_dir():
            bags.extend(sorted(p for p in path.iterdir() if _is_bag(p)))
        else:
            raise FileNotFoundError(f'{path}: no such bag folder or file')
    return bags


def write_reports(bags: list[Path], out: Path, *, cohort_title: str = 'Cohort report',
                  stream=sys.stderr) -> list[Path]:
    """Write a page per bag and the cohort page into ``out``; returns the files written
    (cohort page last)."""
    from isle_academy_ros.reports.html import cohort_page, cohort_row, session_page
    from isle_academy_ros.recording.bag_metadata import recorded_span_ns
    from isle_academy_ros.reports.session_data import load_session
    out.mkdir(parents=True, exist_ok=True)
    written, rows, names = [], [], set()
    for k, bag in enumerate(bags, 1):
        progress = Progress(f'report {k}/{len(bags)} {bag.name}', recorded_span_ns(bag),
                            stream)
        data = load_session(bag, progress)
        progress.done()
        name = data.name
        while name in names:
            name += '_'
        names.add(name)
        page = out / f'{name}.html'
        page.write_text(session_page(data), encoding='utf-8')
        written.append(page)
        rows.append(cohort_row(data, page.name))
    cohort = out / 'cohort.html'
    cohort.write_text(cohort_page(rows, cohort_title), encoding='utf-8')
    written.append(cohort)
    return written


def main(argv: list[str] | None = None) -> None:
    from isle_academy_ros.environment import prepare_ros_environment
    parser = argparse.ArgumentParser(prog='report', description=__doc__.split('\n')[0])
    parser.add_argument('bags', type=Path, nargs='+', help='bag folders, .mcap files or '
                        'folders of bags')
    parser.add_argument('--out', type=Path, default=Path('reports'), help='output folder')
    parser.add_argument('--cohort-title', default='Cohort report')
    args = parser.parse_args(argv)
    prepare_ros_environment()
    try:
        bags = find_bags(args.bags)
        if not bags:
            raise FileNotFoundError(f'no bag in {", ".join(map(str, args.bags))}')
        written = write_reports(bags, args.out, cohort_title=args.cohort_title)
    except (RecordingError, OSError) as err:
        print(f'report: {err}', file=sys.stderr)
        sys.exit(2)
    for path in written:
        print(f'report: wrote {path}')
    sys.exit(0)


if __name__ == '__main__':
    main()

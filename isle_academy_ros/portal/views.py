"""What the pages show, computed from store records (no web objects here)."""
from __future__ import annotations

import re
from datetime import date
from functools import lru_cache
from pathlib import Path

from isle_academy_ros.reports.svg import line_plot
from isle_academy_ros.store.records import Curve, SessionRecord

__all__ = ['curve_svg', 'report_html', 'parse_day', 'BadFilter', 'embed_report']


class BadFilter(ValueError):
    """A filter value the sessions table cannot use."""


def parse_day(text: str, what: str) -> date | None:
    """``YYYY-MM-DD`` → date; '' → None; BadFilter otherwise."""
    text = (text or '').strip()
    if not text:
        return None
    try:
        return date.fromisoformat(text)
    except ValueError as err:
        raise BadFilter(f'{what}: {text[:40]!r} is not a date (YYYY-MM-DD)') from err


def curve_svg(curve: Curve) -> str:
    """Inline SVG: the trainee's total per run and the cohort's mean per run number."""
    series = [('your runs', [k for k, _ in curve.runs], [t for _, t in curve.runs])]
    if curve.cohort:
        series.append(('cohort mean', [k for k, _ in curve.cohort],
                       [t for _, t in curve.cohort]))
    return line_plot(series, title=f'learning curve: {curve.scenario}', x_label='run',
                     y_label='total (points)', width=560, height=260, points=True)


@lru_cache(maxsize=16)
def report_html(bag_path: str, checksum: str) -> str:
    """The ``report`` page of a stored session's bag (cached per bag and checksum);
    FileNotFoundError if the bag is gone."""
    from isle_academy_ros.reports.html import session_page
    from isle_academy_ros.reports.session_data import load_session
    if not Path(bag_path).is_dir():
        raise FileNotFoundError(bag_path)
    return session_page(load_session(bag_path))


_BODY = re.compile(r'<body[^>]*>', re.IGNORECASE)


def embed_report(page: str, header: str) -> str:
    """The report page with the portal's ``header`` (HTML) at the top of its body."""
    match = _BODY.search(page)
    if match is None:
        return header + page
    return page[:match.end()] + header + page[match.end():]


def bag_files(record: SessionRecord) -> list[tuple[str, int]]:
    """(name, bytes) of the plain files of the session's bag folder."""
    folder = Path(record.bag_path)
    if not folder.is_dir():
        return []
    return [(f.name, f.stat().st_size) for f in sorted(folder.iterdir())
            if f.is_file() and not f.name.startswith('.')]

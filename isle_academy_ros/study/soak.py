"""Soak: what sessions run back to back do to the machine, and whether anything grows.

The ``soak`` command samples every node process of each session (resident memory, open
file descriptors) and hands the samples here as :class:`Sample` items; this module turns
them into one :class:`NodeTrend` per node and a verdict against :class:`SoakBounds`, and
draws RSS over time to a PNG. No ROS here.

Every node is a new process each session, so a leak shows as growth *within* a session:
a node's trend is the least-squares slope of its RSS over each session's samples from
``warmup_s`` after the run started (every node up: imports, first allocations and the
scene are behind it, however slowly a loaded machine got there) to its last ``tail_s`` (the
final's recompute, shutting down), the median over sessions decides
(one session's GC pause or a scene load does not), the largest is reported beside it.
Open descriptors are compared the same way: last sample of a session against its first
after warm-up.
"""
from __future__ import annotations

import statistics
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

__all__ = ['Sample', 'SessionRecord', 'SoakBounds', 'NodeTrend', 'node_trends', 'verdict',
           'report', 'rss_plot_png']

MB = 1024.0 * 1024.0


@dataclass(frozen=True)
class Sample:
    """One node process at ``t_s`` (s since the soak started) in session ``session``."""
    t_s: float
    session: int
    node: str
    rss_bytes: int
    fds: int


@dataclass(frozen=True)
class SessionRecord:
    """One session of the soak: scenario, when (s since the start: bringup started, the
    run started with every node up, or None if it never did, bringup ended), how it ended
    (bringup's exit code, the final's state or None), bag size, warnings and errors in
    its node logs, the logs that hold a Python traceback, and what bringup said of each
    node that died (and was restarted or ended the session)."""
    index: int
    scenario: str
    start_s: float
    run_start_s: float | None
    end_s: float
    exit_code: int
    state: str | None
    bag_bytes: int
    warnings: int
    tracebacks: tuple[str, ...] = ()
    died: tuple[str, ...] = ()


@dataclass(frozen=True)
class SoakBounds:
    """What counts as growth: RSS slope (MB per minute, median over sessions) and open
    descriptors gained within a session (median over sessions). The analytics keep every
    arm sample of a run for its final, by design and bounded by the scenario's time limit:
    1.75 MB a minute of Python objects (tracemalloc), 2.9–4.6 MB a minute of RSS as
    measured; the RSS bound sits above that and below what keeping one message per sample
    would cost (≥ 7.5 MB a minute at 2 × 250 Hz)."""
    warmup_s: float = 5.0
    tail_s: float = 3.0
    max_rss_slope_mb_per_min: float = 6.0
    max_fd_growth: int = 8


@dataclass(frozen=True)
class NodeTrend:
    node: str
    sessions: int                   # sessions with enough samples after warm-up
    peak_rss_mb: float
    rss_slope_mb_per_min: float     # median over sessions
    worst_rss_slope_mb_per_min: float
    fd_growth: int                  # median over sessions
    peak_fds: int


def _slope(points: Sequence[tuple[float, float]]) -> float:
    """Least-squares slope dy/dx of ``points``."""
    n = len(points)
    mx = sum(x for x, _ in points) / n
    my = sum(y for _, y in points) / n
    sxx = sum((x - mx) ** 2 for x, _ in points)
    if sxx == 0.0:
        return 0.0
    return sum((x - mx) * (y - my) for x, y in points) / sxx


def node_trends(samples: Iterable[Sample], spans: dict[int, tuple[float, float]],
                bounds: SoakBounds = SoakBounds(), min_points: int = 5) -> list[NodeTrend]:
    """Each node's :class:`NodeTrend`, by node name; ``spans`` maps a session to its run's
    start and its end (s), from which warm-up and tail count; samples of other sessions
    count only towards the peaks."""
    by_node: dict[str, dict[int, list[Sample]]] = {}
    for s in samples:
        by_node.setdefault(s.node, {}).setdefault(s.session, []).append(s)
    trends = []
    for node in sorted(by_node):
        slopes, fd_growths, peak_rss, peak_fds = [], [], 0, 0
        for session, items in by_node[node].items():
            items.sort(key=lambda s: s.t_s)
            peak_rss = max(peak_rss, max(s.rss_bytes for s in items))
            peak_fds = max(peak_fds, max(s.fds for s in items))
            if session not in spans:         # cut short, or never started: no trend
                continue
            start, end = spans[session]
            settled = [s for s in items
                       if start + bounds.warmup_s <= s.t_s <= end - bounds.tail_s]
            if len(settled) < min_points or settled[-1].t_s - settled[0].t_s <= 0:
                continue
            slopes.append(_slope([(s.t_s / 60.0, s.rss_bytes / MB) for s in settled]))
            fd_growths.append(settled[-1].fds - settled[0].fds)
        trends.append(NodeTrend(
            node=node, sessions=len(slopes), peak_rss_mb=round(peak_rss / MB, 1),
            rss_slope_mb_per_min=round(statistics.median(slopes), 3) if slopes else 0.0,
            worst_rss_slope_mb_per_min=round(max(slopes), 3) if slopes else 0.0,
            fd_growth=int(statistics.median(fd_growths)) if fd_growths else 0,
            peak_fds=peak_fds))
    return trends


def verdict(trends: Sequence[NodeTrend], bounds: SoakBounds = SoakBounds()) -> list[str]:
    """What grew beyond ``bounds``, one line per finding; empty when nothing did."""
    found = []
    for t in trends:
        if t.rss_slope_mb_per_min > bounds.max_rss_slope_mb_per_min:
            found.append(f'{t.node}: RSS grows {t.rss_slope_mb_per_min:.2f} MB/min within a '
                         f'session (median of {t.sessions}), more than '
                         f'{bounds.max_rss_slope_mb_per_min:g}')
        if t.fd_growth > bounds.max_fd_growth:
            found.append(f'{t.node}: {t.fd_growth} more open file descriptors at a '
                         f'session\'s end than after warm-up, more than {bounds.max_fd_growth}')
    return found


def report(trends: Sequence[NodeTrend], sessions: Sequence[SessionRecord],
           bounds: SoakBounds, duration_s: float) -> dict:
    """The soak's JSON report."""
    return {'duration_s': round(duration_s, 1), 'bounds': asdict(bounds),
            'sessions': [asdict(s) for s in sessions],
            'nodes': [asdict(t) for t in trends],
            'growth': verdict(trends, bounds)}


def rss_plot_png(samples: Sequence[Sample], sessions: Sequence[SessionRecord], out: Path,
                 title: str) -> None:
    """RSS (MB) of every node over the soak (min), one line per node, session starts as
    thin vertical lines; PNG through matplotlib's Agg canvas."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    figure = Figure(figsize=(10, 5.5))
    FigureCanvasAgg(figure)
    axes = figure.add_subplot(1, 1, 1)
    by_node: dict[str, list[Sample]] = {}
    for s in samples:
        by_node.setdefault(s.node, []).append(s)
    for node in sorted(by_node):
        items = sorted(by_node[node], key=lambda s: (s.session, s.t_s))
        # A gap between sessions is drawn as a gap, not as a line across it.
        xs, ys, last = [], [], None
        for s in items:
            if last is not None and s.session != last:
                xs.append(float('nan'))
                ys.append(float('nan'))
            xs.append(s.t_s / 60.0)
            ys.append(s.rss_bytes / MB)
            last = s.session
        axes.plot(xs, ys, linewidth=1.0, label=node)
    for session in sessions:
        axes.axvline(session.start_s / 60.0, color='0.85', linewidth=0.6, zorder=0)
    axes.set_xlabel('soak time (min)')
    axes.set_ylabel('resident memory (MB)')
    axes.set_title(title)
    axes.set_ylim(bottom=0)
    axes.grid(True, alpha=0.3)
    axes.legend(loc='upper left', bbox_to_anchor=(1.01, 1.0), fontsize=8)
    figure.tight_layout()
    figure.savefig(out, format='png', dpi=100)

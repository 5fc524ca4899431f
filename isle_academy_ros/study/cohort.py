"""Cohort studies as data: the session plan, the table of scores and its files, the plots.

A cohort study runs N virtual trainees × R practice runs × some scenarios, one
``bringup`` session each (``cohort_cli`` does that). This module is its pure core: no ROS,
no processes. Scores are the sessions' final totals, in points (0..100); skill levels are
the trainee's ``skill.level`` (0.0 novice .. 1.0 expert); runs and trainees count from 1.

>>> plan = plan_sessions([0.2, 1.0], runs=2, scenarios=['wa1'], seed=5)
>>> [(s.trainee, s.run, s.seed) for s in plan]
[(1, 1, 5001001), (2, 1, 5002001), (1, 2, 5001002), (2, 2, 5002002)]
"""
from __future__ import annotations

import csv
import io
import random
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, replace

from isle_academy_ros.input.learning import Learning, learn, uniform_levels
from isle_academy_ros.input.skill import TRAIT_LEVEL_PREFIX, TRAITS
from isle_academy_ros.interfaces import FinalBreakdown, decode

__all__ = ['CohortError', 'SKILLS', 'NOVICE_LEVEL_RANGE', 'MIXED_LEVEL_RANGE', 'MAX_COUNT',
           'PlannedSession', 'skill_levels', 'session_seed', 'plan_sessions',
           'Learnt', 'taught', 'learnt_after', 'trainee_parameters', 'session_record',
           'CohortTable', 'cohort_table', 'cohort_csv', 'cohort_markdown', 'PLOT_SIZE_PX',
           'PLOT_DPI', 'scenario_plot_png']

#: The ``--skill`` presets.
SKILLS = ('novice', 'expert', 'mixed')
#: Novices' levels are drawn uniformly from this closed range.
NOVICE_LEVEL_RANGE = (0.1, 0.3)
#: ``mixed`` spreads the levels evenly over this range, lowest first.
MIXED_LEVEL_RANGE = (0.1, 1.0)
#: Trainees and runs are each fewer than this, so :func:`session_seed` stays one-to-one.
MAX_COUNT = 1000


class CohortError(ValueError):
    """A cohort study that cannot be planned as asked (the message says why)."""


@dataclass(frozen=True)
class PlannedSession:
    """One session of the study: ``trainee`` (1-based) at ``level`` (0..1) does practice
    ``run`` (1-based) of ``scenario``; ``seed`` is its ``skill.seed``. ``learning``: how
    the trainee has changed since its first run (:class:`Learning`); ``trait_levels``:
    (trait, level) pairs its earlier runs taught it (feedback), empty: every trait at
    ``level``."""
    trainee: int
    level: float
    run: int
    scenario: str
    seed: int
    learning: Learning = Learning.FEEDBACK
    trait_levels: tuple[tuple[str, float], ...] = ()

    @property
    def practice_run(self) -> int:
        """The trainee's ``practice.run``: the run itself for the practice formula, else 1
        (the formula left out)."""
        return self.run if self.learning == Learning.PRACTICE else 1

    def levels(self) -> dict[str, float]:
        """Trait → the level this session's trainee has in it."""
        return dict(self.trait_levels) if self.trait_levels else uniform_levels(self.level)


#: What each trainee has learnt on each scenario so far: (trainee, scenario) → trait levels.
Learnt = dict[tuple[int, str], dict[str, float]]


def skill_levels(count: int, skill: str = 'novice', *, seed: int = 0) -> tuple[float, ...]:
    """``count`` trainees' skill levels (0..1, rounded to 0.001) for a ``--skill`` preset:
    ``novice`` draws each from :data:`NOVICE_LEVEL_RANGE` (reproducibly from ``seed``),
    ``expert`` gives 1.0, ``mixed`` spreads them evenly over :data:`MIXED_LEVEL_RANGE`."""
    if not 1 <= count < MAX_COUNT:
        raise CohortError(f'the number of trainees must be in 1..{MAX_COUNT - 1}, not {count}')
    if skill == 'novice':
        rng = random.Random(seed)
        return tuple(round(rng.uniform(*NOVICE_LEVEL_RANGE), 3) for _ in range(count))
    if skill == 'expert':
        return (1.0,) * count
    if skill == 'mixed':
        low, high = MIXED_LEVEL_RANGE
        if count == 1:
            return (round((low + high) / 2, 3),)
        return tuple(round(low + (high - low) * k / (count - 1), 3) for k in range(count))
    raise CohortError(f'unknown skill preset {skill!r}; known: {", ".join(SKILLS)}')


def session_seed(seed: int, trainee: int, run: int) -> int:
    """The ``skill.seed`` of ``trainee``'s ``run``: ``seed·10⁶ + trainee·10³ + run``, so
    every trainee and run of a study gets its own seed and the digits tell which."""
    return seed * MAX_COUNT * MAX_COUNT + trainee * MAX_COUNT + run


def plan_sessions(levels: Sequence[float], runs: int, scenarios: Sequence[str], *,
                  seed: int = 0, learning: Learning = Learning.FEEDBACK
                  ) -> list[PlannedSession]:
    """Every session of the study, run by run: all trainees' run 1 (each trainee through
    every scenario) before anyone's run 2, so a study cut short still has whole runs (and
    a trainee learning from feedback has its previous run's score before the next).
    ``levels``: one skill level (0..1) per trainee."""
    if not 1 <= len(levels) < MAX_COUNT:
        raise CohortError(f'the number of trainees must be in 1..{MAX_COUNT - 1}, '
                          f'not {len(levels)}')
    bad = [level for level in levels if not 0.0 <= level <= 1.0]
    if bad:
        raise CohortError(f'skill levels must be in 0..1, not {bad}')
    if not 1 <= runs < MAX_COUNT:
        raise CohortError(f'the number of runs must be in 1..{MAX_COUNT - 1}, not {runs}')
    if not scenarios:
        raise CohortError('a cohort needs at least one scenario')
    if len(set(scenarios)) != len(scenarios):
        raise CohortError(f'scenarios named twice: {list(scenarios)}')
    return [PlannedSession(trainee, float(level), run, scenario,
                           session_seed(seed, trainee, run), Learning(learning))
            for run in range(1, runs + 1)
            for trainee, level in enumerate(levels, 1)
            for scenario in scenarios]


def taught(session: PlannedSession, learnt: Learnt) -> PlannedSession:
    """``session`` at the trait levels its trainee has learnt on its scenario so far
    (feedback learning, once a run of it has a final breakdown), else as planned."""
    levels = learnt.get((session.trainee, session.scenario))
    if session.learning != Learning.FEEDBACK or levels is None:
        return session
    return replace(session, trait_levels=tuple((name, levels[name]) for name in TRAITS))


def learnt_after(session: PlannedSession, final: Mapping | None, learnt: Learnt) -> None:
    """Keep in ``learnt`` what ``session``'s final breakdown taught its trainee (feedback
    learning; a session without a final teaches nothing)."""
    if session.learning == Learning.FEEDBACK and final is not None:
        learnt[(session.trainee, session.scenario)] = learn(
            session.levels(), decode(FinalBreakdown, final, where='final breakdown'))


def trainee_parameters(session: PlannedSession) -> list[str]:
    """The trainee node's ``NAME:=VALUE`` overrides for ``session`` (bringup's
    ``--trainee-param``). Levels are always written as floats (``1.0``, not ``1``):
    a ``-p`` value that reads as an integer would not fit a float parameter."""
    return [f'skill.level:={float(session.level)!r}',
            f'practice.run:={session.practice_run:d}', f'skill.seed:={session.seed:d}',
            *(f'{TRAIT_LEVEL_PREFIX}{name}:={float(level)!r}'
              for name, level in session.trait_levels)]


def session_record(session: PlannedSession, *, name: str, final: Mapping | None,
                   outcome: str = 'error', exit_code: int | None = None,
                   wall_s: float = 0.0) -> dict:
    """What ``cohort.json`` keeps of one session: the plan, the bringup session ``name``,
    ``state`` and ``total`` (points), the whole final breakdown (``final``, None when none
    came), bringup's ``exit_code`` and the wall time (s) it took. Without a final
    breakdown the state is ``outcome`` (e.g. ``timeout``, ``error``) and the total 0."""
    record = asdict(session)
    record.update(trait_levels=dict(session.trait_levels), session=name,
                  state=final['state'] if final else outcome,
                  total=float(final['total']) if final else 0.0, exit_code=exit_code,
                  wall_s=round(wall_s, 3), final=dict(final) if final else None)
    return record


@dataclass(frozen=True)
class CohortTable:
    """Scores (points) by trainee × run, a column per scenario. ``rows``: (trainee, level,
    run, {scenario: total or None when not run yet}), sorted by trainee then run;
    ``states``: the same cells' session states; ``averages``: {run: {scenario: mean total
    over the trainees who did that run, or None}}."""
    scenarios: tuple[str, ...]
    runs: int
    rows: tuple[tuple[int, float, int, dict], ...]
    states: tuple[dict, ...]
    averages: dict


def cohort_table(records: Sequence[Mapping], scenarios: Sequence[str], levels: Sequence[float],
                 runs: int) -> CohortTable:
    """The table of a study from its session records (:func:`session_record`), whole or
    so far. Every trainee × run has a row; a session that failed or timed out counts as
    its total 0 in the averages, one not run yet is left out of them."""
    cells = {(r['trainee'], r['run'], r['scenario']): r for r in records}
    rows, states = [], []
    for trainee, level in enumerate(levels, 1):
        for run in range(1, runs + 1):
            done = {s: cells.get((trainee, run, s)) for s in scenarios}
            rows.append((trainee, float(level), run,
                         {s: None if r is None else float(r['total']) for s, r in done.items()}))
            states.append({s: None if r is None else r['state'] for s, r in done.items()})
    averages = {}
    for run in range(1, runs + 1):
        averages[run] = {}
        for scenario in scenarios:
            totals = [row[3][scenario] for row in rows
                      if row[2] == run and row[3][scenario] is not None]
            averages[run][scenario] = sum(totals) / len(totals) if totals else None
    return CohortTable(tuple(scenarios), runs, tuple(rows), tuple(states), averages)


def _count(n: int, noun: str) -> str:
    return f'{n} {noun}' + ('' if n == 1 else 's')


def _cell(total: float | None) -> str:
    return '' if total is None else f'{total:.2f}'


def cohort_csv(table: CohortTable) -> str:
    """The table as CSV: ``trainee,level,run,<scenario>...`` (totals in points, empty when
    not run yet), then one ``average`` row per run (its level empty)."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator='\n')
    writer.writerow(['trainee', 'level', 'run', *table.scenarios])
    for trainee, level, run, totals in table.rows:
        writer.writerow([trainee, f'{level:.3f}', run,
                         *(_cell(totals[s]) for s in table.scenarios)])
    for run, means in table.averages.items():
        writer.writerow(['average', '', run, *(_cell(means[s]) for s in table.scenarios)])
    return out.getvalue()


def cohort_markdown(table: CohortTable, titles: Mapping[str, str], *,
                    heading: str = 'Cohort study') -> str:
    """The table in Markdown, a column per scenario (headed by its title), the per-run
    averages in bold below. A session that did not pass shows its state beside its 0."""
    columns = [titles.get(s, s) for s in table.scenarios]
    trainees = len({r[0] for r in table.rows})
    lines = [f'# {heading}', '',
             f'{_count(trainees, "trainee")} × {_count(table.runs, "run")}; scores are '
             'session totals in points (0..100), — where a session has not run.', '',
             '| trainee | level | run | ' + ' | '.join(columns) + ' |',
             '|---:|---:|---:|' + '---:|' * len(columns)]
    for (trainee, level, run, totals), states in zip(table.rows, table.states):
        cells = []
        for s in table.scenarios:
            if totals[s] is None:
                cells.append('—')
            else:
                note = '' if states[s] == 'passed' else f' ({states[s]})'
                cells.append(f'{totals[s]:.2f}{note}')
        lines.append(f'| {trainee} | {level:.3f} | {run} | ' + ' | '.join(cells) + ' |')
    for run, means in table.averages.items():
        cells = ['—' if means[s] is None else f'**{means[s]:.2f}**' for s in table.scenarios]
        lines.append(f'| **average** | | {run} | ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines) + '\n'


#: Plots are this size (px) at :data:`PLOT_DPI`.
PLOT_SIZE_PX = (800, 500)
PLOT_DPI = 100
#: With more trainees than this the legend names only the average.
LEGEND_MAX_TRAINEES = 10


def scenario_plot_png(table: CohortTable, scenario: str, title: str, *,
                      size_px: tuple[int, int] = PLOT_SIZE_PX) -> bytes:
    """One scenario's learning curves as PNG bytes (``size_px`` = width, height): each
    trainee's score per run as a thin line with markers, the per-run average as a thick
    line; x = run 1..R, y = score 0..100 points. Drawn with matplotlib's Agg canvas
    (no display, no pyplot state)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    if scenario not in table.scenarios:
        raise CohortError(f'no scenario {scenario!r} in the table ({list(table.scenarios)})')
    figure = Figure(figsize=(size_px[0] / PLOT_DPI, size_px[1] / PLOT_DPI), dpi=PLOT_DPI)
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    trainees = sorted({row[0] for row in table.rows})
    label_trainees = len(trainees) <= LEGEND_MAX_TRAINEES
    for trainee in trainees:
        points = [(run, totals[scenario]) for t, level, run, totals in table.rows
                  if t == trainee and totals[scenario] is not None]
        if not points:
            continue
        level = next(row[1] for row in table.rows if row[0] == trainee)
        axes.plot(*zip(*points), linewidth=1.0, marker='o', markersize=4, alpha=0.75,
                  clip_on=False,
                  label=f'trainee {trainee} (level {level:.2f})' if label_trainees else None)
    average = [(run, means[scenario]) for run, means in table.averages.items()
               if means[scenario] is not None]
    if average:
        axes.plot(*zip(*average), color='black', linewidth=3.0, marker='s', markersize=7,
                  clip_on=False, label='average', zorder=3)
    axes.set_title(title)
    axes.set_xlabel('run')
    axes.set_ylabel('score (points)')
    axes.set_xlim(0.75, table.runs + 0.25)
    axes.set_xticks(range(1, table.runs + 1))
    axes.set_ylim(0, 100)
    axes.grid(True, alpha=0.3)
    if average:
        axes.legend(loc='lower right', fontsize='small')
    figure.tight_layout()
    out = io.BytesIO()
    figure.savefig(out, format='png', dpi=PLOT_DPI)
    return out.getvalue()

"""The HTML of the reports: one self-contained page per session, one cohort page.

Pages carry their own CSS and inline SVG (:mod:`isle_academy_ros.reports.svg`); no
script, no external resource, so they open offline and print as they look.
"""
from __future__ import annotations

from collections.abc import Sequence
from html import escape

from isle_academy_ros.reports.session_data import SessionData
from isle_academy_ros.reports.svg import line_plot, path_plot, timeline

__all__ = ['session_page', 'cohort_page', 'cohort_row']

_CSS = """
body{font-family:sans-serif;margin:24px;color:#222;max-width:1000px}
h1{font-size:22px;margin-bottom:4px}h2{font-size:17px;margin-top:28px;border-bottom:1px solid #ccc}
table{border-collapse:collapse;margin:8px 0}td,th{border:1px solid #ccc;padding:3px 9px;text-align:left}
th{background:#f0f0f0}td.n{text-align:right;font-variant-numeric:tabular-nums}
.facts td{border:none;padding:1px 12px 1px 0}.total td{font-weight:bold;background:#f6f6f6}
.ok{color:#2a7d2a}.bad{color:#b22}.plots{display:flex;flex-wrap:wrap;gap:12px}
.muted{color:#777;font-size:12px}
"""


def _page(title: str, body: list[str]) -> str:
    return ('<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
            f'<title>{escape(title)}</title><style>{_CSS}</style></head><body>\n'
            + '\n'.join(body) + '\n</body></html>\n')


def _num(value, digits=3) -> str:
    return f'<td class="n">{value + 0.0:.{digits}f}</td>'


def _breakdown_table(final: dict) -> str:
    rows = ['<table><tr><th>metric</th><th>value</th><th>unit</th><th>points</th>'
            '<th>of</th></tr>']
    for m in final['metrics']:
        rows.append(f"<tr><td>{escape(m['name'])}</td>{_num(m['value'])}"
                    f"<td>{escape(m['unit'])}</td>{_num(m['points'], 2)}"
                    f"{_num(m['max_points'], 0)}</tr>")
    for p in final['penalties']:
        rows.append(f"<tr><td>penalty: {escape(p['name'])}</td>"
                    f"<td class=\"n\">{p['count']}</td><td>× {p['points_each']:g}</td>"
                    f"{_num(-p['points'], 2)}<td></td></tr>")
    rows.append(f"<tr><td>efficiency</td><td></td><td></td>"
                f"{_num(final['efficiency_points'], 2)}<td></td></tr>")
    rows.append(f"<tr><td>penalties</td><td></td><td></td>"
                f"{_num(-final['penalty_points'], 2)}<td></td></tr>")
    rows.append(f"<tr class=\"total\"><td>TOTAL</td><td></td><td></td>"
                f"{_num(final['total'], 2)}<td class=\"n\">100</td></tr></table>")
    return ''.join(rows)


def session_page(data: SessionData) -> str:
    """The report of one session."""
    final = data.final
    title = f'{data.name} — {final["title"] if final else data.scenario}'
    body = [f'<h1>{escape(title)}</h1>']
    facts = [('trainee', data.trainee), ('scenario', data.scenario),
             ('started', data.facts.get('start_time', '?')),
             ('recorded', f'{data.duration_s:.1f} s of the run'),
             ('bag', str(data.bag)), ('package version', data.facts.get('package_version', '?'))]
    if final:
        facts.insert(2, ('result', f"{final['state']}, {final['repetitions_completed']}/"
                                   f"{final['repetitions']} repetitions, total "
                                   f"{final['total']:.2f}"))
    body.append('<table class="facts">' + ''.join(
        f'<tr><td>{escape(k)}</td><td>{escape(str(v))}</td></tr>' for k, v in facts) + '</table>')
    for problem in data.problems:
        body.append(f'<p class="bad">bag damage: {escape(problem)}</p>')

    body.append('<h2>Score breakdown</h2>')
    if final:
        body.append(_breakdown_table(final))
        if data.live_final is None:
            body.append('<p class="muted">No live final score in the bag to compare with.</p>')
        elif data.live_final == final:
            body.append('<p class="ok">Recomputed from the bag; identical to the live final '
                        'score recorded in it.</p>')
        else:
            body.append(f'<p class="bad">Recomputed from the bag; the live final score '
                        f'recorded in it differs (live total {data.live_final["total"]:.2f}).</p>')
    else:
        body.append('<p class="bad">The run did not end in this bag: no final score.</p>')

    markers = [(e['elapsed_s'], f"rep {e['repetition']}") for e in data.events
               if e.get('type') == 'repetition_completed' and 'elapsed_s' in e]
    body.append('<h2>Instrument-tip paths</h2><div class="plots">')
    paths = [(arm, xs, [-y for y in ys]) for arm, (_, xs, ys, _) in sorted(data.tips.items())]
    if paths:
        body.append(path_plot(paths, title='tip in the camera view (ECM_tip)',
                              x_label='image right (m)', y_label='image up (m)'))
        body.append(line_plot([(arm, t, z) for arm, (t, _, _, z) in sorted(data.tips.items())],
                              title='tip depth along the view', x_label='time in run (s)',
                              y_label='depth (m)', width=560, height=320, markers=markers))
    else:
        body.append('<p class="muted">No tip poses recorded.</p>')
    body.append('</div>')

    body.append('<h2>Pedal timeline</h2>')
    rows = [(name, intervals) for name, intervals in data.pedals.items() if intervals]
    if rows:
        body.append(timeline(rows, title='pedals pressed (blue) and tapped (orange)',
                             x_label='time in run (s)',
                             x_span=(min(0.0, min(i[0] for _, r in rows for i in r)),
                                     max(data.duration_s, 1e-3))))
        body.append('<table><tr><th>pedal</th><th>presses</th><th>held (s)</th></tr>' + ''.join(
            f'<tr><td>{escape(n)}</td><td class="n">{len(r)}</td>'
            f'{_num(sum(b - a for a, b, _ in r), 1)}</tr>' for n, r in rows) + '</table>')
    else:
        body.append('<p class="muted">No pedal was pressed.</p>')

    body.append('<h2>Instructions followed</h2><table><tr><th>at (s)</th><th>instruction'
                '</th></tr>')
    body.extend(f'<tr>{_num(t, 1)}<td>{escape(text)}</td></tr>' for t, text in data.instructions)
    body.append('</table>')

    body.append('<h2>Events</h2><table><tr><th>at (s)</th><th>event</th><th>repetition</th>'
                '<th>detail</th></tr>')
    timeline_events = [(e.get('elapsed_s', 0.0), e.get('type', '?'), e.get('repetition', ''),
                        e.get('reason') or e.get('body') or '') for e in data.events]
    timeline_events += [(p.get('elapsed_s', 0.0), f"penalty {p.get('penalty')}", '',
                         f"{p.get('instrument')} touched {p.get('body')} "
                         f"(−{p.get('points')})") for p in data.penalties]
    for at, kind, repetition, detail in sorted(timeline_events, key=lambda r: r[0]):
        body.append(f'<tr>{_num(at, 2)}<td>{escape(str(kind))}</td>'
                    f'<td>{escape(str(repetition))}</td><td>{escape(str(detail))}</td></tr>')
    body.append('</table>')
    body.append('<p class="muted">Generated by isle_academy_ros <code>report</code> from the '
                'bag alone.</p>')
    return _page(title, body)


def cohort_row(data: SessionData, page: str) -> tuple:
    """``(trainee, scenario, start time ISO, session name, total, state, page file)``."""
    final = data.final or {}
    return (data.trainee, data.scenario, data.facts.get('start_time', ''), data.name,
            float(final.get('total', 0.0)), final.get('state', 'unfinished'), page)


def cohort_page(rows: Sequence[tuple], title: str = 'Cohort report') -> str:
    """Learning curves (total per run, per trainee) for each scenario, and the run table.
    ``rows`` as :func:`cohort_row` makes them."""
    body = [f'<h1>{escape(title)}</h1>',
            f'<p>{len(rows)} sessions, {len({r[0] for r in rows})} trainees, '
            f'{len({r[1] for r in rows})} scenarios.</p>']
    for scenario in sorted({r[1] for r in rows}):
        runs = sorted((r for r in rows if r[1] == scenario), key=lambda r: (r[2], r[3]))
        series = []
        for trainee in sorted({r[0] for r in runs}):
            mine = [r for r in runs if r[0] == trainee]
            series.append((trainee, [float(k + 1) for k in range(len(mine))],
                           [r[4] for r in mine]))
        body.append(f'<h2>{escape(scenario)}</h2>')
        body.append(line_plot(series, title='total score per run (learning curve)',
                              x_label='run number of the trainee', y_label='total score',
                              points=True))
        body.append('<table><tr><th>trainee</th><th>run</th><th>started</th><th>session</th>'
                    '<th>state</th><th>total</th></tr>')
        counter: dict[str, int] = {}
        for r in runs:
            counter[r[0]] = counter.get(r[0], 0) + 1
            body.append(f'<tr><td>{escape(r[0])}</td><td class="n">{counter[r[0]]}</td>'
                        f'<td>{escape(r[2])}</td><td><a href="{escape(r[6])}">{escape(r[3])}'
                        f'</a></td><td>{escape(r[5])}</td>{_num(r[4], 2)}</tr>')
        body.append('</table>')
    return _page(title, body)

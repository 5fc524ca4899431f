"""Inline SVG plots for the reports, no dependencies: line plots, a 2-D path with equal
axes, and a timeline of pressed intervals. Inputs are plain sequences of floats; text is
escaped. Every function returns one ``<svg>`` element as a string.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from html import escape

__all__ = ['PALETTE', 'line_plot', 'path_plot', 'timeline', 'nice_ticks']

PALETTE = ('#1f77b4', '#d62728', '#2ca02c', '#9467bd', '#ff7f0e', '#17becf', '#8c564b')
_FONT = 'font-family="sans-serif" font-size="11"'


def nice_ticks(low: float, high: float, count: int = 5) -> list[float]:
    """About ``count`` round tick values covering ``[low, high]``."""
    if not (math.isfinite(low) and math.isfinite(high)) or high <= low:
        return [low]
    raw = (high - low) / max(1, count)
    magnitude = 10 ** math.floor(math.log10(raw))
    step = next(m * magnitude for m in (1, 2, 2.5, 5, 10) if m * magnitude >= raw)
    first = math.ceil(low / step) * step
    return [round(first + k * step, 12) for k in range(int((high - first) / step + 1e-9) + 1)]


def _span(values: Sequence[float]) -> tuple[float, float]:
    finite = [v for v in values if math.isfinite(v)]
    if not finite:
        return 0.0, 1.0
    low, high = min(finite), max(finite)
    if high - low < 1e-12:
        low, high = low - 0.5, high + 0.5
    return low, high


class _Frame:
    """Plot area of a ``width`` × ``height`` SVG with margins; maps data to pixels."""

    def __init__(self, width, height, x_span, y_span, left=56, right=12, top=24, bottom=36):
        self.width, self.height = width, height
        self.left, self.top = left, top
        self.w, self.h = width - left - right, height - top - bottom
        self.x0, self.x1 = x_span
        self.y0, self.y1 = y_span

    def x(self, v):
        return self.left + (v - self.x0) / (self.x1 - self.x0) * self.w

    def y(self, v):
        return self.top + self.h - (v - self.y0) / (self.y1 - self.y0) * self.h

    def axes(self, title, x_label, y_label, y_ticks=True):
        parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{self.width}" '
                 f'height="{self.height}" viewBox="0 0 {self.width} {self.height}" {_FONT}>',
                 f'<rect x="{self.left}" y="{self.top}" width="{self.w}" height="{self.h}" '
                 'fill="#fafafa" stroke="#999"/>',
                 f'<text x="{self.left}" y="15" font-weight="bold">{escape(title)}</text>',
                 f'<text x="{self.left + self.w / 2}" y="{self.height - 4}" '
                 f'text-anchor="middle">{escape(x_label)}</text>',
                 f'<text x="12" y="{self.top + self.h / 2}" text-anchor="middle" '
                 f'transform="rotate(-90 12 {self.top + self.h / 2})">{escape(y_label)}</text>']
        for tick in nice_ticks(self.x0, self.x1):
            px = self.x(tick)
            parts.append(f'<line x1="{px:.1f}" y1="{self.top + self.h}" x2="{px:.1f}" '
                         f'y2="{self.top + self.h + 4}" stroke="#666"/>'
                         f'<text x="{px:.1f}" y="{self.top + self.h + 15}" '
                         f'text-anchor="middle">{tick:g}</text>')
        if y_ticks:
            for tick in nice_ticks(self.y0, self.y1):
                py = self.y(tick)
                parts.append(f'<line x1="{self.left}" y1="{py:.1f}" x2="{self.left + self.w}" '
                             f'y2="{py:.1f}" stroke="#e4e4e4"/>'
                             f'<text x="{self.left - 4}" y="{py + 4:.1f}" '
                             f'text-anchor="end">{tick:g}</text>')
        return parts


def _polyline(frame, xs, ys, color, width=1.5):
    points = ' '.join(f'{frame.x(x):.1f},{frame.y(y):.1f}' for x, y in zip(xs, ys)
                      if math.isfinite(x) and math.isfinite(y))
    return (f'<polyline fill="none" stroke="{color}" stroke-width="{width}" '
            f'stroke-linejoin="round" points="{points}"/>')


def _legend(frame, labels):
    parts = []
    for k, (label, color) in enumerate(labels):
        x = frame.left + 8 + 130 * k
        parts.append(f'<rect x="{x}" y="{frame.top + 6}" width="10" height="10" fill="{color}"/>'
                     f'<text x="{x + 14}" y="{frame.top + 15}">{escape(label)}</text>')
    return parts


def line_plot(series: Sequence[tuple[str, Sequence[float], Sequence[float]]], *, title: str,
              x_label: str, y_label: str, width: int = 640, height: int = 240,
              markers: Sequence[tuple[float, str]] = (), points: bool = False) -> str:
    """Lines ``(label, xs, ys)``; vertical ``markers`` ``(x, label)``; dots with ``points``."""
    xs = [x for _, sx, _ in series for x in sx] + [m for m, _ in markers]
    ys = [y for _, _, sy in series for y in sy]
    frame = _Frame(width, height, _span(xs), _span(ys))
    parts = frame.axes(title, x_label, y_label)
    for x, label in markers:
        px = frame.x(x)
        parts.append(f'<line x1="{px:.1f}" y1="{frame.top}" x2="{px:.1f}" '
                     f'y2="{frame.top + frame.h}" stroke="#aaa" stroke-dasharray="3,3"/>'
                     f'<text x="{px + 2:.1f}" y="{frame.top + frame.h - 4}" '
                     f'fill="#777">{escape(label)}</text>')
    labels = []
    for k, (label, sx, sy) in enumerate(series):
        color = PALETTE[k % len(PALETTE)]
        labels.append((label, color))
        parts.append(_polyline(frame, sx, sy, color))
        if points:
            parts.extend(f'<circle cx="{frame.x(x):.1f}" cy="{frame.y(y):.1f}" r="3" '
                         f'fill="{color}"/>' for x, y in zip(sx, sy))
    parts.extend(_legend(frame, labels))
    parts.append('</svg>')
    return ''.join(parts)


def path_plot(paths: Sequence[tuple[str, Sequence[float], Sequence[float]]], *, title: str,
              x_label: str, y_label: str, size: int = 320) -> str:
    """2-D paths ``(label, xs, ys)`` with equal scales on both axes; a dot at each start."""
    x0, x1 = _span([x for _, sx, _ in paths for x in sx])
    y0, y1 = _span([y for _, _, sy in paths for y in sy])
    half = max(x1 - x0, y1 - y0) / 2 * 1.05
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    frame = _Frame(size, size, (cx - half, cx + half), (cy - half, cy + half))
    parts = frame.axes(title, x_label, y_label)
    labels = []
    for k, (label, sx, sy) in enumerate(paths):
        color = PALETTE[k % len(PALETTE)]
        labels.append((label, color))
        parts.append(_polyline(frame, sx, sy, color, 1.2))
        if sx:
            parts.append(f'<circle cx="{frame.x(sx[0]):.1f}" cy="{frame.y(sy[0]):.1f}" r="3.5" '
                         f'fill="{color}"/>')
    parts.extend(_legend(frame, labels))
    parts.append('</svg>')
    return ''.join(parts)


def timeline(rows: Sequence[tuple[str, Sequence[tuple[float, float, str]]]], *, title: str,
             x_label: str, x_span: tuple[float, float], width: int = 640,
             row_height: int = 22) -> str:
    """One row per label; each interval ``(start, end, kind)`` a bar (``kind`` ``pressed``
    or ``tap``); intervals are clipped to ``x_span``."""
    height = 24 + 36 + row_height * max(1, len(rows))
    frame = _Frame(width, height, x_span, (0.0, float(max(1, len(rows)))), left=96)
    parts = frame.axes(title, x_label, '', y_ticks=False)
    colors = {'pressed': PALETTE[0], 'tap': PALETTE[4]}
    for k, (label, intervals) in enumerate(rows):
        top = frame.top + k * row_height
        parts.append(f'<text x="{frame.left - 6}" y="{top + row_height / 2 + 4}" '
                     f'text-anchor="end">{escape(label)}</text>')
        for start, end, kind in intervals:
            a = frame.x(max(start, x_span[0]))
            b = frame.x(min(end, x_span[1]))
            parts.append(f'<rect x="{a:.1f}" y="{top + 4}" width="{max(1.5, b - a):.1f}" '
                         f'height="{row_height - 8}" fill="{colors.get(kind, PALETTE[1])}"/>')
    parts.append('</svg>')
    return ''.join(parts)

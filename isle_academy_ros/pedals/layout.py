"""The foot-pedal block as data: footprints, feet and press heights in the ``console`` frame.

Frame ``console`` (REP-103, metres): origin on the calibrated floor in the middle of the
pedal block's front edge (the edge nearest the seated trainee); x forward, away from the
trainee towards the console; y to the trainee's left; z up. Heights are heights of the
foot's *sole point* (the sole under the ball of the foot) above the calibrated floor.

Loaded once from ``config/pedals.yaml`` (which documents the format) into frozen
dataclasses; the pedal detector and the trainee emulator both use :func:`load_pedal_layout`.

>>> layout = PedalLayout((Pedal('a', 'left', 0.1, 0.1, 0.1, 0.1),
...                       Pedal('b', 'left', 0.1, -0.05, 0.1, 0.1)), 0.07, 0.08)
>>> layout.pedal_at(0.1, 0.12).name
'a'
>>> layout.pedal_at(0.1, 0.03).name      # in the gap: a's footprint is nearer
'a'
>>> layout.pedal_at(1.0, 1.0) is None
True
"""
from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from isle_academy_ros.config import ConfigError, field, load_yaml, number, vector

__all__ = ['FOOT_NAMES', 'REQUIRED_PEDALS', 'ENERGY_PEDALS', 'CONSOLE_FRAME', 'Pedal', 'PedalLayout',
           'load_pedal_layout', 'parse_pedal_layout', 'pedal_topic']

#: The two feet, as used in topic names (``/feet/<foot>/pose``) and in the layout.
FOOT_NAMES = ('left', 'right')

#: Pedals every layout defines (published as ``/footpedals/<name>``).
REQUIRED_PEDALS = ('clutch', 'camera', 'cam_minus', 'cam_plus', 'arm_switch',
                   'coag_left', 'bicoag_left', 'coag', 'bicoag')

#: The energy pedals (right foot): ``*_left`` drive the left instrument, the others the
#: right one; ``coag*`` monopolar, ``bicoag*`` bipolar.
ENERGY_PEDALS = ('coag_left', 'bicoag_left', 'coag', 'bicoag')

#: The frame the layout (and the feet poses the detector reads) are expressed in.
CONSOLE_FRAME = 'console'

#: Names under /footpedals/ that are not pedals (the mini-map topics).
RESERVED_NAMES = ('click', 'minimap')

def pedal_topic(name: str) -> str:
    """The dVRK-style topic of a pedal: ``/footpedals/<name>``."""
    return f'/footpedals/{name}'


_NAME = re.compile(r'[a-z][a-z0-9_]*\Z')


@dataclass(frozen=True)
class Pedal:
    """One pedal: a rectangle in the console frame (m) and its press heights (m).

    ``centre_x_m``, ``centre_y_m``: footprint centre; ``size_x_m``, ``size_y_m``: its
    extent along x and y. ``press_height_m`` < ``release_height_m`` < ``top_height_m``.
    """
    name: str
    foot: str
    centre_x_m: float
    centre_y_m: float
    size_x_m: float
    size_y_m: float
    press_height_m: float = 0.047
    release_height_m: float = 0.055
    top_height_m: float = 0.065

    @property
    def centre(self) -> tuple[float, float]:
        """Footprint centre ``(x, y)`` in the console frame (m)."""
        return self.centre_x_m, self.centre_y_m

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(x_min, x_max, y_min, y_max)`` of the footprint (m)."""
        hx, hy = self.size_x_m / 2.0, self.size_y_m / 2.0
        return (self.centre_x_m - hx, self.centre_x_m + hx,
                self.centre_y_m - hy, self.centre_y_m + hy)

    def contains(self, x: float, y: float) -> bool:
        """Whether the point ``(x, y)`` (m) lies on the footprint (edges included)."""
        x0, x1, y0, y1 = self.bounds
        return x0 <= x <= x1 and y0 <= y <= y1

    def overlap_area(self, x: float, y: float, size_x: float, size_y: float) -> float:
        """Area (m²) shared by the footprint and an axis-aligned rectangle centred at
        ``(x, y)`` with extents ``size_x`` × ``size_y`` (m)."""
        x0, x1, y0, y1 = self.bounds
        dx = min(x1, x + size_x / 2.0) - max(x0, x - size_x / 2.0)
        dy = min(y1, y + size_y / 2.0) - max(y0, y - size_y / 2.0)
        return dx * dy if dx > 0.0 and dy > 0.0 else 0.0

    def distance_to_centre(self, x: float, y: float) -> float:
        """Distance (m) from ``(x, y)`` to the footprint centre."""
        return math.hypot(x - self.centre_x_m, y - self.centre_y_m)

    def rest_point(self) -> tuple[float, float, float]:
        """Where a sole rests on this pedal without pressing it: ``(x, y, z)`` (m)."""
        return self.centre_x_m, self.centre_y_m, self.top_height_m

    def press_point(self, depth_m: float = 0.01) -> tuple[float, float, float]:
        """Where a sole presses this pedal: ``depth_m`` (m) below the press height."""
        return self.centre_x_m, self.centre_y_m, self.press_height_m - depth_m


@dataclass(frozen=True)
class PedalLayout:
    """The pedal block in the console frame (m); see the module docstring for the frame.

    ``sole_patch_x_m`` × ``sole_patch_y_m``: the axis-aligned contact patch around the
    sole point, used by :meth:`pedal_at` when the point itself is over no pedal.
    ``block_depth_m`` / ``block_width_m``: the block spans x in [0, depth] and
    y in [-width/2, width/2]. ``source`` names the file it came from.
    """
    pedals: tuple[Pedal, ...]
    sole_patch_x_m: float = 0.07
    sole_patch_y_m: float = 0.08
    block_depth_m: float = 0.28
    block_width_m: float = 0.64
    source: str = '<memory>'

    @property
    def names(self) -> tuple[str, ...]:
        """Pedal names in file order."""
        return tuple(p.name for p in self.pedals)

    def pedal(self, name: str) -> Pedal:
        """The pedal called ``name`` (``KeyError`` naming the known pedals otherwise)."""
        for p in self.pedals:
            if p.name == name:
                return p
        raise KeyError(f'no pedal {name!r} in {self.source} (pedals: {", ".join(self.names)})')

    def for_foot(self, foot: str) -> tuple[Pedal, ...]:
        """The pedals normally used by ``foot`` ('left' or 'right')."""
        return tuple(p for p in self.pedals if p.foot == foot)

    def pedal_containing(self, x: float, y: float) -> Pedal | None:
        """The pedal whose footprint contains ``(x, y)`` (m), if any (footprints do not
        overlap, so there is at most one)."""
        for p in self.pedals:
            if p.contains(x, y):
                return p
        return None

    def pedal_at(self, x: float, y: float) -> Pedal | None:
        """The pedal a sole point at ``(x, y)`` (console frame, m) stands on.

        The rule: the pedal whose footprint contains the point; else the pedal with the
        largest overlap with the sole patch centred on the point; ties go to the nearest
        centre, then to the earlier pedal of the layout. ``None`` when the patch touches
        no pedal.
        """
        inside = self.pedal_containing(x, y)
        if inside is not None:
            return inside
        best, best_key = None, None
        for index, p in enumerate(self.pedals):
            area = p.overlap_area(x, y, self.sole_patch_x_m, self.sole_patch_y_m)
            if area <= 0.0:
                continue
            key = (-area, p.distance_to_centre(x, y), index)
            if best_key is None or key < best_key:
                best, best_key = p, key
        return best

    def touches(self, pedal: Pedal, x: float, y: float) -> bool:
        """Whether a sole point at ``(x, y)`` still rests on ``pedal`` (point on the
        footprint or patch overlapping it): the x-y hysteresis of a held pedal."""
        return pedal.contains(x, y) or pedal.overlap_area(
            x, y, self.sole_patch_x_m, self.sole_patch_y_m) > 0.0


def load_pedal_layout(path: str | Path) -> PedalLayout:
    """Read and validate a pedal layout YAML (format: ``config/pedals.yaml``).

    Raises :class:`~isle_academy_ros.config.ConfigError` naming the file and the dotted
    field for any problem (missing pedal, bad number, overlapping footprints, ...).
    """
    return parse_pedal_layout(load_yaml(path), source=str(path))


def parse_pedal_layout(data: Any, *, source: str) -> PedalLayout:
    """Validate an already-parsed layout mapping (see :func:`load_pedal_layout`)."""
    if not isinstance(data, Mapping):
        raise ConfigError(f"{source}: field '<root>': expected a mapping, "
                          f'got {type(data).__name__}')
    frame = field(data, 'frame', str, source=source, default=CONSOLE_FRAME)
    if frame != CONSOLE_FRAME:
        raise ConfigError(f"{source}: field 'frame': must be {CONSOLE_FRAME!r}, got {frame!r}")
    block = field(data, 'block', Mapping, source=source)
    depth = number(block, 'depth_m', source=source, prefix='block', minimum=0.05, maximum=2.0)
    width = number(block, 'width_m', source=source, prefix='block', minimum=0.05, maximum=2.0)
    patch_x, patch_y = _pair(data, 'sole_patch_m', source, '', positive=True)
    defaults = field(data, 'defaults', Mapping, source=source, default={})
    default_heights = {key: number(defaults, key, source=source, prefix='defaults',
                                   minimum=0.0, maximum=0.5) if key in defaults else None
                       for key in ('top_height_m', 'press_height_m', 'release_height_m')}
    pedals_data = field(data, 'pedals', Mapping, source=source)
    pedals = tuple(_parse_pedal(name, spec, default_heights, source)
                   for name, spec in pedals_data.items())
    missing = [n for n in REQUIRED_PEDALS if n not in pedals_data]
    if missing:
        raise ConfigError(f"{source}: field 'pedals': missing pedal(s) {', '.join(missing)}")
    for p in pedals:
        x0, x1, y0, y1 = p.bounds
        if x0 < 0.0 or x1 > depth or y0 < -width / 2.0 or y1 > width / 2.0:
            raise ConfigError(
                f"{source}: field 'pedals.{p.name}': footprint x [{x0:.3f}, {x1:.3f}], "
                f'y [{y0:.3f}, {y1:.3f}] leaves the block (x in [0, {depth}], '
                f'|y| <= {width / 2.0})')
    for i, a in enumerate(pedals):
        for b in pedals[i + 1:]:
            if a.overlap_area(b.centre_x_m, b.centre_y_m, b.size_x_m, b.size_y_m) > 0.0:
                raise ConfigError(f"{source}: field 'pedals.{b.name}': footprint overlaps "
                                  f'pedal {a.name!r}')
    return PedalLayout(pedals, patch_x, patch_y, depth, width, source)


def _pair(mapping: Any, name: str, source: str, prefix: str, *,
          positive: bool = False) -> tuple[float, float]:
    return vector(mapping, name, 2, source=source, prefix=prefix, positive=positive)


def _parse_pedal(name: Any, spec: Any, defaults: dict, source: str) -> Pedal:
    prefix = f'pedals.{name}'
    if not isinstance(name, str) or not _NAME.match(name):
        raise ConfigError(f"{source}: field '{prefix}': pedal names are lower_snake_case")
    if name in RESERVED_NAMES:
        raise ConfigError(f"{source}: field '{prefix}': {name!r} is reserved "
                          f"(/footpedals/{name} is not a pedal topic)")
    foot = field(spec, 'foot', str, source=source, prefix=prefix)
    if foot not in FOOT_NAMES:
        raise ConfigError(f"{source}: field '{prefix}.foot': must be one of "
                          f"{', '.join(FOOT_NAMES)}, got {foot!r}")
    cx, cy = _pair(spec, 'centre_m', source, prefix)
    sx, sy = _pair(spec, 'size_m', source, prefix, positive=True)
    heights = {}
    for key, default in defaults.items():
        if key not in spec and default is None:
            raise ConfigError(f"{source}: field '{prefix}.{key}': missing "
                              f"(and no 'defaults.{key}')")
        heights[key] = number(spec, key, source=source, prefix=prefix, default=default,
                              minimum=0.0, maximum=0.5)
    if not heights['press_height_m'] < heights['release_height_m'] < heights['top_height_m']:
        raise ConfigError(
            f"{source}: field '{prefix}': need press_height_m < release_height_m < "
            f"top_height_m, got {heights['press_height_m']}, {heights['release_height_m']}, "
            f"{heights['top_height_m']}")
    return Pedal(name, foot, cx, cy, sx, sy, **heights)

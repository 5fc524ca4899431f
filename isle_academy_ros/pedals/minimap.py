"""The pedal mini-map: a top view of the pedal block with the feet (pure: numpy only).

The trainee cannot see their feet in the headset, so a small picture shows them: every
pedal as a static tile (light grey, **black while pressed**), and one foot icon per foot, a
ring centred on the sole point that moves with the foot and **grows with its height above
the floor** (as if seen by a camera looking down: a lifted foot is nearer and bigger).

Geometry. The picture covers the pedal block (``console`` frame, see
:mod:`isle_academy_ros.pedals.layout`) plus ``margin_m`` on every side, at
``pixels_per_m``. It is drawn as the seated trainee sees the block: the back of the block
(largest x) at the top row, the trainee's left (largest y) at column 0. Positions are in
*block* coordinates (console minus the run-time block offset), so the tiles never move; a
foot outside the view is drawn at the nearest edge. Icon radius (m):
``icon_radius_m * (1 + height / icon_doubling_height_m)`` with the height clamped to
``[0, icon_max_height_m]``: twice the floor size at ``icon_doubling_height_m``.

:meth:`Minimap.scene` gives the same content as data (tiles and icons in the console
frame, m), from which the node builds the equivalent ``visualization_msgs/MarkerArray``;
:func:`encode_png` writes a rendering as a PNG with zlib only (used for docs/minimap.png).
"""
from __future__ import annotations

import struct
import zlib
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from isle_academy_ros.config import ConfigError, number
from isle_academy_ros.pedals.layout import FOOT_NAMES, PedalLayout

__all__ = ['FootView', 'MinimapStyle', 'PedalTile', 'FootIcon', 'MinimapScene', 'Minimap',
           'FLOOR_RGB', 'BLOCK_RGB', 'PEDAL_RGB', 'PEDAL_EDGE_RGB', 'PRESSED_RGB',
           'FOOT_RGB', 'encode_png', 'minimap_style']

FLOOR_RGB = (70, 70, 70)          # around the block
BLOCK_RGB = (110, 110, 110)       # the block's base plate
PEDAL_RGB = (205, 205, 205)       # a released pedal
PEDAL_EDGE_RGB = (150, 150, 150)  # 1-pixel outline of every pedal
PRESSED_RGB = (0, 0, 0)           # a pressed pedal
FOOT_RGB = {'left': (40, 140, 255), 'right': (255, 150, 30)}


@dataclass(frozen=True)
class FootView:
    """Where a foot is for the mini-map: sole point ``(x_m, y_m)`` in block coordinates
    (console frame minus the block offset, m) and ``height_m`` above its calibrated floor."""
    x_m: float
    y_m: float
    height_m: float


@dataclass(frozen=True)
class MinimapStyle:
    """Size and icon scaling of the mini-map (m, px/m)."""
    pixels_per_m: float = 300.0
    margin_m: float = 0.10
    icon_radius_m: float = 0.02
    icon_doubling_height_m: float = 0.10
    icon_max_height_m: float = 0.30
    ring_fraction: float = 0.3      # ring thickness as a fraction of the radius (>= 2 px)

    def icon_radius(self, height_m: float) -> float:
        """Icon radius (m) of a foot ``height_m`` above the floor."""
        h = min(max(float(height_m), 0.0), self.icon_max_height_m)
        return self.icon_radius_m * (1.0 + h / self.icon_doubling_height_m)


def minimap_style(params: Mapping, *, source: str = 'parameters') -> MinimapStyle:
    """A :class:`MinimapStyle` from ``pixels_per_m`` (50..2000); ConfigError names the field."""
    ppm = number(params, 'pixels_per_m', source=source, default=MinimapStyle.pixels_per_m,
                 minimum=50.0, maximum=2000.0)
    return MinimapStyle(pixels_per_m=ppm)


@dataclass(frozen=True)
class PedalTile:
    """A pedal as drawn: footprint centre ``(x_m, y_m)`` and size (m) in the console frame
    (block offset applied), its resting surface ``top_z_m`` and whether it is pressed."""
    name: str
    x_m: float
    y_m: float
    size_x_m: float
    size_y_m: float
    top_z_m: float
    pressed: bool


@dataclass(frozen=True)
class FootIcon:
    """A foot as drawn: sole point in the console frame (m), height above its floor (m),
    icon radius (m) and colour (RGB 0..255)."""
    foot: str
    x_m: float
    y_m: float
    z_m: float
    height_m: float
    radius_m: float
    rgb: tuple[int, int, int]


@dataclass(frozen=True)
class MinimapScene:
    """The mini-map's content as data (console frame); feet without a current pose are
    absent from ``icons`` and listed in ``hidden_feet``."""
    tiles: tuple[PedalTile, ...]
    icons: tuple[FootIcon, ...]
    hidden_feet: tuple[str, ...]


class Minimap:
    """Renders the pedal block of ``layout`` (see the module docstring).

    ``render(pressed, feet)``: ``pressed`` maps pedal names to a value (non-zero =
    pressed; missing = released), ``feet`` maps ``'left'``/``'right'`` to a
    :class:`FootView` or ``None`` (not drawn). Returns an ``(height, width, 3)`` uint8 RGB
    array. The static part (floor, block, released tiles) is drawn once.
    """

    def __init__(self, layout: PedalLayout, style: MinimapStyle = MinimapStyle()) -> None:
        if style.pixels_per_m <= 0.0 or style.margin_m < 0.0:
            raise ConfigError('minimap style: pixels_per_m must be > 0 and margin_m >= 0, '
                              f'got {style.pixels_per_m}, {style.margin_m}')
        self.layout, self.style = layout, style
        m = style.margin_m
        self.x_top_m = layout.block_depth_m + m             # x at the top edge of the image
        self.y_left_m = layout.block_width_m / 2.0 + m      # y at the left edge
        self.height_px = int(round((layout.block_depth_m + 2 * m) * style.pixels_per_m))
        self.width_px = int(round((layout.block_width_m + 2 * m) * style.pixels_per_m))
        rows = np.arange(self.height_px)[:, None]
        cols = np.arange(self.width_px)[None, :]
        # Position (m, block coordinates) of every pixel centre.
        self._x = self.x_top_m - (rows + 0.5) / style.pixels_per_m
        self._y = self.y_left_m - (cols + 0.5) / style.pixels_per_m
        self._tile_masks = {}
        image = np.empty((self.height_px, self.width_px, 3), dtype=np.uint8)
        image[:] = FLOOR_RGB
        image[self._inside(0.0, layout.block_depth_m, -layout.block_width_m / 2.0,
                           layout.block_width_m / 2.0)] = BLOCK_RGB
        edge_m = 1.0 / style.pixels_per_m
        for p in layout.pedals:
            x0, x1, y0, y1 = p.bounds
            tile = self._inside(x0, x1, y0, y1)
            inner = self._inside(x0 + edge_m, x1 - edge_m, y0 + edge_m, y1 - edge_m)
            image[tile] = PEDAL_EDGE_RGB
            image[inner] = PEDAL_RGB
            self._tile_masks[p.name] = inner
        image.setflags(write=False)
        self.background = image

    def _inside(self, x0: float, x1: float, y0: float, y1: float) -> np.ndarray:
        return (self._x >= x0) & (self._x <= x1) & (self._y >= y0) & (self._y <= y1)

    # ----- geometry ---------------------------------------------------------------------
    def pixel_of(self, x_m: float, y_m: float) -> tuple[float, float]:
        """``(row, col)`` (fractional, pixel centres at .5) of the block point ``(x_m, y_m)``,
        clamped to the image."""
        ppm = self.style.pixels_per_m
        row = min(max((self.x_top_m - x_m) * ppm, 0.0), float(self.height_px))
        col = min(max((self.y_left_m - y_m) * ppm, 0.0), float(self.width_px))
        return row, col

    def icon_radius_px(self, height_m: float) -> float:
        """Icon radius (px) of a foot ``height_m`` above the floor."""
        return self.style.icon_radius(height_m) * self.style.pixels_per_m

    # ----- content ----------------------------------------------------------------------
    def scene(self, pressed: Mapping[str, int], feet: Mapping[str, FootView | None],
              block_offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
              floors_m: Mapping[str, float] | None = None) -> MinimapScene:
        """The content in the console frame: tiles shifted by ``block_offset_m``, icons at
        the block position plus the offset, at height ``floor + height`` (``floors_m`` per
        foot, default 0)."""
        ox, oy, oz = block_offset_m
        tiles = tuple(PedalTile(p.name, p.centre_x_m + ox, p.centre_y_m + oy, p.size_x_m,
                                p.size_y_m, p.top_height_m + oz, bool(pressed.get(p.name)))
                      for p in self.layout.pedals)
        icons, hidden = [], []
        for foot in FOOT_NAMES:
            view = feet.get(foot)
            if view is None:
                hidden.append(foot)
                continue
            floor = (floors_m or {}).get(foot, 0.0)
            icons.append(FootIcon(foot, view.x_m + ox, view.y_m + oy, floor + view.height_m,
                                  view.height_m, self.style.icon_radius(view.height_m),
                                  FOOT_RGB[foot]))
        return MinimapScene(tiles, tuple(icons), tuple(hidden))

    def render(self, pressed: Mapping[str, int],
               feet: Mapping[str, FootView | None]) -> np.ndarray:
        """The RGB image (see the class docstring)."""
        image = self.background.copy()
        for name, mask in self._tile_masks.items():
            if pressed.get(name):
                image[mask] = PRESSED_RGB
        for foot in FOOT_NAMES:
            view = feet.get(foot)
            if view is not None:
                self._draw_ring(image, view, FOOT_RGB[foot])
        return image

    def _draw_ring(self, image: np.ndarray, view: FootView, rgb) -> None:
        row, col = self.pixel_of(view.x_m, view.y_m)
        radius = self.icon_radius_px(view.height_m)
        thickness = max(2.0, self.style.ring_fraction * radius)
        r0, r1 = max(0, int(row - radius) - 1), min(self.height_px, int(row + radius) + 2)
        c0, c1 = max(0, int(col - radius) - 1), min(self.width_px, int(col + radius) + 2)
        rr = np.arange(r0, r1)[:, None] + 0.5 - row
        cc = np.arange(c0, c1)[None, :] + 0.5 - col
        distance = np.hypot(rr, cc)
        ring = (distance <= radius) & (distance >= radius - thickness)
        image[r0:r1, c0:c1][ring] = rgb


def encode_png(image: np.ndarray) -> bytes:
    """An 8-bit RGB PNG of ``image`` (``(h, w, 3)`` uint8), written with zlib only."""
    array = np.ascontiguousarray(image, dtype=np.uint8)
    if array.ndim != 3 or array.shape[2] != 3:
        raise ValueError(f'expected an (h, w, 3) RGB image, got shape {array.shape}')
    height, width = array.shape[:2]
    # Each scanline is preceded by filter type 0 (none).
    raw = np.concatenate([np.zeros((height, 1), dtype=np.uint8),
                          array.reshape(height, width * 3)], axis=1).tobytes()

    def chunk(kind: bytes, data: bytes) -> bytes:
        return (struct.pack('>I', len(data)) + kind + data
                + struct.pack('>I', zlib.crc32(kind + data) & 0xFFFFFFFF))
    header = struct.pack('>IIBBBBB', width, height, 8, 2, 0, 0, 0)   # 8-bit truecolour
    return (b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', header)
            + chunk(b'IDAT', zlib.compress(raw, 9)) + chunk(b'IEND', b''))


def documented_example(layout: PedalLayout) -> tuple[dict[str, int], dict[str, FootView]]:
    """The foot state pictured in docs/minimap.png: the left foot holds the clutch down
    (1 cm below its press height), the right foot hovers 12 cm above the ``coag`` pedal."""
    clutch, coag = layout.pedal('clutch'), layout.pedal('coag')
    return ({'clutch': 1},
            {'left': FootView(*clutch.centre, clutch.press_height_m - 0.01),
             'right': FootView(*coag.centre, 0.12)})


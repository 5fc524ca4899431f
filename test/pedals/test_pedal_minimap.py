"""The pedal mini-map renderer, its PNG and the click sound (pure, no ROS)."""
import struct
import wave
import zlib
from pathlib import Path

import numpy as np
import pytest

from isle_academy_ros.config import ConfigError
from isle_academy_ros.pedals import PedalDetector, load_pedal_layout, parse_pedal_layout
from isle_academy_ros.pedals.click_sound import click_samples, write_click_wav
from isle_academy_ros.pedals.make_assets import minimap_png
from isle_academy_ros.pedals.minimap import (FOOT_RGB, PEDAL_RGB, PRESSED_RGB, FootView,
                                             Minimap, MinimapStyle, documented_example,
                                             encode_png, minimap_style)

REPO = Path(__file__).resolve().parents[2]
LAYOUT = load_pedal_layout(REPO / 'config' / 'pedals.yaml')
PPM = MinimapStyle().pixels_per_m           # 300 px/m
MARGIN = MinimapStyle().margin_m            # 0.10 m


def expected_pixel(x, y):
    """Row, col of a block point, worked out by hand: the image starts at the back edge
    plus the margin (x = depth + margin, top row) and at the left edge plus the margin
    (y = width/2 + margin, column 0)."""
    return ((LAYOUT.block_depth_m + MARGIN - x) * PPM,
            (LAYOUT.block_width_m / 2 + MARGIN - y) * PPM)


def colour_at(image, x, y):
    row, col = expected_pixel(x, y)
    return tuple(int(v) for v in image[int(row), int(col)])


def icon_extent(image, foot):
    """Centre (row, col) and half-size (px) of the pixels in ``foot``'s colour."""
    rows, cols = np.nonzero(np.all(image == FOOT_RGB[foot], axis=2))
    assert rows.size, f'no {foot} foot icon drawn'
    return ((rows.min() + rows.max() + 1) / 2, (cols.min() + cols.max() + 1) / 2,
            (rows.max() - rows.min() + 1) / 2, (cols.max() - cols.min() + 1) / 2)


@pytest.fixture(scope='module')
def known_state():
    pressed, feet = documented_example(LAYOUT)
    return Minimap(LAYOUT).render(pressed, feet), feet


def test_the_image_covers_the_block_and_its_margin_at_the_configured_scale(known_state):
    image, _ = known_state
    assert image.shape == (round((0.28 + 2 * MARGIN) * PPM), round((0.64 + 2 * MARGIN) * PPM), 3)
    assert image.dtype == np.uint8


def test_a_pressed_pedal_is_black_and_released_ones_keep_their_colour(known_state):
    image, _ = known_state
    assert colour_at(image, *LAYOUT.pedal('clutch').centre) == PRESSED_RGB
    for name in LAYOUT.names:
        if name != 'clutch':       # coag is under the hovering right foot's ring: still grey
            assert colour_at(image, *LAYOUT.pedal(name).centre) == PEDAL_RGB, name


def test_each_foot_icon_sits_on_its_sole_point_with_the_radius_of_its_height(known_state):
    image, feet = known_state
    for foot in ('left', 'right'):
        view = feet[foot]
        row, col, half_rows, half_cols = icon_extent(image, foot)
        want_row, want_col = expected_pixel(view.x_m, view.y_m)
        radius = 0.02 * (1 + view.height_m / 0.10) * PPM     # 0.02 m, doubled at 10 cm
        assert abs(row - want_row) <= 1.0 and abs(col - want_col) <= 1.0, foot
        assert abs(half_rows - radius) <= 1.0 and abs(half_cols - radius) <= 1.0, foot
    # the hovering right foot (12 cm) is drawn bigger than the pressing left one (3.7 cm)
    assert icon_extent(image, 'right')[2] > icon_extent(image, 'left')[2] + 3


def test_the_icon_moves_with_the_foot_and_a_foot_without_a_pose_is_not_drawn():
    minimap = Minimap(LAYOUT)
    here = minimap.render({}, {'left': FootView(0.10, 0.20, 0.05), 'right': None})
    there = minimap.render({}, {'left': FootView(0.15, 0.10, 0.05), 'right': None})
    (r0, c0, *_), (r1, c1, *_) = icon_extent(here, 'left'), icon_extent(there, 'left')
    assert (r0 - r1, c1 - c0) == pytest.approx((0.05 * PPM, 0.10 * PPM), abs=1.0)  # up, right
    assert not np.all(here == FOOT_RGB['right'], axis=2).any()


def test_a_foot_outside_the_view_is_drawn_at_the_edge():
    image = Minimap(LAYOUT).render({}, {'right': FootView(0.05, -2.0, 0.0)})
    _, col, _, _ = icon_extent(image, 'right')
    assert col > image.shape[1] - 0.02 * PPM - 1


def test_the_scene_gives_the_same_content_in_the_console_frame_with_the_block_offset():
    pressed, feet = documented_example(LAYOUT)
    scene = Minimap(LAYOUT).scene(pressed, feet, (0.0, 0.1, 0.02), {'left': 0.01, 'right': 0.0})
    tiles = {t.name: t for t in scene.tiles}
    assert tiles['clutch'].pressed and not tiles['camera'].pressed
    assert (tiles['clutch'].x_m, tiles['clutch'].y_m) == pytest.approx((0.075, 0.325))
    left = next(i for i in scene.icons if i.foot == 'left')
    assert (left.y_m, left.z_m) == pytest.approx((0.325, 0.01 + 0.037))
    assert left.radius_m == pytest.approx(0.02 * 1.37)


def test_the_detector_reports_feet_in_block_coordinates_above_their_floor():
    detector = PedalDetector(LAYOUT, block_offset_m=(0.0, 0.1, 0.0))
    assert detector.foot_view('left') is None
    detector.update_foot('left', 0.0, 0.1, 0.3, 0.08)
    assert detector.foot_view('left') == FootView(0.1, pytest.approx(0.2), 0.08)
    detector.set_foot_health('left', 0.01, False, 'stuck')
    assert detector.foot_view('left') is None


def decode_png(data):
    assert data[:8] == b'\x89PNG\r\n\x1a\n'
    offset, chunks = 8, {}
    while offset < len(data):
        length, = struct.unpack('>I', data[offset:offset + 4])
        kind, body = data[offset + 4:offset + 8], data[offset + 8:offset + 8 + length]
        crc, = struct.unpack('>I', data[offset + 8 + length:offset + 12 + length])
        assert crc == zlib.crc32(kind + body), kind
        chunks[kind] = chunks.get(kind, b'') + body
        offset += 12 + length
    width, height, depth, colour = struct.unpack('>IIBB', chunks[b'IHDR'][:10])
    assert (depth, colour) == (8, 2)
    rows = np.frombuffer(zlib.decompress(chunks[b'IDAT']), np.uint8).reshape(height, -1)
    assert not rows[:, 0].any()                    # filter type 0 on every scanline
    return rows[:, 1:].reshape(height, width, 3)


def test_the_png_encodes_the_pixels_exactly_and_the_docs_picture_is_current(known_state):
    image, _ = known_state
    np.testing.assert_array_equal(decode_png(encode_png(image)), image)
    committed = (REPO / 'docs' / 'minimap.png').read_bytes()
    assert committed == minimap_png(REPO / 'config' / 'pedals.yaml'), \
        'docs/minimap.png is stale: run python -m isle_academy_ros.pedals.make_assets'


def test_the_click_is_a_few_milliseconds_of_decaying_tone_and_the_shipped_file_is_current(
        tmp_path):
    path = write_click_wav(tmp_path / 'click.wav')
    with wave.open(str(path)) as wav:
        assert (wav.getnchannels(), wav.getsampwidth()) == (1, 2)
        duration_s = wav.getnframes() / wav.getframerate()
        samples = np.frombuffer(wav.readframes(wav.getnframes()), '<i2').astype(float)
    assert 0.005 <= duration_s <= 0.03
    quarter = len(samples) // 4
    assert np.abs(samples[:quarter]).max() > 10 * np.abs(samples[-quarter:]).max()
    assert (REPO / 'sounds' / 'click.wav').read_bytes() == path.read_bytes(), \
        'sounds/click.wav is stale: run python -m isle_academy_ros.pedals.make_assets'


def test_bad_inputs_are_refused_with_the_field_named():
    with pytest.raises(ValueError, match=r'expected an \(h, w, 3\) RGB image'):
        encode_png(np.zeros((4, 4), np.uint8))
    with pytest.raises(ConfigError, match="field 'pixels_per_m'"):
        minimap_style({'pixels_per_m': 5.0}, source='pedal_detector parameters')
    with pytest.raises(ValueError, match='click: need 0 < duration_s'):
        click_samples(duration_s=0.0)
    data = {'block': {'depth_m': 0.3, 'width_m': 0.6}, 'sole_patch_m': [0.07, 0.08],
            'pedals': {'click': {'foot': 'left', 'centre_m': [0.1, 0.1], 'size_m': [0.1, 0.1],
                                 'press_height_m': 0.04, 'release_height_m': 0.05,
                                 'top_height_m': 0.06}}}
    with pytest.raises(ConfigError, match=r"field 'pedals.click': 'click' is reserved"):
        parse_pedal_layout(data, source='pedals.yaml')

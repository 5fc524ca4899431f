"""The pedal layout as data: the shipped config/pedals.yaml and the loader's errors."""
import doctest
from pathlib import Path

import pytest
import yaml

from isle_academy_ros.config import ConfigError
from isle_academy_ros.pedals import REQUIRED_PEDALS, layout as layout_module, load_pedal_layout

SHIPPED = Path(__file__).resolve().parents[2] / 'config' / 'pedals.yaml'


@pytest.fixture
def layout():
    return load_pedal_layout(SHIPPED)


def write_layout(tmp_path, edit):
    """A copy of the shipped layout changed by ``edit(data)``, written to tmp_path."""
    data = yaml.safe_load(SHIPPED.read_text())
    edit(data)
    path = tmp_path / 'pedals.yaml'
    path.write_text(yaml.safe_dump(data))
    return path


def test_the_shipped_layout_defines_every_dvrk_style_pedal(layout):
    assert set(layout.names) == set(REQUIRED_PEDALS)


def test_left_foot_pedals_lie_left_and_right_foot_pedals_right(layout):
    assert {p.name for p in layout.for_foot('left')} == {
        'clutch', 'camera', 'cam_minus', 'cam_plus', 'arm_switch'}
    assert all(p.bounds[2] > 0.0 for p in layout.for_foot('left'))
    assert all(p.bounds[3] < 0.0 for p in layout.for_foot('right'))
    assert all(p.bounds[0] > 0.0 for p in layout.pedals)    # in front of the front edge


def test_a_foot_resting_on_a_pedal_is_released_and_two_cm_down_presses_it(layout):
    for p in layout.pedals:
        assert 0.05 <= p.top_height_m <= 0.08
        assert p.top_height_m > p.release_height_m > p.press_height_m
        assert p.top_height_m - 0.02 < p.press_height_m < p.top_height_m - 0.01
        assert p.press_point()[2] < p.press_height_m < p.rest_point()[2]


def test_pedal_at_a_pedal_centre_is_that_pedal(layout):
    for p in layout.pedals:
        assert layout.pedal_at(*p.centre) is p


def test_pedal_at_a_point_in_a_gap_picks_the_pedal_with_the_larger_overlap(layout):
    clutch, camera = layout.pedal('clutch'), layout.pedal('camera')
    gap_low, gap_high = camera.bounds[3], clutch.bounds[2]      # camera below, clutch above
    assert layout.pedal_containing(0.075, (gap_low + gap_high) / 2) is None
    assert layout.pedal_at(0.075, gap_high - 0.002).name == 'clutch'
    assert layout.pedal_at(0.075, gap_low + 0.002).name == 'camera'


def test_pedal_at_far_from_the_block_is_none(layout):
    assert layout.pedal_at(-0.3, 0.0) is None


def test_an_unknown_pedal_name_is_a_key_error_listing_the_pedals(layout):
    with pytest.raises(KeyError, match='no pedal .*clutch, camera'):
        layout.pedal('throttle')


def test_a_bad_pedal_size_names_the_file_and_the_field(tmp_path):
    path = write_layout(tmp_path, lambda d: d['pedals']['clutch'].update(size_m=[0.1, -0.1]))
    with pytest.raises(ConfigError, match=r"pedals\.yaml: field 'pedals\.clutch\.size_m'"):
        load_pedal_layout(path)


def test_a_missing_pedal_is_named(tmp_path):
    path = write_layout(tmp_path, lambda d: d['pedals'].pop('cam_plus'))
    with pytest.raises(ConfigError, match=r"field 'pedals': missing pedal\(s\) cam_plus"):
        load_pedal_layout(path)


def test_overlapping_footprints_are_refused(tmp_path):
    path = write_layout(tmp_path,
                        lambda d: d['pedals']['camera'].update(centre_m=[0.075, 0.20]))
    with pytest.raises(ConfigError, match=r"field 'pedals\.\w+': footprint overlaps"):
        load_pedal_layout(path)


def test_a_press_height_above_the_release_height_is_refused(tmp_path):
    path = write_layout(tmp_path, lambda d: d['pedals']['coag'].update(press_height_m=0.06))
    with pytest.raises(ConfigError, match=r"field 'pedals\.coag': need press_height_m <"):
        load_pedal_layout(path)


def test_a_foot_name_other_than_left_or_right_is_refused(tmp_path):
    path = write_layout(tmp_path, lambda d: d['pedals']['coag'].update(foot='middle'))
    with pytest.raises(ConfigError, match=r"field 'pedals\.coag\.foot': must be one of"):
        load_pedal_layout(path)


def test_a_pedal_outside_the_block_is_refused(tmp_path):
    path = write_layout(tmp_path, lambda d: d['pedals']['clutch'].update(centre_m=[0.075, 0.4]))
    with pytest.raises(ConfigError, match=r"field 'pedals\.clutch': footprint .* leaves"):
        load_pedal_layout(path)


def test_a_missing_file_is_named(tmp_path):
    with pytest.raises(ConfigError, match='nowhere.yaml: cannot read'):
        load_pedal_layout(tmp_path / 'nowhere.yaml')


def test_the_layout_docstring_examples_run():
    result = doctest.testmod(layout_module)
    assert result.attempted > 0 and result.failed == 0

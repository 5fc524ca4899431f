"""Pedal detection on synthetic 90 Hz foot trajectories (times and positions passed in)."""
import math
from pathlib import Path

import numpy as np
import pytest

from isle_academy_ros.config import ConfigError
from isle_academy_ros.pedals import (CalibrationError, DetectorConfig, PedalDetector,
                                     PedalValue, detector_config, load_pedal_layout)

LAYOUT = load_pedal_layout(Path(__file__).resolve().parents[2] / 'config' / 'pedals.yaml')
CLUTCH = LAYOUT.pedal('clutch')
DT = 1.0 / 90.0


class Run:
    """Drives a detector with samples at 90 Hz and collects every event."""

    def __init__(self, **config):
        self.detector = PedalDetector(LAYOUT, DetectorConfig(**config))
        self.t = 0.0
        self.events = []

    def hold(self, foot, xyz, duration_s):
        self.path(foot, lambda s: xyz, duration_s)

    def path(self, foot, position_at, duration_s):
        """Samples of ``position_at(s)`` (s from the start of this path) for duration_s."""
        start = self.t
        while self.t - start < duration_s - 1e-9:
            self.events += self.detector.update_foot(foot, self.t, *position_at(self.t - start))
            self.events += self.detector.tick(self.t)
            self.t += DT

    def values(self, pedal=None):
        return [int(e.value) for e in self.events if pedal is None or e.pedal == pedal]


def on(pedal, z):
    x, y = LAYOUT.pedal(pedal).centre
    return (x, y, z)


def test_pressing_holding_and_releasing_the_clutch_gives_one_then_zero():
    run = Run()
    run.hold('left', on('clutch', CLUTCH.top_height_m), 0.5)
    assert run.events == []
    run.hold('left', on('clutch', CLUTCH.press_height_m - 0.01), 2.0)
    assert run.values() == [1]
    assert run.detector.values()['clutch'] == 1
    assert run.detector.held_by('left') == 'clutch'
    run.hold('left', on('clutch', CLUTCH.top_height_m), 0.5)
    assert run.values() == [1, 0]
    assert {e.pedal for e in run.events} == {'clutch'}
    assert run.detector.values()['clutch'] == 0


def test_a_press_counts_only_after_the_debounce_time():
    run = Run(debounce_s=0.05)
    run.hold('left', on('clutch', 0.03), 0.04)
    assert run.events == []
    run.hold('left', on('clutch', 0.03), 0.03)
    assert run.values() == [1]
    assert run.events[0].t_s >= 0.05


def test_hovering_just_above_the_press_height_never_presses():
    run = Run()
    run.hold('left', on('clutch', CLUTCH.press_height_m + 0.002), 3.0)
    assert run.events == []


def test_jitter_around_the_press_height_presses_once_without_chatter():
    rng = np.random.default_rng(7)
    noise = rng.uniform(-0.004, 0.004, size=1000)
    heights = [CLUTCH.press_height_m + 0.002 * math.sin(40.0 * i * DT) + noise[i]
               for i in range(len(noise))]
    assert min(heights) < CLUTCH.press_height_m < max(heights) < CLUTCH.release_height_m
    run = Run()
    x, y = CLUTCH.centre
    run.path('left', lambda s: (x, y, heights[round(s / DT)]), len(heights) * DT)
    assert run.values() == [1]            # pressed once, held through the jitter
    run.hold('left', on('clutch', CLUTCH.top_height_m), 0.3)
    assert run.values() == [1, 0]


def test_a_quick_tap_gives_one_then_two_then_zero():
    run = Run(tap_window_s=0.3)
    run.hold('left', on('clutch', 0.03), 0.15)
    run.hold('left', on('clutch', 0.08), 0.2)
    assert run.values() == [1, 2, 0]
    assert run.detector.values()['clutch'] == 0


def test_a_press_longer_than_the_tap_window_is_no_tap():
    run = Run(tap_window_s=0.3)
    run.hold('left', on('clutch', 0.03), 0.5)
    run.hold('left', on('clutch', 0.08), 0.2)
    assert run.values() == [1, 0]


def test_a_foot_straddling_two_pedals_presses_only_the_one_it_overlaps_most():
    clutch, camera = LAYOUT.pedal('clutch'), LAYOUT.pedal('camera')
    y = clutch.bounds[2] - 0.003          # in the gap, 3 mm from the clutch edge
    assert camera.bounds[3] < y < clutch.bounds[2]
    run = Run()
    run.hold('left', (0.075, y, 0.03), 0.5)
    assert [(e.pedal, int(e.value)) for e in run.events] == [('clutch', 1)]


def test_a_foot_exactly_between_two_pedals_presses_the_one_listed_first():
    minus, plus = LAYOUT.pedal('cam_minus'), LAYOUT.pedal('cam_plus')
    y = (minus.bounds[2] + plus.bounds[3]) / 2.0
    run = Run()
    run.hold('left', (minus.centre_x_m, y, 0.03), 0.5)
    assert [e.pedal for e in run.events] == ['cam_minus']


def test_a_pressing_foot_that_slides_onto_another_pedal_releases_the_first_then_presses():
    run = Run()
    run.hold('left', on('clutch', 0.03), 0.5)
    run.hold('left', on('camera', 0.03), 0.5)
    assert [(e.pedal, int(e.value)) for e in run.events] == [
        ('clutch', 1), ('clutch', 0), ('camera', 1)]


def test_losing_the_tracker_while_pressing_releases_after_the_foot_timeout():
    run = Run(foot_timeout_s=0.2)
    run.hold('left', on('clutch', 0.03), 0.1)       # short: a deliberate lift would tap
    last = run.t - DT
    assert run.detector.tick(last + 0.15) == []
    events = run.detector.tick(last + 0.25)
    assert [int(e.value) for e in events] == [0]    # released, never a quick tap
    assert 'no left foot pose' in events[0].reason


def test_a_stuck_report_releases_at_once_and_ignores_poses_until_usable_again():
    run = Run()
    run.hold('left', on('clutch', 0.03), 0.5)
    events = run.detector.set_foot_health('left', run.t, False, 'stuck: position frozen')
    assert [int(e.value) for e in events] == [0]
    assert 'stuck' in events[0].reason
    run.events += events
    run.hold('left', on('clutch', 0.03), 0.5)
    assert run.values() == [1, 0]
    run.detector.set_foot_health('left', run.t, True)
    run.hold('left', on('clutch', 0.03), 0.5)
    assert run.values() == [1, 0, 1]


def test_a_pedal_held_by_both_feet_is_released_when_the_last_foot_leaves():
    detector = PedalDetector(LAYOUT, DetectorConfig(debounce_s=0.0))
    assert [int(e.value) for e in detector.update_foot('left', 0.0, *on('coag', 0.03))] == [1]
    assert detector.update_foot('right', 0.1, *on('coag', 0.03)) == []
    assert detector.update_foot('left', 0.5, *on('coag', 0.08)) == []
    assert [int(e.value) for e in detector.update_foot('right', 0.6, *on('coag', 0.08))] == [0]


def test_a_calibrated_floor_raises_every_press_height():
    detector = PedalDetector(LAYOUT, DetectorConfig(debounce_s=0.0))
    detector.update_foot('left', 0.0, -0.2, 0.2, 0.02)
    detector.update_foot('right', 0.0, -0.2, -0.2, 0.01)
    assert detector.calibrate_floor(0.05) == {'left': 0.02, 'right': 0.01}
    uncalibrated = PedalDetector(LAYOUT, DetectorConfig(debounce_s=0.0))
    assert uncalibrated.update_foot('left', 0.1, *on('clutch', 0.06)) == []
    assert detector.update_foot('left', 0.1, *on('clutch', 0.085)) == []   # rests on the top
    assert [int(e.value) for e in detector.update_foot('left', 0.2, *on('clutch', 0.06))] == [1]


def test_calibrating_without_a_current_pose_of_both_feet_is_refused():
    detector = PedalDetector(LAYOUT)
    detector.update_foot('left', 0.0, -0.2, 0.2, 0.0)
    with pytest.raises(CalibrationError, match='right foot: no current pose'):
        detector.calibrate_floor(0.05)


def test_calibrating_with_a_foot_on_a_pedal_is_refused():
    detector = PedalDetector(LAYOUT)
    detector.update_foot('left', 0.0, *on('clutch', CLUTCH.top_height_m))
    detector.update_foot('right', 0.0, -0.2, -0.4, 0.0)
    with pytest.raises(CalibrationError, match='left foot sole at z = 0.065 m'):
        detector.calibrate_floor(0.05)
    assert detector.floor('left') == 0.0


def test_moving_the_pedal_block_moves_where_a_press_lands():
    detector = PedalDetector(LAYOUT, DetectorConfig(debounce_s=0.0))
    detector.set_block_offset(0.0, 0.1, 0.0)
    x, y, _ = on('camera', 0.0)
    events = detector.update_foot('left', 0.0, x, y + 0.1, 0.03)
    assert [(e.pedal, int(e.value)) for e in events] == [('camera', 1)]


def test_every_pedal_value_is_released_before_any_sample():
    assert set(PedalDetector(LAYOUT).values().values()) == {int(PedalValue.RELEASED)}


def test_a_sample_older_than_the_previous_one_is_refused():
    detector = PedalDetector(LAYOUT)
    detector.update_foot('left', 1.0, 0.0, 0.0, 0.1)
    with pytest.raises(ValueError, match='older than the previous one'):
        detector.update_foot('left', 0.5, 0.0, 0.0, 0.1)


def test_an_unknown_foot_is_refused():
    with pytest.raises(ValueError, match="unknown foot 'middle'"):
        PedalDetector(LAYOUT).update_foot('middle', 0.0, 0.0, 0.0, 0.0)


def test_a_foot_timeout_not_longer_than_the_debounce_is_a_config_error():
    with pytest.raises(ConfigError, match="field 'foot_timeout_s': must be longer than"):
        detector_config({'debounce_s': 0.2, 'foot_timeout_s': 0.1})


def test_a_negative_debounce_is_a_config_error():
    with pytest.raises(ConfigError, match="field 'debounce_s': must be >= 0"):
        detector_config({'debounce_s': -0.01})

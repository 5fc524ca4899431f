"""Foot-tracker health (missing, lost, stuck, rejected) and the vr_world → console geometry."""
import math
from pathlib import Path

import numpy as np
import pytest

from isle_academy_ros.config import ConfigError
from isle_academy_ros.geometry import rot_z, transform
from isle_academy_ros.pedals import (ConsolePlacement, FeetTrackersConfig, FootFrames, Level,
                                     RejectedSample, SoleOffset, TrackerMonitor, TrackerState,
                                     feet_trackers_config, load_feet_trackers_config)

IDENTITY = (0.0, 0.0, 0.0, 1.0)
DT = 1.0 / 90.0


def monitor():
    return TrackerMonitor('left', 'tracker_left_foot', timeout_s=0.25, stuck_timeout_s=0.5)


def feed(m, t0, duration_s, position, quaternion=IDENTITY):
    """Identical samples at 90 Hz; return the time after the last one and the rejections."""
    t, rejected = t0, []
    while t - t0 < duration_s:
        try:
            m.update(t, 'vr_world', position, quaternion)
        except RejectedSample as err:
            rejected.append(str(err))
        t += DT
    return t, rejected


def test_a_tracker_never_seen_is_missing():
    h = monitor().health(10.0)
    assert (h.state, h.level, h.last_seen_age_s) == (TrackerState.MISSING, Level.ERROR, None)
    assert 'tracker_left_foot' in h.reason


def test_a_moving_tracker_is_ok():
    m = monitor()
    for i in range(90):
        m.update(i * DT, 'vr_world', (0.5, 0.1, 0.07 + 1e-5 * i), IDENTITY)
    h = m.health(90 * DT)
    assert (h.state, h.level, h.accepted, h.rejected) == (TrackerState.OK, Level.OK, 90, 0)


def test_a_tracker_silent_for_longer_than_the_timeout_is_lost():
    m = monitor()
    m.update(1.0, 'vr_world', (0.5, 0.1, 0.07), IDENTITY)
    assert m.health(1.2).state is TrackerState.OK
    h = m.health(1.3)
    assert (h.state, h.level) == (TrackerState.LOST, Level.ERROR)
    assert h.last_seen_age_s == pytest.approx(0.3)


def test_a_position_frozen_bit_identical_beyond_the_stuck_timeout_is_stuck():
    m = monitor()
    t, rejected = feed(m, 0.0, 0.45, (0.5, 0.1, 0.07))
    assert rejected == [] and m.health(t).state is TrackerState.OK
    t, _ = feed(m, t, 0.1, (0.5, 0.1, 0.07))
    with pytest.raises(RejectedSample, match=r'stuck: position frozen for 0\.\d+ s'):
        m.update(t, 'vr_world', (0.5, 0.1, 0.07), (0.0, 0.0, 0.1, math.sqrt(0.99)))
    h = m.health(t)
    assert (h.state, h.level) == (TrackerState.STUCK, Level.ERROR)


def test_a_stuck_tracker_recovers_when_its_position_moves_again():
    m = monitor()
    t, _ = feed(m, 0.0, 0.7, (0.5, 0.1, 0.07))
    assert m.health(t).state is TrackerState.STUCK
    m.update(t, 'vr_world', (0.5, 0.1, 0.0701), IDENTITY)
    assert m.health(t).state is TrackerState.OK


def test_a_missing_position_with_a_valid_rotation_becomes_stuck_after_the_stuck_timeout():
    m = monitor()
    m.update(0.0, 'vr_world', (0.5, 0.1, 0.07), IDENTITY)
    t, rejected = feed(m, DT, 0.3, (math.nan, math.nan, math.nan))
    assert rejected and all('position missing' in r for r in rejected)
    assert m.health(t).state is TrackerState.REJECTED
    t, rejected = feed(m, t, 0.3, (0.0, 0.0, 0.0))    # what VR runtimes send when untracked
    assert rejected[-1].startswith('stuck: position missing')
    assert m.health(t).state is TrackerState.STUCK


def test_a_nan_quaternion_is_rejected_with_the_reason():
    m = monitor()
    with pytest.raises(RejectedSample, match='bad orientation: quaternion must be 4 finite'):
        m.update(0.0, 'vr_world', (0.5, 0.1, 0.07), (0.0, math.nan, 0.0, 1.0))
    h = m.health(0.0)
    assert (h.state, h.rejected) == (TrackerState.REJECTED, 1)
    assert 'quaternion' in h.reason


def test_a_non_unit_quaternion_is_rejected_not_normalised():
    with pytest.raises(RejectedSample, match='quaternion is not unit: norm 2'):
        monitor().update(0.0, 'vr_world', (0.5, 0.1, 0.07), (0.0, 0.0, 0.0, 2.0))


def test_a_sample_in_another_frame_is_rejected():
    with pytest.raises(RejectedSample, match="frame 'map' is not 'vr_world'"):
        monitor().update(0.0, 'map', (0.5, 0.1, 0.07), IDENTITY)


def test_an_occasional_rejection_between_good_samples_is_only_a_warning():
    m = monitor()
    m.update(0.0, 'vr_world', (0.5, 0.1, 0.07), IDENTITY)
    with pytest.raises(RejectedSample):
        m.update(DT, 'vr_world', (0.5, 0.1, 0.07), (0.0, 0.0, 0.0, 0.0))
    assert m.health(DT).level is Level.WARN


def test_the_sole_pose_in_the_console_frame_applies_placement_and_offset():
    frames = FootFrames(ConsolePlacement(0.45, 0.0, 0.0, 0.0), SoleOffset((0.08, 0.0, -0.07)))
    T = frames.sole_in_console(transform(None, [0.55, 0.2, 0.07]))
    np.testing.assert_allclose(T[:3, 3], [0.18, 0.2, 0.0], atol=1e-12)


def test_a_yawed_console_turns_vr_world_directions_into_console_directions():
    frames = FootFrames(ConsolePlacement(1.0, 2.0, 0.1, math.pi / 2), SoleOffset())
    T = frames.sole_in_console(transform(rot_z(math.pi / 2), [1.0, 2.5, 0.15]))
    np.testing.assert_allclose(T[:3, 3], [0.5, 0.0, 0.05], atol=1e-12)   # vr +y = console +x
    np.testing.assert_allclose(T[:3, :3], np.eye(3), atol=1e-12)


def test_tracker_in_vr_inverts_sole_in_console():
    frames = FootFrames(ConsolePlacement(0.3, -0.2, 0.05, 0.4),
                        SoleOffset((0.08, 0.01, -0.07), (0.1, -0.2, 0.3)))
    T_console_sole = transform(rot_z(0.2), [0.075, 0.225, 0.03])
    back = frames.sole_in_console(frames.tracker_in_vr(T_console_sole))
    np.testing.assert_allclose(back, T_console_sole, atol=1e-12)


def test_the_shipped_feet_trackers_yaml_matches_the_defaults():
    path = Path(__file__).resolve().parents[2] / 'config' / 'feet_trackers.yaml'
    assert load_feet_trackers_config(path) == FeetTrackersConfig()


def test_both_feet_bound_to_one_tracker_is_a_config_error():
    with pytest.raises(ConfigError, match="field 'right_tracker_id': both feet are bound"):
        feet_trackers_config({'left_tracker_id': 't', 'right_tracker_id': 't'})


def test_a_console_pose_of_the_wrong_length_is_a_config_error():
    with pytest.raises(ConfigError, match="field 'console_pose_xyz_yaw': expected 4 finite"):
        feet_trackers_config({'console_pose_xyz_yaw': [0.0, 0.0, 0.0]})


def test_a_tracker_id_that_cannot_be_a_topic_name_is_a_config_error():
    with pytest.raises(ConfigError, match="field 'left_tracker_id': 'left foot' is not"):
        feet_trackers_config({'left_tracker_id': 'left foot'})

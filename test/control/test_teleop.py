"""Teleoperation: the paper's mapping, clutch re-anchoring without jumps, jaw mapping."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from isle_academy_ros.control.teleop import CLUTCHED, DISABLED, FOLLOWING, TeleopConfig, \
    TeleopPair, gripper_to_jaw
from isle_academy_ros.geometry import rot_x, rot_z, so3_exp, transform

vectors = st.lists(st.floats(-0.3, 0.3), min_size=3, max_size=3).map(np.array)


def pose(p, R=None):
    return transform(np.eye(3) if R is None else R, p)


def engaged(scale=0.2):
    pair = TeleopPair(TeleopConfig(scale=scale))
    master0 = pose([0.3, -0.1, -0.2], rot_z(0.3))
    instrument0 = pose([0.01, 0.02, 0.15], rot_x(0.5))
    pair.engage(master0, instrument0)
    return pair, master0, instrument0


@settings(max_examples=60, deadline=None)
@given(vectors, vectors)
def test_position_follows_the_scaled_master_displacement(delta, rotvec):
    pair, master0, instrument0 = engaged()
    master = pose(master0[:3, 3] + delta, so3_exp(rotvec) @ master0[:3, :3])
    desired = pair.update(master)
    np.testing.assert_allclose(desired[:3, 3], instrument0[:3, 3] + 0.2 * delta, atol=1e-12)
    expected_R = master[:3, :3] @ master0[:3, :3].T @ instrument0[:3, :3]
    np.testing.assert_allclose(desired[:3, :3], expected_R, atol=1e-12)


def test_clutch_holds_the_instrument_and_release_re_anchors_without_a_jump():
    pair, master0, _ = engaged()
    moved = pose(master0[:3, 3] + [0.05, 0, 0], master0[:3, :3])
    before = pair.update(moved).copy()
    pair.set_clutch(True, moved)
    assert pair.state == CLUTCHED and pair.update(pose([9, 9, 9])) is None
    recentred = pose(master0[:3, 3] - [0.1, 0.0, 0.0], rot_z(1.0))  # hand moved, turned
    pair.set_clutch(False, recentred)
    assert pair.state == FOLLOWING
    np.testing.assert_allclose(pair.update(recentred), before, atol=1e-12)
    further = pose(recentred[:3, 3] + [0.0, 0.05, 0.0], recentred[:3, :3])
    np.testing.assert_allclose(pair.update(further)[:3, 3], before[:3, 3] + [0, 0.01, 0],
                               atol=1e-12)


def test_changing_the_scale_keeps_the_instrument_in_place():
    pair, master0, _ = engaged()
    moved = pose(master0[:3, 3] + [0.05, 0, 0], master0[:3, :3])
    before = pair.update(moved).copy()
    pair.set_scale(0.4, moved)
    np.testing.assert_allclose(pair.update(moved), before, atol=1e-12)
    step = pose(moved[:3, 3] + [0.01, 0, 0], moved[:3, :3])
    assert pair.update(step)[0, 3] - before[0, 3] == pytest.approx(0.004)


def test_a_disabled_pair_ignores_the_clutch_and_gives_no_pose():
    pair = TeleopPair(TeleopConfig())
    pair.set_clutch(False, pose([0, 0, 0]))
    assert pair.state == DISABLED and pair.update(pose([0, 0, 0])) is None


def test_gripper_maps_linearly_and_the_jaw_is_rate_limited():
    config = TeleopConfig()
    assert gripper_to_jaw(0.0, config) == config.jaw_closed_rad
    assert gripper_to_jaw(math.radians(60), config) == pytest.approx(config.jaw_open_rad)
    assert gripper_to_jaw(5.0, config) == pytest.approx(config.jaw_open_rad)
    pair = TeleopPair(config)
    assert pair.jaw(0.0, 0.01) == config.jaw_closed_rad
    opened = pair.jaw(math.radians(60), 0.1)
    assert opened == pytest.approx(config.jaw_closed_rad + config.jaw_rate_rad_s * 0.1)


def test_scale_outside_its_range_is_refused():
    with pytest.raises(ValueError, match=r'teleop scale must be in \(0, 1\]'):
        TeleopConfig(scale=0.0)

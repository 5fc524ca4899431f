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


def test_scale_presets_and_numbers_resolve_and_bad_ones_are_refused():
    from isle_academy_ros.control.teleop import resolve_scale
    assert resolve_scale('fine') == 0.1 and resolve_scale('quick') == 0.4
    assert resolve_scale(0.3) == 0.3
    with pytest.raises(ValueError, match=r"unknown scale preset 'slow'"):
        resolve_scale('slow')
    with pytest.raises(ValueError, match=r'teleop scale must be in \(0, 1\]'):
        resolve_scale(1.5)


def test_the_master_is_clamped_to_the_console_workspace_and_the_limit_reported():
    from isle_academy_ros.control.teleop import WorkspaceLimits
    limits = WorkspaceLimits((0.0, -0.1, -0.1), (0.5, 0.1, 0.1))
    inside, limited = limits.clamp(pose([0.2, 0.0, 0.0]))
    assert not limited and inside[0, 3] == 0.2
    outside, limited = limits.clamp(pose([0.2, 0.3, -0.5], rot_z(0.2)))
    assert limited
    np.testing.assert_allclose(outside[:3, 3], [0.2, 0.1, -0.1])
    np.testing.assert_allclose(outside[:3, :3], rot_z(0.2))
    with pytest.raises(ValueError, match='3 lower values below 3 upper'):
        WorkspaceLimits((0.0, 0.0, 0.0), (0.0, 1.0, 1.0))


def _ecm_view(q_ecm):
    """camera_view in the ECM base for ECM joints ``q_ecm`` (0° scope)."""
    from isle_academy_ros.robot.kinematics import ECM_CHAIN, forward_kinematics
    from isle_academy_ros.geometry.frames import T_TIP_VIEW
    return forward_kinematics(ECM_CHAIN, np.asarray(q_ecm, float)) @ T_TIP_VIEW


@pytest.mark.parametrize('q_ecm', [[0.0, 0.0, 0.1, 0.0], [0.6, -0.4, 0.12, 0.0],
                                   [-0.5, 0.3, 0.08, 1.2], [0.2, 0.5, 0.1, -1.5]])
def test_turning_the_camera_does_not_make_right_go_left(q_ecm):
    # The instrument target is computed in the current camera view, so a master moving
    # right (−y in HRSV) moves the instrument right in the image whatever the ECM pose.
    view = _ecm_view(q_ecm)
    pair = TeleopPair(TeleopConfig(scale=0.2))
    master0 = pose([0.35, -0.12, -0.25])
    instrument_world = pose([0.0, 0.0, 0.05])
    pair.engage(master0, np.linalg.inv(view) @ instrument_world)
    desired_view = pair.update(pose([0.35, -0.17, -0.25]))        # hand 5 cm to the right
    moved_world = view @ desired_view
    seen = np.linalg.inv(view)[:3, :3] @ (moved_world[:3, 3] - instrument_world[:3, 3])
    np.testing.assert_allclose(seen, [0.0, -0.01, 0.0], atol=1e-12)   # right, by α


def test_the_camera_pedal_moves_the_endoscope_against_the_hands_and_rolls_it():
    from isle_academy_ros.control.ik import IKSolver
    from isle_academy_ros.robot.kinematics import ECM_CHAIN, forward_kinematics
    from isle_academy_ros.control.teleop import CameraControl
    solver = IKSolver(ECM_CHAIN)
    camera = CameraControl(ECM_CHAIN, solver.lower, solver.upper, gain=0.5)
    q0 = np.array([0.1, 0.1, 0.1, 0.2])
    view0 = _ecm_view(q0)
    right, left = np.array([0.35, -0.12, -0.25]), np.array([0.35, 0.12, -0.25])
    camera.engage((right + left) / 2, right - left, q0, view0[:3, :3])
    np.testing.assert_allclose(camera.update((right + left) / 2, right - left), q0, atol=1e-12)
    up = np.array([0.0, 0.0, 0.02])                      # both hands 2 cm up
    q = camera.update((right + left) / 2 + up, right - left)
    tip_shift = forward_kinematics(ECM_CHAIN, q)[:3, 3] - view0[:3, 3]
    np.testing.assert_allclose(view0[:3, :3].T @ tip_shift, -0.5 * up, atol=1e-12)
    assert q[3] == pytest.approx(q0[3])
    turned = camera.update((right + left) / 2, rot_x(0.3) @ (right - left))
    assert turned[3] == pytest.approx(q0[3] - 0.3)      # the scene turns with the hands
    with pytest.raises(ValueError, match='camera gain must be positive'):
        CameraControl(ECM_CHAIN, solver.lower, solver.upper, gain=0.0)

"""Modified-DH forward kinematics and Jacobians of the PSM and ECM."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from isle_academy_ros.robot.kinematics import (
    ECM_CHAIN, ECM_SCOPE_TIPS, PSM_CHAIN, Chain, Joint, body_jacobian, clamp_to_limits,
    dh_transform, forward_kinematics, forward_kinematics_and_body_jacobian, insertion_depth_m,
    insertion_for_depth, insertion_index, link_frames, space_jacobian, within_limits,
)
from isle_academy_ros.geometry.se3 import adjoint, inverse, rot_x, se3_log

CHAINS = [PSM_CHAIN, ECM_CHAIN]
IDS = ['PSM', 'ECM']


def joint_vectors(chain):
    """Hypothesis strategy: in-limit joint vectors of ``chain``."""
    return st.tuples(*[st.floats(j.lower, j.upper, allow_nan=False) for j in chain.joints]
                     ).map(np.array)


def craig_transform(alpha, a, theta, d):
    """Rx(alpha) Tx(a) Rz(theta) Tz(d), built from elementary matrices (test oracle)."""
    def rx(t):
        c, s = math.cos(t), math.sin(t)
        return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])

    def rz(t):
        c, s = math.cos(t), math.sin(t)
        return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])

    def tx(x):
        T = np.eye(4)
        T[0, 3] = x
        return T

    def tz(z):
        T = np.eye(4)
        T[2, 3] = z
        return T
    return rx(alpha) @ tx(a) @ rz(theta) @ tz(d)


def oracle_frames(chain, q):
    frames = [np.eye(4)]
    for joint, value in zip(chain.joints, q):
        if joint.kind == 'prismatic':
            A = craig_transform(joint.alpha_rad, joint.a_m, joint.theta_offset_rad,
                                value + joint.d_offset_m)
        else:
            A = craig_transform(joint.alpha_rad, joint.a_m, value + joint.theta_offset_rad,
                                joint.d_offset_m)
        frames.append(frames[-1] @ A)
    return frames


def test_the_psm_has_the_dvrk_large_needle_driver_joints_and_limits():
    assert PSM_CHAIN.joint_names == ('outer_yaw', 'outer_pitch', 'outer_insertion',
                                     'outer_roll', 'outer_wrist_pitch', 'outer_wrist_yaw')
    assert [j.kind for j in PSM_CHAIN.joints] == ['revolute', 'revolute', 'prismatic',
                                                  'revolute', 'revolute', 'revolute']
    np.testing.assert_allclose(PSM_CHAIN.lower, [-1.588, -0.925, 0.0, -4.538, -1.396, -1.396])
    np.testing.assert_allclose(PSM_CHAIN.upper, [1.588, 0.925, 0.24, 4.538, 1.396, 1.396])
    assert PSM_CHAIN.joints[2].d_offset_m == -0.4318
    assert PSM_CHAIN.joints[3].d_offset_m == 0.4162
    assert PSM_CHAIN.joints[5].a_m == 0.0091
    np.testing.assert_array_equal(PSM_CHAIN.tool_tip[:3, :3],
                                  [[0, -1, 0], [0, 0, 1], [-1, 0, 0]])
    np.testing.assert_array_equal(PSM_CHAIN.tool_tip[:3, 3], [0, 0.0102, 0])


def test_the_ecm_has_the_dvrk_joints_limits_and_scope_tips():
    assert ECM_CHAIN.joint_names == ('outer_yaw', 'outer_pitch', 'insertion', 'outer_roll')
    np.testing.assert_allclose(ECM_CHAIN.lower, [-math.pi / 2, -0.768, 0.0, -1.552])
    np.testing.assert_allclose(ECM_CHAIN.upper, [math.pi / 2, 1.134, 0.255, 1.552])
    np.testing.assert_array_equal(ECM_SCOPE_TIPS[0], np.eye(4))
    np.testing.assert_allclose(ECM_SCOPE_TIPS[30][:3, :3], rot_x(math.radians(-30)))
    np.testing.assert_array_equal(ECM_CHAIN.tool_tip, ECM_SCOPE_TIPS[0])


@pytest.mark.parametrize('chain', CHAINS, ids=IDS)
def test_link_frames_equal_the_product_of_elementary_dh_transforms(chain):
    rng = np.random.default_rng(7)
    for _ in range(500):
        q = rng.uniform(chain.lower, chain.upper)
        frames = link_frames(chain, q)
        expected = oracle_frames(chain, q)
        assert len(frames) == chain.dof + 1 == len(chain.link_names)
        for got, want in zip(frames, expected):
            np.testing.assert_allclose(got, want, atol=1e-14)
        np.testing.assert_allclose(forward_kinematics(chain, q), expected[-1] @ chain.tool_tip,
                                   atol=1e-14)


def test_dh_transform_of_one_joint_is_the_craig_convention():
    joint = PSM_CHAIN.joints[5]
    np.testing.assert_allclose(dh_transform(joint, 0.3),
                               craig_transform(joint.alpha_rad, joint.a_m,
                                               0.3 + joint.theta_offset_rad, 0.0), atol=1e-15)


def test_the_psm_at_zero_points_its_shaft_down_through_the_rcm():
    q = np.array([0.0, 0.0, 0.1, 0.0, 0.0, 0.0])
    T = forward_kinematics(PSM_CHAIN, q)
    # Tip on the -z axis of {b}: 0.1 m insertion - 0.0156 + wrist 0.0091 + jaw 0.0102.
    np.testing.assert_allclose(T[:3, 3], [0.0, 0.0, -(0.1 - 0.0156 + 0.0091 + 0.0102)],
                               atol=1e-15)
    np.testing.assert_allclose(T[:3, 2], [0.0, 0.0, -1.0], atol=1e-15)


@pytest.mark.parametrize('chain', CHAINS, ids=IDS)
def test_the_shaft_axis_always_passes_through_the_rcm(chain):
    rng = np.random.default_rng(3)
    k = insertion_index(chain)
    for _ in range(200):
        q = rng.uniform(chain.lower, chain.upper)
        frame = link_frames(chain, q)[k + 1]
        origin, axis = frame[:3, 3], frame[:3, 2]
        # Distance from the base origin to the insertion axis line.
        assert np.linalg.norm(np.cross(origin, axis)) < 1e-15
        # The shaft end (the roll frame) sits insertion_depth_m beyond the RCM on that axis.
        roll = link_frames(chain, q)[k + 2]
        assert roll[:3, 3] @ axis == pytest.approx(insertion_depth_m(chain, q), abs=1e-15)


def test_insertion_depth_is_measured_from_the_rcm_to_the_shaft_end():
    q = np.zeros(6)
    q[2] = 0.1
    assert insertion_depth_m(PSM_CHAIN, q) == pytest.approx(0.1 - 0.0156)
    assert insertion_for_depth(PSM_CHAIN, 0.045) == pytest.approx(0.0606)
    assert insertion_for_depth(ECM_CHAIN, 0.045) == pytest.approx(0.0443)


def finite_difference_space_jacobian(chain, q, step=1e-6):
    """Column i: log(T(q + h e_i) T(q)⁻¹) / h, central differences (spatial twist)."""
    T = forward_kinematics(chain, q)
    J = np.empty((6, chain.dof))
    for i in range(chain.dof):
        dq = np.zeros(chain.dof)
        dq[i] = step
        plus = se3_log(forward_kinematics(chain, q + dq) @ inverse(T))
        minus = se3_log(forward_kinematics(chain, q - dq) @ inverse(T))
        J[:, i] = (plus - minus) / (2 * step)
    return J


@pytest.mark.parametrize('chain', CHAINS, ids=IDS)
def test_the_space_jacobian_matches_finite_differences(chain):
    @settings(max_examples=200, deadline=None)
    @given(joint_vectors(chain))
    def check(q):
        np.testing.assert_allclose(space_jacobian(chain, q),
                                   finite_difference_space_jacobian(chain, q), atol=1e-7)
    check()


@pytest.mark.parametrize('chain', CHAINS, ids=IDS)
def test_the_body_jacobian_is_the_space_jacobian_seen_from_the_tool_tip(chain):
    @settings(max_examples=200, deadline=None)
    @given(joint_vectors(chain))
    def check(q):
        T = forward_kinematics(chain, q)
        expected = adjoint(inverse(T)) @ space_jacobian(chain, q)
        np.testing.assert_allclose(body_jacobian(chain, q), expected, atol=1e-13)
        T2, J2 = forward_kinematics_and_body_jacobian(chain, q)
        np.testing.assert_array_equal(T2, T)
        np.testing.assert_allclose(J2, expected, atol=1e-13)
    check()


def test_clamping_brings_joints_into_their_limits():
    q = np.array([2.0, -1.0, 0.3, 0.0, 0.0, -2.0])
    assert not within_limits(PSM_CHAIN, q)
    clamped = clamp_to_limits(PSM_CHAIN, q)
    np.testing.assert_allclose(clamped, [1.588, -0.925, 0.24, 0.0, 0.0, -1.396])
    assert within_limits(PSM_CHAIN, clamped)
    assert within_limits(PSM_CHAIN, PSM_CHAIN.upper + 1e-9, tolerance=1e-6)


@pytest.mark.parametrize('q, message', [
    (np.zeros(5), r'expected 6 joint values'),
    (np.array([0, 0, np.nan, 0, 0, 0]), r'must be finite'),
])
def test_bad_joint_vectors_are_refused(q, message):
    with pytest.raises(ValueError, match=message):
        forward_kinematics(PSM_CHAIN, q)


def test_inconsistent_joint_definitions_are_refused():
    with pytest.raises(ValueError, match=r"kind must be 'revolute' or 'prismatic'"):
        Joint('j', 'spherical', 0.0, 0.0, 0.0, 0.0, -1.0, 1.0, 1.0, 1.0)
    with pytest.raises(ValueError, match=r'lower limit 1.0 must be below'):
        Joint('j', 'revolute', 0.0, 0.0, 0.0, 0.0, 1.0, -1.0, 1.0, 1.0)
    with pytest.raises(ValueError, match=r'tool_tip must be a finite 4×4'):
        Chain('c', PSM_CHAIN.joints, np.eye(3))


def test_chain_constants_cannot_be_modified_in_place():
    with pytest.raises(ValueError, match='read-only'):
        PSM_CHAIN.tool_tip[0, 0] = 2.0
    with pytest.raises(ValueError, match='read-only'):
        PSM_CHAIN.lower[0] = 0.0


def test_the_module_examples_run():
    import doctest

    from isle_academy_ros.robot import kinematics
    outcome = doctest.testmod(kinematics)
    assert outcome.attempted > 0 and outcome.failed == 0

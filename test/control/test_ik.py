"""Damped, limit-aware Newton-Raphson IK on SE(3)."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from isle_academy_ros.control.ik import IKSolver, check_target, solve_ik
from isle_academy_ros.robot.kinematics import (
    ECM_CHAIN, PSM_CHAIN, forward_kinematics, insertion_depth_m, insertion_index,
)
from isle_academy_ros.geometry.se3 import rot_x, rot_y, rotation_angle, transform

CHAINS = [PSM_CHAIN, ECM_CHAIN]
IDS = ['PSM', 'ECM']
PSM_START = np.array([0.1, -0.2, 0.12, 0.3, 0.2, -0.1])


def solvable_configuration(chain, solver, rng):
    """A random configuration inside the solver's limits (min insertion included)."""
    return rng.uniform(solver.lower, solver.upper)


@pytest.mark.parametrize('chain', CHAINS, ids=IDS)
def test_ik_recovers_random_configurations_from_a_nearby_start(chain):
    solver = IKSolver(chain)
    rng = np.random.default_rng(11)
    for _ in range(300):
        q_true = solvable_configuration(chain, solver, rng)
        q_start = np.clip(q_true + rng.normal(0.0, 0.05, chain.dof), solver.lower, solver.upper)
        target = forward_kinematics(chain, q_true)
        result = solver.solve(target, q_start)
        assert result.success and result.reachable
        assert result.position_error_m <= 1e-6
        assert result.orientation_error_rad <= 1e-5
        reached = forward_kinematics(chain, result.q)
        assert np.linalg.norm(reached[:3, 3] - target[:3, 3]) <= 1e-6
        assert rotation_angle(reached[:3, :3].T @ target[:3, :3]) <= 1e-5


@settings(max_examples=150, deadline=None)
@given(st.lists(st.floats(0.02, 0.98), min_size=6, max_size=6),
       st.lists(st.floats(-0.03, 0.03), min_size=6, max_size=6))
def test_ik_round_trips_forward_kinematics_as_a_property(fractions, offsets):
    solver = IKSolver(PSM_CHAIN)
    q_true = solver.lower + np.array(fractions) * (solver.upper - solver.lower)
    q_start = np.clip(q_true + np.array(offsets), solver.lower, solver.upper)
    result = solver.solve(forward_kinematics(PSM_CHAIN, q_true), q_start)
    assert result.success
    # A nearby start finds the nearby solution (the roll range allows others).
    np.testing.assert_allclose(result.q, q_true, atol=1e-4)


def test_warm_started_tracking_of_a_smooth_path_succeeds_every_cycle():
    solver = IKSolver(PSM_CHAIN)
    q = PSM_START.copy()
    for k in range(500):
        t = k / 500.0
        q_path = PSM_START + 0.3 * np.sin(2 * math.pi * t * np.arange(1, 7) / 3) * [
            1, 1, 0.1, 1, 1, 1]
        result = solver.solve(forward_kinematics(PSM_CHAIN, q_path), q, max_joint_step=0.05)
        assert result.success, (k, result)
        q = result.q
        assert result.iterations <= 4


def test_an_unreachable_target_gives_the_closest_pose_within_limits_and_the_step_bound():
    far = forward_kinematics(PSM_CHAIN, PSM_START)
    far[:3, 3] += [0.5, 0.3, -0.6]          # ~0.94 m from the RCM; reach is ~0.26 m
    result = solve_ik(PSM_CHAIN, far, PSM_START)
    assert not result.success and not result.reachable
    assert np.all(np.isfinite(result.q))
    solver = IKSolver(PSM_CHAIN)
    assert np.all(result.q >= solver.lower) and np.all(result.q <= solver.upper)
    # Fully inserted and pointing at the target: error = distance - reach.
    reach = np.linalg.norm(forward_kinematics(PSM_CHAIN, result.q)[:3, 3])
    assert result.q[2] == pytest.approx(PSM_CHAIN.upper[2], abs=1e-3)
    assert result.position_error_m == pytest.approx(np.linalg.norm(far[:3, 3]) - reach,
                                                    abs=5e-3)
    start_error = np.linalg.norm(far[:3, 3] - forward_kinematics(PSM_CHAIN, PSM_START)[:3, 3])
    assert result.position_error_m < start_error - 0.1

    bounded = solve_ik(PSM_CHAIN, far, PSM_START, max_joint_step=0.01)
    assert not bounded.success and not bounded.reachable
    assert np.max(np.abs(bounded.q - PSM_START)) <= 0.01 + 1e-15
    assert np.all(bounded.q >= solver.lower) and np.all(bounded.q <= solver.upper)


def test_an_unreachable_orientation_keeps_the_position_and_stays_within_wrist_limits():
    start_pose = forward_kinematics(PSM_CHAIN, PSM_START)
    target = start_pose @ transform(rot_x(2.5))       # far beyond the ±80° wrist
    result = solve_ik(PSM_CHAIN, target, PSM_START)
    assert not result.success and not result.reachable
    assert result.position_error_m < 5e-3
    assert result.orientation_error_rad < rotation_angle(rot_x(2.5))
    assert np.all(np.abs(result.q[4:]) <= 1.396 + 1e-12)


def test_a_far_reachable_target_is_approached_within_the_step_bound_each_cycle():
    q_goal = np.array([-0.5, 0.4, 0.2, -2.0, 1.0, 1.2])
    target = forward_kinematics(PSM_CHAIN, q_goal)
    solver = IKSolver(PSM_CHAIN)
    q = PSM_START.copy()
    for cycle in range(300):
        result = solver.solve(target, q, max_joint_step=0.02)
        assert np.max(np.abs(result.q - q)) <= 0.02 + 1e-15
        assert result.reachable
        q = result.q
        if result.success:
            break
    assert result.success and cycle > 10
    np.testing.assert_allclose(q, q_goal, atol=1e-6)


def test_a_per_joint_step_bound_applies_to_each_joint():
    bound = np.array([0.01, 0.01, 0.001, 0.05, 0.05, 0.05])
    target = forward_kinematics(PSM_CHAIN, PSM_START + [0.2, 0.2, 0.05, 0.2, 0.2, 0.2])
    result = solve_ik(PSM_CHAIN, target, PSM_START, max_joint_step=bound)
    assert result.reachable and not result.success
    assert np.all(np.abs(result.q - PSM_START) <= bound + 1e-15)


@pytest.mark.parametrize('chain', CHAINS, ids=IDS)
def test_the_shaft_stays_at_least_the_minimum_depth_beyond_the_rcm(chain):
    k = insertion_index(chain)
    q_shallow = np.zeros(chain.dof)
    q_shallow[k] = 0.02                      # shaft end barely (or not) inside
    target = forward_kinematics(chain, q_shallow)
    q_start = np.zeros(chain.dof)
    q_start[k] = 0.1
    result = solve_ik(chain, target, q_start)
    assert not result.success
    assert insertion_depth_m(chain, result.q) >= 0.045 - 1e-12
    # The bound is configurable: with no minimum depth the shallow target is reachable.
    relaxed = solve_ik(chain, target, q_start, min_insertion_depth_m=0.0)
    assert relaxed.success == (insertion_depth_m(chain, q_shallow) >= 0.0)


def test_a_start_below_the_minimum_depth_moves_in_by_at_most_the_step_bound():
    q_start = np.zeros(6)                    # dVRK home: insertion 0, outside the body
    target = forward_kinematics(PSM_CHAIN, np.array([0.0, 0.0, 0.1, 0.0, 0.0, 0.0]))
    result = solve_ik(PSM_CHAIN, target, q_start, max_joint_step=0.005)
    assert result.q[2] == pytest.approx(0.005)
    assert np.max(np.abs(result.q - q_start)) <= 0.005 + 1e-15


def test_targets_near_the_wrist_singularity_give_finite_bounded_steps():
    # Wrist pitch at its limit brings the wrist-yaw axis closest to the roll axis.
    solver = IKSolver(PSM_CHAIN, iteration_step_limit=0.2)
    q = np.array([0.0, 0.0, 0.12, 0.0, 1.396, 0.0])
    start = forward_kinematics(PSM_CHAIN, q)
    for angle in np.linspace(0.0, 1.0, 11):
        target = start @ transform(rot_y(angle) @ rot_x(angle))
        result = solver.solve(target, q, max_joint_step=0.1)
        assert np.all(np.isfinite(result.q))
        assert np.max(np.abs(result.q - q)) <= 0.1 + 1e-15


def test_the_ecm_fits_an_over_constrained_target_as_well_as_its_four_joints_allow():
    q = np.array([0.1, 0.2, 0.1, 0.3])
    target = forward_kinematics(ECM_CHAIN, q) @ transform(rot_x(0.2))   # needs a 5th axis
    result = solve_ik(ECM_CHAIN, target, q)
    assert not result.success and not result.reachable
    assert result.position_error_m < 1e-3
    assert result.orientation_error_rad < 0.2 + 1e-9


@pytest.mark.parametrize('bad, message', [
    (np.full((4, 4), np.nan), r'IK target must be finite'),
    (np.eye(3), r'IK target must be a 4×4 transform'),
    (np.diag([1.0, 1.0, -1.0, 1.0]), r'not a proper orthonormal'),
    (np.diag([2.0, 1.0, 1.0, 1.0]), r'not a proper orthonormal'),
])
def test_malformed_targets_are_refused_with_a_clear_message(bad, message):
    with pytest.raises(ValueError, match=message):
        solve_ik(PSM_CHAIN, bad, PSM_START)


def test_a_target_with_one_nan_is_refused():
    target = forward_kinematics(PSM_CHAIN, PSM_START)
    target[1, 3] = np.nan
    with pytest.raises(ValueError, match=r'IK target must be finite \(it contains NaN'):
        IKSolver(PSM_CHAIN).solve(target, PSM_START)


def test_bad_starts_and_options_are_refused():
    target = forward_kinematics(PSM_CHAIN, PSM_START)
    with pytest.raises(ValueError, match=r'joint values must be finite'):
        solve_ik(PSM_CHAIN, target, np.full(6, np.nan))
    with pytest.raises(ValueError, match=r'max_joint_step must be a positive'):
        solve_ik(PSM_CHAIN, target, PSM_START, max_joint_step=0.0)
    with pytest.raises(ValueError, match=r'max_joint_step must be a positive'):
        solve_ik(PSM_CHAIN, target, PSM_START, max_joint_step=[0.1, 0.1])
    with pytest.raises(ValueError, match=r'position_tolerance_m must be positive'):
        IKSolver(PSM_CHAIN, position_tolerance_m=-1.0)
    with pytest.raises(ValueError, match=r'beyond the joint limit'):
        IKSolver(PSM_CHAIN, min_insertion_depth_m=0.5)


def test_check_target_returns_a_float_copy_of_a_valid_pose():
    pose = check_target(np.eye(4, dtype=int).tolist())
    assert pose.dtype == float and pose.shape == (4, 4)


def test_results_are_immutable():
    result = solve_ik(PSM_CHAIN, forward_kinematics(PSM_CHAIN, PSM_START), PSM_START)
    assert result.success and result.iterations == 0
    with pytest.raises(ValueError, match='read-only'):
        result.q[0] = 1.0


def test_the_module_examples_run():
    import doctest

    from isle_academy_ros.control import ik
    outcome = doctest.testmod(ik)
    assert outcome.attempted > 0 and outcome.failed == 0


@pytest.mark.parametrize('chain', CHAINS, ids=IDS)
def test_ik_converges_on_every_reachable_target_from_far_random_starts(chain):
    solver = IKSolver(chain)
    rng = np.random.default_rng(2024)
    failures = []
    for k in range(1500):
        q_true = solvable_configuration(chain, solver, rng)
        q_start = rng.uniform(solver.lower, solver.upper)        # anywhere in the workspace
        target = forward_kinematics(chain, q_true)
        result = solver.solve(target, q_start)
        reached = forward_kinematics(chain, result.q)
        if not (result.success and np.linalg.norm(reached[:3, 3] - target[:3, 3]) <= 1e-6
                and rotation_angle(reached[:3, :3].T @ target[:3, :3]) <= 1e-5):
            failures.append(k)
    assert failures == []


def test_closed_form_candidates_include_the_configuration_that_made_the_target():
    from isle_academy_ros.control.rcm_guess import closed_form_candidates
    solver = IKSolver(PSM_CHAIN)
    rng = np.random.default_rng(5)
    for _ in range(200):
        q_true = solvable_configuration(PSM_CHAIN, solver, rng)
        candidates = closed_form_candidates(PSM_CHAIN, forward_kinematics(PSM_CHAIN, q_true),
                                            solver.lower, solver.upper)
        assert min(np.max(np.abs(c - q_true)) for c in candidates) < 1e-9


def test_a_far_start_picks_the_roll_branch_nearest_to_it():
    q_true = np.array([0.2, 0.1, 0.15, -2.5, 0.3, 0.2])      # roll -2.5 or -2.5 + 2π
    target = forward_kinematics(PSM_CHAIN, q_true)
    result = solve_ik(PSM_CHAIN, target, np.array([-1.0, 0.5, 0.2, 3.5, -1.0, 1.0]))
    assert result.success
    assert result.q[3] == pytest.approx(-2.5 + 2 * math.pi, abs=1e-6)


def test_closed_form_seeding_is_skipped_for_a_chain_of_another_shape():
    from isle_academy_ros.robot.kinematics import Chain, Joint
    from isle_academy_ros.control.rcm_guess import supports_closed_form
    planar = Chain('planar', tuple(Joint(f'j{i}', 'revolute', 0.0, 0.1, 0.0, 0.0, -3.0, 3.0,
                                         1.0, 1.0) for i in range(3)), np.eye(4))
    assert not supports_closed_form(planar)
    assert supports_closed_form(PSM_CHAIN) and supports_closed_form(ECM_CHAIN)

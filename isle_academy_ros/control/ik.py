"""Newton-Raphson inverse kinematics on SE(3) for the RCM arms (pure numpy).

The VR Isle Academy iteration ``θ ← θ + J⁻¹(θ) (x_d − x(θ))``, with the pose error
taken on SE(3) rather than in Euler angles: the body twist ``e = log(T(θ)⁻¹ T_d)`` =
``(ω, v)`` (rad, m, in the current tool-tip frame {t}) and the body Jacobian ``J_b(θ)`` of
:mod:`isle_academy_ros.robot.kinematics`. Made robust for a streaming controller:

* weighted least squares: ``W = diag(w_ω I₃, w_v I₃)`` sets how many metres of position
  error count as one radian of orientation error when the target cannot be met exactly;
* damped least squares near singularities: with σ_min the smallest singular value of
  ``W J_b``, the damping is ``λ² = (1 − (σ_min/ε)²) λ_max²`` below the threshold ε and 0
  above it, so the step stays bounded where ``J⁻¹`` would blow up;
* joint limits every iteration: a joint that a step would push past a limit is held at
  the limit and the remaining joints are re-solved for the rest of the error;
* a minimum insertion depth: the insertion joint is bounded below so that the shaft end
  (PSM wrist-pitch axis, ECM camera tip) stays ``min_insertion_depth_m`` beyond the RCM.
  In the DH model the shaft end sits at depth ``q_ins + d_ins + d_roll`` on the shaft
  axis (PSM ``q_ins − 0.0156``), so the default 0.045 m gives ``q_ins ≥ 0.0606`` m on the
  PSM and ``q_ins ≥ 0.0443`` m on the ECM;
* far from the target the error is shortened to ``max_error_step`` (weighted norm), an
  aim point part-way along the error screw where the linearisation holds; each
  iteration's step is scaled down to ``iteration_step_limit`` (per joint, rad or m) and
  halved while it fails to reduce the weighted error (backtracking);
* the returned joints never move more than ``max_joint_step`` from the start (per joint,
  rad or m), so a controller can bound its per-cycle motion.

An unreachable target gives the best iterate (least weighted error) with
``success=False, reachable=False``. A reachable target that is further away than
``max_joint_step`` gives the joints moved toward the solution along a straight line in
joint space, ``success=False, reachable=True``: call again next cycle.

>>> import numpy as np
>>> from isle_academy_ros.robot.kinematics import PSM_CHAIN, forward_kinematics
>>> q_true = np.array([0.1, -0.2, 0.12, 0.3, 0.2, -0.1])
>>> result = solve_ik(PSM_CHAIN, forward_kinematics(PSM_CHAIN, q_true), q_true + 0.02)
>>> result.success, bool(np.allclose(result.q, q_true, atol=1e-6))
(True, True)
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from isle_academy_ros.robot.kinematics import (
    Chain, check_joint_vector, forward_kinematics, forward_kinematics_and_body_jacobian,
    insertion_for_depth, insertion_index,
)
from isle_academy_ros.control.rcm_guess import closed_form_candidates, supports_closed_form
from isle_academy_ros.geometry.se3 import se3_log

__all__ = [
    'IKResult', 'IKSolver', 'solve_ik', 'check_target', 'DEFAULT_MIN_INSERTION_DEPTH_M',
    'ROTATION_TOLERANCE',
]

#: Shaft length (m) kept beyond the RCM by default (dVRK keeps about 45 mm).
DEFAULT_MIN_INSERTION_DEPTH_M = 0.045

#: A target whose rotation part deviates from orthonormal by more than this is refused.
ROTATION_TOLERANCE = 1e-6

#: A step shorter than this (rad or m, max-norm) means the iteration has stalled.
STALL_STEP = 1e-12

#: Default per-iteration step limits: revolute (rad), prismatic (m).
DEFAULT_ITERATION_STEP_RAD = 0.3
DEFAULT_ITERATION_STEP_M = 0.03


@dataclass(frozen=True)
class IKResult:
    """Outcome of one IK solve.

    ``q``: joint values (rad / m, n-vector, always finite and within the limits when the
    start was). ``success``: ``q`` reaches the target within both tolerances.
    ``iterations``: Newton iterations run. ``position_error_m`` / ``orientation_error_rad``:
    remaining distance between tool tip and target position (m) and rotation angle between
    tool and target orientation (rad), at ``q``. ``reachable``: the solver found a joint
    solution for the target within the limits (it may lie further than ``max_joint_step``).
    """

    q: np.ndarray
    success: bool
    iterations: int
    position_error_m: float
    orientation_error_rad: float
    reachable: bool


_EYE3 = np.eye(3)


def _det3(R: np.ndarray) -> float:
    (a, b, c), (d, e, f), (g, h, i) = R.tolist()
    return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)


def check_target(target) -> np.ndarray:
    """``target`` as a 4×4 float rigid transform; ``ValueError`` naming what is wrong."""
    T = np.asarray(target, dtype=float)
    if T.shape != (4, 4):
        raise ValueError(f'IK target must be a 4×4 transform, got shape {T.shape}')
    if not np.all(np.isfinite(T)):
        raise ValueError('IK target must be finite (it contains NaN or inf)')
    if np.abs(T[3] - (0.0, 0.0, 0.0, 1.0)).max() > ROTATION_TOLERANCE:
        raise ValueError(f'IK target bottom row must be [0, 0, 0, 1], got {T[3].tolist()}')
    R = T[:3, :3]
    if np.abs(R.T @ R - _EYE3).max() > ROTATION_TOLERANCE or _det3(R) < 0.0:
        raise ValueError('IK target rotation is not a proper orthonormal matrix')
    return T


def _positive_per_joint(value, n: int, name: str) -> np.ndarray:
    array = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy() \
        if np.ndim(value) == 0 else np.asarray(value, dtype=float)
    if array.shape != (n,) or not np.all(np.isfinite(array)) or np.any(array <= 0.0):
        raise ValueError(f'{name} must be a positive finite number or {n} of them, '
                         f'got {value!r}')
    return array


class IKSolver:
    """Damped, limit-aware Newton-Raphson IK for one chain; reuse it across control cycles.

    Keyword options (all SI): ``max_iterations``; ``position_tolerance_m`` and
    ``orientation_tolerance_rad`` (success thresholds); ``position_weight_per_m`` and
    ``orientation_weight_per_rad`` (error weights; the defaults count 1 cm as 1 rad);
    ``singular_value_threshold`` (ε) and ``max_damping`` (λ_max) of the damped least
    squares, on the weighted Jacobian; ``min_insertion_depth_m`` (shaft end beyond the
    RCM, None for only the joint limit); ``iteration_step_limit`` (per-joint max step of one
    iteration, rad or m; default 0.3 rad / 0.03 m); ``max_error_step`` (weighted error
    norm aimed at in one iteration: 3 = 3 cm or 3 rad); ``max_backtracks`` (step halvings
    tried before the iteration is declared stalled); ``warm_start_error`` (weighted
    error below which the start is refined directly, before any closed-form seed);
    ``max_restarts`` (closed-form seeds tried, nearest first).

    Attributes ``lower`` / ``upper`` are the limits the solver keeps (the chain's, with
    the insertion lower bound raised for the minimum depth).
    """

    def __init__(self, chain: Chain, *, max_iterations: int = 50,
                 position_tolerance_m: float = 1e-6, orientation_tolerance_rad: float = 1e-5,
                 position_weight_per_m: float = 100.0, orientation_weight_per_rad: float = 1.0,
                 singular_value_threshold: float = 0.05, max_damping: float = 0.05,
                 min_insertion_depth_m: float | None = DEFAULT_MIN_INSERTION_DEPTH_M,
                 iteration_step_limit=None, max_error_step: float = 3.0,
                 max_backtracks: int = 6, warm_start_error: float = 0.5,
                 max_restarts: int = 6):
        if int(max_iterations) < 1:
            raise ValueError(f'max_iterations must be at least 1, got {max_iterations}')
        for name, value in (('position_tolerance_m', position_tolerance_m),
                            ('orientation_tolerance_rad', orientation_tolerance_rad),
                            ('position_weight_per_m', position_weight_per_m),
                            ('orientation_weight_per_rad', orientation_weight_per_rad),
                            ('singular_value_threshold', singular_value_threshold),
                            ('max_error_step', max_error_step)):
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f'{name} must be positive and finite, got {value}')
        if not (math.isfinite(max_damping) and max_damping >= 0.0):
            raise ValueError(f'max_damping must be >= 0 and finite, got {max_damping}')
        self.chain = chain
        self.max_iterations = int(max_iterations)
        self.max_backtracks = int(max_backtracks)
        self.position_tolerance_m = float(position_tolerance_m)
        self.orientation_tolerance_rad = float(orientation_tolerance_rad)
        self.singular_value_threshold = float(singular_value_threshold)
        self.max_damping = float(max_damping)
        self.max_error_step = float(max_error_step)
        self._weights = np.array([orientation_weight_per_rad] * 3 + [position_weight_per_m] * 3,
                                 dtype=float)
        n = chain.dof
        lower = np.array(chain.lower, dtype=float)
        upper = np.array(chain.upper, dtype=float)
        if min_insertion_depth_m is not None:
            k = insertion_index(chain)
            bound = insertion_for_depth(chain, float(min_insertion_depth_m))
            if bound > upper[k]:
                raise ValueError(f'{chain.name}: min_insertion_depth_m '
                                 f'{min_insertion_depth_m} needs insertion >= {bound:.4f} m, '
                                 f'beyond the joint limit {upper[k]} m')
            lower[k] = max(lower[k], bound)
        self.lower, self.upper = lower, upper
        if iteration_step_limit is None:
            iteration_step_limit = np.where(chain.prismatic_mask, DEFAULT_ITERATION_STEP_M,
                                            DEFAULT_ITERATION_STEP_RAD)
        self._iteration_step = _positive_per_joint(iteration_step_limit, n,
                                                   'iteration_step_limit')
        self._n = n
        self.warm_start_error = float(warm_start_error)
        self.max_restarts = int(max_restarts)
        self._closed_form = supports_closed_form(chain)
        #: joint distances are compared with 1 rad ~ 0.1 m
        self._distance_scale = np.where(chain.prismatic_mask, 0.1, 1.0)
        self._last_step_arg, self._last_step_bound = None, None

    # -- one Newton step ---------------------------------------------------------------
    def _damped_solve(self, J_w: np.ndarray, e_w: np.ndarray) -> np.ndarray:
        U, S, Vt = np.linalg.svd(J_w, full_matrices=False)
        sigma_min = S[-1]
        eps = self.singular_value_threshold
        lam2 = 0.0 if sigma_min >= eps else (1.0 - (sigma_min / eps) ** 2) * self.max_damping ** 2
        denom = S * S + lam2
        inv = np.divide(S, denom, out=np.zeros_like(S), where=denom > 0.0)
        return Vt.T @ (inv * (U.T @ e_w))

    def _step(self, q: np.ndarray, J_b: np.ndarray, e: np.ndarray) -> np.ndarray:
        """Joint step (rad / m) for error twist ``e`` at ``q``, kept inside the limits."""
        J_w = J_b * self._weights[:, None]
        e_w = e * self._weights
        norm = math.sqrt(float(e_w @ e_w))
        if norm > self.max_error_step:
            # Far from the target: aim at a point part-way along the error screw, where
            # the linearisation J_b holds, so that the step really lowers the error.
            e_w = e_w * (self.max_error_step / norm)
        dq = self._damped_solve(J_w, e_w)
        target = q + dq
        blocked = (target < self.lower) | (target > self.upper)
        free = ~blocked
        while blocked.any() and free.any():
            # Hold the blocked joints at their limits, solve the others for what is left.
            dq[blocked] = np.clip(target[blocked], self.lower[blocked],
                                  self.upper[blocked]) - q[blocked]
            held = ~free
            dq[free] = self._damped_solve(J_w[:, free], e_w - J_w[:, held] @ dq[held])
            target = q + dq
            blocked = free & ((target < self.lower) | (target > self.upper))
            free &= ~blocked
        ratio = np.max(np.abs(dq) / self._iteration_step)
        if ratio > 1.0:
            dq = dq / ratio
        return np.clip(q + dq, self.lower, self.upper) - q

    def _error(self, T: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, float, float, float]:
        """Body error twist, weighted cost, position error (m), orientation error (rad)."""
        R_t = T[:3, :3].T
        dp = target[:3, 3] - T[:3, 3]
        error_pose = np.empty((4, 4))
        error_pose[:3, :3] = R_t @ target[:3, :3]
        error_pose[:3, 3] = R_t @ dp
        error_pose[3] = (0.0, 0.0, 0.0, 1.0)
        e = se3_log(error_pose)          # = log(T⁻¹ T_d), (ω, v) in {t}
        e_w = e * self._weights
        cost = float(e_w @ e_w)
        position = math.sqrt(float(dp @ dp))
        orientation = math.sqrt(float(e[:3] @ e[:3]))
        return e, cost, position, orientation

    def _converged(self, position: float, orientation: float) -> bool:
        return (position <= self.position_tolerance_m
                and orientation <= self.orientation_tolerance_rad)

    def _step_bound(self, max_joint_step) -> np.ndarray | None:
        if max_joint_step is None:
            return None
        if max_joint_step is self._last_step_arg:
            return self._last_step_bound
        bound = _positive_per_joint(max_joint_step, self._n, 'max_joint_step')
        if np.ndim(max_joint_step) == 0:   # immutable: safe to cache by identity
            self._last_step_arg, self._last_step_bound = max_joint_step, bound
        return bound

    # -- the solve ---------------------------------------------------------------------
    def _newton(self, q, T_d, budget):
        """Damped Newton from ``q`` for at most ``budget`` iterations: the best iterate as
        ``(q, cost, position, orientation, converged, iterations)``."""
        chain = self.chain
        T, J_b = forward_kinematics_and_body_jacobian(chain, q)
        e, cost, position, orientation = self._error(T, T_d)
        converged = self._converged(position, orientation)
        iterations = 0
        while not converged and iterations < budget:
            iterations += 1
            dq = self._step(q, J_b, e)
            accepted = False
            for _ in range(self.max_backtracks + 1):
                if np.max(np.abs(dq)) < STALL_STEP:
                    break
                q_new = q + dq
                T_new, J_new = forward_kinematics_and_body_jacobian(chain, q_new)
                e_new, cost_new, pos_new, ori_new = self._error(T_new, T_d)
                if cost_new < cost:
                    accepted = True
                    break
                dq = dq * 0.5
            if not accepted:
                break   # stalled: a local minimum of the weighted error within the limits
            q, J_b, e, cost, position, orientation = (
                q_new, J_new, e_new, cost_new, pos_new, ori_new)
            converged = self._converged(position, orientation)
        return q, cost, position, orientation, converged, iterations

    def _seeds(self, T_d, q_start):
        """Closed-form solutions within the limits, nearest to ``q_start`` first."""
        if not self._closed_form:
            return []
        seeds = closed_form_candidates(self.chain, T_d, self.lower, self.upper)
        seeds.sort(key=lambda c: float(np.max(np.abs(c - q_start) / self._distance_scale)))
        return seeds[:self.max_restarts]

    def solve(self, target, q_start, *, max_joint_step=None) -> IKResult:
        """Joints that put the tool tip {t} at ``target`` (4×4 pose T_b_t in the base {b}).

        ``q_start`` (n-vector, rad / m) is the warm start, normally the previous solution
        or the measured joints. ``max_joint_step`` (None, or per joint rad / m, a scalar
        for all) bounds ``|q − q_start|``. Raises ``ValueError`` for a non-finite or
        non-rigid target or a bad ``q_start``.

        Strategy: a start whose weighted error is below ``warm_start_error`` (the
        streaming case) is refined by Newton directly; otherwise, or when that does not
        converge, Newton is restarted from the closed-form solutions of the RCM geometry
        (:mod:`~isle_academy_ros.control.rcm_guess`), nearest branch first, and finally
        from ``q_start``. The best iterate over all runs is kept.
        """
        T_d = check_target(target)
        q_start = check_joint_vector(self.chain, q_start)
        step_bound = self._step_bound(max_joint_step)
        chain = self.chain

        q0 = np.clip(q_start, self.lower, self.upper)
        start_outside = not np.array_equal(q0, q_start)
        T0 = forward_kinematics(chain, q0)
        _, cost0, position0, orientation0 = self._error(T0, T_d)
        best = (q0, cost0, position0, orientation0, self._converged(position0, orientation0))
        iterations = 0
        tried_start = False
        if not best[4] and cost0 <= self.warm_start_error ** 2:
            run = self._newton(q0, T_d, self.max_iterations)
            iterations += run[5]
            tried_start = True
            if run[1] < best[1]:
                best = run[:5]
        if not best[4]:
            for seed in self._seeds(T_d, q_start):
                _, cost, position, orientation = self._error(forward_kinematics(chain, seed), T_d)
                run = (seed, cost, position, orientation, self._converged(position, orientation))
                if not run[4]:
                    run = self._newton(seed, T_d, self.max_iterations)
                    iterations += run[5]
                if run[1] < best[1] or (run[4] and not best[4]):
                    best = run[:5]
                if best[4]:
                    break
        if not best[4] and not tried_start:
            run = self._newton(q0, T_d, self.max_iterations)
            iterations += run[5]
            if run[1] < best[1]:
                best = run[:5]
        q, _, position, orientation, converged = best

        # q is the best iterate of all runs (every accepted Newton step lowered the error).
        q_solution, reachable = q, converged
        q_out = q_solution
        if step_bound is not None:
            delta = q_solution - q_start
            ratio = float(np.max(np.abs(delta) / step_bound))
            if ratio > 1.0:
                q_out = q_start + delta / ratio
            if start_outside:
                # Move toward the limits by at most the step bound.
                lo = np.maximum(self.lower, q_start - step_bound)
                hi = np.minimum(self.upper, q_start + step_bound)
                q_out = np.clip(q_out, np.minimum(lo, q_start + step_bound),
                                np.maximum(hi, q_start - step_bound))
            if q_out is not q_solution:
                T_out = forward_kinematics(chain, q_out)
                _, _, position, orientation = self._error(T_out, T_d)
        success = self._converged(position, orientation)
        q_out = np.array(q_out)
        q_out.setflags(write=False)
        return IKResult(q_out, success, iterations, position, orientation, reachable)


def solve_ik(chain: Chain, target, q_start, *, max_joint_step=None, **options) -> IKResult:
    """One-off :meth:`IKSolver.solve` (``options`` as for :class:`IKSolver`). A control
    loop should build one :class:`IKSolver` and call ``solve`` each cycle."""
    return IKSolver(chain, **options).solve(target, q_start, max_joint_step=max_joint_step)

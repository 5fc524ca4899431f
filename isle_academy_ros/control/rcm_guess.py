"""Closed-form joint solutions of the dVRK-style RCM arms, used to seed the Newton IK.

Geometry (base frame {b} at the RCM, metres, radians; DH frames as in
:mod:`isle_academy_ros.robot.kinematics`):

* Yaw, pitch and insertion place the shaft end (the origin of the roll frame {4}) at
  ``depth · z3`` where ``z3 = (c1 s2, −c2, s1 s2)`` with ``θ1 = q1 + off1``,
  ``θ2 = q2 + off2`` (the first three DH angles are +π/2, −π/2, +π/2), so a shaft-end
  point gives yaw and pitch from its direction and insertion from its distance.
* PSM wrist: the wrist-yaw frame {6} origin ``o6`` and axis ``z6`` follow from the target
  and the fixed tool-tip offset. ``x5`` (the common normal from the wrist-pitch to the
  wrist-yaw axis, length ``a6``) is perpendicular to ``z6`` and lies in the plane through
  the RCM spanned by the shaft, ``z6`` and ``o6``; so ``x5 = ±(o6 − (o6·z6) z6)/‖·‖``
  and the shaft end is ``o6 − a6 x5``. Roll and wrist pitch then follow from ``z6``
  seen in frame {3}, ``(−s5 c4, −s5 s4, −c5)``, and wrist yaw from what rotation is left.
* ECM (tip on the shaft axis): the tip position gives yaw/pitch/insertion, the rest of the
  orientation the roll (the best roll when the 4 joints cannot meet the whole rotation).

Every branch (x5 sign, wrist-pitch sign, roll ± 2π) is produced; the caller keeps those
within its limits that actually reach the target.
"""
from __future__ import annotations

import math

import numpy as np

from isle_academy_ros.robot.kinematics import Chain, _link_stack

__all__ = ['supports_closed_form', 'closed_form_candidates', 'yaw_pitch_insertion']

_HALF_PI = math.pi / 2
_TWO_PI = 2.0 * math.pi

#: A PSM branch whose wrist-yaw origin misses the target's by more than this (m) is the
#: wrong choice of the x5 sign and is dropped.
_BRANCH_TOLERANCE_M = 1e-7


_TOOL_INVERSES: dict[int, np.ndarray] = {}


def _tool_inverse(chain: Chain) -> np.ndarray:
    key = id(chain.tool_tip)
    if key not in _TOOL_INVERSES:
        _TOOL_INVERSES[key] = np.linalg.inv(chain.tool_tip)
    return _TOOL_INVERSES[key]


def _close(a: float, b: float) -> bool:
    return abs(a - b) < 1e-12


def _rcm_base(chain: Chain) -> bool:
    j = chain.joints
    return (chain.dof >= 4 and not j[0].is_prismatic and not j[1].is_prismatic
            and j[2].is_prismatic and not j[3].is_prismatic
            and _close(j[0].alpha_rad, _HALF_PI) and _close(j[1].alpha_rad, -_HALF_PI)
            and _close(j[2].alpha_rad, _HALF_PI) and _close(j[3].alpha_rad, 0.0)
            and all(_close(x.a_m, 0.0) for x in j[:4])
            and _close(j[0].d_offset_m, 0.0) and _close(j[1].d_offset_m, 0.0)
            and _close(j[2].theta_offset_rad, 0.0) and _close(j[3].theta_offset_rad, 0.0))


def _psm_wrist(chain: Chain) -> bool:
    j = chain.joints
    return (chain.dof == 6 and not j[4].is_prismatic and not j[5].is_prismatic
            and _close(j[4].alpha_rad, -_HALF_PI) and _close(j[5].alpha_rad, -_HALF_PI)
            and _close(j[4].a_m, 0.0) and _close(j[4].d_offset_m, 0.0)
            and _close(j[5].d_offset_m, 0.0))


def supports_closed_form(chain: Chain) -> bool:
    """True for the chain shapes solved here: a PSM-like 6-joint arm or a 4-joint
    camera arm whose tip lies on the shaft axis."""
    if not _rcm_base(chain):
        return False
    if chain.dof == 4:
        return bool(np.allclose(chain.tool_tip[:3, 3], 0.0))
    return _psm_wrist(chain)


def yaw_pitch_insertion(chain: Chain, point: np.ndarray) -> list[tuple[float, float, float]]:
    """(q1, q2, q3) putting the shaft end at ``point`` ({b}, m): both pitch signs."""
    depth = math.sqrt(float(point @ point))
    if depth < 1e-9:
        return []
    z = point / depth
    j = chain.joints
    q3 = depth - j[2].d_offset_m - j[3].d_offset_m
    c2 = -z[1]
    s_abs = math.hypot(z[0], z[2])
    out = []
    for s2 in (-s_abs, s_abs):
        if s_abs < 1e-12:
            theta1 = 0.0
        else:
            theta1 = math.atan2(z[2] / s2, z[0] / s2)
        theta2 = math.atan2(s2, c2)
        out.append((_wrap(theta1 - j[0].theta_offset_rad), _wrap(theta2 - j[1].theta_offset_rad),
                    q3))
    return out


def _wrap(angle: float) -> float:
    return (angle + math.pi) % _TWO_PI - math.pi


def _roll_variants(q: np.ndarray, index: int, lower: np.ndarray,
                   upper: np.ndarray) -> list[np.ndarray]:
    out = []
    for k in (-1, 0, 1):
        candidate = q.copy()
        candidate[index] = q[index] + k * _TWO_PI
        if lower[index] - 1e-9 <= candidate[index] <= upper[index] + 1e-9:
            out.append(candidate)
    return out


def closed_form_candidates(chain: Chain, target: np.ndarray, lower: np.ndarray,
                           upper: np.ndarray) -> list[np.ndarray]:
    """Joint vectors (rad / m) for the tool-tip pose ``target`` (4×4 in {b}) from the
    geometry above, every consistent branch, kept when within ``[lower, upper]`` (a 1e-9
    margin; returned clipped). PSM candidates reach the target exactly up to rounding;
    ECM ones meet the position exactly and the orientation as well as the roll allows.
    Empty for an unsupported chain or a degenerate target (the wrist-yaw axis through the
    RCM)."""
    tables = chain._tables
    last = target @ _tool_inverse(chain)                    # pose of the last DH frame in {b}
    candidates = []
    if chain.dof == 4:
        shaft_points = [last[:3, 3]]
    else:
        o6, z6 = last[:3, 3], last[:3, 2]
        w = o6 - float(o6 @ z6) * z6
        norm = math.sqrt(float(w @ w))
        if norm < 1e-9:
            return []
        a6 = chain.joints[5].a_m
        shaft_points = [o6 - sign * a6 * w / norm for sign in (1.0, -1.0)]
    for point in shaft_points:
        for q1, q2, q3 in yaw_pitch_insertion(chain, point):
            q = np.zeros(chain.dof)
            q[:3] = q1, q2, q3
            if not (lower[1] - 1e-9 <= q2 <= upper[1] + 1e-9):
                continue
            frames = _link_stack(tables, q)
            if chain.dof == 4:
                M = frames[4][:3, :3].T @ last[:3, :3]      # = Rz(q4) when reachable
                q[3] = math.atan2(M[1, 0], M[0, 0])
                candidates += _roll_variants(q, 3, lower, upper)
                continue
            v = frames[3][:3, :3].T @ last[:3, 2]            # z6 in frame {3}
            s_abs = math.hypot(v[0], v[1])
            for s5 in (-s_abs, s_abs):
                if s_abs < 1e-12:
                    theta4 = 0.0
                else:
                    theta4 = math.atan2(-v[1] / s5, -v[0] / s5)
                theta5 = math.atan2(s5, -v[2])
                q[3] = _wrap(theta4 - chain.joints[3].theta_offset_rad)
                q[4] = _wrap(theta5 - chain.joints[4].theta_offset_rad)
                if not (lower[4] - 1e-9 <= q[4] <= upper[4] + 1e-9):
                    continue
                q[5] = 0.0
                frames = _link_stack(tables, q)
                gap = frames[6][:3, 3] - o6                 # o6 does not depend on q6
                if float(gap @ gap) > _BRANCH_TOLERANCE_M ** 2:
                    continue                                # the other x5 branch
                M = frames[6][:3, :3].T @ last[:3, :3]      # = Rz(q6)
                q[5] = math.atan2(M[1, 0], M[0, 0])
                candidates += _roll_variants(q, 3, lower, upper)
    margin = 1e-9
    kept = [np.clip(c, lower, upper) for c in candidates
            if np.all(c >= lower - margin) and np.all(c <= upper + margin)]
    return kept

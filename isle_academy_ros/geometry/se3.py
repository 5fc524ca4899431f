"""Rotations, unit quaternions and homogeneous transforms (SE(3)).

Conventions: 4×4 homogeneous matrices ``T_a_b`` map coordinates in frame {b} to frame {a};
positions in metres, angles in radians; quaternions are ``(x, y, z, w)`` as in ROS
messages; twists are ``(ω, v)`` 6-vectors, angular part first (Modern Robotics order).
"""
from __future__ import annotations

import math

import numpy as np

__all__ = [
    'NEAR_ZERO', 'QUATERNION_NORM_TOLERANCE', 'skew', 'rot_x', 'rot_y', 'rot_z',
    'quaternion_to_rotation', 'rotation_to_quaternion', 'transform', 'inverse',
    'translation', 'rotation_angle', 'angle_between', 'so3_log', 'so3_exp', 'se3_log', 'se3_exp',
    'rotation_to_rpy', 'rpy_to_rotation', 'adjoint',
]

#: Below this magnitude an angle or norm is treated as zero.
NEAR_ZERO = 1e-12

#: A quaternion whose norm differs from 1 by more than this is rejected, not normalised.
QUATERNION_NORM_TOLERANCE = 1e-3


def skew(w: np.ndarray) -> np.ndarray:
    """The 3×3 skew-symmetric matrix [w] with [w] v = w × v."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def rot_x(angle: float) -> np.ndarray:
    """Rotation by ``angle`` (rad) about the x axis, 3×3."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle: float) -> np.ndarray:
    """Rotation by ``angle`` (rad) about the y axis, 3×3."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle: float) -> np.ndarray:
    """Rotation by ``angle`` (rad) about the z axis, 3×3."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def quaternion_to_rotation(q, *, tolerance: float = QUATERNION_NORM_TOLERANCE) -> np.ndarray:
    """The 3×3 rotation of the unit quaternion ``q = (x, y, z, w)``.

    Raises ``ValueError`` for a non-finite quaternion or one whose norm is off 1 by more
    than ``tolerance`` (bad input is refused rather than silently normalised); within the
    tolerance the quaternion is normalised.
    """
    q = np.asarray(q, dtype=float)
    if q.shape != (4,) or not np.all(np.isfinite(q)):
        raise ValueError(f'quaternion must be 4 finite numbers (x, y, z, w), got {q.tolist()}')
    norm = float(np.linalg.norm(q))
    if abs(norm - 1.0) > tolerance:
        raise ValueError(f'quaternion is not unit: norm {norm:.6g} (x, y, z, w = {q.tolist()})')
    x, y, z, w = q / norm
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def rotation_to_quaternion(R: np.ndarray) -> np.ndarray:
    """The unit quaternion ``(x, y, z, w)`` of a 3×3 rotation, with ``w >= 0``."""
    R = np.asarray(R, dtype=float)
    trace = R[0, 0] + R[1, 1] + R[2, 2]
    if trace > 0.0:
        s = 2.0 * math.sqrt(trace + 1.0)
        q = [(R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s, s / 4]
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        q = [s / 4, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s, (R[2, 1] - R[1, 2]) / s]
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        q = [(R[0, 1] + R[1, 0]) / s, s / 4, (R[1, 2] + R[2, 1]) / s, (R[0, 2] - R[2, 0]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        q = [(R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, s / 4, (R[1, 0] - R[0, 1]) / s]
    q = np.array(q)
    q /= np.linalg.norm(q)
    return -q if q[3] < 0 else q


def transform(R: np.ndarray | None = None, p=None) -> np.ndarray:
    """The 4×4 transform with rotation ``R`` (default identity) and translation ``p`` (m)."""
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    if p is not None:
        T[:3, 3] = p
    return T


def translation(p) -> np.ndarray:
    """A pure translation by ``p`` (m), 4×4."""
    return transform(None, p)


def inverse(T: np.ndarray) -> np.ndarray:
    """The inverse of a 4×4 rigid transform (no general matrix inverse)."""
    R, p = T[:3, :3], T[:3, 3]
    return transform(R.T, -R.T @ p)


def so3_exp(omega: np.ndarray) -> np.ndarray:
    """The rotation exp([ω]) of a rotation vector ω (axis × angle in rad), 3×3."""
    omega = np.asarray(omega, dtype=float)
    theta = float(np.linalg.norm(omega))
    if theta < NEAR_ZERO:
        return np.eye(3) + skew(omega)
    K = skew(omega / theta)
    return np.eye(3) + math.sin(theta) * K + (1.0 - math.cos(theta)) * (K @ K)


def so3_log(R: np.ndarray) -> np.ndarray:
    """The rotation vector ω (rad) with exp([ω]) = R; ‖ω‖ in [0, π]."""
    R = np.asarray(R, dtype=float)
    cos_theta = max(-1.0, min(1.0, (np.trace(R) - 1.0) / 2.0))
    theta = math.acos(cos_theta)
    if theta < 1e-9:
        return np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / 2.0
    if math.pi - theta < 1e-6:
        # Near π the antisymmetric part vanishes; take the axis from the symmetric part.
        M = (R + np.eye(3)) / 2.0
        axis = M[:, int(np.argmax(np.diag(M)))]
        axis = axis / np.linalg.norm(axis)
        return axis * theta
    return theta / (2.0 * math.sin(theta)) * np.array(
        [R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])


def rotation_angle(R: np.ndarray) -> float:
    """The angle (rad, in [0, π]) of the rotation R."""
    return float(np.linalg.norm(so3_log(R)))


def angle_between(u, v) -> float:
    """The angle (rad, in [0, π]) between the 3-vectors ``u`` and ``v``; a right angle
    when either is (nearly) zero."""
    u, v = np.asarray(u, float), np.asarray(v, float)
    cos = float(u @ v) / max(float(np.linalg.norm(u) * np.linalg.norm(v)), NEAR_ZERO)
    return math.acos(max(-1.0, min(1.0, cos)))


def se3_exp(twist: np.ndarray) -> np.ndarray:
    """exp of a twist ``(ω, v)`` (rad, m) as a 4×4 transform."""
    twist = np.asarray(twist, dtype=float)
    omega, v = twist[:3], twist[3:]
    theta = float(np.linalg.norm(omega))
    R = so3_exp(omega)
    if theta < NEAR_ZERO:
        return transform(R, v)
    K = skew(omega / theta)
    G = np.eye(3) * theta + (1.0 - math.cos(theta)) * K + (theta - math.sin(theta)) * (K @ K)
    return transform(R, G @ (v / theta))


def se3_log(T: np.ndarray) -> np.ndarray:
    """The twist ``(ω, v)`` (rad, m) with exp = T; the SE(3) pose error used by the IK."""
    R, p = T[:3, :3], T[:3, 3]
    omega = so3_log(R)
    theta = float(np.linalg.norm(omega))
    if theta < 1e-9:
        return np.concatenate([omega, p])
    K = skew(omega / theta)
    half = theta / 2.0
    G_inv = np.eye(3) / theta - K / 2.0 + (1.0 / theta - 1.0 / (2.0 * math.tan(half))) * (K @ K)
    return np.concatenate([omega, G_inv @ p * theta])


def adjoint(T: np.ndarray) -> np.ndarray:
    """The 6×6 adjoint of T, mapping twists ``(ω, v)`` in {b} to {a} for T = T_a_b."""
    R, p = T[:3, :3], T[:3, 3]
    Ad = np.zeros((6, 6))
    Ad[:3, :3] = R
    Ad[3:, 3:] = R
    Ad[3:, :3] = skew(p) @ R
    return Ad


def rpy_to_rotation(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF fixed-axis roll-pitch-yaw (rad): R = Rz(yaw) Ry(pitch) Rx(roll)."""
    return rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)


def rotation_to_rpy(R: np.ndarray) -> tuple[float, float, float]:
    """URDF roll, pitch, yaw (rad) of a 3×3 rotation; inverse of :func:`rpy_to_rotation`."""
    pitch = math.asin(max(-1.0, min(1.0, -R[2, 0])))
    if abs(math.cos(pitch)) > 1e-9:
        roll = math.atan2(R[2, 1], R[2, 2])
        yaw = math.atan2(R[1, 0], R[0, 0])
    else:  # gimbal lock: fold all rotation about z into yaw
        roll = 0.0
        yaw = math.atan2(-R[0, 1], R[1, 1])
    return roll, pitch, yaw

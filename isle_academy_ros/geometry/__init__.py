"""Rigid-body geometry: rotations, unit quaternions and SE(3) (pure numpy); named frames
in :mod:`.frames`."""
from isle_academy_ros.geometry.se3 import (
    NEAR_ZERO, QUATERNION_NORM_TOLERANCE, skew, rot_x, rot_y, rot_z,
    quaternion_to_rotation, rotation_to_quaternion, transform, inverse, translation,
    rotation_angle, angle_between, so3_log, so3_exp, se3_log, se3_exp, rotation_to_rpy,
    rpy_to_rotation, adjoint,
)

__all__ = [
    'NEAR_ZERO',
    'QUATERNION_NORM_TOLERANCE',
    'skew',
    'rot_x',
    'rot_y',
    'rot_z',
    'quaternion_to_rotation',
    'rotation_to_quaternion',
    'transform',
    'inverse',
    'translation',
    'rotation_angle',
    'angle_between',
    'so3_log',
    'so3_exp',
    'se3_log',
    'se3_exp',
    'rotation_to_rpy',
    'rpy_to_rotation',
    'adjoint',
]

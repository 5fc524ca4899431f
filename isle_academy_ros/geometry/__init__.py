"""Rigid-body geometry: rotations, unit quaternions and SE(3) (pure numpy)."""
from isle_academy_ros.geometry.se3 import *  # noqa: F401,F403
from isle_academy_ros.geometry.se3 import __all__  # noqa: F401

"""The world's bookkeeping records: :class:`ArmState` (what :meth:`World.arm_state`
reports) and the private records of the bodies, arms, grasps and contacts the world keeps.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from isle_academy_ros.interfaces.scene import PlacedProp

__all__ = ['ArmState', '_Contact', '_Body', '_Grasp', '_Arm']


@dataclass
class ArmState:
    """Joint positions (rad, m), velocities and efforts of one arm, and its tip pose."""
    names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray
    tip_world: np.ndarray
    setpoint: np.ndarray
    jaw_position: float = 0.0
    jaw_setpoint: float = 0.0
    grasping: str | None = None


@dataclass
class _Contact:
    first_ns: int
    last_ns: int
    max_force_n: float
    position: tuple


@dataclass
class _Body:
    uid: int
    name: str
    role: str
    repetition: int | None = None
    prop: PlacedProp | None = None
    attach_cid: int | None = None
    fell: bool = False
    touched: bool = False

    @property
    def movable(self) -> bool:
        return self.prop is not None and self.prop.movable


@dataclass
class _Grasp:
    uid: int
    cid: int
    jaw_rad: float
    last_touch_ns: int


@dataclass
class _Arm:
    uid: int
    joints: list[int]
    jaw_joints: list[int]
    tip_link: int
    link_names: dict
    lower: np.ndarray = field(default=None)
    upper: np.ndarray = field(default=None)
    max_force: np.ndarray = field(default=None)
    max_velocity: np.ndarray = field(default=None)
    setpoint: np.ndarray = field(default=None)
    jaw_setpoint: float = 0.0
    jaw_limits: tuple[float, float] = (-math.inf, math.inf)
    wrist_link: int = -1
    grasp: _Grasp | None = None
    #: after an object slipped from the jaws: no new grasp before this (ns, world time)
    regrasp_from_ns: int = 0
    #: (body uid, jaw angle) of an object these jaws handed to the other instrument: not
    #: taken again until they open past that angle
    handed: tuple[int, float] | None = None

"""From VR controller poses to master poses.

A VR controller pose arrives in ``vr_world``; the console's viewer (``HRSV``) sits at a
configured pose in that space. The master pose is the controller's grip frame seen from
the viewer; the trigger (0 released to 1 squeezed) closes the master gripper from
``gripper_open_rad`` to 0, like pinching an MTM gripper.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from isle_academy_ros.geometry import inverse, rot_z, transform
from isle_academy_ros.robot.arms import MTM_GRIPPER_OPEN_RAD

__all__ = ['ViewerPlacement', 'master_from_controller', 'controller_from_master',
           'gripper_from_trigger']


@dataclass(frozen=True)
class ViewerPlacement:
    """Where ``HRSV`` is in ``vr_world``: position (m) and heading ``yaw_rad`` about z."""
    position_m: tuple[float, float, float] = (0.0, 0.0, 1.2)
    yaw_rad: float = 0.0

    def matrix(self) -> np.ndarray:
        """T_vr_world_HRSV, 4×4."""
        return transform(rot_z(self.yaw_rad), self.position_m)


def master_from_controller(T_vr_controller: np.ndarray, viewer: ViewerPlacement) -> np.ndarray:
    """The master pose in ``HRSV`` (4×4) for a controller pose in ``vr_world``."""
    return inverse(viewer.matrix()) @ T_vr_controller


def controller_from_master(T_hrsv_master: np.ndarray, viewer: ViewerPlacement) -> np.ndarray:
    """Inverse of :func:`master_from_controller` (what the emulated hand must do)."""
    return viewer.matrix() @ T_hrsv_master


def gripper_from_trigger(trigger: float, gripper_open_rad: float = MTM_GRIPPER_OPEN_RAD) -> float:
    """Master gripper opening (rad) for a trigger value in [0, 1]; ``ValueError`` if the
    value is not finite; values outside [0, 1] are clipped (VR triggers overshoot)."""
    if not math.isfinite(trigger):
        raise ValueError(f'trigger value is not finite: {trigger}')
    return (1.0 - min(1.0, max(0.0, trigger))) * gripper_open_rad

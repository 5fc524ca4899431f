"""Named frames of the graph and the fixed rotations between them.

- ``world``: origin at the centre of the training table's top surface, REP-103
  (x forward, away from the trainee; y left; z up).
- ``<ARM>_base`` (``PSM1_base``, ``PSM2_base``, ``ECM_base``): an arm's kinematic base,
  origin at its remote centre of motion (the port).
- ``ECM_tip``: the endoscope tip, optical convention (z along the view, x image-right,
  y image-down). PSM Cartesian topics are expressed in it, as on the dVRK.
- ``camera_view``: the same origin as ``ECM_tip`` but REP-103 axes seen from the
  camera: x along the view, y image-left, z image-up.
- ``HRSV``: the surgeon's stereo viewer; masters are reported in it with the same axes as
  ``camera_view``, so a hand moving right in front of the viewer moves the instrument
  right in the image, whatever the camera's pose.
- ``vr_world``: the VR tracking space of the trainee's devices (REP-103, z up).
- ``console``: the surgeon's console on the floor, REP-103 (see config/pedals.yaml).
"""
import numpy as np

__all__ = ['WORLD', 'ECM_TIP', 'HRSV', 'VR_WORLD', 'CONSOLE', 'base_frame',
           'R_TIP_VIEW', 'T_TIP_VIEW']

WORLD = 'world'
ECM_TIP = 'ECM_tip'
HRSV = 'HRSV'
VR_WORLD = 'vr_world'
CONSOLE = 'console'

#: Rotation of ``camera_view`` axes expressed in ``ECM_tip``: columns are x_view = z_tip,
#: y_view = -x_tip, z_view = -y_tip.
R_TIP_VIEW = np.array([[0.0, -1.0, 0.0],
                       [0.0, 0.0, -1.0],
                       [1.0, 0.0, 0.0]])

T_TIP_VIEW = np.eye(4)
T_TIP_VIEW[:3, :3] = R_TIP_VIEW


def base_frame(arm: str) -> str:
    """The kinematic base frame name of ``arm`` (``PSM1`` → ``PSM1_base``)."""
    return f'{arm}_base'

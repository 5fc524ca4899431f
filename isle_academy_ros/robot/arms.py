"""The arms of the system by name, and the poses and ranges every part agrees on.

One home for each: the patient-side arms (two instrument arms and the camera arm), the
two masters, the instrument arms' home joint positions and the masters' gripper opening.
"""
from __future__ import annotations

import math

__all__ = ['PSM_ARMS', 'ECM', 'ARMS', 'MASTERS', 'PSM_HOME_JOINTS',
           'MTM_GRIPPER_OPEN_RAD', 'MTM_GRIPPER_CLOSED_RAD', 'GRIPPER_JOINTS', 'JAW_JOINTS']

#: The instrument arms (patient side manipulators), in console order.
PSM_ARMS: tuple[str, ...] = ('PSM1', 'PSM2')
#: The camera arm (endoscope camera manipulator).
ECM = 'ECM'
#: Every patient-side arm on the cart.
ARMS: tuple[str, ...] = (*PSM_ARMS, ECM)
#: The masters (left and right master tool manipulators), as the dVRK names them.
MASTERS: tuple[str, ...] = ('MTML', 'MTMR')
#: Where an instrument arm rests (yaw, pitch rad; insertion m; roll, wrist pitch, wrist
#: yaw rad): the shaft 12 cm past the remote centre of motion, the wrist straight.
PSM_HOME_JOINTS: tuple[float, ...] = (0.0, 0.0, 0.12, 0.0, 0.0, 0.0)
#: A master gripper's range, fully open (rad; 0 is closed), as on a dVRK MTM (0..60°).
MTM_GRIPPER_OPEN_RAD = math.radians(60.0)
#: Below this opening (rad) a master gripper counts as closed (``gripper/closed``).
MTM_GRIPPER_CLOSED_RAD = 0.1
#: The joint name of a master's gripper (``/<MTM>/gripper/measured_js``), as on a dVRK.
GRIPPER_JOINTS: tuple[str, ...] = ('gripper',)
#: The joint name of an instrument's jaw (``/<PSM>/jaw/*``), as on a dVRK.
JAW_JOINTS: tuple[str, ...] = ('jaw',)

"""Console-to-instrument teleoperation for one master/instrument pair.

The VR Isle Academy mapping, in the ``camera_view`` frame (masters are reported in
``HRSV``, whose axes coincide with ``camera_view``)::

    p_d = p_EE0 + α (p_M − p_M0)
    R_d = R_M R_M0ᵀ R_EE0

with anchors (master pose ``M0``, instrument pose ``EE0``) taken when following starts and
taken again whenever the clutch is released or the scale changes, so nothing jumps.
While clutched the instrument holds and the master moves freely. Positions in m.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from isle_academy_ros.geometry import transform

__all__ = ['TeleopConfig', 'TeleopPair', 'DISABLED', 'FOLLOWING', 'CLUTCHED', 'gripper_to_jaw',
           'SCALE_PRESETS']

DISABLED, FOLLOWING, CLUTCHED = 'DISABLED', 'ENABLED', 'CLUTCHED'

#: Named motion scales (instrument motion per master motion).
SCALE_PRESETS = {'fine': 0.1, 'normal': 0.2, 'quick': 0.4}


@dataclass(frozen=True)
class TeleopConfig:
    """``scale``: α; the gripper (0 to ``gripper_max_rad``) maps linearly onto the jaw
    range ``jaw_closed_rad``..``jaw_open_rad``, rate-limited to ``jaw_rate_rad_s``."""
    scale: float = 0.2
    gripper_max_rad: float = math.radians(60.0)
    jaw_closed_rad: float = -0.1
    jaw_open_rad: float = 1.0
    jaw_rate_rad_s: float = 2.0

    def __post_init__(self) -> None:
        if not (0.0 < self.scale <= 1.0):
            raise ValueError(f'teleop scale must be in (0, 1], got {self.scale}')


def gripper_to_jaw(gripper_rad: float, config: TeleopConfig) -> float:
    """The jaw angle (rad) that a master gripper opening (rad) asks for."""
    fraction = min(1.0, max(0.0, gripper_rad / config.gripper_max_rad))
    return config.jaw_closed_rad + fraction * (config.jaw_open_rad - config.jaw_closed_rad)


class TeleopPair:
    """One master driving one instrument. All poses are 4×4 in ``camera_view``."""

    def __init__(self, config: TeleopConfig) -> None:
        self.config = config
        self.state = DISABLED
        self._master0: np.ndarray | None = None
        self._instrument0: np.ndarray | None = None
        self._desired: np.ndarray | None = None
        self._jaw: float | None = None

    @property
    def desired(self) -> np.ndarray | None:
        """The last desired instrument pose (held while clutched)."""
        return self._desired

    def engage(self, master: np.ndarray, instrument: np.ndarray) -> None:
        """Start following from the instrument's current pose."""
        self._desired = instrument.copy()
        self._anchor(master)
        self.state = FOLLOWING

    def disable(self) -> None:
        self.state = DISABLED
        self._master0 = self._instrument0 = None

    def set_clutch(self, pressed: bool, master: np.ndarray | None) -> None:
        """Clutch in: hold. Clutch out: re-anchor at the current master pose."""
        if self.state == DISABLED:
            return
        if pressed:
            self.state = CLUTCHED
        elif self.state == CLUTCHED and master is not None:
            self._anchor(master)
            self.state = FOLLOWING

    def set_scale(self, scale: float, master: np.ndarray | None) -> None:
        """Change α; re-anchoring keeps the instrument where it is."""
        self.config = TeleopConfig(**{**self.config.__dict__, 'scale': scale})
        if self.state == FOLLOWING and master is not None:
            self._anchor(master)

    def update(self, master: np.ndarray) -> np.ndarray | None:
        """The desired instrument pose for the master pose ``master``; None unless following."""
        if self.state != FOLLOWING:
            return None
        p = self._instrument0[:3, 3] + self.config.scale * (master[:3, 3] - self._master0[:3, 3])
        R = master[:3, :3] @ self._master0[:3, :3].T @ self._instrument0[:3, :3]
        self._desired = transform(R, p)
        return self._desired

    def jaw(self, gripper_rad: float, dt_s: float) -> float:
        """The rate-limited jaw command (rad) after ``dt_s`` seconds."""
        target = gripper_to_jaw(gripper_rad, self.config)
        if self._jaw is None:
            self._jaw = target
        step = self.config.jaw_rate_rad_s * max(0.0, dt_s)
        self._jaw += min(step, max(-step, target - self._jaw))
        return self._jaw

    def _anchor(self, master: np.ndarray) -> None:
        self._master0 = master.copy()
        self._instrument0 = self._desired.copy()

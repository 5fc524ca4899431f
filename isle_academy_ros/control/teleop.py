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

from isle_academy_ros.robot.kinematics import forward_kinematics
from isle_academy_ros.control.rcm_guess import yaw_pitch_insertion
from isle_academy_ros.geometry import transform
from isle_academy_ros.interfaces.events import CLUTCHED, DISABLED, FOLLOWING

__all__ = ['TeleopConfig', 'TeleopPair', 'DISABLED', 'FOLLOWING', 'CLUTCHED', 'gripper_to_jaw',
           'SCALE_PRESETS', 'resolve_scale', 'WorkspaceLimits', 'CameraControl']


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


def resolve_scale(value) -> float:
    """α from a preset name (``fine``, ``normal``, ``quick``) or a number in (0, 1];
    ``ValueError`` naming the presets otherwise."""
    if isinstance(value, str):
        if value not in SCALE_PRESETS:
            raise ValueError(f'unknown scale preset {value!r}; known: {sorted(SCALE_PRESETS)}')
        return SCALE_PRESETS[value]
    scale = float(value)
    if not (math.isfinite(scale) and 0.0 < scale <= 1.0):
        raise ValueError(f'teleop scale must be in (0, 1], got {value!r}')
    return scale


@dataclass(frozen=True)
class WorkspaceLimits:
    """The master workspace of the console (its "hand restrictions"): an axis-aligned box
    in ``HRSV`` (m). A master outside it is clamped to its surface before the mapping,
    so the instrument stops at the edge and follows again, without a jump, as soon as
    the hand comes back."""
    lower_m: tuple[float, float, float] = (0.15, -0.35, -0.45)
    upper_m: tuple[float, float, float] = (0.60, 0.35, 0.10)

    def __post_init__(self) -> None:
        lo, hi = np.asarray(self.lower_m, float), np.asarray(self.upper_m, float)
        if lo.shape != (3,) or hi.shape != (3,) or not np.all(lo < hi):
            raise ValueError(f'workspace limits need 3 lower values below 3 upper values, '
                             f'got {self.lower_m} and {self.upper_m}')

    def clamp(self, master: np.ndarray) -> tuple[np.ndarray, bool]:
        """The master pose (4×4, HRSV) with its position clamped into the box, and whether
        it was outside."""
        p = master[:3, 3]
        clamped = np.clip(p, self.lower_m, self.upper_m)
        if np.array_equal(clamped, p):
            return master, False
        out = master.copy()
        out[:3, 3] = clamped
        return out, True


class CameraControl:
    """The camera pedal, dVRK style: the midpoint of the two masters moves the endoscope
    about its RCM and the line between them rolls it, "grabbing the world": the image
    follows the hands (the camera moves the opposite way).

    All in the ECM base frame {b} (its RCM), metres / radians. ``engage`` takes the
    master midpoint and the left→right master vector (HRSV = ``camera_view`` axes), the
    ECM joints and ``R_b_view``, the camera_view orientation in {b}, at the moment the
    pedal is pressed; ``update`` returns ECM joint targets (yaw, pitch, insertion, roll)
    within ``lower``/``upper``. ``gain``: camera tip motion per unit of hand motion.
    """

    def __init__(self, chain, lower, upper, gain: float = 0.5) -> None:
        if not (math.isfinite(gain) and gain > 0.0):
            raise ValueError(f'camera gain must be positive, got {gain}')
        self.chain, self.gain = chain, float(gain)
        self.lower, self.upper = np.asarray(lower, float), np.asarray(upper, float)
        self._anchor = None

    @property
    def engaged(self) -> bool:
        return self._anchor is not None

    def engage(self, midpoint, across, q_ecm, R_b_view) -> None:
        q0 = np.asarray(q_ecm, float)
        tip0 = forward_kinematics(self.chain, q0)[:3, 3]
        self._anchor = (np.asarray(midpoint, float), _roll_angle(across), q0, tip0,
                        np.asarray(R_b_view, float))

    def release(self) -> None:
        self._anchor = None

    def update(self, midpoint, across) -> np.ndarray:
        mid0, angle0, q0, tip0, R = self._anchor
        point = tip0 - self.gain * (R @ (np.asarray(midpoint, float) - mid0))
        q = q0.copy()
        options = [np.array(c) for c in yaw_pitch_insertion(self.chain, point)]
        if options:
            q[:3] = min(options, key=lambda c: float(np.max(np.abs(c - q0[:3]))))
        # The scene turns with the hands: the camera turns the other way about its view.
        turn = _wrap(_roll_angle(across) - angle0)
        q[3] = q0[3] - turn
        return np.clip(q, self.lower, self.upper)


def _roll_angle(across) -> float:
    """Angle (rad) about the view axis x of a vector's projection on the y-z plane."""
    v = np.asarray(across, float)
    return math.atan2(v[2], v[1])


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi

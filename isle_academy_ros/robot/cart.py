"""The patient-side cart: where each arm's base (its remote centre of motion) sits in the
world, and the camera arm's held joint positions.

Arm bases are given as a port position (m, ``world``) and an aim point (m, ``world``):
the base is turned so that the arm's zero-configuration shaft (the base's −z axis)
points from the port at the aim point, with its x axis horizontal. This is how a
bedside assistant sets up the setup joints: port, then direction.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from isle_academy_ros.config import ConfigError, finite_number
from isle_academy_ros.geometry import transform
from isle_academy_ros.robot.arms import ARMS

__all__ = ['ArmMount', 'mount_matrix', 'CartSetup', 'cart_from_parameters']


@dataclass(frozen=True)
class ArmMount:
    port_m: tuple[float, float, float]
    aim_m: tuple[float, float, float]
    roll_rad: float = 0.0


def mount_matrix(mount: ArmMount) -> np.ndarray:
    """T_world_base (4×4) of an arm mounted at ``mount``.

    The base −z points from the port to the aim point; the base x axis is horizontal,
    turned by ``roll_rad`` about the shaft direction; a camera arm's image then has
    ``world`` up at its top when ``roll_rad`` is 0 (the base's x axis is image-up).
    """
    port = np.asarray(mount.port_m, dtype=float)
    down = np.asarray(mount.aim_m, dtype=float) - port
    norm = float(np.linalg.norm(down))
    if norm < 1e-6:
        raise ValueError(f'arm aim point equals its port {mount.port_m}')
    z = -down / norm
    side = np.cross(z, np.array([0.0, 0.0, 1.0]))
    if np.linalg.norm(side) < 1e-6:  # pointing straight down: pick world x
        side = np.array([0.0, 1.0, 0.0])
    y = side / np.linalg.norm(side)
    x = np.cross(y, z)
    c, s = np.cos(mount.roll_rad), np.sin(mount.roll_rad)
    x, y = c * x + s * y, -s * x + c * y
    return transform(np.column_stack([x, y, z]), port)


@dataclass(frozen=True)
class CartSetup:
    """T_world_base for every arm, and the ECM joint positions it holds (rad, m)."""
    bases: Mapping[str, np.ndarray]
    ecm_joint_positions: tuple[float, ...]


def cart_from_parameters(get: callable, *, source: str = 'parameters') -> CartSetup:
    """Build the cart from node parameters: ``get(name)`` returns the value of
    ``cart.<arm>.port_m`` / ``cart.<arm>.aim_m`` / ``cart.<arm>.roll_rad`` and
    ``cart.ECM.joint_positions``. A value that is not as long as its default or not all
    finite numbers, or an aim point on its port, raises ConfigError naming ``source``
    (the file the values were read from) and the parameter."""
    def numbers(name: str) -> tuple[float, ...]:
        value, length = get(name), len(CART_PARAMETER_DEFAULTS[name])
        if not isinstance(value, (list, tuple)) or len(value) != length \
                or not all(finite_number(v) for v in value):
            raise ConfigError(f"{source}: field '{name}': expected {length} finite numbers, "
                              f'got {value!r}')
        return tuple(float(v) for v in value)

    def angle(name: str) -> float:
        value = get(name)
        if not finite_number(value):
            raise ConfigError(f"{source}: field '{name}': expected a finite number, "
                              f'got {value!r}')
        return float(value)
    bases = {}
    for arm in ARMS:
        mount = ArmMount(numbers(f'cart.{arm}.port_m'), numbers(f'cart.{arm}.aim_m'),
                         angle(f'cart.{arm}.roll_rad'))
        try:
            bases[arm] = mount_matrix(mount)
        except ValueError as err:
            raise ConfigError(f"{source}: field 'cart.{arm}.aim_m': {err}") from None
    return CartSetup(bases, numbers('cart.ECM.joint_positions'))


CART_PARAMETER_DEFAULTS = {
    'cart.PSM1.port_m': [-0.03, -0.08, 0.20], 'cart.PSM1.aim_m': [0.0, 0.0, 0.03],
    'cart.PSM1.roll_rad': 0.0,
    'cart.PSM2.port_m': [-0.03, 0.08, 0.20], 'cart.PSM2.aim_m': [0.0, 0.0, 0.03],
    'cart.PSM2.roll_rad': 0.0,
    'cart.ECM.port_m': [-0.10, 0.0, 0.22], 'cart.ECM.aim_m': [0.0, 0.0, 0.03],
    'cart.ECM.roll_rad': 0.0,
    'cart.ECM.joint_positions': [0.0, 0.0, 0.03, 0.0],
}

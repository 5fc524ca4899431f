"""The patient-side cart as node parameters (``config/cart.yaml``), shared by arm_sim
and ik_controller: the parameter table and the checked :class:`CartSetup`."""
from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from isle_academy_ros.config import ParameterError
from isle_academy_ros.robot.arms import ARMS
from isle_academy_ros.robot.cart import CART_PARAMETER_DEFAULTS, ArmMount, CartSetup, \
    cart_from_parameters, mount_matrix
from isle_academy_ros.shell.parameters import Parameter, length

__all__ = ['CART_PARAMETERS', 'cart_from_values']

#: ``cart.<arm>.port_m`` / ``aim_m`` (3 numbers, m), ``roll_rad``, ``cart.ECM.joint_positions``.
CART_PARAMETERS = tuple(
    Parameter(name, default, length(len(default)) if isinstance(default, list) else None)
    for name, default in CART_PARAMETER_DEFAULTS.items())


def cart_from_values(node_name: str, values: Mapping[str, Any]) -> CartSetup:
    """The cart from the values read with :data:`CART_PARAMETERS`; ParameterError naming
    ``cart.<arm>.aim_m`` when an arm's aim point cannot give it a direction."""
    for arm in ARMS:
        mount = ArmMount(values[f'cart.{arm}.port_m'], values[f'cart.{arm}.aim_m'],
                         values[f'cart.{arm}.roll_rad'])
        try:
            mount_matrix(mount)
        except ValueError as err:
            raise ParameterError(node_name, f'cart.{arm}.aim_m', str(err)) from None
    return cart_from_parameters(values.__getitem__)

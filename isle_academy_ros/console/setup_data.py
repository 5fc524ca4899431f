"""The fixed data the page needs besides the topics, as JSON documents: the arms' base
frames in ``world`` (from ``config/cart.yaml``) and the pedal layout (``config/pedals.yaml``)."""
from __future__ import annotations

import json
from pathlib import Path

from isle_academy_ros.config import load_yaml

__all__ = ['console_setup']


def _mount_matrix():
    try:   # the cart module moves to isle_academy_ros.robot (issue 12)
        from isle_academy_ros.robot.cart import ArmMount, mount_matrix
    except ImportError:
        from isle_academy_ros.control.cart import ArmMount, mount_matrix
    return ArmMount, mount_matrix


def console_setup(cart_yaml: Path, pedals_yaml: Path) -> bytes:
    """``{"bases": {arm: 4×4 row-major T_world_base}, "pedals": [{name, foot, centre_m,
    size_m}], "block_m": [depth, width]}`` as JSON bytes."""
    from isle_academy_ros.pedals.layout import load_pedal_layout
    ArmMount, mount_matrix = _mount_matrix()
    cart = load_yaml(cart_yaml)['/**']['ros__parameters']['cart']
    bases = {}
    for arm in ('PSM1', 'PSM2', 'ECM'):
        mount = ArmMount(tuple(cart[arm]['port_m']), tuple(cart[arm]['aim_m']),
                         float(cart[arm].get('roll_rad', 0.0)))
        bases[arm] = [float(v) for v in mount_matrix(mount).reshape(-1)]
    layout = load_pedal_layout(pedals_yaml)
    pedals = [{'name': p.name, 'foot': p.foot, 'centre_m': [p.centre_x_m, p.centre_y_m],
               'size_m': [p.size_x_m, p.size_y_m]} for p in layout.pedals]
    return json.dumps({'bases': bases, 'ecm_joint_positions':
                       [float(v) for v in cart['ECM']['joint_positions']],
                       'pedals': pedals,
                       'block_m': [layout.block_depth_m, layout.block_width_m]}).encode()

"""The fixed data the page needs besides the topics, as JSON documents: the arms' base
frames in ``world`` (from ``config/cart.yaml``), the pedal layout (``config/pedals.yaml``),
where the pedals come from, and the viewer's default height (the tablet's state on
``/console/tablet/state`` then says what master_input uses)."""
from __future__ import annotations

import json
from pathlib import Path

from isle_academy_ros.config import node_parameters
from isle_academy_ros.input.vr_mapping import ViewerPlacement
from isle_academy_ros.robot.arms import ARMS
from isle_academy_ros.robot.cart import CART_PARAMETER_DEFAULTS, cart_from_parameters

__all__ = ['console_setup']


def console_setup(cart_yaml: Path, pedals_yaml: Path, pedals_from_feet: bool = False) -> bytes:
    """``{"bases": {arm: 4×4 row-major T_world_base}, "ecm_joint_positions", "pedals":
    [{name, foot, centre_m, size_m}], "block_m": [depth, width], "pedals_from_feet",
    "viewer_position_m"}`` as JSON bytes; the cart read as arm_sim reads it."""
    from isle_academy_ros.pedals.layout import load_pedal_layout
    values = node_parameters([cart_yaml], 'bridge')
    cart = cart_from_parameters(lambda name: values.get(name, CART_PARAMETER_DEFAULTS[name]),
                                source=str(cart_yaml))
    bases = {arm: [float(v) for v in cart.bases[arm].reshape(-1)] for arm in ARMS}
    layout = load_pedal_layout(pedals_yaml)
    pedals = [{'name': p.name, 'foot': p.foot, 'centre_m': [p.centre_x_m, p.centre_y_m],
               'size_m': [p.size_x_m, p.size_y_m]} for p in layout.pedals]
    return json.dumps({'bases': bases, 'ecm_joint_positions':
                       [float(v) for v in cart.ecm_joint_positions],
                       'pedals': pedals,
                       'block_m': [layout.block_depth_m, layout.block_width_m],
                       'pedals_from_feet': pedals_from_feet,
                       'viewer_position_m': list(ViewerPlacement.position_m)}).encode()

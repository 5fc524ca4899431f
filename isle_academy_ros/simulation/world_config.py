"""What the PyBullet world is configured with, and how its node's parameters make it:
plain data, importable without loading PyBullet (a node checks its parameters first)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from isle_academy_ros.robot.arms import PSM_HOME_JOINTS

__all__ = ['WorldConfig', 'world_config', 'SCENE_RATE_HZ', 'STATE_RATE_HZ']

#: How often (Hz of simulated time) the scene is reported: markers, instruments in view.
SCENE_RATE_HZ = 10.0
#: How often (Hz of simulated time) the arms' CRTK state is published: the dVRK's default
#: for its ROS state topics. Nothing in the graph needs more (the controller commands from
#: its own setpoint), and every state message costs each subscriber and the recorder.
STATE_RATE_HZ = 100.0


@dataclass(frozen=True)
class WorldConfig:
    """``bases``: T_world_base per arm (4×4); ``physics_rate_hz``: fixed step rate;
    ``contact_release_s``: a contact ends only after being absent this long, so a touch
    that flickers between solver steps counts once. Grasping: a grasp holds while the
    pull on it stays under ``grasp_release_force_n`` and the jaw setpoint stays within
    ``jaw_open_margin_rad`` of the angle it closed at; while holding, the jaws stop
    ``jaw_hold_ease_rad`` open from that angle and grip with at most
    ``jaw_hold_torque_nm`` each; after a ``contact_lost`` or ``pulled_out`` release
    the jaws take nothing for ``regrasp_after_slip_s``; a release counts as ``placed``
    when the object is on a target or tower (a ring with the goal through its hole, up to
    ``place_tolerance_m`` above a post's top; :mod:`~isle_academy_ros.simulation.placing`),
    else ``drop``.
    A movable prop whose centre goes below ``fell_below_z_m`` (world z) fell off the
    table."""
    psm_urdf: Path
    ecm_urdf: Path
    bases: dict
    psm_home: tuple[float, ...] = PSM_HOME_JOINTS
    ecm_joint_positions: tuple[float, ...] = (0.0, 0.0, 0.03, 0.0)
    physics_rate_hz: float = 1000.0
    gravity_m_s2: float = 9.81
    table_size_m: tuple[float, float, float] = (0.6, 0.8, 0.05)
    contact_release_s: float = 0.15
    position_gain: float = 0.3
    velocity_gain: float = 1.0
    grasp_release_force_n: float = 8.0
    jaw_open_margin_rad: float = 0.05
    jaw_closing_margin_rad: float = 0.01
    jaw_hold_ease_rad: float = 0.02
    jaw_hold_torque_nm: float = 0.02
    regrasp_after_slip_s: float = 0.2
    place_tolerance_m: float = 0.01
    fell_below_z_m: float = -0.01
    solver_iterations: int = 50


def world_config(get, *, psm_urdf: Path, ecm_urdf: Path, bases: dict,
                 ecm_joint_positions: tuple[float, ...]) -> WorldConfig:
    """The world's configuration from parameters (``get(name, default)``: a node's
    ``declare_parameter`` or a parameter file read headless; defaults from
    :class:`WorldConfig`) and the cart."""
    d = WorldConfig
    return WorldConfig(psm_urdf=psm_urdf, ecm_urdf=ecm_urdf, bases=bases,
                       psm_home=tuple(get('psm_home_joint_positions', list(d.psm_home))),
                       ecm_joint_positions=tuple(ecm_joint_positions),
                       physics_rate_hz=float(get('physics_rate_hz', d.physics_rate_hz)),
                       grasp_release_force_n=float(get('grasp_release_force_n',
                                                       d.grasp_release_force_n)))

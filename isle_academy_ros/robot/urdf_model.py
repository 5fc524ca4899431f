"""URDF of the PSM and ECM generated from their DH chains, so FK and URDF cannot drift.

Each DH joint becomes a URDF joint about (or along) z whose origin folds the constant part
of the modified-DH transform, ``Rx(alpha) Tx(a) Rz(theta_offset) Tz(d_offset)``, into
``xyz``/``rpy``; the joint motion ``Rz(q)`` / ``Tz(q)`` then follows, exactly as in
:func:`isle_academy_ros.robot.kinematics.dh_transform`. So every URDF link frame is the
DH frame of the same name (``chain.link_names``), and the root link ``base`` is the arm's
base frame {b}, the remote centre of motion (the simulation places it in the world).

Fixed links: ``tool_tip`` (the chain's tool tip {t}) on both arms; the ECM also has
``tip_0deg`` and ``tip_30deg`` (its scope tips). The PSM has two jaw links ``jaw_1`` and
``jaw_2`` on revolute joints ``jaw_1_joint`` / ``jaw_2_joint`` about the wrist-yaw axis: a
jaw angle θ sets both to θ/2; jaw_2 turns about −z, so the two open mirrored.

Geometry (collision = visual, SI units): the PSM shaft is a cylinder of radius 4 mm
along the instrument from the instrument carriage to just before the wrist, the wrist and
jaws are small boxes; the ECM scope is a 6 mm-radius cylinder ending at the camera tip.
The yaw and pitch links (which sit at the RCM) carry no collision shape, and the
insertion carriage is a small box well above the RCM, so nothing of the arm above the
port reaches a table. Masses are 0.05 to 1 kg; inertias are those of the shapes.

Run ``python -m isle_academy_ros.robot.urdf_model [output_dir]`` to rewrite
``urdf/psm.urdf`` and ``urdf/ecm.urdf`` (default: the ``urdf/`` folder of this checkout).
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from isle_academy_ros.robot.kinematics import (
    DH_SNAP, ECM_CHAIN, ECM_SCOPE_TIPS, PSM_CHAIN, PSM_JAW_LIMITS_RAD, Chain, Joint,
)
from isle_academy_ros.geometry.se3 import rot_z, rotation_to_rpy

__all__ = [
    'Shape', 'LinkBody', 'PSM_JAW_JOINTS', 'PSM_JAW_LINKS', 'JAW_EFFORT_NM',
    'JAW_VELOCITY_RAD_S', 'URDF_FILES', 'joint_origin', 'urdf_text', 'psm_urdf', 'ecm_urdf',
    'generated_urdfs', 'default_urdf_dir', 'write_urdfs', 'main',
]

#: PSM jaw joints (each turns by half the jaw angle) and their links.
PSM_JAW_JOINTS = ('jaw_1_joint', 'jaw_2_joint')
PSM_JAW_LINKS = ('jaw_1', 'jaw_2')
#: Drive limits of each jaw joint: N·m, rad/s.
JAW_EFFORT_NM = 0.3
JAW_VELOCITY_RAD_S = 6.0

#: Mass (kg) of the massless marker links (tool tip, scope tips).
MARKER_MASS_KG = 0.05
MARKER_RADIUS_M = 0.002

#: File name of each arm's URDF in the ``urdf/`` folder.
URDF_FILES = {'PSM': 'psm.urdf', 'ECM': 'ecm.urdf'}


@dataclass(frozen=True)
class Shape:
    """A primitive in its link frame: ``kind`` 'box' (``size`` x, y, z), 'cylinder'
    (``size`` radius, length; axis z) or 'sphere' (``size`` radius), centred at ``xyz``
    (m); ``collides`` False makes it visual only."""

    kind: str
    size: tuple[float, ...]
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    collides: bool = True
    colour: str = 'steel'


@dataclass(frozen=True)
class LinkBody:
    """Mass (kg) of a link, lumped into its shape (inertia and centre of mass)."""

    mass_kg: float
    shape: Shape


def _inertia(mass: float, shape: Shape) -> tuple[float, float, float]:
    """Principal moments (kg·m²) of a solid shape about its centre, axes of the link."""
    if shape.kind == 'box':
        x, y, z = shape.size
        return (mass * (y * y + z * z) / 12.0, mass * (x * x + z * z) / 12.0,
                mass * (x * x + y * y) / 12.0)
    if shape.kind == 'cylinder':
        r, h = shape.size
        side = mass * (3.0 * r * r + h * h) / 12.0
        return side, side, mass * r * r / 2.0
    if shape.kind == 'sphere':
        (r,) = shape.size
        moment = 0.4 * mass * r * r
        return moment, moment, moment
    raise ValueError(f'unknown shape kind {shape.kind!r}')


def _marker() -> LinkBody:
    return LinkBody(MARKER_MASS_KG, Shape('sphere', (MARKER_RADIUS_M,), collides=False,
                                          colour='marker'))


# Instrument dimensions (m).
PSM_SHAFT_RADIUS_M = 0.004
ECM_SCOPE_RADIUS_M = 0.006
_PSM_SHAFT_TOP, _PSM_SHAFT_END = -0.4162, -0.003      # along z of outer_roll_link
_ECM_SCOPE_TOP, _ECM_SCOPE_END = -0.3829, 0.0
_FINGER = (0.0012, 0.0100, 0.0030)                     # jaw finger box x, y, z
_FINGER_Y = 0.0055                                     # finger centre along the jaw


def _psm_bodies() -> dict[str, LinkBody]:
    shaft_length = _PSM_SHAFT_END - _PSM_SHAFT_TOP
    return {
        'base': LinkBody(1.0, Shape('sphere', (0.003,), collides=False, colour='marker')),
        'outer_yaw_link': LinkBody(1.0, Shape('sphere', (0.01,), collides=False)),
        'outer_pitch_link': LinkBody(1.0, Shape('sphere', (0.01,), collides=False)),
        'outer_insertion_link': LinkBody(0.5, Shape('box', (0.02, 0.02, 0.04),
                                                    (0.0, 0.0, -0.02), colour='dark')),
        'outer_roll_link': LinkBody(0.2, Shape(
            'cylinder', (PSM_SHAFT_RADIUS_M, shaft_length),
            (0.0, 0.0, (_PSM_SHAFT_END + _PSM_SHAFT_TOP) / 2.0), colour='dark')),
        'outer_wrist_pitch_link': LinkBody(0.05, Shape('box', (0.0091, 0.004, 0.006),
                                                       (0.00455, 0.0, 0.0))),
        'outer_wrist_yaw_link': LinkBody(0.05, Shape('box', (0.003, 0.003, 0.006))),
        'jaw_1': LinkBody(0.05, Shape('box', _FINGER, (-_FINGER[0] / 2, _FINGER_Y, 0.0))),
        'jaw_2': LinkBody(0.05, Shape('box', _FINGER, (_FINGER[0] / 2, _FINGER_Y, 0.0))),
        'tool_tip': _marker(),
    }


def _ecm_bodies() -> dict[str, LinkBody]:
    scope_length = _ECM_SCOPE_END - _ECM_SCOPE_TOP
    return {
        'base': LinkBody(1.0, Shape('sphere', (0.003,), collides=False, colour='marker')),
        'outer_yaw_link': LinkBody(1.0, Shape('sphere', (0.01,), collides=False)),
        'outer_pitch_link': LinkBody(1.0, Shape('sphere', (0.01,), collides=False)),
        'insertion_link': LinkBody(0.5, Shape('box', (0.04, 0.04, 0.06), (0.0, 0.0, -0.03),
                                              colour='dark')),
        'outer_roll_link': LinkBody(0.5, Shape(
            'cylinder', (ECM_SCOPE_RADIUS_M, scope_length),
            (0.0, 0.0, (_ECM_SCOPE_END + _ECM_SCOPE_TOP) / 2.0), colour='dark')),
        'tool_tip': _marker(),
        'tip_0deg': _marker(),
        'tip_30deg': _marker(),
    }


_COLOURS = {'steel': '0.75 0.75 0.78 1', 'dark': '0.15 0.15 0.17 1',
            'marker': '0.9 0.2 0.2 1'}


def _num(value: float) -> str:
    """Shortest round-trip text of a float, with values within DH_SNAP of 0 written 0."""
    value = float(value)
    if abs(value) < DH_SNAP:
        value = 0.0
    text = repr(value)
    return text[:-2] if text.endswith('.0') else text


def _vec(values) -> str:
    return ' '.join(_num(v) for v in values)


def _origin_of(T: np.ndarray) -> tuple[tuple[float, ...], tuple[float, ...]]:
    rpy = tuple(0.0 if abs(a) < DH_SNAP else a for a in rotation_to_rpy(T[:3, :3]))
    return tuple(float(v) for v in T[:3, 3]), rpy


def joint_origin(joint: Joint) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """URDF ``(xyz, rpy)`` (m, rad) of ``Rx(alpha) Tx(a) Rz(theta_offset) Tz(d_offset)``."""
    ca, sa = math.cos(joint.alpha_rad), math.sin(joint.alpha_rad)
    ca, sa = (0.0 if abs(ca) < DH_SNAP else ca), (0.0 if abs(sa) < DH_SNAP else sa)
    R = np.array([[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]]) @ rot_z(joint.theta_offset_rad)
    xyz = (joint.a_m, -sa * joint.d_offset_m, ca * joint.d_offset_m)
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, xyz
    return _origin_of(T)


def _link_xml(name: str, body: LinkBody) -> list[str]:
    shape = body.shape
    ixx, iyy, izz = _inertia(body.mass_kg, shape)
    if shape.kind == 'box':
        geometry = f'<box size="{_vec(shape.size)}"/>'
    elif shape.kind == 'cylinder':
        geometry = f'<cylinder radius="{_num(shape.size[0])}" length="{_num(shape.size[1])}"/>'
    else:
        geometry = f'<sphere radius="{_num(shape.size[0])}"/>'
    origin = f'<origin xyz="{_vec(shape.xyz)}" rpy="0 0 0"/>'
    lines = [
        f'  <link name="{name}">',
        '    <inertial>',
        f'      {origin}',
        f'      <mass value="{_num(body.mass_kg)}"/>',
        f'      <inertia ixx="{_num(ixx)}" ixy="0" ixz="0" iyy="{_num(iyy)}" iyz="0" '
        f'izz="{_num(izz)}"/>',
        '    </inertial>',
        '    <visual>',
        f'      {origin}',
        f'      <geometry>{geometry}</geometry>',
        f'      <material name="{shape.colour}"/>',
        '    </visual>',
    ]
    if shape.collides:
        lines += ['    <collision>', f'      {origin}', f'      <geometry>{geometry}</geometry>',
                  '    </collision>']
    lines.append('  </link>')
    return lines


def _joint_xml(name: str, kind: str, parent: str, child: str, origin, *, axis=None,
               limits=None) -> list[str]:
    xyz, rpy = origin
    lines = [f'  <joint name="{name}" type="{kind}">',
             f'    <parent link="{parent}"/>',
             f'    <child link="{child}"/>',
             f'    <origin xyz="{_vec(xyz)}" rpy="{_vec(rpy)}"/>']
    if axis is not None:
        lines.append(f'    <axis xyz="{_vec(axis)}"/>')
    if limits is not None:
        lower, upper, effort, velocity = limits
        lines.append(f'    <limit lower="{_num(lower)}" upper="{_num(upper)}" '
                     f'effort="{_num(effort)}" velocity="{_num(velocity)}"/>')
    lines.append('  </joint>')
    return lines


def urdf_text(chain: Chain, bodies: dict[str, LinkBody],
              fixed: list[tuple[str, str, np.ndarray]],
              jaws: list[tuple[str, str, float, tuple[float, float]]] = ()) -> str:
    """The URDF of ``chain``: links ``chain.link_names`` with ``bodies``; ``fixed`` extra
    links ``(name, parent, 4×4 origin)``; ``jaws`` revolute links
    ``(joint, link, axis sign, (lower, upper))`` on the last DH link."""
    robot = chain.name.lower()
    lines = ['<?xml version="1.0"?>',
             f'<!-- Generated by isle_academy_ros.robot.urdf_model from the {chain.name} '
             'DH chain: do not edit by hand. -->',
             f'<robot name="{robot}">']
    for colour, rgba in _COLOURS.items():
        lines += [f'  <material name="{colour}">', f'    <color rgba="{rgba}"/>',
                  '  </material>']
    names = chain.link_names
    lines += _link_xml(names[0], bodies[names[0]])
    for joint, parent, child in zip(chain.joints, names[:-1], names[1:]):
        lines += _link_xml(child, bodies[child])
        lines += _joint_xml(joint.name, joint.kind, parent, child, joint_origin(joint),
                            axis=(0.0, 0.0, 1.0),
                            limits=(joint.lower, joint.upper, joint.effort_limit,
                                    joint.velocity_limit))
    for joint_name, link, sign, (lower, upper) in jaws:
        lines += _link_xml(link, bodies[link])
        lines += _joint_xml(joint_name, 'revolute', names[-1], link,
                            ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)), axis=(0.0, 0.0, sign),
                            limits=(lower, upper, JAW_EFFORT_NM, JAW_VELOCITY_RAD_S))
    for link, parent, T in fixed:
        lines += _link_xml(link, bodies[link])
        lines += _joint_xml(f'{link}_joint', 'fixed', parent, link, _origin_of(T))
    lines.append('</robot>')
    return '\n'.join(lines) + '\n'


def psm_urdf() -> str:
    """URDF text of the PSM with the large needle driver."""
    half = (PSM_JAW_LIMITS_RAD[0] / 2.0, PSM_JAW_LIMITS_RAD[1] / 2.0)
    last = PSM_CHAIN.link_names[-1]
    jaws = [(PSM_JAW_JOINTS[0], PSM_JAW_LINKS[0], 1.0, half),
            (PSM_JAW_JOINTS[1], PSM_JAW_LINKS[1], -1.0, half)]
    return urdf_text(PSM_CHAIN, _psm_bodies(), [('tool_tip', last, PSM_CHAIN.tool_tip)], jaws)


def ecm_urdf() -> str:
    """URDF text of the ECM with its tool tip and 0° / 30° scope tips."""
    last = ECM_CHAIN.link_names[-1]
    fixed = [('tool_tip', last, ECM_CHAIN.tool_tip)]
    fixed += [(f'tip_{angle}deg', last, T) for angle, T in sorted(ECM_SCOPE_TIPS.items())]
    return urdf_text(ECM_CHAIN, _ecm_bodies(), fixed)


def generated_urdfs() -> dict[str, str]:
    """File name → URDF text of every arm."""
    return {URDF_FILES['PSM']: psm_urdf(), URDF_FILES['ECM']: ecm_urdf()}


def default_urdf_dir() -> Path:
    """The ``urdf/`` folder of this source checkout."""
    return Path(__file__).resolve().parents[2] / 'urdf'


def write_urdfs(directory: str | Path | None = None) -> list[Path]:
    """Write every generated URDF into ``directory`` (default :func:`default_urdf_dir`)."""
    directory = Path(directory) if directory is not None else default_urdf_dir()
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for name, text in generated_urdfs().items():
        path = directory / name
        path.write_text(text, encoding='utf-8')
        written.append(path)
    return written


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) > 1 or any(a.startswith('-') for a in args):
        print('usage: python -m isle_academy_ros.robot.urdf_model [output_dir]',
              file=sys.stderr)
        return 2
    for path in write_urdfs(args[0] if args else None):
        print(f'wrote {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())

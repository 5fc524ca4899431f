"""Modified-DH kinematic chains of the PSM and ECM arms (pure numpy).

Frames and conventions
----------------------
* The base frame {b} of each arm is its remote centre of motion (RCM): the first two
  joint axes (outer yaw, outer pitch) intersect there and the instrument shaft always
  passes through it.
* Link ``i`` carries the modified (Craig) DH frame {i}; the transform from {i-1} to {i} is
  ``Rx(alpha_i) Tx(a_i) Rz(theta_i) Tz(d_i)``. For a revolute joint ``theta_i = q_i +
  theta_offset`` and ``d_i = d_offset``; for a prismatic joint ``theta_i = theta_offset``
  and ``d_i = q_i + d_offset``. Joint ``i`` moves about / along the z axis of {i}.
* The tool tip {t} is the last DH frame followed by the chain's fixed ``tool_tip``
  transform (for the PSM the dVRK large needle driver offset: z along the jaws).
* Units: metres, radians; twists are ``(ω, v)`` (angular part first, as in
  :mod:`isle_academy_ros.geometry.se3`); Jacobians are 6×n with rows in that order.

The numbers are the public dVRK configuration values (psm-large-needle-driver, ecm).

>>> q = np.zeros(PSM_CHAIN.dof)
>>> T = forward_kinematics(PSM_CHAIN, q)
>>> T.shape
(4, 4)
>>> bool(np.allclose(space_jacobian(PSM_CHAIN, q)[:3, 0], link_frames(PSM_CHAIN, q)[1][:3, 2]))
True
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from isle_academy_ros.geometry.se3 import rot_x

__all__ = [
    'Joint', 'Chain', 'PSM_CHAIN', 'ECM_CHAIN', 'ECM_SCOPE_TIPS', 'PSM_JAW_LIMITS_RAD',
    'PSM_TOOL_TIP', 'dh_transform', 'link_frames', 'link_frames_batch', 'forward_kinematics',
    'space_jacobian', 'body_jacobian', 'forward_kinematics_and_body_jacobian',
    'clamp_to_limits', 'within_limits', 'insertion_index', 'insertion_depth_m',
    'insertion_for_depth', 'check_joint_vector',
]

REVOLUTE = 'revolute'
PRISMATIC = 'prismatic'

#: cos/sin of a constant DH angle closer to 0 than this are taken as exactly 0, so that
#: alpha = ±π/2 gives exact axis swaps (the URDF writer snaps the same way).
DH_SNAP = 1e-15


@dataclass(frozen=True)
class Joint:
    """One modified-DH joint and its limits.

    ``alpha_rad``, ``a_m``, ``theta_offset_rad``, ``d_offset_m`` are the DH parameters
    (rad, m). ``lower``/``upper`` are the joint limits, ``velocity_limit`` the speed limit
    and ``effort_limit`` the drive limit, in the joint's own units: rad, rad/s, N·m for a
    revolute joint; m, m/s, N for a prismatic one.
    """

    name: str
    kind: str
    alpha_rad: float
    a_m: float
    theta_offset_rad: float
    d_offset_m: float
    lower: float
    upper: float
    velocity_limit: float
    effort_limit: float

    def __post_init__(self):
        if self.kind not in (REVOLUTE, PRISMATIC):
            raise ValueError(f"joint '{self.name}': kind must be 'revolute' or "
                             f"'prismatic', got {self.kind!r}")
        values = (self.alpha_rad, self.a_m, self.theta_offset_rad, self.d_offset_m,
                  self.lower, self.upper, self.velocity_limit, self.effort_limit)
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"joint '{self.name}': parameters must be finite, got {values}")
        if not self.lower < self.upper:
            raise ValueError(f"joint '{self.name}': lower limit {self.lower} must be below "
                             f'upper limit {self.upper}')
        if self.velocity_limit <= 0.0 or self.effort_limit <= 0.0:
            raise ValueError(f"joint '{self.name}': velocity and effort limits must be "
                             'positive')

    @property
    def is_prismatic(self) -> bool:
        return self.kind == PRISMATIC


@dataclass(frozen=True, eq=False)
class Chain:
    """A serial chain: its joints from the base {b} outwards and the fixed 4×4 transform
    ``tool_tip`` from the last DH frame to the tool tip {t}.

    ``link_names`` are the names of the base link and of the link after each joint
    (``'base'``, then ``'<joint name>_link'``); the URDF uses the same names.
    """

    name: str
    joints: tuple[Joint, ...]
    tool_tip: np.ndarray

    def __post_init__(self):
        tip = np.array(self.tool_tip, dtype=float)
        if tip.shape != (4, 4) or not np.all(np.isfinite(tip)):
            raise ValueError(f"chain '{self.name}': tool_tip must be a finite 4×4 transform")
        tip.setflags(write=False)
        object.__setattr__(self, 'tool_tip', tip)
        object.__setattr__(self, 'joints', tuple(self.joints))
        names = [j.name for j in self.joints]
        if len(set(names)) != len(names):
            raise ValueError(f"chain '{self.name}': duplicate joint names {names}")

    @property
    def dof(self) -> int:
        """Number of joints n."""
        return len(self.joints)

    @cached_property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    @cached_property
    def link_names(self) -> tuple[str, ...]:
        return ('base',) + tuple(f'{j.name}_link' for j in self.joints)

    @cached_property
    def lower(self) -> np.ndarray:
        """Lower joint limits, n-vector (rad or m)."""
        return _frozen(np.array([j.lower for j in self.joints]))

    @cached_property
    def upper(self) -> np.ndarray:
        """Upper joint limits, n-vector (rad or m)."""
        return _frozen(np.array([j.upper for j in self.joints]))

    @cached_property
    def prismatic_mask(self) -> np.ndarray:
        """Boolean n-vector, True for prismatic joints."""
        return _frozen(np.array([j.is_prismatic for j in self.joints]))

    @cached_property
    def _tables(self) -> _DHTables:
        return _DHTables(self)


def _frozen(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


def _snap(value: float) -> float:
    return 0.0 if abs(value) < DH_SNAP else value


class _DHTables:
    """Per-chain constants laid out for vectorised evaluation (built once, cached).

    With ``c = cos(theta)``, ``s = sin(theta)`` the modified-DH link transform is
    ``[[c, -s, 0, a], [ca s, ca c, -sa, -sa d], [sa s, sa c, ca, ca d], [0, 0, 0, 1]]``,
    linear in ``(c, s, d, 1)``: its 16 entries are ``c K_c + s K_s + d K_d + K_1``.
    """

    def __init__(self, chain: Chain):
        joints = chain.joints
        n = self.n = len(joints)
        ca = np.array([_snap(math.cos(j.alpha_rad)) for j in joints])
        sa = np.array([_snap(math.sin(j.alpha_rad)) for j in joints])
        self.theta0 = np.array([j.theta_offset_rad for j in joints])
        self.d0 = np.array([j.d_offset_m for j in joints])
        self.prismatic = np.array([float(j.is_prismatic) for j in joints])
        self.revolute = 1.0 - self.prismatic
        K_c, K_s, K_d, K_1 = (np.zeros((n, 4, 4)) for _ in range(4))
        K_c[:, 0, 0], K_s[:, 0, 1] = 1.0, -1.0
        K_s[:, 1, 0], K_c[:, 1, 1] = ca, ca
        K_s[:, 2, 0], K_c[:, 2, 1] = sa, sa
        K_d[:, 1, 3], K_d[:, 2, 3] = -sa, ca
        K_1[:, 0, 3] = [j.a_m for j in joints]
        K_1[:, 1, 2], K_1[:, 2, 2], K_1[:, 3, 3] = -sa, ca, 1.0
        #: n×4×16: row k of joint i holds the entries multiplied by (c, s, d, 1)[k].
        self.K = np.stack([K_c, K_s, K_d, K_1], axis=1).reshape(n, 4, 16)
        self.tool_tip = chain.tool_tip


_EYE4 = np.eye(4)

#: Levi-Civita tensor as a 9×3 matrix: (a ⊗ b).reshape(9) @ _CROSS = a × b.
_CROSS = np.zeros((9, 3))
for _i, _j, _k, _sign in ((0, 1, 2, 1), (1, 2, 0, 1), (2, 0, 1, 1),
                          (0, 2, 1, -1), (1, 0, 2, -1), (2, 1, 0, -1)):
    _CROSS[3 * _j + _k, _i] = _sign


def _cross_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross products of two m×3 arrays (faster than np.cross for small m)."""
    return (a[:, :, None] * b[:, None, :]).reshape(-1, 9) @ _CROSS


def check_joint_vector(chain: Chain, q) -> np.ndarray:
    """``q`` as a float n-vector; ``ValueError`` if it has the wrong length or is not finite."""
    q = np.asarray(q, dtype=float)
    if q.shape != (chain.dof,):
        raise ValueError(f"{chain.name}: expected {chain.dof} joint values "
                         f'{list(chain.joint_names)}, got shape {q.shape}')
    if not np.all(np.isfinite(q)):
        raise ValueError(f'{chain.name}: joint values must be finite, got {q.tolist()}')
    return q


def dh_transform(joint: Joint, q: float) -> np.ndarray:
    """The 4×4 transform from frame {i-1} to {i} of ``joint`` at joint value ``q`` (rad or m)."""
    if joint.is_prismatic:
        theta, d = joint.theta_offset_rad, q + joint.d_offset_m
    else:
        theta, d = q + joint.theta_offset_rad, joint.d_offset_m
    ca, sa = _snap(math.cos(joint.alpha_rad)), _snap(math.sin(joint.alpha_rad))
    ct, st = math.cos(theta), math.sin(theta)
    return np.array([
        [ct, -st, 0.0, joint.a_m],
        [ca * st, ca * ct, -sa, -sa * d],
        [sa * st, sa * ct, ca, ca * d],
        [0.0, 0.0, 0.0, 1.0],
    ])


def _link_stack(tables: _DHTables, q: np.ndarray) -> np.ndarray:
    """(n+1)×4×4 array: frame {i} in {b} for i = 0..n ({0} = {b})."""
    theta = tables.theta0 + tables.revolute * q
    basis = np.empty((tables.n, 1, 4))
    basis[:, 0, 0] = np.cos(theta)
    basis[:, 0, 1] = np.sin(theta)
    basis[:, 0, 2] = tables.d0 + tables.prismatic * q
    basis[:, 0, 3] = 1.0
    A = (basis @ tables.K).reshape(tables.n, 4, 4)     # link transforms {i-1} -> {i}
    frames = np.empty((tables.n + 1, 4, 4))
    frames[0] = _EYE4
    frames[1] = A[0]
    for i in range(1, tables.n):
        np.matmul(frames[i], A[i], out=frames[i + 1])
    return frames


def link_frames(chain: Chain, q) -> list[np.ndarray]:
    """The pose of every link frame in the base frame {b}: n+1 4×4 transforms, the base
    (identity) first, then DH frame {1} .. {n} (named by ``chain.link_names``).

    The tool tip is not included: see :func:`forward_kinematics`.
    """
    q = check_joint_vector(chain, q)
    return list(_link_stack(chain._tables, q))


def link_frames_batch(chain: Chain, Q) -> np.ndarray:
    """:func:`link_frames` of N joint vectors at once: ``Q`` is N×n, the result
    N×(n+1)×4×4 (base first), every frame in the base frame {b}."""
    Q = np.asarray(Q, dtype=float)
    if Q.ndim != 2 or Q.shape[1] != chain.dof or not np.all(np.isfinite(Q)):
        raise ValueError(f'{chain.name}: expected N×{chain.dof} finite joint values, '
                         f'got shape {Q.shape}')
    tables = chain._tables
    theta = tables.theta0 + tables.revolute * Q
    basis = np.empty((len(Q), tables.n, 1, 4))
    basis[..., 0, 0] = np.cos(theta)
    basis[..., 0, 1] = np.sin(theta)
    basis[..., 0, 2] = tables.d0 + tables.prismatic * Q
    basis[..., 0, 3] = 1.0
    A = (basis @ tables.K).reshape(len(Q), tables.n, 4, 4)
    frames = np.empty((len(Q), tables.n + 1, 4, 4))
    frames[:, 0] = _EYE4
    frames[:, 1] = A[:, 0]
    for i in range(1, tables.n):
        np.matmul(frames[:, i], A[:, i], out=frames[:, i + 1])
    return frames


def forward_kinematics(chain: Chain, q) -> np.ndarray:
    """The tool-tip pose T_b_t (4×4) in the base frame {b} (the RCM) at joints ``q``."""
    q = check_joint_vector(chain, q)
    return _link_stack(chain._tables, q)[-1] @ chain.tool_tip


def _space_columns(tables: _DHTables, frames: np.ndarray) -> np.ndarray:
    """6×n space Jacobian from the stacked link frames.

    Revolute joint i: ``(z_i, o_i × z_i)`` (axis z_i through o_i, both in {b});
    prismatic: ``(0, z_i)``.
    """
    z = frames[1:, :3, 2]          # joint axes in {b}, n×3
    o = frames[1:, :3, 3]          # points on the axes in {b}, n×3
    w = z * tables.revolute[:, None]
    J = np.empty((6, tables.n))
    J[:3] = w.T
    J[3:] = (_cross_rows(o, w) + z * tables.prismatic[:, None]).T
    return J


def space_jacobian(chain: Chain, q) -> np.ndarray:
    """The 6×n space Jacobian J_s: column i is the twist ``(ω, v)`` in {b} of joint i at
    unit speed (rad/s or m/s), so that the spatial twist of the tool is ``J_s q̇``."""
    q = check_joint_vector(chain, q)
    tables = chain._tables
    return _space_columns(tables, _link_stack(tables, q))


def forward_kinematics_and_body_jacobian(chain: Chain, q) -> tuple[np.ndarray, np.ndarray]:
    """Tool-tip pose T_b_t (4×4, in {b}) and the 6×n body Jacobian in the tool-tip frame {t},
    from one pass over the chain (what the IK needs each iteration). ``q`` is not
    validated here: the caller guarantees a finite n-vector."""
    tables = chain._tables
    frames = _link_stack(tables, q)
    T = frames[-1] @ tables.tool_tip
    R, p = T[:3, :3], T[:3, 3]
    z = frames[1:, :3, 2] @ R              # joint axes in {t}, n×3
    o = (frames[1:, :3, 3] - p) @ R        # points on the axes in {t}, n×3
    w = z * tables.revolute[:, None]
    J_b = np.empty((6, tables.n))
    J_b[:3] = w.T
    J_b[3:] = (_cross_rows(o, w) + z * tables.prismatic[:, None]).T
    return T, J_b


def body_jacobian(chain: Chain, q) -> np.ndarray:
    """The 6×n body Jacobian J_b in the tool-tip frame {t}: the tool's body twist
    ``(ω, v)`` (rad/s, m/s, in {t}) is ``J_b q̇``; ``J_b = Ad(T_b_t⁻¹) J_s``."""
    q = check_joint_vector(chain, q)
    return forward_kinematics_and_body_jacobian(chain, q)[1]


def clamp_to_limits(chain: Chain, q) -> np.ndarray:
    """``q`` clipped into ``[lower, upper]`` joint by joint (a new array)."""
    q = check_joint_vector(chain, q)
    return np.clip(q, chain.lower, chain.upper)


def within_limits(chain: Chain, q, *, tolerance: float = 0.0) -> bool:
    """True when every joint value lies in ``[lower - tolerance, upper + tolerance]``."""
    q = check_joint_vector(chain, q)
    return bool(np.all(q >= chain.lower - tolerance) and np.all(q <= chain.upper + tolerance))


def insertion_index(chain: Chain) -> int:
    """Index of the insertion (the only prismatic) joint of an RCM arm."""
    indices = [i for i, j in enumerate(chain.joints) if j.is_prismatic]
    if len(indices) != 1:
        raise ValueError(f"{chain.name}: expected exactly one prismatic joint, found "
                         f'{len(indices)}')
    return indices[0]


def _shaft_end_offset_m(chain: Chain) -> float:
    """Depth beyond the RCM of the shaft end at zero insertion (m).

    The shaft end is the origin of the frame after the insertion joint (the roll frame:
    the PSM wrist-pitch axis, the ECM camera tip). The insertion axis passes through the
    RCM (joints before it have a = d = 0) and the roll joint continues along it
    (alpha = a = 0), so the shaft end sits at depth ``q_ins + d_ins + d_roll`` on that axis.
    """
    k = insertion_index(chain)
    before = chain.joints[:k]
    if any(j.a_m != 0.0 or j.d_offset_m != 0.0 for j in before):
        raise ValueError(f'{chain.name}: the joints before insertion must meet at the RCM')
    depth = chain.joints[k].d_offset_m
    if k + 1 < chain.dof:
        roll = chain.joints[k + 1]
        if roll.alpha_rad != 0.0 or roll.a_m != 0.0:
            raise ValueError(f'{chain.name}: the joint after insertion must share its axis')
        depth += roll.d_offset_m
    return depth


def insertion_depth_m(chain: Chain, q) -> float:
    """How far (m) the shaft end is beyond the RCM along the shaft at joints ``q``
    (negative: still outside the body). PSM: ``q_insertion - 0.0156``; ECM:
    ``q_insertion + 0.0007``."""
    q = check_joint_vector(chain, q)
    return float(q[insertion_index(chain)] + _shaft_end_offset_m(chain))


def insertion_for_depth(chain: Chain, depth_m: float) -> float:
    """The insertion joint value (m) that puts the shaft end ``depth_m`` beyond the RCM."""
    return float(depth_m - _shaft_end_offset_m(chain))


# ---------------------------------------------------------------------------------------
# dVRK arms (values from the public dVRK configuration files, SI units).

_HALF_PI = math.pi / 2


def _revolute(name, alpha, a, offset, d, lower, upper, velocity, effort):
    return Joint(name, REVOLUTE, alpha, a, offset, d, lower, upper, velocity, effort)


def _prismatic(name, alpha, a, theta, offset, lower, upper, velocity, effort):
    return Joint(name, PRISMATIC, alpha, a, theta, offset, lower, upper, velocity, effort)


#: Large needle driver tool-tip offset from the wrist-yaw frame {6}: z along the jaws,
#: 10.2 mm beyond the wrist-yaw axis.
PSM_TOOL_TIP = np.array([
    [0.0, -1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0102],
    [-1.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 1.0],
])

#: Jaw opening range (rad) of the large needle driver; not part of the 6-joint chain.
PSM_JAW_LIMITS_RAD = (-0.698, 1.396)

#: PSM with the large needle driver: 6 joints, base {b} at the RCM.
PSM_CHAIN = Chain('PSM', (
    _revolute('outer_yaw', _HALF_PI, 0.0, _HALF_PI, 0.0, -1.588, 1.588, 3.0, 20.0),
    _revolute('outer_pitch', -_HALF_PI, 0.0, -_HALF_PI, 0.0, -0.925, 0.925, 3.0, 20.0),
    _prismatic('outer_insertion', _HALF_PI, 0.0, 0.0, -0.4318, 0.0, 0.240, 0.5, 50.0),
    _revolute('outer_roll', 0.0, 0.0, 0.0, 0.4162, -4.538, 4.538, 6.0, 1.0),
    _revolute('outer_wrist_pitch', -_HALF_PI, 0.0, -_HALF_PI, 0.0, -1.396, 1.396, 6.0, 1.0),
    _revolute('outer_wrist_yaw', -_HALF_PI, 0.0091, -_HALF_PI, 0.0, -1.396, 1.396, 6.0, 1.0),
), PSM_TOOL_TIP)

#: Endoscope tips of the ECM, from the roll frame {4}: keyed by scope angle in degrees.
#: The 30° scope looks 30° off the shaft: a -30° rotation about the tip x axis (the
#: opposite mounting of the same scope is +30°).
ECM_SCOPE_TIPS = {
    0: _frozen(np.eye(4)),
    30: _frozen(np.block([[rot_x(math.radians(-30.0)), np.zeros((3, 1))],
                          [np.zeros((1, 3)), np.ones((1, 1))]])),
}

#: ECM: 4 joints, base {b} at the RCM; its tool tip is the 0° scope tip.
ECM_CHAIN = Chain('ECM', (
    _revolute('outer_yaw', _HALF_PI, 0.0, _HALF_PI, 0.0, -_HALF_PI, _HALF_PI, 2.0, 30.0),
    _revolute('outer_pitch', -_HALF_PI, 0.0, -_HALF_PI, 0.0, -0.768, 1.134, 2.0, 30.0),
    _prismatic('insertion', _HALF_PI, 0.0, 0.0, -0.3822, 0.0, 0.255, 0.3, 50.0),
    _revolute('outer_roll', 0.0, 0.0, 0.0, 0.3829, -1.552, 1.552, 3.0, 2.0),
), ECM_SCOPE_TIPS[0])

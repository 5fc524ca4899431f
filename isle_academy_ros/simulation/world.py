"""The PyBullet world: the arms of ``urdf/`` on their cart mounts, the table, scenario
props, position drives, and contact events.

Everything here runs on one thread (the owner of the PyBullet client). Frames: ``world``
(see :mod:`isle_academy_ros.geometry.frames`); SI units; time stamps int ns of sim time.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pybullet
from pybullet_utils.bullet_client import BulletClient

from isle_academy_ros.geometry import quaternion_to_rotation, transform
from isle_academy_ros.geometry import rotation_to_quaternion

__all__ = ['WorldConfig', 'World', 'ArmState', 'TABLE_NAME', 'PSM_ARMS']

TABLE_NAME = 'table'
PSM_ARMS = ('PSM1', 'PSM2')
PSM_JOINTS = ('outer_yaw', 'outer_pitch', 'outer_insertion', 'outer_roll',
              'outer_wrist_pitch', 'outer_wrist_yaw')
ECM_JOINTS = ('outer_yaw', 'outer_pitch', 'insertion', 'outer_roll')
JAW_JOINTS = ('jaw_1_joint', 'jaw_2_joint')


@dataclass(frozen=True)
class WorldConfig:
    """``bases``: T_world_base per arm (4×4); ``physics_rate_hz``: fixed step rate;
    ``contact_release_s``: a contact ends only after being absent this long, so a touch
    that flickers between solver steps counts once."""
    psm_urdf: Path
    ecm_urdf: Path
    bases: dict
    psm_home: tuple[float, ...] = (0.0, 0.0, 0.12, 0.0, 0.0, 0.0)
    ecm_joint_positions: tuple[float, ...] = (0.0, 0.0, 0.03, 0.0)
    physics_rate_hz: float = 1000.0
    gravity_m_s2: float = 9.81
    table_size_m: tuple[float, float, float] = (0.6, 0.8, 0.05)
    contact_release_s: float = 0.15
    position_gain: float = 0.3
    velocity_gain: float = 1.0


@dataclass
class ArmState:
    """Joint positions (rad, m), velocities and efforts of one arm, and its tip pose."""
    names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray
    tip_world: np.ndarray
    setpoint: np.ndarray
    jaw_position: float = 0.0
    jaw_setpoint: float = 0.0


@dataclass
class _Contact:
    first_ns: int
    last_ns: int
    max_force_n: float
    position: tuple


@dataclass
class _Body:
    uid: int
    name: str
    role: str
    repetition: int | None = None


@dataclass
class _Arm:
    uid: int
    joints: list[int]
    jaw_joints: list[int]
    tip_link: int
    link_names: dict
    lower: np.ndarray = field(default=None)
    upper: np.ndarray = field(default=None)
    max_force: np.ndarray = field(default=None)
    max_velocity: np.ndarray = field(default=None)
    setpoint: np.ndarray = field(default=None)
    jaw_setpoint: float = 0.0


class World:
    """One PyBullet world in DIRECT mode (or GUI when ``gui``)."""

    def __init__(self, config: WorldConfig, gui: bool = False) -> None:
        self.config = config
        self.client = BulletClient(connection_mode=pybullet.GUI if gui else pybullet.DIRECT)
        c = self.client
        c.setPhysicsEngineParameter(fixedTimeStep=1.0 / config.physics_rate_hz,
                                    numSolverIterations=50)
        c.setGravity(0.0, 0.0, -config.gravity_m_s2)
        self.step_ns = int(round(1e9 / config.physics_rate_hz))
        self.time_ns = 0
        self.bodies: dict[int, _Body] = {}
        self.props: dict[str, int] = {}
        self.scene_repetition: int | None = None
        self._contacts: dict[tuple, _Contact] = {}
        self._add_table()
        self.arms: dict[str, _Arm] = {}
        for arm in PSM_ARMS:
            self.arms[arm] = self._load_arm(arm, config.psm_urdf, PSM_JOINTS, JAW_JOINTS,
                                            'tool_tip', config.psm_home)
        self.arms['ECM'] = self._load_arm('ECM', config.ecm_urdf, ECM_JOINTS, (), 'tip_0deg',
                                          config.ecm_joint_positions)

    # -- building -----------------------------------------------------------------------
    def _add_table(self) -> None:
        c = self.client
        half = [s / 2 for s in self.config.table_size_m]
        shape = c.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half)
        visual = c.createVisualShape(pybullet.GEOM_BOX, halfExtents=half,
                                     rgbaColor=[0.55, 0.45, 0.35, 1.0])
        uid = c.createMultiBody(0.0, shape, visual, basePosition=[0.0, 0.0, -half[2]])
        self.bodies[uid] = _Body(uid, TABLE_NAME, 'environment')

    def _load_arm(self, arm, urdf, joint_names, jaw_names, tip_name, home) -> _Arm:
        c = self.client
        base = self.config.bases[arm]
        uid = c.loadURDF(str(urdf), basePosition=base[:3, 3].tolist(),
                         baseOrientation=rotation_to_quaternion(base[:3, :3]).tolist(),
                         useFixedBase=True, flags=pybullet.URDF_USE_INERTIA_FROM_FILE)
        by_name, link_names = {}, {-1: 'base'}
        for j in range(c.getNumJoints(uid)):
            info = c.getJointInfo(uid, j)
            by_name[info[1].decode()] = (j, info)
            link_names[j] = info[12].decode()
        missing = [n for n in (*joint_names, *jaw_names) if n not in by_name]
        if missing or tip_name not in link_names.values():
            raise ValueError(f'{urdf}: missing joints {missing} or link {tip_name!r}')
        joints = [by_name[n][0] for n in joint_names]
        state = _Arm(uid, joints, [by_name[n][0] for n in jaw_names],
                     next(j for j, n in link_names.items() if n == tip_name), link_names)
        state.lower = np.array([by_name[n][1][8] for n in joint_names])
        state.upper = np.array([by_name[n][1][9] for n in joint_names])
        state.max_force = np.array([by_name[n][1][10] for n in joint_names])
        state.max_velocity = np.array([by_name[n][1][11] for n in joint_names])
        state.setpoint = np.clip(np.asarray(home, dtype=float), state.lower, state.upper)
        for j, q in zip(joints, state.setpoint):
            c.resetJointState(uid, j, float(q))
        for j in range(c.getNumJoints(uid)):  # no default velocity motors fighting ours
            c.setJointMotorControl2(uid, j, pybullet.VELOCITY_CONTROL, force=0.0)
        self.bodies[uid] = _Body(uid, arm, 'instrument' if arm != 'ECM' else 'camera')
        self._apply_drives(state)
        return state

    def _apply_drives(self, arm: _Arm) -> None:
        c = self.client
        for j, q, force, velocity in zip(arm.joints, arm.setpoint, arm.max_force,
                                         arm.max_velocity):
            c.setJointMotorControl2(arm.uid, j, pybullet.POSITION_CONTROL, targetPosition=float(q),
                                    force=float(force), maxVelocity=float(velocity),
                                    positionGain=self.config.position_gain,
                                    velocityGain=self.config.velocity_gain)
        for j in arm.jaw_joints:  # the URDF mirrors jaw_2's axis: each opens by half
            info = c.getJointInfo(arm.uid, j)
            c.setJointMotorControl2(arm.uid, j, pybullet.POSITION_CONTROL,
                                    targetPosition=arm.jaw_setpoint / 2.0,
                                    force=float(info[10]), maxVelocity=float(info[11]),
                                    positionGain=self.config.position_gain,
                                    velocityGain=self.config.velocity_gain)

    def set_scene(self, scene: dict) -> None:
        """Replace all props by those of ``scene`` (see scenarios.definition)."""
        c = self.client
        for uid in self.props.values():
            c.removeBody(uid)
            self.bodies.pop(uid, None)
        self.props.clear()
        self._contacts = {k: v for k, v in self._contacts.items() if k[2] in self.bodies}
        self.scene_repetition = scene.get('repetition')
        for prop in scene.get('props', []):
            uid = self._create_prop(prop)
            self.props[prop['name']] = uid
            self.bodies[uid] = _Body(uid, prop['name'], prop['role'], self.scene_repetition)

    def _create_prop(self, prop: dict) -> int:
        c = self.client
        colours = {'glass': [0.6, 0.8, 1.0, 0.35], 'target': [0.9, 0.2, 0.2, 1.0],
                   'environment': [0.5, 0.5, 0.5, 1.0], 'movable': [0.2, 0.7, 0.3, 1.0]}
        rgba = colours.get(prop['role'], [0.8, 0.8, 0.8, 1.0])
        if prop['shape'] == 'box':
            half = [s / 2 for s in prop['size_m']]
            shape = c.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half)
            visual = c.createVisualShape(pybullet.GEOM_BOX, halfExtents=half, rgbaColor=rgba)
        elif prop['shape'] == 'sphere':
            shape = c.createCollisionShape(pybullet.GEOM_SPHERE, radius=prop['radius_m'])
            visual = c.createVisualShape(pybullet.GEOM_SPHERE, radius=prop['radius_m'],
                                         rgbaColor=rgba)
        else:
            shape = c.createCollisionShape(pybullet.GEOM_CYLINDER, radius=prop['radius_m'],
                                           height=prop['length_m'])
            visual = c.createVisualShape(pybullet.GEOM_CYLINDER, radius=prop['radius_m'],
                                         length=prop['length_m'], rgbaColor=rgba)
        return c.createMultiBody(prop.get('mass_kg') or 0.0, shape, visual,
                                 basePosition=prop['position_m'],
                                 baseOrientation=prop['orientation_xyzw'])

    # -- commands -----------------------------------------------------------------------
    def set_joint_setpoint(self, arm: str, q: np.ndarray) -> None:
        """New drive targets (rad, m), clipped to the joint limits."""
        state = self.arms[arm]
        state.setpoint = np.clip(np.asarray(q, dtype=float), state.lower, state.upper)
        self._apply_drives(state)

    def set_jaw_setpoint(self, arm: str, jaw_rad: float) -> None:
        state = self.arms[arm]
        state.jaw_setpoint = float(jaw_rad)
        self._apply_drives(state)

    # -- stepping -----------------------------------------------------------------------
    def step(self) -> list[dict]:
        """Advance one fixed step; return the contact events it produced."""
        self.client.stepSimulation()
        self.time_ns += self.step_ns
        return self._update_contacts()

    def _update_contacts(self) -> list[dict]:
        c = self.client
        seen: dict[tuple, tuple] = {}
        for arm in PSM_ARMS:
            state = self.arms[arm]
            for point in c.getContactPoints(bodyA=state.uid):
                other = point[2]
                if other == state.uid or other not in self.bodies:
                    continue
                key = (arm, state.link_names.get(point[3], str(point[3])), other)
                force = float(point[9])
                if key not in seen or force > seen[key][0]:
                    seen[key] = (force, tuple(round(v, 5) for v in point[5]))
        events = []
        for key, (force, position) in seen.items():
            contact = self._contacts.get(key)
            if contact is None:
                self._contacts[key] = _Contact(self.time_ns, self.time_ns, force, position)
                events.append(self._contact_event('contact_begin', key, force, position))
            else:
                contact.last_ns = self.time_ns
                contact.max_force_n = max(contact.max_force_n, force)
        release_ns = int(self.config.contact_release_s * 1e9)
        for key in [k for k, v in self._contacts.items()
                    if k not in seen and self.time_ns - v.last_ns > release_ns]:
            contact = self._contacts.pop(key)
            events.append(self._contact_event('contact_end', key, contact.max_force_n,
                                              contact.position))
        return events

    def _contact_event(self, kind: str, key: tuple, force: float, position: tuple) -> dict:
        arm, part, other = key
        body = self.bodies.get(other) or _Body(other, f'body_{other}', 'unknown')
        role = body.role if body.role != 'instrument' else 'instrument'
        return {'type': kind, 'instrument': arm, 'part': part, 'body': body.name,
                'role': role, 'repetition': body.repetition, 'force_n': round(force, 4),
                'position_m': list(position), 'stamp_ns': self.time_ns}

    # -- state --------------------------------------------------------------------------
    def arm_state(self, arm: str) -> ArmState:
        c = self.client
        state = self.arms[arm]
        joints = c.getJointStates(state.uid, state.joints)
        tip = c.getLinkState(state.uid, state.tip_link, computeForwardKinematics=True)
        tip_world = transform(quaternion_to_rotation(tip[5]), tip[4])
        names = PSM_JOINTS if arm in PSM_ARMS else ECM_JOINTS
        jaw = 0.0
        if state.jaw_joints:
            a, b = c.getJointStates(state.uid, state.jaw_joints)
            jaw = a[0] + b[0]
        return ArmState(names, np.array([j[0] for j in joints]), np.array([j[1] for j in joints]),
                        np.array([j[3] for j in joints]), tip_world, state.setpoint.copy(),
                        jaw, state.jaw_setpoint)

    def close(self) -> None:
        try:
            self.client.disconnect()
        except pybullet.error:
            pass

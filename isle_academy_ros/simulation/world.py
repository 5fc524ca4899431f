"""The PyBullet world: the arms of ``urdf/`` on their cart mounts, the table, scenario
props, position drives, contact monitoring, grasping, breakable and detachable props,
and the endoscope image.

Everything here runs on one thread (the owner of the PyBullet client). Frames: ``world``
(see :mod:`isle_academy_ros.geometry.frames`); SI units; time stamps int ns of sim time.

Events (dicts, see docs/interfaces.md ``/sim/events``) come out of :meth:`World.step`:
``contact_begin`` / ``contact_end`` for every instrument contact, and besides them
``instrument_collision``, ``environment_collision``, ``excessive_force``,
``glass_broken``, ``tower_detached``, ``grasp``, ``release``, ``drop``, ``placed`` and
``object_fell``. :attr:`World.counters` counts each type.
"""
from __future__ import annotations

import collections
import math
from dataclasses import dataclass, field

import numpy as np
import pybullet
from pybullet_utils.bullet_client import BulletClient

from isle_academy_ros.geometry import inverse, quaternion_to_rotation, transform
from isle_academy_ros.geometry import rotation_to_quaternion
from isle_academy_ros.interfaces.events import SimEvent, SimEventType
from isle_academy_ros.interfaces.scene import PlacedProp, PropRole, PropShape, Scene
from isle_academy_ros.robot.arms import PSM_ARMS
from isle_academy_ros.simulation.camera import CameraModel
from isle_academy_ros.simulation.world_config import SCENE_RATE_HZ, WorldConfig, world_config

__all__ = ['WorldConfig', 'world_config', 'SCENE_RATE_HZ', 'World', 'ArmState', 'TABLE_NAME', 'PSM_ARMS', 'ring_segments',
           'wire_segments']

TABLE_NAME = 'table'
PSM_JOINTS = ('outer_yaw', 'outer_pitch', 'outer_insertion', 'outer_roll',
              'outer_wrist_pitch', 'outer_wrist_yaw')
ECM_JOINTS = ('outer_yaw', 'outer_pitch', 'insertion', 'outer_roll')
JAW_JOINTS = ('jaw_1_joint', 'jaw_2_joint')
ROLE_COLOURS = {'glass': (0.6, 0.8, 1.0, 0.35), 'target': (0.9, 0.2, 0.2, 1.0),
                'environment': (0.5, 0.5, 0.5, 1.0), 'movable': (0.2, 0.7, 0.3, 1.0),
                'ring': (0.95, 0.75, 0.1, 1.0), 'tower': (0.3, 0.4, 0.8, 1.0)}
TOUCHED_COLOUR = (0.1, 0.95, 0.2, 1.0)
RING_SEGMENTS = 12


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
    grasping: str | None = None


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
    prop: PlacedProp | None = None
    attach_cid: int | None = None
    fell: bool = False
    touched: bool = False

    @property
    def movable(self) -> bool:
        return self.prop is not None and self.prop.movable


@dataclass
class _Grasp:
    uid: int
    cid: int
    jaw_rad: float
    last_touch_ns: int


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
    jaw_limits: tuple[float, float] = (-math.inf, math.inf)
    wrist_link: int = -1
    grasp: _Grasp | None = None


def ring_segments(radius_m: float, thickness_m: float, count: int = RING_SEGMENTS):
    """A ring in its x-y plane as ``count`` boxes: [(half_extents, position, quaternion)]."""
    chord = 2.0 * radius_m * math.sin(math.pi / count) + thickness_m
    out = []
    for k in range(count):
        angle = 2.0 * math.pi * k / count
        position = [radius_m * math.cos(angle), radius_m * math.sin(angle), 0.0]
        yaw = angle + math.pi / 2.0
        out.append(([chord / 2.0, thickness_m / 2.0, thickness_m / 2.0], position,
                     [0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0)]))
    return out


def wire_segments(points_m):
    """A wire's centre line (points in the prop frame, m) as one segment per pair of
    consecutive points: [(length, midpoint, quaternion xyzw)], the quaternion turning
    the segment frame's z axis (a PyBullet capsule's axis) onto the segment."""
    out = []
    for a, b in zip(points_m, points_m[1:]):
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        length = float(np.linalg.norm(b - a))
        d = (b - a) / length
        # Half-way quaternion between z and d: (z × d, 1 + z·d), normalised; for d = -z
        # that vanishes and any half turn about an axis across z will do.
        q = np.array([-d[1], d[0], 0.0, 1.0 + d[2]])
        q = q / np.linalg.norm(q) if np.linalg.norm(q) > 1e-9 else np.array([1.0, 0, 0, 0])
        out.append((length, ((a + b) / 2.0).tolist(), q.tolist()))
    return out


class World:
    """One PyBullet world in DIRECT mode (or GUI when ``gui``)."""

    def __init__(self, config: WorldConfig, gui: bool = False) -> None:
        self.config = config
        self.client = BulletClient(connection_mode=pybullet.GUI if gui else pybullet.DIRECT)
        c = self.client
        c.setPhysicsEngineParameter(fixedTimeStep=1.0 / config.physics_rate_hz,
                                    numSolverIterations=config.solver_iterations)
        c.setGravity(0.0, 0.0, -config.gravity_m_s2)
        self.step_ns = int(round(1e9 / config.physics_rate_hz))
        self.time_ns = 0
        self.bodies: dict[int, _Body] = {}
        self.props: dict[str, int] = {}
        self.scene_repetition: int | None = None
        self.counters: collections.Counter = collections.Counter()
        self._contacts: dict[tuple, _Contact] = {}
        self._seen: dict[tuple, tuple] = {}
        self._excessive: set[tuple] = set()  # (arm, uid) pairs already reported
        self._removed: dict[int, _Body] = {}  # broken props, for their last events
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
        self.bodies[uid] = _Body(uid, TABLE_NAME, 'environment', prop=PlacedProp(
            name=TABLE_NAME, role=PropRole.ENVIRONMENT, shape=PropShape.BOX,
            size_m=tuple(self.config.table_size_m), radius_m=None, length_m=None,
            mass_kg=0.0, position_m=(0.0, 0.0, -half[2]),
            orientation_xyzw=(0.0, 0.0, 0.0, 1.0), thickness_m=None, break_force_n=None,
            excessive_force_n=None, attach_force_n=None, attach_to=None,
            contact_stiffness_n_m=None, rgba=None, mesh_path=None,
            scale=None, points_m=None))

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
        if jaw_names:
            info = by_name[jaw_names[0]][1]
            state.jaw_limits = (2.0 * info[8], 2.0 * info[9])  # each jaw opens by half
            state.wrist_link = info[16]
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
        jaw = arm.jaw_setpoint
        if arm.grasp is not None:
            # A held object stops the jaws where they closed on it: the weld holds it, so
            # squeezing further would only load the weld (and count as pulling it out).
            jaw = max(jaw, arm.grasp.jaw_rad + self.config.jaw_hold_ease_rad)
        for j in arm.jaw_joints:  # the URDF mirrors jaw_2's axis: each opens by half
            info = c.getJointInfo(arm.uid, j)
            c.setJointMotorControl2(arm.uid, j, pybullet.POSITION_CONTROL,
                                    targetPosition=jaw / 2.0,
                                    force=float(info[10]), maxVelocity=float(info[11]),
                                    positionGain=self.config.position_gain,
                                    velocityGain=self.config.velocity_gain)

    def set_scene(self, scene: Scene) -> None:
        """Replace all props by those of ``scene``."""
        c = self.client
        for arm in self.arms.values():
            if arm.grasp is not None:
                c.removeConstraint(arm.grasp.cid)
                arm.grasp = None
        for uid in self.props.values():
            body = self.bodies.pop(uid, None)
            if body is not None and body.attach_cid is not None:
                c.removeConstraint(body.attach_cid)
            c.removeBody(uid)
        self.props.clear()
        self._contacts = {k: v for k, v in self._contacts.items() if k[2] in self.bodies}
        self.scene_repetition = scene.repetition
        for prop in scene.props:
            uid = self._create_prop(prop)
            self.props[prop.name] = uid
            self.bodies[uid] = _Body(uid, prop.name, prop.role, self.scene_repetition,
                                     prop=prop)
        for prop in scene.props:
            if prop.attach_force_n or prop.attach_to:
                self._attach(self.bodies[self.props[prop.name]])

    def _create_prop(self, prop: PlacedProp) -> int:
        """One PyBullet body for a scene prop (see scenarios.definition) at its pose in
        ``world``, with its contact and friction parameters."""
        rgba = list(prop.rgba or ROLE_COLOURS.get(prop.role, (0.8, 0.8, 0.8, 1.0)))
        mass = float(prop.mass_kg or 0.0)
        build = {'ring': self._ring_body, 'mesh': self._mesh_body,
                 'wire': self._wire_body}.get(prop.shape, self._primitive_body)
        uid = build(prop, mass, rgba, dict(basePosition=list(prop.position_m),
                                           baseOrientation=list(prop.orientation_xyzw)))
        c = self.client
        stiffness = prop.contact_stiffness_n_m
        if stiffness:
            c.changeDynamics(uid, -1, contactStiffness=float(stiffness),
                             contactDamping=2.0 * math.sqrt(float(stiffness) * 0.05))
        if mass > 0:
            c.changeDynamics(uid, -1, lateralFriction=1.0, rollingFriction=1e-4,
                             spinningFriction=1e-4)
        return uid

    def _primitive_body(self, prop: PlacedProp, mass: float, rgba: list, pose: dict) -> int:
        """A box, sphere or cylinder (its axis along the prop's z)."""
        c = self.client
        if prop.shape == 'box':
            half = [s / 2 for s in prop.size_m]
            shape = c.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half)
            visual = c.createVisualShape(pybullet.GEOM_BOX, halfExtents=half, rgbaColor=rgba)
        elif prop.shape == 'sphere':
            shape = c.createCollisionShape(pybullet.GEOM_SPHERE, radius=prop.radius_m)
            visual = c.createVisualShape(pybullet.GEOM_SPHERE, radius=prop.radius_m,
                                         rgbaColor=rgba)
        else:
            shape = c.createCollisionShape(pybullet.GEOM_CYLINDER, radius=prop.radius_m,
                                           height=prop.length_m)
            visual = c.createVisualShape(pybullet.GEOM_CYLINDER, radius=prop.radius_m,
                                         length=prop.length_m, rgbaColor=rgba)
        return c.createMultiBody(mass, shape, visual, **pose)

    def _ring_body(self, prop: PlacedProp, mass: float, rgba: list, pose: dict) -> int:
        """A ring in the prop's x-y plane, from the boxes of :func:`ring_segments`."""
        c = self.client
        parts = ring_segments(prop.radius_m, prop.thickness_m)
        halves, positions, quats = ([list(part[i]) for part in parts] for i in range(3))
        n = len(parts)  # (PyBullet needs lists here: tuples crash it)
        shape = c.createCollisionShapeArray([pybullet.GEOM_BOX] * n, halfExtents=halves,
                                            collisionFramePositions=positions,
                                            collisionFrameOrientations=quats)
        visual = c.createVisualShapeArray([pybullet.GEOM_BOX] * n, halfExtents=halves,
                                          visualFramePositions=positions,
                                          visualFrameOrientations=quats,
                                          rgbaColors=[rgba] * n)
        r = prop.radius_m
        uid = c.createMultiBody(mass, shape, visual, baseInertialFramePosition=[0, 0, 0],
                                **pose)
        if mass > 0:  # a thin hoop: I = m r² about its axis, m r²/2 across
            c.changeDynamics(uid, -1, localInertiaDiagonal=[mass * r * r / 2,
                                                            mass * r * r / 2, mass * r * r])
        return uid

    def _mesh_body(self, prop: PlacedProp, mass: float, rgba: list, pose: dict) -> int:
        """A body shaped by the OBJ file ``mesh_path`` (vertices in m in the prop frame,
        times ``scale``). Bullet collides moving bodies only as convex shapes, so a
        movable mesh is its convex hull; a static one keeps every concavity."""
        c = self.client
        path, scale = str(prop.mesh_path), list(prop.scale or (1.0, 1.0, 1.0))
        flags = pybullet.GEOM_FORCE_CONCAVE_TRIMESH if mass <= 0 else 0
        shape = c.createCollisionShape(pybullet.GEOM_MESH, fileName=path, meshScale=scale,
                                       flags=flags)
        visual = c.createVisualShape(pybullet.GEOM_MESH, fileName=path, meshScale=scale,
                                     rgbaColor=rgba)
        if shape < 0 or visual < 0:
            raise ValueError(f'prop {prop.name!r}: PyBullet cannot load mesh {path!r}')
        return c.createMultiBody(mass, shape, visual, **pose)

    def _wire_body(self, prop: PlacedProp, mass: float, rgba: list, pose: dict) -> int:
        """A static wire: one capsule per segment of ``points_m`` (prop frame), their
        round ends overlapping at the joints so a ring slides over them smoothly."""
        c = self.client
        parts = wire_segments(prop.points_m)
        n, r = len(parts), float(prop.radius_m)
        lengths, positions, quats = ([part[i] for part in parts] for i in range(3))
        shape = c.createCollisionShapeArray([pybullet.GEOM_CAPSULE] * n, radii=[r] * n,
                                            lengths=lengths, collisionFramePositions=positions,
                                            collisionFrameOrientations=quats)
        visual = c.createVisualShapeArray([pybullet.GEOM_CAPSULE] * n, radii=[r] * n,
                                          lengths=lengths, visualFramePositions=positions,
                                          visualFrameOrientations=quats,
                                          rgbaColors=[rgba] * n)
        return c.createMultiBody(0.0, shape, visual, **pose)  # wires never move

    def _attach(self, body: _Body) -> None:
        """Weld ``body`` where it is, to the world or to its ``attach_to`` prop."""
        c = self.client
        position, orientation = c.getBasePositionAndOrientation(body.uid)
        parent = body.prop.attach_to
        if parent and parent in self.props:
            parent_uid = self.props[parent]
            T_parent = self._base_pose(parent_uid)
            T_rel = inverse(T_parent) @ self._base_pose(body.uid)
            body.attach_cid = c.createConstraint(
                parent_uid, -1, body.uid, -1, pybullet.JOINT_FIXED, [0, 0, 0],
                parentFramePosition=T_rel[:3, 3].tolist(),
                childFramePosition=[0, 0, 0],
                parentFrameOrientation=rotation_to_quaternion(T_rel[:3, :3]).tolist())
        else:
            body.attach_cid = c.createConstraint(
                body.uid, -1, -1, -1, pybullet.JOINT_FIXED, [0, 0, 0], [0, 0, 0],
                childFramePosition=list(position), childFrameOrientation=list(orientation))
        c.changeConstraint(body.attach_cid, maxForce=1e4)

    def _base_pose(self, uid: int) -> np.ndarray:
        position, orientation = self.client.getBasePositionAndOrientation(uid)
        return transform(quaternion_to_rotation(orientation), position)

    # -- commands -----------------------------------------------------------------------
    def set_joint_setpoint(self, arm: str, q: np.ndarray) -> None:
        """New drive targets (rad, m), clipped to the joint limits."""
        state = self.arms[arm]
        state.setpoint = np.clip(np.asarray(q, dtype=float), state.lower, state.upper)
        self._apply_drives(state)

    def set_jaw_setpoint(self, arm: str, jaw_rad: float) -> None:
        """The jaw opening (rad, both jaws together), clipped to its limits."""
        state = self.arms[arm]
        state.jaw_setpoint = float(np.clip(jaw_rad, *state.jaw_limits))
        self._apply_drives(state)

    # -- stepping -----------------------------------------------------------------------
    def step(self) -> list[SimEvent]:
        """Advance one fixed step; return the events it produced."""
        self.client.stepSimulation()
        self.time_ns += self.step_ns
        events = self._update_contacts()
        events += self._update_attachments()
        events += self._update_grasps()
        if (self.time_ns // self.step_ns) % 10 == 0:
            events += self._update_falls()
        for event in events:
            self.counters[event.type] += 1
        return events

    def _update_contacts(self) -> list[SimEvent]:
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
        self._seen = seen
        events = []
        broken = []
        for key, (force, position) in seen.items():
            contact = self._contacts.get(key)
            body = self.bodies[key[2]]
            if contact is None:
                contact = self._contacts[key] = _Contact(self.time_ns, self.time_ns, force,
                                                         position)
                events.append(self._contact_event('contact_begin', key, force, position))
                category = self._category(body)
                if category in ('instrument', 'environment'):
                    events.append(self._contact_event(f'{category}_collision', key, force,
                                                      position))
                if body.role == 'target' and not body.touched:
                    body.touched = True
                    c.changeVisualShape(body.uid, -1, rgbaColor=list(TOUCHED_COLOUR))
            else:
                contact.last_ns = self.time_ns
                contact.max_force_n = max(contact.max_force_n, force)
            prop = body.prop
            limit = prop.excessive_force_n if prop is not None else None
            if limit and force > limit and (key[0], key[2]) not in self._excessive:
                self._excessive.add((key[0], key[2]))  # once per instrument and body
                events.append(self._contact_event('excessive_force', key, force, position))
            if prop is not None and prop.break_force_n and force > prop.break_force_n and \
                    key[2] not in broken:
                broken.append(key[2])
                events.append(self._contact_event('glass_broken', key, force, position))
        release_ns = int(self.config.contact_release_s * 1e9)
        for key in [k for k, v in self._contacts.items()
                    if (k not in seen and self.time_ns - v.last_ns > release_ns)
                    or k[2] in broken]:
            contact = self._contacts.pop(key)
            events.append(self._contact_event('contact_end', key, contact.max_force_n,
                                              contact.position))
        for uid in broken:
            self._remove_prop(uid)
        if broken:
            self._seen = {k: v for k, v in seen.items() if k[2] in self.bodies}
        touching = {(k[0], k[2]) for k in self._contacts}
        self._excessive &= touching
        return events

    def _category(self, body: _Body) -> str:
        if body.role in ('instrument', 'camera'):
            return 'instrument'
        if body.role == 'environment':
            return 'environment'
        return 'object'

    def _remove_prop(self, uid: int) -> None:
        c = self.client
        for arm in self.arms.values():
            if arm.grasp is not None and arm.grasp.uid == uid:
                c.removeConstraint(arm.grasp.cid)
                arm.grasp = None
        body = self.bodies[uid]
        if body.attach_cid is not None:
            c.removeConstraint(body.attach_cid)
        for other in self.bodies.values():  # props welded to this one come loose
            if other.prop is not None and other.prop.attach_to == body.name and \
                    other.attach_cid is not None:
                c.removeConstraint(other.attach_cid)
                other.attach_cid = None
        c.removeBody(uid)
        self.props.pop(body.name, None)
        self._removed[uid] = self.bodies.pop(uid)

    def _update_attachments(self) -> list[SimEvent]:
        c = self.client
        events = []
        for body in list(self.bodies.values()):
            limit = body.prop.attach_force_n if body.prop is not None else None
            if body.attach_cid is None or not limit:
                continue
            force = float(np.linalg.norm(c.getConstraintState(body.attach_cid)[:3]))
            if force > limit:
                c.removeConstraint(body.attach_cid)
                body.attach_cid = None
                events.append(self._body_event('tower_detached', body, force))
        return events

    def _update_grasps(self) -> list[SimEvent]:
        events = []
        for name in PSM_ARMS:
            arm = self.arms[name]
            if len(arm.jaw_joints) != 2:
                continue
            jaw_links = [arm.link_names[j] for j in arm.jaw_joints]
            touching = [{k[2] for k in self._seen if k[0] == name and k[1] == link}
                        for link in jaw_links]
            both = touching[0] & touching[1]
            jaw = self._jaw_position(arm)
            if arm.grasp is None:
                closing = arm.jaw_setpoint < jaw - self.config.jaw_closing_margin_rad
                candidates = [uid for uid in both if self.bodies[uid].movable]
                if closing and candidates:
                    events.append(self._grasp(name, arm, candidates[0], jaw))
                continue
            grasp = arm.grasp
            if grasp.uid in touching[0] | touching[1]:
                grasp.last_touch_ns = self.time_ns
            pull = float(np.linalg.norm(self.client.getConstraintState(grasp.cid)[:3]))
            reason = None
            if arm.jaw_setpoint > grasp.jaw_rad + self.config.jaw_open_margin_rad:
                reason = 'jaw_opened'
            elif self.time_ns - grasp.last_touch_ns > self.config.contact_release_s * 1e9:
                reason = 'contact_lost'
            elif pull > self.config.grasp_release_force_n:
                reason = 'pulled_out'
            if reason:
                events += self._release(name, arm, reason, pull)
        return events

    def _jaw_position(self, arm: _Arm) -> float:
        a, b = self.client.getJointStates(arm.uid, arm.jaw_joints)
        return a[0] + b[0]

    def _grasp(self, name: str, arm: _Arm, uid: int, jaw: float) -> SimEvent:
        c = self.client
        link = c.getLinkState(arm.uid, arm.wrist_link, computeForwardKinematics=True)
        T_link = transform(quaternion_to_rotation(link[1]), link[0])  # its inertial frame
        T_rel = inverse(T_link) @ self._base_pose(uid)
        cid = c.createConstraint(arm.uid, arm.wrist_link, uid, -1, pybullet.JOINT_FIXED,
                                 [0, 0, 0], parentFramePosition=T_rel[:3, 3].tolist(),
                                 childFramePosition=[0, 0, 0],
                                 parentFrameOrientation=rotation_to_quaternion(
                                     T_rel[:3, :3]).tolist())
        c.changeConstraint(cid, maxForce=4.0 * self.config.grasp_release_force_n)
        arm.grasp = _Grasp(uid, cid, jaw, self.time_ns)
        self._apply_drives(arm)
        return self._body_event('grasp', self.bodies[uid], 0.0, instrument=name)

    def _release(self, name: str, arm: _Arm, reason: str, pull: float) -> list[SimEvent]:
        c = self.client
        grasp, arm.grasp = arm.grasp, None
        c.removeConstraint(grasp.cid)
        self._apply_drives(arm)
        body = self.bodies.get(grasp.uid)
        if body is None:
            return []
        events = [self._body_event('release', body, pull, instrument=name, reason=reason)]
        goal = self._goal_near(body)
        if goal is None:
            events.append(self._body_event('drop', body, pull, instrument=name, reason=reason))
        else:
            events.append(self._body_event('placed', body, pull, instrument=name,
                                           reason=reason, onto=goal))
        return events

    def _goal_near(self, body: _Body) -> str | None:
        """The target or tower ``body`` was placed on: of those whose bounding box comes
        within ``place_tolerance_m`` of its own, the one whose centre is nearest; None if
        there is none."""
        c = self.client
        tol = self.config.place_tolerance_m
        lo, hi = (np.array(v) for v in c.getAABB(body.uid))
        nearest, best = None, math.inf
        for other in self.bodies.values():
            if other.uid == body.uid or other.role not in ('target', 'tower'):
                continue
            olo, ohi = (np.array(v) for v in c.getAABB(other.uid))
            if np.all(lo <= ohi + tol) and np.all(olo <= hi + tol):
                distance = float(np.linalg.norm((lo + hi)[:2] - (olo + ohi)[:2]))
                if distance < best:
                    nearest, best = other.name, distance
        return nearest

    def _update_falls(self) -> list[SimEvent]:
        events = []
        for body in self.bodies.values():
            if not body.movable or body.fell:
                continue
            position, _ = self.client.getBasePositionAndOrientation(body.uid)
            if position[2] < self.config.fell_below_z_m:
                body.fell = True
                events.append(self._body_event('object_fell', body, 0.0))
        return events

    def _contact_event(self, kind: str, key: tuple, force: float,
                       position: tuple) -> SimEvent:
        arm, part, other = key
        body = self.bodies.get(other) or self._removed.get(other) or \
            _Body(other, f'body_{other}', 'unknown')
        return SimEvent(SimEventType(kind), arm, part, body.name, body.role, body.repetition,
                        round(force, 4), tuple(position), self.time_ns)

    def _body_event(self, kind: str, body: _Body, force: float, instrument: str | None = None,
                    **extra) -> SimEvent:
        position, _ = self.client.getBasePositionAndOrientation(body.uid)
        return SimEvent(SimEventType(kind), instrument, None, body.name, body.role,
                        body.repetition, round(force, 4), tuple(round(v, 5) for v in position),
                        self.time_ns, **extra)

    # -- state --------------------------------------------------------------------------
    def arm_state(self, arm: str) -> ArmState:
        c = self.client
        state = self.arms[arm]
        joints = c.getJointStates(state.uid, state.joints)
        tip = c.getLinkState(state.uid, state.tip_link, computeForwardKinematics=True)
        tip_world = transform(quaternion_to_rotation(tip[5]), tip[4])
        names = PSM_JOINTS if arm in PSM_ARMS else ECM_JOINTS
        jaw = self._jaw_position(state) if state.jaw_joints else 0.0
        grasping = self.bodies[state.grasp.uid].name if state.grasp else None
        return ArmState(names, np.array([j[0] for j in joints]), np.array([j[1] for j in joints]),
                        np.array([j[3] for j in joints]), tip_world, state.setpoint.copy(),
                        jaw, state.jaw_setpoint, grasping)

    def prop_poses(self, movable_only: bool = True) -> dict[str, np.ndarray]:
        """T_world_prop of each (movable) prop still in the world."""
        return {name: self._base_pose(uid) for name, uid in self.props.items()
                if not movable_only or self.bodies[uid].movable}

    def scene_markers(self) -> list[dict]:
        """Every prop and the table as plain shapes: ``name``, ``role``, ``shape``,
        ``size_m`` / ``radius_m`` / ``length_m`` / ``thickness_m``, ``mesh_path`` and
        ``scale`` (mesh), ``points_m`` (wire, in the prop frame), ``pose`` (4×4 in
        world), ``rgba``."""
        out = []
        for body in self.bodies.values():
            if body.prop is None:
                continue
            prop = body.prop
            rgba = TOUCHED_COLOUR if body.touched else tuple(
                prop.rgba or ROLE_COLOURS.get(body.role, (0.55, 0.45, 0.35, 1.0)))
            out.append({'name': body.name, 'role': body.role, 'shape': prop.shape,
                        'size_m': prop.size_m, 'radius_m': prop.radius_m,
                        'length_m': prop.length_m, 'thickness_m': prop.thickness_m,
                        'mesh_path': prop.mesh_path, 'scale': prop.scale,
                        'points_m': prop.points_m,
                        'pose': self._base_pose(body.uid), 'rgba': rgba})
        return out

    def render(self, camera: CameraModel, scope_tip: np.ndarray | None = None) -> np.ndarray:
        """The endoscope image (height × width × 3, uint8 RGB) seen from the ECM tip in
        the optical convention (z along the view, x image-right, y image-down), with
        PyBullet's CPU renderer. ``scope_tip``: the scope's optical frame in the ECM tip
        frame (``ECM_SCOPE_TIPS``; identity for the 0° scope)."""
        c = self.client
        T = self.arm_state('ECM').tip_world
        if scope_tip is not None:
            T = T @ scope_tip
        eye = T[:3, 3]
        view = c.computeViewMatrix(eye.tolist(), (eye + T[:3, 2]).tolist(), (-T[:3, 1]).tolist())
        projection = c.computeProjectionMatrixFOV(camera.fov_y_deg, camera.width / camera.height,
                                                  camera.near_m, camera.far_m)
        _, _, rgba, _, _ = c.getCameraImage(camera.width, camera.height, view, projection,
                                            renderer=pybullet.ER_TINY_RENDERER,
                                            flags=pybullet.ER_NO_SEGMENTATION_MASK)
        image = np.asarray(rgba, dtype=np.uint8).reshape(camera.height, camera.width, 4)
        return np.ascontiguousarray(image[:, :, :3])

    def close(self) -> None:
        try:
            self.client.disconnect()
        except pybullet.error:
            pass

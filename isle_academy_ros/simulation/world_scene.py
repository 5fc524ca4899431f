"""Scene building in the PyBullet world: the table and the prop bodies (primitives,
rings, meshes, wires) at their poses, their contact parameters and colours, and the
attachments that weld a prop where it was placed.
"""
from __future__ import annotations

import math

import numpy as np
import pybullet

from isle_academy_ros.geometry import inverse, quaternion_to_rotation, transform
from isle_academy_ros.geometry import rotation_to_quaternion
from isle_academy_ros.interfaces.scene import PlacedProp, PropRole, PropShape, Scene
from isle_academy_ros.simulation.world_records import _Body

__all__ = ['WorldScene', 'ring_segments', 'wire_segments', 'TABLE_NAME', 'ROLE_COLOURS',
           'TOUCHED_COLOUR', 'RING_SEGMENTS']

TABLE_NAME = 'table'
ROLE_COLOURS = {'glass': (0.6, 0.8, 1.0, 0.35), 'target': (0.9, 0.2, 0.2, 1.0),
                'environment': (0.5, 0.5, 0.5, 1.0), 'movable': (0.2, 0.7, 0.3, 1.0),
                'ring': (0.95, 0.75, 0.1, 1.0), 'tower': (0.3, 0.4, 0.8, 1.0)}
TOUCHED_COLOUR = (0.1, 0.95, 0.2, 1.0)
RING_SEGMENTS = 12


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


class WorldScene:
    """The scene building of :class:`~isle_academy_ros.simulation.world_stepping.World` (a
    mixin: the client and the bodies are the world's)."""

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

    def set_scene(self, scene: Scene) -> None:
        """Replace all props by those of ``scene``."""
        c = self.client
        for arm in self.arms.values():
            if arm.grasp is not None:
                c.removeConstraint(arm.grasp.cid)
                arm.grasp = None
            arm.handed = None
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
        if prop.role == PropRole.MARKER:      # shown only: nothing collides with it
            c.setCollisionFilterGroupMask(uid, -1, 0, 0)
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

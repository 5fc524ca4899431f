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

The :class:`World` class: the arms and their drives, the commands, the stepping loop, the
arm state, scene markers and render; scene building is in
:mod:`~isle_academy_ros.simulation.world_scene`, contacts and grasps in
:mod:`~isle_academy_ros.simulation.world_contacts`.
"""
from __future__ import annotations

import collections

import numpy as np
import pybullet
from pybullet_utils.bullet_client import BulletClient

from isle_academy_ros.geometry import quaternion_to_rotation, transform
from isle_academy_ros.geometry import rotation_to_quaternion
from isle_academy_ros.interfaces.events import SimEvent
from isle_academy_ros.robot.arms import PSM_ARMS
from isle_academy_ros.robot.kinematics import ECM_CHAIN, PSM_CHAIN
from isle_academy_ros.simulation.camera import CameraModel
from isle_academy_ros.simulation.world_config import WorldConfig
from isle_academy_ros.simulation.world_contacts import WorldContacts
from isle_academy_ros.simulation.world_records import ArmState, _Arm, _Body, _Contact
from isle_academy_ros.simulation.world_scene import ROLE_COLOURS, TOUCHED_COLOUR, WorldScene

__all__ = ['World', 'PSM_JOINTS', 'ECM_JOINTS', 'JAW_JOINTS']

PSM_JOINTS = PSM_CHAIN.joint_names     # the URDF's joints are the kinematic chain's
ECM_JOINTS = ECM_CHAIN.joint_names
JAW_JOINTS = ('jaw_1_joint', 'jaw_2_joint')


class _Client(BulletClient):
    """pybullet_utils' BulletClient makes a new ``functools.partial`` (the client id bound)
    on every attribute lookup: about 290,000 of them in a 24-s session, 4 % of a headless
    one. This one keeps each function the first time it is looked up (the id never
    changes while connected)."""

    def __getattr__(self, name):
        attribute = super().__getattr__(name)
        if name != 'disconnect':
            self.__dict__[name] = attribute
        return attribute


class World(WorldScene, WorldContacts):
    """One PyBullet world in DIRECT mode (or GUI when ``gui``)."""

    def __init__(self, config: WorldConfig, gui: bool = False) -> None:
        self.config = config
        self.client = _Client(connection_mode=pybullet.GUI if gui else pybullet.DIRECT)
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
        # the angle the jaws closed on what they hold, or on what they handed over (still
        # between them until they open: the other instrument's weld holds it)
        gripping = arm.grasp.jaw_rad if arm.grasp is not None else \
            arm.handed[1] if arm.handed is not None else None
        if gripping is not None:
            # A held object stops the jaws where they closed on it: the weld holds it, so
            # squeezing further would only load the weld (and count as pulling it out).
            jaw = max(jaw, gripping + self.config.jaw_hold_ease_rad)
        for j in arm.jaw_joints:  # the URDF mirrors jaw_2's axis: each opens by half
            info = c.getJointInfo(arm.uid, j)
            torque = float(info[10])
            if gripping is not None:
                # ...and grip it with a bounded torque: when the contact of one jaw flickers
                # out for a solver step, the other's squeeze goes into the weld alone, and
                # at the full motor torque that alone read as the object pulled out.
                torque = min(torque, self.config.jaw_hold_torque_nm)
            c.setJointMotorControl2(arm.uid, j, pybullet.POSITION_CONTROL,
                                    targetPosition=jaw / 2.0,
                                    force=torque, maxVelocity=float(info[11]),
                                    positionGain=self.config.position_gain,
                                    velocityGain=self.config.velocity_gain)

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

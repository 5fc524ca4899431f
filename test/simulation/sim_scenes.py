"""Scenes and arm moves shared by the simulation tests: a ring hung on a horizontal peg
right between the open jaws of PSM1, built from the arm's actual wrist pose."""
from __future__ import annotations

import math

import numpy as np

from corridors import scene_of
from isle_academy_ros.robot.cart import CART_PARAMETER_DEFAULTS, cart_from_parameters
from isle_academy_ros.control.ik import IKSolver
from isle_academy_ros.robot.kinematics import PSM_CHAIN, forward_kinematics
from isle_academy_ros.geometry import inverse, quaternion_to_rotation, rotation_to_quaternion
from isle_academy_ros.simulation.world import World, WorldConfig
from ros_harness import REPO

#: PSM1 with its roll turned so the jaws close horizontally, the tip 8 cm above the table.
GRASP_HOME = (0.0, 0.0, 0.14, math.pi / 2, 0.0, 0.0)
RING_RADIUS_M = 0.015
RING_THICKNESS_M = 0.002
PEG_RADIUS_M = 0.002
JAW_OPEN_RAD = 0.8
GRASP_DEPTH_M = 0.006  # along the jaws from the wrist


def make_world(**overrides) -> World:
    cart = cart_from_parameters(CART_PARAMETER_DEFAULTS.__getitem__)
    config = WorldConfig(REPO / 'urdf' / 'psm.urdf', REPO / 'urdf' / 'ecm.urdf', cart.bases,
                         ecm_joint_positions=cart.ecm_joint_positions,
                         **{'psm_home': GRASP_HOME, **overrides})
    return World(config)


def wrist_pose(world: World, arm: str = 'PSM1') -> np.ndarray:
    state = world.arms[arm]
    link = world.client.getLinkState(state.uid, state.wrist_link, computeForwardKinematics=True)
    T = np.eye(4)
    T[:3, :3] = quaternion_to_rotation(link[5])
    T[:3, 3] = link[4]
    return T


def ring_on_peg_scene(world: World, tower: bool = False, attach_force_n: float = 1.0) -> dict:
    """A ring whose rim passes between PSM1's jaws (across them, along the wrist's z),
    hanging on a peg along the jaws' closing axis. ``tower``: the peg is a movable tower
    welded in place with ``attach_force_n``; else a static environment peg."""
    T = wrist_pose(world)
    x, y, z = T[:3, 0], T[:3, 1], T[:3, 2]
    grasp_point = T[:3, 3] + GRASP_DEPTH_M * y
    centre = grasp_point + RING_RADIUS_M * y
    ring_R = np.column_stack([-y, z, np.cross(-y, z)])
    up = np.array([0.0, 0.0, 1.0])
    up = up - up.dot(x) * x
    up /= np.linalg.norm(up)
    peg_centre = centre + (RING_RADIUS_M - RING_THICKNESS_M / 2 - PEG_RADIUS_M - 2e-4) * up
    peg_R = np.column_stack([np.cross(y, x), y, x])  # cylinder axis (z) along x
    peg_R[:, 0] = np.cross(peg_R[:, 1], peg_R[:, 2])
    ring = {'name': 'ring', 'role': 'ring', 'shape': 'ring', 'radius_m': RING_RADIUS_M,
            'thickness_m': RING_THICKNESS_M, 'mass_kg': 0.003,
            'position_m': centre.tolist(),
            'orientation_xyzw': rotation_to_quaternion(ring_R).tolist()}
    peg = {'name': 'peg', 'role': 'tower' if tower else 'environment', 'shape': 'cylinder',
           'radius_m': PEG_RADIUS_M, 'length_m': 0.02, 'mass_kg': 0.01 if tower else 0.0,
           'position_m': peg_centre.tolist(),
           'orientation_xyzw': rotation_to_quaternion(peg_R).tolist()}
    if tower:
        peg['attach_force_n'] = attach_force_n
    return scene_of({'scenario': 'test', 'repetition': 0, 'props': [ring, peg],
                     'approach_position_m': None})


class ArmMover:
    """Moves PSM1's tip along straight lines with the project's IK, stepping the world,
    and checks every step that the joints stay within their position and velocity
    limits."""

    def __init__(self, world: World, arm: str = 'PSM1') -> None:
        self.world, self.arm = world, arm
        self.base = world.config.bases[arm]
        self.solver = IKSolver(PSM_CHAIN, max_iterations=30, position_tolerance_m=1e-6,
                               orientation_tolerance_rad=1e-5)
        self.q = np.array(world.arms[arm].setpoint)
        self.violations: list[str] = []
        self.events: list[dict] = []

    def run(self, steps: int, on_step=None) -> None:
        state = self.world.arms[self.arm]
        for _ in range(steps):
            self.events += self.world.step()
            measured = self.world.arm_state(self.arm)
            if np.any(measured.position < state.lower - 1e-3) or \
                    np.any(measured.position > state.upper + 1e-3):
                self.violations.append(f'position {measured.position.tolist()}')
            if np.any(np.abs(measured.velocity) > state.max_velocity * 1.05 + 1e-3):
                self.violations.append(f'velocity {measured.velocity.tolist()}')
            if on_step:
                on_step()

    def move_joints(self, q, duration_s: float, on_step=None) -> None:
        """Ramp the joint setpoint linearly to ``q`` over ``duration_s`` (100 Hz)."""
        start, goal = self.q.copy(), np.asarray(q, dtype=float)
        count = max(1, int(duration_s * 100))
        for k in range(1, count + 1):
            self.q = start + (goal - start) * k / count
            self.world.set_joint_setpoint(self.arm, self.q)
            self.run(10, on_step)

    def move_by(self, offset_world_m, speed_m_s: float = 0.02, on_step=None) -> None:
        start = self.base @ forward_kinematics(PSM_CHAIN, self.q)
        distance = float(np.linalg.norm(offset_world_m))
        count = max(1, int(distance / speed_m_s * 100))  # 100 Hz waypoints
        for k in range(1, count + 1):
            target = start.copy()
            target[:3, 3] = start[:3, 3] + np.asarray(offset_world_m) * k / count
            self.q = self.solver.solve(inverse(self.base) @ target, self.q).q
            self.world.set_joint_setpoint(self.arm, self.q)
            self.run(10, on_step)

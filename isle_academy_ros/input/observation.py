"""What the scripted trainee sees, assembled from the scenario's and the arms' state.

Pure: the trainee node feeds it from topics, a headless session from the cores directly.
Frames: props, the camera and the tip end up in ``world`` (m); the PSM tip comes in
``ECM_tip`` (as on ``/<PSM>/measured_cp``), the camera tip in ``world``.
"""
from __future__ import annotations

import numpy as np

from isle_academy_ros.interfaces.codec import encode
from isle_academy_ros.interfaces.scene import Scene
from isle_academy_ros.robot.kinematics import ECM_SCOPE_TIPS
from isle_academy_ros.geometry import quaternion_to_rotation, rotation_to_quaternion, transform
from isle_academy_ros.geometry.frames import T_TIP_VIEW
from isle_academy_ros.input.trainee_io import Observation

__all__ = ['SceneView', 'WITHDRAW_HEIGHT_M']

#: How far (m) above the last approach point the trainee withdraws between repetitions.
WITHDRAW_HEIGHT_M = 0.03


class SceneView:
    """The scene as the person knows it: the props of the latest ``/scenario/scene``
    (wires with their centre line in world, ``points_world_m``), movable props where
    they were last seen, and the last approach point (to withdraw above it)."""

    def __init__(self) -> None:
        self.scene: dict = {}
        self.props: dict[str, dict] = {}
        self.last_approach: np.ndarray | None = None

    def set_scene(self, scene: Scene) -> list[str]:
        """A new scene; returns the names of its movable props (to follow). What the
        person knows of each prop is kept as plain data it updates (where a movable prop
        is seen now, a wire's centre line in world)."""
        self.scene = encode(scene)
        self.props = {}
        for prop in self.scene['props']:
            if prop['shape'] == 'wire':
                T = transform(quaternion_to_rotation(prop['orientation_xyzw']),
                              prop['position_m'])
                prop['points_world_m'] = [(T @ np.append(p, 1.0))[:3].tolist()
                                          for p in prop['points_m']]
            self.props[prop['name']] = prop
        if scene.approach_position_m is not None:
            self.last_approach = np.array(scene.approach_position_m, dtype=float)
        return [p.name for p in scene.props if p.movable]

    def move_prop(self, name: str, position_m, rotation=None) -> None:
        """Where a movable prop is seen now (world, m), and how it is turned (3×3, if
        seen: a ring held in the air tilts with the jaws that hold it)."""
        if name in self.props:
            self.props[name]['position_m'] = [float(v) for v in position_m]
            if rotation is not None:
                self.props[name]['orientation_xyzw'] = [
                    float(v) for v in rotation_to_quaternion(np.asarray(rotation))]

    def observe(self, status: dict, ecm_tip: np.ndarray | None, tip_in_ecm: np.ndarray | None,
                scope_deg: int, pedals_down, drives: str | None = None) -> Observation:
        """The observation for scenario ``status`` (as on ``/scenario/status``), the
        camera tip in world, the tip of the status's instrument in ``ECM_tip``, the scope
        in use (deg), the pedals shown pressed and the PSM the right master follows."""
        state = status.get('state', 'waiting')
        step_id = (status.get('repetition'), status.get('step'))
        pedals = frozenset(pedals_down)
        instrument = status.get('instrument')
        if ecm_tip is None or tip_in_ecm is None:
            return Observation(state, status.get('current_step'), step_id, pedals=pedals,
                               scope_deg=scope_deg, instrument=instrument, drives=drives)
        scope_tip = ECM_SCOPE_TIPS.get(scope_deg, ECM_SCOPE_TIPS[0])
        withdraw = None if self.last_approach is None else \
            self.last_approach + [0.0, 0.0, WITHDRAW_HEIGHT_M]
        approach = self.scene.get('approach_position_m')
        axis = self.scene.get('approach_axis')
        return Observation(state, status.get('current_step'), step_id, ecm_tip @ tip_in_ecm,
                           ecm_tip @ scope_tip @ T_TIP_VIEW, self.props,
                           None if approach is None else np.asarray(approach, dtype=float),
                           withdraw, pedals, scope_deg,
                           None if axis is None else np.asarray(axis, dtype=float),
                           instrument, drives)

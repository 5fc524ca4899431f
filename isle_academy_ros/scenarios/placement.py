"""Scene placement: the props of a repetition placed in the world (``scene_for_repetition``),
the empty scene between repetitions, and the definition as plain data (JSON) and back.
"""
from __future__ import annotations

from dataclasses import asdict

import numpy as np

from isle_academy_ros.geometry import rotation_to_quaternion, rpy_to_rotation, transform
from isle_academy_ros.interfaces.scene import PlacedProp, PropRole, PropShape, Scene
from isle_academy_ros.scenarios.model import EconomyScoring, MetricRule, Penalty, Prop, \
    ScenarioDefinition, Step, TimeScoring

__all__ = ['scene_for_repetition', 'empty_scene', 'definition_to_json', 'definition_from_json']


def _pose_matrix(pose) -> np.ndarray:
    xyz, rpy = pose
    return transform(rpy_to_rotation(*rpy), xyz)


def scene_for_repetition(definition: ScenarioDefinition, repetition: int) -> Scene:
    """The props of repetition ``repetition`` (0-based) placed in ``world`` (the
    physics fields None when not set; ``mesh_path``/``scale`` only for a mesh,
    ``points_m`` (prop frame) only for a wire)."""
    fixture = _pose_matrix(definition.fixture_poses[repetition])
    props = []
    for prop in definition.props:
        T = fixture @ _pose_matrix(prop.pose)
        props.append(PlacedProp(
            name=prop.name, role=PropRole(prop.role), shape=PropShape(prop.shape),
            size_m=prop.size_m, radius_m=prop.radius_m, length_m=prop.length_m,
            mass_kg=prop.mass_kg, position_m=tuple(T[:3, 3].tolist()),
            orientation_xyzw=tuple(rotation_to_quaternion(T[:3, :3]).tolist()),
            thickness_m=prop.thickness_m, break_force_n=prop.break_force_n,
            excessive_force_n=prop.excessive_force_n, attach_force_n=prop.attach_force_n,
            attach_to=prop.attach_to, contact_stiffness_n_m=prop.contact_stiffness_n_m,
            rgba=prop.rgba, mesh_path=prop.mesh_path, scale=prop.scale,
            points_m=prop.points_m, detach_speed_m_s=prop.detach_speed_m_s))
    approach = fixture @ transform(None, definition.approach_xyz)
    axis = fixture[:3, :3] @ np.asarray(definition.approach_axis, float)
    return Scene(definition.name, repetition, tuple(props), tuple(approach[:3, 3].tolist()),
                 tuple(axis.tolist()))


def empty_scene(definition: ScenarioDefinition) -> Scene:
    """No props: the scene while a run waits to start or between repetitions."""
    return Scene(definition.name, None, (), None)


def definition_to_json(definition: ScenarioDefinition) -> dict:
    """The definition as plain data (published latched, so a bag alone can be re-scored)."""
    return asdict(definition)


def definition_from_json(data: dict) -> ScenarioDefinition:
    """Inverse of :func:`definition_to_json` (also of older JSON: without the mesh and
    wire fields, the step kinds, the penalty metrics, the avoid lines)."""
    def pose(p):
        return tuple(tuple(v) for v in p)

    def optional(p, key):  # JSON lists back to the tuples of the frozen dataclass
        return tuple(p[key]) if p.get(key) else None
    return ScenarioDefinition(
        name=data['name'], title=data['title'], instrument=data['instrument'],
        time_limit_s=data['time_limit_s'],
        props=tuple(Prop(**{**p, 'pose': pose(p['pose']),
                            'size_m': optional(p, 'size_m'), 'rgba': optional(p, 'rgba'),
                            'scale': optional(p, 'scale'),
                            'points_m': pose(p['points_m']) if p.get('points_m') else None})
                    for p in data['props']),
        approach_xyz=tuple(data['approach_xyz']),
        fixture_poses=tuple(pose(p) for p in data['fixture_poses']),
        steps=tuple(_step_from_json(s) for s in data['steps']),
        penalties=tuple(Penalty(**p) for p in data['penalties']),
        time_scoring=TimeScoring(**data['time_scoring']),
        economy_scoring=EconomyScoring(**data['economy_scoring']),
        metrics=tuple(MetricRule(**m) for m in data.get('metrics', ())),
        failure_events=tuple(data.get('failure_events', ())),
        scope_deg=data.get('scope_deg', 0),
        approach_axis=tuple(data.get('approach_axis', (0.0, 0.0, -1.0))),
        avoid=tuple(data.get('avoid', ())))


def _step_from_json(data: dict) -> Step:
    if 'touch_role' in data:  # recorded before steps had kinds
        return Step(data['instruction'], 'touch', role=data['touch_role'])
    return Step(**data)

"""Where the scripted trainee aims the instrument for each kind of scenario step.

Pure geometry in ``world`` (m). A scene prop is a dict as published on
``/scenario/scene`` (``position_m``, ``shape``, ``radius_m``...; for a wire also
``points_world_m``, its centre line in world, and for movable props the live position).
The tip pose is the instrument's 4×4 in world; its z axis runs along the jaws, its y
axis is the jaws' closing axis.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from isle_academy_ros.geometry import quaternion_to_rotation

__all__ = ['ABOVE_M', 'LIFT_CLEARANCE_M', 'GRASP_DEPTH_M', 'prop_top_z', 'touch_path',
           'grasp_points', 'carry_path']

#: Via points hover this far (m) above the prop they lead to.
ABOVE_M = 0.015
#: A carried object travels this far (m) above the highest prop it passes.
LIFT_CLEARANCE_M = 0.012
#: The jaws close this far (m) short of their tips: the object sits in the jaws' grip.
GRASP_DEPTH_M = 0.004
#: Via points along a wire are at most this far apart (m), so the ring follows its bends.
WIRE_STEP_M = 0.006


@lru_cache(maxsize=32)
def _mesh_height(path: str, scale_z: float) -> float:
    heights = [float(line.split()[3]) for line in open(path, encoding='utf-8')
               if line.startswith('v ')]
    return max(heights) * scale_z


def prop_top_z(prop: dict) -> float:
    """The world height (m) of the top of an upright prop (its frame's z up)."""
    z = float(prop['position_m'][2])
    shape = prop['shape']
    if shape == 'box':
        return z + prop['size_m'][2] / 2.0
    if shape == 'cylinder':
        return z + prop['length_m'] / 2.0
    if shape == 'sphere':
        return z + prop['radius_m']
    if shape == 'ring':
        return z + prop['thickness_m'] / 2.0
    if shape == 'mesh':
        return z + _mesh_height(prop['mesh_path'], (prop.get('scale') or [1, 1, 1])[2])
    if shape == 'wire':
        return max(p[2] for p in prop['points_world_m']) + prop['radius_m']
    return z


def touch_path(tip: np.ndarray, goal: np.ndarray, approach: np.ndarray | None,
               going_in: bool) -> list[np.ndarray]:
    """Via points to a touch target at ``goal``: the scenario's approach point when
    ``going_in`` (the repetition's first step that moves the tip takes the way into the
    fixture; steps of the camera alone come before it), else up from where the tip is
    and across above the goal."""
    if going_in and approach is not None:
        return [np.asarray(approach, float)]
    up = np.array(tip[:3, 3], float)
    up[2] = max(up[2], goal[2]) + ABOVE_M
    above = np.array(goal, float)
    above[2] = up[2]
    return [up, above]


def grasp_points(ring: dict, tip: np.ndarray, tilted: bool = False
                 ) -> tuple[np.ndarray, np.ndarray]:
    """(pre-grasp, grasp) tip positions for a ring: the jaws take its rim on the side
    they point away from (so the shaft stays outside the ring), where the rim runs across
    the closing axis; the pre-grasp point is 2.5 cm back along the jaws. The ring lies
    flat, or with ``tilted`` as it is turned now (``orientation_xyzw``: a ring held in
    the other instrument's jaws), the rim then in the ring's own plane."""
    centre = np.asarray(ring['position_m'], float)
    jaws = tip[:3, 2]
    normal = quaternion_to_rotation(ring['orientation_xyzw'])[:, 2] if tilted else \
        np.array([0.0, 0.0, 1.0])
    across = jaws - float(jaws @ normal) * normal
    across /= max(np.linalg.norm(across), 1e-9)
    rim = centre - ring['radius_m'] * across
    at = rim + GRASP_DEPTH_M * jaws
    return at - 0.025 * jaws, at


def _densify(points: list[np.ndarray], step_m: float) -> list[np.ndarray]:
    out = [points[0]]
    for a, b in zip(points, points[1:]):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / step_m)))
        out += [a + (b - a) * k / n for k in range(1, n + 1)]
    return out


def carry_path(props: dict, held: str, goal: str,
               offset: np.ndarray) -> tuple[list[np.ndarray], bool]:
    """Tip via points that carry the object ``held`` (its centre at tip + ``offset``) to
    the prop ``goal``, ending with the object around the goal's middle height (where it
    is let go), and whether the object is threaded on a wire. Threaded, the object rides
    the wire's centre line from the end nearest it to the end nearest the goal;
    otherwise it is lifted clear of every prop, carried across and lowered."""
    held_at = np.asarray(props[held]['position_m'], float)
    target = props[goal]
    target_xy = np.asarray(target['position_m'][:2], float)
    middle_z = (float(target['position_m'][2]) + prop_top_z(target)) / 2.0
    if target['shape'] == 'cylinder':   # its frame is at its middle
        middle_z = float(target['position_m'][2])
    for prop in props.values():
        if prop['shape'] != 'wire':
            continue
        line = [np.asarray(p, float) for p in prop['points_world_m']]
        if min(np.linalg.norm(p - held_at) for p in _densify(line, WIRE_STEP_M)) > \
                prop['radius_m'] + props[held]['radius_m']:
            continue                                  # not threaded on this wire
        if np.linalg.norm(line[0][:2] - target_xy) < np.linalg.norm(line[-1][:2] - target_xy):
            line = line[::-1]
        dense = _densify(line, WIRE_STEP_M)
        start = int(np.argmin([np.linalg.norm(p - held_at) for p in dense]))
        return [p - offset for p in dense[start + 1:]], True
    clear = max(prop_top_z(p) for name, p in props.items() if name != held) + \
        LIFT_CLEARANCE_M
    lift = held_at.copy()
    lift[2] = max(lift[2], clear)
    across = np.array([target_xy[0], target_xy[1], lift[2]])
    down = np.array([target_xy[0], target_xy[1], middle_z])
    return [p - offset for p in (lift, across, down)], False

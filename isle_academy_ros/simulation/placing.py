"""When a released object counts as placed on a goal, judged from the object's own
geometry on the goal's (no pybullet here: poses and sizes in, a verdict out).

- A **ring** is placed on a **post** (a tower or a spike, standing along its own z axis)
  when the post passes through the ring's hole: the axis crosses the ring's plane inside
  the hole, between the post's foot and a little (``tolerance_m``) above its top, so a
  ring let go just over a spike to drop onto it counts.
- A ring is placed at a **point goal** (a sphere, such as the marker at the top of a
  roller-coaster wire) when the goal's centre lies in the hole: within the goal's radius
  (+ ``tolerance_m``) of the ring's plane, and inside the hole's radius across it.
- Any other object, and any object on a **block** goal (a box), is placed when its
  centre is over the goal's footprint and its underside rests on the goal's top (within
  ``tolerance_m``).

Bounding boxes within a centimetre are not enough: at the Sea Spikes stand the ring's
box already comes that close to the spike's, so a grasp that slipped on the stand
counted as placed (issue 16).
"""
from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

__all__ = ['GoalForm', 'Goal', 'Held', 'placed_on', 'distance_to_goal']


class GoalForm(enum.StrEnum):
    POST = 'post'       # cylinders and meshes: stand along their z axis
    POINT = 'point'     # spheres
    BLOCK = 'block'     # boxes: things rest on their top


@dataclass(frozen=True)
class Goal:
    """A goal in the world: ``T_world`` (4×4, its frame), ``form``; a post spans
    ``axis_span_m`` (from, to) along its z axis from its frame's origin; a point goal has
    ``radius_m``; every goal has its world bounding box ``aabb_m`` ((lo), (hi))."""
    name: str
    form: GoalForm
    T_world: np.ndarray
    aabb_m: tuple[tuple[float, float, float], tuple[float, float, float]]
    axis_span_m: tuple[float, float] = (0.0, 0.0)
    radius_m: float = 0.0


@dataclass(frozen=True)
class Held:
    """The released object: ``T_world`` (4×4; a ring lies in its frame's x-y plane,
    centred on its origin), ``hole_radius_m`` (a ring's inner radius; None: not a ring)
    and its world bounding box ``aabb_m``."""
    T_world: np.ndarray
    aabb_m: tuple[tuple[float, float, float], tuple[float, float, float]]
    hole_radius_m: float | None = None


def _ring_through_post(held: Held, goal: Goal, tolerance_m: float) -> bool:
    normal, centre = held.T_world[:3, 2], held.T_world[:3, 3]
    origin, axis = goal.T_world[:3, 3], goal.T_world[:3, 2]
    across = float(normal @ axis)
    if abs(across) < 1e-9:                 # the ring stands edge-on to the post
        return False
    s = float(normal @ (centre - origin)) / across   # where the axis meets the plane
    low, high = goal.axis_span_m
    if not low <= s <= high + tolerance_m:
        return False
    return float(np.linalg.norm(origin + s * axis - centre)) <= held.hole_radius_m


def _ring_around_point(held: Held, goal: Goal, tolerance_m: float) -> bool:
    normal, centre = held.T_world[:3, 2], held.T_world[:3, 3]
    offset = goal.T_world[:3, 3] - centre
    off_plane = float(normal @ offset)
    in_plane = float(np.linalg.norm(offset - off_plane * normal))
    return abs(off_plane) <= goal.radius_m + tolerance_m and in_plane <= held.hole_radius_m


def _resting_on(held: Held, goal: Goal, tolerance_m: float) -> bool:
    (lo, hi), (glo, ghi) = (np.asarray(b, float) for b in held.aabb_m), \
        (np.asarray(b, float) for b in goal.aabb_m)
    centre = (lo + hi) / 2.0
    over = bool(np.all(glo[:2] <= centre[:2]) and np.all(centre[:2] <= ghi[:2]))
    return over and abs(float(lo[2] - ghi[2])) <= tolerance_m


def placed_on(held: Held, goal: Goal, tolerance_m: float) -> bool:
    """Whether ``held``, let go where it is, counts as placed on ``goal``."""
    if held.hole_radius_m is not None and goal.form is GoalForm.POST:
        return _ring_through_post(held, goal, tolerance_m)
    if held.hole_radius_m is not None and goal.form is GoalForm.POINT:
        return _ring_around_point(held, goal, tolerance_m)
    return _resting_on(held, goal, tolerance_m)


def distance_to_goal(held: Held, goal: Goal) -> float:
    """How far (m, across the table) the object's centre is from the goal's: of two goals
    an object counts as placed on, the nearer wins."""
    lo, hi = (np.asarray(b, float) for b in held.aabb_m)
    return float(np.linalg.norm((lo + hi)[:2] / 2.0 - goal.T_world[:2, 3]))

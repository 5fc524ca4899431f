"""The scene of a repetition: the props a scenario places in ``world``.

Made by :func:`isle_academy_ros.scenarios.placement.scene_for_repetition`, latched on
``/scenario/scene`` as JSON, built by the simulator, drawn by front ends and looked at by
the trainee.
"""
from __future__ import annotations

import enum
from dataclasses import dataclass

__all__ = ['PropRole', 'PropShape', 'PlacedProp', 'Scene']


class PropRole(enum.StrEnum):
    """What a prop is for: judged, penalised or carried; a ``marker`` is only shown (it
    has no collision: a spot the instrument is placed at, or passes through)."""
    GLASS = 'glass'
    TARGET = 'target'
    ENVIRONMENT = 'environment'
    MOVABLE = 'movable'
    RING = 'ring'
    TOWER = 'tower'
    MARKER = 'marker'


class PropShape(enum.StrEnum):
    BOX = 'box'
    SPHERE = 'sphere'
    CYLINDER = 'cylinder'
    RING = 'ring'
    MESH = 'mesh'
    WIRE = 'wire'


@dataclass(frozen=True)
class PlacedProp:
    """A prop of the scenario file at its pose in ``world`` (m; quaternion x, y, z, w).
    The geometry and physics fields are those of
    :class:`isle_academy_ros.scenarios.model.Prop` (None where the file sets none);
    ``points_m`` (a wire's centre line) stays in the prop's own frame."""
    name: str
    role: PropRole
    shape: PropShape
    size_m: tuple[float, float, float] | None
    radius_m: float | None
    length_m: float | None
    mass_kg: float
    position_m: tuple[float, float, float]
    orientation_xyzw: tuple[float, float, float, float]
    thickness_m: float | None
    break_force_n: float | None
    excessive_force_n: float | None
    attach_force_n: float | None
    attach_to: str | None
    contact_stiffness_n_m: float | None
    rgba: tuple[float, float, float, float] | None
    mesh_path: str | None
    scale: tuple[float, float, float] | None
    points_m: tuple[tuple[float, float, float], ...] | None
    detach_speed_m_s: float | None = None

    @property
    def movable(self) -> bool:
        return self.mass_kg > 0.0


@dataclass(frozen=True)
class Scene:
    """The props in the world now: those of ``repetition`` (0-based) of ``scenario``, or
    none while waiting or between repetitions (``repetition``,
    ``approach_position_m``, where the instrument approaches the fixture from, and
    ``approach_axis``, the unit direction the jaws point going in, None)."""
    scenario: str
    repetition: int | None
    props: tuple[PlacedProp, ...]
    approach_position_m: tuple[float, float, float] | None
    approach_axis: tuple[float, float, float] | None = None

    def prop(self, name: str) -> PlacedProp | None:
        return next((p for p in self.props if p.name == name), None)

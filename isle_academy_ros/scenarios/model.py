"""The scenario model: the frozen dataclasses of a scenario file (props, steps, penalties,
scoring, the definition) and the constants naming its shapes, roles, step kinds, failure
events and penalty metrics.

Loaded by :mod:`isle_academy_ros.scenarios.loader`; placed in the world by
:mod:`isle_academy_ros.scenarios.placement`.
"""
from __future__ import annotations

from dataclasses import dataclass

from isle_academy_ros.interfaces.scene import PropRole, PropShape

__all__ = ['Prop', 'Step', 'Penalty', 'MetricRule', 'TimeScoring', 'EconomyScoring',
           'ScenarioDefinition', 'SHAPES', 'ROLES', 'STEP_KINDS', 'REQUIRABLE_PEDALS',
           'FAILURE_EVENTS', 'PENALTY_METRICS']

SHAPES = tuple(s.value for s in PropShape)
ROLES = tuple(r.value for r in PropRole)
#: What completes a step (see :class:`Step`).
STEP_KINDS = ('touch', 'grasp', 'place', 'scope', 'centre', 'reach')
#: The pedals a step may require pressed during it, each with the Step field that asks.
REQUIRABLE_PEDALS = {'clutch': 'clutch_required', 'arm_switch': 'arm_switch_required'}
#: Simulation events (``/sim/events`` types) a scenario may declare as failing at once.
FAILURE_EVENTS = ('tower_detached', 'glass_broken', 'object_fell')
#: The penalty metrics of the da Vinci Skills Simulator, each scored per scenario file
#: (``scoring.penalties.<name>``) from a measured value in its unit.
PENALTY_METRICS = {
    'instrument_collisions': 'count',     # instrument against instrument
    'excessive_force': 'count',           # instrument contacts over the prop's force limit
    'instruments_out_of_view': 's',       # time an instrument is outside the endoscope view
    'master_workspace_range': 'm',        # the largest master's motion-box diagonal
    'drops': 'count',                     # objects released away from a goal
    'missed_targets': 'count',            # targets touched out of turn or with the wrong energy
    'misapplied_energy': 's',             # energy pedal down while not touching a target
}


@dataclass(frozen=True)
class Prop:
    """A body of the scene. ``size_m`` (box), ``radius_m`` (sphere, cylinder; a ring's
    centre-line radius; a wire's radius), ``length_m`` (cylinder, along its z axis) and
    ``thickness_m`` (a ring's tube, the ring lies in its x-y plane); ``pose`` is in the
    fixture frame.

    A ``mesh`` takes its collision and visual geometry from the Wavefront OBJ file
    ``mesh_path`` (absolute; vertices in m in the prop frame, each axis multiplied by
    ``scale``). Static, it collides as the exact (concave) triangle mesh; movable, as
    the mesh's convex hull, its centre of mass at the prop frame's origin (so model a
    movable mesh around its mass centre). A ``wire`` is a static polyline of capsules of
    radius ``radius_m`` through ``points_m`` (m, prop frame), e.g. a rail a ring rides.

    Physics (all optional): ``mass_kg`` > 0 makes the body movable (dynamic);
    ``break_force_n``: it breaks (and disappears) when an instrument pushes on it harder
    (glass); ``excessive_force_n``: an instrument contact above this normal force is an
    ``excessive_force`` event; ``attach_force_n``: the body is held where it was placed by
    a fixed constraint (to the world, or to the prop ``attach_to``) that breaks above
    this force (a tower); ``detach_speed_m_s``: the same weld also breaks when an
    instrument strikes the body faster than this (m/s, the speed of the striking link at
    the contact's first step: a tower knocked, not pushed); ``contact_stiffness_n_m``: a
    compliant contact (N/m, with critical-ish damping) instead of a rigid one; ``rgba``:
    its colour."""
    name: str
    role: str
    shape: str
    pose: tuple[tuple[float, ...], tuple[float, ...]]  # (xyz m, rpy rad)
    size_m: tuple[float, float, float] | None = None
    radius_m: float | None = None
    length_m: float | None = None
    mass_kg: float = 0.0
    thickness_m: float | None = None
    break_force_n: float | None = None
    excessive_force_n: float | None = None
    attach_force_n: float | None = None
    attach_to: str | None = None
    contact_stiffness_n_m: float | None = None
    rgba: tuple[float, float, float, float] | None = None
    mesh_path: str | None = None
    scale: tuple[float, float, float] | None = None
    points_m: tuple[tuple[float, float, float], ...] | None = None
    detach_speed_m_s: float | None = None


@dataclass(frozen=True)
class Step:
    """One step of a repetition, completed by (``kind``):

    - ``touch``: the instrument touches a prop of ``role`` or the prop ``body``; with
      ``energy_pedal`` the touch counts only while that pedal is down (and with a
      different energy pedal down it is a missed target);
    - ``grasp``: the instrument grasps ``body``;
    - ``place``: ``body`` is released onto the prop ``onto`` (a ring with ``onto`` through
      its hole: :mod:`isle_academy_ros.simulation.placing`);
    - ``scope``: the camera uses the ``scope_deg`` scope;
    - ``centre``: the camera's view axis points within ``within_deg`` of ``body``;
    - ``reach``: the instrument tip comes within ``within_m`` of ``body``'s centre (a
      ``marker``: the instrument placed at a spot, judged from the tip pose).

    ``tool_axis_within_deg`` (touch): the step counts only while the instrument's
    jaws (its tip frame's z axis) point within this angle of the fixture's way in
    (``approach.axis``), so the wrist must be turned to the fixture's pose; a touch begun
    at a wrong angle completes once the wrist is turned while it lasts.
    ``clutch_required`` / ``arm_switch_required``: the step counts only once the clutch /
    the arm-switch pedal was pressed during it (:attr:`required_pedals`).
    ``instrument``: the PSM this step is judged on, when not the scenario's (its
    touches, grasps, placements and tip pose; e.g. the other instrument takes the ring)."""
    instruction: str
    kind: str = 'touch'
    role: str | None = None
    body: str | None = None
    onto: str | None = None
    scope_deg: int | None = None
    within_deg: float | None = None
    energy_pedal: str | None = None
    clutch_required: bool = False
    tool_axis_within_deg: float | None = None
    arm_switch_required: bool = False
    within_m: float | None = None
    instrument: str | None = None

    @property
    def required_pedals(self) -> tuple[str, ...]:
        """The pedals that must be pressed during the step before it counts."""
        return tuple(pedal for pedal, flag in REQUIRABLE_PEDALS.items() if getattr(self, flag))


@dataclass(frozen=True)
class Penalty:
    """Each instrument contact with a prop of ``contact_role`` costs ``points``."""
    name: str
    contact_role: str
    points: float


@dataclass(frozen=True)
class MetricRule:
    """A penalty metric (:data:`PENALTY_METRICS`): ``points_per_unit`` for every unit of
    its measured value above ``threshold`` (in the metric's unit)."""
    name: str
    threshold: float
    points_per_unit: float


@dataclass(frozen=True)
class TimeScoring:
    start_points: float
    threshold_s: float
    points_per_s: float


@dataclass(frozen=True)
class EconomyScoring:
    start_points: float
    threshold: float
    points_per_unit: float
    rotation_weight_m_per_rad: float


@dataclass(frozen=True)
class ScenarioDefinition:
    name: str
    title: str
    instrument: str
    time_limit_s: float
    props: tuple[Prop, ...]
    approach_xyz: tuple[float, float, float]
    fixture_poses: tuple[tuple[tuple[float, ...], tuple[float, ...]], ...]
    steps: tuple[Step, ...]
    penalties: tuple[Penalty, ...]
    time_scoring: TimeScoring
    economy_scoring: EconomyScoring
    metrics: tuple[MetricRule, ...] = ()
    failure_events: tuple[str, ...] = ()
    scope_deg: int = 0
    #: The fixture's way in (a unit vector in the fixture frame): the direction the jaws
    #: point entering it through ``approach_xyz``.
    approach_axis: tuple[float, float, float] = (0.0, 0.0, -1.0)
    #: What the trainee should avoid, shown with the instructions (the console's HUD and
    #: menu): the mistakes that cost points or end the run in this exercise.
    avoid: tuple[str, ...] = ()

    @property
    def repetitions(self) -> int:
        return len(self.fixture_poses)

    @property
    def instruments(self) -> tuple[str, ...]:
        """The PSMs the run is judged on: the scenario's, then any other a step names."""
        named = [self.instrument] + [s.instrument for s in self.steps if s.instrument]
        return tuple(dict.fromkeys(named))

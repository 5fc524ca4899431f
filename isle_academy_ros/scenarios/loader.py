"""Loading scenario files: YAML parsing and validation into the model of
:mod:`isle_academy_ros.scenarios.model`, every error a :class:`ConfigError` naming file
and field; the scenario files of a directory and their menu.

A scenario file (``config/scenarios/<name>.yaml``) holds the props in a fixture frame, one
fixture pose per repetition, the steps with their instruction text and success
condition, penalties and scoring thresholds. Frames and units: see the file's header.
Mesh props name a Wavefront OBJ file in the ``meshes/`` directory beside the scenario
file (``config/scenarios/meshes/``).
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import math

from isle_academy_ros.config import ConfigError, field, finite_number, load_yaml, number, \
    vector
from isle_academy_ros.pedals.layout import ENERGY_PEDALS
from isle_academy_ros.robot.arms import PSM_ARMS
from isle_academy_ros.scenarios.model import FAILURE_EVENTS, PENALTY_METRICS, ROLES, SHAPES, \
    EconomyScoring, MetricRule, Penalty, Prop, ScenarioDefinition, Step, TimeScoring

__all__ = ['load_scenario', 'scenario_path', 'list_scenarios', 'scenario_menu',
           'MESH_DIRECTORY', 'MIN_WIRE_SEGMENT_M', 'MAX_AVOID_CHARS']

MESH_DIRECTORY = 'meshes'  # beside the scenario file
#: Consecutive wire points closer than this (m) would make a degenerate segment.
MIN_WIRE_SEGMENT_M = 1e-6


def _pose(mapping: Any, *, source: str, prefix: str) -> tuple[tuple[float, ...], ...]:
    xyz = vector(mapping, 'xyz', 3, source=source, prefix=prefix)
    rpy = vector(mapping, 'rpy', 3, source=source, prefix=prefix, default=[0.0, 0.0, 0.0])
    return xyz, rpy


def _unit(mapping: Any, name: str, source: str) -> tuple[float, float, float]:
    """An optional direction (default straight down, [0, 0, -1]), normalised."""
    v = vector(mapping, name, 3, source=source, prefix='approach', default=[0.0, 0.0, -1.0])
    norm = math.sqrt(sum(c * c for c in v))
    if norm < 1e-6:
        raise ConfigError(f"{source}: field 'approach.{name}': must be a direction, got {list(v)}")
    return tuple(float(c) / norm for c in v)


#: The longest "avoid" line a scenario file may give (characters): a line of the HUD.
MAX_AVOID_CHARS = 120


def _avoid(raw: Any, source: str) -> tuple[str, ...]:
    """The scenario's ``avoid`` list: one or more lines of text, each non-empty and at most
    :data:`MAX_AVOID_CHARS` long (every exercise says what to avoid, as its instructions
    say what to do)."""
    lines = field(raw, 'avoid', list, source=source)
    if not lines:
        raise ConfigError(f"{source}: field 'avoid': must name at least one thing to avoid")
    for i, line in enumerate(lines):
        if not isinstance(line, str) or not line.strip() or len(line) > MAX_AVOID_CHARS:
            raise ConfigError(f"{source}: field 'avoid[{i}]': must be a line of text of 1 to "
                              f'{MAX_AVOID_CHARS} characters, got {str(line)[:80]!r}')
    return tuple(line.strip() for line in lines)


def _mesh_path(raw: Any, *, source: str, prefix: str, directory: Path) -> str:
    """The absolute path of the prop's OBJ file, ``mesh`` being relative to
    ``directory`` (``meshes/`` beside the scenario file)."""
    name = field(raw, 'mesh', str, source=source, prefix=prefix)
    try:
        path = (directory / name).resolve()
        is_file = path.is_file()
    except (OSError, ValueError) as err:  # a NUL byte, a name too long for the OS
        raise ConfigError(f"{source}: field '{prefix}.mesh': not a usable file name "
                          f'{name[:80]!r}: {getattr(err, "strerror", None) or err}') from err
    if path.suffix.lower() != '.obj':
        raise ConfigError(f"{source}: field '{prefix}.mesh': expected a Wavefront .obj file, "
                          f'got {name!r}')
    if not is_file:
        raise ConfigError(f"{source}: field '{prefix}.mesh': no such file {str(path)!r}")
    return str(path)


def _wire_points(raw: Any, *, source: str, prefix: str) -> tuple[tuple[float, ...], ...]:
    """The wire's centre line: at least two finite 3-vectors (m), consecutive ones
    distinct (each pair makes one segment)."""
    points = field(raw, 'points', list, source=source, prefix=prefix)
    if len(points) < 2:
        raise ConfigError(f"{source}: field '{prefix}.points': needs at least 2 points, "
                          f'got {len(points)}')
    out = []
    for k, point in enumerate(points):
        where = f"{source}: field '{prefix}.points[{k}]'"
        if not isinstance(point, (list, tuple)) or len(point) != 3 or not all(
                finite_number(v) for v in point):
            raise ConfigError(f'{where}: expected 3 finite numbers, got {point!r}')
        out.append(tuple(float(v) for v in point))
        if k and math.dist(out[k - 1], out[k]) < MIN_WIRE_SEGMENT_M:
            raise ConfigError(f'{where}: must differ from points[{k - 1}], got {point!r}')
    return tuple(out)


def _prop(raw: Any, index: int, source: str, directory: Path) -> Prop:
    """One prop; ``directory``: where mesh files are looked up."""
    prefix = f'props[{index}]'
    name = field(raw, 'name', str, source=source, prefix=prefix)
    role = field(raw, 'role', str, source=source, prefix=prefix)
    shape = field(raw, 'shape', str, source=source, prefix=prefix)
    if role not in ROLES:
        raise ConfigError(f"{source}: field '{prefix}.role': must be one of {ROLES}, got {role!r}")
    if shape not in SHAPES:
        raise ConfigError(f"{source}: field '{prefix}.shape': must be one of {SHAPES}, "
                          f'got {shape!r}')
    pose = _pose(field(raw, 'pose', dict, source=source, prefix=prefix),
                 source=source, prefix=f'{prefix}.pose')
    size = radius = length = None
    if shape == 'box':
        size = vector(raw, 'size', 3, source=source, prefix=prefix, positive=True)
    elif shape != 'mesh':
        radius = number(raw, 'radius', source=source, prefix=prefix, minimum=1e-4)
    if shape == 'cylinder':
        length = number(raw, 'length', source=source, prefix=prefix, minimum=1e-4)
    thickness = None
    if shape == 'ring':
        thickness = number(raw, 'thickness', source=source, prefix=prefix, minimum=1e-4)
        if thickness >= radius:
            raise ConfigError(f"{source}: field '{prefix}.thickness': must be less than the "
                              f'radius {radius}, got {thickness}')
    mesh_path = scale = points = None
    if shape == 'mesh':
        mesh_path = _mesh_path(raw, source=source, prefix=prefix, directory=directory)
        scale = vector(raw, 'scale', 3, source=source, prefix=prefix, default=[1.0, 1.0, 1.0],
                       positive=True)
    if shape == 'wire':
        points = _wire_points(raw, source=source, prefix=prefix)
    mass = number(raw, 'mass', source=source, prefix=prefix, default=0.0, minimum=0.0)
    if shape == 'wire' and mass > 0.0:
        raise ConfigError(f"{source}: field '{prefix}.mass': a wire is static (mass 0), "
                          f'got {mass}')

    def optional(key):
        return number(raw, key, source=source, prefix=prefix, default=None, minimum=1e-9) \
            if raw.get(key) is not None else None
    attach_to = field(raw, 'attach_to', str, source=source, prefix=prefix, default=None) \
        if raw.get('attach_to') is not None else None
    rgba = vector(raw, 'rgba', 4, source=source, prefix=prefix) \
        if raw.get('rgba') is not None else None
    if (optional('attach_force_n') is not None or attach_to) and mass <= 0.0:
        raise ConfigError(f"{source}: field '{prefix}.mass': an attached prop must be "
                          f'movable (mass > 0), got {mass}')
    if optional('detach_speed_m_s') is not None and optional('attach_force_n') is None \
            and not attach_to:
        raise ConfigError(f"{source}: field '{prefix}.detach_speed_m_s': only an attached "
                          'prop (attach_force_n or attach_to) can be knocked loose')
    return Prop(name, role, shape, pose, size, radius, length, mass, thickness,
                optional('break_force_n'), optional('excessive_force_n'),
                optional('attach_force_n'), attach_to, optional('contact_stiffness_n_m'),
                rgba, mesh_path, scale, points, optional('detach_speed_m_s'))


def _scope(raw: Any, source: str, prefix: str) -> int | None:
    if raw.get('scope_deg') is None:
        return None
    scope = field(raw, 'scope_deg', int, source=source, prefix=prefix)
    if scope not in (0, 30):
        raise ConfigError(f"{source}: field '{prefix + '.' if prefix else ''}scope_deg': must be "
                          f'0 or 30, got {scope}')
    return scope


def _step(raw: Any, index: int, source: str, props: tuple[Prop, ...]) -> Step:
    """One step: its ``success`` mapping names exactly one way to complete it
    (``touch_role``, ``touch``, ``grasp``, ``place`` + ``onto``, ``scope_deg``, ``centre`` +
    ``within_deg``, ``reach`` + ``within_m``), a touch optionally with
    ``tool_axis_within_deg``; see :class:`Step`."""
    prefix = f'steps[{index}]'
    instruction = field(raw, 'instruction', str, source=source, prefix=prefix)
    success = field(raw, 'success', dict, source=source, prefix=prefix)
    where = f'{prefix}.success'
    keys = [k for k in ('touch_role', 'touch', 'grasp', 'place', 'scope_deg', 'centre', 'reach')
            if k in success]
    if len(keys) != 1:
        got = sorted(success, key=str) or 'none'  # YAML keys may be any scalar
        raise ConfigError(f"{source}: field '{where}': needs exactly one of touch_role, touch, "
                          f'grasp, place, scope_deg, centre, reach; got {got}')
    names = {p.name: p for p in props}

    def prop_named(key):
        name = field(success, key, str, source=source, prefix=where)
        if name not in names:
            raise ConfigError(f"{source}: field '{where}.{key}': no prop named {name!r}")
        return name
    key = keys[0]
    kind, extra = {'touch_role': 'touch', 'scope_deg': 'scope'}.get(key, key), {}
    if key == 'touch_role':
        role = field(success, key, str, source=source, prefix=where)
        if role not in {p.role for p in props}:
            raise ConfigError(f"{source}: field '{where}.touch_role': no prop has role {role!r}")
        extra['role'] = role
    elif key == 'scope_deg':
        extra['scope_deg'] = _scope(success, source, where)
    else:
        extra['body'] = prop_named(key)
    if key in ('grasp', 'place') and names[extra['body']].mass_kg <= 0.0:
        raise ConfigError(f"{source}: field '{where}.{key}': prop {extra['body']!r} is static "
                          f'(mass 0) and cannot be picked up')
    if key == 'place':
        extra['onto'] = prop_named('onto')
    if key == 'centre':
        extra['within_deg'] = number(success, 'within_deg', source=source, prefix=where,
                                     minimum=0.1, maximum=90.0)
    if key == 'reach':
        extra['within_m'] = number(success, 'within_m', source=source, prefix=where,
                                   minimum=0.0005, maximum=0.05)
    if success.get('tool_axis_within_deg') is not None:
        if key not in ('touch_role', 'touch'):
            raise ConfigError(f"{source}: field '{where}.tool_axis_within_deg': only a touch "
                              f'step judges the tool axis')
        extra['tool_axis_within_deg'] = number(success, 'tool_axis_within_deg', source=source,
                                               prefix=where, minimum=1.0, maximum=90.0)
    pedal = field(raw, 'energy_pedal', str, source=source, prefix=prefix, default=None) \
        if raw.get('energy_pedal') is not None else None
    if pedal is not None and (kind != 'touch' or pedal not in ENERGY_PEDALS):
        raise ConfigError(f"{source}: field '{prefix}.energy_pedal': only a touch step takes "
                          f'one of {ENERGY_PEDALS}, got {pedal!r}')
    clutch = field(raw, 'clutch_required', bool, source=source, prefix=prefix, default=False)
    switch = field(raw, 'arm_switch_required', bool, source=source, prefix=prefix,
                   default=False)
    if raw.get('instrument') is not None:
        extra['instrument'] = _instrument(raw, source, prefix)
    return Step(instruction, kind, energy_pedal=pedal, clutch_required=clutch,
                arm_switch_required=switch, **extra)


def _instrument(raw: dict, source: str, prefix: str = '') -> str:
    """The ``instrument`` field: one of the patient-side arms (PSM_ARMS)."""
    name = field(raw, 'instrument', str, source=source, prefix=prefix)
    if name not in PSM_ARMS:
        where = f'{prefix}.instrument' if prefix else 'instrument'
        raise ConfigError(f"{source}: field '{where}': must be one of {PSM_ARMS}, "
                          f'got {name!r}')
    return name


def _metric_rules(raw: dict, source: str) -> tuple[MetricRule, ...]:
    """Every metric of :data:`PENALTY_METRICS`, each with ``threshold`` and
    ``points_per_unit``; a drop must weigh more than an excessive force."""
    unknown = sorted(set(raw) - set(PENALTY_METRICS), key=str)  # YAML keys: any scalar
    if unknown:
        raise ConfigError(f"{source}: field 'scoring.penalties.{unknown[0]}': not a penalty "
                          f'metric (known: {", ".join(PENALTY_METRICS)})')
    rules = {}
    for name in PENALTY_METRICS:
        prefix = f'scoring.penalties.{name}'
        entry = field(raw, name, dict, source=source, prefix='scoring.penalties')
        rules[name] = MetricRule(name, number(entry, 'threshold', source=source, prefix=prefix,
                                              minimum=0.0),
                                 number(entry, 'points_per_unit', source=source, prefix=prefix,
                                        minimum=0.0))
    if rules['drops'].points_per_unit <= rules['excessive_force'].points_per_unit:
        raise ConfigError(f"{source}: field 'scoring.penalties.drops.points_per_unit': a drop "
                          f'must weigh more than an excessive force '
                          f"({rules['excessive_force'].points_per_unit}), "
                          f"got {rules['drops'].points_per_unit}")
    return tuple(rules.values())


def _parse(raw: Any, source: str) -> ScenarioDefinition:
    if not isinstance(raw, dict):
        raise ConfigError(f"{source}: field '<root>': expected a mapping, got "
                          f'{type(raw).__name__}')
    meshes = Path(source).parent / MESH_DIRECTORY
    props = tuple(_prop(p, i, source, meshes)
                  for i, p in enumerate(field(raw, 'props', list, source=source)))
    names = [p.name for p in props]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise ConfigError(f"{source}: field 'props': duplicate prop names {duplicates}")
    for i, p in enumerate(props):
        if p.attach_to is not None and (p.attach_to not in names or p.attach_to == p.name):
            raise ConfigError(f"{source}: field 'props[{i}].attach_to': no other prop named "
                              f'{p.attach_to!r}')
    repetitions = field(raw, 'repetitions', list, source=source)
    if not repetitions:
        raise ConfigError(f"{source}: field 'repetitions': needs at least one repetition")
    fixture_poses = tuple(
        _pose(field(r, 'fixture_pose', dict, source=source, prefix=f'repetitions[{i}]'),
              source=source, prefix=f'repetitions[{i}].fixture_pose')
        for i, r in enumerate(repetitions))
    raw_steps = field(raw, 'steps', list, source=source)
    if not raw_steps:
        raise ConfigError(f"{source}: field 'steps': needs at least one step")
    steps = tuple(_step(st, i, source, props) for i, st in enumerate(raw_steps))
    penalties = tuple(
        Penalty(name,
                field(p, 'contact_role', str, source=source, prefix=f'penalties.{name}'),
                number(p, 'points', source=source, prefix=f'penalties.{name}', minimum=0.0))
        for name, p in field(raw, 'penalties', dict, source=source, default={}).items())
    scoring = field(raw, 'scoring', dict, source=source)
    metrics = _metric_rules(field(scoring, 'penalties', dict, source=source,
                                  prefix='scoring'), source)
    failure = field(raw, 'failure', list, source=source, default=[])
    for i, kind in enumerate(failure):
        if kind not in FAILURE_EVENTS:
            raise ConfigError(f"{source}: field 'failure[{i}]': must be one of "
                              f'{FAILURE_EVENTS}, got {kind!r}')
    scope = _scope(raw, source, '')
    t = field(scoring, 'time', dict, source=source, prefix='scoring')
    e = field(scoring, 'economy_of_motion', dict, source=source, prefix='scoring')

    def pos(m, key, prefix):
        return number(m, key, source=source, prefix=prefix, minimum=0.0)
    approach = field(raw, 'approach', dict, source=source)
    return ScenarioDefinition(
        name=field(raw, 'name', str, source=source),
        title=field(raw, 'title', str, source=source),
        instrument=_instrument(raw, source),
        time_limit_s=number(raw, 'time_limit_s', source=source, minimum=1.0),
        avoid=_avoid(raw, source),
        props=props,
        approach_xyz=_pose(field(approach, 'pose', dict, source=source, prefix='approach'),
                           source=source, prefix='approach.pose')[0],
        approach_axis=_unit(approach, 'axis', source),
        fixture_poses=fixture_poses,
        steps=tuple(steps),
        penalties=penalties,
        time_scoring=TimeScoring(pos(t, 'start_points', 'scoring.time'),
                                 pos(t, 'threshold_s', 'scoring.time'),
                                 pos(t, 'points_per_s', 'scoring.time')),
        economy_scoring=EconomyScoring(
            pos(e, 'start_points', 'scoring.economy_of_motion'),
            pos(e, 'threshold', 'scoring.economy_of_motion'),
            pos(e, 'points_per_unit', 'scoring.economy_of_motion'),
            pos(e, 'rotation_weight_m_per_rad', 'scoring.economy_of_motion')),
        metrics=metrics,
        failure_events=tuple(failure),
        scope_deg=scope if scope is not None else 0,
    )


def load_scenario(path: str | Path) -> ScenarioDefinition:
    """Load and validate one scenario file; :class:`ConfigError` names file and field."""
    return _parse(load_yaml(path), str(path))


def scenario_path(name: str, directory: str | Path) -> Path:
    """The file of scenario ``name``: only a file of ``directory`` itself (a name with a
    path in it, e.g. ``../x``, is no scenario)."""
    known = list_scenarios(directory)
    if name not in known:
        raise ConfigError(f'{Path(directory) / (name[:80] + ".yaml")}: no such scenario '
                          f'{name[:80]!r} (known: {", ".join(known) or "none"})')
    return Path(directory) / f'{name}.yaml'


def list_scenarios(directory: str | Path) -> list[str]:
    return sorted(p.stem for p in Path(directory).glob('*.yaml'))


def scenario_menu(directory: str | Path) -> list[dict]:
    """One entry per scenario file, for a front end's menu: ``name``, ``title``,
    ``repetitions``, ``steps``, ``time_limit_s``, ``scope_deg``, ``avoid``; a file that does not load
    is listed with its ``error`` (file, field, problem) instead."""
    menu = []
    for name in list_scenarios(directory):
        try:
            d = load_scenario(Path(directory) / f'{name}.yaml')
        except ConfigError as err:
            menu.append({'name': name, 'error': str(err)})
            continue
        menu.append({'name': name, 'title': d.title, 'repetitions': d.repetitions,
                     'steps': len(d.steps), 'time_limit_s': d.time_limit_s,
                     'scope_deg': d.scope_deg, 'avoid': list(d.avoid)})
    return menu

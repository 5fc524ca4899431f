"""Typed corridor values for tests: events with the fields a test does not care about
filled in, so a test names only what it is about."""
from isle_academy_ros.interfaces.events import ScenarioEvent, ScenarioEventType, SimEvent, \
    SimEventType
from isle_academy_ros.scenarios.model import PENALTY_METRICS

__all__ = ['sim_event', 'scenario_event', 'final_json']


def sim_event(kind, *, stamp_ns=0, instrument='PSM1', part='jaw_1', body='ball', role='target',
              repetition=0, force_n=0.0, position_m=(0.0, 0.0, 0.0), **extra) -> SimEvent:
    return SimEvent(SimEventType(kind), instrument, part, body, role, repetition, force_n,
                    tuple(position_m), int(stamp_ns), **extra)


def scenario_event(kind, *, stamp_ns=0, scenario='wrist_articulation_1', repetition=1,
                   repetitions=3, step=1, elapsed_s=0.0, **extra) -> ScenarioEvent:
    return ScenarioEvent(ScenarioEventType(kind), scenario, repetition, repetitions, step,
                         int(stamp_ns), elapsed_s, **extra)


def final_json(state='passed', time_points=50.0, economy_points=50.0, **penalties) -> dict:
    """A final breakdown's JSON as /score/final and score.json have it: time and economy
    out of 50 each, and penalties by name with their points (a penalty metric of
    PENALTY_METRICS gets a threshold, a scenario's contact penalty not)."""
    lines = []
    for name, points in penalties.items():
        line = {'name': name, 'count': 1, 'points_each': points, 'points': points}
        if name in PENALTY_METRICS:
            line.update(threshold=0.0, points_per_unit=points, value=1.0,
                        unit=PENALTY_METRICS[name])
        lines.append(line)
    efficiency, penalty_points = time_points + economy_points, sum(penalties.values())
    metrics = [{'name': 'time', 'value': 60.0, 'unit': 's', 'points': time_points,
                'max_points': 50.0},
               {'name': 'economy_of_motion', 'value': 5.0, 'unit': 'm',
                'points': economy_points, 'max_points': 50.0},
               {'name': 'tip_path_length', 'value': 1.0, 'unit': 'm', 'points': 0.0,
                'max_points': 0.0}]
    return {'scenario': 'sea_spikes_1', 'title': 'Sea Spikes 1', 'state': state, 'reason': '',
            'repetitions_completed': 3, 'repetitions': 3, 'metrics': metrics,
            'penalties': lines, 'efficiency_points': efficiency,
            'penalty_points': penalty_points,
            'total': max(0.0, efficiency - penalty_points) if state == 'passed' else 0.0}


#: A placed prop's fields a test need not give (the physics ones unset, at the origin).
PROP_DEFAULTS = {'size_m': None, 'radius_m': None, 'length_m': None, 'mass_kg': 0.0,
                 'position_m': (0.0, 0.0, 0.0), 'orientation_xyzw': (0.0, 0.0, 0.0, 1.0),
                 'thickness_m': None, 'break_force_n': None, 'excessive_force_n': None,
                 'attach_force_n': None, 'attach_to': None, 'contact_stiffness_n_m': None,
                 'rgba': None, 'mesh_path': None, 'scale': None, 'points_m': None}


def scene_of(data: dict):
    """A :class:`Scene` from a test's partial description: ``props`` as dicts with the
    fields that matter (``name``, ``role``, ``shape`` and the geometry), ``repetition``
    (default 0), ``scenario`` and ``approach_position_m`` optional."""
    from isle_academy_ros.interfaces.codec import decode
    from isle_academy_ros.interfaces.scene import Scene
    return decode(Scene, {'scenario': data.get('scenario', 'test'),
                          'repetition': data.get('repetition', 0),
                          'props': [{**PROP_DEFAULTS, **p} for p in data.get('props', [])],
                          'approach_position_m': data.get('approach_position_m')})

"""Typed corridor values for tests: events with the fields a test does not care about
filled in, so a test names only what it is about."""
from isle_academy_ros.interfaces.events import ScenarioEvent, ScenarioEventType, SimEvent, \
    SimEventType

__all__ = ['sim_event', 'scenario_event']


def sim_event(kind, *, stamp_ns=0, instrument='PSM1', part='jaw_1', body='ball', role='target',
              repetition=0, force_n=0.0, position_m=(0.0, 0.0, 0.0), **extra) -> SimEvent:
    return SimEvent(SimEventType(kind), instrument, part, body, role, repetition, force_n,
                    tuple(position_m), int(stamp_ns), **extra)


def scenario_event(kind, *, stamp_ns=0, scenario='wrist_articulation_1', repetition=1,
                   repetitions=3, step=1, elapsed_s=0.0, **extra) -> ScenarioEvent:
    return ScenarioEvent(ScenarioEventType(kind), scenario, repetition, repetitions, step,
                         int(stamp_ns), elapsed_s, **extra)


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

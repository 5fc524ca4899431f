"""Scenario files: the shipped ones load; malformed ones fail naming file and field."""
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from isle_academy_ros.interfaces.codec import encode, from_text, to_text
from isle_academy_ros.interfaces.scene import Scene
from isle_academy_ros.config import ConfigError
from isle_academy_ros.scenarios.definition import definition_from_json, definition_to_json, \
    list_scenarios, load_scenario, scenario_menu, scenario_path, scene_for_repetition
from isle_academy_ros.scenarios.session import ScenarioSession

SCENARIOS = Path(__file__).resolve().parents[2] / 'config' / 'scenarios'


def wrist_yaml():
    return yaml.safe_load((SCENARIOS / 'wrist_articulation_1.yaml').read_text())


def write(tmp_path, data, name='broken.yaml'):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data) if not isinstance(data, str) else data)
    return path


def test_every_shipped_scenario_loads():
    names = list_scenarios(SCENARIOS)
    assert 'wrist_articulation_1' in names
    for name in names:
        definition = load_scenario(SCENARIOS / f'{name}.yaml')
        assert definition.repetitions >= 1 and definition.steps


def test_wrist_articulation_has_glass_and_a_target_and_several_cube_angles():
    definition = load_scenario(SCENARIOS / 'wrist_articulation_1.yaml')
    roles = {p.role for p in definition.props}
    assert {'glass', 'target'} <= roles
    assert len({pose[1] for pose in definition.fixture_poses}) == definition.repetitions >= 3


def test_scene_places_props_through_the_fixture_pose():
    definition = load_scenario(SCENARIOS / 'wrist_articulation_1.yaml')
    ball = next(p for p in definition.props if p.name == 'ball')
    for k in range(definition.repetitions):
        scene = scene_for_repetition(definition, k)
        placed = scene.prop('ball')
        xyz, _ = definition.fixture_poses[k]
        distance = np.linalg.norm(np.subtract(placed.position_m, xyz))
        assert distance == pytest.approx(np.linalg.norm(ball.pose[0]), abs=1e-12)
        assert np.linalg.norm(placed.orientation_xyzw) == pytest.approx(1.0)


def test_definition_survives_a_json_round_trip():
    definition = load_scenario(SCENARIOS / 'wrist_articulation_1.yaml')
    again = definition_from_json(json.loads(json.dumps(definition_to_json(definition))))
    assert again == definition


def test_malformed_yaml_names_the_file_and_line(tmp_path):
    path = write(tmp_path, 'name: [unclosed\n')
    with pytest.raises(ConfigError, match=r'broken\.yaml: malformed YAML \(line'):
        load_scenario(path)


@pytest.mark.parametrize('mutate, message', [
    (lambda d: d.pop('time_limit_s'), r"field 'time_limit_s': missing"),
    (lambda d: d['props'][0].update(shape='cone'), r"field 'props\[0\]\.shape': must be one of"),
    (lambda d: d['props'][1].update(size=[0.1, 0.1]), r"field 'props\[1\]\.size': expected 3"),
    (lambda d: d['props'][6].update(radius=float('nan')), r"props\[6\]\.radius': must be finite"),
    (lambda d: d['steps'][1]['success'].update(touch_role='movable'),
     r"steps\[1\]\.success\.touch_role': no prop has role"),
    (lambda d: d['scoring']['time'].update(threshold_s=-1), r"scoring\.time\.threshold_s': must be >="),
    (lambda d: d.update(repetitions=[]), r"field 'repetitions': needs at least one"),
    (lambda d: d['props'].append(dict(d['props'][0])), r"duplicate prop names \['glass_bottom'\]"),
    (lambda d: d.pop('avoid'), r"field 'avoid': missing"),
    (lambda d: d.update(avoid=[]), r"field 'avoid': must name at least one thing"),
    # an unquoted 'a: b' in YAML is a mapping, not a line
    (lambda d: d['avoid'].insert(0, {'touching the glass': 'it breaks'}),
     r"field 'avoid\[0\]': must be a line of text"),
    (lambda d: d['avoid'].insert(0, 'x' * 121), r"field 'avoid\[0\]': must be a line of text"),
    # only a welded prop can be knocked loose; a detach speed must be positive
    (lambda d: d['props'][6].update(detach_speed_m_s=0.1),
     r"field 'props\[6\]\.detach_speed_m_s': only an attached prop"),
    (lambda d: d['props'][6].update(mass=0.01, attach_force_n=3.0, detach_speed_m_s=0.0),
     r"field 'props\[6\]\.detach_speed_m_s': must be >="),
])
def test_invalid_fields_are_reported_by_dotted_name(tmp_path, mutate, message):
    data = wrist_yaml()
    mutate(data)
    with pytest.raises(ConfigError, match=r'broken\.yaml: .*' + message):
        load_scenario(write(tmp_path, data))


def test_every_exercise_says_what_to_avoid_and_the_menu_and_status_show_it():
    menu = {e['name']: e for e in scenario_menu(SCENARIOS)}
    for name in list_scenarios(SCENARIOS):
        definition = load_scenario(SCENARIOS / f'{name}.yaml')
        assert definition.avoid and all(definition.avoid), name
        assert menu[name]['avoid'] == list(definition.avoid)
    wrist = load_scenario(SCENARIOS / 'wrist_articulation_1.yaml')
    assert any('glass' in line for line in wrist.avoid)
    status = ScenarioSession(wrist).status(0)
    assert status['avoid'] == list(wrist.avoid) and status['state'] == 'waiting'


def test_unknown_scenario_lists_the_known_ones():
    with pytest.raises(ConfigError, match=r'no such scenario .*known: .*wrist_articulation_1'):
        scenario_path('no_such_scenario', SCENARIOS)


SPIKE = SCENARIOS / 'meshes' / 'sea_spike.obj'
# indices of the props added to Wrist Articulation 1 below
MESH = len(wrist_yaml()['props'])
WIRE = MESH + 1


def with_mesh_and_wire(tmp_path):
    """Wrist Articulation 1 plus a scaled mesh and a three-point wire; the mesh file is
    copied into ``meshes/`` beside where the test writes the scenario."""
    (tmp_path / 'meshes').mkdir(exist_ok=True)
    (tmp_path / 'meshes' / 'spike.obj').write_bytes(SPIKE.read_bytes())
    data = wrist_yaml()
    data['props'] += [
        {'name': 'spike', 'role': 'environment', 'shape': 'mesh', 'mesh': 'spike.obj',
         'scale': [1.0, 1.0, 2.0], 'pose': {'xyz': [0.05, 0.0, 0.0]}},
        {'name': 'rail', 'role': 'environment', 'shape': 'wire', 'radius': 0.001,
         'points': [[0.0, 0.0, 0.06], [0.02, 0.0, 0.05], [0.04, 0.01, 0.04]],
         'pose': {'xyz': [0.0, 0.0, 0.0]}},
    ]
    return data


def test_the_shipped_mesh_is_a_small_obj_in_metres():
    vertices = [line.split()[1:] for line in SPIKE.read_text().splitlines()
                if line.startswith('v ')]
    assert 4 <= len(vertices) <= 50
    assert max(abs(float(v)) for vertex in vertices for v in vertex) < 0.1, 'metres, not mm'


def test_a_mesh_and_a_wire_load_into_the_scene_and_survive_json(tmp_path):
    definition = load_scenario(write(tmp_path, with_mesh_and_wire(tmp_path), 'props.yaml'))
    spike, rail = definition.props[MESH], definition.props[WIRE]
    assert spike.shape == 'mesh' and Path(spike.mesh_path).is_absolute()
    assert Path(spike.mesh_path) == (tmp_path / 'meshes' / 'spike.obj').resolve()
    assert spike.scale == (1.0, 1.0, 2.0) and spike.mass_kg == 0.0
    assert rail.shape == 'wire' and rail.radius_m == 0.001 and rail.mass_kg == 0.0
    assert rail.points_m == ((0.0, 0.0, 0.06), (0.02, 0.0, 0.05), (0.04, 0.01, 0.04))
    assert definition.props[0].mesh_path is None and definition.props[0].points_m is None
    again = definition_from_json(json.loads(json.dumps(definition_to_json(definition))))
    assert again == definition
    scene = scene_for_repetition(definition, 1)
    assert from_text(Scene, to_text(scene)) == scene
    props = encode(scene)['props']
    props = {p['name']: p for p in props}
    assert props['spike']['mesh_path'] == spike.mesh_path
    assert props['spike']['scale'] == [1.0, 1.0, 2.0]
    assert props['rail']['points_m'][2] == [0.04, 0.01, 0.04], 'points stay in the prop frame'
    assert props['ball']['mesh_path'] is None and props['ball']['points_m'] is None


def test_a_mesh_scale_defaults_to_one(tmp_path):
    data = with_mesh_and_wire(tmp_path)
    del data['props'][MESH]['scale']
    assert load_scenario(write(tmp_path, data)).props[MESH].scale == (1.0, 1.0, 1.0)


@pytest.mark.parametrize('mutate, message', [
    (lambda p: p[MESH].update(mesh='no_such.obj'), rf"props\[{MESH}\]\.mesh': no such file"),
    (lambda p: p[MESH].pop('mesh'), rf"props\[{MESH}\]\.mesh': missing"),
    (lambda p: p[MESH].update(mesh='spike.stl'), rf"props\[{MESH}\]\.mesh': expected a Wavefront"),
    (lambda p: p[MESH].update(scale=[1.0, 0.0, 1.0]),
     rf"props\[{MESH}\]\.scale': must be positive"),
    (lambda p: p[WIRE].update(points=[[0.0, 0.0, 0.0]]),
     rf"props\[{WIRE}\]\.points': needs at least 2 points, got 1"),
    (lambda p: p[WIRE].update(points=[[0.0, 0.0, 0.0], [0.01, float('nan'), 0.0]]),
     rf"props\[{WIRE}\]\.points\[1\]': expected 3 finite numbers"),
    (lambda p: p[WIRE].update(points=[[0.0, 0.0, 0.0], [0.01, 0.0]]),
     rf"props\[{WIRE}\]\.points\[1\]': expected 3 finite numbers"),
    (lambda p: p[WIRE].update(points=[[0.0, 0.0, 0.0], [0.01, 0.0, 0.0], [0.01, 0.0, 0.0]]),
     rf"props\[{WIRE}\]\.points\[2\]': must differ from points\[1\]"),
    (lambda p: p[WIRE].update(radius=0.0), rf"props\[{WIRE}\]\.radius': must be >="),
    (lambda p: p[WIRE].update(radius=-0.001), rf"props\[{WIRE}\]\.radius': must be >="),
    (lambda p: p[WIRE].pop('radius'), rf"props\[{WIRE}\]\.radius': missing"),
    (lambda p: p[WIRE].update(mass=0.01), rf"props\[{WIRE}\]\.mass': a wire is static"),
])
def test_malformed_meshes_and_wires_are_reported_by_dotted_name(tmp_path, mutate, message):
    data = with_mesh_and_wire(tmp_path)
    mutate(data['props'])
    with pytest.raises(ConfigError, match=r'broken\.yaml: .*' + message):
        load_scenario(write(tmp_path, data))


def scenario_yaml(name):
    return yaml.safe_load((SCENARIOS / f'{name}.yaml').read_text())


@pytest.mark.parametrize('name, mutate, message', [
    ('wrist_articulation_1', lambda d: d['steps'][0]['success'].update(touch='ball'),
     r"field 'steps\[0\]\.success': needs exactly one of touch_role, touch, grasp, place"),
    ('wrist_articulation_1', lambda d: d['steps'][0].update(success={'touch': 'nothing'}),
     r"field 'steps\[0\]\.success\.touch': no prop named 'nothing'"),
    ('wrist_articulation_1', lambda d: d['steps'][0].update(success={'grasp': 'ball'}),
     r"field 'steps\[0\]\.success\.grasp': prop 'ball' is static"),
    ('wrist_articulation_1', lambda d: d['steps'][0]['success'].pop('within_m'),
     r"field 'steps\[0\]\.success\.within_m': missing"),
    ('wrist_articulation_1', lambda d: d['steps'][0]['success'].update(within_m=0.2),
     r"field 'steps\[0\]\.success\.within_m': must be <= 0\.05"),
    ('arm_switch_1', lambda d: d['steps'][0].update(arm_switch_required='yes'),
     r"field 'steps\[0\]\.arm_switch_required': expected bool"),
    ('arm_switch_1', lambda d: d.update(instrument='PSM3'),
     r"field 'instrument': must be one of \('PSM1', 'PSM2'\), got 'PSM3'"),
    ('sea_spikes_1', lambda d: d['steps'][1].update(instrument='ECM'),
     r"field 'steps\[1\]\.instrument': must be one of \('PSM1', 'PSM2'\), got 'ECM'"),
    ('sea_spikes_1', lambda d: d['steps'][1]['success'].pop('onto'),
     r"field 'steps\[1\]\.success\.onto': missing"),
    ('energy_switching_1', lambda d: d['steps'][0].update(energy_pedal='clutch'),
     r"field 'steps\[0\]\.energy_pedal': only a touch step takes one of"),
    ('camera_0', lambda d: d['steps'][0]['success'].update(within_deg=120.0),
     r"field 'steps\[0\]\.success\.within_deg': must be <= 90"),
    ('camera_targeting_1', lambda d: d.update(scope_deg=45),
     r"field 'scope_deg': must be 0 or 30, got 45"),
    ('ring_tower_transfer_1', lambda d: d.update(failure=['tower_fell']),
     r"field 'failure\[0\]': must be one of \('tower_detached'"),
    ('clutch_1', lambda d: d['steps'][1].update(clutch_required='yes'),
     r"field 'steps\[1\]\.clutch_required': expected bool"),
    ('clutch_1', lambda d: d['scoring']['penalties'].pop('drops'),
     r"field 'scoring\.penalties\.drops': missing"),
    ('clutch_1', lambda d: d['scoring']['penalties'].update(collisions={}),
     r"field 'scoring\.penalties\.collisions': not a penalty metric"),
    ('clutch_1', lambda d: d['scoring']['penalties']['drops'].update(points_per_unit=2.0),
     r"field 'scoring\.penalties\.drops\.points_per_unit': a drop must weigh more than an "
     r"excessive force \(3\.0\), got 2\.0"),
    ('clutch_1', lambda d: d['scoring']['penalties']['misapplied_energy'].update(threshold=-1),
     r"field 'scoring\.penalties\.misapplied_energy\.threshold': must be >= 0"),
    ('sea_spikes_1', lambda d: d['steps'][0]['success'].update(tool_axis_within_deg=10.0),
     r"field 'steps\[0\]\.success\.tool_axis_within_deg': only a touch step"),
    ('wrist_articulation_2', lambda d: d['steps'][1]['success'].update(tool_axis_within_deg=0.5),
     r"field 'steps\[1\]\.success\.tool_axis_within_deg': must be >= 1"),
    ('wrist_articulation_1', lambda d: d['approach'].update(axis=[0.0, 0.0, 0.0]),
     r"field 'approach\.axis': must be a direction"),
    ('wrist_articulation_1', lambda d: d['approach'].update(axis=[0.0, 1.0]),
     r"field 'approach\.axis': expected 3 finite numbers"),
])
def test_a_malformed_step_failure_or_metric_names_the_file_and_field(tmp_path, name, mutate,
                                                                    message):
    data = scenario_yaml(name)
    mutate(data)
    (tmp_path / 'meshes').symlink_to(SCENARIOS / 'meshes')
    with pytest.raises(ConfigError, match=r'broken\.yaml: .*' + message):
        load_scenario(write(tmp_path, data))


def test_every_shipped_scenario_weighs_a_drop_above_an_excessive_force_and_lists_all_metrics():
    from isle_academy_ros.scenarios.definition import PENALTY_METRICS
    for name in list_scenarios(SCENARIOS):
        rules = {m.name: m for m in load_scenario(SCENARIOS / f'{name}.yaml').metrics}
        assert set(rules) == set(PENALTY_METRICS), name
        assert rules['drops'].points_per_unit > rules['excessive_force'].points_per_unit, name


def test_the_way_in_turns_with_each_repetitions_fixture(tmp_path):
    """``approach.axis`` (fixture frame, normalised on load; straight down unless set) is
    published in ``world``, turned by each repetition's fixture pose."""
    from isle_academy_ros.scenarios.definition import scene_for_repetition
    data = scenario_yaml('wrist_articulation_1')
    data['approach']['axis'] = [0.0, 0.0, -2.0]
    data['repetitions'] = [{'fixture_pose': {'xyz': [0.0, 0.0, 0.0], 'rpy': [0.0, 0.0, 0.0]}},
                           {'fixture_pose': {'xyz': [0.0, 0.0, 0.0], 'rpy': [0.5, 0.0, 0.0]}}]
    definition = load_scenario(write(tmp_path, data))
    assert definition.approach_axis == (0.0, 0.0, -1.0)
    assert scene_for_repetition(definition, 0).approach_axis == pytest.approx((0.0, 0.0, -1.0))
    assert scene_for_repetition(definition, 1).approach_axis == \
        pytest.approx((0.0, math.sin(0.5), -math.cos(0.5)))
    assert load_scenario(SCENARIOS / 'clutch_1.yaml').approach_axis == (0.0, 0.0, -1.0)


def test_the_ring_tower_transfer_towers_come_loose_by_force_and_by_a_knock():
    for name in ('ring_tower_transfer_1', 'ring_tower_transfer_2'):
        definition = load_scenario(SCENARIOS / f'{name}.yaml')
        towers = [p for p in scene_for_repetition(definition, 0).props if p.role == 'tower']
        assert towers and all(t.attach_force_n == 3.0 and t.detach_speed_m_s == 0.15
                              for t in towers), name
        assert 'tower_detached' in definition.failure_events
        assert any('knocking' in line for line in definition.avoid)

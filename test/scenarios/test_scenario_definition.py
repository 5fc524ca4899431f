"""Scenario files: the shipped ones load; malformed ones fail naming file and field."""
import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from isle_academy_ros.config import ConfigError
from isle_academy_ros.scenarios.definition import definition_from_json, definition_to_json, \
    list_scenarios, load_scenario, scenario_path, scene_for_repetition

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
        placed = next(p for p in scene['props'] if p['name'] == 'ball')
        xyz, _ = definition.fixture_poses[k]
        distance = np.linalg.norm(np.subtract(placed['position_m'], xyz))
        assert distance == pytest.approx(np.linalg.norm(ball.pose[0]), abs=1e-12)
        assert np.linalg.norm(placed['orientation_xyzw']) == pytest.approx(1.0)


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
    (lambda d: d['steps'][0]['success'].update(touch_role='movable'),
     r"steps\[0\]\.success\.touch_role': no prop has role"),
    (lambda d: d['scoring']['time'].update(threshold_s=-1), r"scoring\.time\.threshold_s': must be >="),
    (lambda d: d.update(repetitions=[]), r"field 'repetitions': needs at least one"),
    (lambda d: d['props'].append(dict(d['props'][0])), r"duplicate prop names \['glass_bottom'\]"),
])
def test_invalid_fields_are_reported_by_dotted_name(tmp_path, mutate, message):
    data = wrist_yaml()
    mutate(data)
    with pytest.raises(ConfigError, match=r'broken\.yaml: .*' + message):
        load_scenario(write(tmp_path, data))


def test_unknown_scenario_lists_the_known_ones():
    with pytest.raises(ConfigError, match=r'no such scenario .*known: .*wrist_articulation_1'):
        scenario_path('no_such_scenario', SCENARIOS)

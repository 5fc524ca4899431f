"""Fuzzing the scenario loader: damaged copies of the shipped scenario files load or are
refused with a ConfigError naming the file and the field, nothing else, in bounded time."""
import copy
from pathlib import Path

import pytest
from fault_inputs import damaged_bytes, damaged_tree, damaged_yaml_text, dump, fuzz, \
    parsed_or_refused, tree_keys, yaml_values
from hypothesis import example, given
from hypothesis import strategies as st

from isle_academy_ros.config import ConfigError, load_yaml
from isle_academy_ros.scenarios.loader import MESH_DIRECTORY, load_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / 'config' / 'scenarios'
NAMES = sorted(p.name for p in SCENARIOS.glob('*.yaml'))
TEXTS = {name: (SCENARIOS / name).read_text(encoding='utf-8') for name in NAMES}
TREES = {name: load_yaml(SCENARIOS / name) for name in NAMES}
KEYS = set().union(*(tree_keys(t) for t in TREES.values()))


def edited(name, *path_and_value):
    """A copy of the shipped tree ``name`` with the node at ``path`` set to ``value``."""
    *path, key, value = path_and_value
    tree = copy.deepcopy(TREES[name])
    node = tree
    for step in path:
        node = node[step]
    node[key] = value
    return tree


# Inputs the fuzzer found tracebacks for (now ConfigErrors naming file and field).
HUGE = 10 ** 400                                  # float(HUGE): OverflowError
HUGE_NUMBER = edited('sea_spikes_1.yaml', 'time_limit_s', HUGE)
HUGE_IN_VECTOR = edited('sea_spikes_1.yaml', 'props', 0, 'pose', 'xyz', [HUGE, 0.0, 0.0])
HUGE_IN_WIRE = edited('roller_coaster_1.yaml', 'props', 4, 'points', 0, [0.0, -HUGE, 0.0])
MIXED_SUCCESS_KEYS = edited('sea_spikes_1.yaml', 'steps', 0, 'success', {None: 1, 'x': 2})
MIXED_PENALTY_KEYS = edited('sea_spikes_1.yaml', 'scoring', 'penalties', True, {})
MESH_NUL = edited('sea_spikes_1.yaml', 'props', 4, 'mesh', 'sea\0spike.obj')
MESH_TOO_LONG = edited('sea_spikes_1.yaml', 'props', 4, 'mesh', 'n' * 300 + '.obj')


@pytest.fixture(scope='module')
def scenario_file(tmp_path_factory):
    """Where each example writes its scenario: a folder with the shipped meshes beside
    it, so that mesh props still resolve."""
    folder = tmp_path_factory.mktemp('scenarios')
    (folder / MESH_DIRECTORY).symlink_to(SCENARIOS / MESH_DIRECTORY)
    return folder / 'fuzzed.yaml'


def check(path: Path, data: bytes | str):
    if isinstance(data, str):
        data = data.encode('utf-8')
    path.write_bytes(data)
    return parsed_or_refused(lambda: load_scenario(path), path)


def test_every_shipped_scenario_loads(scenario_file):
    for name in NAMES:
        assert check(scenario_file, TEXTS[name]) is not None, name


@fuzz(100)
@given(st.sampled_from(NAMES).flatmap(lambda n: damaged_bytes(TEXTS[n].encode())))
@example(data=b'name: \xff\xfe broken\n')        # not UTF-8: UnicodeDecodeError
def test_damaged_bytes(scenario_file, data):
    check(scenario_file, data)


@fuzz(150)
@given(st.sampled_from(NAMES).flatmap(lambda n: damaged_yaml_text(TEXTS[n])))
@example(text=TEXTS['clutch_1.yaml'].replace('time_limit_s: ', 'time_limit_s: 2001-13-45 #'))
@example(text=TEXTS['clutch_1.yaml'].replace('time_limit_s: ', f"time_limit_s: {'9' * 5000} #"))
@example(text='props: ' + '[' * 5000)           # RecursionError in PyYAML's composer
def test_damaged_lines_and_scalars(scenario_file, text):
    check(scenario_file, text)


@fuzz(150)
@given(st.sampled_from(NAMES).flatmap(lambda n: damaged_tree(TREES[n])))
@example(tree=HUGE_NUMBER)
@example(tree=HUGE_IN_VECTOR)
@example(tree=HUGE_IN_WIRE)
@example(tree=MIXED_SUCCESS_KEYS)
@example(tree=MIXED_PENALTY_KEYS)
@example(tree=MESH_NUL)
@example(tree=MESH_TOO_LONG)
def test_damaged_trees(scenario_file, tree):
    check(scenario_file, dump(tree))


@pytest.mark.parametrize('tree, field', [
    (HUGE_NUMBER, 'time_limit_s'), (HUGE_IN_VECTOR, 'props[0].pose.xyz'),
    (HUGE_IN_WIRE, 'props[4].points[0]'), (MIXED_SUCCESS_KEYS, 'steps[0].success'),
    (MIXED_PENALTY_KEYS, 'scoring.penalties.True'), (MESH_NUL, 'props[4].mesh'),
    (MESH_TOO_LONG, 'props[4].mesh')])
def test_found_inputs_are_refused_naming_the_field(scenario_file, tree, field):
    scenario_file.write_text(dump(tree), encoding='utf-8')
    with pytest.raises(ConfigError) as refused:
        load_scenario(scenario_file)
    assert str(refused.value).startswith(f"{scenario_file}: field '{field}'")


@fuzz(40)
@given(st.dictionaries(st.sampled_from(sorted(KEYS)), yaml_values(KEYS), max_size=8))
def test_generated_top_level_mappings(scenario_file, tree):
    check(scenario_file, dump(tree))

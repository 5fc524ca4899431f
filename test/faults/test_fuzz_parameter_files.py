"""Fuzzing the readers of ROS parameter files (config/*.yaml): node_parameters and
ParameterFiles, the feet trackers settings and the cart as the console reads it. A
damaged file gives values or a ConfigError naming the file (and the field), nothing
else, in bounded time."""
import copy
from pathlib import Path

import pytest
from fault_inputs import damaged_bytes, damaged_tree, damaged_yaml_text, dump, fuzz, \
    parsed_or_refused, tree_keys, yaml_values
from hypothesis import example, given
from hypothesis import strategies as st

from isle_academy_ros.config import ConfigError, ParameterFiles, load_yaml, node_parameters
from isle_academy_ros.errors import IsleError
from isle_academy_ros.pedals.trackers import load_feet_trackers_config
from isle_academy_ros.robot.cart import CART_PARAMETER_DEFAULTS, cart_from_parameters

CONFIG = Path(__file__).resolve().parents[2] / 'config'
#: Every ROS parameter file (pedals.yaml is a layout, see test_fuzz_pedal_layout).
NAMES = sorted(p.name for p in CONFIG.glob('*.yaml') if p.name != 'pedals.yaml')
TEXTS = {name: (CONFIG / name).read_text(encoding='utf-8') for name in NAMES}
TREES = {name: load_yaml(CONFIG / name) for name in NAMES}
KEYS = set().union(*(tree_keys(t) for t in TREES.values()))
TRACKER_FILES = ('feet_trackers.yaml', 'console.yaml')


def nodes_of(tree) -> list[str]:
    """The node sections a file names (``/**`` stands for every node)."""
    names = [k for k in tree if isinstance(k, str) and k != '/**'] if isinstance(tree, dict) \
        else []
    return names or ['any_node']


@pytest.fixture(scope='module')
def params_file(tmp_path_factory):
    return tmp_path_factory.mktemp('params') / 'fuzzed.yaml'


def write(path: Path, data: bytes | str) -> Path:
    path.write_bytes(data.encode('utf-8') if isinstance(data, str) else data)
    return path


def read_all(path: Path, node: str):
    """Everything a node reads from one parameter file; each must stand the damage."""
    parsed_or_refused(lambda: node_parameters([path], node), path)
    parsed_or_refused(lambda: ParameterFiles([path], node, {'x': 1})('x'), path)
    parsed_or_refused(lambda: load_feet_trackers_config(path), path)
    parsed_or_refused(lambda: load_feet_trackers_config(path, node), path)
    parsed_or_refused(lambda: cart_as_the_console_reads_it(path), path)


def cart_as_the_console_reads_it(path: Path):
    """As console/setup_data.py reads config/cart.yaml (the file named as ``source``)."""
    values = node_parameters([path], 'bridge')
    return cart_from_parameters(lambda name: values.get(name, CART_PARAMETER_DEFAULTS[name]),
                                source=str(path))


def test_every_shipped_parameter_file_reads(params_file):
    for name in NAMES:
        for node in nodes_of(TREES[name]):
            assert node_parameters([CONFIG / name], node), (name, node)
    for name in TRACKER_FILES:
        load_feet_trackers_config(CONFIG / name)
    cart_as_the_console_reads_it(CONFIG / 'cart.yaml')


@fuzz(80)
@given(st.sampled_from(NAMES).flatmap(lambda n: st.tuples(
    st.just(n), damaged_bytes(TEXTS[n].encode()))))
def test_damaged_bytes(params_file, case):
    name, data = case
    read_all(write(params_file, data), nodes_of(TREES[name])[0])


@fuzz(120)
@given(st.sampled_from(NAMES).flatmap(lambda n: st.tuples(st.just(n),
                                                          damaged_yaml_text(TEXTS[n]))))
def test_damaged_lines_and_scalars(params_file, case):
    name, text = case
    read_all(write(params_file, text), nodes_of(TREES[name])[0])


CART = TREES['cart.yaml']
CART_PSM1 = ('/**', 'ros__parameters', 'cart', 'PSM1')


def cart_with(key, value):
    tree = copy.deepcopy(CART)
    node = tree
    for step in CART_PSM1:
        node = node[step]
    node[key] = value
    return tree


# Inputs the fuzzer found tracebacks for in the cart reader (TypeError, ValueError,
# OverflowError from tuple()/float()/mount_matrix), now ConfigErrors naming the field.
CART_SCALAR_PORT = cart_with('port_m', 0.2)
CART_SHORT_AIM = cart_with('aim_m', [0.0, 0.0])
CART_TEXT_ROLL = cart_with('roll_rad', 'level')
CART_HUGE_ROLL = cart_with('roll_rad', 10 ** 400)
CART_AIM_ON_PORT = cart_with('aim_m', [-0.03, -0.08, 0.20])
# A parameter group that contains itself (a YAML alias): endless recursion in _flatten.
SELF_CONTAINING = '/**:\n  ros__parameters: &p\n    rate_hz: 1.0\n    again: *p\n'


@fuzz(150)
@given(st.sampled_from(NAMES).flatmap(lambda n: st.tuples(st.just(n),
                                                          damaged_tree(TREES[n]))))
@example(case=('cart.yaml', CART_SCALAR_PORT))
@example(case=('cart.yaml', CART_SHORT_AIM))
@example(case=('cart.yaml', CART_TEXT_ROLL))
@example(case=('cart.yaml', CART_HUGE_ROLL))
@example(case=('cart.yaml', CART_AIM_ON_PORT))
def test_damaged_trees(params_file, case):
    name, tree = case
    read_all(write(params_file, dump(tree)), nodes_of(TREES[name])[0])


@fuzz(40)
@given(st.dictionaries(st.sampled_from(['/**', 'bridge', 'feet_trackers', 'trainee']),
                       st.dictionaries(st.sampled_from(['ros__parameters', 'x']),
                                       yaml_values(KEYS), max_size=2), max_size=3))
def test_generated_parameter_files(params_file, tree):
    read_all(write(params_file, dump(tree)), 'feet_trackers')


@pytest.mark.parametrize('tree, field', [
    (CART_SCALAR_PORT, 'cart.PSM1.port_m'), (CART_SHORT_AIM, 'cart.PSM1.aim_m'),
    (CART_TEXT_ROLL, 'cart.PSM1.roll_rad'), (CART_HUGE_ROLL, 'cart.PSM1.roll_rad'),
    (CART_AIM_ON_PORT, 'cart.PSM1.aim_m')])
def test_found_cart_inputs_are_refused_naming_the_field(params_file, tree, field):
    write(params_file, dump(tree))
    with pytest.raises(ConfigError) as refused:
        cart_as_the_console_reads_it(params_file)
    assert str(refused.value).startswith(f"{params_file}: field '{field}': ")


def test_a_parameter_group_that_contains_itself_is_refused(params_file):
    write(params_file, SELF_CONTAINING)
    with pytest.raises(ConfigError) as refused:
        node_parameters([params_file], 'any_node')
    assert str(refused.value).startswith(f"{params_file}: field '/**.ros__parameters.again'")


def test_the_console_setup_refuses_a_damaged_cart_with_a_config_error(tmp_path):
    """console_setup (console/setup_data.py) reads the cart without naming the file as
    ``source``: its refusal is still the package's own error, not a traceback."""
    from isle_academy_ros.console.setup_data import console_setup
    cart = write(tmp_path / 'cart.yaml', dump(CART_SCALAR_PORT))
    with pytest.raises(IsleError, match="field 'cart.PSM1.port_m'"):
        console_setup(cart, CONFIG / 'pedals.yaml')

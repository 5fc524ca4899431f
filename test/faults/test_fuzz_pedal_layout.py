"""Fuzzing the pedal layout reader (config/pedals.yaml): a damaged layout loads or is
refused with a ConfigError naming the file and the field, nothing else, in bounded time."""
from pathlib import Path

import pytest
from fault_inputs import damaged_bytes, damaged_tree, damaged_yaml_text, dump, fuzz, \
    parsed_or_refused, tree_keys, yaml_values
from hypothesis import given
from hypothesis import strategies as st

from isle_academy_ros.config import load_yaml
from isle_academy_ros.pedals.layout import load_pedal_layout, parse_pedal_layout

LAYOUT = Path(__file__).resolve().parents[2] / 'config' / 'pedals.yaml'
TEXT = LAYOUT.read_text(encoding='utf-8')
TREE = load_yaml(LAYOUT)
KEYS = tree_keys(TREE)


@pytest.fixture(scope='module')
def layout_file(tmp_path_factory):
    return tmp_path_factory.mktemp('pedals') / 'fuzzed.yaml'


def check(path: Path, data: bytes | str):
    path.write_bytes(data.encode('utf-8') if isinstance(data, str) else data)
    return parsed_or_refused(lambda: load_pedal_layout(path), path)


def test_the_shipped_layout_loads(layout_file):
    assert len(check(layout_file, TEXT).pedals) == 9


@fuzz(80)
@given(damaged_bytes(TEXT.encode()))
def test_damaged_bytes(layout_file, data):
    check(layout_file, data)


@fuzz(100)
@given(damaged_yaml_text(TEXT))
def test_damaged_lines_and_scalars(layout_file, text):
    check(layout_file, text)


@fuzz(120)
@given(damaged_tree(TREE))
def test_damaged_trees(layout_file, tree):
    check(layout_file, dump(tree))


@fuzz(60)
@given(st.one_of(yaml_values(KEYS), damaged_tree(TREE)))
def test_parsed_data_straight_from_memory(tree):
    """parse_pedal_layout on values no YAML file gives (tuples, non-string keys...)."""
    parsed_or_refused(lambda: parse_pedal_layout(tree, source='<fuzz>'), '<fuzz>',
                      places=("field '",))

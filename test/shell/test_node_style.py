"""One node style: every node executable lists its parameters in one ``PARAMETERS`` table
(read through ``shell.parameters``), exports ``__all__`` and documents each parameter."""
from importlib.metadata import entry_points

import pytest
from ros_harness import REPO

from isle_academy_ros.bringup.graph import GRAPH
from isle_academy_ros.shell.parameters import Parameter

DOC = (REPO / 'docs' / 'interfaces.md').read_text()
NODES = [node.executable for node in GRAPH] + ['replay']


def node_module(executable):
    (point,) = [p for p in entry_points(group='console_scripts')
                if p.name == executable and p.value.startswith('isle_academy_ros.')]
    return __import__(point.module, fromlist=['main'])


@pytest.mark.parametrize('executable', NODES)
def test_a_node_lists_its_parameters_once_in_a_documented_table(executable):
    module = node_module(executable)
    assert {'PARAMETERS', 'main'} <= set(module.__all__)
    table = module.PARAMETERS
    assert table and all(isinstance(p, Parameter) for p in table)
    names = [p.name for p in table]
    assert len(names) == len(set(names)), 'a parameter is declared twice'
    assert [n for n in names if f'`{n}`' not in DOC] == []

"""The architecture as the imports show it: which layers may import which.

Read from the source (no module is imported), so a newcomer's shortcut that puts a core
above the controller, or the study under the bringup, fails here with the offending line.
"""
import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / 'isle_academy_ros'


def imports_of(path: Path) -> list[tuple[int, str]]:
    """(line, module) for every import in ``path``, relative imports resolved."""
    tree = ast.parse(path.read_text(encoding='utf-8'), str(path))
    module = '.'.join(path.relative_to(PACKAGE.parent).with_suffix('').parts)
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ''
            if node.level:
                parent = module.split('.')[:-node.level]
                base = '.'.join(parent + ([base] if base else []))
            found.append((node.lineno, base))
            found += [(node.lineno, f'{base}.{alias.name}') for alias in node.names]
    return found


def modules(under: str = '') -> list[Path]:
    return sorted((PACKAGE / under).rglob('*.py'))


def offending(paths, forbidden) -> list[str]:
    return [f'{p.relative_to(PACKAGE.parent)}:{line} imports {name}'
            for p in paths for line, name in imports_of(p) if forbidden(name)]


def is_within(name: str, package: str) -> bool:
    return name == package or name.startswith(package + '.')


def test_only_the_control_node_bringup_and_the_bench_import_control():
    allowed = {PACKAGE / 'control'} | {PACKAGE / 'bringup'}
    paths = [p for p in modules() if not any(a in p.parents for a in allowed)]
    bad = offending(paths, lambda n: is_within(n, 'isle_academy_ros.control'))
    assert not bad, '\n'.join(bad)


@pytest.mark.parametrize('layer', ['analytics', 'scenarios', 'study', 'robot', 'input',
                                   'pedals', 'simulation', 'recording', 'reports', 'shell',
                                   'geometry', 'control'])
def test_no_layer_below_bringup_imports_it(layer):
    bad = offending(modules(layer), lambda n: is_within(n, 'isle_academy_ros.bringup'))
    assert not bad, '\n'.join(bad)


ROS_MESSAGE_MODULES = ('rclpy', 'std_msgs', 'geometry_msgs', 'sensor_msgs', 'builtin_interfaces',
                       'diagnostic_msgs', 'visualization_msgs', 'rosgraph_msgs', 'std_srvs',
                       'rcl_interfaces', 'isle_academy_ros.shell.messages',
                       'isle_academy_ros.shell.graph_node', 'isle_academy_ros.shell.qos',
                       'isle_academy_ros.shell.polled', 'isle_academy_ros.shell.background')


def is_ros(name: str) -> bool:
    return any(is_within(name, m) for m in ROS_MESSAGE_MODULES)


CORES = [p for p in modules('analytics') + modules('scenarios') + modules('robot')
         + modules('study') if not p.name.endswith('_node.py')
         and p.name not in ('rescore.py',)]


@pytest.mark.parametrize('path', CORES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_the_scoring_scenario_and_robot_cores_import_no_ros_module(path):
    bad = offending([path], is_ros)
    assert not bad, '\n'.join(bad)


def test_every_node_file_is_the_only_rclpy_user_of_its_subsystem():
    """Within a subsystem only its ``*_node.py`` (and the shell, the recorder's bridge and
    decoding, the bringup, the bridge's tablet desk) touch rclpy or messages."""
    shells = {'shell', 'bringup'}
    allowed_files = {'rclpy_bridge.py', 'decoding.py', 'minimap_messages.py', 'markers.py',
                     'cli.py', 'tablet_desk.py'}
    bad = []
    for p in modules():
        sub = p.relative_to(PACKAGE).parts
        if len(sub) < 2 or sub[0] in shells or p.name.endswith('_node.py') \
                or p.name in allowed_files:
            continue
        bad += offending([p], is_ros)
    assert not bad, '\n'.join(bad)

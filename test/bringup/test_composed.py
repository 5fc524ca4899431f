"""bringup --compose and the ``composed`` executable: which nodes share a process, each
node's own ROS arguments, and the refusals."""
import re
import subprocess
import sys

import pytest

from isle_academy_ros.bringup.cli import Bringup, parse_args
from isle_academy_ros.bringup.composed import parse_composition
from isle_academy_ros.bringup.graph import COMPOSED, GRAPH
from isle_academy_ros.executables import EXECUTABLES, NODE_CLASSES
from ros_harness import REPO, ros_environment


def test_every_node_of_the_graph_has_its_class_and_every_group_is_of_graph_nodes():
    import importlib
    names = {node.executable for node in GRAPH} | {'bridge'}
    assert set(NODE_CLASSES) == names
    for name, cls in NODE_CLASSES.items():
        module = importlib.import_module(f'isle_academy_ros.{EXECUTABLES[name]}')
        assert hasattr(module, cls), cls
    members = [m for group in COMPOSED.values() for m in group]
    assert len(members) == len(set(members)) and set(members) <= names
    assert not set(COMPOSED) & names, 'a group named like a node'


def test_each_node_takes_only_the_ros_arguments_after_its_own_name():
    group, nodes = parse_composition([
        'inputs', '--node', 'pedal_detector', '--ros-args', '--params-file', 'a.yaml',
        '--node', 'master_input', '--ros-args', '-p', 'x:=1'])
    assert group == 'inputs'
    assert nodes == [('pedal_detector', ['--ros-args', '--params-file', 'a.yaml']),
                     ('master_input', ['--ros-args', '-p', 'x:=1'])]


@pytest.mark.parametrize('argv, reason', [
    ([], 'the first argument names the group'),
    (['--node', 'trainee'], 'the first argument names the group'),
    (['g'], 'no --node NAME given'),
    (['g', '--ros-args'], "expected --node NAME, got '--ros-args'"),
    (['g', '--node'], "expected --node NAME, got '--node'"),
    (['g', '--node', 'nobody'], "unknown node 'nobody'"),
    (['g', '--node', 'trainee', '--node', 'trainee'], "node 'trainee' named twice"),
])
def test_a_bad_composition_is_refused_with_its_reason(argv, reason):
    with pytest.raises(ValueError, match=re.escape(reason)):
        parse_composition(argv)


def test_the_executable_refuses_a_bad_composition_with_exit_2():
    done = subprocess.run([str(REPO / '.venv' / 'bin' / 'composed'), 'g', '--node', 'nobody'],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and "error: composed: unknown node 'nobody'" in done.stderr


def test_without_compose_every_node_is_a_process_of_its_own():
    plan = Bringup(parse_args([])).plan()
    assert list(plan) == [node.executable for node in GRAPH]
    assert all(members == (name,) for name, members in plan.items())


def test_compose_starts_each_group_where_its_first_node_starts(tmp_path):
    bringup = Bringup(parse_args(['--compose', '--bag-root', str(tmp_path)]))
    plan = bringup.plan()
    assert plan == {'recorder': ('recorder',), 'arm_sim': ('arm_sim',),
                    'session': ('scenario_manager', 'analytics', 'trainee'),
                    'ik_controller': ('ik_controller',),
                    'inputs': ('pedal_detector', 'feet_trackers', 'master_input')}
    bringup.members = plan
    argv = bringup.process_argv('session')
    assert argv[0].endswith('/composed') and argv[1] == 'session'
    [manager, analytics, trainee] = [i for i, a in enumerate(argv) if a == '--node']
    assert argv[manager + 1:manager + 3] == ['scenario_manager', '--ros-args']
    assert 'autostart:=false' in argv[manager:analytics]
    assert f'summary_path:={tmp_path}/' in ' '.join(argv[analytics:trainee])
    assert argv[trainee + 1] == 'trainee'
    assert bringup.nodes_of([type('P', (), {'name': 'session'})()]) == {
        'scenario_manager', 'analytics', 'trainee'}


def test_a_group_left_with_one_node_is_that_node_alone():
    plan = Bringup(parse_args(['--compose', '--without', 'master_input,feet_trackers'])).plan()
    assert plan['pedal_detector'] == ('pedal_detector',) and 'inputs' not in plan


@pytest.mark.graph
def test_two_composed_nodes_take_their_own_parameters(ros_domain):
    """One process, two nodes: each reads its own file and overrides, not the other's."""
    code = f'''
import sys
sys.argv = ['composed']
from isle_academy_ros.bringup.composed import _make
import rclpy
rclpy.init(args=['composed'])
a = _make('pedal_detector', ['--ros-args', '-p', 'debounce_s:=0.05'])
b = _make('feet_trackers', ['--ros-args', '--params-file', '{REPO}/config/feet_trackers.yaml',
                            '--params-file', '{REPO}/config/console.yaml'])
print(a.get_name(), b.get_name(), a.get_parameter('debounce_s').value,
      b.has_parameter('debounce_s'))
'''
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=120, cwd=REPO, env=ros_environment(ros_domain))
    assert done.returncode == 0, done.stderr
    assert done.stdout.split()[-4:] == ['pedal_detector', 'feet_trackers', '0.05', 'False']

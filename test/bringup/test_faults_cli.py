"""The faults command's actions: what it accepts, and what it refuses before touching a
process (exit 2, one line)."""
import subprocess

import pytest

from isle_academy_ros.bringup.faults_cli import Action, parse_action
from ros_harness import REPO, ros_environment


def test_the_three_actions_parse():
    assert parse_action('kill:recorder') == Action('kill', 'recorder')
    assert parse_action('stall:ik_controller:2') == Action('stall', 'ik_controller', 2.0)
    assert parse_action('drop:pedal_detector:0.5') == Action('drop', 'pedal_detector', 0.5)


@pytest.mark.parametrize('text, why', [
    ('kill', 'an action is'), ('explode:recorder', 'an action is'),
    ('kill:recorder:3', 'an action is'), ('stall:ik_controller', 'an action is'),
    ('kill:no_such_node', "no node 'no_such_node'"), ('stall:arm_sim:nan', 'S must be'),
    ('stall:arm_sim:0', 'S must be'), ('stall:arm_sim:600', 'S must be'),
    ('drop:analytics:1', 'drop is for'),
])
def test_bad_actions_are_refused_with_the_reason(text, why):
    with pytest.raises(ValueError, match=why):
        parse_action(text)


def test_the_command_refuses_a_node_that_is_not_running_on_the_domain(tmp_path):
    done = subprocess.run([str(REPO / '.venv' / 'bin' / 'faults'), '--domain-id', '101',
                           'kill:recorder'], env=ros_environment(101), capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 2
    assert done.stderr.strip() == 'faults: error: recorder not running on domain 101'

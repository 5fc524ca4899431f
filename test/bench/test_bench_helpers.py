"""The arithmetic of make bench's graph budget and make profile's summary (bench/)."""
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / 'bench'))

from graph_budget import cpu_shares  # noqa: E402
from profile_graph import folded, summarise  # noqa: E402

from isle_academy_ros.shell.processes import ProcessUsage  # noqa: E402


def test_cpu_shares_are_cores_over_the_window_and_leave_out_a_process_gone():
    first = {'arm_sim': ProcessUsage(10.0, 1), 'ik_controller': ProcessUsage(2.0, 1),
             'trainee': ProcessUsage(1.0, 1)}
    last = {'arm_sim': ProcessUsage(16.0, 1), 'ik_controller': ProcessUsage(3.0, 1),
            'trainee': None}
    assert cpu_shares(first, last, 20.0) == {'arm_sim': pytest.approx(0.3),
                                             'ik_controller': pytest.approx(0.05)}


def test_a_profile_is_read_as_stacks_and_summed_by_self_and_own_inclusive_frames():
    text = ('main (node.py:1);_loop (isle_academy_ros/simulation/arm_sim_node.py:120);'
            'step (pybullet) 300\n'
            'main (node.py:1);_loop (isle_academy_ros/simulation/arm_sim_node.py:120);'
            'publish_state (isle_academy_ros/simulation/arm_sim_node.py:300);publish (rclpy) 100\n'
            'a line that is not a stack\n')
    stacks = folded(text)
    assert [n for _, n in stacks] == [300, 100]
    cores, own, inclusive = summarise(stacks, samples_per_core=1000.0)
    assert cores == pytest.approx(0.4)
    assert own == [('step (pybullet)', 0.75), ('publish (rclpy)', 0.25)]
    assert inclusive[0] == ('_loop (isle_academy_ros/simulation/arm_sim_node.py:120)', 1.0)
    assert inclusive[1] == ('publish_state (isle_academy_ros/simulation/arm_sim_node.py:300)',
                            0.25)

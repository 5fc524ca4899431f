"""Every node executable refuses bad parameters the same way: exit code 2 and exactly one
line on stderr that names the parameter, no traceback, before it spins.

Each node is started as bringup starts it (its parameter files from ``graph.GRAPH``) with
one bad ``-p`` override: a rate that is zero or negative, a level outside 0..1 where the
node has one, a file that is not there where the node takes one, a value of the wrong
type. (Where the node's YAML file sets the parameter under ``/**``, as arm_sim.yaml and
cart.yaml do, rcl drops without a word a ``-p`` override of another type than the file's,
e.g. ``gui:=1`` over ``gui: false``: the node never sees it. The wrong-type cases
therefore use nodes whose files are node-named.)
"""
import subprocess
import time

import pytest
from ros_harness import BIN, CONFIG, ros_environment

from isle_academy_ros.bringup.graph import GRAPH

pytestmark = pytest.mark.graph

#: A node that fails must do so at once; this only guards against one that spins.
TIMEOUT_S = 30.0

EXECUTABLES = {node.executable: node.param_files for node in GRAPH} | {'replay': ('replay.yaml',)}

#: (executable, override, parameter named in the error); ``{tmp}`` is the test's tmp_path.
CASES = [
    # recorder: periods; it takes no input file.
    ('recorder', 'discovery_period_s:=0.0', 'discovery_period_s'),
    ('recorder', 'drain_period_s:=-0.02', 'drain_period_s'),
    ('recorder', 'subscription_depth:=1.5', 'subscription_depth'),
    # arm_sim: rates (the URDFs are not parameters); real_time_factor may be 0, not < 0.
    ('arm_sim', 'physics_rate_hz:=-1000.0', 'physics_rate_hz'),
    ('arm_sim', 'publish_rate_hz:=0.0', 'publish_rate_hz'),
    ('arm_sim', 'real_time_factor:=-1.0', 'real_time_factor'),
    ('arm_sim', 'endoscope.fov_y_deg:=180.0', 'endoscope.fov_y_deg'),
    # scenario_manager: rates, the scenario file and its folder.
    ('scenario_manager', 'status_rate_hz:=0.0', 'status_rate_hz'),
    ('scenario_manager', 'camera_check_rate_hz:=-20.0', 'camera_check_rate_hz'),
    ('scenario_manager', 'scenario:=no_such_scenario', 'scenario'),
    ('scenario_manager', 'scenario_dir:={tmp}/no_such_folder', 'scenario_dir'),
    # analytics: rates (the `live_rate_hz:=0` that divided by zero) and the grace period.
    ('analytics', 'live_rate_hz:=0.0', 'live_rate_hz'),
    ('analytics', 'breakdown_rate_hz:=-2.0', 'breakdown_rate_hz'),
    ('analytics', 'final_grace_s:=-0.5', 'final_grace_s'),
    ('analytics', 'live_rate_hz:=fast', 'live_rate_hz'),
    # ik_controller: rates, the motion scale (a level in (0, 1]), an enumeration.
    ('ik_controller', 'rate_hz:=-1000.0', 'rate_hz'),
    ('ik_controller', 'hold_publish_rate_hz:=0.0', 'hold_publish_rate_hz'),
    ('ik_controller', 'scale:=1.5', 'scale'),
    ('ik_controller', 'scope_angle_deg:=45', 'scope_angle_deg'),
    ('ik_controller', 'realtime_priority:=100', 'realtime_priority'),
    # pedal_detector: rates and the layout file.
    ('pedal_detector', 'rate_hz:=-10.0', 'rate_hz'),
    ('pedal_detector', 'minimap.rate_hz:=-1.0', 'minimap.rate_hz'),
    ('pedal_detector', 'layout_file:={tmp}/no_such_pedals.yaml', 'layout_file'),
    # feet_trackers: rates and timeouts.
    ('feet_trackers', 'check_rate_hz:=0.0', 'check_rate_hz'),
    ('feet_trackers', 'timeout_s:=-0.25', 'timeout_s'),
    # master_input: no rate, no level, no file (it maps every message as it comes).
    ('master_input', 'gripper_open_rad:=-1.0472', 'gripper_open_rad'),
    ('master_input', 'viewer_position_m:=[0.0, 1.2]', 'viewer_position_m'),
    # trainee: its rate, its skill level (the `skill.level:=2` of the traceback), the
    # layout file, the wrong type.
    ('trainee', 'rate_hz:=-90.0', 'rate_hz'),
    ('trainee', 'rate_hz:=0.0', 'rate_hz'),
    ('trainee', 'skill.level:=2.0', 'skill.level'),
    ('trainee', 'skill.level:=-0.5', 'skill.level'),
    ('trainee', 'layout_file:={tmp}/no_such_pedals.yaml', 'layout_file'),
    ('trainee', 'rate_hz:=fast', 'rate_hz'),
    # replay: rates, offsets and the bag (a folder that exists, so that the rate is what
    # is wrong), and a bag that is not there.
    ('replay', 'rate:=0.0', 'rate'),
    ('replay', 'clock_rate_hz:=-100.0', 'clock_rate_hz'),
    ('replay', 'start_offset_s:=-1.0', 'start_offset_s'),
    ('replay', 'bag:={tmp}/no_such_bag', 'bag'),
    # rclpy's own parameter, refused by rclpy itself while the node is made.
    ('analytics', 'use_sim_time:=fast', 'use_sim_time'),
]


def test_every_node_executable_has_bad_parameter_cases():
    assert {case[0] for case in CASES} == set(EXECUTABLES)


def start(executable, override, domain_id, tmp_path):
    files = EXECUTABLES[executable]
    ros_args = [arg for name in files for arg in ('--params-file', str(CONFIG / name))]
    ros_args += ['-p', override.format(tmp=tmp_path)]
    if executable == 'replay' and not override.startswith('bag:='):
        ros_args += ['-p', f'bag:={tmp_path}']
    if executable == 'recorder':
        ros_args += ['-p', f'bag_root:={tmp_path}/bags']
    started = time.monotonic()
    result = subprocess.run([str(BIN / executable), '--ros-args', *ros_args],
                            env=ros_environment(domain_id), cwd=tmp_path,
                            stdin=subprocess.DEVNULL, capture_output=True, text=True,
                            timeout=TIMEOUT_S)
    return result, time.monotonic() - started


@pytest.mark.parametrize('executable, override, parameter', CASES,
                         ids=[f'{c[0]}-{c[1].split(":=")[0]}={c[1].split(":=")[1]}'
                              for c in CASES])
def test_a_bad_parameter_stops_the_node_with_one_line_naming_it(executable, override,
                                                                parameter, ros_domain,
                                                                tmp_path):
    result, elapsed_s = start(executable, override, ros_domain, tmp_path)
    output = f'stdout:\n{result.stdout}\nstderr:\n{result.stderr}'
    assert result.returncode == 2, output
    assert 'Traceback' not in result.stderr + result.stdout, output
    lines = result.stderr.splitlines()
    assert len(lines) == 1, output
    assert lines[0].startswith('error: ') and f"'{parameter}'" in lines[0], output
    if executable != 'analytics' or parameter != 'use_sim_time':
        assert f"{executable}: parameter '{parameter}': " in lines[0], output
    assert not (tmp_path / 'bags').exists()          # the recorder failed before its bag
    assert elapsed_s < TIMEOUT_S


def test_good_values_of_the_same_parameters_start_the_node(launcher, observer):
    """The control: an int for a float rate and a zero grace period are good values."""
    analytics = launcher.start('analytics', params=['live_rate_hz:=20', 'final_grace_s:=0'])
    assert observer.wait_for(lambda: 'analytics' in observer.node_names(), 30.0), \
        analytics.log_tail()
    assert analytics.running()
    assert 'error' not in analytics.log_tail()

"""shell.parameters: declaring a node's parameters from their defaults and reading them
checked, and run_node's one-line exit 2 (no node processes: a fake node, or no node)."""
import math

import pytest

from isle_academy_ros.config import ConfigError, ParameterError
from isle_academy_ros.errors import IsleError
from isle_academy_ros.recording.errors import BagCorruptError, RecordingError
from isle_academy_ros.shell.node_main import run_node
from isle_academy_ros.shell.parameters import (Parameter, all_of, declare_parameters, each,
                                               existing_directory, existing_file, in_range,
                                               length, non_negative, one_of, optional,
                                               positive, read_parameter, required,
                                               unit_interval)


class FakeNode:
    """The part of rclpy's Node that declare_parameters uses; ``overrides`` play the
    values rcl would pass (``-p`` or a params file)."""

    class _Value:
        def __init__(self, value):
            self.value = value

    def __init__(self, name='fake', **overrides):
        self.name = name
        self.overrides = overrides
        self.declared = {}
        self.callbacks = []

    def get_name(self):
        return self.name

    def declare_parameter(self, name, default, descriptor):
        self.declared[name] = (default, descriptor)

    def get_parameter(self, name):
        default, _ = self.declared[name]
        return self._Value(self.overrides.get(name, default))

    def add_on_set_parameters_callback(self, callback):
        self.callbacks.append(callback)


class Update:
    def __init__(self, name, value):
        self.name, self.value = name, value


def read(parameter, value):
    return read_parameter('node', parameter, value)


def test_a_rate_of_zero_names_the_node_and_the_parameter():
    with pytest.raises(ParameterError) as caught:
        read(Parameter('physics_rate_hz', 1000.0, positive), 0)
    assert str(caught.value) == "node: parameter 'physics_rate_hz': must be > 0, got 0.0"
    assert (caught.value.node, caught.value.parameter) == ('node', 'physics_rate_hz')


def test_parameter_errors_are_config_errors_value_errors_and_package_errors():
    assert issubclass(ParameterError, ConfigError)
    assert issubclass(ConfigError, ValueError) and issubclass(ConfigError, IsleError)
    assert issubclass(RecordingError, IsleError) and issubclass(BagCorruptError, IsleError)
    assert not issubclass(RecordingError, ConfigError)


def test_a_float_parameter_takes_an_int_and_gives_a_float():
    value = read(Parameter('rate_hz', 90.0, positive), 90)
    assert value == 90.0 and isinstance(value, float)


@pytest.mark.parametrize('value, reason', [
    ('fast', "expected a number, got str 'fast'"),
    (True, 'expected a number, got bool True'),
    (math.nan, 'must be a finite number, got nan'),
    (math.inf, 'must be a finite number, got inf'),
    (-1.0, 'must be > 0, got -1.0'),
])
def test_a_rate_refuses_other_kinds_and_non_finite_values(value, reason):
    with pytest.raises(ParameterError, match=f"^node: parameter 'rate_hz': {reason}$"):
        read(Parameter('rate_hz', 90.0, positive), value)


@pytest.mark.parametrize('value', [-0.01, 1.01, 2])
def test_a_level_outside_zero_to_one_is_refused(value):
    with pytest.raises(ParameterError, match=r"parameter 'skill.level': must be in \[0, 1\]"):
        read(Parameter('skill.level', 1.0, unit_interval), value)


@pytest.mark.parametrize('value', [0, 0.5, 1])
def test_a_level_from_zero_to_one_is_kept(value):
    assert read(Parameter('skill.level', 1.0, unit_interval), value) == float(value)


def test_an_integer_parameter_takes_integral_floats_only():
    assert read(Parameter('depth', 100, positive), 4.0) == 4
    with pytest.raises(ParameterError, match="expected an integer, got float 1.5"):
        read(Parameter('depth', 100, positive), 1.5)
    with pytest.raises(ParameterError, match="expected an integer, got bool True"):
        read(Parameter('depth', 100), True)


def test_a_switch_takes_true_or_false_only():
    assert read(Parameter('gui', False), True) is True
    with pytest.raises(ParameterError, match="parameter 'gui': expected true or false, got int 1"):
        read(Parameter('gui', False), 1)


def test_a_string_parameter_refuses_a_number():
    with pytest.raises(ParameterError,
                       match="parameter 'instrument': expected a string, got int 5"):
        read(Parameter('instrument', 'PSM1'), 5)


def test_an_enumeration_lists_its_choices():
    check = one_of('PSM1', 'PSM2')
    assert read(Parameter('instrument', 'PSM1', check), 'PSM2') == 'PSM2'
    with pytest.raises(ParameterError, match="must be one of 'PSM1', 'PSM2', got 'PSM3'"):
        read(Parameter('instrument', 'PSM1', check), 'PSM3')


def test_ranges_say_which_ends_are_open():
    scale = Parameter('scale', 0.2, in_range(0.0, 1.0, low_open=True))
    assert read(scale, 1.0) == 1.0
    with pytest.raises(ParameterError, match=r"must be in \(0.0, 1.0\], got 0.0"):
        read(scale, 0.0)
    assert read(Parameter('grace_s', 0.5, non_negative), 0) == 0.0
    with pytest.raises(ParameterError, match='must be >= 0, got -0.5'):
        read(Parameter('grace_s', 0.5, non_negative), -0.5)


def test_files_and_directories_must_exist_unless_optional_and_empty(tmp_path):
    present = tmp_path / 'layout.yaml'
    present.write_text('frame: console\n')
    layout = Parameter('layout_file', '', optional(existing_file))
    assert read(layout, '') == ''
    assert read(layout, str(present)) == str(present)
    with pytest.raises(ParameterError, match=f"parameter 'layout_file': no such file: "
                                             f"{tmp_path}/missing.yaml$"):
        read(layout, str(tmp_path / 'missing.yaml'))
    with pytest.raises(ParameterError, match=f'not a file: {tmp_path}$'):
        read(layout, str(tmp_path))
    directory = Parameter('scenario_dir', '', optional(existing_directory))
    assert read(directory, str(tmp_path)) == str(tmp_path)
    with pytest.raises(ParameterError, match='no such directory: /nowhere'):
        read(directory, '/nowhere')
    with pytest.raises(ParameterError, match='required, got an empty string'):
        read(Parameter('bag', '', required), '  ')


def test_vectors_have_their_length_and_finite_numbers():
    home = Parameter('home_m', [0.35, -0.12, -0.25], length(3))
    assert read(home, [1, 2, 3]) == (1.0, 2.0, 3.0)
    with pytest.raises(ParameterError, match=r"expected 3 values, got \[1.0, 2.0\]"):
        read(home, [1.0, 2.0])
    with pytest.raises(ParameterError, match='expected a list of finite numbers'):
        read(home, [1.0, math.nan, 2.0])
    with pytest.raises(ParameterError, match="expected a list, got str 'up'"):
        read(home, 'up')
    speeds = Parameter('max_joint_velocity', [1.5] * 6, all_of(length(6), each(positive)))
    with pytest.raises(ParameterError, match=r'must be > 0, got -1.0 \(in \['):
        read(speeds, [1.0, -1.0, 1.0, 1.0, 1.0, 1.0])


def test_an_empty_string_list_comes_back_empty_and_refuses_numbers():
    topics = Parameter('include_topics', [])
    assert read(topics, None) == ()          # rclpy reads [] as an unset value
    assert read(topics, ['/a', '/b']) == ('/a', '/b')
    with pytest.raises(ParameterError, match=r'expected a list of strings, got \[1, 2\]'):
        read(topics, [1, 2])


def test_declare_parameters_declares_all_dynamically_typed_then_reads_them_checked():
    node = FakeNode('arm_sim', physics_rate_hz=500)
    table = (Parameter('physics_rate_hz', 1000.0, positive),
             Parameter('layout_file', '', read_only=True),
             Parameter('pace_topics', []))
    values = declare_parameters(node, table)
    assert values == {'physics_rate_hz': 500.0, 'layout_file': '', 'pace_topics': ()}
    assert node.declared['pace_topics'][0] is None     # rclpy infers no type from []
    descriptors = {name: d for name, (_, d) in node.declared.items()}
    assert all(d.dynamic_typing for d in descriptors.values())
    assert descriptors['layout_file'].read_only and not descriptors['physics_rate_hz'].read_only


def test_the_first_bad_parameter_stops_declare_parameters():
    node = FakeNode('arm_sim', physics_rate_hz=0.0)
    with pytest.raises(ParameterError, match="^arm_sim: parameter 'physics_rate_hz': must be > 0"):
        declare_parameters(node, (Parameter('physics_rate_hz', 1000.0, positive),))
    assert node.callbacks == []


def test_run_time_updates_go_through_the_same_checks():
    node = FakeNode('pedal_detector')
    declare_parameters(node, (Parameter('debounce_s', 0.03, non_negative),))
    (callback,) = node.callbacks
    refused = callback([Update('debounce_s', -1.0)])
    assert not refused.successful
    assert refused.reason == "pedal_detector: parameter 'debounce_s': must be >= 0, got -1.0"
    assert callback([Update('debounce_s', 0.05), Update('use_sim_time', True)]).successful


def _raise(error):
    def make_node():
        raise error
    return make_node


def test_run_node_prints_one_line_and_exits_2_for_a_parameter_error(capsys):
    error = ParameterError('analytics', 'live_rate_hz', 'must be > 0, got 0.0')
    assert run_node(_raise(error), ['analytics']) == 2
    err = capsys.readouterr().err
    assert err == "error: analytics: parameter 'live_rate_hz': must be > 0, got 0.0\n"


def test_run_node_turns_rclpy_parameter_refusals_into_one_line(capsys):
    from rclpy.exceptions import InvalidParameterValueException
    error = InvalidParameterValueException('rate_hz', 'fast', 'not a number')
    assert run_node(_raise(error), ['trainee']) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and err.startswith('error: parameter refused: ')
    assert 'rate_hz' in err and 'Traceback' not in err


def test_run_node_keeps_a_multi_line_message_on_one_line(capsys):
    assert run_node(_raise(ConfigError('first\nsecond')), ['node']) == 2
    assert capsys.readouterr().err == 'error: first / second\n'


def test_run_node_does_not_hide_a_programming_error():
    with pytest.raises(ZeroDivisionError):
        run_node(_raise(ZeroDivisionError('a bug')), ['node'])

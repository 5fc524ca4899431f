"""The calibration rule and how it writes a scenario file: the expert's medians times the
factors, rounded up; only those three values and the provenance line change."""
import difflib

import pytest

from isle_academy_ros.scenarios.definition import list_scenarios, scenario_path
from isle_academy_ros.study.calibration import PROVENANCE_PREFIX, CalibrationError, \
    CalibrationRule, Thresholds, expert_thresholds, with_thresholds
from ros_harness import CONFIG

DIRECTORY = CONFIG / 'scenarios'


def final(state, time_s, economy_m, workspace_m):
    return {'state': state,
            'metrics': [{'name': 'time', 'value': time_s},
                        {'name': 'economy_of_motion', 'value': economy_m}],
            'penalties': [{'name': 'master_workspace_range', 'value': workspace_m},
                          {'name': 'drops', 'value': 0}]}


def test_each_threshold_is_the_passed_experts_median_times_its_factor_rounded_up():
    finals = [final('passed', 20.0, 3.0, 0.40), final('passed', 24.2, 3.5, 0.41),
              final('passed', 30.0, 4.0, 0.50), final('failed', 240.0, 9.0, 0.9)]
    t = expert_thresholds(finals, CalibrationRule(factor=1.25, time_factor=1.5))
    assert (t.median_time_s, t.median_economy_m, t.median_workspace_m) == (24.2, 3.5, 0.41)
    assert t.time_s == 37.0            # 24.2 × 1.5 = 36.3, up to the second
    assert t.economy_m == 4.4          # 3.5 × 1.25 = 4.375, up to 0.1 m
    assert t.workspace_m == 0.52       # 0.41 × 1.25 = 0.5125, up to 0.01 m
    assert t.sessions == 3


def test_an_exercise_whose_expert_never_passed_cannot_be_calibrated():
    with pytest.raises(CalibrationError, match='no expert session passed'):
        expert_thresholds([final('failed', 240.0, 9.0, 0.9)])


THRESHOLDS = Thresholds(313.0, 9.9, 0.93, 208.6, 7.9, 0.74, 3)  # unlike any file's


@pytest.mark.parametrize('name', list_scenarios(DIRECTORY))
def test_writing_changes_the_three_thresholds_and_the_provenance_line_only(name):
    original = scenario_path(name, DIRECTORY).read_text()
    once = with_thresholds(original, THRESHOLDS, 'a test', name)
    changed = [line for line in difflib.ndiff(original.split('\n'), once.split('\n'))
               if line[:1] in '+-']
    added = [line[2:] for line in changed if line.startswith('+')]
    assert sum(1 for line in changed if line.startswith('-')) == \
        3 + (PROVENANCE_PREFIX in original)
    assert f'{PROVENANCE_PREFIX} a test' in added
    assert any('threshold_s: 313.0' in line for line in added)
    assert any('threshold: 9.9' in line for line in added)
    assert any('master_workspace_range' in line and 'threshold: 0.93' in line
               for line in added)
    again = with_thresholds(once, THRESHOLDS, 'a test', name)
    assert again == once, 'a second calibration replaces the provenance line'


def test_a_file_the_rule_cannot_write_is_refused_naming_the_field():
    text = scenario_path('clutch_1', DIRECTORY).read_text()
    broken = '\n'.join(line for line in text.split('\n')
                       if 'master_workspace_range' not in line)
    with pytest.raises(CalibrationError,
                       match=r'clutch_1: scoring\.penalties\.master_workspace_range'):
        with_thresholds(broken, THRESHOLDS, 'x', 'clutch_1')

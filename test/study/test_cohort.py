"""The cohort study's pure core: plan, table, CSV/Markdown text and plots."""
import csv
import doctest
import io

import numpy as np
import pytest
from matplotlib.image import imread

from isle_academy_ros.study import cohort
from isle_academy_ros.study.cohort import (NOVICE_LEVEL_RANGE, PLOT_SIZE_PX, CohortError,
                                             PlannedSession, cohort_csv, cohort_markdown,
                                             cohort_table, plan_sessions, scenario_plot_png,
                                             session_record, session_seed, skill_levels,
                                             taught, learnt_after, trainee_parameters)
from isle_academy_ros.input.learning import Learning

from corridors import final_json

PNG_SIGNATURE = b'\x89PNG\r\n\x1a\n'
SCENARIOS = ['wrist_articulation_1', 'needle_pass']
TITLES = {'wrist_articulation_1': 'Wrist Articulation 1', 'needle_pass': 'Needle Pass'}


def final(total, state='passed'):
    return {'state': state, 'total': total, 'title': 'T', 'metrics': [], 'penalties': []}


def study(levels, runs, totals, scenarios=SCENARIOS):
    """Records of a whole study; ``totals(trainee, run, scenario)`` gives each total."""
    plan = plan_sessions(levels, runs, scenarios, seed=3)
    return [session_record(s, name=f's{k}', final=final(totals(s.trainee, s.run, s.scenario)),
                           exit_code=0, wall_s=30.0) for k, s in enumerate(plan)]


def test_the_module_examples_run():
    assert doctest.testmod(cohort).failed == 0


def test_novice_levels_are_drawn_in_their_range_reproducibly():
    levels = skill_levels(20, 'novice', seed=4)
    assert all(NOVICE_LEVEL_RANGE[0] <= level <= NOVICE_LEVEL_RANGE[1] for level in levels)
    assert len(set(levels)) > 1
    assert skill_levels(20, 'novice', seed=4) == levels != skill_levels(20, 'novice', seed=5)


def test_experts_are_at_one_and_mixed_spreads_from_novice_to_expert():
    assert skill_levels(3, 'expert') == (1.0, 1.0, 1.0)
    assert skill_levels(4, 'mixed') == (0.1, 0.4, 0.7, 1.0)
    assert skill_levels(1, 'mixed') == (0.55,)


def test_an_unknown_preset_or_no_trainee_is_refused():
    with pytest.raises(CohortError, match="unknown skill preset 'guru'"):
        skill_levels(2, 'guru')
    with pytest.raises(CohortError, match='number of trainees must be in 1..999'):
        skill_levels(0, 'novice')


def test_the_plan_runs_every_trainee_through_every_scenario_run_by_run():
    plan = plan_sessions([0.2, 0.3], 2, SCENARIOS, seed=1)
    assert [(s.run, s.trainee, s.scenario) for s in plan] == [
        (1, 1, 'wrist_articulation_1'), (1, 1, 'needle_pass'),
        (1, 2, 'wrist_articulation_1'), (1, 2, 'needle_pass'),
        (2, 1, 'wrist_articulation_1'), (2, 1, 'needle_pass'),
        (2, 2, 'wrist_articulation_1'), (2, 2, 'needle_pass')]
    assert {s.level for s in plan if s.trainee == 2} == {0.3}


def test_every_trainee_and_run_gets_its_own_seed_derived_from_the_study_seed():
    plan = plan_sessions([0.2] * 5, 4, ['a'], seed=9)
    seeds = {(s.trainee, s.run): s.seed for s in plan}
    assert len(set(seeds.values())) == 20
    assert seeds[(2, 3)] == session_seed(9, 2, 3) == 9_002_003
    assert plan_sessions([0.2] * 5, 4, ['a'], seed=10)[0].seed != plan[0].seed


def test_a_plan_with_levels_out_of_range_or_a_scenario_twice_is_refused():
    with pytest.raises(CohortError, match=r'skill levels must be in 0..1, not \[1.5\]'):
        plan_sessions([0.2, 1.5], 1, ['a'])
    with pytest.raises(CohortError, match='scenarios named twice'):
        plan_sessions([0.2], 1, ['a', 'a'])
    with pytest.raises(CohortError, match='number of runs'):
        plan_sessions([0.2], 0, ['a'])


def test_trainee_parameters_write_the_level_as_a_float_and_the_run_and_seed_as_ints():
    session = PlannedSession(trainee=2, level=1, run=3, scenario='a', seed=2003,
                             learning=Learning.PRACTICE)
    assert trainee_parameters(session) == ['skill.level:=1.0', 'practice.run:=3',
                                           'skill.seed:=2003']


def test_only_the_practice_formula_reads_the_run_and_feedback_passes_each_trait_level():
    plain = PlannedSession(trainee=2, level=0.2, run=3, scenario='a', seed=2003)
    assert plain.learning == Learning.FEEDBACK and plain.practice_run == 1
    assert trainee_parameters(plain) == ['skill.level:=0.2', 'practice.run:=1',
                                         'skill.seed:=2003']
    learnt = {}
    taught_nothing = taught(plain, learnt)
    assert taught_nothing == plain
    slow = final_json(time_points=0.0)
    learnt_after(plain, slow, learnt)
    learnt_after(plain, None, learnt)              # a session without a final teaches nothing
    after = taught(plain, learnt)
    levels = dict(after.trait_levels)
    assert levels['tip_speed_m_s'] == pytest.approx(0.6) and levels['tremor_m'] == 0.2
    params = trainee_parameters(after)
    assert f"trait_level.tip_speed_m_s:={levels['tip_speed_m_s']!r}" in params
    assert sum(p.startswith('trait_level.') for p in params) == len(levels)
    assert session_record(after, name='s', final=None)['trait_levels'] == levels
    # the other ways of learning take nothing from feedback
    for learning in (Learning.PRACTICE, Learning.NONE):
        other = PlannedSession(2, 0.2, 3, 'a', 2003, learning)
        learnt_after(other, slow, learnt)
        assert taught(other, learnt) == other
    assert PlannedSession(2, 0.2, 3, 'a', 2003, Learning.NONE).practice_run == 1


def test_a_session_without_a_final_breakdown_keeps_its_outcome_and_scores_zero():
    session = PlannedSession(1, 0.2, 1, 'a', 1001)
    record = session_record(session, name='s', final=None, outcome='timeout', exit_code=3,
                            wall_s=12.3456)
    assert record['state'] == 'timeout' and record['total'] == 0.0 and record['final'] is None
    assert record['exit_code'] == 3 and record['wall_s'] == 12.346 and record['seed'] == 1001
    passed = session_record(session, name='s', final=final(87.5), exit_code=0)
    assert passed['state'] == 'passed' and passed['total'] == 87.5
    assert passed['final'] == final(87.5)


def test_the_table_has_a_row_per_trainee_and_run_and_averages_per_run_and_scenario():
    records = study([0.1, 0.3], 2, lambda t, r, s: 10.0 * t + 20.0 * r + (5 if s == 'needle_pass'
                                                                          else 0))
    table = cohort_table(records, SCENARIOS, [0.1, 0.3], 2)
    assert [(t, r) for t, _, r, _ in table.rows] == [(1, 1), (1, 2), (2, 1), (2, 2)]
    assert table.rows[1][3] == {'wrist_articulation_1': 50.0, 'needle_pass': 55.0}
    assert table.averages == {1: {'wrist_articulation_1': 35.0, 'needle_pass': 40.0},
                              2: {'wrist_articulation_1': 55.0, 'needle_pass': 60.0}}


def test_failed_sessions_count_as_zero_and_sessions_not_run_are_left_out():
    records = study([0.1, 0.3], 1, lambda t, r, s: 80.0, scenarios=['a'])
    records[1] = session_record(PlannedSession(2, 0.3, 1, 'a', 1), name='x', final=None,
                                outcome='error', exit_code=1)
    table = cohort_table(records, ['a'], [0.1, 0.3], 2)  # run 2 not run yet
    assert table.averages[1] == {'a': 40.0} and table.averages[2] == {'a': None}
    assert table.rows[1][3] == {'a': None} and table.states[2] == {'a': 'error'}


def test_the_csv_has_a_column_per_scenario_and_an_average_row_per_run():
    records = study([0.1, 0.25], 2, lambda t, r, s: 30.0 * r + t)
    rows = list(csv.reader(io.StringIO(cohort_csv(cohort_table(records, SCENARIOS,
                                                                [0.1, 0.25], 2)))))
    assert rows[0] == ['trainee', 'level', 'run', 'wrist_articulation_1', 'needle_pass']
    assert rows[1] == ['1', '0.100', '1', '31.00', '31.00']
    assert rows[4] == ['2', '0.250', '2', '62.00', '62.00']
    assert rows[5:] == [['average', '', '1', '31.50', '31.50'],
                        ['average', '', '2', '61.50', '61.50']]


def test_the_markdown_table_names_the_scenarios_and_flags_sessions_that_did_not_pass():
    records = study([0.2], 2, lambda t, r, s: 40.0 * r, scenarios=['wrist_articulation_1'])
    records[0] = session_record(PlannedSession(1, 0.2, 1, 'wrist_articulation_1', 1),
                                name='x', final=final(0.0, 'failed'), exit_code=0)
    text = cohort_markdown(cohort_table(records, ['wrist_articulation_1'], [0.2], 3), TITLES)
    assert text.startswith('# Cohort study\n') and '1 trainee × 3 runs' in text
    assert '| trainee | level | run | Wrist Articulation 1 |' in text
    assert '| 1 | 0.200 | 1 | 0.00 (failed) |' in text
    assert '| 1 | 0.200 | 2 | 80.00 |' in text and '| 1 | 0.200 | 3 | — |' in text
    assert '| **average** | | 2 | **80.00** |' in text


def decoded(png):
    assert png.startswith(PNG_SIGNATURE)
    return imread(io.BytesIO(png), format='png')


def test_the_plot_is_a_png_of_the_chosen_size():
    table = cohort_table(study([0.2, 0.3], 3, lambda t, r, s: 20.0 * r + t), SCENARIOS,
                         [0.2, 0.3], 3)
    image = decoded(scenario_plot_png(table, 'needle_pass', 'Needle Pass'))
    assert image.shape[:2] == (PLOT_SIZE_PX[1], PLOT_SIZE_PX[0])
    small = decoded(scenario_plot_png(table, 'needle_pass', 'Needle Pass', size_px=(400, 300)))
    assert small.shape[:2] == (300, 400)


def test_different_scores_draw_different_pixels():
    def png(totals):
        table = cohort_table(study([0.2, 0.3], 3, totals), SCENARIOS, [0.2, 0.3], 3)
        return decoded(scenario_plot_png(table, 'wrist_articulation_1', 'Wrist Articulation 1'))
    rising, flat = png(lambda t, r, s: 25.0 * r), png(lambda t, r, s: 50.0)
    assert np.abs(rising - flat).sum() > 100
    assert np.array_equal(rising, png(lambda t, r, s: 25.0 * r))   # and the same, the same


def test_a_plot_of_a_study_with_nothing_run_yet_is_still_drawn():
    table = cohort_table([], ['a'], [0.2], 2)
    assert decoded(scenario_plot_png(table, 'a', 'A')).shape[:2] == (500, 800)


def test_a_plot_of_a_scenario_outside_the_study_is_refused():
    with pytest.raises(CohortError, match="no scenario 'b' in the table"):
        scenario_plot_png(cohort_table([], ['a'], [0.2], 1), 'b', 'B')

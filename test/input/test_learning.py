"""Learning from feedback: what a run's final breakdown teaches the emulated trainee."""
import pytest

from isle_academy_ros.input.learning import CONTACT_LESSON, FULL_LESSON_POINTS, LESSONS, \
    learn, lessons, uniform_levels
from isle_academy_ros.input.skill import TRAITS, skill_for_level, skill_for_levels, \
    skill_from_parameters
from isle_academy_ros.interfaces import FinalBreakdown, decode

from corridors import final_json


def breakdown(state='passed', time_points=50.0, economy_points=50.0, **penalties):
    return decode(FinalBreakdown, final_json(state, time_points, economy_points, **penalties))


def test_every_trait_is_taught_by_some_line():
    taught = {trait for traits in LESSONS.values() for trait in traits} | set(CONTACT_LESSON)
    assert taught == set(TRAITS)


def test_a_flawless_run_teaches_nothing_and_changes_no_trait():
    assert lessons(breakdown()) == {}
    levels = uniform_levels(0.2)
    assert learn(levels, breakdown()) == levels


def test_points_lost_teach_their_traits_by_the_share_lost():
    taught = lessons(breakdown(time_points=25.0, economy_points=40.0, glass_contact=5.0,
                               misapplied_energy=FULL_LESSON_POINTS * 2))
    for trait in LESSONS['time']:
        assert taught[trait] == pytest.approx(0.5)
    assert taught['path_inefficiency'] == pytest.approx(0.2)
    assert lessons(breakdown(economy_points=40.0))['tremor_m'] == pytest.approx(0.2)
    # overshoot: economy (0.2) and the glass contact (5 of 10 points: 0.5), the larger
    assert taught['overshoot'] == pytest.approx(0.5) and taught['push_m'] == pytest.approx(0.5)
    assert taught['pedal_mistake_rate'] == 1.0       # a share is at most a full lesson
    assert 'hand_radius_m' not in taught


def test_each_taught_trait_closes_its_share_of_the_gap_to_expert_the_others_stay():
    before = uniform_levels(0.2)
    after = learn(before, breakdown(time_points=0.0), rate=0.5)
    for trait in TRAITS:
        expected = 0.2 + 0.5 * 0.8 if trait in LESSONS['time'] else 0.2
        assert after[trait] == pytest.approx(expected), trait
    # and again: the gap keeps closing, never past expert
    again = learn(after, breakdown(time_points=0.0), rate=0.5)
    assert after['tip_speed_m_s'] < again['tip_speed_m_s'] < 1.0


def test_a_penalty_metric_without_a_lesson_teaches_nothing_and_a_contact_penalty_does():
    out_of_view = breakdown(instruments_out_of_view=FULL_LESSON_POINTS)
    assert lessons(out_of_view) == {}      # a penalty metric LESSONS has nothing for
    contact = lessons(breakdown(tower_contact=FULL_LESSON_POINTS))
    assert contact == {trait: 1.0 for trait in CONTACT_LESSON}


def test_a_run_that_timed_out_teaches_speed_in_full():
    taught = lessons(breakdown(state='failed', time_points=50.0))
    assert {trait: taught[trait] for trait in LESSONS['time']} == \
        {trait: 1.0 for trait in LESSONS['time']}


def test_bad_levels_or_rate_are_refused():
    with pytest.raises(ValueError, match='missing'):
        learn({'tremor_m': 0.2}, breakdown())
    with pytest.raises(ValueError, match=r'\[0, 1\]'):
        learn({**uniform_levels(0.2), 'tremor_m': 1.5}, breakdown())
    with pytest.raises(ValueError, match='rate'):
        learn(uniform_levels(0.2), breakdown(), rate=2.0)


def test_each_trait_can_have_its_own_level_and_parameters_set_them():
    levels = {**uniform_levels(0.0), 'tip_speed_m_s': 1.0}
    skill = skill_for_levels(levels)
    novice, expert = skill_for_level(0.0), skill_for_level(1.0)
    assert skill.tip_speed_m_s == expert.tip_speed_m_s and skill.tremor_m == novice.tremor_m
    with pytest.raises(ValueError, match='missing'):
        skill_for_levels({'tip_speed_m_s': 1.0})
    params = {'skill.level': 0.0, 'trait_level.tip_speed_m_s': 1.0}
    from_params, level = skill_from_parameters(lambda name, default: params.get(name, default))
    assert from_params == skill and level == 0.0

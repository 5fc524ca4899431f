"""Scoring: Σ efficiency − Σ penalties, from stamped inputs, independent of their order."""
import random
from pathlib import Path

import numpy as np
import pytest

from isle_academy_ros.analytics.scoring import MotionTally, SessionScorer, linear_points
from isle_academy_ros.robot.kinematics import PSM_CHAIN, link_frames
from isle_academy_ros.scenarios.definition import load_scenario
from corridors import scenario_event as typed_scenario_event, sim_event as typed_sim_event

SCENARIO = Path(__file__).resolve().parents[2] / 'config/scenarios/wrist_articulation_1.yaml'
S = 1_000_000_000


def frames(q):
    return link_frames(PSM_CHAIN, q)


def event(kind, t):
    return typed_scenario_event(kind, stamp_ns=int(t * S))


def contact(role, t, kind='contact_begin'):
    return typed_sim_event(kind, role=role, instrument='PSM1', body=role, stamp_ns=int(t * S))


def q_at(t):
    return np.array([0.1 * np.sin(t), 0.05 * t, 0.12 + 0.01 * t, 0.2 * t, 0.0, 0.1])


@pytest.fixture
def definition():
    return load_scenario(SCENARIO)


def test_linear_points_start_full_and_never_go_negative():
    assert linear_points(50, 10, 60, 0.5) == 50
    assert linear_points(50, 70, 60, 0.5) == 45
    assert linear_points(50, 1e6, 60, 0.5) == 0


def test_motion_tally_sums_link_translation_and_rotation():
    tally = MotionTally()
    tally.add(frames(np.array([0, 0, 0.10, 0, 0, 0.0])))
    tally.add(frames(np.array([0, 0, 0.11, 0, 0, 0.0])))  # pure insertion of 1 cm
    moving_links = len(frames(np.zeros(6))) - 3  # base, yaw, pitch links stay put
    assert tally.link_translation_m == pytest.approx(0.01 * moving_links)
    assert tally.link_rotation_rad == pytest.approx(0.0, abs=1e-9)
    assert tally.tip_path_m == pytest.approx(0.01)


def test_a_fast_clean_run_scores_full_marks(definition):
    scorer = SessionScorer(definition, frames)
    scorer.on_scenario_event(event('started', 0))
    for k in range(11):
        scorer.on_joint_positions('PSM1', q_at(k * 0.1), int(k * 0.1 * S))
    scorer.on_joint_positions('PSM1', q_at(1.2), int(1.2 * S))      # after the end
    final = scorer.on_scenario_event(event('passed', 1.0))
    assert final['state'] == 'passed' and final['total'] == pytest.approx(100.0)
    assert final['metrics'][0]['value'] == pytest.approx(1.0)
    # what analytics reports of the samples it scored: count, first and last stamp
    assert scorer.scored_samples == {'PSM1': (11, 0, S)}


def test_glass_contacts_cost_their_weight_and_count_only_while_running(definition):
    scorer = SessionScorer(definition, frames)
    scorer.on_sim_event(contact('glass', 0.5))              # before the start: free
    scorer.on_scenario_event(event('started', 1.0))
    assert scorer.on_sim_event(contact('glass', 1.5))['points'] == 5.0
    assert scorer.on_sim_event(contact('glass', 1.6, 'contact_end')) is None
    assert scorer.on_sim_event(contact('target', 1.7)) is None
    final = scorer.on_scenario_event(event('passed', 2.0))
    glass = next(p for p in final['penalties'] if p['name'] == 'glass_contact')
    assert glass['count'] == 1 and final['total'] == pytest.approx(95.0)


def test_slow_runs_lose_time_points_and_failed_runs_score_zero(definition):
    scorer = SessionScorer(definition, frames)
    scorer.on_scenario_event(event('started', 0))
    final = scorer.on_scenario_event(event('passed', definition.time_scoring.threshold_s + 10))
    assert final['metrics'][0]['points'] == pytest.approx(
        50 - 10 * definition.time_scoring.points_per_s)
    failed = SessionScorer(definition, frames)
    failed.on_scenario_event(event('started', 0))
    assert failed.on_scenario_event(event('failed', 5))['total'] == 0.0


def test_the_final_breakdown_does_not_depend_on_delivery_order(definition):
    inputs = [('joints', k * 0.05) for k in range(60)] + [('glass', 1.2), ('glass', 2.2)]

    def run(order):
        scorer = SessionScorer(definition, frames)
        scorer.on_scenario_event(event('started', 0.2))
        for kind, t in order:
            if kind == 'joints':
                scorer.on_joint_positions('PSM1', q_at(t), int(t * S))
            else:
                scorer.on_sim_event(contact('glass', t))
        return scorer.on_scenario_event(event('passed', 2.5))
    shuffled = list(inputs)
    random.Random(3).shuffle(shuffled)
    assert run(inputs) == run(shuffled)
    assert run(inputs)['metrics'][1]['value'] > 0


def test_the_batched_tally_equals_the_sample_by_sample_one():
    from isle_academy_ros.analytics.score_keeper import InstrumentFrames
    frames = InstrumentFrames()
    qs = np.array([q_at(k * 0.01) for k in range(300)])
    one_by_one, batched = MotionTally(), MotionTally()
    for q in qs:
        one_by_one.add(frames(q))
    batched.add_batch(frames.batch(qs[:120]))
    batched.add_batch(frames.batch(qs[120:]))        # continues from the last frames
    for name in ('link_translation_m', 'link_rotation_rad', 'tip_path_m'):
        assert getattr(batched, name) == pytest.approx(getattr(one_by_one, name), rel=1e-9)
    assert one_by_one.tip_path_m > 0


def test_the_tally_does_not_depend_on_how_the_samples_were_batched_to_the_last_digit():
    """Live analytics tallies in small batches, the offline score in one: a sum in another
    order once differed in the 16th digit, which flipped the 6th when rounded."""
    from isle_academy_ros.analytics.score_keeper import InstrumentFrames
    frames = InstrumentFrames()
    qs = np.array([q_at(k * 0.013) for k in range(400)])
    whole = MotionTally()
    whole.add_batch(frames.batch(qs))
    rng = np.random.default_rng(4)
    for _ in range(5):
        cuts = sorted(rng.choice(np.arange(1, len(qs)), size=12, replace=False))
        parts = MotionTally()
        for chunk in np.split(qs, cuts):
            parts.add_batch(frames.batch(chunk))
        assert (parts.link_translation_m, parts.link_rotation_rad, parts.tip_path_m) == \
            (whole.link_translation_m, whole.link_rotation_rad, whole.tip_path_m)


def test_instrument_frames_end_at_the_tool_tip():
    from isle_academy_ros.analytics.score_keeper import InstrumentFrames
    from isle_academy_ros.robot.kinematics import forward_kinematics, link_frames_batch
    q = q_at(0.7)
    frames = InstrumentFrames()(q)
    np.testing.assert_allclose(frames[-1], forward_kinematics(PSM_CHAIN, q), atol=1e-12)
    np.testing.assert_allclose(link_frames_batch(PSM_CHAIN, q[None])[0],
                               np.array(link_frames(PSM_CHAIN, q)), atol=1e-12)
    with pytest.raises(ValueError, match='expected N×6 finite joint values'):
        link_frames_batch(PSM_CHAIN, np.full((2, 6), np.nan))

"""ScoreKeeper: a run's final breakdown waits for the samples stamped before its end."""
import json
from pathlib import Path

import pytest

from corridors import scenario_event
from isle_academy_ros.analytics.score_keeper import ScoreKeeper
from isle_academy_ros.scenarios.definition import definition_to_json, load_scenario

SCENARIO = Path(__file__).resolve().parents[2] / 'config/scenarios/wrist_articulation_1.yaml'
S = 1_000_000_000


def q(t):
    return [0.1 * t, 0.0, 0.12 + 0.01 * t, 0.0, 0.0, 0.0]


@pytest.fixture
def keeper():
    keeper = ScoreKeeper(live_tally=True)
    keeper.on_scenario_event(scenario_event('started', stamp_ns=0))  # before its definition
    keeper.on_definition(json.dumps(definition_to_json(load_scenario(SCENARIO))))
    for k in range(10):
        keeper.on_joints('PSM1', q(k * 0.1), int(k * 0.1 * S))
    return keeper


def test_the_final_waits_for_a_sample_stamped_after_the_end(keeper):
    keeper.on_scenario_event(scenario_event('passed', stamp_ns=S))
    assert keeper.ending and keeper.finals == []
    keeper.on_joints('PSM1', q(0.95), int(0.95 * S))     # late, but inside the run
    assert keeper.ending
    keeper.on_joints('PSM1', q(1.2), int(1.2 * S))       # after the end: complete
    assert not keeper.ending and len(keeper.finals) == 1
    tip_path = keeper.final['metrics'][2]['value']
    expected = ScoreKeeper()
    expected.on_definition(json.dumps(definition_to_json(load_scenario(SCENARIO))))
    expected.on_scenario_event(scenario_event('started', stamp_ns=0))
    for t in [k * 0.1 for k in range(10)] + [0.95]:
        expected.on_joints('PSM1', q(t), int(t * S))
    expected.on_scenario_event(scenario_event('passed', stamp_ns=S))
    assert expected.finish() == keeper.final
    assert tip_path > 0


def test_finish_ends_a_run_whose_arms_went_silent(keeper):
    keeper.on_scenario_event(scenario_event('failed', stamp_ns=S))
    final = keeper.finish()
    assert final['state'] == 'failed' and final['total'] == 0.0
    assert keeper.finish() is None


def test_malformed_joint_samples_are_counted_and_dropped(keeper):
    keeper.on_joints('PSM1', [0.0] * 5, S)
    keeper.on_joints('PSM1', [float('nan')] * 6, S)
    assert keeper.dropped_samples == 2

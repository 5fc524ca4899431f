"""ScoreKeeper when a menu switches scenarios: the new scenario's `started` may arrive
before its definition; the run is still scored as the new scenario."""
import json
from pathlib import Path

from corridors import scenario_event
from isle_academy_ros.analytics.score_keeper import ScoreKeeper
from isle_academy_ros.scenarios.definition import definition_to_json, load_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / 'config/scenarios'
S = 1_000_000_000


def definition(name: str) -> str:
    return json.dumps(definition_to_json(load_scenario(SCENARIOS / f'{name}.yaml')))


def test_a_started_event_of_another_scenario_waits_for_its_definition():
    keeper = ScoreKeeper()
    keeper.on_definition(definition('wrist_articulation_1'))   # the node's start-up scenario
    keeper.on_scenario_event(scenario_event('started', scenario='clutch_1', stamp_ns=0))
    keeper.on_definition(definition('clutch_1'))                # chosen in the menu
    for k in range(5):
        keeper.on_joints('PSM1', [0.0, 0.0, 0.12, 0.0, 0.0, 0.0], k * S // 10)
    keeper.on_scenario_event(scenario_event('aborted', scenario='clutch_1', stamp_ns=S,
                                            reason='aborted by command'))
    keeper.on_joints('PSM1', [0.0, 0.0, 0.12, 0.0, 0.0, 0.0], 2 * S)
    assert [f['scenario'] for f in keeper.finals] == ['clutch_1']
    assert keeper.final['state'] == 'aborted'

"""Headless lockstep sessions (the graph's cores in one process): the expert passes, the
expert outscores the novice on every scenario, and the session is the graph's session
(same scenario events, same scoring rules)."""
import os
from concurrent.futures import ProcessPoolExecutor

import pytest

from isle_academy_ros.scenarios.definition import list_scenarios
from isle_academy_ros.bringup.lockstep import SessionSetup, run_session
from ros_harness import REPO

pytestmark = pytest.mark.slow

SCENARIOS = list_scenarios(REPO / 'config' / 'scenarios')
NOVICE_LEVEL = 0.1
#: The novice's time limit here (s, simulated): a novice who has not finished by then fails
#: and scores 0, which the expert still has to beat. Without it the three novices who get
#: stuck (a ring knocked off its stand or wedged on the wire) would run to their files'
#: 240-360 s, slower than real time in their costly contacts, for most of this test's time.
NOVICE_TIME_LIMIT_S = 100.0
#: As through the graph: an expert loses only a few points.
EXPERT_MINIMUM_TOTAL = 70.0


def test_a_headless_expert_session_passes_with_every_metric_scored():
    final = run_session(SessionSetup('wrist_articulation_1', level=1.0))
    assert final['state'] == 'passed' and final['repetitions_completed'] == 3
    assert final['total'] >= 70.0
    assert {m['name'] for m in final['metrics']} >= {'time', 'economy_of_motion',
                                                     'tip_path_length'}
    assert {p['name'] for p in final['penalties']} >= {
        'instrument_collisions', 'excessive_force', 'instruments_out_of_view',
        'master_workspace_range', 'drops', 'missed_targets', 'misapplied_energy'}
    assert 10.0 < final['session_s'] < 120.0


@pytest.fixture(scope='module')
def expert_and_novice():
    """Final breakdowns of an expert and a novice on every scenario, two at a time."""
    setups = [SessionSetup(name, level=level, seed=11,
                           time_limit_s=None if level == 1.0 else NOVICE_TIME_LIMIT_S)
              for name in SCENARIOS for level in (1.0, NOVICE_LEVEL)]
    with ProcessPoolExecutor(max_workers=max(1, min(2, os.cpu_count() or 1))) as pool:
        finals = list(pool.map(run_session, setups))
    return {(s.scenario, s.level): f for s, f in zip(setups, finals)}


@pytest.mark.timeout(3600)
@pytest.mark.parametrize('scenario', SCENARIOS)
def test_the_expert_outscores_the_novice(expert_and_novice, scenario):
    expert = expert_and_novice[scenario, 1.0]
    novice = expert_and_novice[scenario, NOVICE_LEVEL]
    print(f"{scenario}: expert {expert['total']:.1f} ({expert['state']}), "
          f"novice {novice['total']:.1f} ({novice['state']})")
    # the assertions the graph test makes of its experts, here for every scenario
    assert expert['state'] == 'passed'
    assert expert['repetitions_completed'] == expert['repetitions']
    assert expert['total'] >= EXPERT_MINIMUM_TOTAL
    assert expert['total'] > novice['total']

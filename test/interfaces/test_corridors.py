"""The typed corridors: every type survives encode → JSON → decode unchanged, refuses a
payload that does not match it with the field named, and is documented field for field
in docs/interfaces.md."""
import dataclasses
import json
import re
from pathlib import Path

import pytest

from corridors import scenario_event, sim_event
from isle_academy_ros.interfaces import CorridorError, FinalBreakdown, MetricLine, PenaltyEvent, \
    PenaltyLine, PlacedProp, Scene, ScenarioEvent, SimEvent, decode, encode, from_text, to_text
from isle_academy_ros.interfaces.codec import field_names
from isle_academy_ros.scenarios.definition import list_scenarios, load_scenario, \
    scene_for_repetition

REPO = Path(__file__).resolve().parents[2]
SCENARIOS = REPO / 'config' / 'scenarios'
CORRIDORS = (Scene, PlacedProp, SimEvent, ScenarioEvent, FinalBreakdown, MetricLine, PenaltyLine,
             PenaltyEvent)


def round_trip(value):
    return from_text(type(value), json.dumps(json.loads(to_text(value))))


@pytest.mark.parametrize('scenario', list_scenarios(SCENARIOS))
def test_every_scene_of_every_scenario_survives_json(scenario):
    definition = load_scenario(SCENARIOS / f'{scenario}.yaml')
    for k in range(definition.repetitions):
        scene = scene_for_repetition(definition, k)
        assert round_trip(scene) == scene
        for prop in scene.props:
            assert round_trip(prop) == prop


def test_simulator_events_survive_json_with_and_without_their_extras():
    for event in (sim_event('contact_begin', stamp_ns=12, force_n=0.25, position_m=(1, 2, 3)),
                  sim_event('placed', instrument='PSM2', part=None, reason='jaw_opened',
                            onto='peg', sim_time_ns=5),
                  sim_event('object_fell', instrument=None, repetition=None)):
        assert round_trip(event) == event
    assert 'onto' not in encode(sim_event('grasp')), 'unset extras are left out'


def test_scenario_events_survive_json_with_and_without_their_extras():
    for event in (scenario_event('started'),
                  scenario_event('missed_target', body='ball', reason='another target'),
                  scenario_event('step_completed', body='marker', angle_deg=2.5),
                  scenario_event('failed', reason='time limit exceeded', elapsed_s=90.0)):
        assert round_trip(event) == event


def test_a_final_breakdown_and_a_penalty_event_survive_json():
    final = FinalBreakdown(
        'clutch_1', 'Clutch 1', 'passed', 'all repetitions completed', 3, 3,
        (MetricLine('time', 30.5, 's', 50.0, 50.0),
         MetricLine('economy_of_motion', 1.2, 'm', 49.0, 50.0, 1.1, 0.2)),
        (PenaltyLine('glass_contact', 2, 5.0, 10.0),
         PenaltyLine('master_workspace_range', 1, 40.0, 4.0, 'm', 0.35, 0.25, 40.0,
                     {'MTML': 0.1, 'MTMR': 0.35})),
        99.0, 14.0, 85.0)
    assert round_trip(final) == final
    assert final.penalty('glass_contact').points == 10.0
    event = PenaltyEvent('penalty', 'drops', 6.0, 'PSM1', 'ring', 10, 0.5)
    assert round_trip(event) == event


def test_the_scorers_final_is_a_final_breakdown(tmp_path):
    """What the scorer publishes on /score/final decodes as the corridor type and encodes
    back to the same JSON (so readers and writers agree)."""
    from isle_academy_ros.analytics.scoring import SessionScorer
    from isle_academy_ros.robot.kinematics import PSM_CHAIN, link_frames
    scorer = SessionScorer(load_scenario(SCENARIOS / 'energy_switching_1.yaml'),
                           lambda q: link_frames(PSM_CHAIN, q))
    scorer.on_scenario_event(scenario_event('started', stamp_ns=0))
    scorer.on_sim_event(sim_event('contact_begin', stamp_ns=10**8, role='target'))
    final = scorer.on_scenario_event(scenario_event('passed', stamp_ns=10**9, reason='done'))
    typed = decode(FinalBreakdown, final)
    assert encode(typed) == json.loads(json.dumps(final))
    assert typed.state == 'passed' and typed.reason == 'done'


@pytest.mark.parametrize('payload, field', [
    ({'type': 'teleport'}, r"SimEvent\.type: 'teleport' is not one of"),
    ({'force_n': float('nan')}, r'SimEvent\.force_n: expected a finite number'),
    ({'position_m': [0, 0]}, r'SimEvent\.position_m: expected 3 items'),
    ({'stamp_ns': '12'}, r'SimEvent\.stamp_ns: expected an integer'),
    ({'body': None}, r'SimEvent\.body: expected str, got None'),
])
def test_a_payload_that_does_not_match_is_refused_naming_the_field(payload, field):
    data = {**encode(sim_event('contact_begin')), **payload}
    with pytest.raises(CorridorError, match=field):
        decode(SimEvent, data)
    without = encode(sim_event('grasp'))
    del without['role']
    with pytest.raises(CorridorError, match=r'SimEvent\.role: missing'):
        decode(SimEvent, without)
    with pytest.raises(CorridorError, match='not JSON'):
        from_text(SimEvent, '{"type": ')


def documented_fields() -> dict[str, list[str]]:
    """``type name → [field, ...]`` from the JSON payloads table of docs/interfaces.md
    (a ``*`` after a field marks an optional extra)."""
    text = (REPO / 'docs' / 'interfaces.md').read_text(encoding='utf-8')
    section = text.split('## JSON payloads', 1)[1].split('\n## ', 1)[0]
    rows = {}
    for line in section.splitlines():
        match = re.match(r'^\| `(\w+)` \| [^|]+ \| (.+) \|$', line)
        if match:
            rows[match.group(1)] = re.findall(r'`(\w+)`(\*?)', match.group(2))
    return rows


def test_docs_document_every_corridor_field_by_field():
    rows = documented_fields()
    assert set(rows) == {cls.__name__ for cls in CORRIDORS}
    for cls in CORRIDORS:
        documented = [(name, star) for name, star in rows[cls.__name__]]
        actual = [(f.name, '*' if f.metadata.get('omit_none') else '')
                  for f in dataclasses.fields(cls)]
        assert documented == actual, f'{cls.__name__}: docs {documented} != type {actual}'
        assert [n for n, _ in documented] == list(field_names(cls))
